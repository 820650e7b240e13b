"""Shared set-up for the Warp kernel tests: quiet Warp, CPU device, the numpy reference."""

import os
import sys

import pytest
import warp as wp

wp.config.quiet = True

HERE = os.path.dirname(os.path.abspath(__file__))
if HERE not in sys.path:
    sys.path.insert(0, HERE)


@pytest.fixture(scope="session", autouse=True)
def warp_init():
    wp.init()
    yield


@pytest.fixture(scope="session")
def device():
    """All kernel tests run on the CPU (the reference machine has no GPU)."""
    return "cpu"
