"""What the 3D validations and studies measure on a running Simulation: the mean flux through
a periodic box and the run to a steady state.

In a box periodic along the flow, the volume flux through any cross-section averaged over
the period is (1/L) times the integral of u_x over the fluid, so the flow rate needs no
probe: Q = (1/L_x) sum_fluid (m_i / rho_i) u_x,i [m^3/s], and per unit width across y,
q = Q / L_y [m^2/s].
"""

from __future__ import annotations

import math
import time


from ..errors import ParameterError
from ..kinds import FLUID


def flow_rate(sim, axis: int = 0) -> float:
    """Q [m^3/s] through the periodic box along ``axis`` (``Simulation.flow_rate``)."""
    return sim.flow_rate(axis)


def run_to_steady(sim, measure, window: float, rel_tol: float = 1.0e-3, max_time: float | None = None,
                  min_time: float = 0.0, log=None, samples_per_window: int = 4) -> dict:
    """Advance ``sim`` until ``measure(sim)`` changes by less than ``rel_tol`` of itself over one
    ``window`` [s] (checked every window / samples_per_window), and not before ``min_time``.

    Returns {"value", "steady" (bool), "time", "steps", "compute_time_s", "history": [[t, value]]};
    stops unconverged at ``max_time`` (default 40 windows)."""
    if not (window > 0 and math.isfinite(window)):
        raise ParameterError(f"steady-state window must be positive, got {window!r}")
    max_time = 40.0 * window if max_time is None else float(max_time)
    dt_sample = window / samples_per_window
    history = [[sim.time, measure(sim)]]
    compute = 0.0
    steady = False
    while sim.time < max_time * (1 - 1e-12):
        t0 = time.perf_counter()
        sim.advance_to(min(sim.time + dt_sample, max_time))
        compute += time.perf_counter() - t0
        history.append([sim.time, measure(sim)])
        if len(history) > samples_per_window and sim.time >= min_time:
            now, before = history[-1][1], history[-1 - samples_per_window][1]
            if abs(now - before) <= rel_tol * abs(now):
                steady = True
                break
        if log is not None:
            log(f"  t = {sim.time:.5g} s  value = {history[-1][1]:.6g}  steps = {sim.steps}")
    return {"value": history[-1][1], "steady": steady, "time": sim.time, "steps": sim.steps,
            "compute_time_s": compute, "history": history}


def neighbour_counts(sim) -> dict:
    """Mean and largest neighbour count within the support over the fluid (last evaluation) and
    the longest Verlet list against its capacity."""
    kind = sim.state.kind.numpy()
    inter = sim.solver.rates.interactions.numpy()[kind == FLUID]
    lists = sim.solver.context.neighbours.counts.numpy()
    return {"fluid_mean": float(inter.mean()) if len(inter) else 0.0, "fluid_max": int(inter.max()) if len(inter) else 0,
            "list_max": int(lists.max()), "list_capacity": int(sim.solver.max_neighbours)}
