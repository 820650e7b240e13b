"""What a launch costs beside its kernel's work: the recorded launch on one thread, and the
hand-off of a second chunk to a worker thread (warpsph/launcher.py), against the executor
the launcher used before (``concurrent.futures``), on a kernel that does almost nothing.

    python benchmarks/launch_overhead.py            # prints a table, appends it to results.md
    python benchmarks/launch_overhead.py --no-record

Median and minimum over rounds of 2000 launches, the variants alternating round by round; the difference between the two-chunk rows
and the one-chunk row is the hand-off (wake the worker, join it). On a shared machine the
wake-up waits for a core, so the numbers move with the load: the table records the load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from common import append_results  # noqa: E402


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--particles", type=int, default=4000)
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--launches", type=int, default=2000)
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)

    import warp as wp

    import warpsph.launcher as launcher

    wp.init()

    @wp.kernel
    def touch(a: wp.array(dtype=float), offset: int):
        i = wp.tid() + offset
        a[i] = a[i] + 1.0

    n = args.particles
    a = wp.zeros(n, dtype=float, device="cpu")
    one = launcher.Launcher("cpu", 1)
    two = launcher.Launcher("cpu", 2)
    single = one.record(touch, n, lambda offset, chunk: [a, offset])
    split = launcher.RecordedLaunch(touch, n, 2, lambda offset, chunk: [a, offset], "cpu", two.workers, 1)
    pool = ThreadPoolExecutor(1)

    def executor():
        f = pool.submit(split.commands[1].launch)
        split.commands[0].launch()
        f.result()

    variants = [("one chunk, calling thread", single),
                ("two chunks, chunks claimed by the calling thread and a worker woken through a queue (launcher.py)", split),
                ("two chunks, concurrent.futures executor (before)", executor)]
    for _, fn in variants:
        for _ in range(200):
            fn()
    times = {name: [] for name, _ in variants}
    for _ in range(args.rounds):  # the variants alternate, so that each sees the same load
        for name, fn in variants:
            t0 = time.perf_counter()
            for _ in range(args.launches):
                fn()
            times[name].append((time.perf_counter() - t0) / args.launches * 1e6)
    rows = [(name, (statistics.median(t), min(t))) for name, t in times.items()]
    base = rows[0][1][0]
    lines = [f"A kernel that adds 1 to each of {n} floats, launched {args.launches} times per round, "
             f"{args.rounds} rounds; load average at the start {os.getloadavg()[0]:.1f}.", "",
             "| launch | median us/launch | min us/launch | hand-off (median - one chunk's) us |", "|---|---|---|---|"]
    for name, (med, low) in rows:
        lines.append(f"| {name} | {med:.1f} | {low:.1f} | {med - base:.1f} |" if rows[0][0] != name
                     else f"| {name} | {med:.1f} | {low:.1f} | - |")
    table = "\n".join(lines)
    print(table)
    pool.shutdown()
    one.close()
    two.close()
    if not args.no_record:
        append_results("Launch and thread hand-off overhead (benchmarks/launch_overhead.py)", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
