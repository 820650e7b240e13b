"""Re-sorting the particle slots (``warpsph.slot_order``, ``numerics.reorder_every``): the order
is a Morton curve of grid cells with the inactive slots last; a run that re-sorts follows the
same particles (by id) as one that does not, to roundoff (only the order of summation
changes); it restarts bit for bit; and it restores locality in a shuffled case."""

import dataclasses

import numpy as np
import pytest
from restarts import resumed_run

import warpsph
from warpsph.boundaries.open import InletProfile
from warpsph.cases.open_channel import open_channel
from warpsph.errors import ParameterError
from warpsph.kinds import FLUID, INACTIVE
from warpsph.slot_order import morton_order, permute_slots

STATE = ("x", "v", "drho")


def _by_id(sim):
    ids = sim.state.id.numpy()
    keep = ids >= 0
    order = np.argsort(ids[keep])
    return ids[keep][order], {name: getattr(sim.state, name).numpy()[keep][order] for name in STATE}


def _compare(plain, sorted_, v_tol=1e-6):
    ids_a, a = _by_id(plain)
    ids_b, b = _by_id(sorted_)
    np.testing.assert_array_equal(ids_a, ids_b)  # the same particles exist
    scale = np.abs(a["v"]).max()
    assert scale > 0
    assert np.abs(a["v"] - b["v"]).max() < v_tol * scale
    assert np.abs(a["x"] - b["x"]).max() < 1e-6 * np.abs(a["x"]).max()


def test_morton_order_keeps_cells_together_and_puts_inactive_slots_last():
    rng = np.random.default_rng(3)
    x = np.zeros((400, 3))
    x[:, :2] = rng.uniform(0.0, 1.0, (400, 2))
    kind = np.full(400, FLUID)
    kind[rng.choice(400, 40, replace=False)] = INACTIVE
    order = morton_order(x, kind, 0.25)
    assert np.array_equal(np.sort(order), np.arange(400))
    assert (kind[order[-40:]] == INACTIVE).all() and (kind[order[:-40]] != INACTIVE).all()
    # each of the 16 cells is one contiguous run of the order, and the first four cells of the
    # Z curve are the lower-left quarter of the square
    lo = x[kind != INACTIVE].min(axis=0)  # the cells start at the active particles' corner
    c = np.floor((x[order[:-40]] - lo) / 0.25).astype(int)
    cell = c[:, 0] + 5 * c[:, 1]
    runs = 1 + np.count_nonzero(np.diff(cell))
    assert runs == len(np.unique(cell)) >= 16
    quarter = (x[:, 0] - lo[0] < 0.5) & (x[:, 1] - lo[1] < 0.5) & (kind != INACTIVE)
    first = order[: int(np.count_nonzero(quarter))]
    assert quarter[first].all()
    assert np.array_equal(morton_order(x, kind, 0.25), order)  # a function of the positions


@pytest.mark.parametrize("scheme, v_tol", [("default", 1e-6), ("tvf", 3e-3)])
def test_a_run_that_resorts_follows_the_same_particles(scheme, v_tol):
    """Every grid build re-sorts (reorder_every = 1) against never: the particles, followed by
    id, move alike to roundoff. tvf carries per-slot arrays of its own (the transport
    velocity's, moved by test_permute_slots_moves_every_carried_array); it also amplifies a
    change of summation order more: a fixed shuffle of the initial slots moves its velocities
    by 8.5e-4 of their scale in these 60 steps, the default scheme's by 3e-7."""
    kw = {"n_across": 12, "body_force": 2.0, "neighbour_skin": 1.0e-9, "scheme": scheme}
    plain = warpsph.Simulation(warpsph.poiseuille(**kw), threads=2)
    resorted = warpsph.Simulation(warpsph.poiseuille(**kw, reorder_every=1), threads=2)
    for _ in range(60):
        plain.step()
        resorted.step()
    assert resorted.solver.grid.builds >= 5
    assert not np.array_equal(plain.state.id.numpy(), resorted.state.id.numpy())  # it did re-sort
    _compare(plain, resorted, v_tol)
    plain.close()
    resorted.close()


