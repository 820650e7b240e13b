"""Open boundaries: entry/exit layers, kind transitions, slot recycling, bad input, the wavy
inlet's mass balance and the inflow ramp (the parallel-plate runs: tests/test_parallel_plate.py).

Coarse resolutions only (10 across a 1 mm gap, dx = 0.1 mm); the full-resolution numbers
are produced by ``warpsph validate parallel-plate`` (see docs/open_boundaries.md).
"""

import math

import numpy as np
import pytest

from warpsph.analysis.open_validation import mean_velocity, port_mass_fluxes
from warpsph.boundaries import InletProfile, OpenBoundaries, OpenPort, check_driving
from warpsph.cases.open_channel import open_channel, parallel_plate
from warpsph.errors import CapacityError, ParameterError
from warpsph.kinds import ENTRY, EXIT, FLUID, INACTIVE, WALL
from warpsph.simulation import Simulation

GAP = 1.0e-3
N = 10
DX = GAP / N


def _prescribed_case(length=1.0e-3, mean=1.0e-3):
    profile = InletProfile.poiseuille(mean_velocity=mean)
    return open_channel("test", N, GAP, length, inlet_profile=profile, inlet_pressure=None,
                        outlet_pressure=0.0, force_scale=1e-2)


@pytest.fixture(scope="module")
def prescribed_sim():
    sim = Simulation(_prescribed_case(), threads=1)
    yield sim
    sim.close()


# -- profiles ---------------------------------------------------------------------------------
def test_profiles_values():
    s = np.linspace(0, 1, 129)
    p = InletProfile.poiseuille(mean_velocity=2.0).values(129, 1e-3)
    assert np.allclose(p, 12.0 * s * (1 - s))
    assert np.trapezoid(p, s) == pytest.approx(2.0, rel=1e-4)
    q = InletProfile.poiseuille(flow_rate=3e-6).values(129, 1e-3)  # q / e = 3 mm/s mean
    assert np.trapezoid(q, s) == pytest.approx(3e-3, rel=1e-4)
    assert np.allclose(InletProfile.uniform(0.5).values(5, 1.0), 0.5)
    assert np.allclose(InletProfile.coerce(lambda s: s).values(3, 1.0), [0, 0.5, 1])
    assert np.allclose(InletProfile.from_callable(lambda t: t * 1e3, metres=True).values(3, 2e-3), [0, 1, 2])
    assert np.allclose(InletProfile.coerce([0.0, 1.0, 0.0]).values(5, 1.0), [0, 0.5, 1, 0.5, 0])


def test_entry_layer_profile(prescribed_sim):
    """Entry particles: n = ceil(support/dx) layers upstream of x = 0, each moving at the parabola
    6 U s (1 - s) of its lateral position, after a step as before."""
    sim = prescribed_sim
    n_layers = sim.params.numerics.wall_layers
    assert n_layers == math.ceil(sim.params.support_radius / DX - 1e-9) == 4
    sim.step()
    kind, x, v = sim.state.kind.numpy(), sim.state.x.numpy(), sim.state.v.numpy()
    entry = kind == ENTRY
    assert entry.sum() == n_layers * N
    assert (x[entry, 0] < 0).all() and (x[entry, 0] > -n_layers * DX).all()
    s = x[entry, 1] / GAP
    assert np.allclose(v[entry, 0], 6e-3 * s * (1 - s), rtol=1e-3)  # 129-node table, linear interpolation
    assert np.allclose(v[entry, 1], 0.0)
    assert (kind == EXIT).sum() == n_layers * N


# -- transitions ------------------------------------------------------------------------------
def _move(sim, index, x_new):
    x = sim.state.x.numpy()
    x[index, 0] = x_new
    sim.state.x.assign(x)


