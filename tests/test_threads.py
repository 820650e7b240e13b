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
