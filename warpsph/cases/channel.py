"""Plane Couette and Poiseuille flow between plates at y = 0 and y = gap, periodic in x
(Morris, Fox & Zhu 1997; section 4.1 of the paper).

The fluid is given as ``FluidParams`` is: ``density`` rho0 [kg/m^3] and the dynamic ``viscosity``
mu [Pa s]; the series take the kinematic nu = mu / rho0.
"""

from __future__ import annotations

import math

import numpy as np

from .. import exact
from ..builder import ParticleArrays
from ..kinds import FLUID, WALL
from ..params import FlowScales, FluidParams
from ..resolved import resolve
from ..case import Case
from ..cost import check_fits
from ..errors import require_nonnegative
from .arguments import numerics_for, positive, spacing


def _channel_particles(n_across: int, n_along: int, dx: float, n_layers: int, gap: float, top_velocity: float):
    """Fluid rows at y = (k + 1/2) dx; dummy rows at -(k + 1/2) dx and gap + (k + 1/2) dx.
    The plates lie midway between the outermost fluid row and the first dummy row."""
    xs = (np.arange(n_along) + 0.5) * dx
    fluid_y = (np.arange(n_across) + 0.5) * dx
    wall_offsets = (np.arange(n_layers) + 0.5) * dx
    lower_y, upper_y = -wall_offsets, gap + wall_offsets

    def rows(ys):
        gx, gy = np.meshgrid(xs, ys, indexing="xy")
        return np.column_stack([gx.ravel(), gy.ravel()])

    fluid, lower, upper = rows(fluid_y), rows(lower_y), rows(upper_y)
    position = np.vstack([fluid, lower, upper])
    kind = np.concatenate([np.full(len(fluid), FLUID), np.full(len(lower) + len(upper), WALL)])
    wall_velocity = np.zeros((len(position), 3))
    wall_velocity[len(fluid) + len(lower) :, 0] = top_velocity
    return ParticleArrays(position=position, kind=kind, volume=dx * dx, wall_velocity=wall_velocity)


def _channel(
    name: str,
    n_across: int,
    gap: float,
    length: float | None,
    viscosity: float,
    density: float,
    body_force: float,
    top_velocity: float,
    series,
    scheme: str,
    numerics_kwargs: dict,
) -> Case:
    dx = spacing(gap, n_across)
    if length is not None:
        positive("length", length)
    require_nonnegative("body_force", body_force)
    fluid = FluidParams(density=density, viscosity=viscosity)
    kinematic_viscosity = fluid.kinematic_viscosity
    numerics = numerics_for(name, scheme, dx, numerics_kwargs)
    n_layers = numerics.wall_layers
    # periodic length: the gap by default, never shorter than twice the query radius
    min_along = math.ceil(2.2 * (numerics.support_radius + 0.1 * dx) / dx) + 1
    n_along = max(min_along, round((gap if length is None else length) / dx))
    check_fits(f"{name} at n_across = {n_across}", n_along * (n_across + 2 * n_layers), numerics)
    velocity_scale = max(top_velocity, body_force * gap * gap / (8.0 * kinematic_viscosity))
    scales = FlowScales(velocity=velocity_scale, length=gap, body_force=body_force)
    params = resolve(fluid, numerics, scales, body_force=(body_force, 0.0, 0.0), periodic_x=(0.0, n_along * dx))
    particles = _channel_particles(n_across, n_along, dx, n_layers, gap, top_velocity)
    margin = (n_layers + 2) * dx
    extent = (np.array([-margin, -margin, 0.0]), np.array([n_along * dx + margin, gap + margin, 0.0]))
    info = {
        "case": name,
        "gap": gap,
        "n_across": n_across,
        "n_along": n_along,
        "dx": dx,
        "wall_layers": n_layers,
        "kinematic_viscosity": kinematic_viscosity,
        "body_force": body_force,
        "plate_velocity": top_velocity,
    }
    return Case(
        name=name,
        particles=particles,
        params=params,
        extent=extent,
        probe_x=min(0.5e-3, n_along * dx) % (n_along * dx),
        probe_y=(np.arange(n_across) + 0.5) * dx,
        exact=lambda y, t: series(y, t, kinematic_viscosity),
        info=info,
    )


def poiseuille(
    n_across: int = 40,
    gap: float = 1.0e-3,
    length: float | None = None,
    body_force: float = 2.0e-4,
    viscosity: float = exact.MU_WATER,
    density: float = exact.RHO_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """Start-up Poiseuille flow between plates at y = 0 and y = gap, periodic in x, driven by a
    body force along x from rest (Morris et al.'s parameters by default: 1 mm gap, water with
    nu = 1e-6 m^2/s, F = 2e-4 m/s^2, so u_max = 2.5e-5 m/s). Exact: Morris et al.'s series.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: periodic length along x [m], > 0 (None: the gap, at least twice the support)
        body_force: driving acceleration along x [m/s^2], >= 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    return _channel("poiseuille", n_across, gap, length, viscosity, density, body_force, 0.0,
                    lambda y, t, nu: exact.poiseuille_velocity(y, t, body_force, nu, gap), scheme, numerics_kwargs)


def couette(
    n_across: int = 40,
    gap: float = 1.0e-3,
    length: float | None = None,
    plate_velocity: float = 2.5e-5,
    viscosity: float = exact.MU_WATER,
    density: float = exact.RHO_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """Start-up Couette flow between plates at y = 0 and y = gap, periodic in x: the upper plate
    moves at plate_velocity along x from t = 0. Exact: Morris et al.'s series.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: periodic length along x [m], > 0 (None: the gap, at least twice the support)
        plate_velocity: velocity of the upper plate [m/s], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("plate_velocity", plate_velocity)
    return _channel("couette", n_across, gap, length, viscosity, density, 0.0, plate_velocity,
                    lambda y, t, nu: exact.couette_velocity(y, t, plate_velocity, nu, gap), scheme, numerics_kwargs)
