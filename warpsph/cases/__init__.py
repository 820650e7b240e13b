"""The paper's set-ups as builders returning a :class:`~warpsph.case.Case`, and the registry
(:mod:`.registry`) that names them for case files, ``warpsph run`` and the validations."""

from ..case import Case
from .channel import couette, poiseuille
from .fracture import (asymmetric_intersection_case, orthogonal_intersection_case, parallel_plates_case,
                       polyline_case, varying_aperture_case)
from .periodic_fracture import periodic_varying_aperture
from .open_channel import couette_open, open_channel, parallel_plate, poiseuille_open
from .registry import CASES, RegisteredCase, case_names, register_case, registered_case
from .extruded import extruded_varying_aperture, varying_aperture_columns
from .rough_fracture import fracture_from_maps, rough_fracture
from .three_d import couette_3d, duct, poiseuille_3d

# the default end times: start-up channel flows run to ~0.5 s for the 1 mm gap (the paper's
# Fig. 2 times); the fracture cases (section 5) ~2x the start-up time across the aperture or branch
register_case("couette", couette, 0.5)
register_case("poiseuille", poiseuille, 0.5)
register_case("couette_open", couette_open, 0.5)
register_case("poiseuille_open", poiseuille_open, 0.5)
register_case("parallel_plates", parallel_plates_case, 1.0)
register_case("varying_aperture", varying_aperture_case, 0.5)
register_case("orthogonal_intersection", orthogonal_intersection_case, 0.25)
register_case("asymmetric_intersection", asymmetric_intersection_case, 0.25)
register_case("polyline_fracture", polyline_case, 0.25, path_arguments=("lower", "upper"))
# 3D: the start-up flows to ~0.5 s as in 2D; the duct to steady (its slowest mode decays as
# exp(-2 pi^2 nu t / W^2), 1e-4 of its amplitude after ~0.5 s for 1 mm of water)
register_case("poiseuille_3d", poiseuille_3d, 0.5)
register_case("couette_3d", couette_3d, 0.5)
register_case("duct", duct, 0.5)
# a rough fracture of <e> = 0.2 mm is steady after ~3 <e>^2 / (pi^2 nu) ~ 0.012 s; a map's size is the user's
register_case("rough_fracture", rough_fracture, 0.03)
register_case("fracture_from_maps", fracture_from_maps, path_arguments=("lower", "upper", "fluid_mesh"))
# eq. 17 over one wavelength: steady after ~3 e_max^2 / (pi^2 nu) ~ 0.3 s
register_case("extruded_varying_aperture", extruded_varying_aperture, 0.5)
register_case("varying_aperture_columns", varying_aperture_columns, 0.5)
# the same wavelength on the open domains' conforming rows, against the finite-element reference
register_case("periodic_varying_aperture", periodic_varying_aperture, 0.5)

__all__ = ["Case", "CASES", "RegisteredCase", "case_names", "register_case", "registered_case",
           "couette", "poiseuille", "couette_open", "poiseuille_open", "parallel_plate", "open_channel",
           "parallel_plates_case", "varying_aperture_case", "orthogonal_intersection_case",
           "asymmetric_intersection_case", "polyline_case", "poiseuille_3d", "couette_3d", "duct",
           "rough_fracture", "fracture_from_maps", "extruded_varying_aperture", "varying_aperture_columns",
           "periodic_varying_aperture"]
