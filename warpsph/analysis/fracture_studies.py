"""The paper's fracture studies (section 5): SPH flow rates, pressure gradients and outflow
splits beside the cubic law and its fracture-network counterpart. See docs/fracture_studies.md.

Commands (each writes ``DIR/<study>.json`` and ``DIR/<study>.csv``)::

    python -m warpsph.analysis.fracture_studies varying-aperture --out DIR --dx 2.5e-5 \
        --a 0 5e-5 1e-4 1.5e-4 --re 1 10 50 100 230
    python -m warpsph.analysis.fracture_studies intersections --out DIR --dx 2.5e-5 \
        --alpha 0 30 45 60 --re 1 10 50 100

What is compared with what (no comparison holds by construction):

* varying aperture, driven by the hydraulic gradient J (body force g J, open ends at p = 0):
  the SPH flow rate q (integrated over 5 cross-sections) is the answer; its mean velocity
  q / 0.75 mm is set beside the cubic law's g e^2 J / (12 nu) for the mean mechanical aperture
  e = 0.75 mm, and the hydraulic aperture e_h = (12 mu q / (rho g J))^(1/3) beside the
  mechanical one (and the local cubic law's (1/<e^-3>)^(-1/3)).
* intersections, driven by prescribed equal inflows at 'left' and 'down' (outlets at p = 0):
  the flow rates are given, so the comparison is on (i) the split between the outlets
  'right' and 'up' (SPH cross-section integrals vs the network model), (ii) the pressure
  gradient along each branch, as the hydraulic aperture it implies,
  e_h = (12 mu q_branch / |dp/ds|)^(1/3), vs the branch width, and (iii) the inlet pressures
  (the SPH fit extrapolated to the port vs the network's node pressure). The flow balance
  (sum of outflows vs sum of inflows, both measured on cross-sections) is to close within 1%
  (the rotated cases at Re 1 do not: the outlets drain the domain, docs/fracture_studies.md).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from ..errors import CapacityError, InstabilityError
from . import analytic, open_validation

STUDIES = ("varying-aperture", "intersections")


# --------------------------------------------------------------------------- measuring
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
    section (lateral position within it, widened by section["margin"] [m]), divided by the slab thickness (the slab's mean of
    the section flow rate; no kernel smoothing, so no wall-dummy velocities enter)."""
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
    segment) between 20% and 80% of the branch's walled length (info["walled_length"]) from the port; s [m] along the port's flow
    direction from the port segment; returns {port: {"gradient": G [Pa/m], "p_port": p at s=0}}.
    Channels: one fit {"channel": ...} over the middle 60% of the length along flow_axis (s = x).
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


