"""PySPH's transport-velocity scheme on the start-up Poiseuille flow of benchmarks/reynolds.py: a
peer data point for what the transport-velocity formulation does at high cell Reynolds number.

Drives the example PySPH ships, pysph/examples/poiseuille.py (TVFScheme: summation density,
p_b = rho0 c0^2, c0 = 10 u_max, quintic spline with h = dx, 5 wall layers, Adami et al.'s
wall conditions, TransportVelocityStep), with its spacing set to gap / across and its periodic
length to one gap, its Reynolds option to cell_Re x across (its Re is u_max e / nu). At
t = 0.05, 0.1, 0.3, 0.6 e^2/nu it reports the particle L2 error of u against the series at
the particles' own heights, the spread of the fluid's nearest-neighbour distances / dx and the
rms v_y / u_max. PySPH is not a dependency: it runs in a separate virtual environment
(``--venv``, default ~/.cache/warpsph-peers/pysph, as benchmarks/peer_pysph.py builds it).

    python benchmarks/pysph_reynolds.py --across 20 --cell-re 10 20 30
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT_VENV = Path.home() / ".cache" / "warpsph-peers" / "pysph"
MARK = "PYSPH_REYNOLDS "
TIMES = (0.05, 0.1, 0.3, 0.6)


def series(y, t, force, nu, gap, terms=200):
    import numpy as np

    u = force / (2 * nu) * y * (gap - y)
    for k in range(terms):
        m = 2 * k + 1
        u = u - 4 * force * gap**2 / (nu * math.pi**3 * m**3) * np.sin(math.pi * y * m / gap) * math.exp(
            -m * m * math.pi**2 * nu * t / gap**2)
    return u


def driver(spec: dict) -> None:
    """Inside the PySPH venv."""
    import numpy as np
    from pysph.examples import poiseuille as example

    across = spec["across"]
    dx = 1.0 / across
    example.dx = dx
    example.h0 = example.hdx * dx
    example.ghost_extent = 5 * dx

    class Flow(example.PoiseuilleFlow):
        def initialize(self):
            super().initialize()
            self.Lx = self.Ly  # one gap, as benchmarks/reynolds.py

    app = Flow(fname="pysph_reynolds")
    nu, gap = 0.01, 1.0
    t_unit = gap * gap / nu
    re = spec["cell_re"] * across
    targets = [tau * t_unit for tau in spec["times"]]
    app.setup(["--openmp", "--disable-output", "-q", "--re", str(re), "--tf", str(targets[-1] * 1.0001),
               "-d", spec["dir"]])
    u_max = nu * re / gap
    force = 8 * nu * u_max / gap**2
    samples = []

    def sample(solver):
        while targets and solver.t >= targets[0] * (1 - 1e-9):
            fluid = next(pa for pa in app.particles if pa.name == "fluid")
            solid = next(pa for pa in app.particles if pa.name != "fluid")
            nf, ns = fluid.num_real_particles, solid.num_real_particles
            x, y, u, v = (getattr(fluid, k)[:nf].copy() for k in ("x", "y", "u", "v"))
            ue = series(y, solver.t, force, nu, gap)
            allx = np.concatenate([x, solid.x[:ns]])
            ally = np.concatenate([y, solid.y[:ns]])
            d = np.full(nf, np.inf)
            for shift in (-app.Lx, 0.0, app.Lx):
                dxm = x[:, None] - (allx[None, :] + shift)
                dym = y[:, None] - ally[None, :]
                r = np.sqrt(dxm * dxm + dym * dym)
                r[r == 0] = np.inf
                d = np.minimum(d, r.min(axis=1))
            samples.append({"tau": solver.t / t_unit, "l2_particles": float(np.linalg.norm(u - ue) / np.linalg.norm(ue)),
                            "nn_spread": float(d.std() / dx), "nn_min": float(d.min() / dx),
                            "vy_rms": float(np.sqrt(np.mean(v * v)) / u_max), "steps": int(solver.count)})
            print(MARK + json.dumps(samples[-1]), flush=True)
            targets.pop(0)

    app.solver.add_post_step_callback(sample)
    app.solver.solve(show_progress=False)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[20])
    p.add_argument("--cell-re", type=float, nargs="+", default=[10, 20, 30])
    p.add_argument("--times", type=float, nargs="+", default=list(TIMES))
    p.add_argument("--venv", default=str(DEFAULT_VENV))
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", default=None, help="JSON with every sample")
    p.add_argument("--driver", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.driver:
        driver(json.loads(args.driver))
        return 0
    python = Path(args.venv).expanduser() / "bin" / "python"
    if not python.exists():
        print(f"no PySPH venv at {args.venv} (benchmarks/peer_pysph.py --build makes one)", file=sys.stderr)
        return 2
    rows = []
    for n in args.across:
        for re in args.cell_re:
            with tempfile.TemporaryDirectory(prefix="pysph-re-") as work:
                spec = {"across": n, "cell_re": re, "times": args.times, "dir": work}
                env = dict(os.environ, OMP_NUM_THREADS=str(args.threads))
                env.pop("PYTHONPATH", None)
                proc = subprocess.run([str(python), str(Path(__file__).resolve()), "--driver", json.dumps(spec)],
                                      capture_output=True, text=True, env=env, cwd=work)
            samples = [json.loads(line[len(MARK):]) for line in proc.stdout.splitlines() if line.startswith(MARK)]
            row = {"across": n, "cell_re": re, "samples": samples,
                   "error": "" if proc.returncode == 0 else (proc.stdout + proc.stderr)[-1500:]}
            rows.append(row)
            cells = " | ".join(f"{s['l2_particles']:.2%} / {s['nn_spread']:.3g} / {s['vy_rms']:.1e}" for s in samples)
            print(f"| PySPH TVF | {n} | {re:g} | {cells} |", flush=True)
            if row["error"]:
                print(row["error"], file=sys.stderr)
            if args.out:
                Path(args.out).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
