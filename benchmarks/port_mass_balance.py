"""Mass balance of the open boundaries in a non-parallel flow, and where its leak came from.

1. The eq. 17 fracture (a = 0.1 mm, gradient 3e-3, body force, both ports from the fluid at
   p = 0), open, with and without the volume correction (``OpenBoundaries.volume_correction``,
   kernels/open_volume.py): the mass flow rates in and out (least-squares slopes of the crossed
   mass over the second half), the mean layer fluxes, the five sections' flow rates (from the
   particles in a slab 4 dx thick) and the fluid's mass change.
2. One wavelength of the same fracture, periodic in x (no ports, so no particle can leave):
   the mean density of the fluid over time. It should stay where it starts; its drift is the
   continuity equation's bias, which the ports of case 1 turned into an outflow excess.
3. The orthogonal and 45-degree intersections (velocity inlets, p = 0 outlets) at Re 1 and 10
   (Re = v w / nu on the branch width), with and without the correction: the mass flow rate
   through the four cross-sections (sum m u / rho0 over the particles in a slab 4 dx thick,
   so that the fluid's compression, ~1 % between inlets and outlets by design of c0, does not
   enter) averaged over the second half (``--intersection-samples``, default 400 over the run:
   a slab holds ~4 rows, and a row entering or leaving it moves one sample by ~25 %, so 20
   samples scattered the balance by +-1 %), their balance, and the slope of the mass in the
   domain (each particle weighted by how far it is across a port; crossed mass is no measure
   here: the entry rows cross ten particles at a time).

    python benchmarks/port_mass_balance.py                       # everything, ~20 min on 2 cores
    python benchmarks/port_mass_balance.py --parts wavy --across 10 --end-time 1.2 --no-record
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import append_results  # noqa: E402

AMPLITUDE = 1.0e-4
GRADIENT = 3.0e-3


def open_run(n_across: int, correction: bool, end_time: float, samples: int = 40) -> dict:
    from warpsph.cases import varying_aperture_case
    from warpsph.kinds import FLUID
    from warpsph.runner.flow_monitor import port_mass_fluxes, slab_flow_rate
    from warpsph.simulation import Simulation

    case = varying_aperture_case(a=AMPLITUDE, gradient=GRADIENT, n_across=n_across)
    case.open_boundaries.volume_correction = correction
    rho0, dx = case.params.fluid.density, case.params.numerics.dx
    t0 = time.perf_counter()
    sim = Simulation(case, threads=2)
    try:
        rt = sim.boundaries

        def fluid_mass():
            return float(sim.model.mass.numpy()[sim.state.kind.numpy() == FLUID].astype(np.float64).sum())

        m0 = fluid_mass()
        rows = []
        for k in range(1, samples + 1):
            sim.advance_to(end_time * k / samples)
            frame = sim.frame()
            volume = sim.model.mass.numpy().astype(np.float64) / frame["density"]
            rows.append({"t": sim.time, "crossed": rt.mass_crossed_by_port(), "layers": port_mass_fluxes(sim),
                         "sections": [slab_flow_rate(frame, volume, s, 2 * dx) for s in case.info["sections"]],
                         "mass": fluid_mass()})
    finally:
        sim.close()
    half = rows[samples // 2 - 1:]
    t = np.array([r["t"] for r in half])
    rate = {p: float(np.polyfit(t, [r["crossed"][p] for r in half], 1)[0]) / rho0 for p in ("left", "right")}
    layers = {p: float(np.mean([r["layers"][p] for r in half[1:]])) / rho0 for p in ("left", "right")}
    sections = np.mean([r["sections"] for r in half[1:]], axis=0)
    return {"across": n_across, "correction": correction, "rate_in": rate["left"], "rate_out": rate["right"],
            "layer_in": layers["left"], "layer_out": layers["right"], "sections": sections.tolist(),
            "mass_change": rows[-1]["mass"] / m0 - 1.0, "steps": sim.steps, "wall": time.perf_counter() - t0}


def periodic_run(n_across: int, end_time: float, samples: int = 20) -> dict:
    """One wavelength (1 mm) periodic in x: the fluid and walls of the open case's first
    wavelength, no ports (n_across must make 1 mm a whole number of dx: 12, 15, 24, ...)."""
    from warpsph.builder import ParticleArrays
    from warpsph.case import Case
    from warpsph.cases import varying_aperture_case
    from warpsph.kinds import FLUID, WALL
    from warpsph.resolved import resolve
    from warpsph.simulation import Simulation

    length = 1.0e-3
    base = varying_aperture_case(a=AMPLITUDE, gradient=GRADIENT, n_across=n_across, length=length)
    dx = base.params.numerics.dx
    if abs(length / dx - round(length / dx)) > 1e-6:
        raise SystemExit(f"--periodic-across {n_across}: 1 mm is not a whole number of dx = {dx:.4g} m")
    p = base.particles
    x = p.position[:, 0]
    keep = ((p.kind == FLUID) | (p.kind == WALL)) & (x >= 0.0) & (x < length)
    particles = ParticleArrays(position=p.position[keep], kind=p.kind[keep], volume=np.asarray(p.volume)[keep])
    pr = base.params
    params = resolve(pr.fluid, pr.numerics, pr.scales, body_force=pr.body_force, periodic_x=(0.0, length))
    lo, hi = base.extent
    case = Case(name="eq17-wavelength-periodic", particles=particles, params=params,
                extent=(np.array([0.0, lo[1], 0.0]), np.array([length, hi[1], 0.0])))
    t0 = time.perf_counter()
    sim = Simulation(case, threads=2)
    try:
        fluid = sim.state.kind.numpy() == FLUID
        rows = []
        for k in range(1, samples + 1):
            # step() rather than advance_to(): its guard bounds the fluid by the case's extent,
            # which a particle crosses for a moment before it is wrapped into the periodic box
            t_next = end_time * k / samples
            while sim.time < t_next * (1.0 - 1e-12):
                sim.step(t_next - sim.time)
            rows.append((sim.time, float(sim.state.drho.numpy()[fluid].astype(np.float64).mean())))
    finally:
        sim.close()
    t, d = np.array(rows).T
    late = t >= 0.25 * end_time
    return {"across": n_across, "fluid": int(fluid.sum()), "drho_end": float(d[-1]),
            "drift_per_s": float(np.polyfit(t[late], d[late], 1)[0]) / pr.fluid.density,
            "history": rows, "wall": time.perf_counter() - t0}


def intersection_run(which: str, reynolds: float, n_across: int, correction: bool, end_factor: float,
                     samples: int = 40, inflow_ramp_time: float = 0.0, threads: int = 2) -> dict:
    """One intersection run: see the module docstring (3); ``inflow_ramp_time``: the cases' ramp [s]."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    import reference as R
    from warpsph import exact
    from warpsph.cases import asymmetric_intersection_case, orthogonal_intersection_case
    from warpsph.kinds import ENTRY, EXIT, FLUID
    from warpsph.runner.flow_monitor import default_end_time, slab_flow_rate
    from warpsph.simulation import Simulation

    width = 0.5e-3
    v = reynolds * exact.MU_WATER / exact.RHO_WATER / width
    kw = dict(inlet_velocity=v, width=width, n_across=n_across, inflow_ramp_time=inflow_ramp_time)
    case = (orthogonal_intersection_case(**kw) if which == "orthogonal" else asymmetric_intersection_case(45.0, **kw))
    case.open_boundaries.volume_correction = correction
    rho0, dx = case.params.fluid.density, case.params.numerics.dx
    end_time = end_factor * default_end_time(case)
    t0 = time.perf_counter()
    sim = Simulation(case, threads=threads)
    try:
        rt = sim.boundaries
        ports = rt.spec.ports
        depths = {p.name: rt.spec.depth(p) for p in ports}
        for p in ports:
            p.depth = depths[p.name]

        def domain_mass():
            kind, x = sim.state.kind.numpy(), sim.state.x.numpy().astype(np.float64)
            sel = (kind == FLUID) | (kind == ENTRY) | (kind == EXIT)
            return float(np.sum(R.port_volume_weight(x[sel], ports, dx) * sim.model.mass.numpy()[sel]))

        m0 = domain_mass()
        rows = []
        for k in range(1, samples + 1):
            sim.advance_to(end_time * k / samples)
            frame = sim.frame()
            volume = sim.model.mass.numpy().astype(np.float64) / rho0
            rows.append({"t": sim.time, "mass": domain_mass() / m0 - 1.0,
                         "q": {s["name"]: slab_flow_rate(frame, volume, s, 2 * dx) for s in case.info["sections"]}})
    finally:
        sim.close()
    half = rows[samples // 2:]
    q = {n: float(np.mean([r["q"][n] for r in half])) for n in half[0]["q"]}
    kinds = {p.name: p.kind for p in ports}
    q_in = sum(q[n] for n in q if kinds[n] == "inlet")
    q_out = sum(q[n] for n in q if kinds[n] == "outlet")
    slope = float(np.polyfit([r["t"] for r in half], [r["mass"] for r in half], 1)[0])
    return {"case": which, "re": reynolds, "across": n_across, "correction": correction, "sections": q,
            "balance": (q_in - q_out) / q_in, "mass_slope": slope, "mass_end": rows[-1]["mass"],
            "end_time": end_time, "steps": sim.steps, "wall": time.perf_counter() - t0}


def main(argv=None) -> int:
    import warpsph  # noqa: F401  (quiet Warp)

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--across", type=int, nargs="+", default=[10, 12], help="open case resolutions")
    ap.add_argument("--periodic-across", type=int, nargs="+", default=[12, 24])
    ap.add_argument("--end-time", type=float, default=2.4, help="open runs [s]")
    ap.add_argument("--periodic-end-time", type=float, default=0.8)
    ap.add_argument("--parts", nargs="+", default=["wavy", "periodic", "intersections"],
                    choices=["wavy", "periodic", "intersections"])
    ap.add_argument("--intersections", nargs="+", default=["orthogonal", "45"], choices=["orthogonal", "45"])
    ap.add_argument("--reynolds", type=float, nargs="+", default=[1.0, 10.0])
    ap.add_argument("--intersection-across", type=int, default=10)
    ap.add_argument("--intersection-samples", type=int, default=400,
                    help="intersection runs: samples over the run (the second half's are averaged)")
    ap.add_argument("--volume-correction", choices=["both", "on", "off"], default="both",
                    help="intersection runs: with and/or without OpenBoundaries.volume_correction")
    ap.add_argument("--end-factor", type=float, default=3.0,
                    help="intersection runs: this many times the runner's default end time")
    ap.add_argument("--inflow-ramp-time", type=float, default=0.0,
                    help="intersection runs: the inlet velocities rise from zero over this time [s] (0: at once)")
    ap.add_argument("--threads", type=int, default=2, help="intersection runs: threads per run")
    ap.add_argument("--no-record", action="store_true", help="print only; do not append to results.md")
    args = ap.parse_args(argv)

    lines = ["| across | volume correction | in [mm^2/s] | out [mm^2/s] | in / out | layer in | layer out | "
             "sections (x = 0.5 ... 2.5 mm) | spread | fluid mass change | steps | wall s |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    sections = []
    if "wavy" in args.parts:
        for n in args.across:
            for correction in (False, True):
                r = open_run(n, correction, args.end_time)
                s = np.array(r["sections"])
                lines.append(f"| {n} | {'on' if correction else 'off'} | {r['rate_in'] * 1e6:.4f} | "
                             f"{r['rate_out'] * 1e6:.4f} | {r['rate_in'] / r['rate_out']:.4f} | {r['layer_in'] * 1e6:.4f} | "
                             f"{r['layer_out'] * 1e6:.4f} | {' '.join(f'{q * 1e6:.3f}' for q in s)} | "
                             f"{np.ptp(s) / s.mean():.1%} | {r['mass_change']:+.2%} | {r['steps']} | {r['wall']:.0f} |")
                print(lines[-1], flush=True)
        sections.append(f"Eq. 17 fracture, a = {AMPLITUDE * 1e3:g} mm, gradient {GRADIENT:g}, body force, both ports "
                        f"from the fluid at p = 0, to {args.end_time:g} s; in/out: least-squares slopes of the crossed "
                        f"mass over the second half / rho0; layer fluxes and sections: means over the second half's "
                        f"samples; the fluid's (FLUID) mass change at the end:\n\n" + "\n".join(lines))
    if "periodic" in args.parts:
        plines = ["| across | fluid particles | mean drho at the end [kg/m^3] | drift of the mean density [1/s] | wall s |",
                  "|---|---|---|---|---|"]
        for n in args.periodic_across:
            r = periodic_run(n, args.periodic_end_time)
            plines.append(f"| {n} | {r['fluid']} | {r['drho_end']:+.3f} | {r['drift_per_s']:+.2%} | {r['wall']:.0f} |")
            print(plines[-1], flush=True)
        sections.append(f"One wavelength of it, periodic in x (no ports: nothing can leave), to "
                        f"{args.periodic_end_time:g} s; a drift of the fluid's mean density is the continuity "
                        f"equation's bias (slope over the last three quarters):\n\n" + "\n".join(plines))
    if "intersections" in args.parts:
        xlines = ["| intersection | Re | across | volume correction | end [s] | inlet sections [mm^2/s] | "
                  "outlet sections [mm^2/s] | (in - out) / in | domain mass slope [1/s] | mass at the end | steps | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for which in args.intersections:
            name = "orthogonal" if which == "orthogonal" else "45"
            for re_ in args.reynolds:
                for correction in {"both": (False, True), "on": (True,), "off": (False,)}[args.volume_correction]:
                    r = intersection_run(name, re_, args.intersection_across, correction, args.end_factor,
                                         args.intersection_samples, args.inflow_ramp_time, args.threads)
                    q = r["sections"]
                    xlines.append(f"| {name} | {re_:g} | {r['across']} | {'on' if correction else 'off'} | "
                                  f"{r['end_time']:.3f} | {q['left'] * 1e6:.4f}, {q['down'] * 1e6:.4f} | "
                                  f"{q['right'] * 1e6:.4f}, {q['up'] * 1e6:.4f} | {r['balance']:+.2%} | "
                                  f"{r['mass_slope']:+.3%} | {r['mass_end']:+.2%} | {r['steps']} | {r['wall']:.0f} |")
                    print(xlines[-1], flush=True)
        sections.append("Intersections, velocity inlets (Poiseuille profile), p = 0 outlets; sections: mass flow "
                        f"rate / rho0 through each branch's cross-section, mean over the second half's "
                        f"{args.intersection_samples // 2} samples; inlet velocities ramped from zero over "
                        f"{args.inflow_ramp_time:g} s (0: switched on at once); "
                        "domain mass: particles weighted by how far they are across a port, slope over the second "
                        "half and value at the end, relative to the start:\n\n" + "\n".join(xlines))
    body = "(`python benchmarks/port_mass_balance.py " + " ".join(argv if argv is not None else sys.argv[1:]) + \
        "`)\n\n" + "\n\n".join(sections)
    print(body)
    if not args.no_record:
        append_results("Open boundaries: mass balance in a non-parallel flow", body)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
