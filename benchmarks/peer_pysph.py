"""PySPH's ``poiseuille`` example timed between two warpsph runs of the periodic Poiseuille case.

PySPH is built on request in a scratch venv outside the repository (default
~/.cache/warpsph-peers/pysph, or ``--peer-venv``) and is never vendored: this file only drives
the example that PySPH ships, pysph/examples/poiseuille.py (TVFScheme, quintic spline with
h = dx, five wall layers, periodic in x through ghost copies made by its DomainManager).

    python benchmarks/throughput.py --peer pysph          # warpsph, PySPH, warpsph at 40 across
    python benchmarks/peer_pysph.py --build               # only build (or check) the venv

The example has no resolution option: its spacing is the module global ``dx = 1/60`` across a
gap of 1 (its units), with a periodic length of 0.4 gaps. The driver sets that global (and
``h0``, ``ghost_extent``, which are derived from it) to gap / across, and the periodic length
to one gap, so that both codes step the same 1 x 1 gap square at the same spacing.

This file is also the driver that the venv's interpreter runs (``--driver SPEC``), so its top
level imports only the standard library.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_VENV = Path.home() / ".cache" / "warpsph-peers" / "pysph"

# Everything the build and the run import, pinned to the versions that built and ran on
# Python 3.11 here. PySPH 1.0b2 is a pre-release, hence the exact pin (pip would not pick it
# otherwise once a later final release exists). The build runs with --no-build-isolation
# against these pins because PySPH's and compyle's pyproject.toml ask for an unpinned
# "Cython>=0.20" and "oldest-supported-numpy": an isolated build would compile against
# whatever those resolve to on the day, not against the numpy that the venv then imports.
# Cython 3.3.2 builds both, and compyle uses the same Cython at run time to compile the
# generated equations, so it must be pinned too; no cython<3 was needed.
BUILD_PINS = ("setuptools==65.5.0", "wheel==0.45.1", "cython==3.3.2", "numpy==2.4.6",
              "mako==1.4.3", "pytools==2026.1.1", "Beaker==1.14.1")
PEER_PINS = ("cyarray==1.2", "compyle==0.9.1", "pysph==1.0b2")

RESULT_MARK = "PYSPH_PEER_RESULT "
EXAMPLE_GAP = 1.0          # pysph/examples/poiseuille.py: Ly = 2 d with d = 0.5
EXAMPLE_WALL_LAYERS = 5    # ghost_extent = 5 dx on each side


def example_layout(across: int, length: float) -> dict:
    """Real particles of the example at ``across`` particles across the gap and a periodic
    length of ``length`` gaps: rows at (k + 1/2) dx, as its create_particles makes them."""
    along = round(length * across)
    fluid = across * along
    wall = 2 * EXAMPLE_WALL_LAYERS * along
    return {"along": along, "fluid": fluid, "wall": wall, "real": fluid + wall}


def particle_steps_per_s(particles: int, steps: int, seconds: float) -> float:
    if seconds <= 0 or steps <= 0:
        raise ValueError(f"particle_steps_per_s: need steps > 0 and seconds > 0, got {steps}, {seconds}")
    return particles * steps / seconds


def parse_result(output: str) -> dict:
    """The driver's result: the JSON after the last RESULT_MARK line of its output."""
    lines = [l for l in output.splitlines() if l.startswith(RESULT_MARK)]
    if not lines:
        raise RuntimeError(f"PySPH driver printed no '{RESULT_MARK.strip()}' line; its output ends:\n"
                           + output[-2000:])
    return json.loads(lines[-1][len(RESULT_MARK):])


def summarise(warp_rates: list[float], peer: dict) -> dict:
    """Ratios of the mean warpsph rate to PySPH's, counting PySPH's particles without and
    with its periodic ghost copies (issue 14 quoted the latter)."""
    mean = sum(warp_rates) / len(warp_rates)
    real = particle_steps_per_s(peer["real_particles"], peer["steps"], peer["seconds"])
    total = particle_steps_per_s(peer["total_particles"], peer["steps"], peer["seconds"])
    return {"warpsph_mean": mean, "pysph_real": real, "pysph_with_copies": total,
            "ratio_real": mean / real, "ratio_with_copies": mean / total,
            "warpsph_spread": (max(warp_rates) - min(warp_rates)) / mean}


