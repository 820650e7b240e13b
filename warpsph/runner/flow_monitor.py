"""What the fracture studies measure on a running case, as a run monitor: flow rates through
the cross-sections ``case.info["sections"]``, pressure gradients along the branches, the mass
crossing the ports, and the steady state (:class:`SectionFlowMonitor`). ``warpsph run`` of a
fracture case and every point of ``warpsph study`` measure through it. See
docs/fracture_studies.md for what is compared with what."""

from __future__ import annotations

import numpy as np

from .. import exact
from ..kinds import ENTRY, EXIT
from .monitors import Monitor, finite


def section_flow_rate(sim, section: dict, n: int | None = None) -> float:
    """Flow rate per unit depth [m^2/s] through a straight cross-section from the SPH (Shepard)
    interpolated velocity: the midpoint rule over n points of its component along the normal."""
    p0, p1, normal = (np.asarray(section[k], dtype=np.float64) for k in ("p0", "p1", "normal"))
    length = float(np.linalg.norm(p1 - p0))
    dx = sim.params.numerics.dx
    n = n or max(8, 2 * round(length / dx))
    s = (np.arange(n) + 0.5) / n
    pts = p0 + s[:, None] * (p1 - p0)
    u, w = sim.sample_velocity(pts)
    un = u[:, :2] @ normal
    un[w <= 0] = 0.0
    return float(un.sum() * length / n)


def slab_flow_rate(frame: dict, volume: np.ndarray, section: dict, half_thickness: float) -> float:
    """Flow rate per unit depth [m^2/s] through a cross-section from the particles themselves:
    sum of V_j u_j . n over the FLUID particles in the slab |s| < half_thickness around the
    section (lateral position within it, widened by section["margin"] [m]), divided by the slab
    thickness (the slab's mean of the section flow rate; no kernel smoothing, so no wall-dummy
    velocities enter)."""
    p0, p1, normal = (np.asarray(section[k], dtype=np.float64) for k in ("p0", "p1", "normal"))
    length = float(np.linalg.norm(p1 - p0))
    tangent = (p1 - p0) / length
    fluid = frame["kind"] == 0
    rel = frame["position"][fluid, :2] - p0
    s, t = rel @ normal, rel @ tangent
    m = float(section.get("margin", 0.0))     # lateral allowance where the walls bulge within the slab
    sel = (np.abs(s) < half_thickness) & (t > -m) & (t < length + m)
    un = frame["velocity"][fluid, :2][sel] @ normal
    return float(np.sum(volume[fluid][sel] * un) / (2.0 * half_thickness))


def pressure_fits(frame: dict, case) -> dict:
    """Linear fits p = p0 + G s of the fluid pressure [Pa] along each branch.

    Intersections: for each port, the fluid in the branch (lateral position inside the port
    segment) between 20% and 80% of the branch's walled length (info["walled_length"]) from
    the port; s [m] along the port's flow direction from the port segment; returns
    {port: {"gradient": G [Pa/m], "p_port": p at s=0}}. Channels: one fit {"channel": ...}
    over the middle 60% of the length along flow_axis (s = x).
    """
    fluid = frame["kind"] == 0
    pos, p = frame["position"][fluid, :2], frame["pressure"][fluid]
    out = {}
    info = case.info
    if "branch_length" in info:
        for port in case.open_boundaries.ports:
            bl = info.get("walled_length", {}).get(port.name, info["branch_length"])
            s, t = port.coords(pos)
            inward = s if port.kind == "inlet" else -s            # distance from the port into the domain
            sel = (t > 0) & (t < port.width) & (inward > 0.2 * bl) & (inward < 0.8 * bl)
            out[port.name] = _fit(s[sel], p[sel])
    else:
        axis = np.asarray(info["flow_axis"])
        s = pos @ axis
        lo, hi = s.min(), s.max()
        sel = (s > lo + 0.2 * (hi - lo)) & (s < hi - 0.2 * (hi - lo))
        out["channel"] = _fit(s[sel], p[sel])
    return out


def _fit(s, p) -> dict:
    if len(s) < 3:
        return {"gradient": float("nan"), "p_port": float("nan"), "n": int(len(s))}
    g, c = np.polyfit(s, p, 1)
    return {"gradient": float(g), "p_port": float(c), "n": int(len(s))}


