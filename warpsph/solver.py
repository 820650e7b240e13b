"""One predictor-corrector step: the grid build, the scheme's launches in order, the reductions.

No physics here: every formula lives in ``warpsph/kernels``, and which passes run in which
order is the scheme's (``warpsph.schemes``). The step (docs/physics.md):

  [grid rebuild if the skin is used up] -> plan.before_dt (the evaluation at n)
  -> dt (one readback) -> plan.after_dt (predictor, evaluation at *, corrector)
  -> [density re-initialisation] -> the boundaries' host-side after-step

Nothing is allocated per step and the only host synchronisation is the readback of the
per-chunk maxima (|a|, displacement since the grid build, |v|) that sets dt and the rebuild.
On CUDA the two halves of the plan -- boundary stage launches included -- are captured as
CUDA graphs on the first step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import warp as wp

from . import fpenv, slot_order, solver_checkpoint
from .errors import CapacityError, ParameterError
from .kernels import common, density, integrate, neighbour_list
from .launcher import Launcher, PhaseTimer, resolve_pair_lists
from .neighbours import NeighbourGrid
from .resolved import ResolvedParams
from .state import Model, State, particle_struct

#: Verlet-list capacity over the neighbours of a uniform lattice at spacing dx within the query
#: radius, per dimension: enough that only a collapse of the particle distribution (an
#: instability) overflows the lists. In 3D the lists are the largest arrays of a run (~170
#: entries per particle for the Gaussian at h = 1.1 dx) and a particle's neighbour count
#: fluctuates less about the lattice's (a sphere holds more particles than a disc); the
#: 3D runs of benchmarks/results.md peak at 1.05-1.2 times the lattice count (plates, duct,
#: rough fracture at Re 20).
LIST_HEADROOM = {2: 2.0, 3: 1.5}
#: ``Solver.row_cost``: a row's own cost in a neighbour pass (its loads and stores), in list entries
ROW_COST = 1.0


def list_capacity(query_over_dx: float, dim: int) -> int:
    """Entries per Verlet list: ``LIST_HEADROOM[dim]`` times the lattice points within the query radius, + 16."""
    lattice = math.pi * query_over_dx**2 if dim == 2 else 4.0 / 3.0 * math.pi * query_over_dx**3
    return int(math.ceil(LIST_HEADROOM[dim] * lattice)) + 16


@dataclass
class SolverContext:
    """What the solver shares with the schemes that assemble its passes and the boundaries
    that add to them (``warpsph.boundaries.protocol``): the kernels' structs over the solver's
    arrays, the launcher, and a way to ask for a grid rebuild. Nothing else of the solver.

    params, particles, neighbours, rates, control: the ``wp.struct`` instances the kernels
    take as P, S, N, R, T (``kernels/structs.py``); accel_max: per evaluation stage, the
    per-chunk slots of max |a| (stage 0 sets dt); resolved: the host-side parameters;
    model, state: the host objects over the same arrays (for host-side reads); pair_sums: the
    per-chunk sums of a half-list pass (``kernels/structs.py``).
    """

    config: common.KernelConfig
    resolved: ResolvedParams
    model: Model
    state: State
    device: str
    launcher: Launcher
    capacity: int
    params: Any
    particles: Any
    neighbours: Any
    rates: Any
    control: Any
    accel_max: tuple
    request_rebuild: Callable[[], None]
    pair_sums: Any = None  # with half lists: the PairSums struct (per-chunk rate sums), else None
    #: per-slot arrays (capacity long) that a scheme or boundary carries from step to step, so
    #: that a re-sort of the slots moves them too (``warpsph.slot_order``)
    slot_arrays: list = field(default_factory=list)


class Solver:
    """Advances a ``State`` of a ``Model`` with the parameters ``params``.

    ``extent``: ((3,), (3,)) bounds of where particles can be [m], to size the hash grid.
    ``threads``: CPU threads for chunked launches (None: all cores, at most 8).
    ``pair_lists``: "full", "half" or "auto" (None: ``WARPSPH_PAIR_LISTS`` or auto; see
    :func:`resolve_pair_lists`). Half lists change only the order of summation: the result is
    bit-stable for a given number of threads, and full lists give the same bits for any.
    """

    def __init__(self, model: Model, state: State, params: ResolvedParams, extent, threads: int | None = None,
                 profile: bool = False, pair_lists: str | None = None):
        self.model = model
        self.state = state
        self.params = params
        device = model.device
        numerics = params.numerics
        self.scheme = numerics.make_scheme()
        self.pair_lists = resolve_pair_lists(pair_lists, self.scheme, device)
        self.config = common.KernelConfig(precision=numerics.precision, dim=numerics.dim, smoothing=numerics.kernel,
                                          periodic=params.periodic_axes, pair_lists=self.pair_lists)
        k = common.build(self.config)
        scalar, vec3 = k.scalar, k.vec3
        self.launcher = Launcher(device, threads)
        nc = self.launcher.n_chunks
        n = model.capacity

        def zeros(count, dtype):
            return wp.zeros(count, dtype=dtype, device=device)

        # per-chunk maxima, read back in one copy: [|a| at n | displacement since build | |v| | |a| at *]
        self.reductions = zeros(4 * nc, scalar)
        rates = k.Rates()
        rates.drho_rate, rates.accel = zeros(n, scalar), zeros(n, vec3)
        rates.concentration_gradient, rates.interactions = zeros(n, vec3), zeros(n, wp.int64)
        query_radius = params.support_radius + params.neighbour_skin
        self.grid = NeighbourGrid(scalar, query_radius, extent[0], extent[1], numerics.dim, device)
        self.max_neighbours = list_capacity(query_radius / numerics.dx, numerics.dim)
        lists = k.Neighbours()
        lists.grid = self.grid.id
        lists.entries = wp.zeros((n, self.max_neighbours), dtype=wp.int32, device=device)
        lists.counts, lists.count_max, lists.x_at_build = zeros(n, wp.int32), zeros(nc, wp.int32), zeros(n, vec3)
        control = k.StepControl()
        # [dt | the max |v| read back with it], set from the host in one copy per step
        self._step_values = zeros(2, scalar)
        control.dt = self._step_values[0:1]
        control.flow_speed = self._step_values[1:2]
        control.displacement_max = self.reductions[nc : 2 * nc]
        control.speed_max = self.reductions[2 * nc : 3 * nc]
        self._motion = self.reductions[nc : 3 * nc]  # both of the corrector's maxima, zeroed in one call
        self._step_values_host = wp.zeros(2, dtype=scalar, device="cpu", pinned=wp.get_device(device).is_cuda)
        # on the CPU the arrays are host memory: numpy views of them, made once, stand in for the
        # per-step readback, copy and zeroing calls (fewer Warp calls between a step's launches)
        self._views = None
        if not wp.get_device(device).is_cuda:
            self._views = (self.reductions.numpy(), self._step_values.numpy())
        pair_sums = None
        if self.pair_lists == "half":
            # zero between evaluations: the pass that finishes the rates zeroes what it read
            pair_sums = k.PairSums()
            pair_sums.sums = wp.zeros((nc, n), dtype=k.PairSum, device=device)
            pair_sums.ramps = wp.zeros((nc, n) if self.scheme.shift_ramps else (1, 1), dtype=k.RampSum, device=device)
        self.context = SolverContext(
            config=self.config, resolved=params, model=model, state=state, device=device, launcher=self.launcher,
            capacity=n, params=params.to_warp(), particles=particle_struct(model, state), neighbours=lists,
            rates=rates, control=control, accel_max=(self.reductions[0:nc], self.reductions[3 * nc : 4 * nc]),
            request_rebuild=self.request_rebuild, pair_sums=pair_sums)
        self.profile = PhaseTimer(profile)
        self._rebuild_needed = True
        self.last_dt = math.nan
        self.accel_max = 0.0
        self.speed_max = 0.0
        self.steps_since_build = 0
        self.boundaries: list = []
        ctx = self.context
        self._launch_wrap = integrate.record_wrap(ctx)
        self._launch_lists = neighbour_list.record(ctx)
        self._launch_pressure = density.record_pressure(ctx)
        self._launch_summation_density = density.record_summation(ctx)
        # CUDA: the two halves of the step (around the dt readback) are captured as graphs
        # on the first step
        self.use_graphs = wp.get_device(device).is_cuda and not profile
        self._plan = None
        self._graphs = None
        self._evaluation_carried = False  # a plan.carries_evaluation step left its evaluation
        self._launch_pressure()

    @property
    def plan(self):
        """The scheme's launches of one step (``warpsph.schemes.StepPlan``), recorded on first
        use with the stage launches of the boundaries attached by then."""
        if self._plan is None:
            stage = [launch for b in self.boundaries for launch in b.stage_launches()]
            self._plan = self.scheme.step_plan(self.context, stage)
        return self._plan

    def add_boundary(self, boundary) -> None:
        """Take a boundary (``warpsph.boundaries.protocol.Boundary``) into the step: its stage
        launches run before every rate evaluation (inside the CUDA graphs), its after-step
        after the corrector."""
        if any(b.name == boundary.name for b in self.boundaries):
            raise ParameterError(f"a boundary named {boundary.name!r} is already attached")
        self.boundaries.append(boundary)
        self._plan = None
        self._graphs = None
        self._evaluation_carried = False

    # -- state of the step ------------------------------------------------------------------
    @property
    def rates(self):
        """The last evaluation's rates: ``drho_rate``, ``accel``, ``concentration_gradient``,
        ``interactions`` (arrays of the ``Rates`` struct)."""
        return self.context.rates

    @property
    def x_at_build(self) -> wp.array:
        """Positions the neighbour lists were built from [m]."""
        return self.context.neighbours.x_at_build

    @property
    def rebuild_pending(self) -> bool:
        """Whether the next step starts with a grid rebuild."""
        return self._rebuild_needed

    @property
    def graphs_captured(self) -> bool:
        """Whether the step is replayed from CUDA graphs (after the first step on CUDA)."""
        return self._graphs is not None

    # -- between steps ----------------------------------------------------------------------
    def request_rebuild(self) -> None:
        """Force a grid rebuild before the next evaluation (e.g. after particles were created)."""
        self._rebuild_needed = True

    def ensure_grid(self) -> None:
        """Make the grid valid for the current positions (for probes between steps)."""
        if self._rebuild_needed:
            self.rebuild()

    def rebuild(self, wrap: bool = True) -> None:
        """Wrap the positions into the periodic box (unless ``wrap`` is False), rebuild the
        hash grid and the Verlet lists from them now."""
        if wrap:
            self._launch_wrap()
        self.grid.build(self.state.x)
        self.context.neighbours.count_max.zero_()
        self._launch_lists()
        most = int(self.context.neighbours.count_max.numpy().max())
        if most > self.max_neighbours:
            raise CapacityError(
                f"a particle has {most} neighbours within the query radius, more than the "
                f"{self.max_neighbours} the lists hold ({LIST_HEADROOM[self.params.numerics.dim]} times a uniform "
                f"lattice's): the particles have "
                f"clumped, which means the run is unstable (time step, sound speed) at t = {self.state.time:.6g} s"
            )
        if self.launcher.balances:
            self.launcher.balance(self.row_cost())
        self._motion.zero_()
        self._rebuild_needed = False
        self.steps_since_build = 0

    def row_cost(self) -> np.ndarray:
        """The cost of each particle's row in the neighbour passes, in list entries, for the
        launcher's chunk bounds: its list's length and the row's own loads and stores. With
        half lists the lengths differ along the slots (a wall dummy holds all its pairs with
        fluid, a fluid particle about half of its own), and an even split of the slots gave one
        thread more work than the other."""
        return self.context.neighbours.counts.numpy().astype(np.float64) + ROW_COST

    def reorder_slots(self) -> None:
        """Re-sort the slots along a Morton curve of the grid's cells (``warpsph.slot_order``);
        the next step rebuilds the grid and lists. ``NumericsParams.reorder_every`` calls it
        before every that many grid builds."""
        order = slot_order.morton_order(self.state.x.numpy(), self.state.kind.numpy(), self.grid.query_radius)
        slot_order.permute_slots(self, order)
        self._rebuild_needed = True

    def update_pressure(self) -> None:
        """Pressures from the current densities (eq. 7)."""
        self._launch_pressure()

    def update_wall_velocities(self) -> None:
        """Set dummy velocities from the current fluid velocities (the step does this itself
        before each evaluation; probes call it so they read the current wall model)."""
        for launch in self.plan.refresh:
            launch()

    def reinitialise_density(self) -> None:
        """Fluid densities from the SPH sum sum_j m_j W_ij (``NumericsParams.density_reinit_every``),
        and the pressures from them."""
        self._launch_summation_density()
        wp.copy(self.state.drho, self.context.rates.drho_rate)
        self._launch_pressure()

    def evaluate(self) -> float:
        """The rates at the current state, as a step's first evaluation does (no time
        advance); returns max |a| [m/s^2]."""
        with fpenv.flush_to_zero():
            self.ensure_grid()
            self._first_half()
            return float(self.context.accel_max[0].numpy().max())

    # -- the step ---------------------------------------------------------------------------
    def _run(self, launches) -> None:
        for launch in launches:
            self.profile(launch.name, launch)

    def _first_half(self) -> None:
        if self._evaluation_carried:
            return
        if self._views is not None:
            nc = self.launcher.n_chunks
            reductions = self._views[0]
            reductions[0:nc] = 0.0  # the accel_max slots of both evaluations
            reductions[3 * nc : 4 * nc] = 0.0
        else:
            for slots in self.context.accel_max:
                slots.zero_()
        self._run(self.plan.before_dt)

    def _second_half(self) -> None:
        self._run(self.plan.after_dt)

    def _capture_graphs(self) -> None:
        graphs = []
        for half in (self._first_half, self._second_half):
            with wp.ScopedCapture(device=self.model.device) as capture:
                half()
            graphs.append(capture.graph)
        self._graphs = graphs

    def step(self, dt_max: float | None = None) -> float:
        """Advance one step, no longer than ``dt_max`` [s] if given; returns the dt used [s].

        Denormals are flushed to zero on this thread while the step runs (``fpenv``)."""
        with fpenv.flush_to_zero():
            return self._step(dt_max)

    def _step(self, dt_max: float | None) -> float:
        prof = self.profile
        if self._rebuild_needed:
            every = self.params.numerics.reorder_every
            if every and self.grid.builds % every == 0:
                prof("reorder", self.reorder_slots)
            prof("grid_build", self.rebuild)
        graphs = self._graphs
        if graphs is not None:
            wp.capture_launch(graphs[0])
        else:
            self._first_half()
        # the one readback per step: |a|max at n (dt), displacement and |v| since the build
        nc = self.launcher.n_chunks
        views = self._views
        red = (views[0] if views is not None else prof("readback", self.reductions.numpy)).tolist()
        self.accel_max = float(max(red[0:nc]))
        displacement = float(max(red[nc : 2 * nc]))
        self.speed_max = float(max(red[2 * nc : 3 * nc]))
        dt = self.params.time_step(self.accel_max)
        if dt_max is not None:
            dt = min(dt, dt_max)
        if views is not None:
            values = views[1]
            values[0], values[1] = dt, self.speed_max
        else:
            values = self._step_values_host.numpy()
            values[0], values[1] = dt, self.speed_max
            wp.copy(self._step_values, self._step_values_host)
        if graphs is not None:
            wp.capture_launch(graphs[1])
        else:
            self._second_half()
        self._evaluation_carried = self.plan.carries_evaluation
        every = self.params.numerics.density_reinit_every
        if every and (self.state.step + 1) % every == 0:
            prof("density_reinit", self.reinitialise_density)
        for boundary in self.boundaries:
            prof("boundaries", boundary.after_step, dt)
        if self.use_graphs and self._graphs is None and not self.plan.carries_evaluation:
            self._capture_graphs()  # kernels are loaded now; capture for the following steps
        self.state.time += dt
        self.state.step += 1
        self.steps_since_build += 1
        self.last_dt = dt
        # Rebuild once the displacement since the build, plus what the next step can add
        # (two steps of motion at |v| + dt|a|), reaches half the skin: candidates stay found.
        reach = displacement + 2.0 * dt * (self.speed_max + dt * self.accel_max)
        if not reach < 0.5 * self.params.neighbour_skin:
            self._rebuild_needed = True
        return dt

    def close(self) -> None:
        self.launcher.close()

    # -- checkpoints ------------------------------------------------------------------------
    def checkpoint_state(self) -> tuple[dict, dict]:
        """(arrays, meta): everything a step reads (``warpsph.solver_checkpoint``)."""
        return solver_checkpoint.checkpoint_state(self)

    def restore_state(self, arrays: dict, meta: dict) -> None:
        """Put :meth:`checkpoint_state` output back (on a fresh Solver of the same set-up)."""
        solver_checkpoint.restore_state(self, arrays, meta)

    # -- diagnostics ------------------------------------------------------------------------
    def interactions_per_evaluation(self) -> int:
        """Neighbour pairs (i, j) within the support in the last evaluation, summed over i."""
        return int(self.context.rates.interactions.numpy().sum())
