"""Accuracy of the periodic Couette and Poiseuille validations against Morris et al.'s series.

For each case, scheme and resolution (particles across the 1 mm gap) it runs
``warpsph.analysis.validation.validate_channel`` and tabulates the L2 error at the paper's
times and at steady state, then the observed order of convergence between resolutions.
The profile is independent of x, so the periodic strip is short (``--length``, default
0.3 mm, never shorter than twice the kernel support) to keep 80 across affordable.

    python benchmarks/accuracy.py                      # 20, 40, 80 across; default + paper; fp32
    python benchmarks/accuracy.py --across 20 40 --precision fp32 fp64 --schemes default
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # this checkout's warpsph, not an installed one

from common import append_results  # noqa: E402


def main(argv=None) -> int:
    import warpsph  # noqa: F401  (quiet Warp)
    from warpsph.analysis.validation import validate_channel
    from warpsph.params import DEFAULT_MORRIS_REGULARISATION

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[20, 40, 80])
    p.add_argument("--cases", nargs="+", default=["poiseuille", "couette"])
    p.add_argument("--schemes", nargs="+", default=["default", "paper"])
    p.add_argument("--precision", nargs="+", default=["fp32"])
    p.add_argument("--length", type=float, default=0.3e-3, help="periodic strip length [m]")
    p.add_argument("--morris-regularisation", type=float, default=None,
                   help="eta^2/h^2 of Morris's viscous term (default 0.01, Morris et al.)")
    p.add_argument("--no-record", action="store_true", help="print only; do not append to results.md")
    args = p.parse_args(argv)

    rows = []
    for case in args.cases:
        for scheme in args.schemes:
            for precision in args.precision:
                for n in args.across:
                    t0 = time.perf_counter()
                    extra = {} if args.morris_regularisation is None else {
                        "morris_regularisation": args.morris_regularisation}
                    r = validate_channel(case, n_across=n, scheme=scheme, precision=precision, length=args.length,
                                         log=None, **extra)
                    errors = {p["label"]: p["l2_rel_error"] for p in r["profiles"]}
                    rows.append((case, scheme, precision, n, r["particles"], r["steps"], errors,
                                 time.perf_counter() - t0))
                    print(f"{case:10s} {scheme:7s} {precision} {n:4d} across: "
                          + "  ".join(f"{k}={v:.3%}" for k, v in errors.items())
                          + f"  ({r['steps']} steps, {time.perf_counter() - t0:.0f} s)", flush=True)

    labels = ["0.0225", "0.045", "0.1125", "steady"]
    eta = DEFAULT_MORRIS_REGULARISATION[2] if args.morris_regularisation is None else args.morris_regularisation
    lines = ["Relative L2 error of the SPH profile against the series (periodic strip of "
             f"{args.length * 1e3:g} mm, x-independent flow; Morris eta^2 = {eta:g} h^2):", "",
             "| case | scheme | precision | across | particles | steps | " + " | ".join(f"t = {l}" for l in labels)
             + " | wall s |", "|" + "---|" * (7 + len(labels))]
    for case, scheme, precision, n, npart, steps, errors, wall in rows:
        lines.append(f"| {case} | {scheme} | {precision} | {n} | {npart} | {steps} | "
                     + " | ".join(f"{errors.get(l, math.nan):.3%}" for l in labels) + f" | {wall:.0f} |")
    # observed order between successive resolutions: log(e1/e2)/log(n2/n1)
    lines += ["", "Observed order of convergence, log(e_coarse/e_fine)/log(n_fine/n_coarse):", "",
              "| case | scheme | precision | from -> to | " + " | ".join(labels) + " |",
              "|" + "---|" * (4 + len(labels))]
    for case in args.cases:
        for scheme in args.schemes:
            for precision in args.precision:
                sel = [r for r in rows if r[:3] == (case, scheme, precision)]
                for a, b in zip(sel, sel[1:]):
                    orders = []
                    for l in labels:
                        ea, eb = a[6].get(l), b[6].get(l)
                        orders.append(f"{math.log(ea / eb) / math.log(b[3] / a[3]):.2f}" if ea and eb else "-")
                    lines.append(f"| {case} | {scheme} | {precision} | {a[3]} -> {b[3]} | " + " | ".join(orders) + " |")
    table = "\n".join(lines)
    print(table)
    if not args.no_record:
        append_results("Accuracy: Couette and Poiseuille (periodic) vs Morris et al. (1997)", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
