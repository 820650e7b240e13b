"""The 3D validations at full resolution (issue 15): start-up Poiseuille and Couette between
plates periodic in x and y (L2 at the paper's three times and at steady state, against Morris
et al.'s series) and the steady square duct (flow rate against White's series), for each
smoothing kernel asked for, so that the 3D default kernel is chosen from the same runs
(neighbours, cost per particle-step, accuracy).

Each run writes its JSON to benchmarks/validation/ (``<case>_3d_<kernel>_<across>.json``;
with ``--no-record`` to a temporary folder); the table goes to benchmarks/results.md.

    python benchmarks/validation_3d.py                                  # both kernels, 20 across
    python benchmarks/validation_3d.py --kernels wendland_c2 --duct-across 16 20
    python benchmarks/validation_3d.py --cases duct --wall-velocity second_order extrapolated

Each case runs once per dummy-velocity model asked for (``--wall-velocity``; by default the
second-order one and Adami et al.'s extrapolation, the default scheme's, side by side).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from common import append_results  # noqa: E402


def run_plates(case: str, kernel: str, across: int, wall_velocity: str, threads, out: Path) -> dict:
    from warpsph.analysis.validation import validate_channel

    path = out / f"{case.replace('-3d', '')}_3d_{kernel}_{across}{_suffix(wall_velocity)}.json"
    t0 = time.perf_counter()
    r = validate_channel(case, n_across=across, kernel=kernel, threads=threads, json_path=path, log=print,
                         wall_velocity=wall_velocity)
    r["wall_time_s"] = time.perf_counter() - t0
    path.write_text(json.dumps(r))
    return r


def _suffix(wall_velocity: str) -> str:
    """The JSON names of the default scheme's own model stay as they were."""
    return "" if wall_velocity == "extrapolated" else f"_{wall_velocity}"


def run_duct(kernel: str, across: int, wall_velocity: str, threads, out: Path) -> dict:
    from warpsph.analysis.validation_3d import validate_duct

    path = out / f"duct_3d_{kernel}_{across}{_suffix(wall_velocity)}.json"
    return validate_duct(n_across=across, kernel=kernel, threads=threads, json_path=path, log=None,
                         wall_velocity=wall_velocity)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kernels", nargs="+", default=["gaussian", "wendland_c2"])
    p.add_argument("--across", type=int, nargs="+", default=[20], help="plates: particles across the gap")
    p.add_argument("--duct-across", type=int, nargs="+", default=[16, 20])
    p.add_argument("--cases", nargs="+", default=["poiseuille-3d", "couette-3d", "duct"])
    p.add_argument("--wall-velocity", nargs="+", default=["second_order", "extrapolated"],
                   help="dummy-velocity models (NumericsParams.wall_velocity), each case once per model")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)
    # --no-record leaves the checkout untouched: the JSON go to a temporary folder
    out = Path(tempfile.mkdtemp(prefix="warpsph-validation-3d-")) if args.no_record else HERE / "validation"
    out.mkdir(exist_ok=True)
    plate_rows, duct_rows = [], []
    for kernel in args.kernels:
        for case in (c for c in args.cases if c != "duct"):
            for n in args.across:
                for wv in args.wall_velocity:
                    r = run_plates(case, kernel, n, wv, args.threads, out)
                    l2 = [p["l2_rel_error"] for p in r["profiles"]]
                    plate_rows.append(
                        f"| {case} | {kernel} | {wv} | {n} | {r['particles']} | {r['info'].get('wall_layers')} | "
                        + " | ".join(f"{e:.3%}" for e in l2)
                        + f" | {max(p['linf_rel_error'] for p in r['profiles']):.3%} | "
                        + " / ".join(f"{p['l2_rel_error_particles']:.3%}" for p in r["profiles"])
                        + f" | {r['steps']} | {r['particle_steps_per_s'] / 1e3:.1f} | {r['wall_time_s']:.0f} |")
                    print(plate_rows[-1], flush=True)
        if "duct" in args.cases:
            for n in args.duct_across:
                for wv in args.wall_velocity:
                    r = run_duct(kernel, n, wv, args.threads, out)
                    nb, c = r["neighbours"], r["corners"]
                    duct_rows.append(
                        f"| {kernel} | {wv} | {n} | {r['particles']} | {nb['fluid_mean']:.1f} | {nb['list_max']} / "
                        f"{nb['list_capacity']} | {r['steps']} | {r['time']:.3f} | {r['steady']} | "
                        f"{r['flow_rate_sph']:.5e} | {r['flow_rate_exact']:.5e} | **{r['rel_error']:+.3%}** | "
                        f"{r['rel_error_quadrature']:+.3%} | {r['rel_error_on_quadrature']:+.3%} | "
                        f"{r['wall_slip']:+.3%} | {r['edge_slip']:+.3%} | {r['rel_error_interpolated']:+.3%} | "
                        f"{r['centre_velocity_sph']:.4e} / "
                        f"{r['centre_velocity_exact']:.4e} | {c['kernel_sum_min']:.5f} | {c['nearest_spacing_min_dx']:.3f} | "
                        f"{r['particle_steps_per_s'] / 1e3:.1f} | {r['wall_time_s']:.0f} |")
                    print(duct_rows[-1], flush=True)
    body = []
    if plate_rows:
        body += ["Start-up flow between plates z = 0, 1 mm, periodic in x and y over the shortest box the images "
                 "allow (9 dx), default scheme, fp32; L2 and L-inf errors of the velocity profile along z at the "
                 "paper's times and at steady state (t_steady: the slowest mode at 1e-4) against Morris et al.'s "
                 "series (the sampled profile: the kernel-smoothed field, dummies included); beside them the L2 of "
                 "the fluid particles' own velocities at their z, at the same four times. Dummies: extrapolated = "
                 "Adami et al. (the default scheme's), second_order = continued through the wall with the "
                 "body-force curvature (kernels/wall_velocity.py).", "",
                 "| case | kernel | dummies | across | particles | wall layers | t = 0.0225 | t = 0.045 | t = 0.1125 | "
                 "steady | L-inf max | particles' L2 at the four times | steps | k particle-steps/s | wall s |",
                 "|" + "---|" * 15] + plate_rows
    if duct_rows:
        body += ["", "Steady flow in a 1 mm x 1 mm duct periodic along x (9 dx), nu = 1e-6 m^2/s, F giving a "
                 "centreline velocity of 1e-4 m/s; Q = (1/L) sum V u_x against White's series; steady when Q moved by "
                 "< 1e-4 over 1/lambda_11; corners: the smallest kernel sum over the fluid and the nearest spacing. "
                 "The error split: the series summed by the particles' quadrature (1/L) sum V u_exact(x_i) against "
                 "the series (the midpoint rule's bias, not the flow's), Q_sph against that sum, and the particles' "
                 "slip (u - u_exact) / u_axis on the first layer > 3 dx from the edges and at the edges.",
                 "", "| kernel | dummies | across | particles | fluid neighbours (mean) | longest list / capacity | "
                 "steps | t [s] | steady | Q_sph [m^3/s] | Q_exact | error | quadrature's own | Q_sph / quadrature "
                 "- 1 | slip, first layer | slip, edges | error of the interpolated field's flux | "
                 "u_centre sph / exact [m/s] | kernel sum min | nearest [dx] | k particle-steps/s | wall s |",
                 "|" + "---|" * 22] + duct_rows
    table = "\n".join(body)
    print(table)
    if not args.no_record:
        append_results("3D validations: plates periodic in x and y, square duct", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
