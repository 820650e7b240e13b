"""warpsph validate CASE: runs a validation case and prints its error table."""

from __future__ import annotations

import math

from .errors import ParameterError

#: L2 target of the default scheme at every sampled time (issue: Couette/Poiseuille <= 1%)
L2_TARGET = 0.01

#: validation cases: name -> (runner(args) -> result dict, formatter(result) -> str,
#: passed(result) -> bool, help, add_options(parser))
VALIDATIONS: dict = {}

def add_common_options(p) -> None:
    from .config import scheme_names
    from .params import PRECISIONS

    p.add_argument("--across", type=int, default=40, help="particles across the gap (default 40)")
    p.add_argument("--end-time", type=float, default=None, help="stop at this simulated time [s]")
    p.add_argument("--device", default="cpu", help="cpu, or cuda when present")
    p.add_argument("--precision", choices=PRECISIONS, default=PRECISIONS[0],
                   help="floating-point precision of the particle state and the kernels (default fp32; the state "
                        "evolves rho - rho0, so fp32 keeps the density's resolution)")
    p.add_argument("--threads", type=int, default=None, help="CPU threads (default: all cores, at most 8)")
    p.add_argument("--json", dest="json_path", default=None, help="write the results as JSON here")
    p.add_argument("--plot", action="store_true", help="write PNG plots beside the JSON (needs matplotlib)")
    p.add_argument("--quiet", action="store_true", help="print the result table only, no progress lines")
    from . import schemes

    p.add_argument("--scheme", choices=scheme_names(), default="default",
                   help="; ".join(f"{name}: {schemes.get(name).description}" for name in scheme_names()))


def _channel_runner(name):
    def run(args):
        if name.endswith("-open"):
            from .analysis.open_validation import validate_open_channel as validate
        else:
            from .analysis.validation import validate_channel as validate

        return validate(name, n_across=args.across, scheme=args.scheme, precision=args.precision, device=args.device,
                        end_time=args.end_time, threads=args.threads, json_path=args.json_path,
                        log=None if args.quiet else print)

    return run


def _channel_passed(result) -> bool:
    if result.get("scheme") != "default":
        return True  # the paper's scheme is reported, not held to the target
    return all(p["l2_rel_error"] <= L2_TARGET for p in result["profiles"])


def _parallel_plate_options(p) -> None:
    from .analysis.open_validation import PAPER_GRADIENTS
    from .cases.open_channel import DRIVINGS

    p.add_argument("--gradient", type=float, action="append", default=None,
                   help="hydraulic gradient dh/dx (repeatable; default 0.001 and 0.01); "
                        f"the paper's set: {' '.join(map(str, PAPER_GRADIENTS))}")
    p.add_argument("--length", type=float, default=5.0e-3, help="plate length [m] (default 5 mm)")
    p.add_argument("--driving", choices=DRIVINGS, default=DRIVINGS[0],
                   help="body-force: g dh/dx with equal layer pressures (default); pressure: rho g dh/dx L "
                        "between the layers; velocity: cubic-law inlet profile (true by construction)")
    p.add_argument("--rel-tol", type=float, default=1.0e-3, help="steady when the mean velocity changes by "
                                                                   "less than this over the window")
    p.add_argument("--window", type=float, default=None, help="steady-state window [s] (default e^2/(pi^2 nu))")
    p.add_argument("--estimate-only", action="store_true", help="print the estimated cost and stop")


def _parallel_plate_runner(args):
    from .analysis.open_validation import validate_parallel_plate

    return validate_parallel_plate(
        args.gradient or [0.001, 0.01], json_path=args.json_path, log=None if args.quiet else print,
        n_across=args.across, length=args.length, driving=args.driving, rel_tol=args.rel_tol,
        window=args.window, max_time=args.end_time, precision=args.precision, device=args.device,
        threads=args.threads, estimate_only=args.estimate_only, scheme=args.scheme)


def register(name: str, runner, formatter, passed, help: str, add_options=None, target: str | None = None) -> None:
    """``target``: what ``passed`` checks, for the line a missed target prints (default the L2's)."""
    VALIDATIONS[name] = (runner, formatter, passed, help, add_options, target)


def _register_builtin() -> None:
    from .analysis import validation_3d
    from .analysis.open_validation import format_parallel_plate, parallel_plate_passed
    from .analysis.validation import CHANNEL_CASES, format_table

    for name, description in CHANNEL_CASES.items():
        register(name, _channel_runner(name), format_table, _channel_passed, description,
                 validation_3d.default_across_20 if name.endswith("-3d") else None)
    validation_3d.register(register)
    register("parallel-plate", _parallel_plate_runner, format_parallel_plate, parallel_plate_passed,
             "parallel-plate model (section 4.2): steady mean velocity vs the cubic law, mass balance",
             _parallel_plate_options)


def add_commands(sub) -> None:
    _register_builtin()
    p = sub.add_parser("validate", help="run a validation case against its analytic solution")
    cases = p.add_subparsers(dest="case", required=True)
    for name, (_, _, _, help_text, add_options, _) in VALIDATIONS.items():
        cp = cases.add_parser(name, help=help_text)
        add_common_options(cp)
        if add_options is not None:
            add_options(cp)
        cp.set_defaults(func=_run_validation)


def _run_validation(args) -> int:
    runner, formatter, passed, _, _, target = VALIDATIONS[args.case]
    if args.end_time is not None and not (args.end_time > 0 and math.isfinite(args.end_time)):
        raise ParameterError(f"--end-time must be positive, got {args.end_time!r}")
    result = runner(args)
    print(formatter(result))
    if args.plot:
        _plot(args, result)
    ok = passed(result)
    if not ok:
        print(f"target missed ({target or f'L2 <= {L2_TARGET:.0%} at every time'})")
    return 0 if ok else 1


def _plot(args, result) -> None:
    """PNG beside the JSON (or in the working folder): profiles (Fig. 2) or mean velocity vs Re (Fig. 4)."""
    from pathlib import Path

    from .analysis.validation import plot_ready
    from .io import plots

    base = Path(args.json_path).with_suffix("") if args.json_path else Path(args.case)
    if result.get("profiles"):
        out = base.with_name(base.name + "_profiles.png")
        plots.plot_profiles(out, plot_ready(result["profiles"]), title=f"{args.case} ({result.get('scheme', '')})")
        print(f"wrote {out}")
    runs = [dict(r, label=args.case) for r in result.get("runs", []) if r.get("rel_error") is not None]
    if runs:
        out = base.with_name(base.name + "_mean_velocity.png")
        plots.plot_mean_velocity_vs_re(out, runs, title=args.case, logx=True, logy=True)
        print(f"wrote {out}")
