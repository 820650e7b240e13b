"""Channels with open entry/exit layers instead of periodic ends (the paper's Fig. 2 set-up and
the parallel-plate model of section 4.2).

Fluid fills 0 <= x < length, 0 <= y < gap; ``n_layers = ceil(support/dx)`` columns of entry
particles lie upstream of the inlet x = 0 and as many exit columns downstream of the outlet
x = length; the walls (dummy rows below y = 0 and above y = gap) run alongside the layers.
The returned Case carries ``case.open_boundaries`` (an :class:`~warpsph.boundaries.OpenBoundaries`)
and ``case.capacity``; :class:`~warpsph.simulation.Simulation` attaches them. The fluid is
``density`` rho0 [kg/m^3] and the dynamic ``viscosity`` mu [Pa s], as in ``FluidParams``.

Driving (``driving``):
* "body-force": the hydraulic gradient as the body force g dh/dx; both layers take their
  velocity from the neighbouring fluid and hold the same pressure (0): no flow rate is
  prescribed, it comes out of the momentum balance (the cubic-law check is not circular).
* "pressure": no body force; the entry layers hold p = rho g dh/dx (length + depth/2) and the
  exit layers p = 0, velocities from the fluid (the drop acts across the fluid between the segments; the
  SPH pressure jump at the layer interfaces makes this approximate: reported, not a target).
* "velocity": the entry layers carry a prescribed profile (``inlet_profile``; default the
  cubic-law parabola) and the exit layers p = 0: flow-rate driving, as for fractures.
"""

from __future__ import annotations

import math

import numpy as np

from .. import exact
from ..boundaries import InletProfile, OpenBoundaries, OpenPort, check_driving
from ..builder import ParticleArrays
from ..cost import check_fits
from ..errors import ParameterError, require_nonnegative
from ..kinds import FLUID, WALL
from ..params import FlowScales, FluidParams, NumericsParams
from ..resolved import resolve
from ..case import Case
from .arguments import numerics_for, positive, spacing

DRIVINGS = ("body-force", "pressure", "velocity")


