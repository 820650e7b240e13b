"""Section 5.1 (the varying-aperture fracture of eq. 17): mean velocity against Re beside the
cubic law for several roughness amplitudes a, and the velocity field of one run (Fig. 5).

Coarse by default (dx = 6.25e-5 m, 12 particles across the 0.75 mm mean aperture; Re 1 and 10;
~2 min on a laptop CPU). The paper's dx = 2.5e-5 m and Re up to 230 cost ~(2.5)^4 ~ 40x more
per run at low Re and more again at high Re (the acoustic limit): `--dx 2.5e-5 --re 1 10 50 100 230`.

    python examples/fig6_varying_aperture.py [--dx 6.25e-5] [--a 0 5e-5 1e-4] [--re 1 10]
"""

import argparse
import subprocess
import sys


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--dx", default="6.25e-5")
    p.add_argument("--a", nargs="+", default=["0", "5e-5", "1e-4"])
    p.add_argument("--re", nargs="+", default=["1", "10"])
    p.add_argument("--out", default="runs/fig6")
    args = p.parse_args(argv)
    subprocess.run([sys.executable, "-m", "warpsph.analysis.fracture_studies", "varying-aperture", "--out", args.out,
                    "--dx", args.dx, "--a", *args.a, "--re", *args.re, "--samples", "30", "--plot"], check=True)
    # Fig. 5: the velocity field of one fracture, coloured by speed over the wall particles
    subprocess.run(["warpsph", "run", "examples/varying_aperture.toml", "--out", f"{args.out}/field", "--plot",
                    "--quiet"], check=True)
    print(f"velocity field: {args.out}/field/velocity_field.png")


if __name__ == "__main__":
    main()
