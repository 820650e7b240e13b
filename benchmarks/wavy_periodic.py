"""One periodic wavelength of the varying-aperture fracture (eq. 17), body-force driven, per scheme:
the steady V / V_cubic against the finite-element reference (benchmarks/fem_reference.py).

No ports: only the scheme is tested. For each (scheme, amplitude a, cubic-law Re, resolution)
the run starts from rest and goes to ``--t-end`` (in e0^2 / nu, e0 = 0.75 mm); V = q / e0 with
q = sum_i V_i u_i / L is sampled ``--samples`` times. Reported: V / V_cubic at the end, its
change over the last fifth of the run (``drift``; the run counts as steady below 0.2 %), the
finite-element V / V_cubic and the SPH error against it, the mean and the range of the fluid's
density deviation (mass is exact in a periodic box: a mean drift means the density no longer
matches the particles' volume), and the nearest-neighbour spread and minimum (/ dx). "mass flux" is
the flow rate from sum_i m_i u_i / rho0 instead: the particles' nominal volumes sum to the channel's
area, so it does not move with a drift of the mean density (which V does, by -mean drho/rho0).

    python benchmarks/wavy_periodic.py --schemes default delta_plus --a 5e-5 1e-4 --re 1 10 50 100 230 --across 20
    python benchmarks/wavy_periodic.py --render benchmarks/studies/wavy-periodic-20-delta_plus.json
    python benchmarks/wavy_periodic.py --render A.json B.json --convergence   # order and extrapolation

JSON and markdown (``--out``.json / .md) are rewritten after every sample; the table goes to
benchmarks/results.md at the end or when the run is stopped (marked partial).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from common import append_results  # noqa: E402
from reynolds import nearest_neighbour_distances, parse_scheme  # noqa: E402

E0 = 0.75e-3
NU = 1.0e-6
RHO = 1000.0
FEM_DEFAULT = HERE / "reference" / "varying_aperture_fem.json"  # benchmarks/fem_reference.py


def fem_lookup(path):
    """{(a, Re): V / V_cubic} from the finite-element reference JSON (finest mesh), or {}."""
    if path is None or not Path(path).exists():
        return {}
    data = json.loads(Path(path).read_text())
    rows = data.get("rows", data if isinstance(data, list) else [])
    best = {}
    for r in rows:
        a, re = r.get("a"), r.get("re_target", r.get("re"))
        ratio = r.get("v_ratio")
        if a is None or re is None or ratio is None or not r.get("converged", True):
            continue
        mesh = r.get("mesh", [0, 0])
        cells = mesh[0] * mesh[1]
        key = (round(float(a) * 1e6), round(float(re), 6))
        if key not in best or cells >= best[key][0]:
            best[key] = (cells, float(ratio))
    return {k: v[1] for k, v in best.items()}


def run_row(spec, a, re, across, t_end, samples, threads, fem, on_sample):
    from warpsph.cases.periodic_fracture import mean_velocity, periodic_varying_aperture
    from warpsph.errors import CapacityError, InstabilityError
    from warpsph.kinds import FLUID
    from warpsph.simulation import Simulation

    name, overrides = parse_scheme(spec)
    case = periodic_varying_aperture(a=a, reynolds=re, n_across=across, viscosity=NU * RHO, density=RHO,
                                     scheme=name, **overrides)
    info = case.info
    dx = info["dx"]
    row = {"scheme": spec, "a": a, "re": re, "across": info["n_across"], "dx": dx, "particles": len(case.particles.position),
           "v_cubic": info["v_cubic"], "local_cubic_law": info["local_cubic_law_ratio"],
           "fem": fem.get((round(a * 1e6), round(float(re), 6))), "history": [], "error": "",
           "cell_re": 1.5 * info["v_cubic"] * E0 / info["min_aperture"] * dx / NU}
    sim = Simulation(case, threads=threads)
    start = time.perf_counter()
    t_total = t_end * E0 * E0 / NU
    try:
        for k in range(1, samples + 1):
            sim.advance_to(t_total * k / samples)
            row["history"].append((sim.time, mean_velocity(sim) / info["v_cubic"]))
            row["wall_s"] = time.perf_counter() - start
            row["steps"] = sim.steps
            on_sample(row)
        print(f"  V/V_cubic = {row['history'][-1][1]:.4f} after {sim.steps} steps, {row['wall_s']:.0f} s", flush=True)
    except (InstabilityError, CapacityError) as exc:
        row["error"] = f"{type(exc).__name__} at t = {sim.time:.4g} s: {str(exc).split(';')[0]}"
    finally:
        kind = sim.state.kind.numpy()
        fluid = kind == FLUID
        drho = sim.state.drho.numpy()[fluid].astype(np.float64)
        rho0 = sim.params.fluid.density
        # the mass flux over rho0: the flow rate with each particle's nominal volume m / rho0,
        # which sums to the channel's area whatever the mean density has drifted to
        mass = sim.model.mass.numpy()[fluid].astype(np.float64)
        u = sim.state.v.numpy()[fluid, 0].astype(np.float64)
        row["v_ratio_mass"] = float(np.sum(mass * u) / rho0 / info["wavelength"] / E0 / info["v_cubic"])
        nn = nearest_neighbour_distances(sim.state.x.numpy().astype(np.float64), kind, info["wavelength"])
        row.update(drho_mean=float(drho.mean() / rho0), drho_min=float(drho.min() / rho0),
                   drho_max=float(drho.max() / rho0), nn_spread=float(nn.std() / dx), nn_min=float(nn.min() / dx),
                   wall_s=time.perf_counter() - start, steps=sim.steps, t_end=sim.time)
        sim.close()
    hist = row["history"]
    if hist:
        v_end = hist[-1][1]
        ref = [v for t, v in hist if t <= hist[-1][0] * 0.8 * (1 + 1e-9)]
        row["v_ratio"] = v_end
        row["drift"] = abs(v_end - ref[-1]) / abs(v_end) if ref and v_end else math.nan
        row["steady"] = bool(row["drift"] < 2e-3) and not row["error"]
        row["fem_error"] = (v_end / row["fem"] - 1.0) if row["fem"] else None
    on_sample(row)
    return row


def observed_order(across, values) -> float | None:
    """The order p of V(n) = V_inf + C n^-p through three resolutions (any ratios), from the SPH
    values alone (no reference); None where the differences change sign (not in the asymptotic
    range) or no p in (0.1, 8) fits."""
    (n1, n2, n3), (v1, v2, v3) = across, values
    d12, d23 = v2 - v1, v3 - v2
    if d12 == 0 or d23 == 0 or (d12 > 0) != (d23 > 0):
        return None

    def gap(p):   # (n1^-p - n2^-p) / (n2^-p - n3^-p) against the measured ratio
        return (n1 ** -p - n2 ** -p) / (n2 ** -p - n3 ** -p) - d12 / d23

    lo, hi = 0.1, 8.0
    if gap(lo) * gap(hi) > 0:
        return None
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if gap(lo) * gap(mid) > 0 else (lo, mid)
    return 0.5 * (lo + hi)


def convergence_table(rows) -> str:
    """Per (scheme, a, Re) at three or more resolutions: the order the SPH values show by
    themselves and the Richardson extrapolation of the finest three, against the FEM."""
    groups = {}
    for r in rows:
        if r.get("v_ratio") is not None and not r.get("error"):
            groups.setdefault((r["scheme"], r["a"], r["re"]), []).append(r)
    lines = ["| scheme | a [mm] | Re | across | V/V_cubic | SPH/FEM - 1 | order (SPH alone) | "
             "extrapolated V/V_cubic | extrapolated/FEM - 1 | order of the FEM error |", "|" + "---|" * 10]
    for (scheme, a, re), rs in sorted(groups.items()):
        rs = sorted(rs, key=lambda r: r["across"])
        if len(rs) < 3:
            continue
        n = [r["across"] for r in rs[-3:]]
        v = [r["v_ratio"] for r in rs[-3:]]
        p = observed_order(n, v)
        fem = rs[-1].get("fem")
        v_inf = v[2] + (v[2] - v[1]) / ((n[2] / n[1]) ** p - 1.0) if p else None
        errors = [r["v_ratio"] / fem - 1.0 for r in rs] if fem else []
        p_fem = (math.log(errors[-2] / errors[-1]) / math.log(rs[-1]["across"] / rs[-2]["across"])
                 if len(errors) >= 2 and errors[-1] * errors[-2] > 0 else None)
        across = " / ".join(f"{r['across']:.2f}" for r in rs)
        values = " / ".join(f"{r['v_ratio']:.4f}" for r in rs)
        against = " / ".join(f"{e:+.2%}" for e in errors) if errors else "-"
        extrapolated = f"{v_inf:.4f} | " + (f"{v_inf / fem - 1.0:+.2%}" if fem else "-") if p else "- | -"
        lines.append(f"| {scheme} | {a * 1e3:g} | {re:g} | {across} | {values} | {against} | "
                     f"{f'{p:.2f}' if p else '-'} | {extrapolated} | {f'{p_fem:.2f}' if p_fem else '-'} |")
    return "\n".join(lines)


def table(rows, note=""):
    lines = ["One periodic wavelength of eq. 17 (e0 = 0.75 mm, L = 1 mm), body force f = 12 nu^2 Re / e0^3 from rest; "
             "V = q / e0, V_cubic = f e0^2 / (12 nu). drift: change of V over the last fifth of the run.", "",
             "| scheme | a [mm] | Re | across | cell Re | t_end [s] | V/V_cubic | drift | steady | FEM | SPH/FEM - 1 | "
             "mass flux: SPH/FEM - 1 | local cubic law | mean drho/rho0 | drho/rho0 range | nn sd / min | steps | wall s | "
             "stopped |",
             "|" + "---|" * 19]
    for r in rows:
        v = r.get("v_ratio")
        fem = r.get("fem")
        err = r.get("fem_error")
        lines.append(
            f"| {r['scheme']} | {r['a'] * 1e3:g} | {r['re']:g} | {r['across']:.2f} | {r['cell_re']:.1f} | "
            f"{r.get('t_end', 0):.3g} | {v:.4f} | {r['drift']:.2%} | {r['steady']} | " if v is not None else
            f"| {r['scheme']} | {r['a'] * 1e3:g} | {r['re']:g} | {r['across']:.2f} | {r['cell_re']:.1f} | "
            f"{r.get('t_end', 0):.3g} | - | - | - | ")
        lines[-1] += (f"{fem:.4f} | " if fem else "- | ") + (f"{err:+.2%} | " if err is not None else "- | ")
        mass_ratio = r.get("v_ratio_mass")
        lines[-1] += f"{mass_ratio / fem - 1.0:+.2%} | " if fem and mass_ratio is not None else "- | "
        lines[-1] += (f"{r['local_cubic_law']:.4f} | {r.get('drho_mean', math.nan):+.2e} | "
                      f"{r.get('drho_min', math.nan):+.1e} .. {r.get('drho_max', math.nan):+.1e} | "
                      f"{r.get('nn_spread', math.nan):.3f} / {r.get('nn_min', math.nan):.2f} | {r.get('steps', 0)} | "
                      f"{r.get('wall_s', 0):.0f} | {r['error']} |")
    if note:
        lines += ["", note]
    return "\n".join(lines)


def main(argv=None) -> int:
    import warpsph  # noqa: F401

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--schemes", nargs="+", default=["default"])
    p.add_argument("--a", type=float, nargs="+", default=[5e-5, 1e-4])
    p.add_argument("--re", type=float, nargs="+", default=[1, 10, 50, 100, 230])
    p.add_argument("--across", type=float, nargs="+", default=[20])
    p.add_argument("--t-end", type=float, default=1.0, help="end time in e0^2 / nu (0.5625 s)")
    p.add_argument("--samples", type=int, default=20)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--fem", default=str(FEM_DEFAULT), help="the finite-element reference JSON")
    p.add_argument("--out", default=None)
    p.add_argument("--no-record", action="store_true")
    p.add_argument("--render", nargs="+", default=None, metavar="JSON",
                   help="print (with --title: record) one table of these outputs' rows, compared with --fem")
    p.add_argument("--title", default=None)
    p.add_argument("--convergence", action="store_true",
                   help="with --render: also the order and the extrapolation of each (scheme, a, Re) at 3+ resolutions")
    args = p.parse_args(argv)
    fem = fem_lookup(args.fem)
    if args.render:
        rows = [r for path in args.render for r in json.loads(Path(path).read_text())["rows"] if "v_ratio" in r]
        for r in rows:
            r["fem"] = fem.get((round(r["a"] * 1e6), round(float(r["re"]), 6)))
            r["fem_error"] = r["v_ratio"] / r["fem"] - 1.0 if r["fem"] else None
        body = table(rows)
        if args.convergence:
            body += ("\n\nConvergence: the order p of V(n) = V_inf + C n^-p (n particles across) that the "
                     "finest three resolutions give by themselves, the extrapolated V_inf, and the order "
                     "of the SPH error against the FEM between the finest two.\n\n" + convergence_table(rows))
        print(body)
        if args.title and not args.no_record:
            append_results(args.title, body)
        return 0
    stem = Path(args.out) if args.out else HERE / "studies" / "wavy-periodic"
    stem.parent.mkdir(parents=True, exist_ok=True)
    plan = [(s, a, re, n) for n in args.across for a in args.a for re in args.re for s in args.schemes]
    rows, running, done = [], {}, {"value": False}

    def write(current=None):
        if current is not None:
            running["row"] = current
        shown = rows + ([current] if current is not None and current not in rows else [])
        stem.with_suffix(".json").write_text(json.dumps({"rows": shown, "plan": plan}, indent=1))
        stem.with_suffix(".md").write_text(table([r for r in shown if "v_ratio" in r or r["error"]]) + "\n")

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, stop)
    try:
        for spec, a, re, n in plan:
            print(f"{spec} a = {a:g} Re {re:g} {n:g} across ...", flush=True)
            rows.append(run_row(spec, a, re, n, args.t_end, args.samples, args.threads, fem, write))
            write()
        done["value"] = True
    except KeyboardInterrupt:
        print("stopped; keeping the rows so far", flush=True)
    finally:
        body = table([r for r in rows if "v_ratio" in r or r["error"]],
                     "" if done["value"] else f"(partial: {len(rows)} of {len(plan)} rows when the run was stopped)")
        print(body)
        if rows and not args.no_record:
            append_results("Periodic varying aperture (one wavelength of eq. 17) against the finite-element reference",
                           body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
