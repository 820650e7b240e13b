"""What a scheme is: the passes of one rate evaluation, in order, and the integrator stages
around them (as PySPH's ``Scheme.get_equations()`` assembles its equation groups).

A scheme's own options are class attributes (``viscosity_model``, ``wall_velocity``,
``shifting_coefficient``); ``NumericsParams`` fills the ones a user did not give from them,
and a scheme instance carries the effective values. :meth:`Scheme.step_plan` records the
launches through the kernels' host wrappers on the solver's context; the solver only
replays the plan (and captures it in CUDA graphs). A new scheme is a subclass -- with its own
kernels, passes or integrator stages -- registered in ``warpsph.schemes``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

from ..kernels import integrate, rates_morris, rates_morris_pairs, rates_strain, wall_velocity


@dataclass(frozen=True)
class StepPlan:
    """The launches of one step, in order, around the step's one readback (max |a| -> dt).

    before_dt: the evaluation at t_n (it writes this step's max |a|);
    after_dt: everything after dt is known (integrator stages and their evaluations);
    refresh: what makes the derived particle fields current between steps (the dummies'
        velocities), for probes. Every launch is device-only work, so the two halves can be
        captured as CUDA graphs.
    """

    before_dt: tuple
    after_dt: tuple
    refresh: tuple = ()
    #: True: after_dt ends with the evaluation the next step starts from (one evaluation per
    #: step, as the kick-drift-kick): it writes the next dt's max |a| into ``accel_max[0]``, and
    #: before_dt runs only on a step with no such evaluation before it (the first one, the
    #: first after the plan is recorded again or a checkpoint restored)
    carries_evaluation: bool = False


class ZeroSlots:
    """A plan entry that zeroes reduction slots (a device memset, capturable in a CUDA graph)."""

    def __init__(self, slots, name: str = "zero_accel_max"):
        self.slots, self.name = slots, name

    def __call__(self) -> None:
        self.slots.zero_()


def _morris(ctx, accel_max, scheme) -> list:
    return [rates_morris.record(ctx, accel_max, **scheme.shift_options(ctx.config))]


#: viscous term -> the rate passes of one evaluation, ``record(ctx, accel_max, scheme) -> [launch]``
VISCOUS_TERMS: dict[str, Callable] = {
    "morris": _morris,  # Morris et al. (1997): one fused loop, with the scheme's shifting gradient
    "strain": lambda ctx, accel_max, scheme: rates_strain.record(ctx, accel_max),  # the paper's eqs. 9-10
}

#: viscous terms with a half-list rate pass (``KernelConfig.pair_lists = "half"``)
HALF_LIST_TERMS = ("morris",)

#: dummy-velocity model -> the passes that set the dummies' velocities, ``record(ctx) -> [launch]``
WALL_MODELS: dict[str, Callable] = {
    "extrapolated": lambda ctx: [wall_velocity.record(ctx)],  # Adami, Hu & Adams (2012)
    "prescribed": lambda ctx: [],  # the dummies keep their wall's velocity
    # Adami's extrapolation continued to second order through the wall (needs the geometry's
    # wall offsets, ``ParticleArrays.wall_offset``; docs/physics.md, the square duct)
    "second_order": lambda ctx: [wall_velocity.record_second_order(ctx)],
}


class Scheme:
    """Weakly compressible SPH with the predictor-corrector of ``kernels/integrate.py``.

    Per evaluation: the dummies' velocities (the wall model), the boundaries' stage launches,
    then the rate passes of the viscous term. Per step: evaluation at n, [dt], predictor,
    evaluation at *, corrector.
    """

    #: the name in the registry (``NumericsParams.scheme``, ``--scheme``)
    name: ClassVar[str] = ""
    #: one line for listings
    description: ClassVar[str] = ""
    #: the options NumericsParams fills from the scheme (its overrides win)
    OPTIONS: ClassVar[tuple[str, ...]] = ("viscosity_model", "wall_velocity", "shifting_coefficient",
                                          "density_diffusion")
    viscosity_model: str = "morris"
    wall_velocity: str = "extrapolated"
    shifting_coefficient: float = 0.0
    #: whether the step has a half-list plan (:meth:`half_list_plan`; see supports_half_lists)
    half_lists: ClassVar[bool] = False

    density_diffusion: float = 0.0
    #: the Morris pass's shift: ramped to zero next to the open boundaries' layers, and without
    #: its wall-normal part next to walls (``kernels/rates_morris.build``); its pair term is
    #: :meth:`shift_term`'s
    port_ramp: ClassVar[bool] = False
    wall_tangential: ClassVar[bool] = False
    #: the cell Reynolds number u_max dx / nu up to which the scheme keeps its particles ordered,
    #: for the guard's message on an unstable run (None: the guard's general CELL_REYNOLDS_LIMIT)
    cell_reynolds_limit: ClassVar[float | None] = None

    def __init__(self, numerics=None):
        """The scheme with the effective options of ``numerics`` (a NumericsParams; None: the
        scheme's own)."""
        if numerics is not None:
            for option in self.OPTIONS:
                setattr(self, option, getattr(numerics, option))

    @classmethod
    def option_defaults(cls) -> dict:
        return {option: getattr(cls, option) for option in cls.OPTIONS}

    def fill_params(self, params, resolved) -> None:
        """Set the fields of the kernels' parameter struct that only this scheme uses
        (``kernels/structs.py``, after the scheme options; zero unless a scheme sets them);
        ``resolved``: the ResolvedParams filling it."""

    def shift_term(self, config):
        """The Morris pass's shifting pair term (``rates_morris.lind_term``'s signature; None: Lind's)."""
        return None

    def ramp_options(self) -> dict:
        """The shift's ramps, as the Morris passes take them (the half-list finishing pass too)."""
        return {"port_ramp": self.port_ramp, "wall_tangential": self.wall_tangential}

    def shift_options(self, config) -> dict:
        """The shift's arguments of the Morris passes (``rates_morris.record``, ``rates_morris_pairs.record``)."""
        return {"shift_term": self.shift_term(config), **self.ramp_options()}

    @property
    def shift_ramps(self) -> bool:
        """Whether the half-list pass needs the closeness sums of the ramps (``PairSums.ramps``)."""
        return self.port_ramp or self.wall_tangential

    # -- assembling the passes --------------------------------------------------------------
    def wall_passes(self, ctx) -> list:
        return WALL_MODELS[self.wall_velocity](ctx)

    def rate_passes(self, ctx, accel_max) -> list:
        return VISCOUS_TERMS[self.viscosity_model](ctx, accel_max, self)

    def supports_half_lists(self) -> bool:
        """Whether this scheme's step can run on half lists (``step_plan`` on a context whose
        ``config.pair_lists`` is "half"): a scheme that opts in (``half_lists``) with a viscous
        term of ``HALF_LIST_TERMS`` and the base class's rate passes -- a subclass with passes
        of its own runs them on full lists until it has half-list versions."""
        return (self.half_lists and self.viscosity_model in HALF_LIST_TERMS
                and type(self).rate_passes is Scheme.rate_passes)

    def step_plan(self, ctx, boundary_launches=()) -> StepPlan:
        """The recorded launches of one step on the solver's context ``ctx``;
        ``boundary_launches`` run before the rate passes of every evaluation."""
        if ctx.config.pair_lists == "half":
            return self.half_list_plan(ctx, boundary_launches)
        walls = self.wall_passes(ctx)
        boundaries = list(boundary_launches)

        def evaluation(stage: int) -> list:
            return [*walls, *boundaries, *self.rate_passes(ctx, ctx.accel_max[stage])]

        return StepPlan(
            before_dt=tuple(evaluation(0)),
            after_dt=(integrate.record_predictor(ctx), *evaluation(1), integrate.record_corrector(ctx)),
            refresh=tuple(walls),
        )

    def half_list_plan(self, ctx, boundary_launches=()) -> StepPlan:
        """The step on half lists (``kernels/rates_morris_pairs.py``): per evaluation the pair
        pass, then the pass that finishes its rates -- at * the corrector does that. Where no
        boundary launch runs between them, the pair pass extrapolates the dummy velocities
        itself (the boundaries' layer states are read by the extrapolation, so it stays before them)."""
        if not self.supports_half_lists():
            raise ValueError(f"the {self.viscosity_model!r} viscous term has no half-list pass "
                             f"(half lists: {', '.join(HALF_LIST_TERMS)})")
        boundaries = list(boundary_launches)
        fuse_walls = self.wall_velocity == "extrapolated" and not boundaries
        walls = [] if fuse_walls else self.wall_passes(ctx)
        pairs = rates_morris_pairs.record(ctx, fuse_walls, **self.shift_options(ctx.config))
        ramps = self.ramp_options()
        return StepPlan(
            before_dt=(*walls, *boundaries, pairs, rates_morris_pairs.record_finish(ctx, ctx.accel_max[0], **ramps)),
            after_dt=(integrate.record_predictor(ctx), *walls, *boundaries, pairs,
                      rates_morris_pairs.record_finish_and_correct(ctx, ctx.accel_max[1], **ramps)),
            refresh=tuple(self.wall_passes(ctx)),
        )

    def label(self) -> str:
        """The name, with the options that differ from the scheme's own."""
        changed = [f"{o}={getattr(self, o)!r}" for o in self.OPTIONS if getattr(self, o) != getattr(type(self), o)]
        return self.name + (f" ({', '.join(changed)})" if changed else "")
