"""Geometry for warpsph: wall curves, flow domains and SPH particle sets (plain numpy).

Units are SI (metres).  See docs/geometry.md for the conventions.
"""
from .cases import (asymmetric_intersection, from_polylines, orthogonal_intersection, parallel_plates,
                    varying_aperture)
from .curves import WallCurve, load_wall_curves
from .checks import coverage_holes
from .domain import FlowDomain, build_domain, layers_for
from .ports import Port, PortSpec
from .periodic import PeriodicChannel, periodic_channel, periodic_spacing
from .errors import GeometryError
from .sampling import ParticleSet
from .surface3d import SurfaceLayers, sample_surface_layers
from .contacts import CONTACT_MODES, ContactReport, treat_contacts
from .domain3d import (FLUID, WALL, ParticleDomain3D, check_period, fracture_domain, kernel_sum, nearest_spacing,
                       parallel_plates_3d, square_duct)
from .height_maps import (FractureSurfaces, HeightMap, height_map_from_array, height_map_from_mesh,
                          load_height_map, surfaces_from_fluid_mesh)
from .rough_surfaces import (coherence, fit_spectral_slope, radial_power_spectrum, rough_fracture,
                             scale_to_aperture, self_affine_pair, self_affine_surface)

__all__ = [
    "GeometryError", "WallCurve", "load_wall_curves", "ParticleSet", "Port", "PortSpec", "FlowDomain",
    "build_domain", "layers_for", "coverage_holes", "parallel_plates", "varying_aperture", "orthogonal_intersection",
    "asymmetric_intersection", "from_polylines", "SurfaceLayers", "sample_surface_layers",
    "PeriodicChannel", "periodic_channel", "periodic_spacing",
    # 3D
    "HeightMap", "FractureSurfaces", "height_map_from_array", "load_height_map", "height_map_from_mesh",
    "surfaces_from_fluid_mesh", "self_affine_surface", "self_affine_pair", "scale_to_aperture",
    "rough_fracture", "radial_power_spectrum", "coherence", "fit_spectral_slope", "CONTACT_MODES",
    "ContactReport", "treat_contacts", "FLUID", "WALL", "ParticleDomain3D", "fracture_domain",
    "parallel_plates_3d", "square_duct", "kernel_sum", "nearest_spacing", "check_period",
]
