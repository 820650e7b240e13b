"""What the order of the particle slots costs: the full step of the periodic Poiseuille case
with its slots in the builder's order (rows of the lattice), in a random order, and sorted by
hash-grid cell along a Morton (Z-order) curve, measured in one process, alternating.

A random order is what slot order degrades towards when particles mix (or open boundaries
recycle slots); the Morton order is what a periodic re-sort (issue 14, item 3) would restore.
The gap between the first two bounds what a re-sort can win for this case; the third shows
whether a sort beats the lattice's own row order.

    python benchmarks/memory_order.py                      # 160 and 320 across, 2 threads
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


def morton_order(x: np.ndarray, cell: float) -> np.ndarray:
    """Slot order along a Z-order curve of the cells of side ``cell`` (2D or 3D positions)."""
    c = np.floor((x - x.min(axis=0)) / cell).astype(np.uint64)
    key = np.zeros(len(x), dtype=np.uint64)
    for bit in range(21):
        for axis in range(x.shape[1]):
            key |= ((c[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(bit * x.shape[1] + axis)
    return np.argsort(key, kind="stable")


def permuted(case, order: np.ndarray):
    p = case.particles
    particles = dataclasses.replace(p, position=p.position[order], kind=p.kind[order], volume=p.volume[order],
                                    velocity=p.velocity[order], wall_velocity=p.wall_velocity[order])
    return dataclasses.replace(case, particles=particles)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[160, 320])
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=3.0, help="per measurement")
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)

    import warpsph

    lines = [f"Periodic Poiseuille, fp32, default scheme, {args.threads} thread(s); M particle-steps/s, median "
             f"of {args.rounds} alternating rounds of >= {args.seconds:g} s (after 10 steps of warm-up); load average "
             f"at the start {os.getloadavg()[0]:.1f}.", "",
             "| across | particles | builder order | random order | Morton order of grid cells | random / builder | "
             "Morton / builder |", "|---|---|---|---|---|---|---|"]
    cpu_lines = ["", "The same runs per second of CPU time (all threads; `time.process_time`), which the load moves "
                 "less:", "", "| across | builder order | random order | Morton order | random / builder | "
                 "Morton / builder |", "|---|---|---|---|---|---|"]
    for across in args.across:
        case = warpsph.poiseuille(n_across=across)
        x = case.particles.position[:, :2]
        cell = case.params.support_radius + case.params.neighbour_skin
        orders = {"builder": np.arange(len(x)), "random": np.random.default_rng(0).permutation(len(x)),
                  "morton": morton_order(x, cell)}
        sims = {name: warpsph.Simulation(permuted(case, o), threads=args.threads) for name, o in orders.items()}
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
        print(across, {k: f"{v / 1e6:.3f}" for k, v in med.items()}, flush=True)
        lines.append(f"| {across} | {sims['builder'].n_particles} | {med['builder'] / 1e6:.3f} | "
                     f"{med['random'] / 1e6:.3f} | {med['morton'] / 1e6:.3f} | {med['random'] / med['builder']:.2f} | "
                     f"{med['morton'] / med['builder']:.2f} |")
        cpu_lines.append(f"| {across} | {cpu['builder'] / 1e6:.3f} | {cpu['random'] / 1e6:.3f} | {cpu['morton'] / 1e6:.3f} | "
                         f"{cpu['random'] / cpu['builder']:.2f} | {cpu['morton'] / cpu['builder']:.2f} |")
        for sim in sims.values():
            sim.close()
    table = "\n".join(lines + cpu_lines)
    print(table)
    if not args.no_record:
        append_results("Slot order: builder, random and Morton order (benchmarks/memory_order.py)", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
