"""benchmarks/open_vs_fem.py: a study row meets the FEM value of its own (a, Re), not another's."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import open_vs_fem  # noqa: E402


def test_rows_meet_their_own_reference():
    fem = {(0, 1.0): 1.0, (100, 1.0): 0.68, (100, 10.0): 0.67}
    rows = [{"case.a": 1e-4, "re": 10, "v_ratio": "0.6834", "steady": True, "q_ports_in": 2.0, "q_ports_out": 2.0},
            {"case.a": 0.0, "re": 1, "v_ratio": 1.01},
            {"case.a": 5e-5, "re": 1, "v_ratio": 0.9, "status": "failed", "error": "InstabilityError"}]
    table = open_vs_fem.compare(rows, fem)
    assert abs(table[0]["error"] - (0.6834 / 0.67 - 1)) < 1e-12
    assert abs(table[1]["error"] - 0.01) < 1e-12
    assert table[2]["fem"] is None and table[2]["error"] is None  # no reference at a = 0.05 in this dict
    text = open_vs_fem.markdown(table, "results.json")
    assert "+2.00%" in text and "| 0.1 | 10 |" in text and "InstabilityError" in text
