"""What a run will cost, from its parameters alone: particles, memory, time steps.

The builders refuse a resolution whose particles would not fit in this machine's memory
(:func:`check_fits`) before they allocate anything, and ``warpsph run`` prints an estimate
before it starts (:mod:`warpsph.runner.estimate` adds the measured step rate).

The memory is what the device arrays of one slot take (``state.State``, ``state.Model`` and the
solver's per-particle arrays, with the Verlet neighbour list, the largest, sized by
``solver.list_capacity``, which :func:`neighbour_list_width` calls).
"""

from __future__ import annotations

import math
import os

from .errors import ParameterError

#: bytes of one scalar in each precision
SCALAR_BYTES = {"fp32": 4, "fp64": 8}
#: per-slot arrays: vec3 fields (state x, v, x_saved, v_saved; model wall_velocity, wall_offset; solver accel,
#: concentration_gradient, x_at_build), scalar fields (state drho, pressure, drho_saved; model
#: mass; solver drho_rate), the dim x dim strain, and the int fields (kind, neighbour count: 4 bytes;
#: interactions: 8 bytes; the hash grid's point ids and cells: 8 bytes)
VEC3_FIELDS = 9
SCALAR_FIELDS = 5
INT_BYTES = 4 + 4 + 8 + 8
#: fraction of this machine's memory a run may plan to use (the host also holds the builder's
#: numpy arrays and Python itself)
MEMORY_FRACTION = 0.8


def neighbour_list_width(numerics) -> int:
    """Entries per particle of the Verlet list, as the solver sizes it (``solver.list_capacity``:
    2 (2D) or 1.5 (3D) times a uniform lattice's neighbours within the query radius, support +
    skin, the skin 0.1 dx by default, plus 16)."""
    from .solver import list_capacity

    skin = 0.1 * numerics.dx if numerics.neighbour_skin is None else numerics.neighbour_skin
    return list_capacity((numerics.support_radius + skin) / numerics.dx, numerics.dim)


def bytes_per_slot(numerics) -> int:
    """Device memory of one particle slot [bytes]."""
    s = SCALAR_BYTES[numerics.precision]
    return (VEC3_FIELDS * 3 * s + SCALAR_FIELDS * s + numerics.dim**2 * s + INT_BYTES
            + 4 * neighbour_list_width(numerics))


def memory_bytes(capacity: int, numerics) -> int:
    """Device memory of ``capacity`` slots [bytes]."""
    return int(capacity) * bytes_per_slot(numerics)


def machine_memory() -> int | None:
    """This machine's physical memory [bytes], or None where the system does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, OSError, ValueError):
        return None


def lattice_particles(area: float, perimeter: float, dx: float, wall_layers: int) -> int:
    """About how many particles fill ``area`` [m^2] at spacing dx with ``wall_layers`` rows of
    dummies along ``perimeter`` [m] (2D)."""
    return int(math.ceil(area / dx**2 + perimeter / dx * wall_layers))


def human_bytes(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024.0
    return f"{n:.3g} PiB"


def check_fits(where: str, particles: int, numerics, memory: int | None = None) -> None:
    """A ParameterError, with the numbers, if ``particles`` slots need more than
    MEMORY_FRACTION of ``memory`` (default: this machine's) [bytes]."""
    memory = machine_memory() if memory is None else memory
    if memory is None:
        return
    need = memory_bytes(particles, numerics)
    if need > MEMORY_FRACTION * memory:
        most = int(MEMORY_FRACTION * memory / bytes_per_slot(numerics))
        raise ParameterError(
            f"{where}: dx = {numerics.dx:.3g} m gives ~{particles:.3g} particles needing ~{human_bytes(need)}; "
            f"this machine has {human_bytes(memory)} (room for ~{most:.3g} particles): use a coarser resolution")


def time_step_limit(params) -> tuple[float, str]:
    """(the step [s] the run will take, what sets it): the fixed one, or the smallest of the
    static limits (eq. 14, acoustic) and the body force's limit (eq. 13); the flow's own
    accelerations can only shorten it."""
    if params.numerics.fixed_dt is not None:
        return params.numerics.fixed_dt, "[numerics] fixed_dt"
    force = math.sqrt(sum(c * c for c in params.body_force))
    limits = {"the acoustic limit 0.25 h/c0": params.acoustic_dt_limit,
              "the viscous limit 0.125 h^2/nu (eq. 14)": params.viscous_dt_limit,
              "the body force's limit 0.25 sqrt(h/|F|) (eq. 13)": params.force_dt_limit(force)}
    name = min(limits, key=limits.get)
    return limits[name], name


def time_step_estimate(params) -> float:
    """The step [s] of :func:`time_step_limit`."""
    return time_step_limit(params)[0]


def steps_estimate(params, duration: float, frames: int = 0) -> int:
    """Steps to cover ``duration`` [s]: duration / dt, plus one per frame (the step before a
    frame is shortened to land on it)."""
    return int(math.ceil(max(duration, 0.0) / time_step_estimate(params))) + int(frames)


__all__ = ["bytes_per_slot", "check_fits", "human_bytes", "lattice_particles", "machine_memory", "memory_bytes",
           "neighbour_list_width", "steps_estimate", "time_step_estimate", "time_step_limit"]
