"""The open boundaries of one solver: the device arrays of their ports and free slots, and
their part in the step (the boundary protocol, ``protocol.py``).

Before each rate evaluation (stage launches, captured in CUDA graphs): the entry/exit
layers' velocity and density, then the density of the wall dummies
(``kernels/open_layers.py``). After each step (host): kind transitions and creations
(``kernels/open_transitions.py``), one readback of five counters, ``request_rebuild()`` when
particles were created, CapacityError when a creation found no free slot; then, with
``spec.volume_correction``, the fluid's densities rescaled so that its weighted volume stays
the one at attach (``kernels/open_volume.py``: one more launch, one fp64 readback).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from ..errors import CapacityError, ParameterError
from ..kernels import open_layers, open_transitions, open_volume, ports as ports_kernels
from ..kinds import ENTRY, EXIT, FLUID, INACTIVE, WALL
from .open import OpenBoundaries
from .protocol import Boundary

#: the arrays that change during a run (the port arrays are the spec's)
_CHECKPOINTED = ("free_list", "counters", "request_parent", "request_port", "mass_crossed")


class OpenBoundaryRuntime(Boundary):
    """Ports and free slots of ``spec`` on the solver context ``ctx``.

    ``created``, ``removed``: entry particles created and exit particles removed so far;
    ``free_slots``: INACTIVE slots left on the stack (after the last step).
    """

    name = "open"

    def __init__(self, spec: OpenBoundaries, ctx):
        self.spec = spec
        self.ctx = ctx
        resolved, device, scalar = ctx.resolved, ctx.device, ctx.config.scalar
        Ports, Slots, _, _ = ports_kernels.build(scalar)
        vec3 = wp.types.vector(3, scalar)
        kinds = ctx.state.kind.numpy()
        spec.check(ctx.state.x.numpy(), kinds, resolved.support_radius)
        ports = spec.ports
        rho0, K = resolved.fluid.density, resolved.bulk_modulus

        def arr(values, dtype):
            return wp.array(np.asarray(values), dtype=dtype, device=device)

        p = Ports()
        p.count = len(ports)
        p.kind = arr([ports_kernels.INLET if q.kind == "inlet" else ports_kernels.OUTLET for q in ports], wp.int32)
        p.origin = arr([[*q.p0, 0.0] for q in ports], vec3)
        p.direction = arr([[*q.direction, 0.0] for q in ports], vec3)
        p.tangent = arr([[*q.tangent, 0.0] for q in ports], vec3)
        p.length = arr([q.width for q in ports], scalar)
        p.depth = arr([spec.depth(q) for q in ports], scalar)
        p.velocity_mode = arr([ports_kernels.VELOCITY_FROM_FLUID if q.velocity is None
                               else ports_kernels.VELOCITY_PRESCRIBED for q in ports], wp.int32)
        p.density_mode = arr([ports_kernels.DENSITY_FROM_FLUID if q.pressure is None
                              else ports_kernels.DENSITY_PRESCRIBED for q in ports], wp.int32)
        drho = []
        for q in ports:
            if q.pressure is not None and not q.pressure < K:
                raise ParameterError(f"port {q.name!r}: pressure {q.pressure!r} Pa must be below the bulk "
                                     f"modulus {K:.4g} Pa (eq. 7)")
            # p = K drho / (rho0 + drho)
            drho.append(0.0 if q.pressure is None else float(q.pressure) * rho0 / (K - float(q.pressure)))
        p.drho_value = arr(drho, scalar)
        n_tab = spec.table_size
        table = np.zeros(len(ports) * n_tab)
        for b, q in enumerate(ports):
            if q.velocity is not None:
                table[b * n_tab:(b + 1) * n_tab] = q.velocity.check(n_tab, q.width, f"inlet {q.name!r}")
        p.profile = arr(table, scalar)
        #: the factor of the prescribed inlet velocities in the next evaluations (the spec's ramp)
        self.inflow_scale = spec.inflow_scale(ctx.state.time)
        self._inflow_scale = arr([self.inflow_scale], scalar)
        p.inflow_scale = self._inflow_scale
        p.table_size = n_tab
        p.sample_depth = spec.dx if spec.sample_depth is None else spec.sample_depth
        p.layer_dx = spec.dx
        p.all_walls = int(spec.wall_density == "fluid")
        self.ports = p

        free = np.flatnonzero(kinds == INACTIVE).astype(np.int32)
        stack = np.zeros(ctx.capacity, np.int32)
        stack[: len(free)] = free
        counters = np.zeros(ports_kernels.N_COUNTERS, np.int32)
        counters[0] = len(free)
        request_capacity = max(1, int(np.count_nonzero(kinds == ENTRY)))
        slots = Slots()
        slots.free_list = arr(stack, wp.int32)
        slots.counters = arr(counters, wp.int32)
        slots.request_parent = wp.zeros(request_capacity, dtype=wp.int32, device=device)
        slots.request_port = wp.zeros(request_capacity, dtype=wp.int32, device=device)
        slots.request_capacity = request_capacity
        slots.mass_crossed = wp.zeros(len(ports), dtype=scalar, device=device)
        self.slots = slots
        self.initial_active = int(np.count_nonzero((kinds == FLUID) | (kinds == ENTRY) | (kinds == EXIT)))
        self.created = 0
        self.removed = 0
        self.free_slots = len(free)
        self._stage = [open_layers.record_layer_state(ctx, p), open_layers.record_wall_density(ctx, p)]
        self._launch_transitions = open_transitions.record(ctx, p, slots)
        self._volume_total = wp.zeros(1, dtype=wp.float64, device=device)
        self._volume_factor = wp.ones(1, dtype=wp.float64, device=device)
        self._measure_volume, self._rescale_density = open_volume.record(ctx, p, self._volume_total,
                                                                         self._volume_factor)
        #: the weighted volume of the fluid at attach [m^2 per unit depth] (kernels/open_volume.py)
        self.reference_volume = self.weighted_volume()
        #: the last step's density factor (1: nothing to correct)
        self.volume_factor = 1.0
        #: the correction's relaxation time [s]: the spec's, or the time sound takes from the
        #: farthest inlet to the farthest outlet (faster, the correction excited the layers: at
        #: a = 0.1 mm, 10 across, relaxing in one step doubled the inlet flux's noise)
        self.relaxation_time = spec.volume_relaxation_time
        if self.relaxation_time is None:
            centres = [0.5 * (q.p0 + q.p1) for q in ports]
            reach = max(float(np.linalg.norm(a - b)) for a in centres for b in centres)
            self.relaxation_time = reach / resolved.sound_speed

    def weighted_volume(self) -> float:
        """sum_i w_i m_i / rho_i over the fluid and the layers (``kernels/open_volume.py``) [m^2]."""
        self._volume_total.zero_()
        self._measure_volume.launch()
        return float(self._volume_total.numpy()[0])

    @property
    def free_list(self) -> wp.array:
        """The free-slot stack (its top is ``free_slots``)."""
        return self.slots.free_list

    # -- the boundary protocol ------------------------------------------------------------
    def stage_launches(self) -> list:
        """Layer velocities and densities, then the density of the wall dummies."""
        return list(self._stage)

    def after_step(self, dt: float) -> None:
        """Transitions, creations, counter readback, rebuild request."""
        self._launch_transitions()
        counters = self.slots.counters
        c = counters.numpy()
        capacity = self.ctx.capacity
        if c[2] > 0:
            need = capacity + int(c[2])
            raise CapacityError(
                f"open boundaries: {int(c[2])} new entry particle(s) found no free slot at t = "
                f"{self.ctx.state.time:.6g} s (capacity {capacity}, free-slot stack at {int(c[0])}); "
                f"the run needs at least {need} slots; pass capacity >= {need + self.spec.extra_capacity()}"
                + self._capacity_diagnosis())
        if c[1] > 0:
            self.ctx.request_rebuild()
            # reset the request counter (a one-element copy; the other counters carry on)
            c[1] = 0
            wp.copy(counters, wp.array(c, dtype=wp.int32, device=self.ctx.device))
        self.created, self.removed = int(c[4]), int(c[3])
        self.free_slots = int(c[0])
        if self.spec.volume_correction:
            self._correct_volume(dt)
        if self.spec.inflow_ramp_time > 0:
            self._set_inflow_scale(self.spec.inflow_scale(self.ctx.state.time + dt))  # the next step's

    def _set_inflow_scale(self, value: float) -> None:
        if value != self.inflow_scale:
            self.inflow_scale = value
            self._inflow_scale.fill_(value)

    def _correct_volume(self, dt: float) -> None:
        """Rescale the fluid's densities by volume / reference volume (the module docstring)."""
        volume = self.weighted_volume()
        if not volume > 0.0:
            return
        ratio = volume / self.reference_volume
        tau = self.relaxation_time
        self.volume_factor = 1.0 + (ratio - 1.0) * (1.0 if tau <= 0 else min(1.0, dt / tau))
        self._volume_factor.fill_(self.volume_factor)
        self._rescale_density()

    def permute_slots(self, new_slot) -> None:
        """The free-slot stack and the pending requests hold slot indices: map them (the stack
        keeps its order, so the next particles created take the same free slots as before, in
        their new places)."""
        for name in ("free_list", "request_parent"):
            array = getattr(self.slots, name)
            values = array.numpy()
            valid = (values >= 0) & (values < len(new_slot))
            mapped = values.copy()
            mapped[valid] = new_slot[values[valid]]
            array.assign(mapped.astype(np.int32))

    def checkpoint_state(self) -> tuple[dict, dict]:
        arrays = {name: getattr(self.slots, name).numpy().copy() for name in _CHECKPOINTED}
        meta = {"created": self.created, "removed": self.removed, "free_slots": self.free_slots,
                "initial_active": self.initial_active, "reference_volume": self.reference_volume,
                "inflow_scale": self.inflow_scale}
        return arrays, meta

    def restore_state(self, arrays: dict, meta: dict) -> None:
        for name in _CHECKPOINTED:
            target = getattr(self.slots, name)
            value = np.asarray(arrays[name])
            if value.shape != tuple(target.shape):
                raise ParameterError(f"checkpoint: open boundaries' {name} has shape {value.shape}, "
                                     f"this case's has {tuple(target.shape)}")
            wp.copy(target, wp.array(value, dtype=target.dtype, device=target.device))
        self.created, self.removed = int(meta["created"]), int(meta["removed"])
        self.free_slots, self.initial_active = int(meta["free_slots"]), int(meta["initial_active"])
        self.reference_volume = float(meta.get("reference_volume", self.reference_volume))
        self._set_inflow_scale(float(meta.get("inflow_scale", 1.0)))

    def _capacity_diagnosis(self) -> str:
        """Whether a capacity shortfall is a margin problem or the fluid piling up.

        In a healthy (weakly compressible) run creations and removals agree to a few particles:
        the fluid's count can only grow by about its density variation (delta of Morris's
        sound-speed criterion, 1%), far inside ``extra_capacity()``. A shortfall beyond that
        means the flow is no longer weakly compressible (measured: dh/dx = 0.5 at 10 across
        went numerically unstable, |v_y| 0.9 m/s and |drho|/rho0 10% at t = 0.027 s, then ran
        out of slots); a larger capacity only postpones the error."""
        kinds = self.ctx.state.kind.numpy()
        active = int(np.count_nonzero((kinds == FLUID) | (kinds == ENTRY) | (kinds == EXIT)))
        fluid = kinds == FLUID
        rho0 = float(self.ctx.resolved.fluid.density)
        delta = float(self.ctx.resolved.numerics.density_variation)
        drho = self.ctx.state.drho.numpy()[fluid].astype(np.float64)
        max_rel = float(np.abs(drho).max()) / rho0 if drho.size else 0.0
        growth = (active - self.initial_active) / max(self.initial_active, 1)
        text = (f". Fluid, entry and exit particles: {active} (at attach: {self.initial_active}, {growth:+.1%}); "
                f"max |rho - rho0|/rho0 = {max_rel:.2%} (the sound speed is sized for {delta:.0%})")
        if max_rel > 3 * delta or growth > 3 * delta:
            text += ("; the flow is no longer weakly compressible (numerically unstable or under-resolved: "
                     "raise the resolution or lower the velocity), more capacity only postpones this")
        return text

    # -- diagnostics ----------------------------------------------------------------------
    def mass_crossed_by_port(self) -> dict[str, float]:
        """Cumulative mass [kg per unit depth] that crossed each port (inlets: ENTRY->FLUID,
        outlets: FLUID->EXIT, less EXIT->FLUID)."""
        vals = self.slots.mass_crossed.numpy().astype(np.float64)
        return {p.name: float(vals[b]) for b, p in enumerate(self.spec.ports)}

    def counts(self) -> dict[str, int]:
        kinds = self.ctx.state.kind.numpy()
        return {"fluid": int(np.count_nonzero(kinds == FLUID)), "entry": int(np.count_nonzero(kinds == ENTRY)),
                "exit": int(np.count_nonzero(kinds == EXIT)), "wall": int(np.count_nonzero(kinds == WALL)),
                "inactive": int(np.count_nonzero(kinds == INACTIVE))}
