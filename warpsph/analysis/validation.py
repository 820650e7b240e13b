"""Validation runs against analytic solutions: Couette and Poiseuille flow (section 4.1).

``validate_channel`` runs a case, samples the velocity profile on the line x = 0.5 mm at the
paper's times (0.0225, 0.045, 0.1125 s) and at steady state, and compares it with Morris et
al. (1997)'s series; beside it, the fluid particles' own velocities against the series at
their positions (``l2_rel_error_particles``: the sampled profile is the kernel-smoothed field,
whose smoothing can offset an error of the particles, docs/physics.md, "The square duct"). The result is a plain dict (the CLI's ``--json``), written as the run
goes so that it is valid JSON even if the run stops early.
"""

from __future__ import annotations

import math
import time
import traceback
from contextlib import contextmanager

import numpy as np

from .. import exact
from ..cases import CASES
from ..errors import ParameterError
from ..kinds import FLUID
from ..io.files import write_json_atomic
from ..simulation import Simulation

#: the paper's sampling times [s] (Fig. 2); "steady" is added at exact.steady_time(tol)
PROFILE_TIMES = (0.0225, 0.045, 0.1125)
STEADY_TOLERANCE = 1.0e-4
#: the start-up channel flows with a series solution, periodic and with entry/exit layers
#: (name -> what is compared with what); the cases are the registered ones, "-" for "_"
CHANNEL_CASES = {
    "couette": "start-up Couette flow, periodic in x, against Morris et al.'s series",
    "poiseuille": "start-up Poiseuille flow, periodic in x, against Morris et al.'s series",
    "couette-open": "start-up Couette flow with open entry/exit layers (Fig. 2 set-up) against Morris et al.'s series",
    "poiseuille-open": "start-up Poiseuille flow with open entry/exit layers (Fig. 2 set-up) against Morris et al.'s "
                       "series",
    "poiseuille-3d": "3D start-up Poiseuille flow between plates periodic in x and y against Morris et al.'s series",
    "couette-3d": "3D start-up Couette flow between plates periodic in x and y against Morris et al.'s series",
}


def relative_errors(u_sph: np.ndarray, u_exact: np.ndarray) -> tuple[float, float]:
    """(||u_sph - u_exact||_2 / ||u_exact||_2, max|u_sph - u_exact| / max|u_exact|)."""
    diff = np.asarray(u_sph) - np.asarray(u_exact)
    return (float(np.linalg.norm(diff) / np.linalg.norm(u_exact)),
            float(np.abs(diff).max() / np.abs(u_exact).max()))


def particle_errors(sim, case, t_exact: float) -> tuple[float, float]:
    """``relative_errors`` of the fluid particles' u_x against the series at their coordinate
    across the gap (y in 2D, z in 3D)."""
    fluid = sim.state.kind.numpy() == FLUID
    across = sim.state.x.numpy()[fluid, 2 if case.params.numerics.dim == 3 else 1].astype(np.float64)
    return relative_errors(sim.state.v.numpy()[fluid, 0].astype(np.float64), case.exact(across, t_exact))


def sample_times(case_name: str, case, end_time: float | None) -> list[tuple[str, float, float]]:
    """[(label, run time [s], time of the exact solution [s] (inf: steady))]."""
    nu = case.params.fluid.kinematic_viscosity
    t_steady = exact.steady_time(case_name, nu, case.info["gap"], STEADY_TOLERANCE)
    times = [(f"{t:g}", t, t) for t in PROFILE_TIMES] + [("steady", t_steady, math.inf)]
    if end_time is None:
        return times
    kept = [entry for entry in times if entry[1] <= end_time * (1 + 1e-12)]
    if not kept or kept[-1][1] < end_time * (1 - 1e-12):
        kept.append((f"{end_time:g}", end_time, end_time))
    return kept


