"""The varying-aperture fracture with its ports (the paper's open 3 mm domain, eq. 17) against
the finite-element reference of one periodic wavelength: the rows of a `warpsph study` of
`examples/studies/fig6_varying_aperture.toml` (or a copy with another dx / axes) beside the
FEM's V / V_cubic at the same (a, Re).

    warpsph study examples/studies/fig6_varying_aperture.toml --out runs/fig6
    python benchmarks/open_vs_fem.py runs/fig6/results.json --title "..."   # appends to results.md

What differs from the periodic comparison (benchmarks/wavy_periodic.py) is the scheme's ports:
the open domain is three wavelengths between two p = 0 ports, so the entry and exit lengths
are in it; the FEM is the fully developed periodic flow. A row is usable when it is steady,
its sections agree and its fluid mass is constant (the columns beside the error).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))  # this checkout's warpsph, not an installed one

from common import report, study_rows  # noqa: E402
from wavy_periodic import FEM_DEFAULT, fem_lookup  # noqa: E402


def _num(value):
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def compare(rows: list[dict], fem: dict) -> list[dict]:
    """One dict per study row: a, Re, the SPH ratio, the FEM's and the relative error."""
    out = []
    for r in rows:
        a, re, ratio = _num(r.get("case.a")), _num(r.get("re")), _num(r.get("v_ratio"))
        ref = fem.get((round(a * 1e6), round(re, 6))) if a is not None and re is not None else None
        out.append({"a": a, "re": re, "dx": _num(r.get("case.dx", r.get("dx"))), "v_ratio": ratio, "fem": ref,
                    "error": (ratio / ref - 1.0) if ratio is not None and ref else None,
                    "re_sph": _num(r.get("re_sph")), "steady": r.get("steady"),
                    "section_spread": _num(r.get("section_spread")), "fluid_change": _num(r.get("fluid_change")),
                    "ports": (_num(r.get("q_ports_in")), _num(r.get("q_ports_out"))),
                    "status": r.get("status", ""), "message": r.get("error", "")})
    return out


def markdown(table: list[dict], source: str) -> str:
    intro = (f"Rows of `{source}` (the open 3 mm eq. 17 domain, body force g J, p = 0 at both ports) against the "
             "finite-element V / V_cubic of one periodic wavelength (benchmarks/reference/varying_aperture_fem.json, "
             "finest mesh). port in / out: the mass fluxes through the port layers.")
    header = ("| a [mm] | Re target | Re (SPH) | V/V_cubic SPH | FEM | SPH/FEM - 1 | steady | section spread | "
              "fluid change | port in / out | status |")
    lines = [intro, "", header, "|" + "---|" * 11]
    for t in sorted(table, key=lambda t: (t["a"] or 0.0, t["re"] or 0.0)):
        def f(v, fmt):
            return format(v, fmt) if v is not None else "-"
        q_in, q_out = t["ports"]
        ports = f(q_in / q_out, ".4f") if q_in and q_out else "-"
        lines.append(f"| {f(t['a'] and t['a'] * 1e3, 'g') if t['a'] else '0'} | {f(t['re'], 'g')} | {f(t['re_sph'], '.3g')} | "
                     f"{f(t['v_ratio'], '.4f')} | {f(t['fem'], '.4f')} | {f(t['error'], '+.2%')} | {t['steady']} | "
                     f"{f(t['section_spread'], '.2%')} | {f(t['fluid_change'], '+.2%')} | {ports} | "
                     f"{t['status']} {t['message'] or ''} |")
    return "\n".join(lines)


def section_readings(rows: list[dict], folder: Path) -> str:
    """Each section's two readings of the flow rate, relative to the row's mean over the
    sections: the slab (the study's `sections`) and the interpolated line
    (`sections_interpolated`), from points/<id>/summary.json beside the results (empty when
    the points are not there). A measuring error locked to the wall's phase shows as the
    throats and the crests reading apart, in opposite directions for the two."""
    lines = []
    for r in sorted(rows, key=lambda r: (_num(r.get("case.a")) or 0.0, _num(r.get("re")) or 0.0)):
        summary = folder / "points" / str(r.get("id")) / "summary.json"
        if not summary.exists():
            continue
        flow = json.loads(summary.read_text()).get("monitors", {}).get("section_flow", {})
        slab, line = flow.get("sections"), flow.get("sections_interpolated")
        if not slab or not line:
            continue
        if not lines:
            names = list(slab)
            lines = ["Each section's flow rate / the mean over the sections - 1, slab | interpolated line:", "",
                     "| a [mm] | Re | " + " | ".join(names) + " |", "|" + "---|" * (2 + len(names))]
        mean_slab, mean_line = sum(slab.values()) / len(slab), sum(line.values()) / len(line)
        cells = [f"{slab[n] / mean_slab - 1:+.2%} \\| {line[n] / mean_line - 1:+.2%}" for n in slab]
        a = _num(r.get("case.a")) or 0.0
        lines.append(f"| {a * 1e3:g} | {r.get('re')} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", help="a varying-aperture study's results.json")
    p.add_argument("--fem", default=str(FEM_DEFAULT), help="the finite-element reference JSON")
    p.add_argument("--title", default=None, help="append the table to benchmarks/results.md under this title")
    args = p.parse_args(argv)
    path = Path(args.results)
    rows = study_rows(path, "open_vs_fem")
    if rows is None:
        return 2
    text = markdown(compare(rows, fem_lookup(args.fem)), path.name)
    readings = section_readings(rows, path.parent)
    if readings:
        text += "\n\n" + readings
    report(text, args.title)
    return 0


if __name__ == "__main__":
    sys.exit(main())
