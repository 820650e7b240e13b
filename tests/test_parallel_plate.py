"""The parallel-plate model with its entry/exit layers (section 4.2 of the paper): a coarse run
against the cubic law and the start-up series, the steady-state detector, the estimate, and a
run continued from its checkpoint.

Coarse resolutions only (10 across a 1 mm gap); the full-resolution numbers come from
``benchmarks/open_boundaries.py`` (see docs/open_boundaries.md).
"""

import json
import math

import numpy as np
import pytest

from warpsph import exact
from warpsph.analysis.open_validation import SteadyStateDetector, validate_parallel_plate
from warpsph.errors import ParameterError

GAP = 1.0e-3
N = 10


def test_open_poiseuille_cubic_law_coarse(tmp_path):
    """Gradient-driven parallel plates (body force, layers take the fluid's velocity: no flow
    rate prescribed), 10 across, 2 mm long, to steady state: within 2.5% of eq. 16 and the
    mass fluxes in and out within 1% (measured: 1.7% and 0.04%); at t = 0.1 s within 3% of the
    start-up series (measured 2.5%: at 10 across the SPH runs ~2% slow throughout)."""
    path = tmp_path / "pp.json"
    result = validate_parallel_plate([0.001], json_path=path, log=None, n_across=N, length=2.0e-3, threads=2)
    run = result["runs"][0]
    assert run["steady_time_s"] is not None and run["steady_time_s"] < 1.5
    assert run["rel_error"] < 0.025
    assert run["mass_balance_rel"] < 0.01
    assert run["startup"]["time"] == pytest.approx(0.1, abs=1e-12)
    assert run["startup"]["rel_error"] < 0.03
    data = json.loads(path.read_text())
    assert data["case"] == "parallel-plate"
    keys = {"gradient", "re", "mean_velocity_sph", "mean_velocity_cubic_law", "rel_error", "mass_flux_in",
            "mass_flux_out", "steady_time_s", "steps", "wall_time_s"}
    assert keys <= set(data["runs"][0])
    assert data["runs"][0]["re"] == pytest.approx(exact.reynolds_number(run["mean_velocity_cubic_law"], GAP, 1e-6))


def test_startup_check_is_the_series_mean():
    """The start-up mean over the probe's n points converges, as n grows, to the gap average of
    Morris et al.'s series, F e^2/(12 nu) [1 - sum_odd k 96/(pi^4 k^4) exp(-k^2 pi^2 nu t/e^2)]."""
    from warpsph.analysis.open_validation import startup_check

    force, nu, t = 9.81e-3, 1.0e-6, 0.1
    k = 2.0 * np.arange(400) + 1.0
    mean = force * GAP**2 / (12 * nu) * (1 - np.sum(96 / (np.pi**4 * k**4) * np.exp(-k**2 * np.pi**2 * nu * t / GAP**2)))
    fine = startup_check(mean, t, force, nu, GAP, 4000)
    assert fine["mean_velocity_series"] == pytest.approx(mean, rel=1e-6) and fine["rel_error"] < 1e-6
    coarse = startup_check(1.01 * mean, t, force, nu, GAP, 10)
    assert coarse["rel_error"] == pytest.approx(abs(1.01 * mean / coarse["mean_velocity_series"] - 1), rel=1e-12)
    # the same 10 points as the SPH's mean, not the gap average: the midpoint rule adds ~1/(2 n^2)
    # on the parabola, 0.5%, which the comparison must not count as error
    assert coarse["mean_velocity_series"] / mean - 1 == pytest.approx(1 / (2 * 10**2), rel=0.2)


def test_cli_estimate_only(capsys):
    from warpsph.cli import main

    rc = main(["validate", "parallel-plate", "--gradient", "0.01", "--gradient", "0.001", "--across", "10",
               "--length", "2e-3", "--estimate-only", "--threads", "1"])
    out = capsys.readouterr().out
    assert "particle-steps" in out and "dh/dx = 0.01" in out and "dh/dx = 0.001" in out
    assert rc == 0


def test_steady_state_detector_noisy_plateau():
    """A signal fluctuating by +-5% whose samples one window apart coincide (the dh/dx = 0.1 run at
    10 across was declared steady at 0.233 s that way, 45% under the cubic law) is not steady."""
    window = 0.1
    det = SteadyStateDetector(window=window, rel_tol=1e-3, min_time=window)
    for k in range(200):
        t = k * window / 20
        det.update(t, 1.0 + 0.05 * math.sin(2 * math.pi * k / 20))  # period = one window
    assert not det.steady
    assert det.last_change > 0.04 and det.window_spread() == pytest.approx(0.1, rel=0.05)
    # a plateau with noise below rel_tol is steady at the first full window past min_time
    det = SteadyStateDetector(window=window, rel_tol=1e-3, min_time=window)
    for k in range(40):
        det.update(k * window / 20, 1.0 + 2e-4 * math.sin(2 * math.pi * k / 7))
    assert det.steady_time == pytest.approx(window)


