"""benchmarks/intersection_balance.py: every row in the table, sorted by Re then angle, with
its failure named."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import intersection_balance  # noqa: E402


def test_rows_sorted_and_failures_named(tmp_path):
    rows = [{"case.alpha_deg": 45.0, "re": 10, "balance": 0.007, "balance_ports": -0.0016, "steady": True,
             "steps": 22576, "status": "finished", "error": ""},
            {"case.alpha_deg": 0.0, "re": 50, "status": "failed", "error": "InstabilityError: density"},
            {"case.alpha_deg": 0.0, "re": 10, "balance": 0.0037, "steps": 15010, "status": "finished", "error": ""}]
    lines = intersection_balance.markdown(rows).splitlines()
    assert lines[2].startswith("| 0 | 10 | +0.37% | - |") and lines[3].startswith("| 45 | 10 | +0.70% | -0.16% |")
    assert "| 22576 |" in lines[3] and lines[4].endswith("| failed: InstabilityError: density |")
    path = tmp_path / "results.json"
    path.write_text(json.dumps({"rows": rows}))
    assert intersection_balance.main([str(path)]) == 0
    assert intersection_balance.main([str(tmp_path / "none.json")]) == 2