def test_open_boundaries_keep_creating_into_the_right_slots_after_a_resort():
    """The free-slot stack holds slot indices: after a re-sort it points at the same (moved)
    free slots, so inflow goes on and the same particles exist as without re-sorting."""
    def case(**numerics):
        return open_channel("test", 10, 1.0e-3, 1.0e-3, inlet_profile=InletProfile.poiseuille(mean_velocity=1.0e-3),
                            inlet_pressure=None, outlet_pressure=0.0, force_scale=1e-2,
                            neighbour_skin=1.0e-6, **numerics)

    plain = warpsph.Simulation(case(), threads=1)
    resorted = warpsph.Simulation(case(reorder_every=1), threads=1)
    while plain.boundaries.created < 12:
        plain.step()
        resorted.step()
    assert resorted.boundaries.created == plain.boundaries.created
    assert resorted.boundaries.free_slots == plain.boundaries.free_slots
    kinds = resorted.state.kind.numpy()
    free = resorted.boundaries.free_list.numpy()[: resorted.boundaries.free_slots]
    assert (kinds[free] == INACTIVE).all()  # the stack names inactive slots only
    _compare(plain, resorted, v_tol=1e-5)
    plain.close()
    resorted.close()


def test_restart_with_resorting_is_bit_for_bit():
    case = warpsph.poiseuille(n_across=12, body_force=2.0, neighbour_skin=1.0e-9, reorder_every=2)
    ref = warpsph.Simulation(case, threads=2)
    for _ in range(50):
        ref.step()
    resumed = resumed_run(case, 2, 25, 25)
    for name in ("x", "v", "drho", "pressure", "id"):
        assert np.array_equal(getattr(resumed.state, name).numpy(), getattr(ref.state, name).numpy()), name
    ref.close()
    resumed.close()


def test_a_resort_restores_locality_in_a_shuffled_case():
    """Slot distance |i - j| over the neighbour lists: large for a shuffled case, small after a
    re-sort (about a row of cells' worth of slots)."""
    case = warpsph.poiseuille(n_across=20)
    p = case.particles
    perm = np.random.default_rng(0).permutation(len(p.position))
    shuffled = dataclasses.replace(case, particles=dataclasses.replace(
        p, position=p.position[perm], kind=p.kind[perm], volume=p.volume[perm], velocity=p.velocity[perm],
        wall_velocity=p.wall_velocity[perm]))
    sim = warpsph.Simulation(shuffled, threads=1, pair_lists="full")

    def mean_slot_distance():
        sim.solver.ensure_grid()
        n = sim.solver.context.neighbours
        counts, entries = n.counts.numpy(), n.entries.numpy()
        bits = sim.solver.config.image_bits
        i = np.repeat(np.arange(len(counts)), counts)
        j = np.concatenate([entries[r, :c] for r, c in enumerate(counts)]) >> bits
        return float(np.abs(i - j).mean())

    before = mean_slot_distance()
    sim.solver.reorder_slots()
    after = mean_slot_distance()
    assert before > len(p.position) / 4 and after < 0.3 * before, (before, after)  # random pairs: n / 3
    sim.close()


def test_permute_slots_moves_every_carried_array():
    """Each per-slot array a step carries -- the state, the model, the rates, a scheme's own
    (tvf's transport velocity) -- ends up in the new order: slot s holds what slot order[s]
    held."""
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=8, scheme="tvf"), threads=1)
    solver = sim.solver
    n = sim.model.capacity
    assert solver.plan is not None  # the scheme allocates its arrays with its plan
    transport = solver.scheme.transport
    tagged = [sim.state.x, sim.state.v, sim.state.drho, sim.state.x_saved, sim.model.mass, sim.model.wall_velocity,
              solver.context.rates.accel, solver.context.rates.drho_rate, transport.accel, transport.offset]
    for array in tagged:
        values = array.numpy()
        tag = np.arange(n, dtype=values.dtype)
        values[...] = tag if values.ndim == 1 else tag[:, None]
    ids = sim.state.id.numpy().copy()
    order = np.random.default_rng(5).permutation(n)
    permute_slots(solver, order)
    for array in tagged:
        values = array.numpy()
        np.testing.assert_array_equal(values if values.ndim == 1 else values[:, 0], order)
    np.testing.assert_array_equal(sim.state.id.numpy(), ids[order])
    sim.close()


def test_permute_slots_refuses_a_non_permutation():
    sim = warpsph.Simulation(warpsph.poiseuille(n_across=6), threads=1)
    n = sim.model.capacity
    with pytest.raises(ValueError, match="permutation"):
        permute_slots(sim.solver, np.zeros(n, dtype=int))
    sim.close()


@pytest.mark.parametrize("value", [-1, True, 1.5])
def test_reorder_every_must_be_a_count(value):
    with pytest.raises(ParameterError, match=r"numerics.reorder_every must be an integer >= 0"):
        warpsph.poiseuille(n_across=6, reorder_every=value)
