"""The kernels of the delta_plus and tvf schemes (warpsph/kernels/delta_plus.py,
transport_velocity.py, tvf_state.py, kick_drift_kick.py), through the Solver's public API,
against the O(N^2) float64 numpy references of tests/reference_schemes.py on the perturbed
periodic channel of tests/kernel_setup.py: Sun et al.'s shifting gradient, its ramp next to
entry/exit layers, three delta_plus steps, summation density, the dummies' state from the
fluid, the transport acceleration, the A term, three kick-drift-kick steps, and rest.

Each term is checked at its own scale to 1e-9, as in test_kernels.py."""

import numpy as np
import pytest
import warp as wp

import reference as R
import reference_schemes as RX
import reference_step as RS
from kernel_setup import PAIR_LISTS, RHO0, TOL64, V_SCALE, Setup, rel_err
from test_integrator import periodic_diff, reference_params, reference_state
from warpsph.errors import ParameterError
from warpsph.kinds import ENTRY, FLUID, WALL
from warpsph.params import NumericsParams


def delta_plus(tangential=False, **kw):
    """delta_plus (A = 4) or, with ``tangential``, delta_plus_tangential (A = 8, no wall-normal shift next to walls);
    ``pair_lists`` (in ``kw``): full lists, or half lists with the pair pass (kernels/rates_morris_pairs.py)."""
    if tangential:
        return Setup("morris", "extrapolated", scheme="delta_plus_tangential", shifting=8.0, density_diffusion=0.1, **kw)
    return Setup("morris", "extrapolated", scheme="delta_plus", shifting=4.0, density_diffusion=0.1, **kw)


def tvf(**kw):
    return Setup("morris", "extrapolated", scheme="tvf", **kw)


def pk(s):
    return dict(name=s.kernel, dim=2, periodic_x=s.ch.periodic_x)


def set_array(array, values):
    wp.copy(array, wp.array(np.asarray(values, dtype=array.numpy().dtype), dtype=array.dtype, device="cpu"))


def with_entry_columns(s, width):
    """Make the fluid particles with x < width entry particles (the state and the reference)."""
    x = s.state.x.numpy()[: s.n]
    kind = s.kind.copy()
    kind[(kind == FLUID) & (x[:, 0] < width)] = ENTRY
    full = s.state.kind.numpy().copy()
    full[: s.n] = kind
    set_array(s.state.kind, full)
    s.kind = kind
    s.solver.rebuild()
    return kind


