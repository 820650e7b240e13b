"""Ctrl-C during a run: the first SIGINT lets the step under way finish, so that the run can
write a checkpoint of a whole step before it stops; a second one stops at once.

The command line reads SIGTERM as Ctrl-C (:func:`sigterm_as_ctrl_c`): batch schedulers and
``kill`` send it, and a job started in the background with ``&`` or nohup has SIGINT ignored,
so SIGTERM is the one way to stop it cleanly, with its checkpoint."""

from __future__ import annotations

import contextlib
import signal
import threading


def terminate_as_interrupt(signum, frame) -> None:
    """A SIGTERM handler: KeyboardInterrupt, as a first Ctrl-C would raise."""
    raise KeyboardInterrupt(f"signal {signum}")


@contextlib.contextmanager
def sigterm_as_ctrl_c():
    """Within the block (main thread only; elsewhere nothing changes), SIGTERM is Ctrl-C."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, terminate_as_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class DeferredInterrupt:
    """While active (a ``with`` block in the main thread, where Python's own SIGINT handler is
    installed), SIGINT sets :attr:`requested` instead of raising KeyboardInterrupt; a second
    SIGINT raises it. SIGTERM likewise where it is read as Ctrl-C (:func:`sigterm_as_ctrl_c`).
    Elsewhere (another thread, a handler of the caller's own) it changes nothing and
    KeyboardInterrupt arrives as usual."""

    def __init__(self):
        self.requested = False
        self._previous = {}

    def __enter__(self) -> "DeferredInterrupt":
        if threading.current_thread() is threading.main_thread():
            for signum, as_ctrl_c in ((signal.SIGINT, signal.default_int_handler),
                                      (signal.SIGTERM, terminate_as_interrupt)):
                if signal.getsignal(signum) is as_ctrl_c:
                    self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> bool:
        for signum, previous in self._previous.items():
            signal.signal(signum, previous)
        self._previous = {}
        return False


__all__ = ["DeferredInterrupt", "sigterm_as_ctrl_c", "terminate_as_interrupt"]
