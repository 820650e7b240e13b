"""The pure-Python parts of benchmarks/peer_pysph.py: the example's particle count, the
particle-step arithmetic, the driver-output parsing and the warpsph / PySPH / warpsph order.
No PySPH is built or run here."""

import argparse
import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "benchmarks"))

import peer_pysph  # noqa: E402
import throughput  # noqa: E402


def arange_layout(across, length):
    """The rows exactly as pysph/examples/poiseuille.py's create_particles builds them."""
    dx = 1.0 / across
    ly, lx, ghost_extent = 1.0, length * 1.0, 5 * dx
    xs = np.arange(dx / 2, lx, dx)
    fluid_y = np.arange(dx / 2, ly, dx)
    top_y = np.arange(ly + dx / 2, ly + dx / 2 + ghost_extent, dx)
    bottom_y = np.arange(-dx / 2, -dx / 2 - ghost_extent, -dx)
    return len(xs) * len(fluid_y), len(xs) * (len(top_y) + len(bottom_y))


@pytest.mark.parametrize("across", [10, 20, 40, 60, 80, 160, 320])
@pytest.mark.parametrize("length", [0.4, 1.0])
def test_layout_matches_the_examples_own_construction(across, length):
    layout = peer_pysph.example_layout(across, length)
    assert (layout["fluid"], layout["wall"]) == arange_layout(across, length)
    assert layout["real"] == layout["fluid"] + layout["wall"]


def test_layout_of_the_shipped_example():
    # `pysph run poiseuille` prints "nfluid = 1440, nchannel=240" at its own dx = 1/60, Lx = 0.4
    layout = peer_pysph.example_layout(60, 0.4)
    assert (layout["fluid"], layout["wall"]) == (1440, 240)


def test_particle_steps_per_s():
    assert peer_pysph.particle_steps_per_s(2600, 1000, 4.0) == pytest.approx(650_000.0)
    for steps, seconds in ((0, 1.0), (10, 0.0), (10, -1.0)):
        with pytest.raises(ValueError, match="particle_steps_per_s"):
            peer_pysph.particle_steps_per_s(100, steps, seconds)


def test_parse_result_takes_the_last_marked_line():
    out = "\n".join(["dt = 0.0078125", peer_pysph.RESULT_MARK + json.dumps({"steps": 1}),
                     "Poiseuille flow :: Re = 0.0125", peer_pysph.RESULT_MARK + json.dumps({"steps": 2}), ""])
    assert peer_pysph.parse_result(out) == {"steps": 2}


def test_parse_result_without_a_marked_line_shows_the_output():
    with pytest.raises(RuntimeError, match="no 'PYSPH_PEER_RESULT' line") as err:
        peer_pysph.parse_result("Traceback ...\nImportError: cyarray")
    assert str(err.value).endswith("ImportError: cyarray")


def test_summarise_ratios():
    peer = {"real_particles": 2000, "total_particles": 2500, "steps": 100, "seconds": 0.5}
    s = peer_pysph.summarise([0.9e6, 1.1e6], peer)
    assert s["warpsph_mean"] == pytest.approx(1.0e6)
    assert s["pysph_real"] == pytest.approx(4.0e5)
    assert s["pysph_with_copies"] == pytest.approx(5.0e5)
    assert s["ratio_real"] == pytest.approx(2.5)
    assert s["ratio_with_copies"] == pytest.approx(2.0)
    assert s["warpsph_spread"] == pytest.approx(0.2)


def fake_peer(steps=1000):
    return {"pysph_version": "1.0b2", "across": 40, "length": 1.0, "warmup": 20, "steps": steps, "seconds": 5.2,
            "dt": 0.0078, "setup_seconds": 0.2, "arrays": {"fluid": [1600, 2080], "channel": [400, 520]},
            "real_particles": 2000, "total_particles": 2600, "fluid_neighbours": 26.0, "threads": 2}


