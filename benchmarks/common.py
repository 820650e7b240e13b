"""Shared helpers for the benchmarks: machine description and the results file."""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results.md"


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        import warp as wp

        warp_version = wp.__version__
    except Exception:  # pragma: no cover - reporting only
        warp_version = "?"
    mem = ""
    try:
        kb = int(next(l for l in Path("/proc/meminfo").read_text().splitlines() if l.startswith("MemTotal")).split()[1])
        mem = f", {kb / 2**20:.0f} GiB"
    except (OSError, StopIteration, ValueError):
        pass
    return (f"{cpu}, {os.cpu_count()} cores{mem}; Python {platform.python_version()}, "
            f"warp {warp_version}, numpy {__import__('numpy').__version__}")


def git_revision() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], capture_output=True,
                               text=True, cwd=Path(__file__).parent).stdout.strip()
        return rev + ("+local changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def append_results(title: str, body: str) -> None:
    """Append a dated section to benchmarks/results.md."""
    stamp = datetime.datetime.now().strftime("%Y-%m-%d %H:%M")
    load = ", ".join(f"{v:.1f}" for v in os.getloadavg())
    header = f"\n## {title}\n\n{stamp} · revision {git_revision()} · {machine()} · load average at the end {load}\n\n"
    with RESULTS.open("a") as f:
        if RESULTS.stat().st_size == 0:
            f.write("# Benchmark results\n\nAppended by the scripts in `benchmarks/`; newest last.\n")
        f.write(header + body.rstrip() + "\n")
    print(f"appended to {RESULTS}")


def json_folder(record: bool) -> Path:
    """Where a benchmark keeps its runs' JSON: benchmarks/validation/ when it records its table,
    a new temporary folder with --no-record (such a run leaves the checkout as it was)."""
    if record:
        folder = RESULTS.parent / "validation"
        folder.mkdir(exist_ok=True)
        return folder
    return Path(tempfile.mkdtemp(prefix="warpsph-benchmark-"))


def study_rows(path, tool: str) -> list[dict] | None:
    """The rows of a study's results.json; None, with the one-line message of ``tool``, when
    the file is not there."""
    path = Path(path)
    if not path.exists():
        print(f"{tool}: {path}: no such file", file=sys.stderr)
        return None
    data = json.loads(path.read_text())
    return data["rows"] if isinstance(data, dict) else data


def report(text: str, title: str | None) -> None:
    """Print a benchmark's table; with a title, also append it to benchmarks/results.md."""
    print(text)
    if title:
        append_results(title, text)

