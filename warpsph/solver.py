"""One predictor-corrector step: the grid build, the launches in order, the reductions.

No physics here: every formula lives in ``warpsph/kernels``. The step, as data
(docs/physics.md):

  [grid rebuild if the skin is used up] -> wall velocities -> rates(n) -> dt (one readback)
  -> predictor -> wall velocities -> rates(*) -> corrector

Nothing is allocated per step and the only host synchronisation is the readback of the
per-chunk maxima (|a|, displacement since the grid build, |v|) that sets dt and the rebuild.
"""

from __future__ import annotations

import math
import time as _time
from collections import defaultdict

import warp as wp

from . import fpenv
from .errors import CapacityError
from .kernels import integrate, neighbour_list, passes
from .launcher import Launcher
from .neighbours import NeighbourGrid
from .params import ResolvedParams
from .state import Model, State


class PhaseTimer:
    """Wall time per phase, only when enabled (it synchronises after each phase)."""

    def __init__(self, enabled: bool = False):
        self.enabled = enabled
        self.totals = defaultdict(float)

    def __call__(self, name: str, fn, *args):
        if not self.enabled:
            return fn(*args)
        t0 = _time.perf_counter()
        out = fn(*args)
        wp.synchronize()
        self.totals[name] += _time.perf_counter() - t0
        return out


