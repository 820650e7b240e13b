"""A ``geometry.FlowDomain`` as a warpsph :class:`~warpsph.case.Case` (:func:`case_from_domain`):

* particles: FLUID (the fluid fill: lattice, plus wall-following rows next to curved or
  oblique walls), WALL (the dummy layers, wall velocity zero), ENTRY (the layers upstream of
  each inlet, moving at the inlet profile, which is also their prescribed ``wall_velocity``)
  and EXIT (the layers downstream of each outlet, at rest); masses rho0 times the geometry's
  volumes (dx^2 on the lattice and for dummies; the fluid volumes sum to the domain's area);
* ``case.open_boundaries``: an :class:`~warpsph.boundaries.OpenBoundaries` holding one
  :class:`~warpsph.boundaries.OpenPort` per geometry port (same name, segment, direction),
  ``case.capacity``: the slots the runtime needs, ``case.domain``: the FlowDomain;
* ``case.info["ports"]``: plain-type port descriptions, ``case.info["sections"]``: the
  cross-sections the studies integrate the flow rate over (``runner.flow_monitor``).

Driving (``driving``):

* ``"body-force"``: the hydraulic gradient J as the body force g J along ``flow_axis``; every
  port takes its velocity from the neighbouring fluid and holds p = 0, so the flow rate is
  the solver's answer (compare it with the cubic law).
* ``"velocity"``: each inlet carries a prescribed profile (``profile``: "poiseuille", the
  fully developed parabola, or "uniform") with the mean velocity ``inlet_velocity`` (a
  number for every inlet, or a dict port name -> mean velocity [m/s]); outlets hold p = 0 and
  take their velocity from the fluid. The flow rate is then given: compare the pressure drop
  (the hydraulic aperture it implies) and the split between outlets.

Units are SI. Water by default: ``density`` rho0 = 1000 kg/m^3, the dynamic ``viscosity``
mu = 1e-3 Pa s (as in ``FluidParams``).
"""

from __future__ import annotations

import math

import numpy as np

from geometry import GeometryError

from .. import exact
from ..boundaries import InletProfile, OpenBoundaries, OpenPort, check_driving
from ..builder import ParticleArrays
from ..case import Case
from ..cost import check_fits, lattice_particles
from ..errors import ParameterError, require_choice
from ..kinds import ENTRY, EXIT, FLUID, WALL
from ..params import FlowScales, FluidParams, NumericsParams, morris_sound_speed
from ..resolved import resolve

DRIVINGS = ("body-force", "velocity")
PROFILES = ("poiseuille", "uniform")


class FractureCaseError(ParameterError, GeometryError):
    """A fracture geometry that cannot be built; the message names the part and the place (x, y)."""


def from_geometry(build, *args, **kwargs):
    """``build(*args, **kwargs)`` of geometry; its GeometryError as a FractureCaseError (a
    ParameterError too: the command line answers it with its message and exit 2)."""
    try:
        return build(*args, **kwargs)
    except GeometryError as exc:
        if isinstance(exc, ParameterError):
            raise
        raise FractureCaseError(str(exc)) from exc


def check_size(name: str, area: float, perimeter: float, numerics) -> None:
    """Refuse, before the geometry allocates anything, a spacing whose particles would not fit
    in memory (area and wall length of the domain [m^2], [m])."""
    check_fits(f"{name} at dx = {numerics.dx:.3g} m",
               lattice_particles(area, perimeter, numerics.dx, numerics.wall_layers), numerics)


def check_choices(driving: str, profile: str, drivings=DRIVINGS) -> None:
    require_choice("driving", driving, drivings)
    require_choice("profile", profile, PROFILES)


def kernel_reach(numerics: NumericsParams) -> dict:
    """The geometry's layer count and the support radius [dx] its coverage check fills: the kernel's."""
    return {"n_layers": numerics.wall_layers, "support_dx": numerics.support_radius / numerics.dx}


def _inlet_means(domain, inlet_velocity) -> dict:
    names = [p.name for p in domain.inlets]
    if isinstance(inlet_velocity, dict):
        unknown = set(inlet_velocity) - set(names)
        if unknown:
            raise ParameterError(f"inlet_velocity names unknown inlets {sorted(unknown)} (inlets: {names})")
        missing = [n for n in names if n not in inlet_velocity]
        if missing:
            raise ParameterError(f"inlet_velocity gives no velocity for inlets {missing}")
        means = {n: _velocity(f"inlet_velocity of inlet '{n}'", inlet_velocity[n]) for n in names}
    else:
        if inlet_velocity is None:
            raise ParameterError("driving 'velocity' needs inlet_velocity (mean inflow velocity [m/s])")
        means = {n: _velocity("inlet_velocity", inlet_velocity) for n in names}
    for n, v in means.items():
        if not (math.isfinite(v) and v >= 0):
            raise ParameterError(f"inlet_velocity of inlet '{n}' must be >= 0 and finite [m/s], got {v!r}")
    if not any(v > 0 for v in means.values()):
        raise ParameterError("inlet_velocity: every inlet velocity is zero; nothing drives the flow")
    return means


