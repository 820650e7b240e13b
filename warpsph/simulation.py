"""``Simulation``: a case's particles on a device, its solver, and what users read back."""

from __future__ import annotations


import numpy as np
import warp as wp

from . import builder
from .case import Case
from .errors import ParameterError
from .kernels import probes
from .kinds import FLUID, INACTIVE
from .solver import Solver


def check_device(device: str) -> str:
    """The device name if Warp knows it, else a ParameterError naming what exists."""
    wp.init()
    names = [str(d) for d in wp.get_devices()]
    aliases = {"cuda"} if any(n.startswith("cuda") for n in names) else set()
    if device not in names and device not in aliases:
        raise ParameterError(f"unknown device {device!r}; available: {', '.join(names)}")
    return device


class Simulation:
    """Runs one case.

    device: "cpu" or "cuda[:N]"; threads: CPU threads for chunked launches;
    capacity: particle slots (None: exactly the case's particles; open boundaries need more);
    pair_lists: "full", "half" or "auto" (None: ``WARPSPH_PAIR_LISTS`` or auto: half on the CPU
    where the scheme has a half-list pass; ``warpsph.launcher.resolve_pair_lists``).
    """

    def __init__(self, case: Case, device: str = "cpu", threads: int | None = None,
                 capacity: int | None = None, profile: bool = False, pair_lists: str | None = None):
        self.case = case
        self.params = case.params
        self.device = check_device(device)
        if capacity is None:
            capacity = case.capacity  # open-boundary cases ask for spare slots
        self.model, self.state = builder.build(case.particles, case.params, self.device, capacity)
        self.solver = Solver(self.model, self.state, case.params, case.extent, threads=threads, profile=profile,
                             pair_lists=pair_lists)
        #: open-boundary runtime (warpsph.boundaries) when the case has entry/exit layers
        spec = case.open_boundaries
        self.boundaries = spec.attach(self.solver) if spec is not None else None

    # -- running --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.state.time

    @property
    def steps(self) -> int:
        return self.state.step

    @property
    def n_particles(self) -> int:
        return int(np.count_nonzero(self.state.kind.numpy() != INACTIVE))

    def step(self, dt_max: float | None = None) -> float:
        return self.solver.step(dt_max)

    def advance_to(self, t_end: float, callback=None, check_every: int = 200) -> None:
        """Step until ``time`` reaches ``t_end`` [s], shortening the last step to land on it.
        ``callback(sim)`` runs after each step; every ``check_every`` steps the state is
        checked for NaN/Inf (the check costs a readback)."""
        if not t_end > self.time - 1e-15:
            raise ParameterError(f"end time {t_end!r} s is before the current time {self.time!r} s")
        while self.time < t_end * (1.0 - 1e-12):
            self.solver.step(t_end - self.time)
            if callback is not None:
                callback(self)
            if check_every and self.steps % check_every == 0:
                self.check_finite()
        self.check_finite()

    def check_finite(self) -> None:
        """Raise InstabilityError naming the particle, place, time and likely cause when the
        state is no longer sound (:mod:`warpsph.guard`, default settings)."""
        from .guard import GuardSettings, check_state

        check_state(self, GuardSettings())

    # -- checkpoints ----------------------------------------------------------------------
    def checkpoint_state(self) -> tuple[dict, dict]:
        """(arrays, meta): everything a step reads, so that :meth:`restore_state` on a fresh
        Simulation of the same case continues bit for bit (``Solver.checkpoint_state``: the
        state, the model, the solver's build snapshot and each boundary's state); meta: plain
        JSON types, with the device."""
        arrays, meta = self.solver.checkpoint_state()
        meta["device"] = str(self.device)
        return arrays, meta

    def restore_state(self, arrays: dict, meta: dict) -> None:
        """Put :meth:`checkpoint_state` output back (this Simulation must be freshly built
        from the same case)."""
        self.solver.restore_state(arrays, meta)

    # -- reading back ---------------------------------------------------------------------
    def sample_velocity(self, points) -> tuple[np.ndarray, np.ndarray]:
        """SPH velocity (M, 3) [m/s] at points (M, 2|3) [m] and the kernel weight (M,) there."""
        pts = np.asarray(points, dtype=np.float64)
        if pts.shape[1] == 2:
            pts = np.column_stack([pts, np.zeros(len(pts))])
        ctx = self.solver.context
        vec3 = wp.types.vector(3, ctx.config.scalar)
        points_wp = wp.array(pts, dtype=vec3, device=self.device)
        velocity = wp.zeros(len(pts), dtype=vec3, device=self.device)
        weight = wp.zeros(len(pts), dtype=ctx.config.scalar, device=self.device)
        self.solver.ensure_grid()
        self.solver.update_wall_velocities()
        probes.sample_velocity(ctx, points_wp, velocity, weight)
        return velocity.numpy().astype(np.float64), weight.numpy().astype(np.float64)

    def profile(self, x: float | None = None, y=None) -> tuple[np.ndarray, np.ndarray]:
        """(y, u_x(y)) on the line x (default: the case's probe line) [m], [m/s]; for a case with
        ``probe_points`` (3D) and no x, y given: (the coordinate across the flow, u_x) there."""
        if x is None and y is None and self.case.probe_points is not None:
            u, _ = self.sample_velocity(self.case.probe_points)
            return np.asarray(self.case.probe_y, dtype=np.float64), u[:, 0]
        x = self.case.probe_x if x is None else x
        y = self.case.probe_y if y is None else np.asarray(y, dtype=np.float64)
        u, _ = self.sample_velocity(np.column_stack([np.full(len(y), x), y]))
        return y, u[:, 0]

    def frame(self) -> dict:
        """The state as plain numpy for the writers: time, position, velocity, density, pressure,
        kind and the persistent particle id."""
        s = self.state
        return {
            "time": self.time,
            "position": s.x.numpy().astype(np.float64),
            "velocity": s.v.numpy().astype(np.float64),
            "density": self.params.fluid.density + s.drho.numpy().astype(np.float64),
            "pressure": s.pressure.numpy().astype(np.float64),
            "kind": s.kind.numpy().astype(np.int32),
            "id": s.id.numpy().astype(np.int64),
        }

    def flow_rate(self, axis: int = 0) -> float:
        """Q = sum_fluid (m / rho) u_axis / L_axis [m^3/s] (2D: per unit depth, [m^2/s]): the volume
        flux through a cross-section averaged over the box's period L_axis along ``axis``, which
        must be periodic (in a periodic box the particles' mean flux needs no probe)."""
        periodic = self.params.periodic[axis]
        if periodic is None:
            raise ParameterError(f"flow_rate: the box is not periodic along axis {axis}")
        s = self.state
        fluid = s.kind.numpy() == FLUID
        rho = self.params.fluid.density + s.drho.numpy()[fluid].astype(np.float64)
        volume = self.model.mass.numpy()[fluid].astype(np.float64) / rho
        return float(np.sum(volume * s.v.numpy()[fluid, axis].astype(np.float64)) / periodic[1])

    def fluid_count(self) -> int:
        return int(np.count_nonzero(self.state.kind.numpy() == FLUID))

    def close(self) -> None:
        self.solver.close()


