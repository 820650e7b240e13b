"""The open-boundary stage kernels (warpsph/kernels/open_layers.py) against numpy references
(tests/reference.py): the entry/exit layers' weighted linear fit over the neighbouring fluid
(and the inlets' 3x3 fit along the flow), and the wall dummies' Shepard density in both
modes (every wall, or only those beside the layers).

The kernels run through the open-boundary runtime's public stage launches on an fp64 open
channel (10 across, both ports taking velocity and density from the fluid) whose fluid
positions are jittered and whose fields are set by hand. The fit is checked twice: exactly
reproducing linear fields (what it is for, independent of the reference), and against the
reference's least-squares solve (numpy.linalg) on a non-linear field to 1e-9 of its scale
(fp64 sums of ~25 terms in another order: roundoff ~1e-14)."""

import dataclasses

import numpy as np
import pytest

import reference as R
from warpsph.cases.open_channel import open_channel
from warpsph.kinds import ENTRY, EXIT, FLUID, WALL
from warpsph.simulation import Simulation

GAP = 1.0e-3
N = 10
DX = GAP / N
TOL = 1e-9


def _sim(wall_density="fluid", seed=0):
    case = open_channel("t", N, GAP, 1.2e-3, viscosity=1.0e-3, density=1000.0, body_force=1e-2, inlet_pressure=None,
                        outlet_pressure=None, precision="fp64")
    case.open_boundaries = dataclasses.replace(case.open_boundaries, wall_density=wall_density)
    sim = Simulation(case, threads=1)
    rng = np.random.default_rng(seed)
    kind = sim.state.kind.numpy()
    x = sim.state.x.numpy().copy()
    fluid = kind == FLUID
    x[fluid, :2] += 0.2 * DX * rng.uniform(-1, 1, (fluid.sum(), 2))
    sim.state.x.assign(x)
    sim.solver.rebuild()
    return sim, rng


def _set(sim, v=None, drho=None):
    if v is not None:
        sim.state.v.assign(np.asarray(v, dtype=np.float64))
    if drho is not None:
        sim.state.drho.assign(np.asarray(drho, dtype=np.float64))


def _layer_reference(sim, x, v, drho, kind):
    """(velocity, drho) the layers should get, per ENTRY/EXIT slot, from reference.layer_fit."""
    spec = sim.boundaries.spec
    inlet, outlet = spec.ports
    cutoff = sim.params.support_radius + sim.params.neighbour_skin
    out = {}
    for i in np.flatnonzero((kind == ENTRY) | (kind == EXIT)):
        port, inward = (inlet, 1.0) if kind[i] == ENTRY else (outlet, -1.0)
        d = np.array([*port.direction, 0.0])
        tangent = np.array([*port.tangent, 0.0])
        t = (x[i, :2] - port.p0) @ port.tangent
        q = np.array([*port.p0, 0.0]) + t * tangent + inward * DX * d
        fit = R.layer_fit(q, x, v, drho, kind, d, tangent, DX, cutoff, along_flow=kind[i] == ENTRY,
                          ds_segment=-1.0)
        assert fit is not None
        out[i] = ((fit[0] @ d) * d, fit[1], q)
    return out


def test_layer_fit_is_exact_for_linear_fields():
    """u = a + b y + c x (normal component) is reproduced on the inlet segment (the fit along
    the flow); at the outlet (lateral fit only, one dx inside) a field linear in y is, and
    so is a density linear in y at both ports."""
    sim, _ = _sim()
    try:
        kind, x = sim.state.kind.numpy().copy(), sim.state.x.numpy().copy()
        v = np.zeros_like(x)
        v[:, 0] = 1e-3 + 2.0 * x[:, 1] + 3.0 * x[:, 0]
        v[:, 1] = 5e-4 - x[:, 1]  # tangential: dropped by the layers (normal component only)
        drho = 0.3 - 40.0 * x[:, 1]
        _set(sim, v, drho)
        layer_state, _ = sim.boundaries.stage_launches()
        layer_state()
        got_v, got_d = sim.state.v.numpy(), sim.state.drho.numpy()
        entry, exit_ = kind == ENTRY, kind == EXIT
        assert entry.sum() == exit_.sum() == 4 * N
        y = x[:, 1]
        # inlet: at the segment x = 0, u = 1e-3 + 2 y
        np.testing.assert_allclose(got_v[entry, 0], 1e-3 + 2.0 * y[entry], rtol=1e-10, atol=1e-16)
        np.testing.assert_array_equal(got_v[entry, 1], 0.0)
        np.testing.assert_allclose(got_d[entry | exit_], 0.3 - 40.0 * y[entry | exit_], rtol=1e-10, atol=1e-14)
        # outlet, with the x-dependence removed: u(q) = 1e-3 + 2 y
        v[:, 0] = 1e-3 + 2.0 * x[:, 1]
        _set(sim, v, drho)
        layer_state()
        np.testing.assert_allclose(sim.state.v.numpy()[exit_, 0], 1e-3 + 2.0 * y[exit_], rtol=1e-10, atol=1e-16)
    finally:
        sim.close()


