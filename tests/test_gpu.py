"""The same kernels on a CUDA device, with the step captured as CUDA graphs.

Skipped where Warp sees no CUDA device (CI has none)."""

import numpy as np
import pytest
import warp as wp

import warpsph

wp.init()
HAS_CUDA = wp.get_cuda_device_count() > 0
pytestmark = [pytest.mark.gpu, pytest.mark.skipif(not HAS_CUDA, reason="no CUDA device")]


@pytest.mark.parametrize("precision", ["fp32", "fp64"])
def test_cuda_matches_cpu(precision):
    case = warpsph.poiseuille(n_across=10, precision=precision)
    runs = {}
    for device in ("cpu", "cuda"):
        sim = warpsph.Simulation(case, device=device, threads=1)
        for _ in range(60):
            sim.step()
        runs[device] = sim
    assert runs["cuda"].solver._graphs is not None, "the step was not captured as CUDA graphs"
    assert runs["cuda"].time == pytest.approx(runs["cpu"].time, rel=1e-12)
    v_cpu = runs["cpu"].state.v.numpy()
    v_gpu = runs["cuda"].state.v.numpy()
    scale = np.abs(v_cpu).max()
    # same arithmetic in a different order (atomics, fused multiply-adds): agreement to a few ulps
    # of the largest velocity, accumulated over 60 steps
    tol = 1e-4 if precision == "fp32" else 1e-10
    assert np.abs(v_gpu - v_cpu).max() <= tol * scale
