"""Sections 5.2-5.3: the orthogonal intersection (alpha = 0, Figs. 6-7) and the asymmetric ones
(alpha = 30, 45, 60 deg, Figs. 8-10): outflow per branch and its share beside the cubic-law
fracture-network model, and the velocity field of the 45-degree case (Fig. 10).

Coarse by default (dx = 5e-5 m, 10 particles across the 0.5 mm branches; Re 1; ~3 min on a
laptop CPU). The paper's dx = 2.5e-5 m costs ~16x more per run; Re 50-100 more again.

    python examples/fig9_intersections.py [--dx 5e-5] [--alpha 0 30 45 60] [--re 1 10]
"""

import argparse
import subprocess
import sys


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dx", default="5e-5")
    p.add_argument("--alpha", nargs="+", default=["0", "30", "45", "60"])
    p.add_argument("--re", nargs="+", default=["1"])
    p.add_argument("--out", default="runs/fig9")
    args = p.parse_args(argv)
    subprocess.run([sys.executable, "-m", "warpsph.analysis.fracture_studies", "intersections", "--out", args.out,
                    "--dx", args.dx, "--alpha", *args.alpha, "--re", *args.re, "--samples", "30", "--plot"],
                   check=True)
    for name in ("orthogonal_intersection", "asymmetric_intersection"):
        subprocess.run(["warpsph", "run", f"examples/{name}.toml", "--out", f"{args.out}/{name}", "--plot",
                        "--quiet"], check=True)
        print(f"velocity field: {args.out}/{name}/velocity_field.png")


if __name__ == "__main__":
    main()
