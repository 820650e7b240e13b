"""One wavelength of the varying-aperture fracture (eq. 17), periodic in x and driven by a body
force: the scheme alone, without entry/exit layers, against an independent steady
Navier-Stokes solve of the same geometry (benchmarks/fem_reference.py,
benchmarks/reference/varying_aperture_fem.json; benchmarks/wavy_periodic.py runs the two).

Walls y_lower = a cos(2000 pi x + 0.00025), y_upper = 0.75 mm - y_lower over x in [0, 1 mm);
the particles are ``geometry.periodic_channel``'s: the lattice with two rows conforming to each
curved wall (as the open domains have), not ``varying_aperture_columns``' column chains. The
Reynolds number is the cubic law's at the mean aperture e0 = 0.75 mm, Re = V_cubic e0 / nu with
V_cubic = f e0^2 / (12 nu), as in the finite-element reference: f = 12 nu^2 Re / e0^3. The flow
rate per unit depth is the fluid's sum_i V_i u_i / L (:func:`mean_velocity`; exact for a
periodic box: the mean over x of the section flow rates).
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
from ..params import FlowScales, FluidParams, morris_sound_speed
from ..resolved import resolve
from .arguments import numerics_for, positive
from .extruded import MEAN_APERTURE, WAVELENGTH

PHASE = 0.00025  # eq. 17's phase [rad]


def eq17_walls(a: float):
    """(y_lower(x), y_upper(x)) of eq. 17 [m]."""
    def lower(x):
        return a * np.cos(2.0 * np.pi * np.asarray(x) / WAVELENGTH + PHASE)

    def upper(x):
        return MEAN_APERTURE - lower(x)

    return lower, upper


def periodic_varying_aperture(a: float = 5.0e-5, reynolds: float = 1.0, n_across: float = 20.0,
                              viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER,
                              scheme: str = "default", **numerics_kwargs) -> Case:
    """One wavelength (1 mm) of the paper's eq. 17 fracture, periodic in x, driven from rest by
    the body force of the cubic-law Reynolds number Re = V_cubic e0 / nu at the mean aperture
    e0 = 0.75 mm; dx is the spacing nearest e0 / n_across that divides the wavelength (20 across:
    1 mm / 27, i.e. 20.25 across; 30 across: the paper's 0.025 mm).

    Arguments:
        a: amplitude of the walls' cosine [m], >= 0 (below 0.225 mm)
        reynolds: Re = V_cubic e0 / nu of the driving [-], > 0
        n_across: particles across the mean aperture 0.75 mm (rounded to divide the wavelength) [-], >= 8
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    if isinstance(a, bool) or not isinstance(a, (int, float)) or not (math.isfinite(a) and 0 <= a < 0.3 * MEAN_APERTURE):
        raise ParameterError(f"a must be >= 0 and below 0.3 e0 = {0.3 * MEAN_APERTURE:g} m, got {a!r}")
    reynolds = positive("reynolds", reynolds)
    if isinstance(n_across, bool) or not isinstance(n_across, (int, float)) or not 8 <= n_across < math.inf:
        raise ParameterError(f"n_across must be a finite number >= 8, got {n_across!r}")
    nu = positive("viscosity", viscosity) / positive("density", density)
    dx = geometry.periodic_spacing(WAVELENGTH, MEAN_APERTURE / n_across)
    numerics = numerics_for("periodic_varying_aperture", scheme, dx, numerics_kwargs)
    lower, upper = eq17_walls(float(a))
    try:
        channel = geometry.periodic_channel(lower, upper, WAVELENGTH, dx, numerics.wall_layers)
    except geometry.GeometryError as exc:
        raise ParameterError(f"periodic_varying_aperture: a = {float(a):g} m at n_across = {n_across:g}: {exc}; "
                             f"take more particles across or a smaller a") from None
    force = 12.0 * nu * nu * reynolds / MEAN_APERTURE**3
    v_cubic = force * MEAN_APERTURE**2 / (12.0 * nu)
    e_min, e_max = MEAN_APERTURE - 2.0 * a, MEAN_APERTURE + 2.0 * a
    # speeds: the cubic law's mean through the narrowest section, 1.5 x for the centreline;
    # pressure: the body force over a wavelength sets the pressure differences against the
    # constriction (K delta >= rho f L keeps them a ~1 % density change)
    scales = FlowScales(velocity=1.5 * v_cubic * MEAN_APERTURE / e_min, length=e_min, body_force=force)
    c0 = max(morris_sound_speed(scales, nu, numerics.density_variation),
             math.sqrt(force * WAVELENGTH / numerics.density_variation))
    fluid = FluidParams(density=density, viscosity=viscosity, sound_speed=c0)
    params = resolve(fluid, numerics, scales, body_force=(force, 0.0, 0.0), periodic_x=(0.0, WAVELENGTH))
    position = np.vstack([channel.fluid, channel.walls])
    kind = np.concatenate([np.full(len(channel.fluid), FLUID), np.full(len(channel.walls), WALL)])
    volume = np.concatenate([channel.fluid_volume, np.full(len(channel.walls), dx * dx)])
    margin = (numerics.wall_layers + 2) * dx
    extent = (np.array([-margin, -a - margin, 0.0]), np.array([WAVELENGTH + margin, MEAN_APERTURE + a + margin, 0.0]))
    x = np.linspace(0.0, WAVELENGTH, 4001)[:-1]
    e = upper(x) - lower(x)
    info = {
        "case": "periodic_varying_aperture", "a": float(a), "reynolds": reynolds, "dx": dx,
        "n_across": MEAN_APERTURE / dx, "wavelength": WAVELENGTH, "mean_aperture": MEAN_APERTURE,
        "min_aperture": e_min, "max_aperture": e_max, "area": channel.area, "body_force": force,
        "v_cubic": v_cubic, "kinematic_viscosity": nu, "n_fluid": len(channel.fluid), "n_wall": len(channel.walls),
        # the local cubic law, q = f <e^-3>^-1 / (12 nu): its V / V_cubic
        "local_cubic_law_ratio": float(1.0 / (np.mean(e**-3.0) * MEAN_APERTURE**3)),
    }
    return Case(name=f"periodic_varying_aperture(a={float(a):g})",
                particles=ParticleArrays(position=position, kind=kind, volume=volume), params=params,
                extent=extent, probe_x=0.5 * WAVELENGTH, info=info)


def mean_velocity(sim) -> float:
    """V = q / e0 [m/s] with q = sum_i (m_i / rho_i) u_i / L over the fluid."""
    fluid = sim.state.kind.numpy() == FLUID
    mass = sim.model.mass.numpy()[fluid].astype(np.float64)
    rho = sim.params.fluid.density + sim.state.drho.numpy()[fluid].astype(np.float64)
    u = sim.state.v.numpy()[fluid, 0].astype(np.float64)
    return float(np.sum(mass / rho * u) / WAVELENGTH / MEAN_APERTURE)
