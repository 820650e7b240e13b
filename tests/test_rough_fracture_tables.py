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