def validate_channel(
    case_name: str,
    n_across: int = 40,
    scheme: str = "default",
    precision: str = "fp32",
    device: str = "cpu",
    end_time: float | None = None,
    threads: int | None = None,
    json_path=None,
    log=print,
    monitor=None,
    **case_kwargs,
) -> dict:
    """Run the Couette or Poiseuille case and compare profiles with the series.

    Returns {"case", "scheme", "particles", "steps", "wall_time_s", "particle_steps_per_s",
    "dt", "profiles": [{"t", "label", "y", "u_sph", "u_exact", "l2_rel_error",
    "linf_rel_error"}], ...}; with ``json_path`` the same dict is (re)written after each
    profile and on error (then with "error").

    case_name: one of CHANNEL_CASES, a registered case ("-" for "_"); the sampling times are
    those of the flow without the "-open" suffix. monitor(sim) -> (per-profile dict, run-level
    dict): extra quantities recorded at the start and at each profile (e.g. the open
    boundaries' particle counts and port fluxes); the run-level dict updates the result.
    """
    if case_name not in CHANNEL_CASES:
        raise ParameterError(f"unknown validation case {case_name!r}; choose one of {', '.join(CHANNEL_CASES)}")
    if end_time is not None and not (isinstance(end_time, (int, float)) and end_time > 0 and math.isfinite(end_time)):
        raise ParameterError(f"end time must be positive, got {end_time!r}")
    result = {"case": case_name, "scheme": scheme, "precision": precision, "device": device,
              "particles": 0, "steps": 0, "wall_time_s": 0.0, "particle_steps_per_s": 0.0,
              "dt": None, "profiles": [], "complete": False}

    start = time.perf_counter()
    sim = None
    with recorded(result, json_path, on_error=lambda r: r.update(wall_time_s=time.perf_counter() - start)) as save:
        try:
            builder = CASES[case_name.replace("-", "_")].builder
            case = builder(n_across=n_across, scheme=scheme, precision=precision, **case_kwargs)
            result["n_across"] = n_across
            result["parameters"] = case.params.as_dict()
            result["info"] = case.info
            schedule = sample_times(case_name.removesuffix("-open").removesuffix("-3d"), case, end_time)
            sim = Simulation(case, device=device, threads=threads)
            result["particles"] = sim.n_particles
            result["capacity"] = sim.model.capacity
            result["threads"] = sim.solver.launcher.threads
            if monitor is not None:
                first, overall = monitor(sim)
                result["initial"] = first
                result.update(overall)
            save()
            compute_time = 0.0
            for label, t_run, t_exact in schedule:
                t0 = time.perf_counter()
                sim.advance_to(t_run)
                compute_time += time.perf_counter() - t0
                y, u = sim.profile()
                u_exact = case.exact(y, t_exact)
                l2, linf = relative_errors(u, u_exact)
                l2_particles, linf_particles = particle_errors(sim, case, t_exact)
                y_curve = np.linspace(0.0, case.info["gap"], 101)  # the analytic curve wall to wall, for plots
                result["profiles"].append({"t": t_run, "label": label, "t_exact": None if math.isinf(t_exact) else t_exact,
                                           "y": y.tolist(), "u_sph": u.tolist(), "u_exact": u_exact.tolist(),
                                           "l2_rel_error": l2, "linf_rel_error": linf,
                                           "l2_rel_error_particles": l2_particles,
                                           "linf_rel_error_particles": linf_particles,
                                           "y_curve": y_curve.tolist(), "u_exact_curve": case.exact(y_curve, t_exact).tolist()})
                extra = ""
                if monitor is not None:
                    at_profile, overall = monitor(sim)
                    result["profiles"][-1].update(at_profile)
                    result.update(overall)
                    extra = "  " + " ".join(f"{k} = {v}" for k, v in overall.items() if isinstance(v, (int, float)))
                result.update(steps=sim.steps, dt=sim.solver.last_dt, wall_time_s=time.perf_counter() - start,
                              compute_time_s=compute_time,
                              particle_steps_per_s=sim.n_particles * sim.steps / max(compute_time, 1e-12))
                if log:
                    log(f"  t = {t_run:<9.4g} ({label:>7})  L2 = {l2:8.4%}  Linf = {linf:8.4%}  steps = {sim.steps}{extra}")
                save()
            result["complete"] = True
            save()
            return result
        finally:
            if sim is not None:
                sim.close()


@contextmanager
def recorded(result: dict, json_path, on_error=None):
    """A block that fills ``result``: yields save(), which (re)writes it to ``json_path`` (if
    given) so that the file is valid JSON whenever the run stops. An exception leaving the
    block is recorded in the result (:func:`record_error`, then ``on_error(result)``) and
    saved before it propagates."""
    def save():
        if json_path is not None:
            write_json_atomic(json_path, result)

    try:
        yield save
    except BaseException as exc:
        record_error(result, exc)
        if on_error is not None:
            on_error(result)
        save()
        raise


def record_error(result: dict, exc: BaseException) -> None:
    """Put a stopped run's error into its result dict (with a short traceback, except for an
    interrupt or a parameter error, whose message says it all), before the JSON is saved."""
    result["error"] = f"{type(exc).__name__}: {exc}"
    if not isinstance(exc, (KeyboardInterrupt, ParameterError)):
        result["traceback"] = traceback.format_exc(limit=5)


def plot_ready(profiles: list[dict]) -> list[dict]:
    """Profiles as ``io.plots.plot_profiles`` takes them, with the analytic curve wall to wall."""
    out = []
    for p in profiles:
        q = dict(p)
        if "u_exact_curve" in p:
            q["u_exact"], q["y_exact"] = p["u_exact_curve"], p["y_curve"]
        if p.get("label") == "steady":
            q["t"] = math.inf  # plotted as "steady", as the paper's t = infinity
        out.append(q)
    return out


def format_table(result: dict) -> str:
    """The profile errors as a text table."""
    lines = [f"{result['case']} ({result['scheme']} scheme, {result.get('n_across', '?')} across, "
             f"{result['particles']} particles, {result['steps']} steps, "
             f"{result['particle_steps_per_s']:.3g} particle-steps/s)",
             f"{'time [s]':>10} {'label':>8} {'L2 error':>10} {'Linf error':>11}"]
    for p in result["profiles"]:
        lines.append(f"{p['t']:>10.4g} {p['label']:>8} {p['l2_rel_error']:>10.4%} {p['linf_rel_error']:>11.4%}")
    return "\n".join(lines)