def test_kind_transitions_and_recycling():
    sim = Simulation(_prescribed_case(), threads=1)
    try:
        rt = sim.boundaries
        kind, x = sim.state.numpy("kind"), sim.state.numpy("x")  # copies (numpy() views CPU memory)
        sim_ids_before = sim.state.numpy("id")
        assert sorted(sim_ids_before[kind != INACTIVE].tolist()) == list(range(int((kind != INACTIVE).sum())))
        assert (sim_ids_before[kind == INACTIVE] == -1).all()
        n0 = {k: int((kind == k).sum()) for k in (FLUID, ENTRY, EXIT, INACTIVE)}
        length, depth = 1.0e-3, 4 * DX
        # the front entry particle of row 3 crosses the inlet; a fluid particle crosses the outlet;
        # the last exit particle of row 5 leaves the exit layer
        e = int(np.flatnonzero((kind == ENTRY) & np.isclose(x[:, 1], 3.5 * DX) & np.isclose(x[:, 0], -0.5 * DX))[0])
        f = int(np.flatnonzero((kind == FLUID) & np.isclose(x[:, 1], 7.5 * DX) & (x[:, 0] > length - DX))[0])
        o = int(np.flatnonzero((kind == EXIT) & np.isclose(x[:, 1], 5.5 * DX) & (x[:, 0] > length + depth - DX))[0])
        _move(sim, e, 0.01 * DX)
        _move(sim, f, length + 0.01 * DX)
        _move(sim, o, length + depth + 0.01 * DX)
        sim.solver.ensure_grid()
        assert not sim.solver.rebuild_pending
        rt.after_step(0.0)
        kind2, x2 = sim.state.numpy("kind"), sim.state.numpy("x")
        assert kind2[e] == FLUID and kind2[f] == EXIT
        # the exit particle's slot went INACTIVE, onto the free-slot stack, and was popped at
        # once for the replacement entry particle
        new = np.flatnonzero((kind2 == ENTRY) & ((kind == INACTIVE) | (kind == EXIT)))
        assert new.tolist() == [o], "one replacement entry particle, in the recycled slot"
        j = o
        assert x2[j, 0] == pytest.approx(0.01 * DX - depth, abs=1e-9) and x2[j, 1] == pytest.approx(3.5 * DX)
        assert sim.model.mass.numpy()[j] == pytest.approx(sim.model.mass.numpy()[e])
        assert np.allclose(sim.model.wall_velocity.numpy()[j], sim.model.wall_velocity.numpy()[e])
        assert rt.created == 1 and rt.removed == 1
        # ids: the particles that changed kind keep theirs; the new one gets a fresh one
        ids, ids2 = sim_ids_before, sim.state.numpy("id")
        assert ids2[e] == ids[e] and ids2[f] == ids[f]
        assert ids2[j] == sim.model.capacity and ids2[j] not in set(ids2[np.arange(len(ids2)) != j].tolist())
        assert sim.solver.rebuild_pending  # request_rebuild() after a creation
        assert int((kind2 == ENTRY).sum()) == n0[ENTRY]
        assert int((kind2 == FLUID).sum()) == n0[FLUID]  # +1 from the inlet, -1 to the outlet
        assert int((kind2 == EXIT).sum()) == n0[EXIT]  # +1 from the fluid, -1 removed
        assert int((kind2 == INACTIVE).sum()) == n0[INACTIVE]  # one slot freed, one reused
        crossed = rt.mass_crossed_by_port()
        m = float(sim.model.mass.numpy()[e])
        assert crossed["inlet"] == pytest.approx(m) and crossed["outlet"] == pytest.approx(m)
        # the freed slot is reused by the next creation
        e2 = int(np.flatnonzero((kind2 == ENTRY) & np.isclose(x2[:, 1], 1.5 * DX) & np.isclose(x2[:, 0], -0.5 * DX))[0])
        _move(sim, e2, 0.02 * DX)
        free_before = rt.free_slots
        rt.after_step(0.0)
        assert rt.free_slots == free_before - 1 and rt.created == 2
    finally:
        sim.close()


def test_capacity_error_names_slots_needed():
    case = _prescribed_case()
    sim = Simulation(case, threads=1, capacity=len(case.particles))  # no spare slot
    try:
        kind, x = sim.state.kind.numpy(), sim.state.x.numpy()
        e = int(np.flatnonzero((kind == ENTRY) & np.isclose(x[:, 0], -0.5 * DX))[0])
        _move(sim, e, 0.01 * DX)
        with pytest.raises(CapacityError, match=rf"needs at least {len(case.particles) + 1} slots"):
            sim.boundaries.after_step(0.0)
    finally:
        sim.close()


