"""The run's guard: non-finite values, a particle through a wall, density drift and a collapsed
time step, each named with its particle, place and time; one guard for Simulation and Run."""

from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("pxr")

from run_cases import make_run  # noqa: E402
from warpsph import config, guard  # noqa: E402
from warpsph.errors import InstabilityError  # noqa: E402
from warpsph.io.usd import read_point_cache  # noqa: E402


def sim_for_guard(tmp_path):
    run = make_run(tmp_path, 0.1)
    return run, run.sim



def poke(sim, name, i, value):
    a = getattr(sim.state, name)
    host = a.numpy().copy()
    host[i] = value
    import warp as wp

    wp.copy(a, wp.array(host, dtype=a.dtype, device=a.device))



def test_guard_non_finite(tmp_path):
    _, sim = sim_for_guard(tmp_path)
    guard.check_state(sim, config.GuardSettings())  # a clean start passes
    poke(sim, "v", 3, (np.nan, 0.0, 0.0))
    with pytest.raises(InstabilityError, match=r"non-finite v at particle 3 \(kind 0, position \(.*\) m\) at t = 0 s, "
                                               r"step 0 .*likely cause: the time step .*dt = .*c0 = .*dx = "):
        guard.check_state(sim, config.GuardSettings())



def test_guard_through_a_wall(tmp_path):
    _, sim = sim_for_guard(tmp_path)
    dx = sim.params.numerics.dx
    poke(sim, "x", 5, (0.3e-3, -3 * dx, 0.0))
    with pytest.raises(InstabilityError, match=r"fluid particle 5 left the domain through a wall: position "
                                               r"\(0\.0003, -0\.000375\) m is below y = -6\.25e-05 m .*likely cause"):
        guard.check_state(sim, config.GuardSettings())
    # a looser tolerance (in dx beyond the initial fluid rows at y = dx/2) lets it stay
    guard.check_state(sim, config.GuardSettings(wall_tolerance=3.6))



def test_guard_density(tmp_path):
    _, sim = sim_for_guard(tmp_path)
    poke(sim, "drho", 7, 80.0)
    with pytest.raises(InstabilityError, match=r"density of fluid particle 7 at \(.*\) m deviates 8\.0% from rho0 = 1000 "
                                               r"kg/m\^3 .*limit 5\.0%.*likely cause: the sound speed is too low"):
        guard.check_state(sim, config.GuardSettings())
    guard.check_state(sim, config.GuardSettings(density_tolerance=0.1))



def test_one_guard_for_simulation_and_run(tmp_path):
    """Simulation.check_finite (advance_to, the validations and studies) and a Run check the same
    criteria with the same settings: a particle through a wall stops both, and so does a
    collapsed force step (eq. 13 far below the static limits)."""
    _, sim = sim_for_guard(tmp_path)
    sim.check_finite()
    dx = sim.params.numerics.dx
    poke(sim, "x", 5, (0.3e-3, -3 * dx, 0.0))
    for check in (sim.check_finite, lambda: guard.check_state(sim, config.GuardSettings())):
        with pytest.raises(InstabilityError, match="fluid particle 5 left the domain through a wall"):
            check()
    poke(sim, "x", 5, sim.case.particles.position[5])
    static = min(sim.params.viscous_dt_limit, sim.params.acoustic_dt_limit)
    sim.solver.accel_max = sim.params.smoothing_length * (0.25 / (static * 1e-3)) ** 2   # dt = static / 1000
    with pytest.raises(InstabilityError, match=r"the time step collapsed at t = 0 s, step 0: .* below 0\.01 of"):
        guard.check_state(sim, config.GuardSettings())
    guard.check_state(sim, config.GuardSettings(dt_collapse_fraction=1e-4))
    assert config.GuardSettings is guard.GuardSettings



def test_guard_stops_the_run_and_keeps_outputs(tmp_path):
    run = make_run(tmp_path, 0.1, guard=config.GuardSettings(check_every=10))
    sim = run.sim
    real_step = sim.step

    def step(dt_max=None):
        dt = real_step(dt_max)
        if sim.steps == 30:
            poke(sim, "drho", 2, np.inf)
        return dt

    sim.step = step
    with pytest.raises(InstabilityError, match="non-finite drho at particle 2 .* step 30"):
        run.run()  # checked every 10 steps: caught right after step 30, before it spreads
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "unstable" and "particle 2" in summary["message"]
    assert len(read_point_cache(tmp_path / "particles.usdc")["time"]) == summary["frames"] >= 1