def test_layer_state_matches_the_reference():
    """A non-linear field: velocity and density of every entry and exit particle as the
    reference's weighted least squares (lateral fit; inlets: 3x3 fit along the flow, at the
    segment), pressures from eq. 7; fluid and walls untouched."""
    sim, rng = _sim(seed=3)
    try:
        kind, x = sim.state.kind.numpy().copy(), sim.state.x.numpy().copy()
        v = np.zeros_like(x)
        v[:, 0] = 1e-3 * (np.sin(3e3 * x[:, 1]) + np.cos(2e3 * x[:, 0])) + 1e-4 * rng.uniform(-1, 1, len(x))
        v[:, 1] = 1e-4 * np.cos(4e3 * x[:, 1])
        drho = 0.1 * np.sin(5e3 * x[:, 1] + 1e3 * x[:, 0]) + 0.01 * rng.uniform(-1, 1, len(x))
        _set(sim, v, drho)
        layer_state, _ = sim.boundaries.stage_launches()
        layer_state()
        got_v, got_d, got_p = sim.state.v.numpy(), sim.state.drho.numpy(), sim.state.pressure.numpy()
        ref = _layer_reference(sim, x, v, drho, kind)
        layers = np.array(sorted(ref))
        ref_v = np.array([ref[i][0] for i in layers])
        ref_d = np.array([ref[i][1] for i in layers])
        # the 3x3 fit matters at the inlet: it differs from the lateral-only one there
        lateral = [R.layer_fit(ref[i][2], x, v, drho, kind, np.array([1.0, 0, 0]), np.array([0, 1.0, 0]), DX,
                               sim.params.support_radius + sim.params.neighbour_skin, False, -1.0)[0][0]
                   for i in layers if kind[i] == ENTRY]
        assert np.max(np.abs(np.array(lateral) - ref_v[kind[layers] == ENTRY, 0])) > 1e-3 * np.abs(ref_v).max()
        assert np.max(np.abs(got_v[layers] - ref_v)) < TOL * np.abs(ref_v).max()
        assert np.max(np.abs(got_d[layers] - ref_d)) < TOL * np.abs(ref_d).max()
        K, rho0 = sim.params.bulk_modulus, sim.params.fluid.density
        np.testing.assert_allclose(got_p[layers], R.pressure(got_d[layers], rho0, K), rtol=1e-12)
        others = (kind == FLUID) | (kind == WALL)
        np.testing.assert_array_equal(got_v[others], v[others])
        np.testing.assert_array_equal(got_d[others], drho[others])
    finally:
        sim.close()


