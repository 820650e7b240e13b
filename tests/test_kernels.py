"""The rate passes of warpsph/kernels (through the Solver's public API: the scheme's recorded launches)
against the O(N^2) float64 numpy references of tests/reference.py, on a perturbed periodic
channel of a few hundred particles: EOS (eq. 7), continuity (eq. 8), strain rate (eq. 10),
momentum (eq. 9) with Morris's and the strain-rate viscous term, the repulsive wall force
(eq. 12), and the dummy-velocity models.

Each term is checked at its own scale (the others switched off by the inputs: v = 0 leaves
only pressure, drho = 0 only viscosity), then all together."""

import numpy as np
import pytest
import warp as wp

import reference as R
from kernel_setup import PAIR_LISTS, RHO0, TOL64, Setup, rel_err
from kernel_setup import morris_extrapolated, strain_prescribed  # noqa: F401 (fixtures)
from warpsph.kinds import FLUID, WALL


def test_eos(morris_extrapolated):
    s = morris_extrapolated
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    assert rel_err(got["pressure"], ref["pressure"]) < 1e-13  # one division: ulps
    # K = rho0 c0^2 and p ~ K drho / rho0: the pressures are not trivially small
    assert np.max(np.abs(got["pressure"])) == pytest.approx(s.params.bulk_modulus * 1e-2 / RHO0, rel=0.05)


def test_continuity_and_interactions(morris_extrapolated):
    s = morris_extrapolated
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64
    np.testing.assert_array_equal(got["interactions"], ref["interactions"])
    # wall particles get a continuity rate too (docs/physics.md: every kind)
    assert np.max(np.abs(got["drho_rate"][s.kind == WALL])) > 0


def test_continuity_uses_the_prescribed_wall_velocity(morris_extrapolated):
    """The dummies' extrapolated velocities enter the viscous term only; in eq. 8 a dummy
    moves with its wall (docs/physics.md): the rate differs from the one with the
    extrapolated velocities, and matches the reference that uses v_wall."""
    s = morris_extrapolated
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    pk = dict(h=s.h, name=s.kernel, dim=2, periodic_x=s.ch.periodic_x)
    with_extrapolated = R.density_rate(ref["x"], ref["v"], s.m, s.kind, **pk)
    assert rel_err(with_extrapolated, ref["drho_rate"]) > 1e-3  # the choice is visible in the test
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_density_diffusion(pair_lists):
    """Molteni & Colagrossi's term: at v = 0 the density rate is the diffusion alone; it matches
    the reference, is zero for non-fluid particles and conserves sum_i V_i rho_i over the fluid."""
    s = Setup("morris", "extrapolated", density_diffusion=0.1, pair_lists=pair_lists)
    s.set_v(np.zeros_like(s.v0))
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(np.zeros_like(s.v0))
    assert np.max(np.abs(ref["drho_rate"])) > 0
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64
    np.testing.assert_array_equal(got["drho_rate"][s.kind != FLUID], 0.0)
    fluid = s.kind == FLUID
    volume = s.m / (RHO0 + s.drho0)
    assert abs(np.sum(volume[fluid] * got["drho_rate"][fluid])) < 1e-12 * np.sum(
        volume[fluid] * np.abs(got["drho_rate"][fluid]))


