"""The predictor-corrector step (warpsph.solver.Solver.step with the kernels of
warpsph/kernels/integrate.py) against tests/reference.pc_step, rest states, and forced dt."""

import warnings

import numpy as np
import pytest
import warp as wp

import reference as R
import reference_step as RS
import warpsph
from kernel_setup import MU, RHO0, V_SCALE, Setup
from warpsph.kinds import FLUID, WALL


def reference_params(s):
    P = s.params
    return RS.Params(rho0=RHO0, mu=MU, K=P.bulk_modulus, h=s.h, c0=P.sound_speed, kernel=s.kernel, dim=2,
                    periodic_x=s.ch.periodic_x, body_force=s.body_force, D=s.D, r0=s.dx,
                    viscosity=s.viscosity_model, wall_mode=s.wall_mode, density_diffusion=s.density_diffusion,
                    shifting=s.shifting, shift_max=P.numerics.shift_max_fraction * s.dx,
                     morris_regularisation=P.numerics.morris_regularisation)


def reference_state(s):
    n = s.n
    st = s.state
    return RS.State(x=st.x.numpy()[:n].astype(np.float64), v=st.v.numpy()[:n].astype(np.float64),
                   drho=st.drho.numpy()[:n].astype(np.float64), m=s.m.copy(), kind=s.kind.copy(),
                   v_wall=s.v_wall.copy())


def periodic_diff(a, b, L):
    d = a - b
    d[:, 0] -= L * np.round(d[:, 0] / L)
    return d


# Three steps: each step's rates are reproduced to ~1e-15 (test_kernels), the updates are
# a few multiply-adds, so x, v and drho after three steps agree to roundoff. Tolerances,
# relative to each field's own scale: x to 1e-12 of dx (positions ~1e-3 m carry 1e-19 m
# absolute roundoff), v and drho to 1e-9 of their largest change over the three steps.
@pytest.mark.parametrize("viscosity_model,wall_velocity,extras", [
    ("morris", "extrapolated", {}),
    ("strain", "prescribed", {}),
    ("morris", "extrapolated", {"density_diffusion": 0.1, "shifting": 2.0}),
    ("strain", "extrapolated", {"density_diffusion": 0.1, "shifting": 10.0}),
])
def test_three_steps_match_reference(viscosity_model, wall_velocity, extras):
    s = Setup(viscosity_model, wall_velocity, body_force=2e-4, repulsion_strength=V_SCALE**2,
              plate_velocity=0.5 * V_SCALE, seed=11, **extras)
    s.set_v(s.v0)
    s.solver.update_pressure()
    ref = reference_state(s)
    ref0 = ref.copy()
    P = reference_params(s)
    L = s.ch.periodic_x[1]
    for step in range(3):
        dt = s.solver.step()
        ref, dt_ref = RS.pc_step(ref, P)
        assert dt == pytest.approx(dt_ref, rel=1e-12), step
    assert dt == pytest.approx(0.125 * s.h**2 / (MU / RHO0), rel=1e-12)  # eq. 14 binds here
    n = s.n
    x = s.state.x.numpy()[:n]
    v = s.state.v.numpy()[:n]
    drho = s.state.drho.numpy()[:n]
    fluid = s.kind == FLUID
    assert np.max(np.abs(periodic_diff(x, ref.x, L))) < 1e-12 * s.dx
    dv = np.max(np.abs(ref.v[fluid] - ref0.v[fluid]))
    ddrho = np.max(np.abs(ref.drho - ref0.drho))
    assert dv > 0 and ddrho > 0
    assert np.max(np.abs(v - ref.v)) < 1e-9 * dv  # wall rows too: the stage-2 dummy velocities
    assert np.max(np.abs(drho - ref.drho)) < 1e-9 * ddrho
    # walls did not move; fluid did
    wall = s.kind == WALL
    np.testing.assert_array_equal(x[wall], ref0.x[wall])
    assert np.max(np.abs(periodic_diff(x[fluid], ref0.x[fluid], L))) > 0
    assert s.state.time == pytest.approx(3 * dt, rel=1e-14) and s.state.step == 3
    # the pressure is the EOS of the new density (written by the corrector)
    np.testing.assert_allclose(s.state.pressure.numpy()[:n], R.pressure(drho, RHO0, s.params.bulk_modulus),
                               rtol=1e-13, atol=0)


@pytest.mark.parametrize("viscosity_model,wall_velocity", [("morris", "extrapolated"), ("strain", "prescribed")])
def test_rest_stays_at_rest(viscosity_model, wall_velocity):
    """Unperturbed periodic lattice, v = 0, drho = 0, no force: every rate is exactly zero, so
    five steps leave x, v, drho bitwise unchanged (and dt is the static minimum)."""
    s = Setup(viscosity_model, wall_velocity, jitter=0.0)
    s.set_v(np.zeros_like(s.v0))
    s.set_drho(np.zeros(s.n))
    s.solver.update_pressure()
    x0 = s.state.x.numpy().copy()
    for _ in range(5):
        dt = s.solver.step()
    np.testing.assert_array_equal(s.state.x.numpy(), x0)
    np.testing.assert_array_equal(s.state.v.numpy(), 0.0)
    np.testing.assert_array_equal(s.state.drho.numpy(), 0.0)
    assert dt == pytest.approx(min(s.params.viscous_dt_limit, s.params.acoustic_dt_limit), rel=1e-15)


def test_dt_max_shortens_the_step():
    s = Setup("morris", "extrapolated", jitter=0.0)
    dt = s.solver.step(dt_max=1e-5)
    assert dt == 1e-5 and s.state.time == 1e-5