# -- the scratch venv ---------------------------------------------------------------------

def venv_python(venv: Path) -> Path:
    return Path(venv) / "bin" / "python"


def installed_versions(python: Path) -> dict | None:
    """Versions of what the driver imports, or None if the venv cannot import PySPH."""
    if not Path(python).exists():
        return None
    code = ("import json, pysph, compyle, Cython, numpy, mako; print(json.dumps({'pysph': pysph.__version__, "
            "'compyle': compyle.__version__, 'cython': Cython.__version__, 'numpy': numpy.__version__, "
            "'mako': mako.__version__}))")
    proc = subprocess.run([str(python), "-c", code], capture_output=True, text=True)
    if proc.returncode != 0:
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])


def ensure_venv(venv: Path, log=print) -> dict:
    """Build PySPH in ``venv`` unless it already imports; returns the installed versions."""
    venv = Path(venv).expanduser()
    python = venv_python(venv)
    versions = installed_versions(python)
    if versions is not None:
        return versions
    log(f"building PySPH in {venv} (a few minutes; log in {venv}/build.log)")
    venv.mkdir(parents=True, exist_ok=True)
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = [str(python), "-m", "pip", "install", "--disable-pip-version-check"]
    with (venv / "build.log").open("a") as out:
        # one at a time: pip prepares every package of a command before it installs any, and
        # PySPH's build cimports cyarray's .pxd files, so cyarray must be installed first
        for step in (list(BUILD_PINS), *(["--no-build-isolation", pin] for pin in PEER_PINS)):
            proc = subprocess.run(pip + step, stdout=out, stderr=subprocess.STDOUT)
            if proc.returncode != 0:
                raise RuntimeError(f"pip install {' '.join(step)} failed in {venv}; see {venv}/build.log")
    versions = installed_versions(python)
    if versions is None:
        raise RuntimeError(f"PySPH installed in {venv} but does not import; see {venv}/build.log")
    return versions


# -- running the example ------------------------------------------------------------------

def run_pysph(venv: Path, across: int, steps: int, warmup: int = 20, threads: int = 2,
              length: float = 1.0) -> dict:
    """One timed run of the example in the venv's interpreter, OpenMP on ``threads`` threads."""
    workdir = tempfile.mkdtemp(prefix="warpsph-pysph-")
    spec = {"across": across, "length": length, "steps": steps, "warmup": warmup, "dir": workdir}
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    env.pop("PYTHONPATH", None)  # the venv's own packages only
    try:
        proc = subprocess.run([str(venv_python(Path(venv).expanduser())), str(Path(__file__).resolve()),
                               "--driver", json.dumps(spec)], capture_output=True, text=True, env=env,
                              cwd=workdir)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    if proc.returncode != 0:
        raise RuntimeError(f"PySPH driver failed (exit {proc.returncode}):\n{(proc.stdout + proc.stderr)[-3000:]}")
    result = parse_result(proc.stdout)
    expected = example_layout(across, length)["real"]
    if result["real_particles"] != expected:
        raise RuntimeError(f"PySPH made {result['real_particles']} real particles, expected {expected} at "
                           f"{across} across: setting the example's resolution did not take effect")
    return dict(result, threads=threads)


def driver(spec: dict) -> dict:
    """Runs inside the venv: set the example's resolution, compile, warm up, time ``steps``."""
    from pysph.examples import poiseuille as example
    import pysph

    dx = EXAMPLE_GAP / spec["across"]
    example.dx = dx
    example.h0 = example.hdx * dx
    example.ghost_extent = EXAMPLE_WALL_LAYERS * dx

    class Flow(example.PoiseuilleFlow):
        def initialize(self):
            super().initialize()
            self.Lx = spec["length"] * self.Ly

    app = Flow(fname="poiseuille_peer")
    warmup, steps = spec["warmup"], spec["steps"]
    t_setup = time.perf_counter()
    app.setup(["--openmp", "--disable-output", "-q", "--max-steps", str(warmup + steps + 1),
               "-d", os.path.join(spec["dir"], "out")])
    setup_seconds = time.perf_counter() - t_setup
    # A clock at the start of every step: steps [warmup, warmup + steps) are whole loop
    # iterations of Solver.solve, excluding compilation, the first acceleration and start-up.
    stamps, counts = [], {}

    def stamp(solver):
        stamps.append(time.perf_counter())
        if solver.count == warmup:
            counts.update({pa.name: (int(pa.num_real_particles), int(pa.get_number_of_particles()))
                           for pa in solver.particles})

    app.solver.add_pre_step_callback(stamp)
    app.solver.solve(show_progress=False)
    if len(stamps) != warmup + steps + 1:
        raise RuntimeError(f"PySPH took {len(stamps)} steps, expected {warmup + steps + 1} (tf reached?)")
    return {"pysph_version": pysph.__version__, "across": spec["across"], "length": spec["length"],
            "warmup": warmup, "steps": steps, "seconds": stamps[warmup + steps] - stamps[warmup],
            "dt": app.solver.dt,            "setup_seconds": setup_seconds, "arrays": counts,
            "real_particles": sum(c[0] for c in counts.values()),
            "total_particles": sum(c[1] for c in counts.values()),
            "fluid_neighbours": mean_fluid_neighbours(app)}


