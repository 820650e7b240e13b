"""Open boundaries on the host: ports (segments with a flow direction), inlet profiles, the
checks of a set-up; the runtime that runs them is ``open_runtime.py``.

Usage::

    ports = [OpenPort("in", "inlet", (0, 0), (0, gap), (1, 0), velocity=InletProfile.poiseuille(mean_velocity=1e-3)),
             OpenPort("out", "outlet", (L, 0), (L, gap), (1, 0), pressure=0.0)]
    spec = OpenBoundaries(ports, dx, n_layers)
    particles = spec.layer_particles()          # entry/exit particles to add to a case
    runtime = spec.attach(solver)                # an OpenBoundaryRuntime in the solver's step

Conventions: ``direction`` is the unit flow direction, normal to the segment: into the domain
at an inlet, out of it at an outlet (as ``geometry.Port``). A port's ``velocity`` is an
:class:`InletProfile` (prescribed, inlets only) or None (taken from the neighbouring fluid);
``pressure`` [Pa] is a prescribed pressure for the layer or None (density taken from the
neighbouring fluid, a zero-gradient condition).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..kinds import ENTRY, EXIT, FLUID, WALL

if TYPE_CHECKING:
    from .open_runtime import OpenBoundaryRuntime

TABLE_SIZE = 129


class InletProfile:
    """Speed along an inlet's direction as a function of the lateral coordinate.

    ``values(n)`` gives the speeds [m/s] at n equally spaced nodes from p0 to p1. Build with
    :meth:`uniform`, :meth:`poiseuille` (the cubic-law parabola for a mean velocity or a flow
    rate per unit depth), :meth:`from_callable` (f(s) with s in [0, 1] from p0 to p1, or
    f(t) with t in metres if ``metres=True``) or :meth:`from_array` (samples spread evenly
    from p0 to p1, linearly interpolated).
    """

    def __init__(self, kind: str, func, description: str, mean_velocity: float | None = None):
        self.kind = kind
        self._func = func
        self.description = description
        self.mean_velocity = mean_velocity

    def values(self, n: int, width: float) -> np.ndarray:
        s = np.linspace(0.0, 1.0, n)
        out = np.asarray(self._func(s, width), dtype=np.float64).reshape(-1)
        if out.size == 1:
            out = np.full(n, float(out[0]))
        if out.shape != (n,):
            raise ParameterError(f"inlet profile {self.description} gave {out.shape} values for {n} nodes")
        return out

    def check(self, n: int = TABLE_SIZE, width: float = 1.0, name: str = "inlet") -> np.ndarray:
        vals = self.values(n, width)
        if not np.isfinite(vals).all():
            i = int(np.flatnonzero(~np.isfinite(vals))[0])
            raise ParameterError(f"{name}: inlet profile {self.description} is not finite (NaN/Inf) at "
                                 f"lateral position s = {i / (n - 1):.3g} of the segment")
        if (vals < 0).any():
            i = int(np.flatnonzero(vals < 0)[0])
            raise ParameterError(f"{name}: inlet profile {self.description} is negative ({vals[i]:.3g} m/s at "
                                 f"s = {i / (n - 1):.3g}); an inlet's speed along its direction must be >= 0 "
                                 f"(flip the port or make it an outlet)")
        return vals

    @classmethod
    def uniform(cls, speed: float) -> "InletProfile":
        return cls("uniform", lambda s, w: np.full_like(s, float(speed)), f"uniform({speed!r})", float(speed))

    @classmethod
    def poiseuille(cls, mean_velocity: float | None = None, flow_rate: float | None = None) -> "InletProfile":
        """u(s) = 6 U s (1 - s): the fully developed parabola with mean U (or U = q / width)."""
        if (mean_velocity is None) == (flow_rate is None):
            raise ParameterError("InletProfile.poiseuille: give mean_velocity or flow_rate (one of them)")
        if mean_velocity is not None:
            return cls("poiseuille", lambda s, w: 6.0 * float(mean_velocity) * s * (1.0 - s),
                       f"poiseuille(mean_velocity={mean_velocity!r})", float(mean_velocity))
        return cls("poiseuille", lambda s, w: 6.0 * float(flow_rate) / w * s * (1.0 - s),
                   f"poiseuille(flow_rate={flow_rate!r})", None)

    @classmethod
    def from_callable(cls, func, metres: bool = False) -> "InletProfile":
        if metres:
            return cls("callable", lambda s, w: func(s * w), f"callable {getattr(func, '__name__', func)!r}")
        return cls("callable", lambda s, w: func(s), f"callable {getattr(func, '__name__', func)!r}")

    @classmethod
    def from_array(cls, values) -> "InletProfile":
        arr = np.asarray(values, dtype=np.float64).reshape(-1)
        if arr.size < 1:
            raise ParameterError("InletProfile.from_array: empty array")
        if arr.size == 1:
            return cls("array", lambda s, w: np.full_like(s, arr[0]), "array of 1 value")
        nodes = np.linspace(0.0, 1.0, arr.size)
        return cls("array", lambda s, w: np.interp(s, nodes, arr), f"array of {arr.size} values")

    @classmethod
    def coerce(cls, value) -> "InletProfile | None":
        if value is None or isinstance(value, InletProfile):
            return value
        if isinstance(value, (int, float)):
            return cls.uniform(float(value))
        if callable(value):
            return cls.from_callable(value)
        return cls.from_array(value)


@dataclass
class OpenPort:
    """An inlet or outlet segment with a flow direction (see the module docstring).

    velocity: InletProfile (or a number, callable, array) for a prescribed inlet; None: from
    the neighbouring fluid. pressure: prescribed layer pressure [Pa] or None (from the fluid).
    layers: entry/exit layers (None: the OpenBoundaries' n_layers).
    """

    name: str
    kind: str
    p0: tuple
    p1: tuple
    direction: tuple
    velocity: object = None
    pressure: float | None = None
    layers: int | None = None

    def __post_init__(self):
        if self.kind not in ("inlet", "outlet"):
            raise ParameterError(f"port {self.name!r}: kind must be 'inlet' or 'outlet', got {self.kind!r}")
        self.p0 = _xy(self.p0, f"port {self.name!r} p0")
        self.p1 = _xy(self.p1, f"port {self.name!r} p1")
        d = _xy(self.direction, f"port {self.name!r} direction")
        seg = self.p1 - self.p0
        width = float(np.linalg.norm(seg))
        if not width > 0:
            raise ParameterError(f"port {self.name!r}: p0 and p1 coincide")
        nd = float(np.linalg.norm(d))
        if not nd > 0:
            raise ParameterError(f"port {self.name!r}: direction is zero")
        d = d / nd
        if abs(float(np.dot(d, seg / width))) > 1e-6:
            raise ParameterError(f"port {self.name!r}: direction {d.tolist()} must be normal to the segment")
        self.direction = d
        self.velocity = InletProfile.coerce(self.velocity)
        if self.velocity is not None and self.kind == "outlet":
            raise ParameterError(f"port {self.name!r}: an outlet's velocity comes from the fluid; "
                                 f"give a velocity profile only to inlets")
        if self.pressure is not None and not math.isfinite(float(self.pressure)):
            raise ParameterError(f"port {self.name!r}: pressure must be finite, got {self.pressure!r}")
        if self.velocity is not None:
            self.velocity.check(name=f"inlet {self.name!r}", width=self.width)

    @classmethod
    def from_port(cls, port, velocity=None, pressure=None) -> "OpenPort":
        """From any object with name, kind, p0, p1, direction (e.g. ``geometry.Port``)."""
        layers = getattr(port, "layers", None)
        return cls(port.name, port.kind, tuple(port.p0), tuple(port.p1), tuple(port.direction), velocity, pressure,
                   layers if isinstance(layers, int) else None)

    @property
    def width(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))

    @property
    def tangent(self) -> np.ndarray:
        return (self.p1 - self.p0) / self.width

    def coords(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(s, t) of points (N, 2|3): distance along the flow and lateral position [m]."""
        p = np.asarray(points, dtype=np.float64)[:, :2] - self.p0
        return p @ self.direction, p @ self.tangent


def _xy(value, name) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64).reshape(-1)
    if arr.size == 3:
        arr = arr[:2]
    if arr.size != 2 or not np.isfinite(arr).all():
        raise ParameterError(f"{name} must be 2 finite numbers, got {value!r}")
    return arr


