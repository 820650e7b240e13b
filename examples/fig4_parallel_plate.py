"""Figs. 3-4 of the paper: mean velocity between parallel plates against the cubic law (eq. 16).

Each hydraulic gradient drives the flow as a body force g dh/dx; the entry and exit layers
take their velocity from the neighbouring fluid, so the flow rate comes out of the driving
(no flow rate is prescribed). Writes fig4_parallel_plate.png and the JSON into --out.

    python examples/fig4_parallel_plate.py                       # 10 across, dh/dx <= 0.01: ~5 min
    python examples/fig4_parallel_plate.py --across 40           # the paper's dx = 0.025 mm: ~10 min per gradient
    python examples/fig4_parallel_plate.py --gradients 0.0005 0.001 0.005 0.01 0.05 0.1 0.5

The high gradients cost far more steps (the acoustic limit with c0 ~ 10 u_max: dh/dx = 0.5
needs ~7e5 steps at 40 across); the command prints each run's estimated cost first.
"""

import argparse
from pathlib import Path

from warpsph.analysis.open_validation import format_parallel_plate, validate_parallel_plate
from warpsph.io import plots


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, default=10)
    p.add_argument("--gradients", type=float, nargs="+", default=[0.0005, 0.001, 0.005, 0.01])
    p.add_argument("--length", type=float, default=5e-3, help="plate length [m] (paper: 5 mm)")
    p.add_argument("--out", default="runs/fig4")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    result = validate_parallel_plate(args.gradients, n_across=args.across, length=args.length,
                                     json_path=out / "parallel_plate.json")
    print(format_parallel_plate(result))
    rows = [dict(r, label="parallel plates") for r in result["runs"] if r.get("rel_error") is not None]
    png = out / "fig4_parallel_plate.png"
    plots.plot_mean_velocity_vs_re(png, rows, title=f"parallel plates, {args.across} across", logx=True, logy=True)
    print(f"wrote {png}")


if __name__ == "__main__":
    main()
