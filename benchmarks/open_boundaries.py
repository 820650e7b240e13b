"""Open-boundary validations: Couette/Poiseuille with entry/exit layers, and the parallel-plate
cubic law at the paper's seven hydraulic gradients.

The gradients up to 0.01 run at the paper's resolution (40 across the 1 mm aperture,
dx = 0.025 mm); the high ones cost far more steps (the acoustic limit with c0 ~ 10 u_max), so
they run coarser (``--coarse-across``, default 10) and are labelled so. Results are appended to
benchmarks/results.md, the JSON of every run to benchmarks/validation/.

    python benchmarks/open_boundaries.py                 # everything (~1 h on 2 cores)
    python benchmarks/open_boundaries.py --skip-channels --gradients 0.001 0.01
    python benchmarks/open_boundaries.py --skip-channels --gradients 0.5 --fine-limit 0.5 \
        --scheme delta_plus --threads 1 --checkpoint-dir runs/pp05   # hours: rerun to continue

Ctrl-C, or SIGTERM (``kill``; a job started with ``&`` has SIGINT ignored), stops a parallel-plate
run after the sample under way, with its checkpoint written; the table of what ran is recorded
as on any stop, and the exit code is 130.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import append_results, json_folder  # noqa: E402

PAPER_GRADIENTS = (0.0005, 0.001, 0.005, 0.01, 0.05, 0.1, 0.5)


def main(argv=None) -> int:
    from warpsph.runner.interrupt import sigterm_as_ctrl_c

    with sigterm_as_ctrl_c():
        try:
            return _main(argv)
        except KeyboardInterrupt as exc:   # in the channel runs: nothing to keep but the JSON they wrote
            print(f"open_boundaries.py: stopped ({exc or 'Ctrl-C'})", file=sys.stderr)
            return 130


def _main(argv=None) -> int:
    import warpsph  # noqa: F401
    from warpsph.analysis.open_validation import format_parallel_plate, validate_open_channel, validate_parallel_plate

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--gradients", type=float, nargs="+", default=list(PAPER_GRADIENTS))
    p.add_argument("--across", type=int, default=40, help="resolution for gradients <= --fine-limit")
    p.add_argument("--coarse-across", type=int, default=10, help="resolution for the high gradients")
    p.add_argument("--fine-limit", type=float, default=0.01)
    p.add_argument("--skip-channels", action="store_true")
    p.add_argument("--scheme", default="default", help="the scheme of the parallel-plate runs")
    p.add_argument("--threads", type=int, default=None, help="CPU threads per run (default: all)")
    p.add_argument("--end-time", type=float, default=None,
                   help="the longest simulated time of a parallel-plate run [s] (default 3x its estimated "
                        "steady time); a run stopped by it reports steady: no")
    p.add_argument("--checkpoint-dir", default=None,
                   help="each parallel-plate run checkpoints there every 10 min and continues from its file "
                        "when rerun with the same arguments (a steady state of hours across several sittings)")
    p.add_argument("--no-record", action="store_true",
                   help="print only: nothing appended, the JSON in a temporary folder")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: tabulate the JSON the last runs left in benchmarks/validation/ "
                        "(e.g. after a run was stopped part-way)")
    args = p.parse_args(argv)
    out = json_folder(not args.no_record or args.report_only)
    sections, interrupted = [], False
    if not args.skip_channels:
        lines = ["| case | across | t = 0.0225 | t = 0.045 | t = 0.1125 | steady | steps | wall s |",
                 "|---|---|---|---|---|---|---|---|"]
        for name in ("poiseuille-open", "couette-open"):
            t0 = time.perf_counter()
            if args.report_only:
                r = json.loads((out / f"{name}.json").read_text())
                t0 -= r["wall_time_s"]
            else:
                r = validate_open_channel(name, n_across=args.across, json_path=out / f"{name}.json", log=None)
            errs = [f"{q['l2_rel_error']:.3%}" for q in r["profiles"]]
            lines.append(f"| {name} | {args.across} | " + " | ".join(errs) + f" | {r['steps']} | {time.perf_counter() - t0:.0f} |")
            print(lines[-1], flush=True)
        sections.append("Couette and Poiseuille with entry/exit layers (no periodicity), relative L2 error "
                        "against Morris et al.'s series:\n\n" + "\n".join(lines))
    fine = [g for g in args.gradients if g <= args.fine_limit]
    coarse = [g for g in args.gradients if g > args.fine_limit]
    for label, gradients, across in (("paper resolution", fine, args.across), ("coarse", coarse, args.coarse_across)):
        if not gradients:
            continue
        path = out / (f"parallel_plate_{across}.json" if args.scheme == "default"
                      else f"parallel_plate_{across}_{args.scheme}.json")
        try:
            if args.report_only:
                r = json.loads(path.read_text())
                if not r.get("complete"):
                    r.setdefault("error", "the run was stopped before the remaining gradients")
            else:
                r = validate_parallel_plate(gradients, n_across=across, json_path=path, scheme=args.scheme,
                                            threads=args.threads, max_time=args.end_time,
                                            checkpoint_dir=args.checkpoint_dir)
        except (Exception, KeyboardInterrupt) as exc:  # keep what ran: the JSON holds the finished runs
            r = json.loads(path.read_text())
            r.setdefault("error", f"{type(exc).__name__}: {exc}")
            interrupted = isinstance(exc, KeyboardInterrupt)
        table = format_parallel_plate(r)
        if r.get("error"):
            table += f"\nstopped: {r['error']}"
        print(table, flush=True)
        done = [f"{run['gradient']:g}" for run in r["runs"]]
        missing = [f"{g:g}" for g in gradients if f"{g:g}" not in done]
        if missing:
            table += f"\nnot run (stopped earlier): dh/dx = {', '.join(missing)}"
        sections.append(f"Parallel plates, 5 mm x 1 mm, {across} across ({label}), scheme {args.scheme}, "
                        f"body force g dh/dx, no prescribed flow rate; start-up: the mean velocity at x = L/2 "
                        f"against the start-up series' at t = 0.1 s:\n\n```\n{table}\n```")
        if interrupted:
            break
    if not args.no_record:
        append_results("Open boundaries: Couette/Poiseuille with entry/exit layers, parallel-plate cubic law",
                       "\n\n".join(sections))
    return 130 if interrupted else 0


if __name__ == "__main__":
    sys.exit(main())
