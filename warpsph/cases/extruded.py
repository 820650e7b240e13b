"""The paper's eq. 17 fracture over one wavelength, periodic in x: in 3D extruded along y
(periodic there over a few dx), and in 2D from the same particles, so that the two solvers
can be compared at the same dx on the same discretisation.

eq. 17: z_lower = a cos(2000 pi x + 0.00025), z_upper = 0.00075 - z_lower [m] (the 2D case's y
is the 3D case's z); one wavelength is 1 mm. The 3D particles are ``geometry.fracture_domain``'s
columns on the height maps z(x) (every row along y the same); the 2D case takes the row
y = dx / 2 of them, (x, z) -> (x, y), with volumes dx s_c per unit depth. Both are driven by
the same body force along x (``reynolds``: Re = q / nu of the Reynolds equation, here the
lubrication answer q = F <e^-3>^-1 / (12 nu)).
"""

from __future__ import annotations

import math

import numpy as np

import geometry

from .. import exact
from ..builder import ParticleArrays
from ..case import Case
from ..errors import ParameterError
from ..kinds import FLUID, WALL
from ..params import FluidParams
from ..resolved import resolve
from .arguments import numerics_for, positive
from .rough_fracture import fracture_case
from .three_d import min_periodic_cells

WAVELENGTH = 1.0e-3  # eq. 17's period [m]
MEAN_APERTURE = 0.75e-3


def eq17_surfaces(a: float, dx: float, ny: int) -> "geometry.FractureSurfaces":
    """eq. 17's walls on the dx column grid over one wavelength, ny cells along y."""
    nx = round(WAVELENGTH / dx)
    x = (np.arange(nx) + 0.5) * dx
    lower = np.tile(a * np.cos(2000.0 * np.pi * x + 0.00025), (ny, 1))
    return geometry.FractureSurfaces.from_arrays(lower, MEAN_APERTURE - lower, WAVELENGTH, ny * dx,
                                                 name=f"eq17(a={a:g})")


def _spacing(n_across: int) -> float:
    """dx ~ 0.75 mm / n_across, adjusted so that the wavelength is a whole number of it."""
    if not isinstance(n_across, int) or isinstance(n_across, bool) or n_across < 4:
        raise ParameterError(f"n_across must be an integer >= 4 (particles across the mean aperture), got {n_across!r}")
    nx = round(WAVELENGTH * n_across / MEAN_APERTURE)
    return WAVELENGTH / nx


def extruded_varying_aperture(a: float = 1.0e-4, n_across: int = 15, width: float | None = None,
                              reynolds: float | None = 1.0, gradient: float | None = None,
                              body_force: float | None = None, viscosity: float = exact.MU_WATER,
                              density: float = exact.RHO_WATER, scheme: str = "default", **numerics_kwargs):
    """The paper's eq. 17 fracture over one wavelength (1 mm), periodic in x, extruded along y
    and periodic there: a 3D run of the 2D case, driven to the Reynolds number Re = q / nu of
    the lubrication answer (or by a gradient or a body force). Its 2D counterpart on the same
    particles is varying_aperture_columns.

    Arguments:
        a: amplitude of the walls' cosine [m], >= 0
        n_across: particles across the mean aperture 0.75 mm, integer >= 4
        width: periodic length along y [m], > 0 (None: the shortest the periodic images allow)
        reynolds: Re = q / nu of the driving by the Reynolds equation [-], > 0 (None: not this driving)
        gradient: hydraulic gradient J, F = g J [-], > 0 (None: not this driving)
        body_force: driving acceleration along x [m/s^2], > 0 (None: not this driving)
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    a = float(a)
    if not (math.isfinite(a) and 0.0 <= a < 0.5 * MEAN_APERTURE):
        raise ParameterError(f"a must be >= 0 and below half the mean aperture 0.375 mm (the walls would cross), got {a!r}")
    dx = _spacing(n_across)
    numerics = numerics_for("extruded_varying_aperture", scheme, dx, numerics_kwargs, dim=3)
    ny = min_periodic_cells(numerics) if width is None else round(positive("width", width) / dx)
    surfaces = eq17_surfaces(float(a), dx, ny)
    return fracture_case(surfaces, "extruded_varying_aperture", n_across, reynolds, gradient, body_force, "error",
                         viscosity, density, scheme, numerics_kwargs, {"amplitude": a}, dx=dx)


def varying_aperture_columns(a: float = 1.0e-4, n_across: int = 15, reynolds: float | None = 1.0,
                             gradient: float | None = None, body_force: float | None = None,
                             viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER,
                             scheme: str = "default", **numerics_kwargs) -> Case:
    """The 2D counterpart of extruded_varying_aperture: the row y = dx/2 of its particles in the
    (x, y) plane (the 3D z is the 2D y), periodic in x, with the same body force and sound speed.

    Arguments:
        a: amplitude of the walls' cosine [m], >= 0
        n_across: particles across the mean aperture 0.75 mm, integer >= 4
        reynolds: Re = q / nu of the driving by the Reynolds equation [-], > 0 (None: not this driving)
        gradient: hydraulic gradient J, F = g J [-], > 0 (None: not this driving)
        body_force: driving acceleration along x [m/s^2], > 0 (None: not this driving)
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    three = extruded_varying_aperture(a, n_across, None, reynolds, gradient, body_force, viscosity, density, scheme,
                                      **{**numerics_kwargs, "kernel": numerics_kwargs.get("kernel", "gaussian")})
    p3 = three.params
    dx = three.info["dx"]
    row = np.abs(three.particles.position[:, 1] - 0.5 * dx) < 1e-9 * dx
    pos = three.particles.position[row]
    particles = ParticleArrays(position=np.column_stack([pos[:, 0], pos[:, 2]]), kind=three.particles.kind[row],
                               volume=three.particles.volume[row] / dx)
    numerics = numerics_for("varying_aperture_columns", scheme, dx, numerics_kwargs, dim=2)
    fluid = FluidParams(density=density, viscosity=viscosity, sound_speed=p3.sound_speed)
    params = resolve(fluid, numerics, p3.scales, body_force=p3.body_force, periodic_x=p3.periodic[0])
    margin = (numerics.wall_layers + 2) * dx
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    extent = (np.array([lo[0] - margin, lo[2] - margin, 0.0]), np.array([hi[0] + margin, hi[2] + margin, 0.0]))
    info = {k: v for k, v in three.info.items() if k not in ("periodic", "box", "n_fluid", "n_wall", "dim")}
    info.update(case="varying_aperture_columns", dim=2, n_fluid=int(np.count_nonzero(particles.kind == FLUID)),
                n_wall=int(np.count_nonzero(particles.kind == WALL)), sound_speed=params.sound_speed)
    return Case(name="varying_aperture_columns", particles=particles, params=params, extent=extent, info=info)