def test_count_conservation_steady_flow():
    """A gradient-driven open channel over ~1 s (~4000 steps, ~400 creations): the layers stay
    full, the active count never changes by more than a few particles, mass in = mass out."""
    case = parallel_plate(0.01, n_across=N, length=2.0e-3)
    sim = Simulation(case, threads=2)
    try:
        rt = sim.boundaries
        n_active0 = sim.n_particles
        n_entry0 = rt.counts()["entry"]
        actives, entries = [], []
        t_end, dt_sample = 1.0, 0.05
        t = 0.0
        while t < t_end - 1e-12:
            t += dt_sample
            sim.advance_to(t)
            c = rt.counts()
            actives.append(c["fluid"] + c["entry"] + c["exit"] + c["wall"])
            entries.append(c["entry"])
        assert rt.created > 300
        assert all(e == n_entry0 for e in entries), "entry layers stay full"
        assert max(abs(a - n_active0) for a in actives) <= 2 * N
        assert abs((rt.created - rt.removed)) <= 2 * N
        crossed = rt.mass_crossed_by_port()
        assert crossed["outlet"] == pytest.approx(crossed["inlet"], rel=0.05)
        f = port_mass_fluxes(sim)
        assert f["outlet"] == pytest.approx(f["inlet"], rel=0.01)
        u = mean_velocity(sim, 1.0e-3, GAP, N)
        assert u == pytest.approx(case.info["mean_velocity_cubic_law"], rel=0.05)  # not yet steady at Re = 8
    finally:
        sim.close()


def test_capacity_error_diagnoses_compressing_fluid():
    """A shortfall with the fluid far from weakly compressible says so (dh/dx = 0.5 at 10 across
    ran out of slots only after it had gone unstable); the original message stays."""
    case = _prescribed_case()
    sim = Simulation(case, threads=1, capacity=len(case.particles))
    try:
        kind, x = sim.state.kind.numpy(), sim.state.x.numpy()
        with pytest.raises(CapacityError, match=r"at attach: \d+, \+0\.0%.*sized for 1%") as calm:
            e = int(np.flatnonzero((kind == ENTRY) & np.isclose(x[:, 0], -0.5 * DX))[0])
            _move(sim, e, 0.01 * DX)
            sim.boundaries.after_step(0.0)
        assert "needs at least" in str(calm.value) and "no longer weakly compressible" not in str(calm.value)
        drho = sim.state.drho.numpy()
        drho[kind == FLUID] = 0.1 * case.params.fluid.density
        sim.state.drho.assign(drho)
        kind, x = sim.state.kind.numpy(), sim.state.x.numpy()
        e = int(np.flatnonzero((kind == ENTRY) & np.isclose(x[:, 0], -1.5 * DX))[0])
        _move(sim, e, 1.01 * DX)
        with pytest.raises(CapacityError, match=r"needs at least .*10\.00%.*no longer weakly compressible"):
            sim.boundaries.after_step(0.0)
    finally:
        sim.close()


# -- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize("profile, message", [
    (InletProfile.uniform(-1e-3), "negative"),
    (InletProfile.from_array([0.0, float("nan"), 0.0]), "not finite"),
    (lambda s: -s, "negative"),
])
def test_bad_inlet_profile(profile, message):
    with pytest.raises(ParameterError, match=message):
        OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 0), velocity=profile)


def test_outlet_no_fluid_can_reach():
    spec = OpenBoundaries([OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 0), velocity=1e-3),
                           OpenPort("out", "outlet", (5e-3, 0), (5e-3, GAP), (1, 0))], DX, 4)
    fluid = np.column_stack([(np.arange(10) + 0.5) * DX, np.full(10, 0.5 * GAP)])
    with pytest.raises(ParameterError, match="no fluid can reach it"):
        spec.check(fluid, np.full(10, FLUID), 3.3 * DX)
    # an outlet pointing back into the fluid has no fluid upstream either
    spec = OpenBoundaries([OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 0), velocity=1e-3),
                           OpenPort("out", "outlet", (1e-3, 0), (1e-3, GAP), (-1, 0))], DX, 4)
    with pytest.raises(ParameterError, match="no fluid can reach it"):
        spec.check(fluid, np.full(10, FLUID), 3.3 * DX)


