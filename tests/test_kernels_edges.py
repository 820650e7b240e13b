"""The kernels at the edges of the rate passes, through the Solver's public API against the
numpy references of tests/reference.py: the dummy-velocity models, chunked launches over
threads, free (INACTIVE) slots, positions just outside the periodic box, and the probes.
Set-up: tests/kernel_setup.py."""

import numpy as np
import pytest
import warp as wp

import reference as R
from kernel_setup import GAP, RHO0, TOL64, V_SCALE, Setup, rel_err
from kernel_setup import morris_extrapolated, strain_prescribed  # noqa: F401 (fixtures)
from warpsph.kinds import FLUID, INACTIVE, WALL


def test_extrapolated_wall_velocity(morris_extrapolated):
    s = morris_extrapolated
    s.set_v(s.v0)
    got, ref = s.run(), s.reference(s.v0)
    wall = s.kind == WALL
    # a weighted mean of ~20 values: roundoff only
    assert rel_err(got["v"][wall], ref["v"][wall]) < 1e-12
    np.testing.assert_array_equal(got["v"][~wall], s.v0[~wall])  # fluid velocities untouched
    # the extrapolated dummies differ from the prescribed (zero) ones
    assert np.max(np.abs(got["v"][wall])) > 0.1 * V_SCALE


def test_extrapolated_wall_velocity_without_fluid_neighbours():
    """A dummy with no fluid in its support keeps v_wall (the upper dummies moved 4 dx up,
    so every one is beyond 3.3 h of the fluid)."""
    s = Setup("morris", "extrapolated", plate_velocity=V_SCALE, seed=4, jitter=0.0)
    # move the fluid away from the upper wall: shift the upper dummies up by 4 dx
    x = s.state.x.numpy()
    upper = (s.kind == WALL) & (s.ch.x[:, 1] > GAP)
    x[upper, 1] += 4 * s.dx
    wp.copy(s.state.x, wp.array(x, dtype=s.state.x.dtype, device="cpu"))
    s.solver.rebuild()
    s.set_v(s.v0)
    got, ref = s.run(), s.reference(s.v0)
    far = upper & (x[:, 1] - (GAP - 0.5 * s.dx) >= 3.3 * s.h)
    assert far.sum() == upper.sum()
    np.testing.assert_array_equal(got["v"][far], s.v_wall[far])
    assert rel_err(got["v"][s.kind == WALL], ref["v"][s.kind == WALL]) < 1e-12


def test_prescribed_wall_velocity(strain_prescribed):
    s = strain_prescribed
    s.set_v(s.v0)
    got = s.run()
    assert s.solver.plan.refresh == ()  # no pass sets the dummies' velocities
    wall = s.kind == WALL
    np.testing.assert_array_equal(got["v"][wall], s.v_wall[wall])
    assert np.max(s.v_wall[wall, 0]) == V_SCALE  # the moving plate is in the test


def test_chunked_launches_match_single_thread(monkeypatch):
    """threads=2 splits every launch into two offset chunks; per-particle results must be
    bitwise those of one chunk (no reduction order is involved)."""
    import warpsph.launcher

    # chunk even this small case (the launcher keeps small launches on one thread by default)
    monkeypatch.setattr(warpsph.launcher, "MIN_PARTICLES_PER_CHUNK", 1)
    monkeypatch.setattr(warpsph.launcher, "MIN_PARTICLES_PER_NEIGHBOUR_CHUNK", 1)
    a = Setup("strain", "extrapolated", threads=1, seed=7)
    b = Setup("strain", "extrapolated", threads=2, seed=7)
    assert b.solver.launcher.n_chunks == 2
    assert all(len(launch.commands) == 2 for launch in b.solver.plan.before_dt)
    ra, rb = a.run(), b.run()
    for k in ("v", "drho_rate", "accel", "strain", "interactions"):
        np.testing.assert_array_equal(ra[k], rb[k], err_msg=k)
    assert rb["accel_max"] == pytest.approx(np.linalg.norm(rb["accel"], axis=1).max(), rel=1e-15)


def test_inactive_slots_are_never_neighbours():
    """Extra capacity: the free slots sit at the origin (inside the fluid's reach) with
    kind INACTIVE; the rates must equal those of the exact-capacity run."""
    a = Setup("morris", "extrapolated", seed=9)
    b = Setup("morris", "extrapolated", seed=9, capacity=a.n + 17)
    assert b.state.count(INACTIVE) == 17
    ra, rb = a.run(), b.run()
    for k in ("v", "drho_rate", "accel", "interactions"):
        np.testing.assert_array_equal(ra[k], rb[k], err_msg=k)
    np.testing.assert_array_equal(b.solver.rates.drho_rate.numpy()[a.n:], 0.0)


def test_positions_just_outside_the_box():
    """Between grid rebuilds the solver does not wrap positions (wrap_and_snapshot runs at a
    rebuild only), so fluid can sit up to skin/2 beyond either end; the image logic must
    still find every pair by its minimum image. The grid is built here without wrapping."""
    s = Setup("strain", "extrapolated", seed=13, jitter=0.0)
    x = s.state.x.numpy()
    L = s.ch.periodic_x[1]
    fluid = s.kind == FLUID
    first = fluid & (s.ch.x[:, 0] < s.dx)
    last = fluid & (s.ch.x[:, 0] > L - s.dx)
    x[first, 0] = -0.04 * s.dx  # skin/2 = 0.05 dx
    x[last, 0] = L + 0.04 * s.dx
    wp.copy(s.state.x, wp.array(x, dtype=s.state.x.dtype, device="cpu"))
    s.solver.rebuild(wrap=False)  # the grid and the lists at these unwrapped positions
    s.set_v(s.v0)
    got, ref = s.run(), s.reference(s.v0)
    assert np.any(ref["x"][:, 0] < 0) and np.any(ref["x"][:, 0] >= L)
    np.testing.assert_array_equal(got["interactions"], ref["interactions"])
    for k in ("v", "drho_rate", "strain", "accel"):
        assert rel_err(got[k], ref[k]) < TOL64, k


def test_probe_kernel():
    """Simulation.sample_velocity's kernel (kernels/probes.py) against numpy: a Shepard
    average over every active particle, dummies included with their wall-model velocities
    (what the kernel's docstring specifies; docs/physics.md's "Probes" says fluid only)."""
    from warpsph.kernels import probes

    s = Setup("morris", "extrapolated", seed=17)
    s.set_v(s.v0)
    got = s.run()  # sets the dummy velocities
    ys = np.linspace(0.3, 7.7, 9) * s.dx
    pts = np.column_stack([np.full(9, 0.2 * s.dx), ys, np.zeros(9)])  # near x = 0: images needed
    pw = wp.array(pts, dtype=wp.vec3d, device="cpu")
    vel = wp.zeros(9, dtype=wp.vec3d, device="cpu")
    wsum = wp.zeros(9, dtype=wp.float64, device="cpu")
    st = s.state
    probes.sample_velocity(s.solver.context, pw, vel, wsum)
    x = st.x.numpy()[: s.n]
    d = R.min_image(pts[:, None, :] - x[None, :, :], s.ch.periodic_x)
    w = R.kernel_w(np.linalg.norm(d, axis=-1), s.h) * (s.m / (RHO0 + st.drho.numpy()[: s.n]))[None, :]
    ref_u = (w @ got["v"]) / w.sum(axis=1)[:, None]
    np.testing.assert_allclose(wsum.numpy(), w.sum(axis=1), rtol=1e-12)
    assert rel_err(vel.numpy(), ref_u) < 1e-12  # one weighted mean: roundoff
