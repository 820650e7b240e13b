"""The order of the particle slots in memory: a re-sort along a Morton curve of grid cells.

A neighbour pass gathers each particle's neighbours from the slot arrays; it runs fastest when
particles near in space are near in memory. The builders lay the particles out in lattice rows,
which stays good while the lattice holds, but slot order degrades as the flow shears the rows
past each other and as open boundaries hand the slots of particles that left to the ones they
create. The periodic Poiseuille step measured 0.77x (160 across) and 0.45x (320 across) with a
random slot order (benchmarks/memory_order.py). ``NumericsParams.reorder_every`` re-sorts the
slots every that many grid builds (0: never), as SPlisHSPlasH and Warp's ``example_sph.py`` do.

:func:`morton_order` is the order; :func:`permute_slots` moves every per-slot array of a solver
into it. The particle ids (``State.id``) move with their particles, so the outputs, which write
ids, follow a particle across a re-sort.
"""

from __future__ import annotations

import numpy as np

from .kinds import INACTIVE

#: bits per axis of the cell index in the Morton key (3 x 21 = 63 bits)
_BITS = 21


def morton_order(x: np.ndarray, kind: np.ndarray, cell: float) -> np.ndarray:
    """The slots sorted along a Z-order curve of cubic cells of side ``cell`` [m], the
    inactive slots last (their positions are stale); a stable sort, so equal keys keep their
    order and the result depends on the positions alone. ``x``: (n, 3) positions."""
    x = np.asarray(x, dtype=np.float64)
    active = np.asarray(kind) != INACTIVE
    key = np.full(len(x), np.iinfo(np.uint64).max, dtype=np.uint64)
    if active.any():
        xa = x[active]
        cells = np.floor((xa - xa.min(axis=0)) / cell).astype(np.int64)
        cells = np.clip(cells, 0, (1 << _BITS) - 1).astype(np.uint64)
        k = np.zeros(len(xa), dtype=np.uint64)
        axes = x.shape[1]
        for bit in range(_BITS):
            for axis in range(axes):
                k |= ((cells[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(bit * axes + axis)
        key[active] = k
    return np.argsort(key, kind="stable")


def _permute(array, order: np.ndarray) -> None:
    values = array.numpy()
    array.assign(np.ascontiguousarray(values[order]))


def permute_slots(solver, order: np.ndarray) -> None:
    """Move particle ``order[s]`` to slot s in every per-slot array that a step carries: the
    state, the model, the rates (a one-evaluation plan carries them to the next step), the
    arrays that schemes and boundaries registered (``SolverContext.slot_arrays``), and each
    boundary's slot indices (``Boundary.permute_slots``). The neighbour grid and lists are
    stale after it: the caller rebuilds them."""
    order = np.asarray(order, dtype=np.int64)
    n = solver.model.capacity
    if order.shape != (n,) or not np.array_equal(np.sort(order), np.arange(n)):
        raise ValueError(f"a slot order must be a permutation of 0 .. {n - 1}")
    new_slot = np.empty(n, dtype=np.int64)
    new_slot[order] = np.arange(n)
    ctx = solver.context
    arrays = [getattr(solver.state, name) for name in solver.state.ARRAY_FIELDS]
    arrays += [solver.model.mass, solver.model.wall_velocity, solver.model.wall_offset]
    rates = ctx.rates
    arrays += [rates.drho_rate, rates.accel, rates.concentration_gradient, rates.interactions]
    arrays += list(ctx.slot_arrays)
    for array in arrays:
        _permute(array, order)
    for boundary in solver.boundaries:
        boundary.permute_slots(new_slot)