@pytest.mark.parametrize("mode", ["fluid", "ports"])
def test_port_wall_density(mode):
    """Wall dummies take the Shepard average of their fluid, entry and exit neighbours' drho
    (after the layers have theirs): every dummy with such a neighbour in mode "fluid"; in
    mode "ports" only those within the support of a port's layers (laterally and along the
    flow), the others keep their (continuity-integrated) density."""
    sim, rng = _sim(wall_density=mode, seed=5)
    try:
        kind, x = sim.state.kind.numpy().copy(), sim.state.x.numpy().copy()
        drho = 0.05 * np.sin(4e3 * x[:, 0]) + 0.02 * rng.uniform(-1, 1, len(x))
        _set(sim, np.zeros_like(x), drho)
        layer_state, wall_density = sim.boundaries.stage_launches()
        layer_state()
        before = sim.state.drho.numpy().copy()
        wall_density()
        after, pressure = sim.state.drho.numpy(), sim.state.pressure.numpy()
        ref = R.shepard_density(x, before, kind, sim.params.smoothing_length)
        wall = kind == WALL
        reached = wall & np.isfinite(ref)
        support = sim.params.support_radius
        beside = np.zeros(len(x), bool)
        for port in sim.boundaries.spec.ports:
            s, t = port.coords(x)
            depth = sim.boundaries.spec.depth(port)
            lateral = (t >= -support) & (t <= port.width + support)
            along = (s < 0) & (s >= -depth - support) if port.kind == "inlet" else (s >= 0) & (s < depth + support)
            beside |= lateral & along
        chosen = reached if mode == "fluid" else reached & beside
        kept = wall & ~chosen
        assert chosen.sum() > 20 and kept.sum() > 20  # both branches are exercised
        assert np.max(np.abs(after[chosen] - ref[chosen])) < TOL * np.abs(ref[chosen]).max()
        np.testing.assert_allclose(pressure[chosen], R.pressure(after[chosen], sim.params.fluid.density,
                                                                sim.params.bulk_modulus), rtol=1e-12)
        np.testing.assert_array_equal(after[kept], before[kept])
        np.testing.assert_array_equal(after[~wall], before[~wall])
    finally:
        sim.close()


def test_weighted_volume_and_rescale_match_the_reference():
    """kernels/open_volume.py: the weighted volume against reference.open_weighted_volume on a
    jittered state with particles part-way across both ports (weights between 0 and 1), and the
    rescale rho_i -> f rho_i of the fluid only."""
    sim, rng = _sim()
    rt = sim.boundaries
    kind = sim.state.kind.numpy()
    x = sim.state.x.numpy().copy()
    # layer particles and fluid within a dx of the segments, so that the ramps are exercised
    near = (kind == ENTRY) | (kind == EXIT) | (kind == FLUID)
    x[near, 0] += 0.4 * DX * rng.uniform(-1, 1, near.sum())
    sim.state.x.assign(x)
    drho = rng.uniform(-2.0, 2.0, len(kind))
    _set(sim, drho=drho)
    ports = []
    for port in rt.spec.ports:
        port.depth = rt.spec.depth(port)
        ports.append(port)
    mass = sim.model.mass.numpy()
    rho0 = sim.params.fluid.density
    w = R.port_volume_weight(x, ports, DX)
    sel = (kind == ENTRY) | (kind == EXIT) | (kind == FLUID)
    assert ((w[sel] > 0) & (w[sel] < 1)).sum() >= 10, "the ramps must be exercised"
    expected = R.open_weighted_volume(x, mass, drho, kind, rho0, ports, DX)
    assert rt.weighted_volume() == pytest.approx(expected, rel=TOL)
    f = 1.0 + 3.0e-4
    rt._volume_factor.assign(np.array([f]))
    rt._rescale_density()
    after = sim.state.drho.numpy()
    fluid = kind == FLUID
    assert np.allclose(after[fluid], (rho0 + drho[fluid]) * f - rho0, rtol=0, atol=1e-9)
    assert np.array_equal(after[~fluid], drho[~fluid])
    sim.close()


def test_volume_correction_holds_the_reference_volume():
    """With relaxation time 0, after a step the weighted volume of the fluid is back at its value
    at attach, whatever compression the densities had (the layers lie beyond the ramps here)."""
    sim, _ = _sim()
    rt = sim.boundaries
    kind = sim.state.kind.numpy()
    drho = sim.state.drho.numpy().copy()
    drho[kind == FLUID] += 5.0  # a 0.5 % compression the particles do not show
    _set(sim, drho=drho)
    v_ref = rt.reference_volume
    v_before = rt.weighted_volume()
    assert v_before < v_ref * (1 - 4e-3)
    rt.relaxation_time = 0.0
    rt.after_step(1e-6)
    assert rt.weighted_volume() == pytest.approx(v_ref, rel=1e-9)
    sim.close()