def open_channel(
    name: str,
    n_across: int,
    gap: float,
    length: float,
    *,
    viscosity: float = exact.MU_WATER,
    density: float = exact.RHO_WATER,
    body_force: float = 0.0,
    plate_velocity: float = 0.0,
    inlet_profile=None,
    inlet_pressure: float | None = 0.0,
    outlet_pressure: float | None = 0.0,
    velocity_scale: float | None = None,
    force_scale: float | None = None,
    scheme: str = "default",
    probe_x: float | None = None,
    exact_velocity=None,
    **numerics_kwargs,
) -> Case:
    """A channel with entry layers upstream of x = 0 and exit layers downstream of x = length.

    exact_velocity: u_x(y, t) [m/s] of the exact solution (the Case's ``exact``), or None."""
    dx = spacing(gap, n_across)
    positive("length", length)
    require_nonnegative("body_force", body_force)
    fluid = FluidParams(density=density, viscosity=viscosity)
    kinematic_viscosity = fluid.kinematic_viscosity
    numerics = numerics_for(name, scheme, dx, numerics_kwargs)
    n_layers = numerics.wall_layers
    n_along = round(length / dx)
    check_fits(f"{name} at n_across = {n_across}", (n_along + 4 * n_layers) * (n_across + 2 * n_layers), numerics)
    if abs(n_along * dx - length) > 1e-6 * length:
        raise ParameterError(f"length {length!r} m must be a whole number of dx = gap/n_across = {dx:.4g} m")
    if n_along * dx < 2 * numerics.support_radius:
        raise ParameterError(f"length {length!r} m must be at least twice the support ({numerics.support_radius:.4g} m)")
    ports = [
        OpenPort("inlet", "inlet", (0.0, 0.0), (0.0, gap), (1.0, 0.0), velocity=inlet_profile, pressure=inlet_pressure),
        OpenPort("outlet", "outlet", (length, 0.0), (length, gap), (1.0, 0.0), pressure=outlet_pressure),
    ]
    check_driving((body_force, 0.0), ports, plate_velocity)
    if velocity_scale is None:
        velocity_scale = max(plate_velocity, body_force * gap * gap / (8.0 * kinematic_viscosity))
        if ports[0].velocity is not None:
            velocity_scale = max(velocity_scale, float(ports[0].velocity.values(129, gap).max()))
    scales = FlowScales(velocity=velocity_scale, length=gap, body_force=body_force if force_scale is None else force_scale)
    params = resolve(fluid, numerics, scales, body_force=(body_force, 0.0, 0.0))
    spec = OpenBoundaries(ports, dx, n_layers)

    xs_fluid = (np.arange(n_along) + 0.5) * dx
    xs_all = (np.arange(-n_layers, n_along + n_layers) + 0.5) * dx
    ys = (np.arange(n_across) + 0.5) * dx
    wall_off = (np.arange(n_layers) + 0.5) * dx

    def grid(xs, yv):
        gx, gy = np.meshgrid(xs, yv, indexing="xy")
        return np.column_stack([gx.ravel(), gy.ravel()])

    fluid_pos = grid(xs_fluid, ys)
    lower, upper = grid(xs_all, -wall_off), grid(xs_all, gap + wall_off)
    layer_pos, layer_kind, layer_vel = spec.layer_particles()
    position = np.vstack([fluid_pos, layer_pos, lower, upper])
    kind = np.concatenate([np.full(len(fluid_pos), FLUID), layer_kind, np.full(len(lower) + len(upper), WALL)])
    velocity = np.zeros((len(position), 3))
    velocity[len(fluid_pos):len(fluid_pos) + len(layer_pos)] = layer_vel
    wall_velocity = np.zeros((len(position), 3))
    wall_velocity[len(position) - len(upper):, 0] = plate_velocity
    wall_velocity[len(fluid_pos):len(fluid_pos) + len(layer_pos)] = layer_vel
    particles = ParticleArrays(position=position, kind=kind, volume=dx * dx, velocity=velocity,
                               wall_velocity=wall_velocity)
    spec.check(position, kind, numerics.support_radius)
    margin = (n_layers + 4) * dx
    extent = (np.array([-margin, -margin, 0.0]), np.array([n_along * dx + margin, gap + margin, 0.0]))
    info = {
        "case": name, "gap": gap, "length": n_along * dx, "n_across": n_across, "n_along": n_along, "dx": dx,
        "wall_layers": n_layers, "open_layers": n_layers, "kinematic_viscosity": kinematic_viscosity,
        "body_force": body_force, "plate_velocity": plate_velocity,
        "inlet": ports[0].velocity.description if ports[0].velocity is not None else "from fluid",
        "inlet_pressure": inlet_pressure, "outlet_pressure": outlet_pressure,
    }
    return Case(name=name, particles=particles, params=params, extent=extent,
                probe_x=0.5 * n_along * dx if probe_x is None else probe_x, probe_y=ys.copy(), exact=exact_velocity,
                info=info, open_boundaries=spec, capacity=len(position) + spec.extra_capacity())


