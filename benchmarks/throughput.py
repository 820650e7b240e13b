"""Throughput of the full predictor-corrector step on the periodic Poiseuille case.

Reports, per resolution (particles across the 1 mm gap) and precision: particle-steps per
second, neighbour interactions per second, peak resident memory, and the cost per
particle-step relative to 40 across (linear scaling = 1.0; the coarsest resolution if 40 is
not measured); the time per step split by phase (``--phase-across``; this tree on its own and
on full Verlet lists, and the baseline, each on 2 threads and 1); the speed-up from a second CPU thread; and, in the same run, the plain
numpy + cKDTree implementation of the same step (benchmarks/numpy_sph.py) and optionally an
earlier git revision of warpsph (``--baseline REV``). Each warpsph measurement runs in its own
process so that peak memory is per configuration.

    python benchmarks/throughput.py                         # 20, 40, 80, 160 across
    python benchmarks/throughput.py --across 40 --baseline HEAD~3
    python benchmarks/throughput.py --baseline 6631c27 --interleave 4   # + alternating pairs
    python benchmarks/throughput.py --peer pysph            # warpsph, PySPH, warpsph (peer_pysph.py)
    python benchmarks/throughput.py --peer pysph --peer-rounds 5   # 5 PySPH runs between 6 warpsph runs
    python benchmarks/throughput.py --dim 3                 # 3D plates beside 2D (throughput_3d.py)
    python benchmarks/throughput.py --pair-lists full       # this tree on full Verlet lists

On a shared machine the load changes between the measurement of this tree and the baseline's;
``--interleave N`` adds N pairs per resolution (fp32, <= 80 across) in which the two trees run
back to back in alternating order, and reports the median of the per-pair ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import append_results  # noqa: E402


def worker(spec: dict) -> dict:
    """Measure one configuration in this process (called in a subprocess)."""
    import warpsph
    from warpsph.simulation import Simulation

    if spec.get("dim", 2) == 3:
        from warpsph.cases import poiseuille_3d

        case = poiseuille_3d(n_across=spec["across"], precision=spec["precision"],
                             **({"kernel": spec["kernel"]} if spec.get("kernel") else {}))
    else:
        case = warpsph.poiseuille(n_across=spec["across"], precision=spec["precision"])
    kwargs = {"threads": spec["threads"]} if spec.get("threads") else {}
    if spec.get("pair_lists"):  # only this tree's Simulation knows the option (not a baseline's)
        kwargs["pair_lists"] = spec["pair_lists"]
    sim = Simulation(case, **kwargs)
    for _ in range(10):  # warm-up: kernel loads, first grid build
        sim.step()
    steps, t0, cpu0 = 0, time.perf_counter(), time.process_time()
    while steps < spec["min_steps"] or time.perf_counter() - t0 < spec["min_seconds"]:
        sim.step()
        steps += 1
    elapsed = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    try:
        interactions = sim.solver.interactions_per_evaluation()
    except AttributeError:
        interactions = None
    out = {"particles": sim.n_particles, "steps": steps, "seconds": elapsed,
           "particle_steps_per_s": sim.n_particles * steps / elapsed,
           # per second of CPU time of all threads: on a loaded machine the wall rate follows the
           # load, the CPU time of a one-thread run much less (the work, not the wait for a core)
           "cpu_seconds": cpu, "particle_steps_per_cpu_s": sim.n_particles * steps / cpu,
           "interactions_per_eval": interactions,
           "interactions_per_s": None if interactions is None else 2 * interactions * steps / elapsed,
           "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0}
    if spec.get("phases"):
        prof = Simulation(case, profile=True, **kwargs)
        for _ in range(10):
            prof.step()
        prof.solver.profile.totals.clear()
        n = max(20, steps // 4)
        for _ in range(n):
            prof.step()
        out["phases_ms_per_step"] = {k: v / n * 1e3 for k, v in prof.solver.profile.totals.items()}
        plan = getattr(prof.solver, "plan", None)  # revisions before the scheme objects have none
        if plan is not None:
            launches = (*plan.before_dt, *plan.after_dt)
            out["launches_per_step"] = {"launches": len(launches),
                                        "chunked": sum(len(l.commands) > 1 for l in launches)}
    return out


def run_worker(spec: dict, pythonpath: str | None = None) -> dict:
    """``spec`` measured in a subprocess importing warpsph from ``pythonpath`` (default: the tree
    this script is in, not whichever warpsph the interpreter would find first)."""
    if pythonpath is not None:
        spec = {k: v for k, v in spec.items() if k != "pair_lists"}  # an option of this tree only
    pythonpath = pythonpath or str(HERE.parent)
    env = dict(os.environ)
    env["PYTHONPATH"] = pythonpath + os.pathsep + env.get("PYTHONPATH", "")
    proc = subprocess.run([sys.executable, str(HERE / "throughput.py"), "--worker", json.dumps(spec)],
                          capture_output=True, text=True, env=env, cwd=pythonpath)
    if proc.returncode != 0:
        raise RuntimeError(f"worker {spec} failed:\n{proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def numpy_rate(across: int, min_steps: int, min_seconds: float) -> dict:
    from numpy_sph import NumpySPH

    sim = NumpySPH(across)
    sim.step()
    steps, t0 = 0, time.perf_counter()
    while steps < min_steps or time.perf_counter() - t0 < min_seconds:
        sim.step()
        steps += 1
    elapsed = time.perf_counter() - t0
    return {"particles": sim.n_particles, "particle_steps_per_s": sim.n_particles * steps / elapsed,
            "interactions_per_s": 2 * sim.n_interactions * steps / elapsed}


def baseline_tree(rev: str) -> str:
    """A checkout of ``rev`` in a temporary git worktree; returns its path."""
    path = tempfile.mkdtemp(prefix="warpsph-baseline-")
    subprocess.run(["git", "worktree", "add", "--detach", path, rev], cwd=HERE.parent, check=True,
                   capture_output=True)
    return path


def phase_split(args, base, tree) -> list:
    """(label, worker result with phases) at ``--phase-across`` across, fp32: this tree on its
    lists and on full lists, on 2 threads and 1, and the baseline tree (if any) beside them."""
    spec = dict(base, across=args.phase_across, precision="fp32", phases=True)
    spec.pop("pair_lists", None)
    runs = []
    for threads in (2, 1):
        if tree is not None:
            runs.append((f"{args.baseline}, {threads} thr", run_worker(dict(spec, threads=threads), pythonpath=tree)))
        runs.append((f"full lists, {threads} thr", run_worker(dict(spec, threads=threads, pair_lists="full"))))
        runs.append((f"{args.pair_lists or 'auto'} lists, {threads} thr",
                     run_worker(dict(spec, threads=threads, **({"pair_lists": args.pair_lists} if args.pair_lists
                                                                else {})))))
    return runs


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--worker", help=argparse.SUPPRESS)
    p.add_argument("--across", type=int, nargs="+", default=[20, 40, 80, 160])
    p.add_argument("--precision", nargs="+", default=["fp32", "fp64"])
    p.add_argument("--min-steps", type=int, default=30)
    p.add_argument("--min-seconds", type=float, default=3.0)
    p.add_argument("--numpy-max-across", type=int, default=80, help="skip the numpy reference above this")
    p.add_argument("--baseline", default=None, help="git revision of warpsph to measure beside this one")
    p.add_argument("--interleave", type=int, default=0,
                   help="with --baseline: this many alternating pairs per resolution (median ratio)")
    p.add_argument("--no-record", action="store_true")
    p.add_argument("--pair-lists", choices=["auto", "full", "half"], default=None,
                   help="this tree's Verlet lists (default: the solver's auto, half on the CPU)")
    p.add_argument("--phase-across", type=int, default=40, help="resolution of the per-phase split")
    p.add_argument("--one-thread-max-across", type=int, default=80, help="1-thread runs up to this resolution")
    p.add_argument("--peer", choices=["pysph"], help="time PySPH's poiseuille example between two warpsph runs "
                   "(40 across, fp32, unless one --across/--precision is given); see benchmarks/peer_pysph.py")
    p.add_argument("--peer-venv", default=None, help="PySPH's scratch venv (default ~/.cache/warpsph-peers/pysph)")
    p.add_argument("--peer-steps", type=int, default=500, help="PySPH steps timed after its warm-up")
    p.add_argument("--peer-threads", type=int, default=2, help="threads for both codes in --peer")
    p.add_argument("--peer-rounds", type=int, default=1,
                   help="with --peer: this many PySPH runs, each between two warpsph runs (the median ratio)")
    p.add_argument("--dim", type=int, choices=(2, 3), default=2,
                   help="3: the 3D plates (periodic in x and y) per kernel beside the 2D channel, in alternating runs")
    p.add_argument("--kernels", nargs="+", default=["wendland_c2", "gaussian"], help="with --dim 3: the 3D kernels")
    args = p.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(json.loads(args.worker))))
        return 0
    if args.peer:
        import peer_pysph

        return peer_pysph.compare(args, run_worker)
    if args.dim == 3:
        import throughput_3d

        return throughput_3d.compare(args, run_worker)

    base = {"min_steps": args.min_steps, "min_seconds": args.min_seconds}
    if args.pair_lists:
        base["pair_lists"] = args.pair_lists
    rows = []
    for precision in args.precision:
        for n in args.across:
            r = run_worker(dict(base, across=n, precision=precision))
            rows.append((precision, n, r))
            print(f"warpsph {precision} {n:4d} across: {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s, "
                  f"{r['peak_rss_mib']:.0f} MiB", flush=True)
    one_thread = {n: run_worker(dict(base, across=n, precision="fp32", threads=1)) for n in args.across
                  if n <= args.one_thread_max_across}
    numpy_rows = {n: numpy_rate(n, 3, args.min_seconds) for n in args.across if n <= args.numpy_max_across}
    for n, r in numpy_rows.items():
        print(f"numpy   fp64 {n:4d} across: {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s", flush=True)
    baseline, baseline_one, pair_ratios = {}, {}, {}
    tree = baseline_tree(args.baseline) if args.baseline else None
    try:
        phase_runs = phase_split(args, base, tree)
        if args.baseline:
            for n in args.across:
                baseline[n] = run_worker(dict(base, across=n, precision="fp32"), pythonpath=tree)
            baseline_one = {n: run_worker(dict(base, across=n, precision="fp32", threads=1), pythonpath=tree)
                            for n in args.across if n <= args.one_thread_max_across}
            for n in (n for n in args.across if n <= 80 and args.interleave > 0):
                spec = dict(base, across=n, precision="fp32")
                pair_ratios[n] = []
                for k in range(args.interleave):
                    trees = (None, tree) if k % 2 == 0 else (tree, None)
                    rate = {t: run_worker(spec, pythonpath=t)["particle_steps_per_s"] for t in trees}
                    pair_ratios[n].append(rate[None] / rate[tree])
                    print(f"pair {k}, {n} across: ratio {pair_ratios[n][-1]:.3f}", flush=True)
    finally:
        if tree is not None:
            subprocess.run(["git", "worktree", "remove", "--force", tree], cwd=HERE.parent, capture_output=True)

    # the cost per particle-step against 40 across (issue 14's linearity measure) where measured
    ref_across = 40 if 40 in args.across else args.across[0]
    lines = ["Full predictor-corrector step (every pass, both stages, the dt reduction) on the periodic "
             "Poiseuille case (1 mm x 1 mm, Morris parameters), default scheme. Rates in millions per second.", "",
             "| precision | across | particles | M particle-steps/s | M interactions/s | cost per particle-step vs "
             f"{ref_across} across | peak RSS MiB | 1-thread M p-steps/s | 2-thread speed-up | numpy M p-steps/s | "
             "ratio to numpy |" + (f" {args.baseline} M p-steps/s | ratio to {args.baseline} |" if baseline else ""),
             "|" + "---|" * (11 + (2 if baseline else 0))]
    for precision in args.precision:
        sel = [(n, r) for prec, n, r in rows if prec == precision]
        ref_cost = 1.0 / next(r for n, r in sel if n == ref_across)["particle_steps_per_s"]
        for n, r in sel:
            rate = r["particle_steps_per_s"]
            one = one_thread.get(n) if precision == "fp32" else None
            num = numpy_rows.get(n)
            cells = [precision, n, r["particles"], f"{rate / 1e6:.3f}",
                     f"{r['interactions_per_s'] / 1e6:.1f}" if r["interactions_per_s"] else "-",
                     f"{(1.0 / rate) / ref_cost:.2f}", f"{r['peak_rss_mib']:.0f}",
                     f"{one['particle_steps_per_s'] / 1e6:.3f}" if one else "-",
                     f"{rate / one['particle_steps_per_s']:.2f}" if one else "-",
                     f"{num['particle_steps_per_s'] / 1e6:.3f}" if num else "-",
                     f"{rate / num['particle_steps_per_s']:.1f}" if num else "-"]
            if baseline:
                b = baseline.get(n) if precision == "fp32" else None
                cells += [f"{b['particle_steps_per_s'] / 1e6:.3f}" if b else "-",
                          f"{rate / b['particle_steps_per_s']:.2f}" if b else "-"]
            lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    if one_thread:
        lines += ["", "One thread, fp32, per second of CPU time (`time.process_time` over the timed steps): "
                  "the cost of the work, which the load moves far less than the wall-clock rates above"
                  + (f"; {args.baseline} beside it" if baseline_one else ""), "",
                  "| across | M particle-steps per CPU-s | cost per particle-step vs " f"{ref_across} across |"
                  + (f" {args.baseline} M p-steps per CPU-s | ratio to {args.baseline} |" if baseline_one else ""),
                  "|---|---|---|" + ("---|---|" if baseline_one else "")]
        ref_one = one_thread.get(ref_across) or next(iter(one_thread.values()))
        for n, r in one_thread.items():
            rate = r["particle_steps_per_cpu_s"]
            cells = [n, f"{rate / 1e6:.3f}", f"{ref_one['particle_steps_per_cpu_s'] / rate:.2f}"]
            if baseline_one:
                b = baseline_one.get(n)
                cells += [f"{b['particle_steps_per_cpu_s'] / 1e6:.3f}", f"{rate / b['particle_steps_per_cpu_s']:.2f}"] if b \
                    else ["-", "-"]
            lines.append("| " + " | ".join(str(c) for c in cells) + " |")
    if pair_ratios:
        lines += ["", f"Alternating pairs (this tree and {args.baseline} back to back, order alternating), fp32: "
                  f"ratio of M particle-steps/s", "", "| across | pairs | median ratio | min | max |", "|---|---|---|---|---|"]
        for n, ratios in pair_ratios.items():
            lines.append(f"| {n} | {len(ratios)} | {statistics.median(ratios):.3f} | {min(ratios):.3f} | {max(ratios):.3f} |")
    if phase_runs:
        lines += ["", f"Time per step by phase, fp32, {args.phase_across} across (synchronised after each phase, so "
                  "the sum exceeds the unprofiled step); launches per step (chunked: split over threads):", "",
                  "| phase | " + " | ".join(label for label, _ in phase_runs) + " |", "|---|" + "---|" * len(phase_runs)]
        names = []
        for _, r in phase_runs:
            names += [k for k in r["phases_ms_per_step"] if k not in names]
        names.sort(key=lambda k: -max(r["phases_ms_per_step"].get(k, 0.0) for _, r in phase_runs))
        for k in names:
            lines.append(f"| {k} | " + " | ".join(
                f"{r['phases_ms_per_step'][k]:.3f}" if k in r["phases_ms_per_step"] else "-" for _, r in phase_runs) + " |")
        lines.append("| **sum of phases** | " + " | ".join(
            f"{sum(r['phases_ms_per_step'].values()):.3f}" for _, r in phase_runs) + " |")
        lines.append("| unprofiled step (ms) | " + " | ".join(
            f"{r['particles'] / r['particle_steps_per_s'] * 1e3:.3f}" for _, r in phase_runs) + " |")
        lines.append("| launches per step (chunked) | " + " | ".join(
            f"{r['launches_per_step']['launches']} ({r['launches_per_step']['chunked']})" if r.get("launches_per_step")
            else "-" for _, r in phase_runs) + " |")
    table = "\n".join(lines)
    print(table)
    if not args.no_record:
        append_results("Throughput: periodic Poiseuille, full step", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