def test_compare_interleaves_and_records(monkeypatch):
    calls, recorded = [], []
    versions = {"pysph": "1.0b2", "compyle": "0.9.1", "cython": "3.3.2", "numpy": "2.4.6", "mako": "1.4.3"}
    monkeypatch.setattr(peer_pysph, "ensure_venv", lambda venv: versions)

    def run_pysph(venv, across, steps, warmup=20, threads=2):
        calls.append(("pysph", across, steps, threads))
        return fake_peer(steps)

    def run_worker(spec):
        calls.append(("warpsph", spec["across"], spec["precision"], spec["threads"]))
        rate = 1.0e6 if len([c for c in calls if c[0] == "warpsph"]) == 1 else 1.2e6
        return {"particles": 1920, "steps": 100, "seconds": 1920 * 100 / rate, "particle_steps_per_s": rate}

    monkeypatch.setattr(peer_pysph, "run_pysph", run_pysph)
    args = argparse.Namespace(across=[20, 40, 80, 160], precision=["fp32", "fp64"], peer_threads=2, peer_venv=None,
                              peer_steps=1000, min_steps=30, min_seconds=3.0, no_record=False)
    assert peer_pysph.compare(args, run_worker, record=lambda title, body: recorded.append(body)) == 0
    # a compile-only PySPH run first, then warpsph / PySPH / warpsph at 40 across, fp32, 2 threads
    assert calls == [("pysph", 40, 2, 2), ("warpsph", 40, "fp32", 2), ("pysph", 40, 1000, 2),
                     ("warpsph", 40, "fp32", 2)]
    (table,) = recorded
    assert "2000 (2600 with periodic copies)" in table
    # mean warpsph 1.1e6 over PySPH 2600 * 1000 / 5.2 = 5.0e5 with copies, 2000 * 1000 / 5.2 = 3.85e5 without
    assert "**2.20x** counting PySPH's periodic copies" in table
    assert "2.86x counting only its real particles" in table
    assert "differ by 18%" in table


def test_rounds_alternate_and_take_the_median(monkeypatch):
    """--peer-rounds 3: warpsph / PySPH / warpsph / PySPH / warpsph / PySPH / warpsph; each PySPH
    run against the mean of its two neighbours, and the median of the three ratios."""
    calls, recorded = [], []
    versions = {"pysph": "1.0b2", "compyle": "0.9.1", "cython": "3.3.2", "numpy": "2.4.6", "mako": "1.4.3"}
    monkeypatch.setattr(peer_pysph, "ensure_venv", lambda venv: versions)
    monkeypatch.setattr(peer_pysph, "run_pysph", lambda venv, across, steps, warmup=20, threads=2:
                        calls.append("pysph") or fake_peer(steps))
    rates = iter([1.0e6, 1.2e6, 1.4e6, 1.0e6])  # round ratios (with copies, 5e5): 2.2, 2.6, 2.4

    def run_worker(spec):
        calls.append("warpsph")
        rate = next(rates)
        return {"particles": 1920, "steps": 100, "seconds": 1920 * 100 / rate, "particle_steps_per_s": rate}

    args = argparse.Namespace(across=[40], precision=["fp32"], peer_threads=2, peer_venv=None, peer_steps=1000,
                              min_steps=30, min_seconds=3.0, no_record=False, peer_rounds=3)
    assert peer_pysph.compare(args, run_worker, record=lambda title, body: recorded.append(body)) == 0
    assert calls == ["pysph"] + ["warpsph", "pysph"] * 3 + ["warpsph"]
    (table,) = recorded
    for ratio in ("2.20x", "2.60x", "2.40x"):
        assert f"**{ratio}** counting PySPH's periodic copies" in table
    assert "Median of the 3 rounds: **2.40x** counting the copies (range 2.20-2.60)" in table
    assert "| 7 | warpsph |" in table


def test_throughput_peer_option_calls_compare(monkeypatch):
    seen = {}
    monkeypatch.setattr(peer_pysph, "compare", lambda args, run_worker: seen.update(args=args, rw=run_worker) or 0)
    assert throughput.main(["--peer", "pysph", "--peer-steps", "50", "--no-record"]) == 0
    assert seen["args"].peer_steps == 50 and seen["args"].peer_threads == 2
    assert seen["rw"] is throughput.run_worker