@dataclass
class OpenBoundaries:
    """The set of ports of a case, with the layer spacing.

    dx: layer spacing [m]; n_layers: layers per port (ceil(support/dx) so a particle next
    to a port has a full support); sample_depth: how far inside the domain the neighbouring
    fluid is sampled for from-fluid layers [m] (None: dx).
    wall_density: "fluid" (default): every wall dummy takes the Shepard-averaged density of
    its non-wall neighbours before each evaluation (see ``set_port_wall_density``); "ports":
    only the dummies alongside the layers do, the others integrate continuity (eq. 8).
    volume_correction: after each step, rescale the fluid's densities so that the particles'
    volume in the domain stays the one at attach (``kernels/open_volume.py``); False: the
    continuity equation's densities as they are (its bias in non-parallel flow then leaves
    through the ports as an outflow above the inflow: docs/open_boundaries.md).
    volume_relaxation_time: how fast the correction relaxes [s] (0: fully every step; None:
    the sound's travel time between the farthest ports).
    inflow_ramp_time: the prescribed inlet velocities rise from zero as (1 - cos(pi t / T)) / 2
    over this time T [s] (0: at once, the paper's impulsive start). An impulsive inflow sends
    an acoustic transient of |drho| / rho0 ~ u / c0 through the fluid, which at the paper's dx
    in an intersection at Re 10 passed the guard's 5 % (docs/open_boundaries.md); a ramp over a
    few sound crossings of the domain avoids it and leaves the steady state the same.
    """

    ports: list
    dx: float
    n_layers: int
    sample_depth: float | None = None
    table_size: int = TABLE_SIZE
    wall_density: str = "fluid"
    volume_correction: bool = True
    volume_relaxation_time: float | None = None
    inflow_ramp_time: float = 0.0

    def __post_init__(self):
        self.ports = [p if isinstance(p, OpenPort) else OpenPort.from_port(p) for p in self.ports]
        if not self.ports:
            raise ParameterError("OpenBoundaries needs at least one port")
        names = [p.name for p in self.ports]
        if len(set(names)) != len(names):
            raise ParameterError(f"port names must be unique, got {names}")
        if not any(p.kind == "outlet" for p in self.ports) or not any(p.kind == "inlet" for p in self.ports):
            raise ParameterError("open boundaries need at least one inlet and one outlet")
        if self.wall_density not in ("fluid", "ports"):
            raise ParameterError(f"wall_density must be 'fluid' or 'ports', got {self.wall_density!r}")
        tau = self.volume_relaxation_time
        if tau is not None and not (isinstance(tau, (int, float)) and math.isfinite(tau) and tau >= 0):
            raise ParameterError(f"volume_relaxation_time must be >= 0 [s] or None, got {tau!r}")
        ramp = self.inflow_ramp_time
        if isinstance(ramp, bool) or not (isinstance(ramp, (int, float)) and math.isfinite(ramp) and ramp >= 0):
            raise ParameterError(f"inflow_ramp_time must be a time >= 0 [s] (0: no ramp), got {ramp!r}")
        if not (isinstance(self.n_layers, int) and self.n_layers >= 1):
            raise ParameterError(f"n_layers must be a positive integer, got {self.n_layers!r}")

    def layers_of(self, port: OpenPort) -> int:
        return self.n_layers if port.layers is None else int(port.layers)

    def depth(self, port: OpenPort) -> float:
        return self.layers_of(port) * self.dx

    # -- initial particles ----------------------------------------------------------------
    def layer_positions(self, port: OpenPort) -> np.ndarray:
        """Layer particles of one port: rows at (k + 1/2) dx beyond the segment, lateral
        positions at (j + 1/2) dx from p0 (the segment must be a whole number of dx wide)."""
        n_lat = max(1, round(port.width / self.dx))
        t = (np.arange(n_lat) + 0.5) * port.width / n_lat
        s = (np.arange(self.layers_of(port)) + 0.5) * self.dx
        sign = -1.0 if port.kind == "inlet" else 1.0
        ss, tt = np.meshgrid(sign * s, t, indexing="ij")
        return port.p0 + ss.reshape(-1, 1) * port.direction + tt.reshape(-1, 1) * port.tangent

    def layer_particles(self):
        """(positions (M, 2), kinds (M,), velocities (M, 3)) of every port's layers."""
        pos, kinds, vel = [], [], []
        for port in self.ports:
            p = self.layer_positions(port)
            pos.append(p)
            kinds.append(np.full(len(p), ENTRY if port.kind == "inlet" else EXIT, dtype=np.int32))
            v = np.zeros((len(p), 3))
            if port.velocity is not None:
                _, t = port.coords(p)
                vals = port.velocity.values(self.table_size, port.width)
                speed = np.interp(t / port.width, np.linspace(0, 1, self.table_size), vals)
                v[:, :2] = speed[:, None] * port.direction
            vel.append(v)
        return np.vstack(pos), np.concatenate(kinds), np.vstack(vel)

    def inflow_scale(self, t: float) -> float:
        """The factor of the prescribed inlet velocities at time ``t`` [s] (the ramp above)."""
        T = float(self.inflow_ramp_time)
        if T <= 0.0 or t >= T:
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / T))

    def extra_capacity(self) -> int:
        """Slots beyond the initial particles: one layer stack per inlet and two rows per outlet
        (creations can run ahead of removals by about this much)."""
        extra = 0
        for port in self.ports:
            n_lat = max(1, round(port.width / self.dx))
            extra += n_lat * (self.layers_of(port) if port.kind == "inlet" else 2)
        return extra + 16

    # -- checks ---------------------------------------------------------------------------
    def check(self, positions, kinds, support: float) -> None:
        """Bad set-ups, before the run: entry layers overlapping walls, an outlet no fluid can reach."""
        pos = np.asarray(positions, dtype=np.float64)[:, :2]
        kinds = np.asarray(kinds)
        walls, fluid = pos[kinds == WALL], pos[kinds == FLUID]
        for port in self.ports:
            depth = self.depth(port)
            tol = 1e-6 * port.width
            if len(walls):
                s, t = port.coords(walls)
                inside = (t > tol) & (t < port.width - tol)
                layer = (s > -depth + tol) & (s < 0 - tol) if port.kind == "inlet" else (s > tol) & (s < depth - tol)
                if (inside & layer).any():
                    i = int(np.flatnonzero(inside & layer)[0])
                    raise ParameterError(
                        f"{port.kind} {port.name!r}: its {self.layers_of(port)} layers ({depth:.4g} m deep) overlap "
                        f"wall particles (e.g. at {walls[i].tolist()}); move the port or shorten the walls")
            if port.kind == "outlet":
                ok = False
                if len(fluid):
                    s, t = port.coords(fluid)
                    ok = bool(((s < 0) & (s > -support) & (t >= -tol) & (t <= port.width + tol)).any())
                if not ok:
                    raise ParameterError(
                        f"outlet {port.name!r}: no fluid particle within the support ({support:.4g} m) upstream of "
                        f"the segment {port.p0.tolist()}-{port.p1.tolist()} (direction {port.direction.tolist()}); "
                        f"no fluid can reach it")

    # -- running --------------------------------------------------------------------------
    def attach(self, solver) -> "OpenBoundaryRuntime":
        """The runtime of these ports on ``solver``, added to its step (``Solver.add_boundary``)."""
        from .open_runtime import OpenBoundaryRuntime

        runtime = OpenBoundaryRuntime(self, solver.context)
        solver.add_boundary(runtime)
        return runtime


def check_driving(body_force, ports, plate_velocity: float = 0.0) -> None:
    """ParameterError when nothing drives the flow (zero gradient, no inlet velocity, no
    pressure difference, no moving wall)."""
    force = math.sqrt(sum(float(c) ** 2 for c in body_force))
    inflow = any(p.velocity is not None and np.any(p.velocity.values(TABLE_SIZE, p.width) > 0) for p in ports)
    pressures = {float(p.pressure) for p in ports if p.pressure is not None}
    if force == 0.0 and not inflow and len(pressures) < 2 and plate_velocity == 0.0:
        raise ParameterError(
            "nothing drives the flow: the hydraulic gradient (body force) is zero, no inlet prescribes a "
            "velocity, the ports prescribe no pressure difference and no wall moves")


__all__ = ["InletProfile", "OpenPort", "OpenBoundaries", "check_driving", "TABLE_SIZE"]
