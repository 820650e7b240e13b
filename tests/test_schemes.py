"""The scheme registry (warpsph.schemes): names and lookup, each scheme's options, the passes
and integrator stages each assembles, and a new scheme added as one class."""

import numpy as np
import pytest
import warp as wp

import warpsph
from warpsph import schemes
from warpsph.errors import ParameterError
from warpsph.params import NumericsParams
from warpsph.schemes import DefaultScheme, DeltaPlusScheme, PaperScheme, StepPlan, TransportVelocityScheme


def test_registry():
    assert schemes.names() == ("default", "paper", "delta_plus", "delta_plus_tangential", "tvf")
    assert schemes.get("default") is DefaultScheme and schemes.get("paper") is PaperScheme
    assert schemes.get("delta_plus") is DeltaPlusScheme and schemes.get("tvf") is TransportVelocityScheme
    with pytest.raises(ParameterError, match=r"scheme must be one of default, paper, delta_plus, delta_plus_tangential, tvf; got 'edac'"):
        schemes.get("edac")
    with pytest.raises(ParameterError, match=r"numerics\.scheme must be one of default, paper, delta_plus, delta_plus_tangential, tvf"):
        NumericsParams(dx=1e-4, scheme="edac")


@pytest.mark.parametrize("name", ["default", "paper"])
def test_numerics_take_the_scheme_options(name):
    """Options left out are the scheme class's; an override wins and shows in the label."""
    cls = schemes.get(name)
    n = NumericsParams(dx=1e-4, scheme=name)
    assert {o: getattr(n, o) for o in cls.OPTIONS} == cls.option_defaults()
    assert n.label == name and n.make_scheme().label() == name
    other = "strain" if cls.viscosity_model == "morris" else "morris"
    changed = NumericsParams.for_scheme(name, 1e-4, viscosity_model=other)
    assert changed.scheme == name and changed.viscosity_model == other
    assert changed.label == f"{name} (viscosity_model={other!r})"


@pytest.mark.parametrize("name, rates, walls", [
    ("default", ["rates_morris"], ["extrapolate_wall_velocity"]),
    ("paper", ["strain_and_density_rate", "momentum_strain"], []),
    ("delta_plus", ["rates_morris"], ["extrapolate_wall_velocity"]),
])
def test_step_plans(name, rates, walls):
    """evaluation at n | dt | predictor, evaluation at *, corrector; the wall model first (full lists)."""
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme=name), threads=1, pair_lists="full")
    try:
        plan = sim.solver.plan
        assert [l.name for l in plan.before_dt] == walls + rates
        assert [l.name for l in plan.after_dt] == ["predictor", *walls, *rates, "corrector"]
        assert [l.name for l in plan.refresh] == walls
        # the two evaluations write their max |a| into different slots (stage 0 sets dt)
        assert len(sim.solver.context.accel_max) == 2
    finally:
        sim.close()


def test_half_list_step_plan():
    """On half lists the default scheme's evaluation is the pair pass (the dummy velocities
    extrapolated in it) and the pass that finishes its rates; at * the corrector finishes them.
    Probes still refresh the dummies with the wall pass. "auto" picks half lists on the CPU."""
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8), threads=1)
    try:
        assert sim.solver.pair_lists == "half"
        plan = sim.solver.plan
        assert [l.name for l in plan.before_dt] == ["rates_morris_pairs", "finish_rates"]
        assert [l.name for l in plan.after_dt] == ["predictor", "rates_morris_pairs", "finish_and_correct"]
        assert [l.name for l in plan.refresh] == ["extrapolate_wall_velocity"]
    finally:
        sim.close()
    paper = warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme="paper"), threads=1)
    assert paper.solver.pair_lists == "full"  # the strain-rate passes have no half-list variant
    paper.close()
    with pytest.raises(ParameterError, match=r"pair_lists = 'half': scheme 'paper' .* has no half-list pass"):
        warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme="paper"), threads=1, pair_lists="half")
    with pytest.raises(ParameterError, match=r"pair_lists must be one of auto, full, half; got 'quarter'"):
        warpsph.Simulation(warpsph.poiseuille(n_across=8), threads=1, pair_lists="quarter")


@wp.kernel
def _count(counter: wp.array(dtype=wp.int32)):
    wp.atomic_add(counter, 0, 1)


def test_a_new_scheme_is_one_class():
    """A scheme with its own option default and one more integrator stage (a pass after the
    corrector): one subclass, registered, chosen by name like the built-in ones; the solver
    runs its plan every step and the step is otherwise the default scheme's."""
    counter = wp.zeros(1, dtype=wp.int32, device="cpu")

    class Counting(DefaultScheme):
        name = "test-counting"
        shifting_coefficient = 0.0

        def step_plan(self, ctx, boundary_launches=()):
            plan = super().step_plan(ctx, boundary_launches)
            extra = ctx.launcher.record(_count, 1, lambda offset, chunk: [counter])
            return StepPlan(plan.before_dt, (*plan.after_dt, extra), plan.refresh)

    schemes.register(Counting)
    try:
        assert "test-counting" in schemes.names()
        case = warpsph.poiseuille(n_across=8, scheme="test-counting")
        assert case.params.numerics.shifting_coefficient == 0.0
        reference = warpsph.poiseuille(n_across=8, shifting_coefficient=0.0)
        runs = []
        for c in (case, reference):
            sim = warpsph.Simulation(c, threads=1)
            for _ in range(5):
                sim.step()
            runs.append(sim.state.v.numpy().copy())
            last = sim.solver.plan.after_dt[-1].name
            assert (last == "_count") == (c is case)
            sim.close()
        assert int(counter.numpy()[0]) == 5
        np.testing.assert_array_equal(runs[0], runs[1])
    finally:
        schemes.unregister("test-counting")
    assert "test-counting" not in schemes.names()