# -- delta+ -----------------------------------------------------------------------------
@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
@pytest.mark.parametrize("tangential", [False, True])
def test_sun_shifting_gradient_and_the_delta_plus_rates(tangential, pair_lists):
    """sum_j [1 + 0.2 (W_ij/W(dx))^4] (m_j/rho0) grad W, tangential next to walls, against the
    reference; continuity with the density diffusion and the momentum equation as the default's;
    the weight is visible (the plain grad C differs by more than 1 %)."""
    s = delta_plus(tangential, body_force=2e-4, repulsion_strength=V_SCALE**2, pair_lists=pair_lists)
    assert s.solver.pair_lists == pair_lists
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    fluid = s.kind == FLUID
    sun = RX.delta_plus_gradient(ref["x"], s.m, RHO0, s.kind, s.h, s.dx, **pk(s), tangential=tangential)
    assert rel_err(got["concentration_gradient"][fluid], sun[fluid]) < TOL64
    assert rel_err(ref["concentration_gradient"][fluid], sun[fluid]) > 1e-2
    for key in ("drho_rate", "accel"):
        assert rel_err(got[key], ref[key]) < TOL64, key
    assert s.params.to_warp().shift_flow_speed == 1


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
@pytest.mark.parametrize("tangential", [False, True])
def test_delta_plus_shift_ramps_off_next_to_entry_and_exit_layers(tangential, pair_lists):
    """A fluid particle's shifting gradient is scaled by min(1, r / support), r its distance to
    the nearest entry/exit particle: zero at the layers, whole one support away (reference)."""
    s = delta_plus(tangential, pair_lists=pair_lists)
    kind = with_entry_columns(s, 1.5 * s.dx)
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got = s.run()
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    fluid = kind == FLUID
    ramp = RX.port_ramp(x, kind, s.h, s.kernel, s.ch.periodic_x)
    assert np.any(fluid & (ramp < 0.5)) and np.any(fluid & (ramp == 1.0))  # both ends are in the test
    unramped = RX.sun_shifting_gradient(x, s.m, RHO0, kind, s.h, s.dx, **pk(s))
    if tangential:
        unramped = RX.wall_tangential(unramped, x, s.m, kind, s.h, **pk(s))
    sun = unramped * ramp[:, None]
    assert rel_err(got["concentration_gradient"][fluid], sun[fluid]) < TOL64
    # the gradient points out of the domain where the support is cut by the layer: the ramp takes it away
    near = fluid & (ramp < 0.3)
    assert np.all(np.linalg.norm(got["concentration_gradient"][near], axis=1)
                  < 0.3 * np.linalg.norm(unramped[near], axis=1) + 1e-30)


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_delta_plus_tangential_shift_is_tangential_next_to_walls(pair_lists):
    """Within half a support of a wall row the gradient has no component along the wall normal n
    (the direction of sum_walls m_j grad_i W_ij), one support away it is whole; in between the
    fraction min(1, 2 (1 - r_w / support)) of it is taken away (reference)."""
    s = delta_plus(True, seed=3, pair_lists=pair_lists)
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got = s.run()
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    fluid = s.kind == FLUID
    plain = RX.sun_shifting_gradient(x, s.m, RHO0, s.kind, s.h, s.dx, **pk(s))
    _, r = R.pair_vectors(x, s.ch.periodic_x)
    support = R.support_radius(s.h, s.kernel)
    r_wall = np.min(np.where((s.kind == WALL)[None, :] & (r > 0), r, np.inf), axis=1)
    near, far = fluid & (r_wall < 0.5 * support), fluid & (r_wall >= support)
    between = fluid & (r_wall >= 0.5 * support) & (r_wall < support)
    assert near.any() and far.any() and between.any()
    g = got["concentration_gradient"]
    gw = R.grad_w(x, s.h, **pk(s), kind=s.kind)
    n = np.einsum("j,ij,ijk->ik", s.m, (s.kind == WALL)[None, :] & (r < support), gw)
    n /= np.maximum(np.linalg.norm(n, axis=1), 1e-300)[:, None]
    scale = np.linalg.norm(plain[near], axis=1)
    assert np.any(np.abs(np.sum(plain[near] * n[near], axis=1)) > 1e-2 * scale)  # a normal part to remove
    assert np.all(np.abs(np.sum(g[near] * n[near], axis=1)) < 1e-9 * scale)
    np.testing.assert_allclose(g[far], plain[far], rtol=1e-9, atol=1e-12 * np.abs(plain).max())
    ref = RX.wall_tangential(plain, x, s.m, s.kind, s.h, **pk(s))
    assert rel_err(g[fluid], ref[fluid]) < TOL64
    assert rel_err(g[between], plain[between]) > 1e-2  # the fade is in the test