def test_entry_layers_overlapping_walls():
    # an inlet segment wider than the channel: its layers reach into the wall rows
    spec = OpenBoundaries([OpenPort("in", "inlet", (0, -0.5e-3), (0, GAP), (1, 0), velocity=1e-3),
                           OpenPort("out", "outlet", (1e-3, 0), (1e-3, GAP), (1, 0))], DX, 4)
    walls = np.column_stack([(np.arange(-4, 14) + 0.5) * DX, np.full(18, -0.5 * DX)])
    fluid = np.column_stack([(np.arange(10) + 0.5) * DX, np.full(10, 0.5 * GAP)])
    pos = np.vstack([walls, fluid])
    kinds = np.concatenate([np.full(18, WALL), np.full(10, FLUID)])
    with pytest.raises(ParameterError, match="overlap wall particles"):
        spec.check(pos, kinds, 3.3 * DX)


def test_zero_gradient_no_driving():
    with pytest.raises(ParameterError, match="hydraulic gradient is zero"):
        parallel_plate(0.0, n_across=N, length=2e-3)
    ports = [OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 0), pressure=0.0),
             OpenPort("out", "outlet", (1e-3, 0), (1e-3, GAP), (1, 0), pressure=0.0)]
    with pytest.raises(ParameterError, match="nothing drives the flow"):
        check_driving((0.0, 0.0), ports)
    check_driving((0.0, 0.0), [ports[0], OpenPort("o", "outlet", (1e-3, 0), (1e-3, GAP), (1, 0), pressure=1.0)])
    with pytest.raises(ParameterError, match="gradient must be >= 0"):
        parallel_plate(-0.01, n_across=N, length=2e-3)


def test_port_validation():
    with pytest.raises(ParameterError, match="normal to the segment"):
        OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 1e-3))
    with pytest.raises(ParameterError, match="kind must be"):
        OpenPort("in", "side", (0, 0), (0, GAP), (1, 0))
    with pytest.raises(ParameterError, match="outlet's velocity comes from the fluid"):
        OpenPort("out", "outlet", (0, 0), (0, GAP), (1, 0), velocity=1e-3)
    with pytest.raises(ParameterError, match="at least one inlet and one outlet"):
        OpenBoundaries([OpenPort("in", "inlet", (0, 0), (0, GAP), (1, 0))], DX, 4)

    class GeometryPort:  # duck-typed geometry.Port
        name, kind, p0, p1, direction, layers = "p", "inlet", np.zeros(2), np.array([0.0, GAP]), np.array([1.0, 0]), None

    p = OpenPort.from_port(GeometryPort())
    assert p.width == pytest.approx(GAP) and np.allclose(p.tangent, [0, 1])


def _wavy_inlet_run():
    """Varying-aperture fracture (eq. 17, a = 0.1 mm: throats of 0.55 mm at both ports, walls
    diverging behind the inlet), body-force driven, both layers from the fluid, 10 across, 3000
    steps (0.61 s): fluid counts, crossed mass and layer fluxes every 150 steps."""
    from warpsph.cases import varying_aperture_case

    case = varying_aperture_case(a=1.0e-4, gradient=3.0e-3, n_across=10)
    sim = Simulation(case, threads=2)
    try:
        rt = sim.boundaries
        n0 = rt.counts()["fluid"]
        counts, crossed, fluxes = [], [], []
        for k in range(20):
            while sim.steps < 150 * (k + 1):
                sim.step()
            counts.append(rt.counts()["fluid"])
            crossed.append(rt.mass_crossed_by_port())
            fluxes.append(port_mass_fluxes(sim))
        return n0, counts, crossed, fluxes
    finally:
        sim.close()


@pytest.fixture(scope="module")
def wavy_inlet_run():
    return _wavy_inlet_run()