def run_case(case, t_end: float | None = None, n_steps: int | None = None, samples: int = 20,
             steady_tol: float = 5e-3, average: int | None = None,
             slab_half_thickness: float = 2.0, device: str = "cpu", threads: int | None = None,
             log=None) -> dict:
    """Run a fracture case and measure it.

    Runs ``n_steps`` steps, or to ``t_end`` [s], in ``samples`` chunks; after each chunk the flow
    rate through every section of ``case.info["sections"]`` is measured (:func:`slab_flow_rate`,
    slabs 2 slab_half_thickness dx thick; also :func:`section_flow_rate`, reported as
    ``sections_interpolated``) and the pressure fitted (:func:`pressure_fits`); ``port_flow_rate``
    is the flow rate through each port from its layer particles
    (:func:`warpsph.analysis.open_validation.port_mass_fluxes` / rho0, averaged like the sections),
    ``port_mass_rate`` the mass that crossed each port over the second half of the samples / (rho0 time).
    With t_end, the run stops early (``steady``) once every section's flow rate averaged over
    the last max(3, samples/6) samples differs by less than ``steady_tol`` times the mean
    section flow rate from its average over as many samples before (after at least half of
    t_end; windows because single samples scatter by several per cent at coarse dx).
    ``port_mass_rate_window``: crossed mass over the averaging window / (rho0 time);
    ``fluid_mass_rate`` / ``fluid_volume_rate``: least-squares slopes of the fluid mass / rho0
    and volume [m^2/s] over the second half; ``history``: per sample the sections, layer
    fluxes, crossed mass, fluid count, mass and volume. The result averages the last ``average`` samples (default: a
    quarter of them, at least 3).
    """
    from ..simulation import Simulation

    if (t_end is None) == (n_steps is None):
        raise ValueError("give t_end or n_steps (one of them)")
    sim = Simulation(case, device=device, threads=threads)
    sections = case.info["sections"]
    slab = slab_half_thickness * case.params.numerics.dx
    history = []
    wall = time.perf_counter()
    steady = False
    try:
        for k in range(samples):
            if n_steps is not None:
                target = round(n_steps * (k + 1) / samples)
                while sim.steps < target:
                    sim.step()
                sim.check_finite()
            else:
                sim.advance_to(t_end * (k + 1) / samples)
            frame = sim.frame()
            volume = sim.model.mass.numpy().astype(np.float64) / frame["density"]
            q = {s["name"]: slab_flow_rate(frame, volume, s, slab) for s in sections}
            q_interp = {s["name"]: section_flow_rate(sim, s) for s in sections}
            fits = pressure_fits(frame, case)
            flux = open_validation.port_mass_fluxes(sim) if sim.boundaries else {}
            rho0 = case.params.fluid.density
            mass = sim.model.mass.numpy().astype(np.float64)
            fluid = frame["kind"] == 0
            history.append({"time": sim.time, "steps": sim.steps, "sections": q, "interpolated": q_interp,
                            "port_flux": {n: f / rho0 for n, f in flux.items()}, "pressure": fits,
                            "mass_crossed": sim.boundaries.mass_crossed_by_port() if sim.boundaries else {},
                            "n_fluid": int(np.count_nonzero(fluid)), "fluid_mass": float(mass[fluid].sum()),
                            "fluid_volume": float(volume[fluid].sum())})
            if log:
                log(f"  t = {sim.time:.4g} s, step {sim.steps}: q = "
                    + ", ".join(f"{n} {v:.4e}" for n, v in q.items()))
            win = max(3, samples // 6)
            if n_steps is None and len(history) >= 2 * win and sim.time > t_end / 2:
                # every section on its own (the mean over all of them is dominated by the
                # inlet sections, which carry the prescribed flow long before the outlet
                # branches settle), relative to the mean section flow rate
                names = list(history[-1]["sections"])
                m = np.array([[h["sections"][n] for n in names] for h in history[-2 * win:]])
                now, before = m[win:].mean(axis=0), m[:win].mean(axis=0)
                scale = np.mean(np.abs(now))
                if scale > 0 and np.max(np.abs(now - before)) < steady_tol * scale:
                    steady = True
                    break
        counts = sim.boundaries.counts() if sim.boundaries else {}
    finally:
        sim.close()
    average = max(3, samples // 4) if average is None else int(average)
    last = history[-average:]
    q_sections = {n: float(np.mean([h["sections"][n] for h in last])) for n in history[-1]["sections"]}
    q_interp = {n: float(np.mean([h["interpolated"][n] for h in last])) for n in history[-1]["sections"]}
    q_ports = {n: float(np.mean([h["port_flux"][n] for h in last])) for n in history[-1]["port_flux"]}
    fits = {}
    for n in history[-1]["pressure"]:
        fits[n] = {k: float(np.mean([h["pressure"][n][k] for h in last])) for k in ("gradient", "p_port")}
    rates, rates_window = {}, {}
    rho0 = case.params.fluid.density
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
    hw0 = history[max(0, len(history) - average - 1)]
    hw1 = history[-1]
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
    return {
        "time": sim.time, "steps": sim.steps, "wall_s": time.perf_counter() - wall, "steady": steady,
        "sections": q_sections, "sections_interpolated": q_interp, "flow_rate": float(np.mean(list(q_sections.values()))),
        "section_spread": float(np.ptp(list(q_sections.values())) / max(abs(np.mean(list(q_sections.values()))), 1e-300)),
        "pressure": fits, "port_mass_rate": rates, "port_mass_rate_window": rates_window,
        "fluid_mass_rate": fluid_mass_rate, "fluid_volume_rate": fluid_volume_rate,
        "window": [hw0["time"], hw1["time"]], "port_flow_rate": q_ports, "counts": counts,
        "fluid_change": (counts["fluid"] / case.info["n_fluid"] - 1.0) if counts else float("nan"),
        "history": [{"time": h["time"], "steps": h["steps"], "sections": h["sections"], "port_flux": h["port_flux"],
                     "mass_crossed": h["mass_crossed"], "n_fluid": h["n_fluid"], "fluid_mass": h["fluid_mass"],
                     "fluid_volume": h["fluid_volume"]} for h in history],
    }


def default_end_time(case) -> float:
    """Twice the start-up time of Poiseuille flow across the widest port (tol 1%): every
    branch has to settle, and the widest one takes longest (with the narrowest port, the
    rotated intersections' w cos(alpha) outlet, the 45 and 60 degree runs stopped at
    0.07 s and 0.06 s, in the middle of the start-up oscillation of the 0.5 mm branches)."""
    e = max(p["width"] for p in case.info["ports"])
    return 2.0 * analytic.steady_time("poiseuille", case.params.fluid.kinematic_viscosity, e, 1e-2)


# --------------------------------------------------------------------------- network model
def right_branch_aperture(width, alpha_deg=0.0) -> float:
    """Normal (effective) aperture [m] of the rotated right branch: w cos(alpha) (its walls
    leave the junction corners (w/2, -w/2) and (w/2, w/2) along (cos a, -sin a))."""
    return float(width * math.cos(math.radians(alpha_deg)))


def network_for_intersection(width, branch_length, inflows, rho=analytic.RHO_WATER, mu=analytic.MU_WATER,
                             g=analytic.G, alpha_deg=0.0):
    """The cubic-law counterpart of an intersection, inflows [m^2/s] at the inlet ends, p = 0
    at 'right' and 'up'.

    'left', 'down', 'up': aperture ``width``, length from the centre to the port
    (width/2 + branch_length). 'right' runs from the centre to the junction square's right side
    (node 'right_mouth', aperture ``width``, length width/2: branch 'right_junction') and then
    along the rotated branch (aperture width cos(alpha), its axial length branch_length:
    branch 'right'). alpha = 0 is the symmetric cross (equal split); with the e^3 conductance
    the rotated branch takes less as alpha grows."""
    h = 0.5 * width
    net = analytic.FractureNetwork(rho=rho, mu=mu, g=g)
    for arm in ("left", "down", "up"):
        net.add_branch(arm, "center", arm, width, h + branch_length)
    net.add_branch("right_junction", "center", "right_mouth", width, h)
    net.add_branch("right", "right_mouth", "right", right_branch_aperture(width, alpha_deg), branch_length)
    for arm, q in dict(inflows).items():
        net.set_inflow(arm, q)
    for arm in ("right", "up"):
        net.set_pressure(arm, 0.0)
    return net


# --------------------------------------------------------------------------- studies
def _cases():
    from ..cases import fracture
    return fracture


def varying_aperture_study(a_values=(0.0, 5e-5, 1e-4, 1.5e-4), reynolds=(1, 10, 50, 100, 230), dx=2.5e-5,
                           t_end=None, n_steps=None, samples=20, device="cpu", threads=None, log=print,
                           on_row=None, **case_kwargs) -> list[dict]:
    """Mean velocity vs Re beside the cubic law for the eq. 17 fracture at each amplitude a.

    For each target Re (of the cubic law at e = 0.75 mm: Re = v e / nu), the gradient
    J = 12 nu v / (g e^2) drives the flow as a body force; SPH gives q. Rows: see the module doc.
    A run that goes unstable (InstabilityError, CapacityError) gives a row with its ``error``
    and the study goes on; ``on_row(rows)`` is called after every row (the CLI rewrites the
    table there, so a stopped study keeps what it finished).
    """
    fracture = _cases()
    rows = []
    e = fracture.VA_APERTURE
    for a in a_values:
        for re in reynolds:
            nu = case_kwargs.get("kinematic_viscosity", analytic.MU_WATER / analytic.RHO_WATER)
            rho = case_kwargs.get("density", analytic.RHO_WATER)
            v_cl = re * nu / e
            gradient = 12.0 * nu * v_cl / (analytic.G * e * e)
            case = fracture.varying_aperture_case(a, gradient=gradient, dx=dx, **case_kwargs)
            if log:
                log(f"varying aperture a = {a:g} m, Re = {re:g}: J = {gradient:.4g}, "
                    f"{len(case.particles)} particles")
            r = _run_or_record(case, {"a": a, "dx": dx, "re_target": re, "gradient": gradient}, rows, on_row,
                               t_end=t_end, n_steps=n_steps, samples=samples, device=device, threads=threads, log=log)
            if r is None:
                continue
            q = r["flow_rate"]
            v = q / e
            e_h = analytic.hydraulic_aperture(q, gradient, rho, rho * nu) if q > 0 else float("nan")
            rows.append({
                "a": a, "dx": dx, "re_target": re, "gradient": gradient,
                "q_sph": q, "v_sph": v, "re_sph": analytic.reynolds_number(v, e, nu),
                "v_cubic_law": v_cl, "v_ratio": v / v_cl,
                "e_mechanical": case.info["mechanical_aperture"], "e_min": case.info["min_aperture"],
                "e_local_cubic_law": case.info["local_cubic_law_aperture"],
                "v_local_cubic_law": analytic.cubic_law_flow_rate(case.info["local_cubic_law_aperture"], gradient,
                                                                  rho, rho * nu) / e,
                "e_hydraulic": e_h, "e_h_over_e_mech": e_h / case.info["mechanical_aperture"],
                "q_ports_in": r["port_flow_rate"].get("left", float("nan")),
                "q_ports_out": r["port_flow_rate"].get("right", float("nan")),
                "section_spread": r["section_spread"], "fluid_change": r["fluid_change"], "dp_dx_sph": r["pressure"]["channel"]["gradient"],
                "steady": r["steady"], "time": r["time"], "steps": r["steps"], "wall_s": r["wall_s"],
            })
            _row_done(rows, on_row)
    return rows


#: a run that fails this way is recorded as a row with its error; the study goes on
RUN_FAILURES = (InstabilityError, CapacityError)


def _row_done(rows: list[dict], on_row) -> None:
    if on_row:
        on_row(rows)


def _run_or_record(case, keys: dict, rows: list[dict], on_row, *, t_end, n_steps, log, **run_kwargs):
    """run_case to ``t_end`` (default: default_end_time) or ``n_steps``; a run that fails with
    one of RUN_FAILURES is appended to ``rows`` as ``keys`` plus its ``error`` and gives None."""
    try:
        return run_case(case, t_end=(t_end or default_end_time(case)) if n_steps is None else None,
                        n_steps=n_steps, log=log, **run_kwargs)
    except RUN_FAILURES as exc:
        if log:
            log(f"  run failed ({type(exc).__name__}): {exc}")
        rows.append({**keys, "error": f"{type(exc).__name__}: {exc}"})
        _row_done(rows, on_row)
        return None


def intersection_study(alphas=(0.0, 30.0, 45.0, 60.0), reynolds=(1, 10, 50, 100), dx=2.5e-5, t_end=None,
                       n_steps=None, samples=20, device="cpu", threads=None, log=print, on_row=None,
                       **case_kwargs) -> list[dict]:
    """Outflow per branch, its share and the branch hydraulic apertures for the orthogonal
    (alpha = 0) and asymmetric intersections, beside the fracture-network model.

    Re = v_in w / nu of each inlet (w = 0.5 mm by default); both inlets at v_in. Failed runs
    and ``on_row`` as in :func:`varying_aperture_study`.
    """
    fracture = _cases()
    rows = []
    for alpha in alphas:
        for re in reynolds:
            width = case_kwargs.get("width", 0.5e-3)
            nu = case_kwargs.get("kinematic_viscosity", analytic.MU_WATER / analytic.RHO_WATER)
            rho = case_kwargs.get("density", analytic.RHO_WATER)
            mu = rho * nu
            v_in = re * nu / width
            if alpha == 0:
                case = fracture.orthogonal_intersection_case(v_in, dx=dx, **case_kwargs)
            else:
                case = fracture.asymmetric_intersection_case(alpha, v_in, dx=dx, **case_kwargs)
            if log:
                log(f"intersection alpha = {alpha:g}, Re = {re:g}: v_in = {v_in:.4g} m/s, "
                    f"{len(case.particles)} particles")
            r = _run_or_record(case, {"alpha_deg": float(alpha), "dx": dx, "re": re, "v_in": v_in}, rows, on_row,
                               t_end=t_end, n_steps=n_steps, samples=samples, device=device, threads=threads, log=log)
            if r is None:
                continue
            row = intersection_row(case, r, alpha, re, v_in, rho, mu)
            row["history"] = r["history"]          # JSON only (write_table leaves lists out of the CSV)
            rows.append(row)
            if log:
                log(f"  share right/up: SPH {row['share_right_sph']:.3f}/{row['share_up_sph']:.3f}, "
                    f"network {row['share_right_network']:.3f}/{row['share_up_network']:.3f}; "
                    f"balance {row['balance']:+.3f}")
            _row_done(rows, on_row)
    return rows


def intersection_row(case, r, alpha, re, v_in, rho, mu) -> dict:
    """One table row of the intersection study from a run_case result."""
    width, bl = case.info["width"], case.info["branch_length"]
    q = r["sections"]
    q_in = q["left"] + q["down"]
    q_out = q["right"] + q["up"]
    q_prescribed = v_in * width
    alpha = float(case.info.get("alpha_deg", alpha) or 0.0)
    e_b = {"left": width, "down": width, "up": width, "right": right_branch_aperture(width, alpha)}
    net = network_for_intersection(width, bl, {"left": q_prescribed, "down": q_prescribed}, rho, mu,
                                   alpha_deg=alpha).solve()
    shares_net = net.outflow_shares()
    row = {
        "alpha_deg": alpha, "dx": case.info["dx"], "re": re, "v_in": v_in, "q_in_prescribed": 2 * q_prescribed,
        "q_in_sph": q_in, "q_out_sph": q_out, "balance": (q_out - q_in) / q_in,
    }
    pm = r.get("port_flow_rate") or {}
    if pm:
        pin, pout = pm["left"] + pm["down"], pm["right"] + pm["up"]
        row.update(q_in_ports=pin, q_out_ports=pout, balance_ports=(pout - pin) / pin if pin else float("nan"),
                   share_right_ports=pm["right"] / pout if pout else float("nan"))
    pw = r.get("port_mass_rate_window") or {}
    if pw:
        # crossed mass over the averaging window: inlets ENTRY->FLUID, outlets FLUID->EXIT,
        # (out - in) / in (quantised: whole particles); the fluid's mass and volume slopes over
        # the second half of the run / in (negative: the domain drains)
        cin, cout = pw["left"] + pw["down"], pw["right"] + pw["up"]
        row.update(q_in_crossed=cin, q_out_crossed=cout,
                   balance_crossed=(cout - cin) / cin if cin else float("nan"),
                   fluid_mass_rate_rel=r["fluid_mass_rate"] / cin if cin else float("nan"),
                   fluid_volume_rate_rel=r["fluid_volume_rate"] / cin if cin else float("nan"))
    row["e_right"] = e_b["right"]
    for b in ("right", "up"):
        # mean velocity across the branch's normal aperture
        row[f"v_{b}_sph"] = q[b] / e_b[b]
        row[f"share_{b}_sph"] = q[b] / q_out
        row[f"share_{b}_network"] = shares_net[b]
        row[f"v_{b}_network"] = net.branch_outflow(b) / e_b[b]
    for b in ("left", "down", "right", "up"):
        grad = r["pressure"][b]["gradient"]
        row[f"dpds_{b}_sph"] = grad
        row[f"dpds_{b}_network"] = -12.0 * mu * abs(net.flow[b]) / e_b[b] ** 3
        row[f"e_h_{b}"] = (12.0 * mu * abs(q[b]) / abs(grad)) ** (1.0 / 3.0) if grad < 0 else float("nan")
    for b in ("left", "down"):
        row[f"p_{b}_sph"] = r["pressure"][b]["p_port"]
        row[f"p_{b}_network"] = net.pressure[b]
    row.update(fluid_change=r["fluid_change"], steady=r["steady"], time=r["time"], steps=r["steps"], wall_s=r["wall_s"])
    row["e_mechanical"] = width
    return row


# --------------------------------------------------------------------------- output
def write_table(rows: list[dict], out_dir, name: str, meta: dict | None = None) -> tuple[Path, Path]:
    """DIR/name.json ({"meta", "rows"}) and DIR/name.csv (one row per run)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    jpath, cpath = out / f"{name}.json", out / f"{name}.csv"
    jpath.write_text(json.dumps({"meta": meta or {}, "rows": rows}, indent=1, default=_plain))
    keys = list(dict.fromkeys(k for r in rows for k, v in r.items() if not isinstance(v, (list, dict))))
    with cpath.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: _plain(r.get(k, "")) for k in keys if not isinstance(r.get(k), (list, dict))})
    return jpath, cpath


def plot_study(rows: list[dict], study: str, out_dir) -> list[Path]:
    """PNG figures of a study beside its tables: mean velocity against Re with the cubic law
    (varying aperture: one series per a, the paper's Fig. 4/6 reading; intersections: each
    outflow branch beside the network model, Figs. 6 and 9)."""
    from ..io import plots

    rows = [r for r in rows if "error" not in r]  # failed runs have no values to plot
    out = Path(out_dir)
    written = []
    if study == "varying-aperture":
        # x: the Re of the driving (the cubic law's at the gradient); against the SPH run's own
        # Re = v e / nu every point would lie on v = Re nu / e by definition
        series = [{"re": r["re_target"], "mean_velocity_sph": r["v_sph"], "mean_velocity_cubic_law": r["v_cubic_law"],
                   "label": f"a = {r['a'] * 1e3:g} mm"} for r in rows]
        path = out / "varying_aperture_mean_velocity.png"
        plots.plot_mean_velocity_vs_re(path, series, title="varying aperture (eq. 17): SPH vs cubic law",
                                       xlabel="Re of the driving gradient (cubic law)", logx=True, logy=True)
        written.append(path)
    else:
        for alpha in sorted({r["alpha_deg"] for r in rows}):
            sel = [r for r in rows if r["alpha_deg"] == alpha]
            series = [{"re": r["re"], "mean_velocity_sph": r[f"v_{b}_sph"],
                       "mean_velocity_cubic_law": r[f"v_{b}_network"], "label": f"{b} branch"}
                      for r in sel for b in ("right", "up")]
            path = out / f"intersection_{alpha:g}deg_mean_velocity.png"
            plots.plot_mean_velocity_vs_re(path, series, title=f"intersection, alpha = {alpha:g} deg: SPH vs network",
                                           logx=True, logy=True)
            written.append(path)
    return written


def _plain(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    return v


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m warpsph.analysis.fracture_studies", description=__doc__.split("\n\n")[0])
    ap.add_argument("study", choices=STUDIES)
    ap.add_argument("--out", required=True, help="output folder (STUDY.json, STUDY.csv)")
    ap.add_argument("--dx", type=float, default=2.5e-5, help="particle spacing [m] (paper: 2.5e-5)")
    ap.add_argument("--re", type=float, nargs="+", help="Reynolds numbers")
    ap.add_argument("--a", type=float, nargs="+", default=[0.0, 5e-5, 1e-4, 1.5e-4], help="amplitudes a [m]")
    ap.add_argument("--alpha", type=float, nargs="+", default=[0.0, 30.0, 45.0, 60.0], help="angles [deg]")
    ap.add_argument("--t-end", type=float, help="simulated time [s] (default: 2x the start-up time)")
    ap.add_argument("--steps", type=int, help="run this many steps instead of to --t-end")
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--scheme", default="default")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--threads", type=int)
    ap.add_argument("--plot", action="store_true", help="also write the mean-velocity figures (PNG)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    name = "varying_aperture" if args.study == "varying-aperture" else "intersections"

    def meta(complete: bool) -> dict:
        return {"study": args.study, "argv": sys.argv if argv is None else list(argv),
                "wall_s": time.perf_counter() - t0, "dx": args.dx, "scheme": args.scheme, "device": args.device,
                "complete": complete}

    common = dict(dx=args.dx, t_end=args.t_end, n_steps=args.steps, samples=args.samples, device=args.device,
                  threads=args.threads, scheme=args.scheme,
                  on_row=lambda rows: write_table(rows, args.out, name, meta(False)))
    if args.study == "varying-aperture":
        rows = varying_aperture_study(args.a, args.re or [1, 10, 50, 100, 230], **common)
    else:
        rows = intersection_study(args.alpha, args.re or [1, 10, 50, 100], **common)
    j, c = write_table(rows, args.out, name, meta(True))
    print(f"wrote {j} and {c}")
    if args.plot:
        for path in plot_study(rows, args.study, args.out):
            print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