def test_the_default_scheme_keeps_its_shift_next_to_layers():
    """The ramp is delta_plus's: the default's grad C next to entry particles is Lind's, whole."""
    s = Setup("morris", "extrapolated", shifting=5.0)
    kind = with_entry_columns(s, 1.5 * s.dx)
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got = s.run()
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    fluid = kind == FLUID
    lind = R.concentration_gradient(x, s.m, RHO0, kind, s.h, **pk(s))
    assert rel_err(got["concentration_gradient"][fluid], lind[fluid]) < TOL64


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
@pytest.mark.parametrize("tangential", [False, True])
def test_three_delta_plus_steps_match_reference(tangential, pair_lists):
    """Predictor-corrector with the density diffusion and Sun's shift at the fluid's max speed
    read back so far (0 at the first step), three steps; the shift is in the test."""
    s = delta_plus(tangential, seed=5, body_force=2e-4, repulsion_strength=V_SCALE**2, plate_velocity=0.5 * V_SCALE,
                   pair_lists=pair_lists)
    s.set_v(s.v0)
    s.solver.update_pressure()
    ref, ref0 = reference_state(s), reference_state(s)
    P = reference_params(s)
    builds = s.solver.grid.builds
    speed = 0.0
    for step in range(3):
        dt = s.solver.step()
        ref, dt_ref, speed = RX.delta_plus_pc_step(ref, P, s.dx, speed, tangential=tangential)
        assert dt == pytest.approx(dt_ref, rel=1e-12), step
    assert s.solver.grid.builds == builds  # the read-back speed is the max since the build
    n, L = s.n, s.ch.periodic_x[1]
    fluid = s.kind == FLUID
    assert np.max(np.abs(periodic_diff(s.state.x.numpy()[:n], ref.x, L))) < 1e-12 * s.dx
    dv = np.max(np.abs(ref.v[fluid] - ref0.v[fluid]))
    assert np.max(np.abs(s.state.v.numpy()[:n] - ref.v)) < 1e-9 * dv
    assert np.max(np.abs(s.state.drho.numpy()[:n] - ref.drho)) < 1e-9 * np.max(np.abs(ref.drho - ref0.drho))
    # without the shift the positions differ by far more than the tolerance
    plain = ref0.copy()
    for _ in range(3):
        plain, _ = RS.pc_step(plain, P)
    assert np.max(np.abs(periodic_diff(plain.x, ref.x, L))) > 1e-6 * s.dx


def test_delta_plus_needs_the_morris_pass():
    with pytest.raises(ParameterError, match="delta_plus.*morris"):
        NumericsParams(dx=1e-4, scheme="delta_plus", viscosity_model="strain")


# -- transport velocity -----------------------------------------------------------------
def tvf_run(s, v, offset):
    """One tvf evaluation (the step's first) at the current positions with v~ - v = ``offset``."""
    s.set_v(v)
    s.set_drho(s.drho0)
    transport = s.solver.plan and s.solver.scheme.transport
    full = np.zeros((s.state.capacity, 3))
    full[: s.n] = offset
    set_array(transport.offset, full)
    got = s.run()
    got["drho"] = s.state.drho.numpy()[: s.n].astype(np.float64)
    got["transport_accel"] = transport.accel.numpy()[: s.n].astype(np.float64)
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    state = RS.State(x, np.array(v, dtype=np.float64), s.drho0.copy(), s.m, s.kind, s.v_wall)
    P = reference_params(s)
    pb = s.params.bulk_modulus
    rv, rdrho, rp, racc, rab = RX.tvf_evaluation(state, P, x, state.v, s.drho0, offset, pb, s.dx)
    return got, dict(v=rv, drho=rdrho, pressure=rp, accel=racc, transport_accel=rab)


def test_tvf_evaluation_matches_reference():
    """Summation density (normalised on the lattice), the dummies' velocity and pressure from
    the fluid, the momentum equation with the A term, and a_b = -p_b sum_j m_j (1/rho_i^2 +
    1/rho_j^2) grad W with p_b = rho0 c0^2."""
    s = tvf(body_force=2e-4, repulsion_strength=V_SCALE**2, plate_velocity=0.5 * V_SCALE)
    rng = np.random.default_rng(3)
    offset = 0.3 * V_SCALE * rng.uniform(-1, 1, (s.n, 3)) * [1, 1, 0]
    got, ref = tvf_run(s, s.v0, offset)
    fluid, wall = s.kind == FLUID, s.kind == WALL
    assert np.max(np.abs(ref["drho"][fluid] - s.drho0[fluid])) > 1.0  # the sum replaced the input densities
    assert rel_err(got["drho"], ref["drho"]) < TOL64
    assert rel_err(got["pressure"], ref["pressure"]) < TOL64
    assert rel_err(got["v"][wall], ref["v"][wall]) < 1e-12
    assert rel_err(got["accel"][fluid], ref["accel"][fluid]) < TOL64
    assert rel_err(got["transport_accel"][fluid], ref["transport_accel"][fluid]) < TOL64
    np.testing.assert_array_equal(got["drho_rate"], 0.0)  # no particle integrates continuity