# ---------------------------------------------------------------------- forced dt
# 20 across: h = 5.5e-5 m, viscous limit 0.125 h^2/nu = 3.78e-4 s, acoustic 0.25 h/c0 =
# 3.07e-3 s (c0 = 4.47e-3 m/s), force 0.25 sqrt(h/F) = 0.131 s.
@pytest.mark.parametrize("fixed_dt,broken", [
    (1e-3, ["viscous limit"]),
    (5e-3, ["viscous limit", "acoustic limit"]),
    (1.0, ["viscous limit", "acoustic limit", "force limit"]),
])
def test_fixed_dt_warns_naming_the_limit(fixed_dt, broken):
    with pytest.warns(UserWarning) as record:
        case = warpsph.poiseuille(n_across=20, fixed_dt=fixed_dt)
    message = " ".join(str(w.message) for w in record)
    for name in ("viscous limit", "acoustic limit", "force limit"):
        assert (name in message) == (name in broken), (name, message)
    assert case.params.check_fixed_dt() and len(case.params.check_fixed_dt()) == len(broken)
    assert case.params.time_step(123.0) == fixed_dt


def test_fixed_dt_acoustic_only():
    """A stiff fluid (c0 = 1 m/s): 1e-4 s breaks only the acoustic limit 0.25 h/c0 = 1.4e-5 s."""
    fluid = warpsph.FluidParams(sound_speed=1.0)
    numerics = warpsph.NumericsParams(dx=5e-5, fixed_dt=1e-4)
    scales = warpsph.FlowScales(velocity=2.5e-5, length=1e-3, body_force=2e-4)
    with pytest.warns(UserWarning, match=r"acoustic limit 0\.25 h/c0") as record:
        warpsph.resolve(fluid, numerics, scales, body_force=(2e-4, 0.0))
    assert "viscous" not in str(record[0].message) and "force" not in str(record[0].message)


def test_fixed_dt_within_limits_is_silent_and_used():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        case = warpsph.poiseuille(n_across=4, fixed_dt=1e-4)  # h = 2.75e-4: viscous limit 9.5e-3 s
    assert case.params.check_fixed_dt() == []
    sim = warpsph.Simulation(case, threads=1)
    try:
        assert sim.step() == 1e-4
        assert sim.step() == 1e-4
        assert sim.time == pytest.approx(2e-4, rel=1e-12)
    finally:
        sim.close()


# ---------------------------------------------------------------------- precision
T_END = 0.0225  # s: 60 steps of the viscous limit, early start-up (u_max = 4.5e-6 m/s, 0.18 of steady)


@pytest.fixture(scope="module")
def poiseuille_profiles():
    out = {}
    for precision in ("fp32", "fp64"):
        case = warpsph.poiseuille(n_across=20, precision=precision)
        sim = warpsph.Simulation(case, threads=2)
        try:
            sim.advance_to(T_END)
            y, u = sim.profile()
        finally:
            sim.close()
        out[precision] = (case, sim.steps, y, u)
    return out


def test_fp32_and_fp64_agree(poiseuille_profiles):
    """The drho formulation keeps float32 right (docs/physics.md): the two profiles agree to
    1e-4 of u_max (measured 2.6e-7) -- a float32 run evolving rho itself would not."""
    _, steps32, y32, u32 = poiseuille_profiles["fp32"]
    _, steps64, y64, u64 = poiseuille_profiles["fp64"]
    assert steps32 == steps64 == 60
    np.testing.assert_array_equal(y32, y64)
    assert np.max(np.abs(u32 - u64)) < 1e-4 * np.max(np.abs(u64))


@pytest.mark.parametrize("precision", ["fp32", "fp64"])
def test_poiseuille_matches_morris_series(poiseuille_profiles, precision):
    """Both within 1% relative L2 of the series solution (measured 0.83% for both: the
    discretisation error at 20 across, not the precision)."""
    case, _, y, u = poiseuille_profiles[precision]
    exact = case.exact(y, T_END)
    np.testing.assert_allclose(exact, RS.morris_series(y, T_END, 2e-4, 1e-3, 1e-6), rtol=1e-10, atol=1e-15)
    err = np.linalg.norm(u - exact) / np.linalg.norm(exact)
    assert err < 0.01, err
    assert np.max(exact) > 0.15 * 2.5e-5  # the flow has started: the test is not of a fluid at rest


def test_check_finite_stops_a_run_that_is_no_longer_weakly_compressible():
    """A fluid density 15 % off rho0 (the sound speed is sized for 1 %) and a collapsed force
    step (eq. 13 far below the static limits) each raise InstabilityError saying what and where."""
    from warpsph.errors import InstabilityError

    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8), threads=1)
    try:
        sim.check_finite()  # the fresh state passes
        drho = sim.state.drho.numpy()
        fluid = np.flatnonzero(sim.state.kind.numpy() == FLUID)
        drho[fluid[3]] = 0.15 * RHO0
        wp.copy(sim.state.drho, wp.array(drho, dtype=sim.state.drho.dtype, device="cpu"))
        with pytest.raises(InstabilityError, match=rf"density of fluid particle {fluid[3]} at \(.*\) m deviates 15\.0% from rho0"):
            sim.check_finite()
        drho[fluid[3]] = 0.0
        wp.copy(sim.state.drho, wp.array(drho, dtype=sim.state.drho.dtype, device="cpu"))
        static = min(sim.params.viscous_dt_limit, sim.params.acoustic_dt_limit)
        # |a| such that 0.25 sqrt(h/|a|) = static / 1000
        sim.solver.accel_max = sim.params.smoothing_length * (0.25 / (static * 1e-3)) ** 2
        with pytest.raises(InstabilityError, match="time step collapsed"):
            sim.check_finite()
    finally:
        sim.close()
