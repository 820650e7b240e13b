"""The flow balance of an intersection study's rows (issue 12: within 1 % on the cross-sections),
with the port layers' and the crossed mass's balance, the fluid's mass rate and the split of
the outflow beside the fracture-network model.

    warpsph study benchmarks/studies/intersections_paper_dx_delta_plus.toml --out runs/ix
    python benchmarks/intersection_balance.py runs/ix/results.json --title "..."   # appends to results.md
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import report, study_rows  # noqa: E402

#: (column, row key, format)
COLUMNS = (("alpha [deg]", "case.alpha_deg", "g"), ("Re", "re", "g"), ("balance: sections", "balance", "+.2%"),
           ("port layers", "balance_ports", "+.2%"), ("crossed mass", "balance_crossed", "+.2%"),
           ("fluid mass rate / inflow", "fluid_mass_rate_rel", "+.2%"), ("share right: SPH", "share_right_sph", ".4f"),
           ("network", "share_right_network", ".4f"), ("steady", "steady", ""), ("t [s]", "time", ".3g"),
           ("steps", "steps", "d"), ("wall s", "wall_s", ".0f"))


def _cell(value, fmt: str) -> str:
    if value is None or value == "":
        return "-"
    try:
        return format(int(value) if fmt == "d" else float(value), fmt) if fmt else str(value)
    except (TypeError, ValueError):
        return str(value)


def markdown(rows: list[dict]) -> str:
    lines = ["| " + " | ".join(c[0] for c in COLUMNS) + " | status |", "|" + "---|" * (len(COLUMNS) + 1)]
    for r in sorted(rows, key=lambda r: (float(r.get("re") or 0), float(r.get("case.alpha_deg") or 0))):
        status = r.get("status", "") + (f": {r['error'][:160]}" if r.get("error") else "")
        lines.append("| " + " | ".join(_cell(r.get(key), fmt) for _, key, fmt in COLUMNS) + f" | {status} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="an intersection study's results.json")
    p.add_argument("--title", default=None, help="append the table to benchmarks/results.md under this title")
    args = p.parse_args(argv)
    rows = study_rows(args.results, "intersection_balance")
    if rows is None:
        return 2
    text = ("balance: (out - in) / in over the averaging window (the last quarter of the samples) of "
            "the slabs across each branch (sections), the port layers' fluxes, and the particles counted "
            "across the ports (crossed mass: whole particles, so coarse at low Re); fluid mass rate: the "
            "slope of the fluid's mass over the second half of the run / the inflow (negative: the "
            "domain drains).\n\n" + markdown(rows))
    report(text, args.title)
    return 0


if __name__ == "__main__":
    sys.exit(main())