def test_a_scheme_with_passes_of_its_own_keeps_full_lists():
    """A subclass of the default scheme that replaces the rate passes runs them on full lists
    under "auto" (the half-list plan would not run its passes), and cannot be put on half lists."""

    class OwnPasses(DefaultScheme):
        name = "test-own-passes"

        def rate_passes(self, ctx, accel_max):
            return super().rate_passes(ctx, accel_max)

    schemes.register(OwnPasses)
    try:
        case = warpsph.poiseuille(n_across=8, scheme="test-own-passes")
        sim = warpsph.Simulation(case, threads=1)
        assert sim.solver.pair_lists == "full"
        assert [l.name for l in sim.solver.plan.before_dt] == ["extrapolate_wall_velocity", "rates_morris"]
        sim.close()
        with pytest.raises(ParameterError, match="has no half-list pass"):
            warpsph.Simulation(case, threads=1, pair_lists="half")
    finally:
        schemes.unregister("test-own-passes")

def test_scheme_options():
    """delta_plus: density diffusion 0.1 and A = 4 unless given; tvf: no shift, no diffusion."""
    dp = NumericsParams(dx=1e-4, scheme="delta_plus")
    assert (dp.shifting_coefficient, dp.density_diffusion) == (4.0, 0.1)
    dt_ = NumericsParams(dx=1e-4, scheme="delta_plus_tangential")
    assert (dt_.shifting_coefficient, dt_.density_diffusion) == (8.0, 0.1)
    assert NumericsParams(dx=1e-4, scheme="delta_plus", density_diffusion=0.0).label == (
        "delta_plus (density_diffusion=0.0)")
    t = NumericsParams(dx=1e-4, scheme="tvf")
    assert (t.shifting_coefficient, t.density_diffusion, t.viscosity_model) == (0.0, 0.0, "morris")
    assert NumericsParams(dx=1e-4).density_diffusion == 0.0


def test_the_tvf_plan_is_one_evaluation_per_step():
    """[first step: the evaluation at n] | dt | kick-drift, evaluation at n+1, kick; the
    evaluation runs once per step after the first."""
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme="tvf"), threads=1)
    try:
        plan = sim.solver.plan
        evaluation = ["summation_density", "wall_state", "rates_transport"]
        assert [l.name for l in plan.before_dt] == evaluation
        assert [l.name for l in plan.after_dt] == ["kick_drift", "zero_accel_max", *evaluation, "kick"]
        assert plan.carries_evaluation and [l.name for l in plan.refresh] == ["wall_state"]
        sim.solver.profile.enabled = True
        for _ in range(3):
            sim.step()
        counts = sim.solver.profile.totals
        assert set(counts) >= {"rates_transport", "kick_drift", "kick"}
    finally:
        sim.close()


def test_tvf_refuses_open_boundaries():
    from warpsph.cases.open_channel import poiseuille_open

    with pytest.raises(ParameterError, match="tvf scheme.*open boundaries"):
        warpsph.Simulation(poiseuille_open(n_across=8, scheme="tvf"), threads=1).step()


def test_an_unstable_delta_plus_run_names_its_own_cell_reynolds_limit():
    """The guard's message gives the cell Reynolds number and the spacing it would take with
    the scheme's own limit (delta_plus: 30)."""
    from warpsph import guard
    from warpsph.errors import InstabilityError
    from warpsph.kinds import FLUID

    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme="delta_plus"), threads=1)
    try:
        state = sim.state
        v = state.v.numpy()
        v[state.kind.numpy() == FLUID] = (0.5, 0.0, 0.0)  # dx = 1.25e-4 m, nu = 1e-6: cell Re 62.5
        drho = state.drho.numpy()
        drho[3] = 80.0
        wp.copy(state.v, wp.array(v, dtype=state.v.dtype, device="cpu"))
        wp.copy(state.drho, wp.array(drho, dtype=state.drho.dtype, device="cpu"))
        with pytest.raises(InstabilityError, match=r"cell Reynolds number u_max dx/nu = 62.5 \(u_max = 0.5 m/s\), "
                                                   r"above the ~30 where the particles stay ordered \(delta_plus "
                                                   r"scheme\): it needs dx <= 30 nu/u_max = 6e-05 m \(>= 17 "
                                                   r"particles across 0.001 m"):
            guard.check_state(sim, guard.GuardSettings())
    finally:
        sim.close()


def test_delta_plus_open_channel_keeps_its_mass():
    """delta_plus with entry/exit layers (its shift ramped off next to them): the fluid's mass
    stays what it was and the mass in equals the mass out, to one particle (cell Re 2.5, 10 across)."""
    from warpsph.cases.open_channel import poiseuille_open
    from warpsph.kinds import FLUID

    sim = warpsph.Simulation(poiseuille_open(n_across=10, body_force=0.2, scheme="delta_plus"), threads=1)
    try:
        mass = sim.model.mass.numpy()
        particle = float(mass[sim.state.kind.numpy() == FLUID].max())
        m0 = float(mass[sim.state.kind.numpy() == FLUID].sum())
        sim.advance_to(0.1)
        crossed = sim.boundaries.mass_crossed_by_port()
        assert crossed["inlet"] > 50 * particle  # the flow went through
        assert abs(crossed["inlet"] - crossed["outlet"]) <= 1.01 * particle
        kind, mass = sim.state.kind.numpy(), sim.model.mass.numpy()
        assert abs(float(mass[kind == FLUID].sum()) - m0) <= 1.01 * particle
    finally:
        sim.close()
