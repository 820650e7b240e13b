"""The paper's set-ups as builders returning a :class:`~warpsph.cases.base.Case`."""

from .base import Case
from .channel import couette, poiseuille
from .open_channel import couette_open, open_channel, parallel_plate, poiseuille_open
from .fracture import (asymmetric_intersection_case, orthogonal_intersection_case, parallel_plates_case,
                       polyline_case, varying_aperture_case)

__all__ = ["Case", "couette", "poiseuille", "couette_open", "poiseuille_open", "parallel_plate", "open_channel", "parallel_plates_case", "varying_aperture_case",
           "orthogonal_intersection_case", "asymmetric_intersection_case", "polyline_case"]