def mean_fluid_neighbours(app) -> float | None:
    """Mean neighbours of a fluid particle over all arrays, within PySPH's NNPS radius."""
    try:
        from cyarray.carray import UIntArray

        names = [pa.name for pa in app.particles]
        dst = names.index("fluid")
        nbrs, total = UIntArray(), 0
        n_fluid = int(app.particles[dst].num_real_particles)
        for src in range(len(names)):
            for i in range(n_fluid):
                app.nnps.get_nearest_particles_no_cache(src, dst, i, nbrs, False)
                total += nbrs.length
        return total / n_fluid
    except Exception:  # reporting only: an NNPS API change must not lose the timing
        return None


# -- the comparison that throughput.py --peer pysph runs -------------------------------------

def compare(args, run_worker, record=None) -> int:
    """warpsph, PySPH, warpsph at one resolution in one run (``--peer-rounds`` N: N PySPH runs,
    each between two warpsph runs, 2N + 1 runs in all); print and record the table. Each PySPH
    run's ratio is to the mean of the warpsph runs on either side of it; with several rounds
    the median ratio is the figure (the machine's load moves single runs by 10-20 %)."""
    across = args.across[0] if len(args.across) == 1 else 40
    precision = args.precision[0] if len(args.precision) == 1 else "fp32"
    threads = args.peer_threads
    rounds = max(1, getattr(args, "peer_rounds", 1))
    venv = Path(args.peer_venv).expanduser() if args.peer_venv else DEFAULT_VENV
    versions = ensure_venv(venv)
    print(f"PySPH {versions['pysph']} in {venv}; compiling the example (cached after the first run)", flush=True)
    run_pysph(venv, across, steps=2, warmup=1, threads=threads)  # compile outside the sequence
    load_before = os.getloadavg()
    spec = {"min_steps": args.min_steps, "min_seconds": args.min_seconds, "across": across,
            "precision": precision, "threads": threads}
    runs = []
    for label in ["warpsph", *(["pysph", "warpsph"] * rounds)]:
        if label == "pysph":
            r = run_pysph(venv, across, steps=args.peer_steps, threads=threads)
            rate = particle_steps_per_s(r["total_particles"], r["steps"], r["seconds"])
        else:
            r = run_worker(spec)
            rate = r["particle_steps_per_s"]
        runs.append((label, r))
        counted = " counting periodic copies" if label == "pysph" else ""
        print(f"{label:8s}: {rate / 1e6:.3f} M particle-steps/s{counted} ({r['steps']} steps, {r['seconds']:.2f} s)",
              flush=True)
    summaries = [summarise([runs[2 * k][1]["particle_steps_per_s"], runs[2 * k + 2][1]["particle_steps_per_s"]],
                           runs[2 * k + 1][1]) for k in range(rounds)]
    table = results_table(runs, summaries, versions, across, precision, threads, load_before)
    print(table)
    if not args.no_record:
        if record is None:
            from common import append_results as record
        record("Throughput beside PySPH: periodic Poiseuille, warpsph / PySPH / warpsph in one run", table)
    return 0