def port_mass_fluxes(sim, frame: dict | None = None, mass: np.ndarray | None = None) -> dict[str, float]:
    """Instantaneous mass flux through each port [kg/(m s)] from its layer particles.
    ``frame`` (:meth:`Simulation.frame`) and ``mass`` (float64): the state a caller already
    copied to the host, so that it is not copied again."""
    b = sim.boundaries
    if frame is None:
        frame = {"kind": sim.state.kind.numpy(), "position": sim.state.x.numpy().astype(np.float64),
                 "velocity": sim.state.v.numpy().astype(np.float64)}
    kind, x, v = frame["kind"], frame["position"], frame["velocity"]
    m = sim.model.mass.numpy().astype(np.float64) if mass is None else mass
    out = {}
    for port in b.spec.ports:
        want = ENTRY if port.kind == "inlet" else EXIT
        sel = kind == want
        s, t = port.coords(x[sel])
        depth = b.spec.depth(port)
        inside = (t >= -1e-9) & (t <= port.width + 1e-9) & ((s < 0) if port.kind == "inlet" else (s >= 0)) \
            & (np.abs(s) < depth * (1 + 1e-9))
        flux = np.sum(m[sel][inside] * (v[sel][inside][:, :2] @ port.direction)) / depth
        out[port.name] = float(flux)
    return out


def default_end_time(case) -> float:
    """Twice the start-up time of Poiseuille flow across the widest port (tol 1%): every
    branch has to settle, and the widest one takes longest (with the narrowest port, the
    rotated intersections' w cos(alpha) outlet, the 45 and 60 degree runs stopped at
    0.07 s and 0.06 s, in the middle of the start-up oscillation of the 0.5 mm branches)."""
    e = max(p["width"] for p in case.info["ports"])
    return 2.0 * exact.steady_time("poiseuille", case.params.fluid.kinematic_viscosity, e, 1e-2)


