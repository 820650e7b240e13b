"""The pure parts of benchmarks/reynolds.py and benchmarks/wavy_periodic.py, and one short row of
each: the body force of a cell Reynolds number, the scheme specs, the nearest-neighbour measure
on a lattice, the finite-element lookup, and rows that run, sample and render."""

import json
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "benchmarks"))

import reynolds  # noqa: E402
import wavy_periodic  # noqa: E402
from warpsph.kinds import FLUID, WALL  # noqa: E402


def test_body_force_gives_the_cell_reynolds_number():
    for cell_re, across in ((5, 20), (30, 40)):
        force = reynolds.body_force_for(cell_re, across)
        u_max = force * reynolds.GAP**2 / (8 * reynolds.NU)
        assert u_max * (reynolds.GAP / across) / reynolds.NU == pytest.approx(cell_re, rel=1e-12)


def test_scheme_specs():
    assert reynolds.parse_scheme("delta_plus") == ("delta_plus", {})
    assert reynolds.parse_scheme("delta_plus:density_diffusion=0,precision=fp64") == (
        "delta_plus", {"density_diffusion": 0, "precision": "fp64"})
    with pytest.raises(SystemExit, match="key=value"):
        reynolds.parse_scheme("default:oops")


def test_nearest_neighbours_on_a_periodic_lattice():
    dx, n = 1e-4, 10
    X, Y = np.meshgrid((np.arange(n) + 0.5) * dx, (np.arange(n) + 0.5) * dx)
    x = np.column_stack([X.ravel(), Y.ravel(), np.zeros(n * n)])
    kind = np.full(n * n, FLUID)
    kind[:n] = WALL
    d = reynolds.nearest_neighbour_distances(x, kind, n * dx)
    assert len(d) == n * (n - 1)
    np.testing.assert_allclose(d, dx, rtol=1e-9)


def test_a_short_row_samples_and_renders(monkeypatch):
    monkeypatch.setattr(reynolds, "TIMES", [0.0005, 0.001])
    seen = []
    row = reynolds.run_row("delta_plus", 8, 5.0, None, "fp32", 1, lambda r: seen.append(len(r["samples"])))
    assert [s["tau"] for s in row["samples"]] == [0.0005, 0.001] and seen[-1] == 2 and not row["error"]
    assert row["resolved_scheme"] == "delta_plus" and row["samples"][-1]["steps"] > 0
    text = reynolds.table([row], "(partial)")
    assert "| delta_plus | 8 |" in text and text.endswith("(partial)")


def test_fem_lookup_takes_the_finest_converged_mesh(tmp_path):
    rows = [{"a": 1e-4, "re_target": 10.0, "v_ratio": 0.60, "mesh": [32, 24]},
            {"a": 1e-4, "re_target": 10.0, "v_ratio": 0.61, "mesh": [64, 48]},
            {"a": 1e-4, "re_target": 10.0, "v_ratio": 0.99, "mesh": [128, 96], "converged": False}]
    path = tmp_path / "fem.json"
    path.write_text(json.dumps({"rows": rows}))
    assert wavy_periodic.fem_lookup(path) == {(100, 10.0): 0.61}
    assert wavy_periodic.fem_lookup(tmp_path / "missing.json") == {}
    committed = wavy_periodic.fem_lookup(wavy_periodic.FEM_DEFAULT)
    assert committed[(0, 1.0)] == pytest.approx(1.0, rel=1e-9)  # a = 0: the cubic law


def test_a_short_wavy_row():
    fem = {(50, 1.0): 0.9}
    row = wavy_periodic.run_row("delta_plus", 5e-5, 1.0, 12, 0.002, 2, 1, fem, lambda r: None)
    assert not row["error"] and len(row["history"]) == 2 and row["fem"] == 0.9
    assert row["fem_error"] == pytest.approx(row["v_ratio"] / 0.9 - 1.0)
    # the mass-flux V differs from sum (m/rho) u only by the density deviation (~1e-4 this early)
    assert row["v_ratio_mass"] == pytest.approx(row["v_ratio"] * (1.0 + row["drho_mean"]), rel=2e-3)
    text = wavy_periodic.table([row])
    assert "| delta_plus | 0.05 | 1 |" in text
    assert f"| {row['v_ratio_mass'] / 0.9 - 1.0:+.2%} |" in text


def test_the_cost_table_runs_each_spec_on_its_lists():
    """``scheme@full`` / ``scheme@half`` in --cost-steps: the row says the lists it ran on."""
    body = reynolds.cost(["default", "delta_plus@half", "delta_plus@full"], 8, 5, None, "fp32", 1, 2, rounds=1)
    rows = [line.split("|")[1:3] for line in body.splitlines() if line.startswith("| ") and "---" not in line][1:]
    assert [(s.strip(), lists.strip()) for s, lists in rows] == [
        ("default", "half"), ("delta_plus", "half"), ("delta_plus", "full")]


def test_the_convergence_order_and_extrapolation_from_three_resolutions():
    """On V(n) = V_inf + C n^-p with uneven resolution ratios the order comes back from the SPH
    values alone and the extrapolation is V_inf; differences that change sign give no order."""
    across = [20.25, 30.0, 39.75]
    for p, c in ((2.0, -3.0), (1.3, 0.5), (3.5, -40.0)):
        values = [0.61 + c * n ** -p for n in across]
        assert wavy_periodic.observed_order(across, values) == pytest.approx(p, rel=1e-6)
    assert wavy_periodic.observed_order(across, [0.5, 0.6, 0.55]) is None
    rows = [{"scheme": "delta_plus", "a": 1e-4, "re": 100, "across": n, "v_ratio": 0.61 - 30.0 * n ** -2.0,
             "fem": 0.6, "error": ""} for n in across]
    line = wavy_periodic.convergence_table(rows).splitlines()[-1]
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[6] == "2.00" and cells[7] == "0.6100" and cells[8] == f"{0.61 / 0.6 - 1:+.2%}"
    assert len(wavy_periodic.convergence_table(rows[:2]).splitlines()) == 2   # two resolutions: no row