def test_steady_state_detector():
    tau = 0.1
    det = SteadyStateDetector(window=tau, rel_tol=1e-3)
    t = 0.0
    while not det.update(t, 1.0 - math.exp(-t / tau)) and t < 5:
        t += 0.005
    # change over one tau is e^{-t/tau} (e - 1) <= 1e-3  ->  t = tau ln(1718) = 0.745 s
    assert det.steady_time == pytest.approx(tau * math.log((math.e - 1) / 1e-3), abs=0.006)
    with pytest.raises(ParameterError, match="window"):
        SteadyStateDetector(window=0.0)


@pytest.mark.slow
@pytest.mark.parametrize("gradient", [0.001, 0.01])
def test_parallel_plate_20_across(gradient):
    """20 across (dx = 0.05 mm), the paper's 5 mm plates: within 2% of eq. 16, mass in = out within 1%
    (a few minutes each on two cores)."""
    result = validate_parallel_plate([gradient], log=None, n_across=20, length=5.0e-3, threads=2)
    run = result["runs"][0]
    assert run["steady_time_s"] is not None
    assert run["rel_error"] < 0.02
    assert run["mass_balance_rel"] < 0.01


def test_parallel_plate_continues_from_its_checkpoint(tmp_path):
    """A run stopped part-way and continued from its checkpoint gives the same history, bit for
    bit, as one run straight through; a checkpoint of another gradient is refused by name."""
    from warpsph.analysis.open_validation import run_parallel_plate

    common = dict(n_across=N, length=2.0e-3, threads=1, log=None, startup_time=0.01)
    straight = run_parallel_plate(0.001, max_time=0.03, **common)
    ckpt = tmp_path / "pp.npz"
    interval = GAP**2 / (math.pi**2 * 1.0e-6) / 20  # the monitor's sampling: a twentieth of the window
    first = run_parallel_plate(0.001, max_time=0.01 + interval, checkpoint=ckpt, checkpoint_interval=0.0, **common)
    assert ckpt.exists() and first["steps"] < straight["steps"]
    continued = run_parallel_plate(0.001, max_time=0.03, checkpoint=ckpt, **common)
    assert continued["resumed_at"][0]["steps"] == first["steps"]
    assert continued["steps"] == straight["steps"]
    assert [tuple(s) for s in continued["mean_velocity_history"]] == straight["mean_velocity_history"]
    assert continued["startup"] == straight["startup"]
    assert continued["mass_flux_in"] == straight["mass_flux_in"]
    # run again once ended, from the file a checkpoint_dir names: not stepped, the same answer
    from warpsph.analysis.open_validation import checkpoint_name

    folder = tmp_path / "dir"
    folder.mkdir()
    (folder / checkpoint_name(0.001, N, "default")).write_bytes(ckpt.read_bytes())
    again = run_parallel_plate(0.001, max_time=0.03, checkpoint_dir=folder, **common)
    assert again["steps"] == continued["steps"] and len(again["resumed_at"]) == 2
    assert again["mean_velocity_history"] == continued["mean_velocity_history"]
    for key in ("mean_velocity_sph", "rel_error", "last_relative_change", "mass_flux_in", "mass_flux_out"):
        assert again[key] == continued[key], key
    with pytest.raises(ParameterError, match="another run .*gradient"):
        run_parallel_plate(0.002, max_time=0.03, checkpoint=ckpt, **common)


def test_ctrl_c_stops_a_parallel_plate_run_after_its_sample_with_a_checkpoint(tmp_path, monkeypatch):
    """Ctrl-C during a checkpointed run: the sample under way finishes, its checkpoint is written
    and KeyboardInterrupt names the step; the rerun continues from there to the same history as a
    run straight through."""
    import os
    import signal

    from warpsph.analysis import open_validation
    from warpsph.analysis.open_validation import run_parallel_plate

    common = dict(n_across=N, length=2.0e-3, threads=1, log=None, startup_time=None, max_time=0.02)
    straight = run_parallel_plate(0.001, **common)
    calls = {"n": 0}
    measure = open_validation.mean_velocity

    def mean_velocity_then_ctrl_c(*args):
        calls["n"] += 1
        if calls["n"] == 3:
            os.kill(os.getpid(), signal.SIGINT)   # arrives while the third sample is being taken
        return measure(*args)

    monkeypatch.setattr(open_validation, "mean_velocity", mean_velocity_then_ctrl_c)
    ckpt = tmp_path / "pp.npz"
    with pytest.raises(KeyboardInterrupt, match=r"stopped at t = .*, step \d+; .*pp.npz continues it"):
        run_parallel_plate(0.001, checkpoint=ckpt, checkpoint_interval=1e9, **common)
    monkeypatch.setattr(open_validation, "mean_velocity", measure)
    continued = run_parallel_plate(0.001, checkpoint=ckpt, **common)
    assert len(continued["resumed_at"]) == 1 and continued["resumed_at"][0]["steps"] > 0
    assert continued["mean_velocity_history"][:3] == straight["mean_velocity_history"][:3]
    assert continued["mean_velocity_history"] == straight["mean_velocity_history"]
    assert continued["steps"] == straight["steps"]
