"""Flush-to-zero for the CPU threads that run kernels.

In SI units some products in the SPH sums (e.g. m_j p_j / rho_j^2 next to a fluid at rest,
or velocity noise decaying towards zero) fall below float32's normal range (1.2e-38), and
x86 CPUs run denormal arithmetic tens of times slower: the fp32 rate pass at 80 across ran
2.2x slower than with denormals flushed (benchmarks/results.md). GPUs flush or handle them at
full speed. Setting the MXCSR flush-to-zero and denormals-are-zero bits makes such values 0,
which is far below anything these flows resolve (velocities ~1e-5 m/s, densities ~1e3 kg/m^3).

The bits are per thread. The solver sets them around each step on the calling thread and
restores them afterwards, so the user's own numpy code keeps IEEE denormals; worker threads
that only run kernels keep them set. Only on x86-64 Linux (glibc's fenv layout); elsewhere
this is a no-op. ``WARPSPH_DENORMALS=keep`` turns it off.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import platform
import sys

_FTZ_DAZ = 0x8040  # MXCSR bit 15: flush to zero; bit 6: denormals are zero


class _FEnv(ctypes.Structure):
    # glibc x86-64 fenv_t: the x87 environment (28 bytes), then the 32-bit MXCSR
    _fields_ = [("x87", ctypes.c_uint16 * 14), ("mxcsr", ctypes.c_uint32)]


def _load_libm():
    if sys.platform != "linux" or platform.machine() not in ("x86_64", "AMD64"):
        return None
    if os.environ.get("WARPSPH_DENORMALS", "").lower() == "keep":
        return None
    try:
        libm = ctypes.CDLL(ctypes.util.find_library("m") or "libm.so.6")
        env = _FEnv()
        if libm.fegetenv(ctypes.byref(env)) != 0:
            return None
        return libm
    except OSError:
        return None


_LIBM = _load_libm()

#: whether flush-to-zero is available (and not turned off) on this platform
AVAILABLE = _LIBM is not None


def set_flush_to_zero() -> None:
    """Set FTZ/DAZ on the calling thread for good (for worker threads that only run kernels)."""
    if _LIBM is None:
        return
    env = _FEnv()
    _LIBM.fegetenv(ctypes.byref(env))
    env.mxcsr |= _FTZ_DAZ
    _LIBM.fesetenv(ctypes.byref(env))


class flush_to_zero:
    """Context manager: FTZ/DAZ on the calling thread inside, the previous state restored after."""

    __slots__ = ("_saved",)

    def __enter__(self):
        if _LIBM is None:
            return self
        self._saved = _FEnv()
        _LIBM.fegetenv(ctypes.byref(self._saved))
        env = _FEnv()
        ctypes.memmove(ctypes.byref(env), ctypes.byref(self._saved), ctypes.sizeof(_FEnv))
        env.mxcsr |= _FTZ_DAZ
        _LIBM.fesetenv(ctypes.byref(env))
        return self

    def __exit__(self, *exc):
        if _LIBM is not None:
            _LIBM.fesetenv(ctypes.byref(self._saved))
        return False


def mxcsr() -> int | None:
    """The calling thread's MXCSR (for tests), or None where unavailable."""
    if _LIBM is None:
        return None
    env = _FEnv()
    _LIBM.fegetenv(ctypes.byref(env))
    return int(env.mxcsr)
