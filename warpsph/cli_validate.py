"""``warpsph validate CASE``: runs a validation case and prints its error table."""

from __future__ import annotations

import math

from .errors import ParameterError

#: L2 target of the default scheme at every sampled time (issue: Couette/Poiseuille <= 1%)
L2_TARGET = 0.01

#: validation cases: name -> (runner(args) -> result dict, formatter(result) -> str, passed(result) -> bool)
VALIDATIONS: dict = {}


def add_common_options(p) -> None:
    p.add_argument("--across", type=int, default=40, help="particles across the gap (default 40)")
    p.add_argument("--end-time", type=float, default=None, help="stop at this simulated time [s]")
    p.add_argument("--device", default="cpu", help="cpu, or cuda when present")
    p.add_argument("--precision", choices=["fp32", "fp64"], default="fp32")
    p.add_argument("--threads", type=int, default=None, help="CPU threads (default: all cores, at most 8)")
    p.add_argument("--json", dest="json_path", default=None, help="write the results as JSON here")
    p.add_argument("--plot", action="store_true", help="write PNG plots beside the JSON (needs matplotlib)")
    p.add_argument("--quiet", action="store_true")


def _channel_runner(name):
    def run(args):
        from .analysis.validation import validate_channel

        return validate_channel(
            name, n_across=args.across, scheme=args.scheme, precision=args.precision, device=args.device,
            end_time=args.end_time, threads=args.threads, json_path=args.json_path,
            log=None if args.quiet else print,
        )

    return run


def _channel_passed(result) -> bool:
    if result.get("scheme") != "default":
        return True  # the paper's scheme is reported, not held to the target
    return all(p["l2_rel_error"] <= L2_TARGET for p in result["profiles"])


def register(name: str, runner, formatter, passed, help: str, add_options=None) -> None:
    VALIDATIONS[name] = (runner, formatter, passed, help, add_options)


def _register_builtin() -> None:
    from .analysis.validation import format_table

    def options(p):
        p.add_argument("--scheme", choices=["default", "paper"], default="default",
                       help="default: Morris viscosity + extrapolated dummies; paper: eqs. 9-10 + fixed dummies")

    register("couette", _channel_runner("couette"), format_table, _channel_passed,
             "start-up Couette flow, periodic in x, against Morris et al.'s series", options)
    register("poiseuille", _channel_runner("poiseuille"), format_table, _channel_passed,
             "start-up Poiseuille flow, periodic in x, against Morris et al.'s series", options)
    from .analysis.open_validation import register_commands

    register_commands(register, options)  # couette-open, poiseuille-open, parallel-plate


def add_commands(sub) -> None:
    _register_builtin()
    p = sub.add_parser("validate", help="run a validation case against its analytic solution")
    cases = p.add_subparsers(dest="case", required=True)
    for name, (_, _, _, help_text, add_options) in VALIDATIONS.items():
        cp = cases.add_parser(name, help=help_text)
        add_common_options(cp)
        if add_options is not None:
            add_options(cp)
        cp.set_defaults(func=_run_validation)


def _run_validation(args) -> int:
    runner, formatter, passed, _, _ = VALIDATIONS[args.case]
    if args.end_time is not None and not (args.end_time > 0 and math.isfinite(args.end_time)):
        raise ParameterError(f"--end-time must be positive, got {args.end_time!r}")
    result = runner(args)
    print(formatter(result))
    if args.plot:
        _plot(args, result)
    ok = passed(result)
    if not ok:
        print(f"target missed (L2 <= {L2_TARGET:.0%} at every time)")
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
