"""Plane Couette and Poiseuille flow between plates at y = 0 and y = gap, periodic in x
(Morris, Fox & Zhu 1997; section 4.1 of the paper)."""

from __future__ import annotations

import math

import numpy as np

from ..analysis import analytic
from ..builder import ParticleArrays
from ..errors import ParameterError
from ..kinds import FLUID, WALL
from ..params import FlowScales, FluidParams, NumericsParams, resolve
from .base import Case

MIN_ACROSS = 4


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
    kinematic_viscosity: float,
    density: float,
    body_force: float,
    top_velocity: float,
    scheme: str,
    **numerics_kwargs,
) -> Case:
    if not isinstance(n_across, int) or n_across < MIN_ACROSS:
        raise ParameterError(f"n_across must be an integer >= {MIN_ACROSS} (particles across the gap), got {n_across!r}")
    if not (gap > 0 and math.isfinite(gap)):
        raise ParameterError(f"gap must be positive, got {gap!r}")
    if not (kinematic_viscosity > 0 and math.isfinite(kinematic_viscosity)):
        raise ParameterError(f"viscosity must be positive, got {kinematic_viscosity!r}")
    dx = gap / n_across
    numerics = NumericsParams.for_scheme(scheme, dx=dx, **numerics_kwargs)
    fluid = FluidParams(density=density, viscosity=kinematic_viscosity * density)
    n_layers = numerics.wall_layers
    # periodic length: the gap by default, never shorter than twice the query radius
    min_along = math.ceil(2.2 * (numerics.support_radius + 0.1 * dx) / dx) + 1
    n_along = max(min_along, round((gap if length is None else length) / dx))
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
        info=info,
    )


def poiseuille(
    n_across: int = 40,
    gap: float = 1.0e-3,
    length: float | None = None,
    body_force: float = 2.0e-4,
    kinematic_viscosity: float = 1.0e-6,
    density: float = 1000.0,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """Start-up Poiseuille flow driven by ``body_force`` [m/s^2] along x (Morris et al.'s
    parameters by default: 1 mm gap, nu = 1e-6 m^2/s, F = 2e-4 m/s^2, u_max = 2.5e-5 m/s)."""
    case = _channel("poiseuille", n_across, gap, length, kinematic_viscosity, density, body_force, 0.0,
                    scheme, **numerics_kwargs)
    case.exact = lambda y, t: analytic.poiseuille_velocity(y, t, body_force, kinematic_viscosity, gap)
    return case


def couette(
    n_across: int = 40,
    gap: float = 1.0e-3,
    length: float | None = None,
    plate_velocity: float = 2.5e-5,
    kinematic_viscosity: float = 1.0e-6,
    density: float = 1000.0,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """Start-up Couette flow: the upper plate moves at ``plate_velocity`` [m/s] from t = 0."""
    if not (plate_velocity > 0 and math.isfinite(plate_velocity)):
        raise ParameterError(f"plate_velocity must be positive, got {plate_velocity!r}")
    case = _channel("couette", n_across, gap, length, kinematic_viscosity, density, 0.0, plate_velocity,
                    scheme, **numerics_kwargs)
    case.exact = lambda y, t: analytic.couette_velocity(y, t, plate_velocity, kinematic_viscosity, gap)
    return case