class SectionFlowMonitor(Monitor):
    """The flow through every section of ``case.info["sections"]``, sampled at the run's frames.

    Per sample: the flow rate through every section from the particles in a slab
    2 ``slab_half_thickness`` dx thick, or twice the section's own ``half_thickness`` [m]
    (:func:`slab_flow_rate`), averaged over the frame interval (taken after every ``every`` steps
    as well as at the frame: a slab holds a few rows of particles, and a row entering or leaving
    it moves one reading by ~25 %, so that frame snapshots alone scattered an intersection's
    balance by +-1 % over 20 samples), and from the interpolated velocity
    (:func:`section_flow_rate`, reported as ``sections_interpolated``), the pressure fits
    (:func:`pressure_fits`), the layer flux of each port (:func:`port_mass_fluxes` / rho0,
    averaged over the frame interval like the slabs), the mass crossed per port, the fluid's
    count, mass and volume.

    Steady: once the run is past half its end time, every section's flow rate averaged over the
    last max(3, samples/6) samples differs by less than ``steady_tol`` times the mean section
    flow rate from its average over as many samples before (windows, because single samples
    scatter by several per cent at coarse dx); with ``stop_when_steady`` the run ends there.
    ``samples``: the number of samples the run is planned for (default: its frames,
    end time / interval). :meth:`result` averages the last ``average`` samples (default a
    quarter of the planned ones, at least 3); see :meth:`result` for the keys.
    """

    name = "section_flow"
    #: the slab fluxes are also read after every this many steps, averaged into the next frame's sample
    every = 10

    def __init__(self, samples: int | None = None, steady_tol: float = 5e-3, average: int | None = None,
                 slab_half_thickness: float = 2.0, stop_when_steady: bool = False, every: int | None = None):
        self.samples, self.steady_tol, self.average = samples, steady_tol, average
        self.slab_half_thickness, self.stop_when_steady = slab_half_thickness, stop_when_steady
        if every is not None:
            self.every = max(0, int(every))
        #: slab fluxes read since the last frame: {section: sum}, the port layers' {port: sum},
        #: and how many readings
        self.between: dict = {}
        self.between_ports: dict = {}
        self.between_count = 0
        self.history: list[dict] = []
        self.steady = False
        self.steady_since = None
        self.counts: dict = {}
        self.reference: dict = {}
        self.planned = samples

    def _planned(self, run) -> int:
        return self.samples or max(1, round(run.end_time / run.interval))


    def sample(self, run) -> str | None:
        sim = run.sim
        case = sim.case
        if not case.info.get("sections"):
            return None  # nothing to measure: a case without cross-sections
        # a frame's call comes after the step that reached the frame's time (the run has moved on
        # to the next frame); a call between frames comes after every ``every``-th step
        at_frame = abs(sim.time - run.frame_time(run.record.next_frame - 1)) <= 1e-9 * run.interval
        frame = sim.frame()
        mass = sim.model.mass.numpy().astype(np.float64)
        volume = mass / frame["density"]
        slab = self.slab_half_thickness * case.params.numerics.dx
        sections = case.info["sections"]
        for s in sections:
            half = s.get("half_thickness") or slab  # a section's own slab, or the monitor's
            self.between[s["name"]] = self.between.get(s["name"], 0.0) + slab_flow_rate(frame, volume, s, half)
        # the port layers likewise: an outlet's layer gains and loses whole columns as particles
        # cross and leave, so one reading of its flux swings by several per cent
        for name, f in (port_mass_fluxes(sim, frame, mass) if sim.boundaries else {}).items():
            self.between_ports[name] = self.between_ports.get(name, 0.0) + f
        self.between_count += 1
        if not at_frame:
            return None  # a reading between frames: it goes into the next frame's mean
        q = {name: total / self.between_count for name, total in self.between.items()}
        flux = {name: total / self.between_count for name, total in self.between_ports.items()}
        self.between, self.between_ports, self.between_count = {}, {}, 0
        rho0 = case.params.fluid.density
        self.reference = {"rho0": rho0, "n_fluid": case.info.get("n_fluid")}
        self.planned = self._planned(run)
        q_interp = {s["name"]: section_flow_rate(sim, s) for s in sections}
        fluid = frame["kind"] == 0
        self.history.append({"time": sim.time, "steps": sim.steps, "sections": q, "interpolated": q_interp,
                             "port_flux": {n: f / rho0 for n, f in flux.items()},
                             "pressure": pressure_fits(frame, case),
                             "mass_crossed": sim.boundaries.mass_crossed_by_port() if sim.boundaries else {},
                             "n_fluid": int(np.count_nonzero(fluid)), "fluid_mass": float(mass[fluid].sum()),
                             "fluid_volume": float(volume[fluid].sum())})
        self.counts = sim.boundaries.counts() if sim.boundaries else {}
        self.steady = self._steady(run)
        if self.steady and self.steady_since is None:
            self.steady_since = sim.time
        return "steady" if self.steady and self.stop_when_steady else None

    def _steady(self, run) -> bool:
        win = max(3, self.planned // 6)
        history = self.history
        if not (len(history) >= 2 * win and run.sim.time > run.end_time / 2):
            return False
        # every section on its own (the mean over all of them is dominated by the inlet
        # sections, which carry the prescribed flow long before the outlet branches settle),
        # relative to the mean section flow rate
        names = list(history[-1]["sections"])
        m = np.array([[h["sections"][n] for n in names] for h in history[-2 * win:]])
        now, before = m[win:].mean(axis=0), m[:win].mean(axis=0)
        scale = np.mean(np.abs(now))
        return bool(scale > 0 and np.max(np.abs(now - before)) < self.steady_tol * scale)

    def state(self) -> dict:
        return {"history": self.history, "steady": self.steady, "steady_since": self.steady_since,
                "counts": self.counts, "reference": self.reference, "planned": self.planned,
                "between": self.between, "between_ports": self.between_ports, "between_count": self.between_count}

    def restore(self, state: dict) -> None:
        self.history = finite(state["history"])
        self.steady, self.steady_since = bool(state["steady"]), state["steady_since"]
        self.counts, self.reference, self.planned = state["counts"], state["reference"], state["planned"]
        self.between, self.between_count = dict(state.get("between", {})), int(state.get("between_count", 0))
        self.between_ports = dict(state.get("between_ports", {}))

    def result(self) -> dict:
        """Averages over the last ``average`` samples: ``sections`` and ``sections_interpolated``
        [m^2/s], ``flow_rate`` (their mean over the sections), ``section_spread`` (range / mean),
        ``pressure`` ({branch: {"gradient", "p_port"}}), ``port_flow_rate`` (layer fluxes);
        ``port_mass_rate``: mass crossed per port over the second half of the samples / (rho0 t);
        ``port_mass_rate_window``: the same over the averaging window; ``fluid_mass_rate`` /
        ``fluid_volume_rate``: least-squares slopes of the fluid mass / rho0 and volume [m^2/s]
        over the second half; ``counts`` and ``fluid_change`` (fluid count / initial - 1) at the
        last sample; ``steady``, ``steady_since`` [s]; ``time``, ``steps`` of the last sample;
        ``history`` per sample."""
        history = self.history
        if not history:
            return {"samples_taken": 0}
        average = max(3, (self.planned or len(history)) // 4) if self.average is None else int(self.average)
        last = history[-average:]
        q_sections = {n: float(np.mean([h["sections"][n] for h in last])) for n in history[-1]["sections"]}
        q_interp = {n: float(np.mean([h["interpolated"][n] for h in last])) for n in history[-1]["sections"]}
        q_ports = {n: float(np.mean([h["port_flux"][n] for h in last])) for n in history[-1]["port_flux"]}
        fits = {n: {k: float(np.mean([h["pressure"][n][k] for h in last])) for k in ("gradient", "p_port")}
                for n in history[-1]["pressure"]}
        rho0 = self.reference["rho0"]
        rates, rates_window = {}, {}
        if len(history) >= 2 and history[-1]["mass_crossed"]:
            # the second half of the run (with two samples: from the first)
            h0, h1 = history[min(len(history) // 2, len(history) - 2)], history[-1]
            dt = h1["time"] - h0["time"]
            rates = {n: (h1["mass_crossed"][n] - h0["mass_crossed"][n]) / (rho0 * dt) for n in h1["mass_crossed"]}
        # the averaging window itself (the sample before the last `average` to the last): the
        # mass that crossed each port per unit time / rho0 [m^2/s]. Particles cross whole, so
        # over a short window this is quantised (at dx = 5e-5, Re = 1: ~10 particles per inlet
        # per sample); the fluid's mass and volume change are therefore least-squares slopes over
        # the second half of the run (mass accumulating or draining vs a measuring error)
        hw0, hw1 = history[max(0, len(history) - average - 1)], history[-1]
        dtw = hw1["time"] - hw0["time"]
        if dtw > 0 and hw1["mass_crossed"]:
            rates_window = {n: (hw1["mass_crossed"][n] - hw0["mass_crossed"][n]) / (rho0 * dtw)
                            for n in hw1["mass_crossed"]}
        half = history[len(history) // 2:]
        if len(half) >= 2:
            tt = np.array([h["time"] for h in half])
            fluid_mass_rate = float(np.polyfit(tt, [h["fluid_mass"] / rho0 for h in half], 1)[0])
            fluid_volume_rate = float(np.polyfit(tt, [h["fluid_volume"] for h in half], 1)[0])
        else:
            fluid_mass_rate = fluid_volume_rate = float("nan")
        values = list(q_sections.values())
        counts, n_fluid = self.counts, self.reference.get("n_fluid")
        return {
            "time": history[-1]["time"], "steps": history[-1]["steps"], "samples_taken": len(history),
            "steady": self.steady, "steady_since": self.steady_since,
            "sections": q_sections, "sections_interpolated": q_interp, "flow_rate": float(np.mean(values)),
            "section_spread": float(np.ptp(values) / max(abs(np.mean(values)), 1e-300)),
            "pressure": fits, "port_mass_rate": rates, "port_mass_rate_window": rates_window,
            "fluid_mass_rate": fluid_mass_rate, "fluid_volume_rate": fluid_volume_rate,
            "window": [hw0["time"], hw1["time"]], "port_flow_rate": q_ports, "counts": counts,
            "fluid_change": (counts["fluid"] / n_fluid - 1.0) if counts and n_fluid else float("nan"),
            "history": [{k: h[k] for k in ("time", "steps", "sections", "port_flux", "mass_crossed", "n_fluid",
                                           "fluid_mass", "fluid_volume")} for h in history],
        }
