"""What the order of the particle slots costs: the full step of the periodic Poiseuille case
with its slots in the builder's order (rows of the lattice), in a random order, sorted by
hash-grid cell along a Morton (Z-order) curve, and in a random order that the run re-sorts
itself (``numerics.reorder_every``, ``warpsph.slot_order``), measured in one process,
alternating; and what one re-sort costs.

A random order is what slot order degrades towards when particles mix (or open boundaries
recycle slots); the re-sort restores the Morton order. The gap between the first two bounds
what a re-sort can win for this case; the third shows whether a sort beats the lattice's own
row order.

    python benchmarks/memory_order.py                      # 160 and 320 across, 2 threads
    python benchmarks/memory_order.py --dim 3 --across 20 30   # the 3D plates
    python benchmarks/memory_order.py --across 80 --threads 1 --no-record
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from common import append_results  # noqa: E402


def permuted(case, order: np.ndarray):
    """The case with its particles in ``order`` (every per-particle array of the builder's set)."""
    p = case.particles
    n = len(p.position)
    moved = {f.name: getattr(p, f.name)[order] for f in dataclasses.fields(p)
             if isinstance(getattr(p, f.name), np.ndarray) and len(getattr(p, f.name)) == n}
    return dataclasses.replace(case, particles=dataclasses.replace(p, **moved))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[160, 320])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=3.0, help="per measurement")
    p.add_argument("--dim", type=int, choices=(2, 3), default=2, help="3: the 3D plates (periodic in x and y)")
    p.add_argument("--length-gaps", type=float, default=None,
                   help="with --dim 3: the periodic box's side in gaps (default: the shortest the images allow)")
    p.add_argument("--reorder-every", type=int, default=20, help="the self-sorting run's numerics.reorder_every")
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)

    import warpsph
    from warpsph.cases import poiseuille_3d
    from warpsph.slot_order import morton_order

    box = f", box side {args.length_gaps:g} gaps" if args.dim == 3 and args.length_gaps else ""
    lines = [f"Periodic Poiseuille{' (3D plates' + box + ')' if args.dim == 3 else ''}, fp32, default scheme, {args.threads} thread(s); M particle-steps/s, median "
             f"of {args.rounds} alternating rounds of >= {args.seconds:g} s (after 10 steps of warm-up); load average "
             f"at the start {os.getloadavg()[0]:.1f}.", "",
             "| dim | across | particles | builder order | random order | Morton order of grid cells | random, "
             f"re-sorted by the run (reorder_every = {args.reorder_every}) | random / builder | Morton / builder | "
             "re-sorted / builder | one re-sort [ms] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    cpu_lines = ["", "The same runs per second of CPU time (all threads; `time.process_time`), which the load moves "
                 "less:", "", "| dim | across | builder order | random order | Morton order | re-sorted | random / builder | "
                 "Morton / builder | re-sorted / builder |", "|---|---|---|---|---|---|---|---|---|"]
    for across in args.across:
        if args.dim == 3:
            length = None if args.length_gaps is None else args.length_gaps * 1.0e-3
            case = poiseuille_3d(n_across=across, length=length)
        else:
            case = warpsph.poiseuille(n_across=across)
        x = case.particles.position
        cell = case.params.support_radius + case.params.neighbour_skin
        random = np.random.default_rng(0).permutation(len(x))
        orders = {"builder": np.arange(len(x)), "random": random,
                  "morton": morton_order(x, case.particles.kind, cell)}
        sims = {name: warpsph.Simulation(permuted(case, o), threads=args.threads) for name, o in orders.items()}
        resorting = dataclasses.replace(permuted(case, random), params=dataclasses.replace(
            case.params, numerics=dataclasses.replace(case.params.numerics, reorder_every=args.reorder_every)))
        sims["resorted"] = warpsph.Simulation(resorting, threads=args.threads)
        for sim in sims.values():
            for _ in range(10):
                sim.step()
        rates = {name: [] for name in sims}
        cpu_rates = {name: [] for name in sims}
        for _ in range(args.rounds):
            for name, sim in sims.items():
                steps, t0, cpu0 = 0, time.perf_counter(), time.process_time()
                while time.perf_counter() - t0 < args.seconds:
                    sim.step()
                    steps += 1
                rates[name].append(sim.n_particles * steps / (time.perf_counter() - t0))
                cpu_rates[name].append(sim.n_particles * steps / (time.process_time() - cpu0))
        med = {name: statistics.median(r) for name, r in rates.items()}
        cpu = {name: statistics.median(r) for name, r in cpu_rates.items()}
        solver = sims["resorted"].solver
        t0 = time.perf_counter()
        for _ in range(3):
            solver.reorder_slots()
            solver.rebuild()
        sort_ms = (time.perf_counter() - t0) / 3 * 1e3
        print(args.dim, across, {k: f"{v / 1e6:.3f}" for k, v in med.items()}, f"re-sort {sort_ms:.1f} ms", flush=True)
        b = med["builder"]
        lines.append(f"| {args.dim} | {across} | {sims['builder'].n_particles} | {b / 1e6:.3f} | "
                     f"{med['random'] / 1e6:.3f} | {med['morton'] / 1e6:.3f} | {med['resorted'] / 1e6:.3f} | "
                     f"{med['random'] / b:.2f} | {med['morton'] / b:.2f} | {med['resorted'] / b:.2f} | "
                     f"{sort_ms:.1f} |")
        c = cpu["builder"]
        cpu_lines.append(f"| {args.dim} | {across} | {c / 1e6:.3f} | {cpu['random'] / 1e6:.3f} | "
                         f"{cpu['morton'] / 1e6:.3f} | {cpu['resorted'] / 1e6:.3f} | {cpu['random'] / c:.2f} | "
                         f"{cpu['morton'] / c:.2f} | {cpu['resorted'] / c:.2f} |")
        for sim in sims.values():
            sim.close()
    table = "\n".join(lines + cpu_lines)
    print(table)
    if not args.no_record:
        append_results("Slot order: builder, random, Morton order and the run's own re-sort "
                       "(benchmarks/memory_order.py)", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
