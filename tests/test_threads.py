"""Chunked multi-threaded launches: full lists give bit for bit the single-threaded result;
half lists (each pair applied to both particles from per-chunk sums) give the same bits for
a given number of threads, and across thread counts differ by the order of summation only."""

import numpy as np
import pytest

import warpsph

STATE = ("x", "v", "drho", "pressure")


def _run(case, threads, pair_lists, steps=40):
    sim = warpsph.Simulation(case, threads=threads, pair_lists=pair_lists)
    assert all(len(launch.commands) == threads for launch in sim.solver.plan.before_dt)
    for _ in range(steps):
        sim.step()
    out = {name: getattr(sim.state, name).numpy().copy() for name in STATE}
    out["time"] = sim.time
    sim.close()
    return out


@pytest.fixture
def small_chunks(monkeypatch):
    import warpsph.launcher

    # chunk even this small case (small launches stay on one thread by default)
    monkeypatch.setattr(warpsph.launcher, "MIN_PARTICLES_PER_CHUNK", 1)
    monkeypatch.setattr(warpsph.launcher, "MIN_PARTICLES_PER_NEIGHBOUR_CHUNK", 1)


@pytest.mark.parametrize("scheme", ["default", "paper"])
def test_full_lists_bitwise_identical_across_threads(scheme, small_chunks):
    case = warpsph.poiseuille(n_across=10, scheme=scheme)
    states = [_run(case, threads, "full") for threads in (1, 2, 3)]
    for other in states[1:]:
        assert other["time"] == states[0]["time"]
        for name in STATE:
            assert np.array_equal(other[name], states[0][name]), name
    # and the run did something: the fluid has started to move
    assert np.abs(states[0]["v"][:, 0]).max() > 0


def test_half_lists_bit_stable_for_a_thread_count(small_chunks):
    """Two runs on the same number of threads agree bit for bit; runs on 1, 2 and 3 threads
    (one, two and three chunk rows of PairSums) agree with the full-list run to roundoff: the
    velocities to ~2e-7 of their scale (fp32 epsilon 6e-8 times a few: each sum of ~35 terms is
    reordered), the positions exactly at 40 steps. The density deviations are themselves sums of
    roundoff at this point of a start-up flow from rest (|drho| ~ 1e-6 rho0, continuity terms
    that cancel), so reordering them changes their last digits by percent of their scale: the
    comparison with float64 (tests/test_regression_half_lists.py) is the test of their accuracy."""
    case = warpsph.poiseuille(n_across=10)
    full = _run(case, 1, "full")
    for threads in (1, 2, 3):
        first, second = _run(case, threads, "half"), _run(case, threads, "half")
        for name in STATE:
            assert np.array_equal(first[name], second[name]), (threads, name)
        assert first["time"] == full["time"]
        np.testing.assert_array_equal(first["x"], full["x"])
        scale = np.abs(full["v"]).max()
        assert scale > 0
        assert np.abs(first["v"] - full["v"]).max() < 1e-6 * scale, threads


def test_neighbour_list_overflow_names_the_shortfall():
    """Particles piled into a fraction of their area overflow the Verlet lists: the error says
    how many neighbours were found, how many fit, and that the run is unstable."""
    import warp as wp

    from warpsph.errors import CapacityError

    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8), threads=1)
    x = sim.state.x.numpy()
    # squeeze every particle towards the channel's centre: ~10x the lattice density
    centre = x.mean(axis=0)
    x = centre + 0.3 * (x - centre)
    wp.copy(sim.state.x, wp.array(x, dtype=sim.state.x.dtype))
    sim.solver.request_rebuild()
    with pytest.raises(CapacityError, match=r"has \d+ neighbours within the query radius, more than the \d+ the lists hold"):
        sim.step()
    sim.close()