def _velocity(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number [m/s] (or a table inlet name -> number), got {value!r}")
    return float(value)


def _profile(kind: str, mean: float) -> InletProfile:
    if kind == "poiseuille":
        return InletProfile.poiseuille(mean_velocity=mean)
    if kind == "uniform":
        return InletProfile.uniform(mean)
    raise ParameterError(f"profile must be one of {', '.join(PROFILES)}; got {kind!r}")


def case_from_domain(
    domain,
    numerics: NumericsParams,
    name: str,
    driving: str = "velocity",
    inlet_velocity=None,
    gradient: float = 0.0,
    flow_axis=(1.0, 0.0),
    profile: str = "poiseuille",
    outlet_pressure: float = 0.0,
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    g: float = exact.G,
    velocity_scale: float | None = None,
    length_scale: float | None = None,
    pressure_scale: float | None = None,
    sections=(),
    info: dict | None = None,
    probe: tuple | None = None,
    inflow_ramp_time: float = 0.0,
) -> Case:
    """A warpsph Case from a checked ``geometry.FlowDomain`` (see the module docstring).

    inflow_ramp_time [s]: driving "velocity" only: the inlet velocities rise smoothly from zero
    over this time (``OpenBoundaries.inflow_ramp_time``; 0: at once).

    probe: (x [m], y (M,) [m]) of the velocity-profile line, or None.
    sections: [(name, p0, p1, normal[, margin])] straight cross-sections [m] the studies integrate
    the flow rate over (normal: the positive flow direction; margin: lateral allowance [m] for
    walls that bulge out within the measuring slab). velocity_scale / length_scale: the
    FlowScales (default: 1.5 x the largest mean port velocity expected, the narrowest port).
    pressure_scale [Pa]: the largest pressure difference expected (default: rho g J times the
    domain's extent along flow_axis for "body-force"; the cubic law's 12 mu q_in L / e_min^3 with
    L the largest inlet-to-outlet distance for "velocity"). The sound speed is raised above
    Morris et al.'s criteria where needed so that this difference stays a density variation of
    ``density_variation`` (K delta >= pressure_scale): a viscous fracture flow needs a pressure
    drop far above rho V^2, and with c0 from V alone the fluid compresses by tens of per cent.
    """
    if driving not in DRIVINGS:
        raise ParameterError(f"driving must be one of {', '.join(DRIVINGS)}; got {driving!r}")
    if driving != "velocity" and inflow_ramp_time:
        raise ParameterError(f"inflow_ramp_time is for driving 'velocity' (it ramps the inlet velocities); with "
                             f"driving {driving!r} nothing is prescribed at the inlets: drop inflow_ramp_time")
    if driving != "velocity" and inlet_velocity is not None:
        raise ParameterError(f"inlet_velocity is for driving 'velocity'; with driving {driving!r} the flow rate "
                             f"comes from the gradient: drop inlet_velocity or set driving = \"velocity\"")
    fluid = FluidParams(density=density, viscosity=viscosity)
    nu = fluid.kinematic_viscosity
    dx = numerics.dx
    n_layers = numerics.wall_layers
    if domain.n_layers < n_layers:
        raise ParameterError(f"{name}: the domain has {domain.n_layers} wall/port layers, the kernel needs {n_layers}")
    axis = np.asarray(flow_axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    widths = [p.width for p in domain.ports]
    e_min = min(widths) if length_scale is None else float(length_scale)

    means = {}
    if driving == "velocity":
        means = _inlet_means(domain, inlet_velocity)
        body_force = (0.0, 0.0)
        open_ports = [OpenPort.from_port(p, velocity=_profile(profile, means[p.name]) if p.kind == "inlet" else None,
                                         pressure=None if p.kind == "inlet" else float(outlet_pressure))
                      for p in domain.ports]
        q_in = sum(means[p.name] * p.width for p in domain.inlets)
        v_expected = max(max(means.values()), q_in / min(p.width for p in domain.outlets))
        force = 0.0
    else:
        if not (isinstance(gradient, (int, float)) and math.isfinite(gradient) and gradient > 0):
            raise ParameterError(f"driving 'body-force' needs a hydraulic gradient > 0, got {gradient!r}")
        force = exact.body_force_for_gradient(gradient, g)
        body_force = tuple(force * axis)
        open_ports = [OpenPort.from_port(p, velocity=None, pressure=0.0) for p in domain.ports]
        v_expected = exact.cubic_law_flow_rate(max(widths), gradient, density, viscosity, g) / e_min
    check_driving(body_force, open_ports)
    if velocity_scale is None:
        velocity_scale = 1.5 * v_expected
    if pressure_scale is None:
        pressure_scale = _pressure_scale(domain, driving, density * force, axis, viscosity,
                                         q_in if driving == "velocity" else 0.0, e_min)
    scales = FlowScales(velocity=float(velocity_scale), length=float(e_min), body_force=float(force))
    c0_morris = morris_sound_speed(scales, nu, numerics.density_variation)
    c0_pressure = math.sqrt(pressure_scale / (density * numerics.density_variation))
    if c0_pressure > c0_morris:
        fluid = FluidParams(density=density, viscosity=viscosity, sound_speed=c0_pressure)
    params = resolve(fluid, numerics, scales, body_force=body_force)
    spec = OpenBoundaries(open_ports, dx, n_layers, inflow_ramp_time=inflow_ramp_time)

    # particles: fluid, port layers, walls. The port layers are OpenBoundaries' own layout:
    # round(width/dx) columns spread evenly over the segment, each particle's volume
    # dx * width / n_columns, so the layers carry exactly rho0 u width per unit time. (The
    # geometry's layers continue the fluid lattice and leave up to ~1 dx empty beside each
    # wall where the port is not a whole number of dx wide or not lattice-aligned: at
    # a = 1e-4 m and 8 across, 4 columns over 5.9 dx, an inflow deficit of a third.)
    layer_pos, layer_kind, layer_vel = spec.layer_particles()
    layer_volume = [np.full(len(spec.layer_positions(op)), dx * op.width / max(1, round(op.width / dx)))
                    for op in open_ports]
    n_fluid, n_wall = len(domain.fluid), len(domain.walls)
    pos = [domain.fluid.points, layer_pos, domain.walls.points]
    kind = [np.full(n_fluid, FLUID), layer_kind, np.full(n_wall, WALL)]
    vel = [np.zeros((n_fluid, 3)), layer_vel, np.zeros((n_wall, 3))]
    vols = [domain.fluid.volume, *layer_volume, domain.walls.volume]
    position, kinds, velocity = np.vstack(pos), np.concatenate(kind), np.vstack(vel)
    wall_velocity = np.where((kinds == ENTRY)[:, None], velocity, 0.0)
    volume = np.concatenate(vols)
    particles = ParticleArrays(position=position, kind=kinds, volume=volume, velocity=velocity,
                               wall_velocity=wall_velocity)
    spec.check(position, kinds, params.support_radius)
    lo, hi = domain.bounds
    margin = (n_layers + 4) * dx
    extent = (np.array([lo[0] - margin, lo[1] - margin, 0.0]), np.array([hi[0] + margin, hi[1] + margin, 0.0]))
    ports_info = []
    for port, op in zip(domain.ports, open_ports):
        ports_info.append({
            "name": port.name, "kind": port.kind, "p0": port.p0.tolist(), "p1": port.p1.tolist(),
            "direction": port.direction.tolist(), "width": port.width,
            "layers": int(spec.layers_of(op) * max(1, round(op.width / dx))),
            "velocity": op.velocity.description if op.velocity is not None else "from fluid",
            "mean_velocity": means.get(port.name), "pressure": op.pressure,
        })
    full_info = {
        "case": name, "domain": domain.name, "dx": dx, "wall_layers": n_layers, "open_layers": n_layers,
        "driving": driving, "pressure_scale": pressure_scale, "sound_speed": params.sound_speed,
        "sound_speed_morris": c0_morris, "gradient": gradient if driving == "body-force" else None,
        "flow_axis": axis.tolist(), "density": density, "kinematic_viscosity": nu, "g": g,
        "profile": profile if driving == "velocity" else None,
        "n_fluid": len(domain.fluid), "n_wall": len(domain.walls),
        "n_entry": int(np.count_nonzero(kinds == ENTRY)), "n_exit": int(np.count_nonzero(kinds == EXIT)),
        "ports": ports_info,
        "sections": [{"name": s[0], "p0": list(map(float, s[1])), "p1": list(map(float, s[2])),
                      "normal": list(map(float, s[3])), "margin": float(s[4]) if len(s) > 4 else 0.0,
                      "half_thickness": float(s[5]) if len(s) > 5 and s[5] is not None else None}
                     for s in sections],
    }
    full_info.update(info or {})
    probe_x, probe_y = (None, None) if probe is None else probe
    return Case(name=name, particles=particles, params=params, extent=extent, probe_x=probe_x, probe_y=probe_y,
                info=full_info, open_boundaries=spec, capacity=len(position) + spec.extra_capacity(), domain=domain)


def _pressure_scale(domain, driving, force_density, axis, mu, q_in, e_min) -> float:
    lo, hi = domain.bounds
    if driving == "body-force":
        corners = np.array([[lo[0], lo[1]], [lo[0], hi[1]], [hi[0], lo[1]], [hi[0], hi[1]]])
        return float(force_density * np.ptp(corners @ axis))
    dist = max(float(np.linalg.norm(i.centre - o.centre)) for i in domain.inlets for o in domain.outlets)
    return 12.0 * mu * q_in * dist / e_min ** 3
