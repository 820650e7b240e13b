"""Launching kernels in chunks from a small thread pool.

Warp runs a CPU launch on one thread and releases the GIL while it runs, so launching
``threads`` chunks of the particle range concurrently uses that many cores. Every kernel
takes ``offset`` (its first particle) and, where it reduces, ``chunk`` (its slot in the
reduction array), so chunks never write the same element. On full Verlet lists the result
does not depend on the number of threads; a half-list pass adds into its chunk's row of the
per-chunk sums (``kernels/structs.py``, ``PairSums``), so its result is bit-stable for a given
number of threads. On CUDA one chunk covers everything.

:func:`resolve_pair_lists` picks the list layout for a device and scheme; :class:`PhaseTimer` times the
launches of a step by name (``Solver(profile=True)``).

Launches are recorded once (``wp.launch(..., record_cmd=True)``) and replayed, which keeps
the per-step Python overhead to a few microseconds per launch. After a hand-off the threads
spin for a while (``spin_us``, ``WARPSPH_SPIN_US``; ``warpsph/spin.py``) instead of
sleeping: a worker for its next chunk, the calling thread for the workers' chunks.
"""

from __future__ import annotations

import itertools
import os
import queue
import threading
import time
import weakref
from collections import defaultdict

import numpy as np
import warp as wp