def test_wavy_inlet_body_force_keeps_the_fluid(wavy_inlet_run):
    """The inlet's from-fluid velocity is fitted along the flow as well and taken on the
    segment; copied from one dx inside, where the channel has widened, the layers fed the
    domain at the slower velocity of the wider section, the deficit made a suction at the inlet
    and the inflow there reversed. Measured (CPU): before, fluid 356 -> 308 (-13.5%); after,
    -2.8%; with the volume correction (kernels/open_volume.py) -0.3% at 0.61 s. Tolerance: the
    count within 5%."""
    n0, counts, _, _ = wavy_inlet_run
    assert min(counts) >= 0.95 * n0, (n0, counts)


def test_wavy_inlet_body_force_mass_balance(wavy_inlet_run):
    """Crossed mass in vs out over the second half within 15%, mean layer fluxes within 25%.
    Without the volume correction the outlet removed ~25% more than the inlet brought in
    (in/out 0.81 at 0.61 s, layer fluxes 0.59 / 0.74 mm^2/s): the continuity equation's bias in
    this non-parallel flow, pushed out through the ports (docs/open_boundaries.md, "The outlet
    drain"); with it, 36 / 36 particles and 0.681 / 0.674 mm^2/s. The 1% of issue 12 is the
    slow test below (over this window one particle is 3% of the crossings)."""
    _, _, crossed, fluxes = wavy_inlet_run
    mid, end = crossed[9], crossed[-1]
    q_in, q_out = end["left"] - mid["left"], end["right"] - mid["right"]
    assert q_in == pytest.approx(q_out, rel=0.15), (q_in, q_out)
    f_in = np.mean([f["left"] for f in fluxes[10:]])
    f_out = np.mean([f["right"] for f in fluxes[10:]])
    assert f_in == pytest.approx(f_out, rel=0.25), (f_in, f_out)


@pytest.mark.slow
def test_wavy_inlet_body_force_mass_balance_long():
    """Issue 12's criterion: the mass flow rates in and out within 1%, as least-squares slopes
    of the crossed mass over 1.2-2.4 s of the same case (~145 particles cross each port in that
    window; the slope, not the two end values, so that no particle half-way across decides
    it), and the mass in the domain within 1% of its start at every sample. The mass in the
    domain weighs each particle by how far it is across a port (reference.port_volume_weight,
    the ramps of kernels/open_volume.py): the FLUID mass alone jumps by up to 2% when a row of
    the outlet's 7 columns turns EXIT together."""
    import reference as R
    from warpsph.cases import varying_aperture_case

    sim = Simulation(varying_aperture_case(a=1.0e-4, gradient=3.0e-3, n_across=10), threads=2)
    try:
        rt = sim.boundaries
        ports = rt.spec.ports
        for port in ports:
            port.depth = rt.spec.depth(port)

        def domain_mass():
            kind, x = sim.state.kind.numpy(), sim.state.x.numpy().astype(np.float64)
            sel = (kind == FLUID) | (kind == ENTRY) | (kind == EXIT)
            w = R.port_volume_weight(x[sel], ports, rt.spec.dx)
            return float(np.sum(w * sim.model.mass.numpy()[sel].astype(np.float64)))

        m0 = domain_mass()
        times, masses, crossed = [], [], []
        for k in range(1, 81):
            sim.advance_to(0.03 * k)
            times.append(sim.time)
            masses.append(domain_mass())
            crossed.append(rt.mass_crossed_by_port())
    finally:
        sim.close()
    t = np.array(times[39:])
    rate_in = np.polyfit(t, [c["left"] for c in crossed[39:]], 1)[0]
    rate_out = np.polyfit(t, [c["right"] for c in crossed[39:]], 1)[0]
    assert rate_in == pytest.approx(rate_out, rel=0.01), (rate_in, rate_out)
    assert min(masses) >= 0.99 * m0 and max(masses) <= 1.01 * m0, (m0, min(masses), max(masses))


