"""The boundary protocol (warpsph/boundaries/protocol.py) as the open boundaries implement it:
their stage launches inside both evaluations of the step (so CUDA graphs hold them), and their
state in the solver's checkpoints."""

import numpy as np
import pytest

import warpsph
from warpsph.cases import poiseuille_open
from warpsph.errors import ParameterError
from warpsph.simulation import Simulation


@pytest.mark.parametrize("pair_lists, rates, corrector", [
    ("full", ["rates_morris"], "corrector"),
    ("half", ["rates_morris_pairs", "finish_rates"], "finish_and_correct"),
])
def test_stage_launches_are_in_every_evaluation(pair_lists, rates, corrector):
    """The boundary protocol: the runtime's stage launches run in both evaluations of the step,
    after the dummies' velocities and before the rate pass (so CUDA graphs hold them; on half
    lists the dummies keep their own pass before them); a second boundary of the same name is
    refused."""
    sim = Simulation(poiseuille_open(n_across=8, body_force=2e-2), threads=1, pair_lists=pair_lists)
    stage = [launch.name for launch in sim.boundaries.stage_launches()]
    assert stage == ["set_layer_state", "set_port_wall_density"]
    plan = sim.solver.plan
    assert [l.name for l in plan.before_dt] == ["extrapolate_wall_velocity", *stage, *rates]
    assert [l.name for l in plan.after_dt] == ["predictor", "extrapolate_wall_velocity", *stage, rates[0], corrector]
    with pytest.raises(ParameterError, match="already attached"):
        sim.solver.add_boundary(sim.boundaries)
    sim.close()


def test_checkpoint_through_the_boundary_protocol():
    """Simulation.checkpoint_state holds the solver's and the runtime's state (free-slot stack,
    counters, crossed mass): a fresh Simulation restored from it continues bit for bit, with
    the same creations; a case without the open boundaries refuses it."""
    case = poiseuille_open(n_across=8, body_force=2e-2)
    a = Simulation(case, threads=1)
    b = Simulation(case, threads=1)
    try:
        for _ in range(150):
            a.step()
        arrays, meta = a.checkpoint_state()
        assert set(meta["boundaries"]) == {"open"} and "boundary.open.free_list" in arrays
        b.restore_state(arrays, meta)
        assert b.boundaries.created == a.boundaries.created > 0
        for _ in range(100):
            a.step()
            b.step()
        for name in ("x", "v", "drho", "kind"):
            np.testing.assert_array_equal(b.state.numpy(name), a.state.numpy(name), err_msg=name)
        assert b.time == a.time and b.boundaries.created == a.boundaries.created
        assert b.boundaries.mass_crossed_by_port() == a.boundaries.mass_crossed_by_port()
        periodic = Simulation(warpsph.poiseuille(n_across=8), threads=1)
        meta = dict(meta, capacity=periodic.model.capacity)
        with pytest.raises(ParameterError, match=r"checkpoint has boundary state for \['open'\], this case has \[\]"):
            periodic.restore_state(arrays, meta)
        periodic.close()
    finally:
        a.close()
        b.close()