def test_concentration_gradient(morris_extrapolated):
    """grad C = sum_j (m_j / rho0) grad W for the fluid (the shifting gradient), against the reference;
    zero on the unperturbed lattice, where the dummies complete every support."""
    s = morris_extrapolated
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    fluid = s.kind == FLUID
    assert rel_err(got["concentration_gradient"][fluid], ref["concentration_gradient"][fluid]) < TOL64
    lattice = Setup("morris", "extrapolated", jitter=0.0)
    lattice.set_v(np.zeros_like(lattice.v0))
    lattice.set_drho(np.zeros(lattice.n))
    g = lattice.run()["concentration_gradient"][fluid]
    assert np.max(np.abs(g)) < 1e-9 * np.max(np.abs(ref["concentration_gradient"][fluid]))


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_summation_density(pair_lists):
    """The re-initialisation sum: sum_j m_j W_ij - rho0 for the fluid (self included), the
    others' drho kept; on the perturbed lattice it differs from drho by percent-level amounts."""
    s = Setup("morris", "extrapolated", pair_lists=pair_lists)
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    s.solver.reinitialise_density()
    got = s.state.drho.numpy()[: s.n].astype(np.float64)
    x = s.state.x.numpy()[: s.n].astype(np.float64)
    ref = R.summation_density(x, s.drho0, s.m, s.kind, s.h, RHO0, s.kernel, 2, s.ch.periodic_x)
    fluid = s.kind == FLUID
    assert np.max(np.abs(ref[fluid])) > 1.0  # the jittered lattice: ~1 % of rho0, not roundoff
    assert np.max(np.abs(got - ref)) < 1e-9 * RHO0
    np.testing.assert_array_equal(got[~fluid], s.drho0[~fluid])


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_density_reinit_every_replaces_fluid_density(pair_lists):
    """With density_reinit_every = 2 the second step ends with the fluid's drho equal to the
    sum at the new positions (and the pressures their EOS); the first step does not."""
    s = Setup("morris", "extrapolated", density_reinit_every=2, pair_lists=pair_lists)
    s.set_v(s.v0)
    s.solver.step()
    n = s.n
    fluid = s.kind == FLUID
    pk = (s.kernel, 2, s.ch.periodic_x)

    def summed():
        x = s.state.x.numpy()[:n].astype(np.float64)
        return R.summation_density(x, s.state.drho.numpy()[:n], s.m, s.kind, s.h, RHO0, *pk)

    assert np.max(np.abs(s.state.drho.numpy()[:n][fluid] - summed()[fluid])) > 1e-3
    s.solver.step()
    drho = s.state.drho.numpy()[:n]
    assert np.max(np.abs(drho[fluid] - summed()[fluid])) < 1e-9 * RHO0
    np.testing.assert_allclose(s.state.pressure.numpy()[:n], R.pressure(drho, RHO0, s.params.bulk_modulus),
                               rtol=1e-12, atol=1e-15)


def test_strain_rate(strain_prescribed):
    s = strain_prescribed
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    assert rel_err(got["strain"], ref["strain"]) < TOL64
    # symmetric, and the 2/3 of the paper is applied (trace = (2 - 4/3) div in 2D)
    np.testing.assert_allclose(got["strain"], np.transpose(got["strain"], (0, 2, 1)), rtol=0, atol=1e-15)
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64  # the strain pass computes eq. 8 too


@pytest.mark.parametrize("which", ["morris", "strain"])
def test_momentum_pressure_term_only(which, morris_extrapolated, strain_prescribed):
    """Fluid at rest (v = 0, no force): a = -sum m (p_i/rho_i^2 + p_j/rho_j^2) grad W (plus, for
    the strain fixture, the small viscous stress of its moving upper plate)."""
    s = morris_extrapolated if which == "morris" else strain_prescribed
    v = np.zeros_like(s.v0)
    s.set_v(v)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(v)
    assert rel_err(got["accel"], ref["accel"]) < TOL64
    np.testing.assert_array_equal(got["accel"][s.kind != FLUID], 0.0)


@pytest.mark.parametrize("which", ["morris", "strain"])
def test_momentum_viscous_term_only(which, morris_extrapolated, strain_prescribed):
    """drho = 0 (p = 0) and no force: a is the viscous term alone."""
    s = morris_extrapolated if which == "morris" else strain_prescribed
    s.set_v(s.v0)
    s.set_drho(np.zeros(s.n))
    got, ref = s.run(), s.reference(s.v0)
    assert np.max(np.abs(got["pressure"])) == 0.0
    assert rel_err(got["accel"], ref["accel"]) < TOL64


