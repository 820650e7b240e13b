"""Flush-to-zero around the solver's step: on inside, the caller's state restored after."""

import numpy as np
import pytest

import warpsph
from warpsph import fpenv

pytestmark = pytest.mark.skipif(not fpenv.AVAILABLE, reason="flush-to-zero needs x86-64 Linux (glibc)")

TINY = np.float32(2.0e-38)  # a normal float32 whose tenth is denormal
CONTROL = 0xFFC0  # MXCSR mode bits (DAZ, exception masks, rounding, FTZ); bits 0-5 are sticky flags


def control():
    return fpenv.mxcsr() & CONTROL


def test_context_flushes_and_restores():
    before = control()
    assert TINY * np.float32(0.1) != 0  # IEEE gradual underflow outside
    with fpenv.flush_to_zero():
        assert control() & 0x8040 == 0x8040
        assert TINY * np.float32(0.1) == 0  # flushed inside
    assert control() == before
    assert TINY * np.float32(0.1) != 0


def test_step_leaves_the_callers_state_alone():
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=6), threads=1)
    before = control()
    sim.step()
    assert control() == before
    sim.close()
