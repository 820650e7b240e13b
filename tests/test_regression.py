"""1000 fp32 steps of the two runs of tests/data/make_regression_arrays.py, against the arrays
that script saved at revision 6631c27 (before the kernels, schemes and boundaries were
restructured): the periodic start-up Poiseuille channel (20 across, default scheme) and the
open (entry/exit layer) Poiseuille channel (10 across), one thread each, on full Verlet lists
(the half-list passes sum in another order: tests/test_regression_half_lists.py), with
Morris's eta^2 = 0.01 h^2, the 2D default of 6631c27 (0.001 h^2 since).

Norms, over the active slots (kind != INACTIVE) of the saved run:

* positions: max |x - x_ref| / dx (x along the periodic box by its minimum image), so
  1e-6 is a millionth of the particle spacing -- in fp32 less than one ulp of a coordinate
  near 1 mm (1.2e-10 m = 2.3e-6 dx at 20 across): the positions have to agree bit for bit;
* velocities: max |v - v_ref| / max |v_ref|;
* density deviations: max |drho - drho_ref| / max |drho_ref|;
* kinds: exactly equal (the same particles entered and left through the ports), and the
  step count and the simulated time too.

The restructured passes evaluate every pair term in the order of the 6631c27 kernels (the
neighbour-loop template calls the same pair functions in the same sequence over the same
Verlet lists), so the arrays come out bitwise equal; the tolerance is what a change of
summation order in one of the sums (~35 terms) would leave after 1000 steps, not a margin
that hides a changed term.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import warpsph
from warpsph.cases import poiseuille_open
from warpsph.kinds import INACTIVE

DATA = Path(__file__).with_name("data") / "regression_6631c27.npz"
STEPS = 1000
TOL = 1e-6

pytestmark = pytest.mark.skipif(not DATA.exists(), reason="tests/data/regression_6631c27.npz is missing")


def _run(case, pair_lists="full"):
    sim = warpsph.Simulation(case, device="cpu", threads=1, pair_lists=pair_lists)
    try:
        for _ in range(STEPS):
            sim.step()
        s = sim.state
        return {"x": s.x.numpy().copy(), "v": s.v.numpy().copy(), "drho": s.drho.numpy().copy(),
                "kind": s.kind.numpy().copy(), "time": s.time, "steps": s.step}
    finally:
        sim.close()


def _compare(prefix, case):
    ref = np.load(DATA)
    got = _run(case)
    assert got["steps"] == int(ref[f"{prefix}_steps"]) == STEPS
    np.testing.assert_array_equal(got["kind"], ref[f"{prefix}_kind"])
    assert got["time"] == pytest.approx(float(ref[f"{prefix}_time"]), rel=1e-12)
    active = ref[f"{prefix}_kind"] != INACTIVE
    dx = case.params.numerics.dx
    d = got["x"][active].astype(np.float64) - ref[f"{prefix}_x"][active].astype(np.float64)
    if case.params.periodic_x is not None:
        length = case.params.periodic_x[1]
        d[:, 0] -= length * np.round(d[:, 0] / length)
    errors = {"x": float(np.abs(d).max()) / dx}
    for name in ("v", "drho"):
        r = ref[f"{prefix}_{name}"][active].astype(np.float64)
        scale = float(np.abs(r).max())
        assert scale > 0 and math.isfinite(scale), name  # the run moved: the comparison is not vacuous
        errors[name] = float(np.abs(got[name][active].astype(np.float64) - r).max()) / scale
    assert all(e < TOL for e in errors.values()), errors
    return errors


def test_periodic_poiseuille_1000_steps():
    _compare("poiseuille", warpsph.poiseuille(n_across=20, morris_regularisation=0.01))


def test_open_poiseuille_1000_steps():
    """With the open boundaries' volume correction off (kernels/open_volume.py, after
    6631c27): it rescales the fluid's densities after every step, by at most 3e-8 here."""
    case = poiseuille_open(n_across=10, morris_regularisation=0.01)
    case.open_boundaries = dataclasses.replace(case.open_boundaries, volume_correction=False)
    _compare("open", case)