def poiseuille_open(n_across: int = 40, gap: float = 1.0e-3, length: float = 1.0e-3, body_force: float = 2.0e-4,
                    viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER, scheme: str = "default",
                    **kwargs) -> Case:
    """Start-up Poiseuille flow (Morris et al.'s parameters) in a channel with open entry/exit
    layers instead of periodic ends, driven by the body force; the probe line is x = 0.5 mm (the
    middle of the 1 mm channel). Exact: Morris et al.'s series.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: channel length between the layers [m], > 0 (a whole number of dx)
        body_force: driving acceleration along x [m/s^2], >= 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    nu = FluidParams(density=density, viscosity=viscosity).kinematic_viscosity  # checked before use
    return open_channel("poiseuille-open", n_across, gap, length, viscosity=viscosity, density=density,
                        body_force=body_force, scheme=scheme, probe_x=min(0.5e-3, 0.5 * length),
                        exact_velocity=lambda y, t: exact.poiseuille_velocity(y, t, body_force, nu, gap), **kwargs)


def couette_open(n_across: int = 40, gap: float = 1.0e-3, length: float = 1.0e-3, plate_velocity: float = 2.5e-5,
                 viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER, scheme: str = "default",
                 **kwargs) -> Case:
    """Start-up Couette flow in a channel with open entry/exit layers instead of periodic ends:
    the upper plate moves at plate_velocity from t = 0. Exact: Morris et al.'s series.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: channel length between the layers [m], > 0 (a whole number of dx)
        plate_velocity: velocity of the upper plate [m/s], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("plate_velocity", plate_velocity)
    nu = FluidParams(density=density, viscosity=viscosity).kinematic_viscosity  # checked before use
    return open_channel("couette-open", n_across, gap, length, viscosity=viscosity, density=density,
                        plate_velocity=plate_velocity, scheme=scheme, probe_x=min(0.5e-3, 0.5 * length),
                        exact_velocity=lambda y, t: exact.couette_velocity(y, t, plate_velocity, nu, gap), **kwargs)


def parallel_plate(gradient: float, n_across: int = 40, aperture: float = 1.0e-3, length: float = 5.0e-3,
                   density: float = exact.RHO_WATER, viscosity: float = exact.MU_WATER, g: float = exact.G,
                   driving: str = "body-force", inlet_profile=None, scheme: str = "default", **kwargs) -> Case:
    """The parallel-plate model of section 4.2: 5 mm x 1 mm, water, hydraulic gradient dh/dx.

    dx = aperture / n_across (0.025 mm at 40 across), h = 1.1 dx; c0 from Morris's criteria with
    the cubic-law peak velocity 1.5 v (eq. 16) as the velocity scale. Probe: x = length / 2.
    """
    if driving not in DRIVINGS:
        raise ParameterError(f"driving must be one of {', '.join(DRIVINGS)}; got {driving!r}")
    if not (isinstance(gradient, (int, float)) and math.isfinite(gradient)):
        raise ParameterError(f"hydraulic gradient must be a finite number, got {gradient!r}")
    if gradient < 0:
        raise ParameterError(f"hydraulic gradient must be >= 0 (head drop along +x), got {gradient!r}")
    nu = FluidParams(density=density, viscosity=viscosity).kinematic_viscosity  # checked before use
    v_mean = exact.cubic_law_mean_velocity(aperture, gradient, density, viscosity, g)
    force = exact.body_force_for_gradient(gradient, g)
    scale = 1.5 * v_mean if v_mean > 0 else None
    dx = aperture / n_across
    if driving == "body-force":
        kw = dict(body_force=force, inlet_pressure=0.0, outlet_pressure=0.0)
    elif driving == "pressure":
        # imposed over the fluid plus half a layer depth at each end (measured at 10 and 20 across:
        # L alone gives -9%, L + depth (the layers' centres) +10%, L + depth/2 0.2% and 1.2%)
        layers = NumericsParams(dx=dx, **{k: kwargs[k] for k in ("h_factor", "kernel") if k in kwargs}).wall_layers
        dp = density * g * gradient * (length + 0.5 * layers * dx)
        kw = dict(body_force=0.0, inlet_pressure=dp, outlet_pressure=0.0)
    else:
        profile = InletProfile.poiseuille(mean_velocity=v_mean) if inlet_profile is None else inlet_profile
        kw = dict(body_force=0.0, inlet_profile=profile, inlet_pressure=None, outlet_pressure=0.0)
    if gradient == 0 and driving != "velocity":
        raise ParameterError("hydraulic gradient is zero and nothing else drives the flow (no inlet velocity): "
                             "give --gradient > 0")
    case = open_channel("parallel-plate", n_across, aperture, length, viscosity=viscosity, density=density,
                        velocity_scale=scale, force_scale=force, scheme=scheme, probe_x=0.5 * length, **kw, **kwargs)
    case.info.update(gradient=gradient, driving=driving, mean_velocity_cubic_law=v_mean, g=g,
                     reynolds=exact.reynolds_number(v_mean, aperture, nu))
    return case
