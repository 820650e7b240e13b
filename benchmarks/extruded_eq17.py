"""The paper's eq. 17 fracture extruded in z (issue 15): a 3D run of the 2D case, one wavelength
periodic in x and periodic across the extrusion over a few dx, against the 2D run at the same
dx on the same particles (the 3D case's row y = dx/2, ``cases.varying_aperture_columns``), and
both against the finite-element reference (benchmarks/reference/varying_aperture_fem.json).

Both are driven by the FEM reference's body force for Re = 1 of the cubic law at e0 = 0.75 mm
(F = 12 nu^2 Re / e0^3) and run until q (the flow rate per unit width, the particles' mean
flux over the period) moves by less than ``--rel-tol`` over e0^2 / (pi^2 nu). Pairs:

* "defaults": the 3D default against the 2D default (both the Gaussian with eta^2 = 0.001 h^2
  since the 2D default regularisation moved from 0.01 to 0.001): what a user gets;
* "matched": both with the same kernel and regularisation (each kernel in turn), so that the
  difference is the dimension alone.

    python benchmarks/extruded_eq17.py                       # a = 0.05, 0.1 mm; 15 and 30 across
    python benchmarks/extruded_eq17.py --a 1e-4 --across 15 --pairs defaults --no-record
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from common import append_results  # noqa: E402

E0 = 0.75e-3
NU = 1.0e-6


def steady_flux(case, rel_tol: float) -> dict:
    from warpsph.analysis.flow3d import run_to_steady
    from warpsph.simulation import Simulation

    sim = Simulation(case)
    try:
        width = case.params.periodic[1][1] if case.params.numerics.dim == 3 else 1.0
        window = E0**2 / (math.pi**2 * NU)
        t0 = time.perf_counter()
        run = run_to_steady(sim, lambda s: s.flow_rate(0) / width, window, rel_tol=rel_tol, max_time=12 * window)
        return {"q": run["value"], "steady": run["steady"], "steps": sim.steps, "particles": sim.n_particles,
                "time": sim.time, "wall_s": time.perf_counter() - t0, "kernel": case.params.numerics.kernel,
                "eta2": case.params.numerics.morris_regularisation}
    finally:
        sim.close()


def fem_q(a: float, re: float):
    try:
        from fem_reference import load_reference

        row = load_reference().get((a, re))
        return None if row is None else row["q"]
    except Exception:  # the reference is optional here (scikit-fem, the committed JSON)
        return None


def main(argv=None) -> int:
    from warpsph.cases import extruded_varying_aperture, varying_aperture_columns

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", type=float, nargs="+", default=[5.0e-5, 1.0e-4])
    p.add_argument("--across", type=int, nargs="+", default=[15, 30])
    p.add_argument("--re", type=float, default=1.0)
    p.add_argument("--rel-tol", type=float, default=2.0e-4)
    p.add_argument("--pairs", nargs="+", default=["defaults", "matched gaussian", "matched wendland_c2"])
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)
    force = 12.0 * NU * NU * args.re / E0**3
    pairs = {"defaults": ({}, {}),
             "matched gaussian": ({"kernel": "gaussian", "morris_regularisation": 0.001},
                                  {"kernel": "gaussian", "morris_regularisation": 0.001}),
             "matched wendland_c2": ({}, {"kernel": "wendland_c2", "morris_regularisation": 0.001})}
    rows = []
    for a in args.a:
        q_fem = fem_q(a, args.re)
        for n in args.across:
            for label, (kw3, kw2) in ((k, v) for k, v in pairs.items() if k in args.pairs):
                r3 = steady_flux(extruded_varying_aperture(a, n_across=n, reynolds=None, body_force=force, **kw3),
                                 args.rel_tol)
                r2 = steady_flux(varying_aperture_columns(a, n_across=n, reynolds=None, body_force=force,
                                                          **({"kernel": kw3.get("kernel", "gaussian")} | kw2)),
                                 args.rel_tol)
                row = (f"| {a * 1e3:g} | {n} | {label} | {r3['kernel']} {r3['eta2']:g} / {r2['kernel']} {r2['eta2']:g} | "
                       f"{r3['particles']} / {r2['particles']} | {r3['steps']} / {r2['steps']} | {r3['q']:.6e} | "
                       f"{r2['q']:.6e} | {r3['q'] / r2['q'] - 1:+.3%} | "
                       + (f"{r3['q'] / q_fem - 1:+.2%} / {r2['q'] / q_fem - 1:+.2%}" if q_fem else "-")
                       + f" | {r3['steady']} / {r2['steady']} | {r3['wall_s']:.0f} / {r2['wall_s']:.0f} |")
                rows.append(row)
                print(row, flush=True)
    table = "\n".join([
        f"eq. 17 over one wavelength (1 mm), periodic in x; 3D: extruded along y over the fewest dx the images "
        f"allow, periodic there; 2D: the 3D particles' row y = dx/2. Body force F = 12 nu^2 Re / e0^3 = "
        f"{force:.5g} m/s^2 (Re = {args.re:g} of the cubic law at e0 = 0.75 mm, the FEM reference's); q [m^2/s] per "
        f"unit width when steady (rel. change < {args.rel_tol:g} over e0^2/(pi^2 nu)). Kernel and eta^2/h^2 given "
        f"as 3D / 2D.", "",
        "| a [mm] | across | pair | kernels (3D / 2D) | particles 3D / 2D | steps 3D / 2D | q 3D | q 2D | 3D / 2D - 1 | "
        "vs FEM 3D / 2D | steady | wall s 3D / 2D |", "|" + "---|" * 12] + rows)
    print(table)
    if not args.no_record:
        append_results("eq. 17 extruded in z: 3D against 2D at the same dx", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