def test_chunks_run_once_whichever_thread_claims_them():
    """The launcher's chunks are claimed by the calling thread and the workers in turn: over
    many calls every element is touched once per call (no chunk skipped or run twice), also
    when a worker is kept busy and the calling thread runs its chunks; an error in a chunk
    reaches the caller."""
    import threading

    import warp as wp

    from warpsph.launcher import Launcher, RecordedLaunch

    @wp.kernel
    def bump(a: wp.array(dtype=wp.int32), offset: int):
        i = wp.tid() + offset
        a[i] = a[i] + 1

    n, calls = 1000, 50
    a = wp.zeros(n, dtype=wp.int32, device="cpu")
    launcher = Launcher("cpu", 3)
    launch = RecordedLaunch(bump, n, 5, lambda offset, chunk: [a, offset], "cpu", launcher.workers, 1)
    assert len(launch.commands) == 5
    for _ in range(calls):
        launch()
    gate = threading.Event()
    launcher.workers[0].start(gate.wait)  # this worker is busy until the gate opens
    for _ in range(calls):
        launch()
    gate.set()
    np.testing.assert_array_equal(a.numpy(), 2 * calls)

    class Failing:
        def launch(self):
            raise RuntimeError("chunk failed")

    launch.commands[3] = Failing()
    with pytest.raises(RuntimeError, match="chunk failed"):
        launch()
    launcher.close()


def test_spin_wait_returns_when_the_counter_moves_and_times_out_otherwise(monkeypatch):
    """The native wait (kernels/spin_wait.py) sees a counter that another thread moves while
    it spins -- it holds no GIL, so that thread runs -- and gives up after its spin time
    when nothing moves."""
    import threading
    import time

    import warpsph.spin as spin
    from warpsph.spin import SpinBoard

    monkeypatch.setattr(spin, "spin_policy", spin.SpinPolicy(reader=lambda: 1, cores=2))  # a core to spare

    board = SpinBoard(2, spin_us=200_000.0, grace_us=0.0)  # 0.2 s: far longer than the mover needs
    mover = threading.Thread(target=lambda: (time.sleep(0.01), board.set(1, 5)))
    t0 = time.perf_counter()
    mover.start()
    assert board.wait_while(1, 0)  # returns once slot 1 leaves 0
    waited = time.perf_counter() - t0
    mover.join()
    assert 0.005 < waited < 0.15, waited  # a wait that held the GIL would run its full 0.2 s
    assert board.values[0] == 0  # slots are separate

    short = SpinBoard(1, spin_us=2_000.0, grace_us=0.0)
    t0 = time.perf_counter()
    assert not short.wait_while(0, 0)  # nothing moves it: gives up
    assert time.perf_counter() - t0 < 0.1


def test_no_spinning_while_the_cores_are_oversubscribed(monkeypatch):
    """With more threads runnable than cores a wait returns at once (and the caller sleeps on
    its lock or queue instead); the policy looks again after its interval."""
    import time

    import warpsph.spin as spin

    counts = iter([8, 8, 1])
    policy = spin.SpinPolicy(reader=lambda: next(counts), cores=2)
    monkeypatch.setattr(spin, "spin_policy", policy)
    monkeypatch.setattr(spin, "SPIN_POLICY_INTERVAL_S", 0.05)
    board = spin.SpinBoard(1, spin_us=100_000.0, grace_us=0.0)  # 0.1 s when it spins
    t0 = time.perf_counter()
    assert not board.wait_while(0, 0)
    assert time.perf_counter() - t0 < 0.05  # oversubscribed: no spin
    time.sleep(0.06)
    assert not policy.allowed()  # looked again: still 8 runnable
    time.sleep(0.06)
    t0 = time.perf_counter()
    assert not board.wait_while(0, 0)  # 1 runnable: it spins its whole 0.1 s
    assert time.perf_counter() - t0 > 0.03  # (not ~0: the calibration of its length varies with the load)


@pytest.mark.parametrize("value", ["fast", "-1"])
def test_spin_time_from_the_environment_is_checked(value, monkeypatch):
    from warpsph.errors import ParameterError
    from warpsph.spin import default_spin_us

    monkeypatch.setenv("WARPSPH_SPIN_US", value)
    with pytest.raises(ParameterError, match="WARPSPH_SPIN_US"):
        default_spin_us()


