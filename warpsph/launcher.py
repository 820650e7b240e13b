"""Launching kernels in chunks from a small thread pool.

Warp runs a CPU launch on one thread and releases the GIL while it runs, so launching
``threads`` chunks of the particle range concurrently uses that many cores. Every kernel
takes ``offset`` (its first particle) and, where it reduces, ``chunk`` (its slot in the
reduction array), so chunks never write the same element and the result does not depend on
the number of threads. On CUDA one chunk covers everything.

Launches are recorded once (``wp.launch(..., record_cmd=True)``) and replayed, which keeps
the per-step Python overhead to a few microseconds per launch.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import warp as wp

from . import fpenv
from .errors import ParameterError
from .kernels import common


def default_threads(device: str) -> int:
    if not str(device).startswith("cpu"):
        return 1
    env = os.environ.get("WARPSPH_THREADS")
    if env:
        return max(1, int(env))
    return max(1, min(os.cpu_count() or 1, 8))


def resolve_pair_lists(choice: str | None, scheme, device: str) -> str:
    """"full" or "half" (``common.PAIR_LISTS``) from ``choice``: "half", "full", or "auto" /
    None (the environment's ``WARPSPH_PAIR_LISTS``, else auto): half lists on the CPU where the
    scheme has a half-list pass, full lists on CUDA, where a pair pass would need atomics
    (benchmarks/results.md, "Half lists")."""
    if choice is None:
        choice = os.environ.get("WARPSPH_PAIR_LISTS") or "auto"
    if choice not in ("auto", *common.PAIR_LISTS):
        raise ParameterError(f"pair_lists must be one of auto, {', '.join(common.PAIR_LISTS)}; got {choice!r}")
    if choice == "auto":
        on_cpu = not wp.get_device(device).is_cuda
        return "half" if on_cpu and scheme.supports_half_lists() else "full"
    if choice == "half" and not scheme.supports_half_lists():
        raise ParameterError(f"pair_lists = 'half': scheme {scheme.label()!r} (viscosity_model "
                             f"{scheme.viscosity_model!r}) has no half-list pass; use 'full' or 'auto'")
    return choice


#: below this many particles per chunk, handing a chunk to another thread (tens of microseconds
#: of wake-up and locking per launch) costs more than it saves: measured on 2 cores, two chunks
#: ran 560 particles at 0.84x of one, 1920 at 1.2-1.35x, 7040 at 1.4-1.6x
MIN_PARTICLES_PER_CHUNK = 768


class RecordedLaunch:
    """One kernel over [0, n) split into chunks; ``args(offset, chunk)`` gives each chunk's inputs.

    Chunk c always writes reduction slot c; fewer chunks than threads are used when n is small."""

    def __init__(self, kernel, n: int, n_chunks: int, args, device: str, pool):
        self.kernel = kernel
        #: the kernel's name (for the phase timer)
        self.name = kernel.func.__name__
        self.pool = pool
        n_chunks = max(1, min(n_chunks, n // MIN_PARTICLES_PER_CHUNK))
        bounds = [n * c // n_chunks for c in range(n_chunks + 1)]
        self.commands = []
        for c in range(n_chunks):
            lo, hi = bounds[c], bounds[c + 1]
            if hi > lo:
                self.commands.append(
                    wp.launch(kernel, dim=hi - lo, inputs=args(lo, c), device=device, record_cmd=True)
                )

    def __call__(self) -> None:
        if self.pool is None or len(self.commands) == 1:
            for cmd in self.commands:
                cmd.launch()
        else:
            # the calling thread runs the first chunk itself: one hand-off fewer per launch
            pending = [self.pool.submit(cmd.launch) for cmd in self.commands[1:]]
            self.commands[0].launch()
            for f in pending:
                f.result()


class Launcher:
    def __init__(self, device: str, threads: int | None = None):
        self.device = device
        self.threads = default_threads(device) if threads is None else max(1, int(threads))
        # worker threads only run kernels: flush denormals there for good (see fpenv)
        self.pool = (ThreadPoolExecutor(self.threads - 1, thread_name_prefix="warpsph",
                                        initializer=fpenv.set_flush_to_zero)
                     if self.threads > 1 else None)

    @property
    def n_chunks(self) -> int:
        return self.threads

    def record(self, kernel, n: int, args) -> RecordedLaunch:
        return RecordedLaunch(kernel, n, self.n_chunks, args, self.device, self.pool)

    def close(self) -> None:
        if self.pool is not None:
            self.pool.shutdown(wait=True)
            self.pool = None
