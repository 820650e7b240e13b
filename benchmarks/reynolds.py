"""Start-up Poiseuille flow at high cell Reynolds number: accuracy and particle order per scheme.

Plates 1 mm apart (nu = 1e-6 m^2/s), periodic in x, driven from rest by a body force F chosen
from the cell Reynolds number Re_cell = u_max dx / nu, with u_max = F e^2 / (8 nu) the steady
centreline speed: F = 8 nu^2 Re_cell / (dx e^2). The flow stays unidirectional at any Reynolds
number, so Morris et al. (1997)'s series is exact; any departure is the scheme's.

At t = 0.05, 0.1, 0.3 and 0.6 e^2/nu each row reports:
  L2    relative L2 error of u_x against the series, over the fluid rows' heights on four lines
        x = 0, L/4, L/2, 3L/4 together (the Shepard-interpolated profile, dummies included);
  nn    spread of the nearest-neighbour distances of the fluid particles (standard deviation /
        dx; 0 on the initial lattice), and their minimum / dx;
  vy    rms velocity normal to the flow / u_max (fluid particles);
and the fluid density range. A scheme is a name of ``warpsph.schemes.names()`` and may
carry NumericsParams overrides after a colon: ``default``, ``paper``, ``delta_plus``,
``delta_plus:density_diffusion=0``.

    python benchmarks/reynolds.py --across 20 --cell-re 5 10 20 30 --schemes default paper tvf
    python benchmarks/reynolds.py --across 40 --cell-re 30 --schemes tvf --out benchmarks/studies/reynolds-40

The JSON (``--out``.json) and the markdown table (``--out``.md) are rewritten after every
sample; the table is appended to benchmarks/results.md at the end, also when the run is
stopped (Ctrl-C or SIGTERM), then marked as partial. ``--cost-steps N`` instead times N steps
of each scheme, interleaved in one process, and reports each one's time per step relative
to the first scheme's (``scheme@full`` / ``scheme@half``: on those Verlet lists).
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))  # this checkout's warpsph, not an installed one

from common import append_results  # noqa: E402

GAP = 1.0e-3  # m
NU = 1.0e-6  # m^2/s
RHO = 1000.0  # kg/m^3
TIMES = [0.05, 0.1, 0.3, 0.6]  # in e^2 / nu (--times replaces them)


def parse_scheme(spec: str) -> tuple[str, dict]:
    """"name[:key=value,...]" -> (name, NumericsParams overrides); values are int, float,
    bool or string as they read."""
    name, _, rest = spec.partition(":")
    overrides = {}
    for item in filter(None, rest.split(",")):
        key, sep, value = item.partition("=")
        if not sep:
            raise SystemExit(f"--schemes {spec!r}: expected key=value after the colon, got {item!r}")
        overrides[key.strip()] = _value(value.strip())
    return name, overrides


def _value(text: str):
    if text in ("true", "false", "True", "False"):
        return text.lower() == "true"
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def body_force_for(cell_re: float, n_across: int) -> float:
    """F [m/s^2] whose steady centreline speed F e^2 / (8 nu) has u_max dx / nu = cell_re."""
    dx = GAP / n_across
    return 8.0 * NU * NU * cell_re / (dx * GAP * GAP)


def build_case(spec: str, n_across: int, cell_re: float, length: float | None, precision: str):
    from warpsph.cases.channel import poiseuille

    name, overrides = parse_scheme(spec)
    return poiseuille(n_across=n_across, gap=GAP, length=length, body_force=body_force_for(cell_re, n_across),
                      viscosity=NU * RHO, density=RHO, scheme=name, precision=precision, **overrides)


def nearest_neighbour_distances(x: np.ndarray, kind: np.ndarray, period: float) -> np.ndarray:
    """Distance from each fluid particle to its nearest active neighbour (x-periodic) [m]."""
    from scipy.spatial import cKDTree

    from warpsph.kinds import FLUID, INACTIVE

    active = x[kind != INACTIVE][:, :2]
    images = np.vstack([active + [s * period, 0.0] for s in (-1.0, 0.0, 1.0)])
    tree = cKDTree(images)
    fluid = x[kind == FLUID][:, :2]
    d, _ = tree.query(fluid, k=2)  # the first is the particle itself
    return d[:, 1]


def measure(sim, case, t_exact: float, u_max: float) -> dict:
    from warpsph.kinds import FLUID

    dx = case.info["dx"]
    period = case.params.periodic_x[1]
    y = case.probe_y
    u_sph, u_ex = [], []
    for k in range(4):
        _, u = sim.profile(x=k * period / 4.0, y=y)
        u_sph.append(u)
        u_ex.append(case.exact(y, t_exact))
    u_sph, u_ex = np.concatenate(u_sph), np.concatenate(u_ex)
    kind = sim.state.kind.numpy()
    x = sim.state.x.numpy().astype(np.float64)
    v = sim.state.v.numpy().astype(np.float64)
    drho = sim.state.drho.numpy().astype(np.float64)
    fluid = kind == FLUID
    nn = nearest_neighbour_distances(x, kind, period)
    u_particles = case.exact(x[fluid, 1], t_exact)
    return {
        "t": sim.time,
        "l2": float(np.linalg.norm(u_sph - u_ex) / np.linalg.norm(u_ex)),
        # the particles' own u against the series at their heights (what benchmarks/pysph_reynolds.py reports)
        "l2_particles": float(np.linalg.norm(v[fluid, 0] - u_particles) / np.linalg.norm(u_particles)),
        "linf": float(np.abs(u_sph - u_ex).max() / np.abs(u_ex).max()),
        "nn_spread": float(nn.std() / dx),
        "nn_min": float(nn.min() / dx),
        "vy_rms": float(np.sqrt(np.mean(v[fluid, 1] ** 2)) / u_max),
        "drho_min": float(drho[fluid].min()),
        "drho_max": float(drho[fluid].max()),
        "steps": sim.steps,
    }


#: with --stop-disordered, a row stops once the nearest-neighbour spread exceeds this (/ dx)
DISORDERED = 0.01


def run_row(spec, n_across, cell_re, length, precision, threads, on_sample, stop_disordered=False) -> dict:
    from warpsph.errors import CapacityError, InstabilityError
    from warpsph.simulation import Simulation

    case = build_case(spec, n_across, cell_re, length, precision)
    force = body_force_for(cell_re, n_across)
    u_max = force * GAP * GAP / (8.0 * NU)
    row = {"scheme": spec, "resolved_scheme": case.params.numerics.label, "across": n_across,
           "cell_re": cell_re, "body_force": force, "u_max": u_max, "reynolds_gap": u_max * GAP / NU,
           "sound_speed": case.params.sound_speed, "particles": len(case.particles.position),
           "length": case.params.periodic_x[1], "samples": [], "error": ""}
    sim = Simulation(case, threads=threads)
    start = time.perf_counter()
    try:
        for tau in TIMES:
            t = tau * GAP * GAP / NU
            sim.advance_to(t)
            sample = measure(sim, case, t, u_max)
            sample["tau"] = tau
            row["samples"].append(sample)
            print(f"  t = {t:.3g} s: L2 {sample['l2']:.2%}, nn sd {sample['nn_spread']:.3g}, vy {sample['vy_rms']:.2e}, "
                  f"{sim.steps} steps, {time.perf_counter() - start:.0f} s", flush=True)
            row["wall_s"] = time.perf_counter() - start
            row["s_per_step"] = row["wall_s"] / max(sim.steps, 1)
            on_sample(row)
            if stop_disordered and sample["nn_spread"] > DISORDERED:
                row["error"] = f"disordered (nn sd > {DISORDERED:g}): stopped"
                break
    except (InstabilityError, CapacityError) as exc:
        row["error"] = f"{type(exc).__name__} at t = {sim.time:.4g} s: {str(exc).split(';')[0]}"
        row["wall_s"] = time.perf_counter() - start
        on_sample(row)
    finally:
        sim.close()
    return row


def table(rows: list[dict], note: str = "") -> str:
    head = "| scheme | across | L [mm] | cell Re | Re (u_max e/nu) | " + " | ".join(
        f"t = {tau:g}: L2 / nn sd / vy" for tau in TIMES) + " | nn min at end | drho range at end | steps | wall s | stopped |"
    lines = [
        "Start-up Poiseuille between plates (e = 1 mm, nu = 1e-6 m^2/s, periodic in x, body force from rest). "
        "Per time (in e^2/nu): L2 error against the series over four lines x = 0, L/4, L/2, 3L/4; nn sd: "
        "standard deviation of the fluid's nearest-neighbour distances / dx; vy: rms v_y / u_max.",
        "", head, "|" + "---|" * (5 + len(TIMES) + 5)]
    for r in rows:
        cells = []
        for tau in TIMES:
            s = next((s for s in r["samples"] if s["tau"] == tau), None)
            cells.append("-" if s is None else f"{s['l2']:.2%} / {s['nn_spread']:.2g} / {s['vy_rms']:.1e}")
        last = r["samples"][-1] if r["samples"] else None
        lines.append(
            f"| {r['scheme']} | {r['across']} | {r['length'] * 1e3:.3g} | {r['cell_re']:g} | {r['reynolds_gap']:.0f} | "
            + " | ".join(cells)
            + f" | {last['nn_min']:.2f}" * (last is not None) + " | -" * (last is None)
            + (f" | {last['drho_min']:.3g} .. {last['drho_max']:.3g}" if last else " | -")
            + f" | {last['steps'] if last else '-'} | {r.get('wall_s', 0):.0f} | {r['error']} |")
    if note:
        lines += ["", note]
    return "\n".join(lines)


def cost(specs, n_across, cell_re, length, precision, threads, steps, rounds=3) -> str:
    """Seconds per step of each scheme, interleaved (ABC ABC ...) in this process, relative to the
    first; a spec ``scheme@full`` or ``scheme@half`` runs on those Verlet lists (default: auto)."""
    from warpsph.simulation import Simulation

    sims = []
    for spec in specs:
        name, _, lists = spec.partition("@")
        sim = Simulation(build_case(name, n_across, cell_re, length, precision), threads=threads,
                         pair_lists=lists or None)
        for _ in range(20):  # compile, first grid build
            sim.step()
        sims.append(sim)
    totals = [0.0] * len(sims)
    for _ in range(rounds):
        for k, sim in enumerate(sims):
            t0 = time.perf_counter()
            for _ in range(steps):
                sim.step()
            totals[k] += time.perf_counter() - t0
    for sim in sims:
        sim.close()
    per_step = [t / (rounds * steps) for t in totals]
    lines = [f"Cost per step, {n_across} across, cell Re {cell_re:g}, {rounds} x {steps} steps per scheme "
             f"interleaved in one process ({threads} thread(s)); the ratio is to the first scheme.", "",
             "| scheme | lists | s per step | ratio | launches per step |", "|---|---|---|---|---|"]
    for spec, s, sim in zip(specs, per_step, sims):
        launches = len(sim.solver.plan.before_dt) + len(sim.solver.plan.after_dt)
        lines.append(f"| {spec.partition('@')[0]} | {sim.solver.pair_lists} | {s:.3e} | {s / per_step[0]:.2f} | "
                     f"{launches} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    import warpsph  # noqa: F401  (quiet Warp)

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--schemes", nargs="+", default=["default", "paper"])
    p.add_argument("--across", type=int, nargs="+", default=[20])
    p.add_argument("--cell-re", type=float, nargs="+", default=[5, 10, 20, 30])
    p.add_argument("--length", type=float, default=None, help="periodic length [m] (default: the gap)")
    p.add_argument("--precision", default="fp32", choices=["fp32", "fp64"])
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", default=None, help="path stem of the .json and .md outputs "
                   "(default benchmarks/studies/reynolds-<across>)")
    p.add_argument("--stop-disordered", action="store_true",
                   help=f"stop a row once the nearest-neighbour spread exceeds {DISORDERED} dx")
    p.add_argument("--times", type=float, nargs="+", default=list(TIMES), help="sample times in e^2/nu")
    p.add_argument("--cost-steps", type=int, default=0, help="time this many steps per scheme instead")
    p.add_argument("--no-record", action="store_true", help="do not append to benchmarks/results.md")
    p.add_argument("--render", nargs="+", default=None, metavar="JSON",
                   help="print (and with --title, record) one table of the rows of these JSON outputs")
    p.add_argument("--title", default=None, help="with --render: the results.md section title")
    args = p.parse_args(argv)
    if args.render:
        rows = [r for path in args.render for r in json.loads(Path(path).read_text())["rows"]]
        TIMES[:] = sorted({s["tau"] for r in rows for s in r["samples"]})
        body = table(rows)
        print(body)
        if args.title and not args.no_record:
            append_results(args.title, body)
        return 0
    TIMES[:] = args.times

    if args.cost_steps:
        body = cost(args.schemes, args.across[0], args.cell_re[0], args.length, args.precision, args.threads,
                    args.cost_steps)
        print(body)
        if not args.no_record:
            append_results("Reynolds benchmark: cost per step of the schemes", body)
        return 0

    stem = Path(args.out) if args.out else HERE / "studies" / f"reynolds-{'-'.join(map(str, args.across))}"
    stem.parent.mkdir(parents=True, exist_ok=True)
    plan = [(s, n, re) for n in args.across for re in args.cell_re for s in args.schemes]
    rows: list[dict] = []
    done = {"value": False}
    running: dict = {}

    def write(current=None):
        if current is not None:
            running["row"] = current
        shown = rows + ([current] if current is not None and current not in rows else [])
        stem.with_suffix(".json").write_text(json.dumps({"rows": shown, "plan": plan}, indent=1))
        stem.with_suffix(".md").write_text(table(shown) + "\n")

    def stop(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    signal.signal(signal.SIGTERM, stop)
    try:
        for spec, n, re in plan:
            print(f"{spec} {n} across cell Re {re:g} ...", flush=True)
            row = run_row(spec, n, re, args.length, args.precision, args.threads, write, args.stop_disordered)
            rows.append(row)
            write()
            print(table([row]).splitlines()[-1], flush=True)
        done["value"] = True
    except KeyboardInterrupt:
        print("stopped; keeping the rows so far", flush=True)
        partial = running.get("row")
        if partial is not None and partial not in rows and partial["samples"]:
            partial["error"] = partial["error"] or "stopped by the user"
            rows.append(partial)
            write()
    finally:
        note = "" if done["value"] else f"(partial: {len(rows)} of {len(plan)} rows completed when the run was stopped)"
        body = table(rows, note)
        print(body)
        if rows and not args.no_record:
            append_results(f"Reynolds benchmark: start-up Poiseuille at high cell Reynolds number "
                           f"({', '.join(map(str, args.across))} across)", body)
    return 0


if __name__ == "__main__":
    sys.exit(main())