class Solver:
    """Advances a ``State`` of a ``Model`` with the parameters ``params``.

    ``extent``: ((3,), (3,)) bounds of where particles can be [m], to size the hash grid.
    ``threads``: CPU threads for chunked launches (None: all cores, at most 8).
    """

    def __init__(
        self,
        model: Model,
        state: State,
        params: ResolvedParams,
        extent,
        threads: int | None = None,
        profile: bool = False,
    ):
        self.model = model
        self.state = state
        self.params = params
        device = model.device
        numerics = params.numerics
        self.config = passes.KernelConfig(
            precision=numerics.precision,
            dim=numerics.dim,
            smoothing=numerics.kernel,
            viscosity=numerics.viscosity_model,
            periodic=params.periodic_x is not None,
        )
        self.kernels = passes.build(self.config)
        self.integrator = integrate.build(numerics.precision)
        scalar = model.scalar
        self.wp_params = params.to_warp()
        self.launcher = Launcher(device, threads)
        nc = self.launcher.n_chunks
        n = model.capacity
        # per-chunk maxima: [|a| at n | displacement since build | |v| | |a| at the predicted stage]
        self.reductions = wp.zeros(4 * nc, dtype=scalar, device=device)
        accel_max_n = self.reductions[0:nc]
        displacement_max = self.reductions[nc : 2 * nc]
        speed_max = self.reductions[2 * nc : 3 * nc]
        accel_max_star = self.reductions[3 * nc : 4 * nc]
        self.drho_rate = wp.zeros(n, dtype=scalar, device=device)
        self.accel = wp.zeros(n, dtype=self.kernels.types.vec3, device=device)
        self.interactions = wp.zeros(n, dtype=wp.int64, device=device)
        self.concentration_gradient = wp.zeros(n, dtype=self.kernels.types.vec3, device=device)
        self.x_at_build = wp.zeros(n, dtype=self.kernels.types.vec3, device=device)
        query_radius = params.support_radius + params.neighbour_skin
        self.grid = NeighbourGrid(scalar, query_radius, extent[0], extent[1], numerics.dim, device)
        # Verlet lists: twice the neighbours of a uniform lattice at spacing dx, so only a
        # collapse of the particle distribution (an instability) can overflow them
        ratio = query_radius / numerics.dx
        lattice = math.pi * ratio**2 if numerics.dim == 2 else 4.0 / 3.0 * math.pi * ratio**3
        self.max_neighbours = int(math.ceil(2.0 * lattice)) + 16
        self.neighbours = wp.zeros((n, self.max_neighbours), dtype=wp.int32, device=device)
        self.neighbour_counts = wp.zeros(n, dtype=wp.int32, device=device)
        self.neighbour_count_max = wp.zeros(nc, dtype=wp.int32, device=device)
        self.profile = PhaseTimer(profile)
        self._rebuild_needed = True
        self.last_dt = math.nan
        self.accel_max = 0.0
        self.speed_max = 0.0
        self.steps_since_build = 0
        #: callables(solver) run before each rate evaluation, after the wall velocities
        #: (e.g. exit-layer velocities from the neighbouring fluid)
        self.stage_hooks: list = []
        #: callables(solver, dt) run after the corrector (e.g. open-boundary kind transitions,
        #: which call request_rebuild() when they create particles)
        self.step_hooks: list = []

        k, s, m, P, g = self.kernels, state, model, self.wp_params, self.grid.id
        nb, nbc = self.neighbours, self.neighbour_counts
        rec = self.launcher.record
        self.launch_wrap = rec(
            self.integrator.wrap_and_snapshot, n, lambda o, c: [s.kind, P, o, s.x, self.x_at_build]
        )
        self.launch_lists = rec(
            neighbour_list.build(self.config), n,
            lambda o, c: [g, s.x, s.kind, P, o, c, nb, nbc, self.neighbour_count_max],
        )
        self.launch_walls = None
        if numerics.wall_velocity == "extrapolated":
            self.launch_walls = rec(
                k.extrapolate_wall_velocity, n, lambda o, c: [nb, nbc, s.x, s.kind, m.wall_velocity, P, o, s.v]
            )
        self.launch_pressure = rec(k.update_pressure, n, lambda o, c: [s.drho, s.kind, P, o, s.pressure])
        # density re-initialisation: the sum is written to drho_rate (free after the corrector)
        self.launch_summation_density = rec(
            k.summation_density, n, lambda o, c: [nb, nbc, s.x, s.drho, s.kind, m.mass, P, o, self.drho_rate]
        )

        def rate_launches(accel_max):
            if numerics.viscosity_model == "morris":
                return [
                    rec(
                        k.rates_morris,
                        n,
                        lambda o, c: [nb, nbc, s.x, s.v, s.drho, s.pressure, s.kind, m.mass, m.wall_velocity, P, o, c,
                                      self.drho_rate, self.accel, accel_max, self.interactions,
                                      self.concentration_gradient],
                    )
                ]
            return [
                rec(
                    k.strain_and_density_rate,
                    n,
                    lambda o, c: [nb, nbc, s.x, s.v, s.drho, s.kind, m.mass, m.wall_velocity, P, o,
                                  self.drho_rate, s.strain, self.interactions, self.concentration_gradient],
                ),
                rec(
                    k.momentum_strain,
                    n,
                    lambda o, c: [nb, nbc, s.x, s.drho, s.pressure, s.kind, m.mass, s.strain, P, o, c,
                                  self.accel, accel_max],
                ),
            ]

        self.launch_rates_n = rate_launches(accel_max_n)
        self.launch_rates_star = rate_launches(accel_max_star)
        self.dt_value = wp.zeros(1, dtype=scalar, device=device)
        self._dt_host = wp.zeros(1, dtype=scalar, device="cpu", pinned=wp.get_device(device).is_cuda)
        self.launch_predictor = rec(
            self.integrator.predictor,
            n,
            lambda o, c: [s.kind, self.accel, self.drho_rate, self.dt_value, P, o,
                          s.x, s.v, s.drho, s.pressure, s.x_saved, s.v_saved, s.drho_saved],
        )
        self.launch_corrector = rec(
            self.integrator.corrector,
            n,
            lambda o, c: [s.kind, self.accel, self.drho_rate, s.x_saved, s.v_saved, s.drho_saved,
                          self.x_at_build, self.concentration_gradient, self.dt_value, P, o, c,
                          s.x, s.v, s.drho, s.pressure, displacement_max, speed_max],
        )
        self._accel_max_n = accel_max_n
        self._motion = self.reductions[nc : 3 * nc]
        self._accel_max_star = accel_max_star
        self.launch_pressure()
        # CUDA: the two halves of the step (around the dt readback) are captured as graphs
        # on the first step, when there are no host-side hooks in them
        self.use_graphs = wp.get_device(device).is_cuda and not profile
        self._graphs = None

    # -- the step -------------------------------------------------------------------------
    def request_rebuild(self) -> None:
        """Force a grid rebuild before the next evaluation (e.g. after particles were created)."""
        self._rebuild_needed = True

    def ensure_grid(self) -> None:
        """Make the grid valid for the current positions (for probes between steps)."""
        if self._rebuild_needed:
            self._rebuild()

    def update_wall_velocities(self) -> None:
        """Set dummy velocities from the current fluid velocities (the step does this itself
        before each evaluation; probes call it so they read the current wall model)."""
        if self.launch_walls is not None:
            self.launch_walls()

    def reinitialise_density(self) -> None:
        """Fluid densities from the SPH sum sum_j m_j W_ij (``NumericsParams.density_reinit_every``),
        and the pressures from them."""
        self.launch_summation_density()
        wp.copy(self.state.drho, self.drho_rate)
        self.launch_pressure()

    def _rebuild(self) -> None:
        self.launch_wrap()
        self.grid.build(self.state.x)
        self.neighbour_count_max.zero_()
        self.launch_lists()
        most = int(self.neighbour_count_max.numpy().max())
        if most > self.max_neighbours:
            raise CapacityError(
                f"a particle has {most} neighbours within the query radius, more than the "
                f"{self.max_neighbours} the lists hold (twice a uniform lattice's): the particles have "
                f"clumped, which means the run is unstable (time step, sound speed) at t = {self.state.time:.6g} s"
            )
        self._motion.zero_()
        self._rebuild_needed = False
        self.steps_since_build = 0

    def _rates(self, launches) -> None:
        if self.launch_walls is not None:
            self.profile("wall_velocity", self.launch_walls)
        for hook in self.stage_hooks:
            self.profile("boundaries", hook, self)
        for launch in launches:
            self.profile(launch.kernel.key, launch)

    def _first_half(self) -> None:
        self._accel_max_n.zero_()
        self._accel_max_star.zero_()
        self._rates(self.launch_rates_n)

    def _second_half(self) -> None:
        self.profile("predictor", self.launch_predictor)
        self._rates(self.launch_rates_star)
        self.profile("corrector", self.launch_corrector)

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
            prof("grid_build", self._rebuild)
        graphs = self._graphs if (self.use_graphs and not self.stage_hooks) else None
        if graphs is not None:
            wp.capture_launch(graphs[0])
        else:
            self._first_half()
        # the one readback per step: |a|max at n (dt), displacement and |v| since the build
        nc = self.launcher.n_chunks
        red = prof("readback", self.reductions.numpy)
        self.accel_max = float(red[0:nc].max())
        displacement = float(red[nc : 2 * nc].max())
        self.speed_max = float(red[2 * nc : 3 * nc].max())
        dt = self.params.time_step(self.accel_max)
        if dt_max is not None:
            dt = min(dt, dt_max)
        self._dt_host.numpy()[0] = dt
        wp.copy(self.dt_value, self._dt_host)
        if graphs is not None:
            wp.capture_launch(graphs[1])
        else:
            self._second_half()
        every = self.params.numerics.density_reinit_every
        if every and (self.state.step + 1) % every == 0:
            prof("density_reinit", self.reinitialise_density)
        for hook in self.step_hooks:
            prof("boundaries", hook, self, dt)
        if self.use_graphs and self._graphs is None and not self.stage_hooks:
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

    # -- diagnostics ----------------------------------------------------------------------
    def interactions_per_evaluation(self) -> int:
        """Neighbour pairs (i, j) within the support in the last evaluation, summed over i."""
        return int(self.interactions.numpy().sum())