def test_spinning_threads_give_the_same_bits_as_sleeping_ones(small_chunks, monkeypatch):
    """The spin only shortens the wake-ups: chunk c is the same launch into the same reduction
    slot whichever way its thread waited, so two threads give the same bits spinning or not."""
    import warpsph.spin as spin

    monkeypatch.setattr(spin, "spin_policy", spin.SpinPolicy(reader=lambda: 1, cores=2))  # spin whatever the load
    case = warpsph.poiseuille(n_across=10)
    runs = []
    for spin_us in ("0", "500"):
        monkeypatch.setenv("WARPSPH_SPIN_US", spin_us)
        sim = warpsph.Simulation(case, threads=2)
        assert sim.solver.launcher.spin_us == float(spin_us)
        for _ in range(30):
            sim.step()
        runs.append({name: getattr(sim.state, name).numpy().copy() for name in STATE})
        sim.close()
    for name in STATE:
        assert np.array_equal(runs[0][name], runs[1][name]), name


def test_chunks_split_the_list_entries_evenly_and_restart_bit_for_bit(small_chunks):
    """After each list build the neighbour passes' chunks are cut at equal shares of the rows'
    cost (list length + ROW_COST), not of the slots: the walls sit at the end of the slots and
    own all their pairs, so an even split is uneven work. The bounds follow from the lists
    alone, so a run restored from a checkpoint (lists rebuilt from the positions of the last
    build) takes the same bounds and continues bit for bit on two threads."""
    from restarts import resumed_run

    from warpsph.solver import ROW_COST

    case = warpsph.poiseuille(n_across=12, body_force=2.0, neighbour_skin=1.0e-9)  # rebuilt every few steps

    def pair_launch(sim):
        return next(launch for launch in sim.solver.plan.before_dt if launch.name == "rates_morris_pairs")

    ref = warpsph.Simulation(case, threads=2)
    ref.step()
    launch = pair_launch(ref)
    n = launch.n
    assert launch.bounds != [0, n // 2, n]  # the half lists are not even along the slots
    cost = ref.solver.context.neighbours.counts.numpy() + ROW_COST
    lo, mid, hi = launch.bounds
    assert abs(cost[lo:mid].sum() - cost[mid:hi].sum()) <= 2 * cost.max()
    for _ in range(59):
        ref.step()
    assert ref.solver.grid.builds >= 3

    resumed = resumed_run(case, 2, 30, 30)
    assert pair_launch(resumed).bounds == pair_launch(ref).bounds
    for name in STATE:
        assert np.array_equal(getattr(resumed.state, name).numpy(), getattr(ref.state, name).numpy()), name
    ref.close()
    resumed.close()


def test_balance_cuts_at_equal_shares_of_the_cost():
    import warp as wp

    from warpsph.launcher import Launcher

    @wp.kernel
    def touch(a: wp.array(dtype=wp.int32), offset: int):
        i = wp.tid() + offset
        a[i] = a[i] + 1

    a = wp.zeros(1000, dtype=wp.int32, device="cpu")
    launcher = Launcher("cpu", 4)
    launch = launcher.record(touch, 1000, lambda offset, chunk: [a, offset], neighbours=True)
    assert launch.bounds == [0, 250, 500, 750, 1000]
    cost = np.ones(1000)
    cost[:100] = 10.0  # the first 100 rows cost as much as the 900 others
    launcher.balance(cost)
    assert launch.bounds[1] < 100 and launch.bounds[2] <= 100 < launch.bounds[3]
    launch()
    np.testing.assert_array_equal(a.numpy(), 1)  # every row once, whatever the cut
    late = launcher.record(touch, 1000, lambda offset, chunk: [a, offset], neighbours=True)
    assert late.bounds == launch.bounds  # a launch recorded after the balance takes its cut
    launcher.close()
