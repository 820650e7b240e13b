"""A CPU wait on a counter that runs in native code, so that it holds no GIL.

Waking a thread that sleeps on a lock or a queue costs tens of microseconds on a virtual machine's idle
core (the scheduler halts the vCPU, and the wake-up is an interrupt), which is a third of a
neighbour pass at a few hundred particles. A thread that spins for a short while after its
work instead sees the next hand-off within a fraction of a microsecond. The spin must not hold
the GIL (the calling thread needs it to launch its own chunk), so it is a one-thread Warp
launch: Warp calls a CPU kernel through ctypes, which releases the GIL.

``wait_kernel``: ``board[slot]`` is read (volatile, so that every iteration loads it) until it
differs from ``seen[slot]`` or after ``iterations`` reads; once it differs, the wait goes on for
``grace`` more reads before it returns. The thread that moved the counter still holds the GIL
for the few microseconds until its own next native call, and a waiter that came back at once
would block on the GIL and sleep, paying the very wake-up it spun to avoid. The loop has no
pause instruction: under KVM a long run of pauses can make the host deschedule the vCPU
(pause-loop exiting). The host side (``warpsph/launcher.py``) writes both arrays through numpy
views of the same memory.
"""

import functools

import warp as wp

#: int64 slots per cache line: each waiter's counter on a line of its own
SLOT_STRIDE = 8

_SNIPPET = """
    volatile long long* value = (volatile long long*)(board.data);
    const long long* previous = (const long long*)(seen.data);
    const long long old = previous[slot];
    long long n = 0;
    while (value[slot] == old && n < iterations) {
        n++;
    }
    if (value[slot] != old) {
        for (long long g = 0; g < grace; g++) {
            (void)value[slot];
        }
    }
    return n;
"""


@wp.func_native(_SNIPPET)
def _spin(board: wp.array(dtype=wp.int64), seen: wp.array(dtype=wp.int64), slot: int, iterations: wp.int64,
          grace: wp.int64) -> wp.int64:
    ...


@functools.cache
def wait_kernel():
    @wp.kernel(module="unique")
    def spin_until_changed(board: wp.array(dtype=wp.int64), seen: wp.array(dtype=wp.int64), slot: int,
                           iterations: wp.int64, grace: wp.int64, spun: wp.array(dtype=wp.int64)):
        """Spins until board[slot] != seen[slot] or for ``iterations`` reads (then ``grace`` more if
        it changed); spun[slot]: the reads before the change."""
        spun[slot] = _spin(board, seen, slot, iterations, grace)

    return spin_until_changed