from . import fpenv
from .errors import ParameterError
from .kernels import common
from .spin import JOIN_GRACE_US, WORKER_GRACE_US, SpinBoard, default_spin_us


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
    scheme has a half-list pass, full lists on CUDA, where a pair pass would need atomics."""
    if choice is None:
        choice = os.environ.get("WARPSPH_PAIR_LISTS") or "auto"
    if choice not in ("auto", *common.PAIR_LISTS):
        raise ParameterError(f"pair_lists must be one of auto, {', '.join(common.PAIR_LISTS)}; got {choice!r}")
    on_cpu = not wp.get_device(device).is_cuda
    if choice == "auto":
        return "half" if on_cpu and scheme.supports_half_lists() else "full"
    if choice == "half" and not on_cpu:
        # a pair pass adds j's terms with plain loads and stores, which rows of one chunk can
        # do in turn on a CPU thread; a CUDA launch runs its rows concurrently and would lose updates
        raise ParameterError(f"pair_lists = 'half' runs on the CPU only, not on {device!r}; use 'full' or 'auto'")
    if choice == "half" and not scheme.supports_half_lists():
        raise ParameterError(f"pair_lists = 'half': scheme {scheme.label()!r} (viscosity_model "
                             f"{scheme.viscosity_model!r}) has no half-list pass; use 'full' or 'auto'")
    return choice


#: Below this many particles per chunk, handing a chunk to another thread costs more than it
#: saves. A hand-off (wake a worker, join it) costs ~15-25 us on 2 loaded cores
#: (benchmarks/launch_overhead.py), so a streaming pass (the integrator stages, ~10-20 ns per
#: particle) only gains from a second core at several thousand particles, while a pass over
#: neighbours (~0.3-1 us per particle) gains from about a hundred.
MIN_PARTICLES_PER_CHUNK = 4096
#: the same for passes over each particle's neighbours (``Launcher.record(..., neighbours=True)``)
MIN_PARTICLES_PER_NEIGHBOUR_CHUNK = 128


class _Worker:
    """A thread that runs the callables put on its queue (a C-level queue: the cheapest
    wake-up Python has; an executor's futures and conditions cost ~10 us more per hand-off).
    After each task it spins on its slot of the board (the number of tasks posted to it) for
    the board's spin time before it sleeps on the queue. It flushes denormals for good (it only
    runs kernels; see fpenv)."""

    def __init__(self, name: str, board: SpinBoard | None = None, slot: int = 0):
        self._queue = queue.SimpleQueue()
        self._board = board
        self._slot = slot
        self._posted = 0  # tasks put on the queue: written by the posting thread only
        self._thread = threading.Thread(target=self._loop, name=name, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        fpenv.set_flush_to_zero()
        taken = 0
        while True:
            task = self._queue.get()
            taken += 1
            if task is None:
                return
            task()
            # the next task usually follows within a step: spin for it rather than sleep
            while self._board is not None and self._board.wait_while(self._slot, taken):
                task = self._queue.get()  # posted before the count moved: returns at once
                taken += 1
                if task is None:
                    return
                task()

    def start(self, task) -> None:
        self._queue.put(task)
        self._posted += 1
        if self._board is not None:
            self._board.set(self._slot, self._posted)

    def stop(self) -> None:
        self.start(None)
        self._thread.join()


class _Claims:
    """One call's chunks, claimed in order by whichever thread is free: the calling thread
    never waits for a worker that has not woken yet (on a loaded machine the scheduler can
    leave it asleep for milliseconds), only for chunks a worker has started. Chunk c is the
    same launch (and writes the same reduction slot) whichever thread runs it."""

    def __init__(self, commands, board: SpinBoard | None = None, call: int = 0):
        self.commands = commands
        self.next = itertools.count()  # next() is atomic under the GIL
        self.finished = [threading.Lock() for _ in commands]
        for lock in self.finished:
            lock.acquire()
        self.error = None
        self.board = board  # slot c: the last call whose chunk c has finished
        self.call = call

    def run(self) -> None:
        n = len(self.commands)
        while True:
            c = next(self.next)
            if c >= n:
                return
            try:
                self.commands[c].launch()
            except BaseException as e:  # re-raised by the caller in join()
                self.error = e
            finally:
                self.finished[c].release()
                if self.board is not None:
                    self.board.set(c, self.call)

    def join(self) -> None:
        for c, lock in enumerate(self.finished):
            if self.board is not None:
                if lock.acquire(blocking=False):
                    continue
                # spin for the chunk a worker is finishing (its slot still holds the call
                # before this one), then sleep on its lock if it is not done by then
                self.board.wait_while(c, self.call - 1)
            lock.acquire()
        if self.error is not None:
            raise self.error


class RecordedLaunch:
    """One kernel over [0, n) split into chunks; ``args(offset, chunk)`` gives each chunk's inputs.

    Chunk c always writes reduction slot c; fewer chunks than threads are used when n is small
    (fewer than ``min_per_chunk`` particles a chunk). The chunks split [0, n) evenly until
    :meth:`balance` gives them equal shares of a per-row cost instead."""

    def __init__(self, kernel, n: int, n_chunks: int, args, device: str, workers,
                 min_per_chunk: int | None = None, spin_us: float | None = None):
        self.kernel = kernel
        #: the kernel's name (for the phase timer)
        self.name = kernel.func.__name__
        self.workers = workers
        self.n = n
        self._args = args
        self._device = device
        least = MIN_PARTICLES_PER_CHUNK if min_per_chunk is None else min_per_chunk
        self.n_chunks = max(1, min(n_chunks, n // max(1, least)))
        self._record([n * c // self.n_chunks for c in range(self.n_chunks + 1)])
        # the calling thread's wait for the workers' chunks: slot c holds the last call whose
        # chunk c finished (this launch's own board: the same chunk slots in every call)
        split = bool(workers) and self.n_chunks > 1
        spin = default_spin_us() if spin_us is None else spin_us
        self._board = SpinBoard(self.n_chunks, spin, JOIN_GRACE_US) if split and spin > 0 else None
        self._calls = 0

    def _record(self, bounds: list[int]) -> None:
        self.bounds = bounds
        self.commands = []
        for c in range(self.n_chunks):
            lo, hi = bounds[c], bounds[c + 1]
            if hi > lo:
                self.commands.append(
                    wp.launch(self.kernel, dim=hi - lo, inputs=self._args(lo, c), device=self._device,
                              record_cmd=True)
                )

    def balance(self, cumulative_cost) -> None:
        """Chunk bounds at equal shares of the cost: ``cumulative_cost[i]`` is the cost of rows
        [0, i) (n + 1 values, non-decreasing). The bounds are a function of the costs alone, so
        a run stays bit-stable for a given thread count when the costs are (the list lengths
        after a rebuild are)."""
        if self.n_chunks == 1:
            return
        total = float(cumulative_cost[-1])
        targets = [total * c / self.n_chunks for c in range(1, self.n_chunks)]
        inner = np.searchsorted(cumulative_cost, targets).tolist()
        bounds = [0, *(min(max(int(b), 0), self.n) for b in inner), self.n]
        if bounds != self.bounds:
            self._record(bounds)

    def __call__(self) -> None:
        if not self.workers or len(self.commands) == 1:
            for cmd in self.commands:
                cmd.launch()
        else:
            # the calling thread claims chunks too: one hand-off fewer per launch, and no wait
            # for a worker the scheduler has not woken
            self._calls += 1
            claims = _Claims(self.commands, self._board, self._calls)
            for worker in self.workers[: len(self.commands) - 1]:
                worker.start(claims.run)
            claims.run()
            claims.join()


class Launcher:
    def __init__(self, device: str, threads: int | None = None, spin_us: float | None = None):
        self.device = device
        self.threads = default_threads(device) if threads is None else max(1, int(threads))
        #: how long a thread spins after a hand-off before it sleeps [us] (0: never)
        self.spin_us = default_spin_us() if spin_us is None else max(0.0, float(spin_us))
        n_workers = self.threads - 1
        board = SpinBoard(n_workers, self.spin_us, WORKER_GRACE_US) if n_workers and self.spin_us > 0 else None
        self.workers = [_Worker(f"warpsph-{k}", board, k) for k in range(n_workers)]
        self._balanced = weakref.WeakSet()  # the launches that :meth:`balance` re-splits
        self._cumulative_cost = None  # the costs of the last balance, for launches recorded after it

    @property
    def n_chunks(self) -> int:
        return self.threads

    def record(self, kernel, n: int, args, neighbours: bool = False, balanced: bool | None = None) -> RecordedLaunch:
        """``kernel`` over n particles in chunks; ``neighbours``: a pass over each particle's
        neighbours, worth splitting at fewer particles (``MIN_PARTICLES_PER_NEIGHBOUR_CHUNK``);
        ``balanced`` (default: ``neighbours``): its cost per row follows the Verlet lists'
        lengths, so :meth:`balance` splits it."""
        least = MIN_PARTICLES_PER_NEIGHBOUR_CHUNK if neighbours else MIN_PARTICLES_PER_CHUNK
        launch = RecordedLaunch(kernel, n, self.n_chunks, args, self.device, self.workers, least, self.spin_us)
        if (neighbours if balanced is None else balanced) and launch.n_chunks > 1:
            self._balanced.add(launch)
            if self._cumulative_cost is not None and len(self._cumulative_cost) == n + 1:
                launch.balance(self._cumulative_cost)
        return launch

    @property
    def balances(self) -> bool:
        """Whether some launch is split by :meth:`balance` (so that its costs are worth computing)."""
        return bool(self._balanced)

    def balance(self, row_cost) -> None:
        """Split the balanced launches at equal shares of ``row_cost`` (one value per row of
        the particle range, from the Verlet lists: ``Solver.rebuild``)."""
        if not self._balanced:
            return
        cost = np.asarray(row_cost, dtype=np.float64)
        self._cumulative_cost = np.concatenate(([0.0], np.cumsum(cost)))
        for launch in list(self._balanced):
            if launch.n == len(cost):
                launch.balance(self._cumulative_cost)

    def close(self) -> None:
        for worker in self.workers:
            worker.stop()
        self.workers = []


class PhaseTimer:
    """Wall time per phase, only when enabled (it synchronises after each phase)."""

    def __init__(self, enabled: bool = False):
        self.enabled = enabled
        self.totals = defaultdict(float)

    def __call__(self, name: str, fn, *args):
        if not self.enabled:
            return fn(*args)
        t0 = time.perf_counter()
        out = fn(*args)
        wp.synchronize()
        self.totals[name] += time.perf_counter() - t0
        return out
