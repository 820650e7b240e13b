"""`warpsph validate couette|poiseuille`: the table, the JSON, exit codes and error messages."""

import json
import math

import numpy as np
import pytest

import warpsph
from warpsph import cli
from warpsph.analysis import validation
from warpsph.errors import InstabilityError


def run_cli(*argv):
    return cli.main(list(argv))


def test_validate_writes_table_and_json(tmp_path, capsys):
    path = tmp_path / "p.json"
    rc = run_cli("validate", "poiseuille", "--across", "8", "--end-time", "0.03", "--json", str(path), "--quiet")
    out = capsys.readouterr().out
    assert "L2 error" in out and "0.0225" in out
    data = json.loads(path.read_text())
    for key in ("case", "scheme", "particles", "steps", "wall_time_s", "particle_steps_per_s", "dt", "profiles"):
        assert key in data, key
    assert data["case"] == "poiseuille" and data["scheme"] == "default" and data["complete"]
    # 0.0225 s (a paper time) and the end time 0.03 s
    assert [p["t"] for p in data["profiles"]] == [0.0225, 0.03]
    for p in data["profiles"]:
        assert len(p["y"]) == len(p["u_sph"]) == len(p["u_exact"]) == 8
        u, ue = np.array(p["u_sph"]), np.array(p["u_exact"])
        # the stored errors are the errors of the stored profiles
        assert p["l2_rel_error"] == pytest.approx(np.linalg.norm(u - ue) / np.linalg.norm(ue), rel=1e-12)
        assert p["linf_rel_error"] == pytest.approx(np.abs(u - ue).max() / np.abs(ue).max(), rel=1e-12)
    assert data["steps"] > 0 and data["particles"] == 8 * 9 + 2 * 4 * 9
    # 8 across is far too coarse for the 1% target: the command says so through its exit code
    assert rc == 1


def test_paper_scheme_is_reported_not_held_to_target(tmp_path):
    path = tmp_path / "c.json"
    rc = run_cli("validate", "couette", "--scheme", "paper", "--across", "8", "--end-time", "0.0225",
                 "--json", str(path), "--quiet")
    data = json.loads(path.read_text())
    assert data["scheme"] == "paper" and rc == 0
    assert data["profiles"][0]["l2_rel_error"] > 0.01  # the paper's scheme is visibly worse


def test_json_is_valid_when_the_run_stops_early(tmp_path, monkeypatch):
    """An instability after the first profile: the JSON holds that profile and the error."""
    path = tmp_path / "p.json"
    calls = {"n": 0}
    real = warpsph.Simulation.advance_to

    def failing(self, t_end, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:
            raise InstabilityError("non-finite v at particle 3 (injected)")
        return real(self, t_end, *args, **kwargs)

    monkeypatch.setattr(warpsph.Simulation, "advance_to", failing)
    rc = run_cli("validate", "poiseuille", "--across", "6", "--json", str(path), "--quiet")
    assert rc == 3
    data = json.loads(path.read_text())
    assert data["complete"] is False
    assert "InstabilityError" in data["error"] and "injected" in data["error"]
    assert len(data["profiles"]) == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--across", "3"], "n_across must be an integer >= 4"),
        (["--end-time", "0"], "--end-time must be positive"),
        (["--end-time", "-1"], "--end-time must be positive"),
        (["--device", "tpu"], "unknown device 'tpu'"),
    ],
)
def test_bad_input_names_the_parameter(argv, message, capsys, tmp_path):
    rc = run_cli("validate", "poiseuille", *argv, "--json", str(tmp_path / "x.json"), "--quiet")
    assert rc == 2
    assert message in capsys.readouterr().err


def test_sample_times_follow_the_paper():
    case = warpsph.poiseuille(n_across=8)
    times = validation.sample_times("poiseuille", case, None)
    assert [t[0] for t in times] == ["0.0225", "0.045", "0.1125", "steady"]
    label, t_run, t_exact = times[-1]
    assert math.isinf(t_exact)
    # the slowest mode has decayed to 1e-4 of the steady maximum by the steady sampling time
    assert 0.9 < t_run < 1.0
