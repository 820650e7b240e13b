"""Spinning instead of sleeping between the launcher's hand-offs (``warpsph/launcher.py``).

A thread that sleeps on a lock or queue is woken tens of microseconds late on a virtual machine's idle
core, twice per step. :class:`SpinBoard` holds counters that a thread waits on by spinning in
native code without the GIL (``kernels/spin_wait.py``) for up to ``spin_us`` before it falls
back to sleeping; :class:`SpinPolicy` stops the spinning while the cores are oversubscribed.
"""

from __future__ import annotations

import math
import os
import time

import warp as wp

from .errors import ParameterError
from .kernels import spin_wait

#: How long a thread spins after a hand-off before it sleeps [us]: longer than the gap between
#: two split passes of a step at a few thousand particles (the streaming passes and the host's
#: step between them, ~0.1-0.3 ms), so that a run's second core is not put to sleep and woken
#: twice per step, and short enough that a thread which has nothing more to do soon sleeps.
DEFAULT_SPIN_US = 500.0
#: How long a worker goes on spinning once a task has been posted to it [us]: the calling
#: thread posts, then runs ~5-10 us of Python before its own chunk's native launch releases the
#: GIL; a worker that came back sooner would block on the GIL and sleep, paying the wake-up it
#: spun to avoid (``kernels/spin_wait.py``; 10-15 us measured best on 2 KVM cores). The
#: calling thread's own wait for the workers' chunks needs none: a worker is back in its
#: native spin ~2 us after it marks its chunk done.
WORKER_GRACE_US = 15.0
JOIN_GRACE_US = 0.0
#: How often the spin looks again at whether the machine has a core to spare [s]
SPIN_POLICY_INTERVAL_S = 0.25


def runnable_threads() -> int | None:
    """Threads runnable on the machine right now (Linux ``/proc/loadavg``, this one included),
    else the one-minute load average rounded up; None where neither is known."""
    try:
        with open("/proc/loadavg") as f:
            return int(f.read().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):
        pass
    try:
        return math.ceil(os.getloadavg()[0])
    except (AttributeError, OSError):
        return None


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


class SpinPolicy:
    """Whether spinning pays now: only while no more threads are runnable than there are cores.
    A spinning thread holds a core; with the cores oversubscribed (two 2-thread runs on two
    cores) it takes them from the threads with work, which made each of two such runs clearly
    slower (``benchmarks/spin_wait.py`` measures the runs with the policy). Looked at again every
    ``SPIN_POLICY_INTERVAL_S``."""

    def __init__(self, reader=runnable_threads, cores: int | None = None):
        self._reader = reader
        self._cores = available_cores() if cores is None else cores
        self._next = 0.0
        self._allowed = True

    def allowed(self) -> bool:
        now = time.monotonic()
        if now >= self._next:
            self._next = now + SPIN_POLICY_INTERVAL_S
            running = self._reader()
            self._allowed = running is None or running <= self._cores
        return self._allowed


#: the process's policy (every board asks it)
spin_policy = SpinPolicy()


def default_spin_us() -> float:
    env = os.environ.get("WARPSPH_SPIN_US")
    if env:
        try:
            value = float(env)
        except ValueError:
            raise ParameterError(f"WARPSPH_SPIN_US must be a number of microseconds (0: never spin); got {env!r}")
        if not value >= 0.0:
            raise ParameterError(f"WARPSPH_SPIN_US must be >= 0 microseconds; got {env!r}")
        return value
    return DEFAULT_SPIN_US


class SpinBoard:
    """Counters that threads wait on by spinning in native code (``kernels/spin_wait.py``), up
    to ``spin_us`` before they fall back to sleeping; one cache line per slot. A slot is
    written by one thread and waited on by another (x86 and ARM stores become visible to the
    spinning reader without a fence; the wait only shortens a wake-up, the locks and queues
    beside it keep the order)."""

    #: iterations of the wait loop per microsecond on this CPU, measured once per process
    _per_us: float | None = None

    def __init__(self, slots: int, spin_us: float, grace_us: float):
        self.spin_us = float(spin_us)
        stride = spin_wait.SLOT_STRIDE
        self._board = wp.zeros(slots * stride, dtype=wp.int64, device="cpu")
        self._seen = wp.zeros(slots * stride, dtype=wp.int64, device="cpu")
        self._spun = wp.zeros(slots * stride, dtype=wp.int64, device="cpu")
        self.values = self._board.numpy()[::stride]
        self._seen_values = self._seen.numpy()[::stride]
        kernel = spin_wait.wait_kernel()
        self._iterations = self._calibrate(kernel) if self.spin_us > 0 else 0
        grace = int(grace_us * SpinBoard._per_us) if self._iterations else 0
        self._waits = [wp.launch(kernel, dim=1, device="cpu", record_cmd=True,
                                 inputs=[self._board, self._seen, slot * stride, self._iterations, grace, self._spun])
                       for slot in range(slots)]

    def _calibrate(self, kernel) -> int:
        if SpinBoard._per_us is None:
            probe = wp.zeros(spin_wait.SLOT_STRIDE, dtype=wp.int64, device="cpu")
            spun = wp.zeros(spin_wait.SLOT_STRIDE, dtype=wp.int64, device="cpu")
            wp.launch(kernel, dim=1, device="cpu", inputs=[probe, probe, 0, 1000, 0, spun])  # load the module
            n = 100_000
            while True:  # long enough (>= 2 ms) that the launch's own cost does not count
                t0 = time.perf_counter()
                wp.launch(kernel, dim=1, device="cpu", inputs=[probe, probe, 0, n, 0, spun])
                elapsed_us = (time.perf_counter() - t0) * 1e6
                if elapsed_us >= 2000.0 or n >= 1 << 40:
                    break
                n *= 4
            SpinBoard._per_us = n / elapsed_us
        return max(1, int(self.spin_us * SpinBoard._per_us))

    def set(self, slot: int, value: int) -> None:
        self.values[slot] = value

    def wait_while(self, slot: int, value: int) -> bool:
        """Spin while slot holds ``value`` (at most ``spin_us``, and not at all while the cores
        are oversubscribed: ``spin_policy``); True if it changed."""
        if self._iterations == 0 or not spin_policy.allowed():
            return self.values[slot] != value
        self._seen_values[slot] = value
        self._waits[slot].launch()
        return self.values[slot] != value
