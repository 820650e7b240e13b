"""Validations with open entry/exit layers (section 4 of the paper) and the steady-state detector.

* :func:`validate_open_channel`: start-up Couette / Poiseuille flow with entry and exit layers
  instead of periodic ends (the paper's Fig. 2 set-up), against Morris et al.'s series at the
  same times and with the same 1% L2 target as the periodic cases.
* :func:`validate_parallel_plate`: the parallel-plate model of section 4.2; for each hydraulic
  gradient the mean velocity across the aperture at x = length/2 at steady state against the
  cubic law (eq. 16), the mass flux in and out, and the particle count over time.
* :class:`SteadyStateDetector`: steady once a monitored value changes by less than ``rel_tol``
  (relative) over ``window`` seconds.

Mass flux through a port [kg/(m s), per unit depth]: sum_j m_j (v_j . d) / depth over the
particles of the port's layers (entry particles of an inlet, exit particles of an outlet).
Each column of a layer holds depth/dx particles moving at u, so this is exactly the rate at
which mass crosses the segment (rho dx u per column), without the quantisation of counting
crossings; it is averaged over the last steady window. The cumulative crossed mass (counted
kind changes) is reported too.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .. import exact
from ..cases.open_channel import parallel_plate
from ..errors import ParameterError
from ..io.checkpoint import load_checkpoint, save_checkpoint
from ..runner.flow_monitor import port_mass_fluxes  # noqa: F401  (this module's name for it)

from ..runner.estimate import calibrate
from ..runner.interrupt import DeferredInterrupt
from ..simulation import Simulation
from .validation import recorded, validate_channel

#: the paper's gradients dh/dx (section 4.2; "seven sets", six listed, 0.005 completes them)
PAPER_GRADIENTS = (0.0005, 0.001, 0.005, 0.01, 0.05, 0.1, 0.5)
MEAN_VELOCITY_TARGET = 0.02
MASS_BALANCE_TARGET = 0.01
REYNOLDS_LIMIT = 10.0
#: the paper's start-up check: 10,000 steps of 1e-5 s
STARTUP_TIME = 0.1
STARTUP_TARGET = 0.01


class SteadyStateDetector:
    """Feed (t, value) samples; ``steady`` once every sample in the last window (from the one at
    or just before t - window up to t) lies within rel_tol |value(t)| of value(t), and
    t >= min_time. ``steady_time`` is the first such t; ``last_change`` the largest relative
    deviation over the last window.

    For a smooth monotonic approach this is the change between t - window and t (the largest
    deviation is at the window's start). Comparing only those two samples stopped noisy runs
    early: at dh/dx = 0.1 (10 across) the mean velocity fluctuated by 12% about a plateau while
    still rising on average, and two samples one window apart agreed to 6e-4 by chance
    ("steady" at 0.233 s, 45% under the cubic law)."""

    def __init__(self, window: float, rel_tol: float = 1.0e-3, min_time: float = 0.0):
        if not (window > 0 and math.isfinite(window)):
            raise ParameterError(f"steady-state window must be positive, got {window!r}")
        if not (rel_tol > 0 and math.isfinite(rel_tol)):
            raise ParameterError(f"steady-state tolerance must be positive, got {rel_tol!r}")
        self.window, self.rel_tol, self.min_time = float(window), float(rel_tol), float(min_time)
        self.times: list[float] = []
        self.values: list[float] = []
        self.steady_time: float | None = None
        self.last_change: float = math.inf

    @property
    def steady(self) -> bool:
        return self.steady_time is not None

    def window_spread(self) -> float:
        """(max - min) / |last value| over the last window (inf before a full window)."""
        if not self.times or self.times[-1] - self.window < self.times[0] - 1e-15:
            return math.inf
        k = self._window_start(self.times[-1])
        vals = self.values[k:]
        scale = abs(self.values[-1])
        return (max(vals) - min(vals)) / scale if scale > 0 else math.inf

    def _window_start(self, t: float) -> int:
        target = t - self.window
        return int(np.searchsorted(self.times, target + 1e-15 * max(1.0, abs(target)), side="right")) - 1

    def update(self, t: float, value: float) -> bool:
        self.times.append(float(t))
        self.values.append(float(value))
        if self.steady:
            return True
        target = t - self.window
        if target < self.times[0] - 1e-15:
            return False
        k = self._window_start(t)
        scale = abs(value)
        dev = max(abs(v - value) for v in self.values[k:])
        self.last_change = dev / scale if scale > 0 else math.inf
        if t >= self.min_time and self.last_change <= self.rel_tol:
            self.steady_time = float(t)
        return self.steady


def estimated_steady_time(aperture: float, nu: float, window: float, rel_tol: float) -> float:
    """When the start-up mean velocity changes by less than rel_tol over window: the slowest mode
    decays as (96/pi^4) exp(-pi^2 nu t / e^2) (Morris et al.'s series, averaged over the gap)."""
    tau = aperture**2 / (math.pi**2 * nu)
    amp = 96.0 / math.pi**4 * (math.exp(window / tau) - 1.0)  # v(t) - v(t - window), relative
    return max(window, tau * math.log(max(amp / rel_tol, 1.0)))


def probe_points(gap: float, n: int) -> np.ndarray:
    """The n points (k + 1/2) gap / n across the aperture where the mean velocity is taken."""
    return (np.arange(n) + 0.5) * gap / n


def mean_velocity(sim, x: float, gap: float, n: int) -> float:
    """Mean of u_x over the :func:`probe_points` across the aperture at x [m/s]."""
    _, u = sim.profile(x, probe_points(gap, n))
    return float(np.mean(u))


def startup_check(u_mean: float, t: float, body_force: float, nu: float, gap: float, n: int) -> dict:
    """``u_mean`` (the mean over the n :func:`probe_points`) against the start-up series' mean
    over the same points at time t."""
    series = float(np.mean(exact.poiseuille_velocity(probe_points(gap, n), t, body_force, nu, gap)))
    return {"time": t, "mean_velocity_sph": u_mean, "mean_velocity_series": series,
            "rel_error": abs(u_mean - series) / series}


def _counts(sim) -> dict:
    c = sim.boundaries.counts()
    c["time"] = sim.time
    c["active"] = c["fluid"] + c["entry"] + c["exit"] + c["wall"]
    return c


# -- Couette / Poiseuille with open ends ---------------------------------------------------------
def validate_open_channel(case_name: str, n_across: int = 40, **kwargs) -> dict:
    """``couette-open`` / ``poiseuille-open``: :func:`~warpsph.analysis.validation.validate_channel`
    with entry/exit layers instead of periodicity (the registered cases couette_open and
    poiseuille_open); records the particle counts, the port mass
    fluxes and the mass crossed through each port at each profile."""
    def monitor(sim):
        counts = _counts(sim)
        at_profile = {"particle_counts": counts, "mass_flux": port_mass_fluxes(sim),
                      "mass_crossed": sim.boundaries.mass_crossed_by_port()}
        return at_profile, {"created": sim.boundaries.created, "removed": sim.boundaries.removed,
                            "active": counts["active"]}

    return validate_channel(case_name, n_across=n_across, monitor=monitor, **kwargs)


# -- the parallel-plate model --------------------------------------------------------------------
def run_parallel_plate(gradient: float, n_across: int = 40, length: float = 5.0e-3, aperture: float = 1.0e-3,
                       driving: str = "body-force", rel_tol: float = 1.0e-3, window: float | None = None,
                       max_time: float | None = None, precision: str = "fp32", device: str = "cpu",
                       threads: int | None = None, log=print, estimate_only: bool = False,
                       startup_time: float | None = STARTUP_TIME, checkpoint=None, checkpoint_dir=None,
                       checkpoint_interval: float = 600.0, **case_kwargs) -> dict:
    """One gradient: run to steady state, then compare with eq. 16. Returns the run's dict.

    On the way, at ``startup_time`` (None: not), the mean velocity against the start-up series'
    mean over the same points: with a body force and equal port pressures the flow stays
    unidirectional, so Morris et al.'s series is exact at any Reynolds number (``run["startup"]``).

    ``checkpoint`` (a path): every ``checkpoint_interval`` wall seconds the state and the
    monitor's history go there, and a run that finds the file continues from it, bit for bit,
    so a steady state that takes hours can be reached across several sittings; a run that had
    already ended is not stepped again. ``checkpoint_dir`` (a folder): the same, in the file
    :func:`checkpoint_name` gives for this gradient, resolution and scheme."""
    start = time.perf_counter()
    case = parallel_plate(gradient, n_across=n_across, aperture=aperture, length=length, driving=driving,
                          precision=precision, **case_kwargs)
    info, params = case.info, case.params
    if checkpoint is None and checkpoint_dir is not None:
        checkpoint = Path(checkpoint_dir) / checkpoint_name(gradient, n_across, params.numerics.scheme)
    nu = params.fluid.kinematic_viscosity
    v_cubic = info["mean_velocity_cubic_law"]
    tau = aperture**2 / (math.pi**2 * nu)
    window = tau if window is None else float(window)
    t_est = estimated_steady_time(aperture, nu, window, rel_tol)
    max_time = 3.0 * t_est if max_time is None else float(max_time)
    force = math.sqrt(sum(c * c for c in params.body_force)) or exact.body_force_for_gradient(gradient)
    dt_est = min(params.viscous_dt_limit, params.acoustic_dt_limit, params.force_dt_limit(force))
    sim = Simulation(case, device=device, threads=threads)
    run = {"gradient": gradient, "re": exact.reynolds_number(v_cubic, aperture, nu),
           "mean_velocity_sph": None, "mean_velocity_cubic_law": v_cubic, "rel_error": None,
           "mass_flux_in": None, "mass_flux_out": None, "mass_flux_cubic_law": params.fluid.density * v_cubic * aperture,
           "steady_time_s": None, "steps": 0, "wall_time_s": 0.0, "n_across": n_across, "dx": info["dx"],
           "length": info["length"], "driving": driving, "particles": sim.n_particles, "capacity": sim.model.capacity,
           "sound_speed": params.sound_speed, "dt": dt_est, "window_s": window, "rel_tol": rel_tol,
           "max_time_s": max_time, "particle_counts": [], "mean_velocity_history": []}
    try:
        # the measured rate: a few steps after the first (which compiles), then the state put back
        seconds_per_step, _, _ = calibrate(sim)
        rate = 1.0 / max(seconds_per_step, 1e-12)
        est_steps = int(math.ceil(t_est / dt_est))
        run["estimate"] = {"steady_time_s": t_est, "steps": est_steps, "particle_steps": est_steps * sim.n_particles,
                           "steps_per_s": rate, "seconds": est_steps / rate}
        if log:
            log(f"dh/dx = {gradient:g}: Re = {run['re']:.3g}, {sim.n_particles} particles, dt = {dt_est:.3e} s "
                f"(c0 = {params.sound_speed:.3g} m/s); steady at ~{t_est:.3g} s: ~{est_steps} steps x "
                f"{sim.n_particles} particles = {est_steps * sim.n_particles:.3g} particle-steps, "
                f"~{est_steps / rate:.0f} s at the measured {rate * sim.n_particles:.3g} particle-steps/s "
                f"(at most {max_time:.3g} s simulated)")
        if estimate_only:
            return run
        detector = SteadyStateDetector(window, rel_tol, min_time=window)
        interval = window / 20.0
        probe_x = case.probe_x
        fluxes = []
        identity = {k: run[k] for k in _IDENTITY} | {"case": {k: v for k, v in case_kwargs.items()
                                                              if isinstance(v, (int, float, str))}}
        earlier_wall = _resume(checkpoint, sim, run, detector, fluxes, identity, log)
        last_save = time.perf_counter()
        t_next = sim.time
        check_startup = startup_time is not None and driving == "body-force" and sim.time < startup_time <= max_time
        history = run["mean_velocity_history"]
        finished = bool(history) and (detector.steady or sim.time >= max_time * (1 - 1e-12))
        u_mean = history[-1][1] if finished else None     # a checkpoint of a run that had ended
        with DeferredInterrupt() as interrupt:
            while not finished:
                t_next = min(t_next + interval, max_time)
                if check_startup and sim.time < startup_time < t_next:
                    t_next = startup_time  # the check's own sample
                sim.advance_to(t_next)
                u_mean = mean_velocity(sim, probe_x, aperture, n_across)
                if check_startup and t_next == startup_time:
                    run["startup"] = startup_check(u_mean, sim.time, force, nu, aperture, n_across)
                f = port_mass_fluxes(sim)
                fluxes.append((sim.time, f["inlet"], f["outlet"]))
                counts = _counts(sim)
                run["particle_counts"].append(counts)
                run["mean_velocity_history"].append((sim.time, u_mean))
                finished = detector.update(sim.time, u_mean) or sim.time >= max_time * (1 - 1e-12)
                stop = interrupt.requested and not finished
                if not finished and checkpoint is not None and (
                        stop or time.perf_counter() - last_save >= checkpoint_interval):
                    _save_progress(checkpoint, sim, run, detector, fluxes, identity,
                                   earlier_wall + time.perf_counter() - start)
                    last_save = time.perf_counter()
                if stop:   # Ctrl-C (or SIGTERM where read as it): after a whole sample, with its checkpoint
                    raise KeyboardInterrupt(f"stopped at t = {sim.time:.4g} s, step {sim.steps}"
                                            + (f"; {checkpoint} continues it" if checkpoint is not None else ""))
        run["steady_time_s"] = detector.steady_time
        run["steady"] = detector.steady
        run["last_relative_change"] = detector.last_change if math.isfinite(detector.last_change) else None
        spread = detector.window_spread()
        run["last_window_spread"] = spread if math.isfinite(spread) else None
        run["mean_velocity_sph"] = u_mean
        run["rel_error"] = abs(u_mean - v_cubic) / v_cubic
        t_end = sim.time
        last = [f for f in fluxes if f[0] >= t_end - window - 1e-12]
        run["mass_flux_in"] = float(np.mean([f[1] for f in last]))
        run["mass_flux_out"] = float(np.mean([f[2] for f in last]))
        run["mass_balance_rel"] = abs(run["mass_flux_in"] - run["mass_flux_out"]) / abs(run["mass_flux_in"])
        run["mass_crossed"] = sim.boundaries.mass_crossed_by_port()
        run["created"], run["removed"] = sim.boundaries.created, sim.boundaries.removed
        run["steps"] = sim.steps
        run["wall_time_s"] = earlier_wall + time.perf_counter() - start
        run["particle_steps_per_s"] = sim.n_particles * sim.steps / max(run["wall_time_s"], 1e-9)
        if checkpoint is not None:
            _save_progress(checkpoint, sim, run, detector, fluxes, identity, run["wall_time_s"])
        if log:
            log(f"  steady {'at ' + format(detector.steady_time, '.4g') + ' s' if detector.steady else ('NOT reached, mean velocity spread ' + format(spread, '.2%') + ' over the last window')}"
                f" ({sim.steps} steps, {run['wall_time_s']:.1f} s): v_sph = {u_mean:.5g} m/s, cubic law "
                f"{v_cubic:.5g} m/s, error {run['rel_error']:.3%}; mass flux in {run['mass_flux_in']:.5g}, "
                f"out {run['mass_flux_out']:.5g} kg/(m s) ({run['mass_balance_rel']:.3%})")
        return run
    finally:
        sim.close()


#: what must match for a checkpoint to continue this run
_IDENTITY = ("gradient", "n_across", "length", "dx", "driving", "particles", "capacity", "sound_speed", "dt",
             "window_s", "rel_tol")
#: the run's fields a checkpoint carries besides the state
_CARRIED = ("particle_counts", "mean_velocity_history", "startup", "resumed_at")


def _save_progress(path, sim, run, detector, fluxes, identity, wall_time_s) -> None:
    arrays, meta = sim.checkpoint_state()
    meta["parallel_plate"] = {"identity": identity, "wall_time_s": wall_time_s, "fluxes": fluxes,
                              "detector": {"times": detector.times, "values": detector.values,
                                           "steady_time": detector.steady_time,
                                           "last_change": detector.last_change if math.isfinite(detector.last_change)
                                           else None},
                              "run": {k: run[k] for k in _CARRIED if k in run}}
    save_checkpoint(path, arrays, meta)


def _resume(path, sim, run, detector, fluxes, identity, log) -> float:
    """Continue from ``path`` when it exists; returns the wall seconds already spent."""
    if path is None or not Path(path).exists():
        return 0.0
    arrays, meta = load_checkpoint(path)
    saved = meta.get("parallel_plate")
    if saved is None:
        raise ParameterError(f"{path}: not a parallel-plate checkpoint")
    if saved["identity"] != identity:
        diff = sorted(k for k in identity if saved["identity"].get(k) != identity[k])
        raise ParameterError(f"{path}: a checkpoint of another run (differs in {', '.join(diff)}); "
                             "remove it or give another --checkpoint-dir")
    sim.restore_state(arrays, meta)
    detector.times[:], detector.values[:] = saved["detector"]["times"], saved["detector"]["values"]
    detector.steady_time = saved["detector"]["steady_time"]
    last_change = saved["detector"].get("last_change")      # not in the first checkpoints
    detector.last_change = math.inf if last_change is None else float(last_change)
    fluxes[:] = [tuple(f) for f in saved["fluxes"]]
    run.update(saved["run"])
    run["mean_velocity_history"] = [tuple(s) for s in run.get("mean_velocity_history", [])]  # as the loop appends
    run.setdefault("resumed_at", []).append({"time_s": sim.time, "steps": sim.steps})
    if log:
        log(f"  continuing from {path} at t = {sim.time:.4g} s, step {sim.steps}")
    return float(saved["wall_time_s"])


def checkpoint_name(gradient: float, n_across: int, scheme: str) -> str:
    """The file a gradient's run checkpoints to in a ``checkpoint_dir``."""
    return f"parallel_plate_{n_across}_{scheme}_dhdx{gradient:g}.npz"


def validate_parallel_plate(gradients=(0.001, 0.01), json_path=None, log=print, checkpoint_dir=None,
                            **kwargs) -> dict:
    """Every gradient in turn; the JSON is (re)written after each run and on error.
    ``checkpoint_dir``: each gradient checkpoints to (and continues from) a file there."""
    gradients = list(gradients)
    if not gradients:
        raise ParameterError("give at least one gradient")
    result = {"case": "parallel-plate", "runs": [], "complete": False,
              "targets": {"mean_velocity_rel": MEAN_VELOCITY_TARGET, "mass_balance_rel": MASS_BALANCE_TARGET,
                          "reynolds_limit": REYNOLDS_LIMIT}}
    result.update({k: v for k, v in kwargs.items() if isinstance(v, (int, float, str)) and k != "threads"})

    with recorded(result, json_path) as save:
        for g in gradients:
            result["runs"].append(run_parallel_plate(g, log=log, checkpoint_dir=checkpoint_dir, **kwargs))
            save()
        result["complete"] = True
        save()
    return result


def parallel_plate_passed(result) -> bool:
    ok = True
    for r in result["runs"]:
        if r.get("rel_error") is None:
            continue
        if r["re"] <= REYNOLDS_LIMIT and r["rel_error"] > MEAN_VELOCITY_TARGET:
            ok = False
        if r.get("mass_balance_rel", 0.0) > MASS_BALANCE_TARGET:
            ok = False
        if r.get("startup") and r["startup"]["rel_error"] > STARTUP_TARGET:
            ok = False
    return ok


def format_estimates(runs) -> str:
    """The cost of each gradient's run as a table (``--estimate-only``)."""
    lines = ["parallel-plate: estimated cost (nothing run beyond the timing steps)",
             f"{'dh/dx':>8} {'Re':>8} {'particles':>9} {'dt [s]':>9} {'steady [s]':>10} {'steps':>9} "
             f"{'particle-steps':>14} {'steps/s':>8} {'wall time':>10}"]
    for r in runs:
        e = r["estimate"]
        seconds = e["seconds"]
        wall = f"{seconds:.0f} s" if seconds < 120 else (f"{seconds / 60:.1f} min" if seconds < 7200
                                                         else f"{seconds / 3600:.1f} h")
        lines.append(f"{r['gradient']:>8g} {r['re']:>8.3g} {r['particles']:>9} {r['dt']:>9.3g} "
                     f"{e['steady_time_s']:>10.3g} {e['steps']:>9} {e['particle_steps']:>14.3g} "
                     f"{e['steps_per_s']:>8.3g} {wall:>10}")
    return "\n".join(lines)


def format_parallel_plate(result) -> str:
    if result["runs"] and all(r.get("rel_error") is None and r.get("estimate") for r in result["runs"]):
        return format_estimates(result["runs"])
    lines = [f"parallel-plate (targets: |v - v_cubic| <= {MEAN_VELOCITY_TARGET:.0%} where Re <= {REYNOLDS_LIMIT:g}, "
             f"mass in vs out <= {MASS_BALANCE_TARGET:.0%}, start-up series at t = {STARTUP_TIME:g} s <= "
             f"{STARTUP_TARGET:.0%})",
             f"{'dh/dx':>8} {'Re':>8} {'start-up':>9} {'v_sph':>11} {'v_cubic':>11} {'error':>8} {'flux in':>11} "
             f"{'flux out':>11} {'balance':>8} {'t_steady':>9} {'steps':>7} {'wall s':>7} {'particles':>9}"]
    for r in result["runs"]:
        if r.get("rel_error") is None:
            lines.append(f"{r['gradient']:>8g} {r['re']:>8.3g}  (no result)")
            continue
        ts = r["steady_time_s"]
        counts = [c["active"] for c in r["particle_counts"]]
        startup = format(r["startup"]["rel_error"], ".3%") if r.get("startup") else "-"
        lines.append(f"{r['gradient']:>8g} {r['re']:>8.3g} {startup:>9} {r['mean_velocity_sph']:>11.5g} "
                     f"{r['mean_velocity_cubic_law']:>11.5g} {r['rel_error']:>8.3%} {r['mass_flux_in']:>11.5g} "
                     f"{r['mass_flux_out']:>11.5g} {r['mass_balance_rel']:>8.3%} "
                     f"{(format(ts, '.3g') if ts is not None else 'no'):>9} {r['steps']:>7} {r['wall_time_s']:>7.1f} "
                     f"{min(counts)}-{max(counts):<5}")
    return "\n".join(lines)
