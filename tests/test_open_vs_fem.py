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


def test_section_readings_are_each_relative_to_their_own_mean(tmp_path):
    """Each row's sections from its point's summary: slab | interpolated line, each over its own
    mean; a row without a summary is left out."""
    import json

    point = tmp_path / "points" / "abc"
    point.mkdir(parents=True)
    flow = {"sections": {"x=0.001": 1.01, "x=0.002": 0.99}, "sections_interpolated": {"x=0.001": 0.98, "x=0.002": 1.02}}
    (point / "summary.json").write_text(json.dumps({"monitors": {"section_flow": flow}}))
    rows = [{"id": "abc", "case.a": 5e-5, "re": 1}, {"id": "missing", "case.a": 1e-4, "re": 1}]
    text = open_vs_fem.section_readings(rows, tmp_path)
    assert "| 0.05 | 1 | +1.00% \\| -2.00% | -1.00% \\| +2.00% |" in text
    assert "| 0.1 |" not in text
    assert open_vs_fem.section_readings(rows[1:], tmp_path) == ""
