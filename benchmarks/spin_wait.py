"""What the launcher's spin between hand-offs (warpsph/spin.py) does to the step: the periodic
Poiseuille case on two threads with ``WARPSPH_SPIN_US`` = 500 (the default) and 0 (sleep at
once), alone and as two runs at the same time (the cores oversubscribed, where the spin
policy is to stop spinning), each measured in its own process.

    python benchmarks/spin_wait.py                      # 20 and 40 across
    python benchmarks/spin_wait.py --across 40 --rounds 3 --no-record

Steps per second of each run, the median over ``--rounds`` alternating rounds of ``--seconds``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))

from common import append_results  # noqa: E402

WORKER = """
import json, sys, time
import warpsph
across, seconds = int(sys.argv[1]), float(sys.argv[2])
sim = warpsph.Simulation(warpsph.poiseuille(n_across=across, precision="fp32"), threads=2)
for _ in range(30):
    sim.step()
t0, steps = time.perf_counter(), 0
while time.perf_counter() - t0 < seconds:
    sim.step()
    steps += 1
print(json.dumps({"steps_per_s": steps / (time.perf_counter() - t0), "particles": sim.n_particles}))
"""


def run(across: int, seconds: float, spin_us: float, copies: int) -> list[dict]:
    """``copies`` runs at once, each in its own process; their results."""
    env = {**os.environ, "WARPSPH_SPIN_US": str(spin_us)}
    procs = [subprocess.Popen([sys.executable, "-c", WORKER, str(across), str(seconds)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True) for _ in range(copies)]
    return [json.loads(p.communicate()[0].strip().splitlines()[-1]) for p in procs]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[20, 40])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)
    load = os.getloadavg()[0]
    lines = [f"Periodic Poiseuille, fp32, default scheme, 2 threads a run; steps/s of each run, the median of "
             f"{args.rounds} alternating rounds of {args.seconds:g} s; load average at the start {load:.1f}.", "",
             "| across | particles | runs at once | spin 500 us: steps/s a run | spin 0: steps/s a run | ratio |",
             "|---|---|---|---|---|---|"]
    for across in args.across:
        for copies in (1, 2):
            rates = {500.0: [], 0.0: []}
            particles = 0
            for _ in range(args.rounds):
                for spin_us in rates:
                    results = run(across, args.seconds, spin_us, copies)
                    rates[spin_us].append(statistics.mean(r["steps_per_s"] for r in results))
                    particles = results[0]["particles"]
            on, off = statistics.median(rates[500.0]), statistics.median(rates[0.0])
            print(across, copies, f"{on:.0f} {off:.0f}", flush=True)
            lines.append(f"| {across} | {particles} | {copies} | {on:.0f} | {off:.0f} | {on / off:.2f} |")
    table = "\n".join(lines)
    print(table)
    if not args.no_record:
        append_results("The launcher's spin between hand-offs (benchmarks/spin_wait.py)", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