@pytest.mark.parametrize("which", ["morris", "strain"])
def test_momentum_all_terms(which, morris_extrapolated, strain_prescribed):
    s = morris_extrapolated if which == "morris" else strain_prescribed
    s.set_v(s.v0)
    s.set_drho(s.drho0)
    got, ref = s.run(), s.reference(s.v0)
    assert rel_err(got["accel"], ref["accel"]) < TOL64
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_body_force_and_rest(pair_lists):
    """Fluid at rest on the unperturbed lattice, drho = 0: every rate vanishes exactly except
    a = F for the fluid (the kernel adds F after the sum)."""
    s = Setup("morris", "extrapolated", body_force=2e-4, jitter=0.0, pair_lists=pair_lists)
    s.set_v(np.zeros_like(s.v0))
    s.set_drho(np.zeros(s.n))
    got = s.run()
    fluid = s.kind == FLUID
    np.testing.assert_array_equal(got["accel"][fluid], np.tile([2e-4, 0.0, 0.0], (fluid.sum(), 1)))
    np.testing.assert_array_equal(got["accel"][~fluid], 0.0)
    np.testing.assert_array_equal(got["drho_rate"], 0.0)
    assert got["accel_max"] == pytest.approx(2e-4, rel=1e-15)


@pytest.mark.parametrize("which, pair_lists", [("morris", "full"), ("morris", "half"), ("strain", "full")])
def test_repulsive_wall_force(which, pair_lists):
    """The lowest fluid row pushed to 0.55 dx .. 0.75 dx from the first dummy row (r < r0 =
    dx), with D = 1e-6 m^2/s^2: the repulsion is then the largest term; its contribution
    (run with D minus run with D = 0) is compared on its own, and the total too."""
    s = Setup(which, "extrapolated", repulsion_strength=1e-6, seed=2, pair_lists=pair_lists)
    s0 = Setup(which, "extrapolated", repulsion_strength=0.0, seed=2, pair_lists=pair_lists)
    for setup in (s, s0):
        x = setup.state.x.numpy()
        low = np.flatnonzero((setup.kind == FLUID) & (setup.ch.x[:, 1] < setup.dx))
        x[low, 1] = -0.5 * setup.dx + np.linspace(0.55, 0.75, len(low)) * setup.dx
        wp.copy(setup.state.x, wp.array(x, dtype=setup.state.x.dtype, device="cpu"))
        setup.solver.rebuild()
        setup.set_v(setup.v0)
        setup.set_drho(setup.drho0)
    got, ref = s.run(), s.reference(s.v0)
    got0, ref0 = s0.run(), s0.reference(s0.v0)
    # the configuration really has fluid-wall pairs closer than r0
    x = ref["x"]
    _, r = R.pair_vectors(x, s.ch.periodic_x)
    close = (s.kind == FLUID)[:, None] & (s.kind == WALL)[None, :] & (r < s.dx)
    assert close.sum() >= 10
    assert rel_err(got["accel"] - got0["accel"], ref["accel"] - ref0["accel"]) < TOL64
    assert rel_err(got["accel"], ref["accel"]) < TOL64
    # it repels: the lowest row is pushed up (+y), by more than everything else
    low = np.flatnonzero((s.kind == FLUID) & (s.ch.x[:, 1] < s.dx))
    assert np.all((got["accel"] - got0["accel"])[low, 1] > 0)


@pytest.mark.parametrize("pair_lists", PAIR_LISTS)
def test_fp32_against_reference(pair_lists):
    """One float32 run: each pair term is computed to ~6e-8 relative, but the sums of ~35
    terms of both signs cancel, so a few 1e-7 of the total's scale is what fp32 gives
    (measured 4e-7 for a, 3.5e-7 for drho/dt, 9e-7 for the dummy velocities); 1e-4 is the
    bound asked of fp32 runs and still catches any wrong term."""
    s = Setup("morris", "extrapolated", precision="fp32", pair_lists=pair_lists)
    s.set_v(s.v0)
    got = s.run()
    v_in = s.v0.astype(np.float32).astype(np.float64)  # the fp32-rounded inputs
    ref = s.reference(v_in)
    errs = {k: rel_err(got[k], ref[k]) for k in ("pressure", "drho_rate", "accel")}
    errs["v_wall"] = rel_err(got["v"][s.kind == WALL], ref["v"][s.kind == WALL])
    for k, e in errs.items():
        assert e < 1e-4, (k, errs)