# ---------------------------------------------------------------------------- the inflow ramp
def _entry_speeds(sim):
    """(slots, |v| of the entry particles, the inlet profile's speed at their lateral places)."""
    spec = sim.boundaries.spec
    kind, x = sim.state.kind.numpy(), sim.state.x.numpy()[:, :2].astype(np.float64)
    v = np.linalg.norm(sim.state.v.numpy().astype(np.float64), axis=1)
    slots, got, profile = [], [], []
    for port in (p for p in spec.ports if p.kind == "inlet"):
        s, t = port.coords(x)
        mine = np.flatnonzero((kind == ENTRY) & (s < 0.5 * spec.dx) & (s > -spec.depth(port) - spec.dx)
                              & (t >= 0) & (t <= port.width))
        table = port.velocity.values(spec.table_size, port.width)
        slots.append(mine)
        got.append(v[mine])
        profile.append(np.interp(t[mine] / port.width, np.linspace(0, 1, spec.table_size), table))
    return np.concatenate(slots), np.concatenate(got), np.concatenate(profile)


def test_an_inflow_ramp_raises_the_inlet_velocities_smoothly():
    """inflow_ramp_time T: a step's entry particles move at (1 - cos(pi t / T)) / 2 of the
    profile, t the step's start; none at t = 0, all of it from t = T on."""
    from warpsph.cases import orthogonal_intersection_case

    case = orthogonal_intersection_case(inlet_velocity=2e-3, n_across=6, branch_length=0.5e-3,
                                        inflow_ramp_time=1e-3)
    sim = Simulation(case, threads=1)
    try:
        spec = sim.boundaries.spec
        factors = []
        while sim.time < 1.3e-3:
            start = sim.time
            sim.step()
            _, got, profile = _entry_speeds(sim)
            factor = spec.inflow_scale(start)
            assert got == pytest.approx(factor * profile, rel=1e-5, abs=1e-9 * profile.max()), (start, factor)
            factors.append(factor)
        assert factors[0] == 0.0 and factors[-1] == 1.0 and any(0.2 < f < 0.8 for f in factors)
        assert np.all(np.diff(factors) >= 0)
    finally:
        sim.close()
    assert spec.inflow_scale(0.5e-3) == pytest.approx(0.5)


def test_a_run_resumed_inside_the_inflow_ramp_is_bit_for_bit():
    from restarts import resumed_run
    from warpsph.cases import orthogonal_intersection_case

    # dt ~ 1.35e-4 s: 30 steps end inside a 6 ms ramp
    case = orthogonal_intersection_case(inlet_velocity=2e-3, n_across=6, branch_length=0.5e-3,
                                        inflow_ramp_time=6e-3)
    straight = Simulation(case, threads=1)
    for _ in range(30):
        straight.step()
    resumed = resumed_run(case, threads=1, before=12, after=18)
    try:
        assert 0.0 < resumed.boundaries.inflow_scale < 1.0
        for name in ("x", "v", "drho"):
            np.testing.assert_array_equal(getattr(resumed.state, name).numpy(), getattr(straight.state, name).numpy())
    finally:
        straight.close()
        resumed.close()


def test_an_inflow_ramp_needs_a_time_and_a_velocity_driving():
    from warpsph.cases import orthogonal_intersection_case, varying_aperture_case

    with pytest.raises(ParameterError, match="inflow_ramp_time must be a time >= 0"):
        orthogonal_intersection_case(n_across=6, branch_length=0.5e-3, inflow_ramp_time=-1.0)
    with pytest.raises(ParameterError, match="inflow_ramp_time is for driving 'velocity'"):
        varying_aperture_case(n_across=6, inflow_ramp_time=1e-3)


def test_the_density_guard_names_the_ramp_for_an_inflow_switched_on_at_once():
    from warpsph.cases import orthogonal_intersection_case
    from warpsph.guard import _impulsive_start

    for ramp, named in ((0.0, True), (1e-3, False)):
        sim = Simulation(orthogonal_intersection_case(n_across=6, branch_length=0.5e-3, inflow_ramp_time=ramp),
                         threads=1)
        try:
            assert ("inflow_ramp_time" in _impulsive_start(sim)) is named
        finally:
            sim.close()