def results_table(runs, summaries, versions, across, precision, threads, load_before) -> str:
    """``summaries``: one :func:`summarise` per PySPH run (runs 2, 4, ...), or a single one."""
    if isinstance(summaries, dict):
        summaries = [summaries]
    peer = runs[1][1]
    arrays = ", ".join(f"{name} {real} + {total - real} copies" for name, (real, total) in peer["arrays"].items())
    nbrs = peer.get("fluid_neighbours")
    lines = [
        f"Periodic Poiseuille, {across} across the gap, a square one gap long, {threads} thread(s) each, run in "
        "this order in one process tree. warpsph: default scheme, "
        f"{precision}, `throughput.py` worker. PySPH {versions['pysph']} (compyle {versions['compyle']}, Cython "
        f"{versions['cython']}, numpy {versions['numpy']}): its `poiseuille` example (TVFScheme, quintic spline, "
        f"h = dx, 5 wall layers, fp64: its Cython backend has no single precision), OpenMP, "
        f"OMP_NUM_THREADS={threads}, OMP_WAIT_POLICY {os.environ.get('OMP_WAIT_POLICY') or 'unset'}, output "
        f"disabled, spacing set to gap / {across} and length to one gap; {peer['steps']} steps timed after "
        f"{peer['warmup']} warm-up steps, compilation excluded. Its particles: {arrays}"
        + (f"; {nbrs:.1f} neighbours per fluid particle." if nbrs else ".")
        + " A PySPH step (PECIntegrator) evaluates the accelerations once, a warpsph step twice."
        + f" Load average before the sequence: {', '.join(f'{v:.1f}' for v in load_before)}.",
        "",
        "| run | code | particles | steps | seconds | M particle-steps/s |",
        "|---|---|---|---|---|---|",
    ]
    for i, (label, r) in enumerate(runs, 1):
        if label == "pysph":
            summary = summaries[(i - 2) // 2]
            parts = f"{r['real_particles']} ({r['total_particles']} with periodic copies)"
            rate = (f"{summary['pysph_real'] / 1e6:.3f} ({summary['pysph_with_copies'] / 1e6:.3f} counting the "
                    "copies)")
            name = f"PySPH {versions['pysph']}"
        else:
            parts, rate, name = str(r["particles"]), f"{r['particle_steps_per_s'] / 1e6:.3f}", "warpsph"
        lines.append(f"| {i} | {name} | {parts} | {r['steps']} | {r['seconds']:.2f} | {rate} |")
    lines.append("")
    for k, summary in enumerate(summaries):
        lines.append(f"warpsph (mean of runs {2 * k + 1} and {2 * k + 3}, which differ by "
                     f"{summary['warpsph_spread']:.0%}) / PySPH (run {2 * k + 2}): "
                     f"**{summary['ratio_with_copies']:.2f}x** counting PySPH's periodic copies as issue 14 did, "
                     f"{summary['ratio_real']:.2f}x counting only its real particles.")
    if len(summaries) > 1:
        with_copies = sorted(s["ratio_with_copies"] for s in summaries)
        real = sorted(s["ratio_real"] for s in summaries)
        lines += ["", f"Median of the {len(summaries)} rounds: **{statistics.median(with_copies):.2f}x** counting "
                  f"the copies (range {with_copies[0]:.2f}-{with_copies[-1]:.2f}), "
                  f"{statistics.median(real):.2f}x counting real particles."]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--driver", help=argparse.SUPPRESS)
    p.add_argument("--build", action="store_true", help="build (or check) the venv and print the versions")
    p.add_argument("--peer-venv", default=None, help=f"the venv (default {DEFAULT_VENV})")
    p.add_argument("--run", type=int, metavar="ACROSS", help="time the example alone at ACROSS particles across")
    p.add_argument("--steps", type=int, default=500)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    if args.driver:
        print(RESULT_MARK + json.dumps(driver(json.loads(args.driver))), flush=True)
        return 0
    venv = Path(args.peer_venv).expanduser() if args.peer_venv else DEFAULT_VENV
    if args.build or args.run:
        print(json.dumps(ensure_venv(venv)))
    if args.run:
        r = run_pysph(venv, args.run, steps=args.steps, threads=args.threads)
        rate = particle_steps_per_s(r["total_particles"], r["steps"], r["seconds"])
        print(json.dumps(r))
        print(f"PySPH: {rate / 1e6:.3f} M particle-steps/s counting periodic copies, "
              f"{rate * r['real_particles'] / r['total_particles'] / 1e6:.3f} M without")
    return 0


if __name__ == "__main__":
    sys.exit(main())
