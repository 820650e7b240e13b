"""The paper's set-ups as builders returning a :class:`~warpsph.cases.base.Case`."""

from .base import Case
from .channel import couette, poiseuille
from .fracture import (asymmetric_intersection_case, orthogonal_intersection_case, parallel_plates_case,
                       polyline_case, varying_aperture_case)

__all__ = ["Case", "couette", "poiseuille", "parallel_plates_case", "varying_aperture_case",
           "orthogonal_intersection_case", "asymmetric_intersection_case", "polyline_case"]
