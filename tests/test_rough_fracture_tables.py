"""The rough-fracture study's committed tables: they render as Markdown, and the rows say what
docs/rough_fractures.md reads from them (the SPH aperture below the Reynolds equation's)."""

import json
from pathlib import Path

from warpsph.analysis.rough_fracture_study import convergence, forchheimer, markdown_tables

TABLES = Path(__file__).resolve().parents[1] / "benchmarks" / "studies" / "rough_fracture" / "rough_fracture.json"


def test_the_committed_study_renders():
    result = json.loads(TABLES.read_text())
    text = markdown_tables(result)
    rows = [r for r in result["rows"] if not r.get("error")]
    assert len(rows) >= 6
    assert text.count("\n| 0.") >= len(rows)  # one Markdown row per study row (and per fit / pair)
    for r in rows:
        assert 0 < r["e_h_sph_over_mean"] < r["e_h_reynolds_over_mean"]


def test_fits_and_pairs_from_rows():
    base = {"seed": 1, "relative_std": 0.1, "mean_aperture": 2e-4, "body_force": 1.0, "error": None, "particles": 100}
    rows = [dict(base, n_across=10, reynolds_target=re, q_sph=q, re_sph=q / 1e-6, minus_grad_p=1e9 * q + 1e12 * q * q,
                 e_h_sph=1.9e-4) for re, q in ((0.1, 1e-7), (1.0, 1e-6))]
    fit, = forchheimer(rows)
    assert abs(fit["A"] / 1e9 - 1) < 1e-9 and abs(fit["B"] / 1e12 - 1) < 1e-9
    rows.append(dict(rows[0], n_across=15, e_h_sph=1.881e-4))
    pair, = convergence(rows)
    assert (pair["coarse"], pair["fine"]) == (10, 15) and abs(pair["e_h_change"] + 0.01) < 1e-12


def test_the_plan_has_the_large_run_at_the_committed_point():
    """The >= 200k-particle point the committed table holds (sigma 0.2, seed 1, 21 across, Re 1)
    is one the study's own plan runs, so --resume reproduces it rather than another."""
    from warpsph.analysis.rough_fracture_study import fracture_key, plan

    rows = json.loads(TABLES.read_text())["rows"]
    large = [r for r in rows if r.get("particles", 0) >= 200_000]
    assert large
    planned = {(fracture_key(p), p["reynolds"]) for p in plan()}
    for r in large:
        assert (fracture_key(r), r["reynolds_target"]) in planned


def test_resume_continues_each_fracture_from_its_saved_state(tmp_path, monkeypatch):
    """Each fracture's last steady state is kept under OUT/states/, so that a resumed study
    continues its next point from it, as the uninterrupted run would; a point that fails
    drops it, so that the next one starts afresh, as it would have."""
    import numpy as np

    from warpsph.analysis import rough_fracture_study as study
    from warpsph.errors import InstabilityError

    calls = []

    def fake_point(point, start=None, threads=None, log=None):
        calls.append((point["relative_std"], point["reynolds"], None if start is None else start["re_sph"]))
        if point["reynolds"] == 20.0:
            raise InstabilityError("unstable")
        n = 4
        row = {"relative_std": point["relative_std"], "seed": point["seed"], "reynolds_target": point["reynolds"],
               "n_across": point["n_across"], "steady": True, "error": ""}
        state = {"x": np.full((n, 3), point["reynolds"]), "v": np.zeros((n, 3)), "drho": np.zeros(n),
                 "point": dict(point), "body_force": 1.0, "bulk_modulus": 1.0, "re_sph": point["reynolds"],
                 "speed_max": 0.1}
        return row, state

    monkeypatch.setattr(study, "study_point", fake_point)
    monkeypatch.setattr(study, "write_tables", lambda rows, out_dir, stem="rough_fracture": {"rows": rows})
    points = study.plan((0.1, 0.2), (1,), (1.0, 10.0, 20.0), 10, 0)
    first = [p for p in points if p["reynolds"] == 1.0]
    rows = study.run_study(first, tmp_path, log=None)["rows"]
    assert calls == [(0.1, 1.0, None), (0.2, 1.0, None)]
    saved = study.load_state(tmp_path, (0.1, 1, 10))
    assert saved["re_sph"] == 1.0 and np.array_equal(saved["x"], np.full((4, 3), 1.0))
    calls.clear()
    study.run_study(points, tmp_path, log=None, rows=rows)
    # the Re 1 rows are kept; Re 10 continues from the saved Re 1 states, Re 20 from Re 10's
    assert calls == [(0.1, 10.0, 1.0), (0.2, 10.0, 1.0), (0.1, 20.0, 10.0), (0.2, 20.0, 10.0)]
    assert not study.state_path(tmp_path, (0.1, 1, 10)).exists()  # the failed Re 20 point dropped it
