"""The half-list passes (each pair evaluated once and applied to both particles) against the
6631c27 arrays of tests/test_regression.py and a float64 run: 1000 fp32 steps of the same two
runs (periodic start-up Poiseuille at 20 across, open Poiseuille at 10 across), one thread.

The half lists change only the order in which each particle's ~35 pair terms are summed (each
term is bitwise the full-list pass's: tests/test_threads.py), so the fp32 run leaves the
6631c27 arrays by roundoff, and the measure of that roundoff is the distance of each fp32 run
from the float64 run of the same case: the half-list run must be as close to it as the
6631c27 run. Measured (max error over the active slots / the field's max, 1000 steps):

| run | field | 6631c27 (full lists) vs fp64 | half lists vs fp64 | half vs 6631c27 |
|---|---|---|---|---|
| periodic | v | 2.27e-6 | 2.20e-6 | 2.2e-7 |
| periodic | drho | 0.1147 | 0.1150 | 2.3e-3 |
| open | v | 6.204e-5 | 6.204e-5 | 5.1e-7 |
| open | drho | 6.501e-3 | 6.502e-3 | 2.0e-5 |

(positions: 1.08e-4 dx and 1.87e-4 dx from fp64 for both). The periodic run's drho is mostly
fp32 roundoff of continuity sums that cancel (|drho| ~ 1e-6 rho0 in a start-up flow from rest),
hence its 11 % distance from fp64 in either order; the bound below allows 5 % more error than
the 6631c27 order's, well inside the spread of two roundoff sequences and far below what a
changed or missing term gives (a term of 1e-3 of the rate moves v by ~1e-3).
"""

import dataclasses
import math

import numpy as np
import pytest

import warpsph
from warpsph.cases import poiseuille_open
from warpsph.kinds import INACTIVE

from test_regression import DATA, STEPS, _run

pytestmark = pytest.mark.skipif(not DATA.exists(), reason="tests/data/regression_6631c27.npz is missing")

#: the half-list run may be this much farther from fp64 than the 6631c27 run (see above)
SLACK = 1.05


def _distance(got, ref, active, name):
    r = ref[name][active].astype(np.float64)
    scale = float(np.abs(r).max())
    assert scale > 0 and math.isfinite(scale), name
    return float(np.abs(got[name][active].astype(np.float64) - r).max()) / scale


def _open_as_at_6631c27(precision):
    """The open case as the arrays were saved: without the open boundaries' volume correction
    (kernels/open_volume.py, after 6631c27), as in tests/test_regression.py."""
    case = poiseuille_open(n_across=10, precision=precision, morris_regularisation=0.01)
    case.open_boundaries = dataclasses.replace(case.open_boundaries, volume_correction=False)
    return case


@pytest.mark.parametrize("prefix, make", [
    ("poiseuille", lambda precision: warpsph.poiseuille(n_across=20, precision=precision, morris_regularisation=0.01)),
    ("open", lambda precision: _open_as_at_6631c27(precision)),
])
def test_half_lists_as_close_to_float64_as_6631c27(prefix, make):
    saved = np.load(DATA)
    old = {name: saved[f"{prefix}_{name}"] for name in ("x", "v", "drho", "kind")}
    half = _run(make("fp32"), "half")
    exact = _run(make("fp64"), "full")
    assert half["steps"] == exact["steps"] == STEPS
    np.testing.assert_array_equal(half["kind"], old["kind"])  # the same particles entered and left
    np.testing.assert_array_equal(exact["kind"], old["kind"])
    assert half["time"] == pytest.approx(float(saved[f"{prefix}_time"]), rel=1e-12)
    active = old["kind"] != INACTIVE
    dx = make("fp32").params.numerics.dx
    for name in ("v", "drho"):
        before, after = _distance(old, exact, active, name), _distance(half, exact, active, name)
        assert after <= SLACK * before, (name, after, before)
        # and the two fp32 runs are closer to each other than to fp64 (measured 0.1, 0.02, 0.008,
        # 0.003 of the distance to fp64): a reordering, not another discretisation
        assert _distance(half, old, active, name) < 0.3 * before, name
    x_before = np.abs(old["x"][active].astype(np.float64) - exact["x"][active]).max() / dx
    x_after = np.abs(half["x"][active].astype(np.float64) - exact["x"][active]).max() / dx
    assert x_after <= SLACK * x_before
