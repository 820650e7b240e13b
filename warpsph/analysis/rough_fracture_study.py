"""The rough-fracture study (issue 15): for self-affine fractures (H = 0.8, sigma_e / <e> = 0.1,
0.2, 0.3, two seeds each) at Reynolds numbers from ~0.1 to ~20, the SPH hydraulic aperture
e_h / <e> beside the Reynolds equation's and Zimmerman-Bodvarsson's, the Forchheimer
coefficients of -grad p = A q + B q^2, and the Re at which the non-linear part reaches 10 %.

    python -m warpsph.analysis.rough_fracture_study --out benchmarks/studies/rough_fracture
    python -m warpsph.analysis.rough_fracture_study --quick --out /tmp/rough   # a small smoke run

What is compared with what: the body force F drives the flow (the equivalent pressure gradient
-grad p = rho F); SPH gives q = (1 / (Lx Ly)) sum_fluid V u_x, the flow rate per unit width,
once it is steady (it moves by less than ``rel_tol`` over <e>^2 / (pi^2 nu)), so
e_h = (12 mu q / (rho F))^(1/3) is the answer. The Reynolds equation is solved on the same
aperture field (the column grid as used, after the contact treatment). Re = q / nu.

Each point is one call of :func:`study_point` (a plain dict in, a row out: what a study engine
calls). Points of one fracture run in ascending Re, each starting from the previous one's
steady state (positions, velocities and the pressure scaled by the ratio of the body forces, and the body
force chosen from its permeability, so that the Re reached is near the target; the first
from the local cubic law's field at the Reynolds equation's body force), which removes most
of the start-up; the result does not depend on it (the run goes on until q is steady). The table is rewritten after every
point, so a stopped study keeps what it finished, and each fracture's last steady state is kept
beside it (``OUT/states/``), so that ``--resume`` continues a fracture as the uninterrupted run
would have. Each row states its resolution.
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

from .. import exact, schemes
from ..cases import rough_fracture
from ..errors import CapacityError, InstabilityError
from ..io.files import atomic_path, write_json_atomic
from ..kernels.smoothing import SUPPORT_FACTOR
from ..simulation import Simulation
from .flow3d import flow_rate, neighbour_counts, run_to_steady
from .rough_fracture_fits import convergence, forchheimer
from .rough_fracture_states import (DEFAULT_ACROSS, DEFAULT_SCHEME, fracture_key, load_state, save_state,
                                    scheme_of, state_path)

DEFAULTS = {"hurst": 0.8, "mean_aperture": 2.0e-4, "length": 0.8e-3, "n_across": DEFAULT_ACROSS,
            "rel_tol": 1.0e-3, "max_windows": 20.0, "surface_cells": 128, "scheme": DEFAULT_SCHEME}
#: the sound speed of a continued point takes V = this times the fastest fluid speed of the
#: previous steady state, scaled by the ratio of the body forces
SPEED_MARGIN = 1.3
#: a point started from its fracture's fit takes V = this times the Reynolds field's peak scaled
#: by the fit's flow ratio: that peak fell 1.25 / 1.32 times below the SPH's in the start-up of
#: sigma 0.2 / 0.3 at Re 20 (10 across), whose runs then passed the density guard at Mach 0.13
START_SPEED_FACTOR = 2.0


def driving_from_rows(earlier: list[dict], reynolds: float) -> tuple[float, float] | None:
    """(body force, expected q / q_Reynolds) for Re = ``reynolds`` from a fracture's measured
    rows (``earlier``: its steady rows at this resolution): with two or more, the Forchheimer fit
    -grad p = A q + B q^2 at q = Re nu (its linear part alone where B <= 0); with one, that
    row's permeability. None without rows. The Reynolds equation's q is linear in the force."""
    rows = sorted((r for r in earlier if not r.get("error") and r.get("steady") and r.get("q_sph", 0) > 0),
                  key=lambda r: r["re_sph"])
    if not rows:
        return None
    top = rows[-1]
    nu = top["q_sph"] / top["re_sph"]
    rho = top["minus_grad_p"] / top["body_force"]
    q = reynolds * nu
    fits = [f for f in forchheimer(rows) if f["points"] == len(rows)]
    if fits and fits[0]["A"] > 0:
        force = (fits[0]["A"] * q + max(fits[0]["B"], 0.0) * q * q) / rho
    else:
        force = top["body_force"] * reynolds / top["re_sph"]
    q_reynolds = top["q_sph"] / top["q_over_q_reynolds"] * force / top["body_force"]
    return force, q / q_reynolds


def _case(point: dict, start: dict | None, earlier: list[dict] | None = None):
    """The point's case: continuing from ``start``, driven by the body force that the previous
    steady state's permeability says gives the target Re (F_prev Re / Re_prev); else, with
    ``earlier`` rows of the fracture, from the local cubic law's field scaled to the flow their
    fit predicts (:func:`driving_from_rows`); else by the Reynolds equation. The reported Re is
    the measured one either way."""
    p = {**DEFAULTS, **point}
    kwargs = {k: p[k] for k in ("n_across", "mean_aperture", "relative_std", "hurst", "length", "seed",
                                "surface_cells", "scheme")}
    for key in ("mismatch_wavelength", "cutoff_wavelength", "kernel", "h_factor", "density_diffusion", "wall_velocity"):
        if p.get(key) is not None:
            kwargs[key] = p[key]
    if start is None:
        guess = driving_from_rows(earlier or [], p["reynolds"])
        if guess is None:
            return rough_fracture(reynolds=p["reynolds"], initial_flow="reynolds", **kwargs), p
        force, ratio = guess
        case = rough_fracture(body_force=force, initial_flow="reynolds", expected_flow_ratio=ratio, **kwargs)
        speed = START_SPEED_FACTOR * case.params.scales.velocity
        return rough_fracture(body_force=force, initial_flow="reynolds", expected_flow_ratio=ratio,
                              velocity_scale=speed, **kwargs), p
    force = start["body_force"] * p["reynolds"] / start["re_sph"]
    speed = max(SPEED_MARGIN * start["speed_max"] * force / start["body_force"], pressure_speed(start, force))
    return rough_fracture(body_force=force, velocity_scale=speed, **kwargs), p


def pressure_speed(start: dict, force: float) -> float:
    """The speed V [m/s] whose sound speed (c0^2 = V^2 / delta) holds the pressure of ``start``,
    scaled to ``force`` as :func:`take_state` scales it, within the density variation delta:
    V^2 = max |p| / rho0. Going down in Re the speed falls with the force but that pressure only
    as fast, so a sound speed from the speed alone lets the density deviate by the ratio (a
    point continued from Re 8.7 to 2.6 failed the 5 % guard at its 107th step)."""
    rho0 = start.get("density", exact.RHO_WATER)      # states saved before it was kept: the study's water
    p_max = start["bulk_modulus"] / rho0 * float(np.max(np.abs(start["drho"]))) * force / start["body_force"]
    return math.sqrt(p_max / rho0)


def take_state(sim, start: dict) -> None:
    """Continue from ``start`` (:func:`study_point`'s ``state``, same fracture and resolution): the
    positions, and the velocities and pressures times the ratio of this body force to its."""
    scale = sim.params.body_force[0] / start["body_force"]
    s = sim.state
    for name, values in (("x", start["x"]), ("v", start["v"] * scale),
                         ("drho", start["drho"] * scale * start["bulk_modulus"] / sim.params.bulk_modulus)):
        target = getattr(s, name)
        target.assign(values.astype(target.numpy().dtype))
    for name in ("x", "v", "drho"):
        getattr(s, name + "_saved").assign(getattr(s, name))
    sim.solver.update_pressure()
    sim.solver.request_rebuild()


def study_point(point: dict, start: dict | None = None, threads: int | None = None, log=None,
                earlier: list[dict] | None = None) -> tuple[dict, dict]:
    """One study point: ``point`` = {"relative_std", "seed", "reynolds"} (+ the DEFAULTS' keys);
    ``start``: the state of an earlier point of the same fracture to continue from; ``earlier``:
    without one, that fracture's rows, whose fit picks the driving. Returns (row, state) -- the
    row of the table and the state a next point can start from."""
    if start is not None and fracture_key(start["point"]) != fracture_key(point):
        start = None
    earlier = [r for r in (earlier or []) if fracture_key(r) == fracture_key(point)]
    case, p = _case(point, start, earlier)
    info = case.info
    sim = Simulation(case, threads=threads)
    try:
        if start is not None:
            take_state(sim, start)
        nu, rho, e_mean = info["kinematic_viscosity"], info["density"], info["mean_aperture"]
        area = info["length"] * info["width"]
        window = e_mean**2 / (math.pi**2 * nu)
        t0 = time.perf_counter()
        run = run_to_steady(sim, lambda s: flow_rate(s) / info["width"], window, rel_tol=p["rel_tol"],
                            max_time=p["max_windows"] * window, log=log)
        wall = time.perf_counter() - t0
        q = run["value"]
        force = info["body_force"]
        e_h = (12.0 * nu * q / force) ** (1.0 / 3.0) if q > 0 else float("nan")
        row = {
            "relative_std": p["relative_std"], "seed": p["seed"], "hurst": p["hurst"], "reynolds_target": p["reynolds"],
            "n_across": p["n_across"], "scheme": p["scheme"], "dx": info["dx"], "kernel": case.params.numerics.kernel,
            "particles": sim.n_particles, "fluid": info["n_fluid"], "length": info["length"], "width": info["width"],
            "mean_aperture": e_mean, "relative_std_as_used": info["relative_std_as_used"],
            "contact_area_fraction": info["contact_area_fraction"], "body_force": force,
            "minus_grad_p": rho * force, "q_sph": q, "re_sph": q / nu, "e_h_sph": e_h, "e_h_sph_over_mean": e_h / e_mean,
            "e_h_reynolds_over_mean": info["reynolds_hydraulic_aperture"] / e_mean,
            "e_h_reynolds_surface_grid_over_mean": info["reynolds_hydraulic_aperture_surface_grid"] / e_mean,
            "e_h_zb_over_mean": info["zimmerman_bodvarsson_aperture"] / e_mean,
            "q_reynolds": info["reynolds_flow_rate"], "q_over_q_reynolds": q / info["reynolds_flow_rate"],
            "steady": run["steady"], "time": sim.time, "steps": sim.steps, "wall_s": wall,
            "particle_steps_per_s": sim.n_particles * sim.steps / max(run["compute_time_s"], 1e-12),
            "sound_speed": sim.params.sound_speed, "dt": sim.solver.last_dt,
            "start": "continued" if start is not None else ("fit of earlier rows" if earlier else "reynolds"),
            "neighbours_mean": neighbour_counts(sim)["fluid_mean"], "continued": start is not None,
            "volume_check": float(np.sum(case.particles.volume[case.particles.kind == 0]) / (area * e_mean)),
            "error": "",
        }
        s = sim.state
        v = s.v.numpy()
        state = {"x": s.x.numpy().copy(), "v": v.copy(), "drho": s.drho.numpy().copy(), "point": dict(point),
                 "body_force": force, "bulk_modulus": sim.params.bulk_modulus, "re_sph": q / nu,
                 "density": sim.params.fluid.density,
                 "speed_max": float(np.linalg.norm(v[s.kind.numpy() == 0], axis=1).max())}
        return row, state
    finally:
        sim.close()


def tables(rows: list[dict]) -> dict:
    """The study's result: its rows with the fits and resolution pairs computed from them."""
    return {"rows": rows, "forchheimer": forchheimer(rows), "convergence": convergence(rows)}


def write_tables(rows: list[dict], out_dir: Path, stem: str = "rough_fracture") -> dict:
    out_dir.mkdir(parents=True, exist_ok=True)
    result = tables(rows)
    write_json_atomic(out_dir / f"{stem}.json", result)
    if rows:
        keys = list(dict.fromkeys(k for r in rows for k in r))
        with atomic_path(out_dir / f"{stem}.csv") as tmp, open(tmp, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    return result


def markdown_tables(result: dict) -> str:
    """The study's rows, Forchheimer fits and resolution pairs as Markdown (docs/rough_fractures.md)."""
    lines = ["| sigma/<e> | seed | across | scheme | particles | Re target | Re | e_h/<e> SPH | Reynolds eq. | ZB | "
             "q / q_Reynolds | steady | steps | wall s |", "|" + "---|" * 14]
    for r in sorted(result["rows"], key=lambda r: (fracture_key(r), r["reynolds_target"])):
        scheme = scheme_of(r)
        if r.get("error"):
            lines.append(f"| {r['relative_std']:g} | {r['seed']} | {r['n_across']} | {scheme} | | "
                         f"{r['reynolds_target']:g} | {r['error']} | | | | | | | |")
            continue
        lines.append(f"| {r['relative_std']:g} | {r['seed']} | {r['n_across']} | {scheme} | {r['particles']} | "
                     f"{r['reynolds_target']:g} | {r['re_sph']:.3g} | {r['e_h_sph_over_mean']:.4f} | "
                     f"{r['e_h_reynolds_over_mean']:.4f} | {r['e_h_zb_over_mean']:.4f} | {r['q_over_q_reynolds']:.4f} | "
                     f"{r['steady']} | {r['steps']} | {r['wall_s']:.0f} |")
    lines += ["", "| sigma/<e> | seed | across | scheme | points | Re range | e_h/<e> of A | "
              "Re at 10 % non-linear, fit | extrapolated | Re at 10 %, measured |", "|" + "---|" * 10]
    for f in result["forchheimer"]:
        measured = f.get("re_nonlinear_10pct_measured")
        measured = f"{measured:.3g}" if measured is not None else f"> {f['re_range'][1]:.3g}"
        lines.append(f"| {f['relative_std']:g} | {f['seed']} | {f['n_across']} | {scheme_of(f)} | {f['points']} | "
                     f"{f['re_range'][0]:.3g}-{f['re_range'][1]:.3g} | {f['e_h_linear_over_mean']:.4f} | "
                     f"{f['re_nonlinear_10pct']:.3g} | {f['extrapolated']} | {measured} |")
    lines += ["", "| sigma/<e> | seed | Re target | scheme | across | particles (fine) | e_h change |",
              "|" + "---|" * 7]
    for c in result["convergence"]:
        lines.append(f"| {c['relative_std']:g} | {c['seed']} | {c['reynolds_target']:g} | "
                     f"{scheme_of(c)} | {c['coarse']} -> "
                     f"{c['fine']} | {c['particles_fine']} | {c['e_h_change']:+.2%} |")
    return "\n".join(lines)


def run_study(points: list[dict], out_dir, threads: int | None = None, log=print, stem: str = "rough_fracture",
              rows: list[dict] | None = None) -> dict:
    """Every point in turn (a fracture's points in ascending Re, continued); the tables after each.
    ``rows``: rows of an earlier (stopped) run of the same study: all are kept; the points of
    its steady ones are skipped, the others run again and their new row replaces the old."""
    out_dir = Path(out_dir)
    rows = list(rows or [])
    done = {(fracture_key(r), r["reynolds_target"]) for r in rows if not r.get("error") and r.get("steady")}
    # cheapest first (a point's "order", default its Re): the low-Re rows, what matters most, before
    # the others; each fracture continues from its own last state
    ordered = sorted(points, key=lambda p: (p.get("order", p["reynolds"]), p.get("n_across", DEFAULTS["n_across"]),
                                            fracture_key(p)))
    states: dict = {}
    result = write_tables(rows, out_dir, stem)
    for p in ordered:
        key = fracture_key(p)
        if (key, p["reynolds"]) in done:
            continue
        if key not in states and (state := load_state(out_dir, key)) is not None:
            states[key] = state  # a stopped run's last steady state of this fracture
        if log:
            log(f"sigma/<e> = {p['relative_std']}, seed {p['seed']}, {key[2]} across, {key[3]}, Re = {p['reynolds']}")
        try:
            row, states[key] = study_point(p, states.get(key), threads=threads, earlier=rows)
            save_state(out_dir, states[key])
        except (InstabilityError, CapacityError) as exc:
            row = {"relative_std": p["relative_std"], "seed": p["seed"], "reynolds_target": p["reynolds"],
                   "n_across": key[2], "scheme": key[3], "error": f"{type(exc).__name__}: {exc}"}
            states.pop(key, None)
            state_path(out_dir, key).unlink(missing_ok=True)  # the next point starts afresh, as it would have
        rows = [r for r in rows if (fracture_key(r), r["reynolds_target"]) != (key, p["reynolds"])] + [row]
        if log and not row["error"]:
            log(f"  e_h/<e> = {row['e_h_sph_over_mean']:.4f} (Reynolds eq. {row['e_h_reynolds_over_mean']:.4f}, "
                f"ZB {row['e_h_zb_over_mean']:.4f}), Re = {row['re_sph']:.3g}, {row['particles']} particles, "
                f"{row['steps']} steps, {row['wall_s']:.0f} s, steady {row['steady']}")
        result = write_tables(rows, out_dir, stem)
    return result


def plan(sigmas=(0.1, 0.2, 0.3), seeds=(1, 2), reynolds=(0.1, 1.0, 10.0, 20.0), n_across=10,
         convergence_across=15, convergence_reynolds=0.1, large_across=21, high_re_seeds=None,
         **extra) -> list[dict]:
    """The study's points: every (sigma, seed, Re) at ``n_across`` (Re > 1 only for the seeds in
    ``high_re_seeds``, default all: they cost most, the acoustic step shrinking with the speed),
    and the first seed of each sigma at ``convergence_reynolds`` again at
    ``convergence_across`` (0: none), the middle sigma's at ``large_across`` and the second-lowest
    Re instead (the >= 200k-particle run; 0: as the others); those run after the second-lowest Re."""
    top = max(reynolds)
    pts = [dict(relative_std=s, seed=k, reynolds=re, n_across=n_across, **extra)
           for s in sigmas for k in seeds for re in reynolds
           if not (re > 1.0 and high_re_seeds is not None and k not in high_re_seeds)]
    if convergence_across:
        middle = sigmas[len(sigmas) // 2]
        after = sorted(reynolds)[1] if len(reynolds) > 1 else top
        # the large run at the second-lowest Re: the middle sigma's coarse Re 0.1 row did not settle
        # within 20 windows (the slow start of a rough fracture at low Re), its Re 1 row did
        pts += [dict(relative_std=s, seed=seeds[0], order=after * (1 + 1e-9),
                     reynolds=after if (s == middle and large_across) else convergence_reynolds,
                     n_across=large_across if (s == middle and large_across) else convergence_across, **extra)
                for s in sigmas]
    return pts


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m warpsph.analysis.rough_fracture_study", description=__doc__.splitlines()[0])
    p.add_argument("--out", default="rough_fracture_study", help="folder for the JSON, CSV and plot")
    p.add_argument("--sigma", type=float, nargs="+", default=[0.1, 0.2, 0.3], help="sigma_e / <e>")
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2])
    p.add_argument("--re", type=float, nargs="+", default=[0.1, 1.0, 10.0, 20.0], help="target Re = q / nu")
    p.add_argument("--across", type=int, default=10, help="particles across <e> (the sweep)")
    p.add_argument("--convergence-across", type=int, default=15, help="the second resolution (0: none)")
    p.add_argument("--large-across", type=int, default=21,
                   help="the middle sigma's second resolution (21: > 200k particles; 0: --convergence-across)")
    p.add_argument("--length", type=float, default=0.8e-3, help="the periodic patch's side [m]")
    p.add_argument("--kernel", default=None, help="smoothing kernel (default: the 3D default)")
    p.add_argument("--scheme", default=DEFAULT_SCHEME,
                   help=f"the SPH scheme of every point, one of {', '.join(schemes.names())} (a fracture's "
                        f"states and fits are kept per scheme)")
    p.add_argument("--rel-tol", type=float, default=1.0e-3)
    p.add_argument("--high-re-seeds", type=int, nargs="+", default=None,
                   help="run Re > 1 only for these seeds (default: every seed)")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--max-windows", type=float, default=DEFAULTS["max_windows"],
                   help="a point stops unsteady after this many windows <e>^2 / (pi^2 nu)")
    p.add_argument("--resume", action="store_true", help="keep the steady rows already in OUT and run the rest")
    p.add_argument("--render", metavar="JSON", help="print the tables of a study's rows (JSON) as Markdown and stop "
                                                    "(those of --sigma and --seeds)")
    p.add_argument("--quick", action="store_true", help="a small smoke run (0.4 mm patch, <e> = 0.1 mm, Re 0.1 and 1 "
                                                       "at 6 across, Re 0.1 at 8)")
    args = p.parse_args(argv)
    for option, value, known in (("--scheme", args.scheme, schemes.names()),
                                 ("--kernel", args.kernel, tuple(SUPPORT_FACTOR))):
        if value is not None and value not in known:   # before any run, in one line
            print(f"{p.prog}: error: {option}: unknown {option[2:]} {value!r}; choose one of {', '.join(known)}",
                  file=sys.stderr)
            return 2
    if args.render:
        import json

        rows = [r for r in json.loads(Path(args.render).read_text())["rows"]
                if r["relative_std"] in args.sigma and r["seed"] in args.seeds]   # all by default
        # the fits from the rows, so that a JSON written before a column was added renders it
        print(markdown_tables(tables(rows)))
        return 0
    extra = {"length": args.length, "rel_tol": args.rel_tol, "max_windows": args.max_windows, "scheme": args.scheme}
    if args.kernel:
        extra["kernel"] = args.kernel
    if args.quick:
        points = plan(args.sigma[:1], args.seeds[:1], (0.1, 1.0), 6, 8, 0.1, 0, length=0.4e-3,
                      mean_aperture=1e-4, rel_tol=3e-3, max_windows=12.0, surface_cells=64, scheme=args.scheme)
    else:
        points = plan(args.sigma, args.seeds, args.re, args.across, args.convergence_across, 0.1, args.large_across,
                      args.high_re_seeds, **extra)
    out = Path(args.out)
    rows = []
    if args.resume and (out / "rough_fracture.json").exists():
        import json

        rows = json.loads((out / "rough_fracture.json").read_text())["rows"]
    result = run_study(points, out, threads=args.threads, rows=rows)
    from .rough_fracture_plot import plot_study

    print(f"wrote {out / 'rough_fracture.json'}, {out / 'rough_fracture.csv'}, "
          f"{plot_study(result, out / 'rough_fracture.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