def test_tvf_transport_stress_term():
    """The A term on its own (offsets on minus offsets off): it is ~1e-4 of the total here."""
    s = tvf()
    rng = np.random.default_rng(4)
    offset = 0.3 * V_SCALE * rng.uniform(-1, 1, (s.n, 3)) * [1, 1, 0]
    got, ref = tvf_run(s, s.v0, offset)
    got0, ref0 = tvf_run(s, s.v0, np.zeros_like(offset))
    fluid = s.kind == FLUID
    term, term_ref = got["accel"] - got0["accel"], ref["accel"] - ref0["accel"]
    assert np.max(np.abs(term_ref[fluid])) > 0
    assert rel_err(term[fluid], term_ref[fluid]) < TOL64


def test_tvf_transport_acceleration_ramps_next_to_entry_layers():
    s = tvf()
    kind = with_entry_columns(s, 1.5 * s.dx)
    got, ref = tvf_run(s, np.zeros_like(s.v0), np.zeros((s.n, 3)))
    fluid = kind == FLUID
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    assert np.any(fluid & (RX.port_ramp(x, kind, s.h, s.kernel, s.ch.periodic_x) < 0.5))
    assert rel_err(got["transport_accel"][fluid], ref["transport_accel"][fluid]) < TOL64


def test_three_kick_drift_kick_steps_match_reference():
    s = tvf(seed=11, body_force=2e-4, repulsion_strength=V_SCALE**2, plate_velocity=0.5 * V_SCALE)
    s.set_v(s.v0)
    s.solver.update_pressure()
    ref, ref0 = reference_state(s), reference_state(s)
    P = reference_params(s)
    pb = s.params.bulk_modulus
    carry = None
    for step in range(3):
        dt = s.solver.step()
        ref, dt_ref, carry, dv = RX.kdk_step(ref, P, pb, s.dx, carry)
        assert dt == pytest.approx(dt_ref, rel=1e-12), step
    n, L = s.n, s.ch.periodic_x[1]
    fluid = s.kind == FLUID
    assert np.max(np.abs(periodic_diff(s.state.x.numpy()[:n], ref.x, L))) < 1e-12 * s.dx
    assert np.max(np.abs(periodic_diff(ref.x, ref0.x, L))) > 1e-6 * s.dx
    dvel = np.max(np.abs(ref.v[fluid] - ref0.v[fluid]))
    assert dvel > 0 and np.max(np.abs(s.state.v.numpy()[:n] - ref.v)) < 1e-9 * dvel
    assert np.max(np.abs(s.state.drho.numpy()[:n] - ref.drho)) < 1e-9 * np.max(np.abs(ref.drho - ref0.drho))
    offset = s.solver.scheme.transport.offset.numpy()[:n]
    assert np.max(np.abs(dv[fluid])) > 0
    assert rel_err(offset[fluid], dv[fluid]) < TOL64
    assert s.solver.plan.carries_evaluation and not s.solver.graphs_captured


def test_tvf_rest_stays_at_rest():
    """Unperturbed lattice, v = 0: summation density normalised on the lattice gives rho0, a_b
    vanishes on it, and five steps leave the particles where they were (to roundoff)."""
    s = tvf(jitter=0.0)
    s.set_v(np.zeros_like(s.v0))
    s.set_drho(np.zeros(s.n))
    x0 = s.state.x.numpy().copy()
    for _ in range(5):
        s.solver.step()
    assert np.max(np.abs(s.state.x.numpy() - x0)) < 1e-9 * s.dx
    assert np.max(np.abs(s.state.v.numpy())) < 1e-12
    assert np.max(np.abs(s.state.drho.numpy()[: s.n][s.kind == FLUID])) < 1e-9 * RHO0


def test_tvf_refuses_what_it_does_not_do():
    with pytest.raises(ParameterError, match="tvf.*morris"):
        NumericsParams(dx=1e-4, scheme="tvf", viscosity_model="strain")
    with pytest.raises(ParameterError, match="no particle shift"):
        NumericsParams(dx=1e-4, scheme="tvf", shifting_coefficient=1.0)
