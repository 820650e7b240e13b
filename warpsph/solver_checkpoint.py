"""A solver's checkpoint: everything a step reads, as numpy arrays and JSON values, and its
restoration on a fresh solver of the same set-up, so that the run continues bit for bit
(``Solver.checkpoint_state`` / ``Solver.restore_state``)."""

from __future__ import annotations

import numpy as np
import warp as wp

from .errors import ParameterError


def checkpoint_state(solver) -> tuple[dict, dict]:
    """(arrays, meta): everything a step reads, so that :meth:`restore_state` on a fresh
    Solver of the same set-up continues bit for bit. Arrays: ``state.*``, ``model.*``,
    the build snapshot and reductions ``solver.*``, each boundary's ``boundary.<name>.*``;
    meta: plain JSON types."""
    arrays = {f"state.{k}": v for k, v in solver.state.to_arrays().items()}
    arrays["model.mass"] = solver.model.mass.numpy().copy()
    arrays["model.wall_velocity"] = solver.model.wall_velocity.numpy().copy()
    arrays["model.wall_offset"] = solver.model.wall_offset.numpy().copy()
    arrays["solver.x_at_build"] = solver.x_at_build.numpy().copy()
    arrays["solver.reductions"] = solver.reductions.numpy().copy()
    boundaries = {}
    for b in solver.boundaries:
        b_arrays, boundaries[b.name] = b.checkpoint_state()
        arrays.update({f"boundary.{b.name}.{k}": v for k, v in b_arrays.items()})
    meta = {"time": solver.state.time, "step": solver.state.step, "rebuild_needed": bool(solver._rebuild_needed),
            "steps_since_build": int(solver.steps_since_build), "last_dt": float(solver.last_dt),
            "accel_max": float(solver.accel_max), "speed_max": float(solver.speed_max),
            "grid_builds": int(solver.grid.builds), "precision": solver.params.numerics.precision,
            "capacity": solver.model.capacity, "boundaries": boundaries}
    return arrays, meta

def restore_state(solver, arrays: dict, meta: dict) -> None:
    """Put :meth:`checkpoint_state` output back (this Solver must be freshly built from
    the same set-up, with the same boundaries attached)."""
    if meta.get("capacity") != solver.model.capacity:
        raise ParameterError(f"checkpoint capacity {meta.get('capacity')} != this case's {solver.model.capacity}")
    if meta.get("precision") != solver.params.numerics.precision:
        raise ParameterError(f"checkpoint precision {meta.get('precision')} != {solver.params.numerics.precision}")
    saved = meta.get("boundaries", {})
    have = {b.name for b in solver.boundaries}
    if have != set(saved):
        raise ParameterError(f"checkpoint has boundary state for {sorted(saved)}, this case has {sorted(have)}")

    def put(target, src):
        wp.copy(target, wp.array(np.asarray(src), dtype=target.dtype, device=target.device))

    solver.state.load_arrays({k[len("state."):]: v for k, v in arrays.items() if k.startswith("state.")})
    put(solver.model.mass, arrays["model.mass"])
    put(solver.model.wall_velocity, arrays["model.wall_velocity"])
    if "model.wall_offset" in arrays:  # checkpoints written before the field existed: the case's own
        put(solver.model.wall_offset, arrays["model.wall_offset"])
    for b in solver.boundaries:
        prefix = f"boundary.{b.name}."
        b.restore_state({k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)}, saved[b.name])
    if meta["rebuild_needed"]:
        solver._rebuild_needed = True
    else:
        # Rebuild the grid (and the neighbour lists with it) from the positions of the last
        # build: the structures the uninterrupted run holds. The wrap at a build is the
        # identity on these already wrapped positions.
        put(solver.state.x, arrays["solver.x_at_build"])
        solver.rebuild()
        put(solver.state.x, arrays["state.x"])
    put(solver.x_at_build, arrays["solver.x_at_build"])
    put(solver.reductions, arrays["solver.reductions"])
    solver.state.time = float(meta["time"])
    solver.state.step = int(meta["step"])
    solver.steps_since_build = int(meta["steps_since_build"])
    solver.last_dt = float(meta["last_dt"])
    solver.accel_max = float(meta["accel_max"])
    solver.speed_max = float(meta["speed_max"])
    solver.grid.builds = int(meta["grid_builds"])
    solver._evaluation_carried = False  # not checkpointed: a one-evaluation plan evaluates at the restored state
