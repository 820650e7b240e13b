"""3D validations: the start-up plate flows (through :func:`..validation.validate_channel`, the
2D JSON contract) and the steady square duct against the exact series for its flow rate.

``validate_duct`` runs the duct (``warpsph.cases.duct``) until its flow rate is steady and
compares Q = (1/L) sum_fluid V u_x, the particles' own mass flux over rho0, with White's series
(``cases.three_d.duct_flow_rate``). By default the dummies take the "second_order" velocity
model (``kernels/wall_velocity.py``): with Adami et al.'s extrapolation the whole section slides
by ~0.2 F dx^2 / nu, +2.9 % on Q at 16 across (docs/physics.md, "The square duct").

Beside Q it reports what splits its error: the particles against the series at their own
positions (the slip of the first layer away from the edges, at the edges, the L2), and the
series summed by the particles' own quadrature (the midpoint rule on the lattice, ~+1.2/n^2 of
Q at n across, a bias of the measure rather than of the flow); and the flux of the interpolated
SPH velocity (dummies included, which pull it down next to the walls: a smoothed field). It
also checks the corner treatment of the wall blocks on the particles themselves: the kernel
sum at every fluid particle (a gap in the dummies shows as a deficit, a double layer as an
excess) and the nearest spacing (a doubled particle shows as ~0).
"""

from __future__ import annotations

import math
import time

import numpy as np

import geometry

from ..cases import CASES
from ..cases.three_d import duct_centre_velocity, duct_velocity
from ..errors import ParameterError
from ..kinds import FLUID
from ..simulation import Simulation
from .flow3d import flow_rate, neighbour_counts, run_to_steady
from .validation import recorded

#: |Q_sph / Q_exact - 1| the duct must meet (issue 15: within 1 % at 16-20 across)
DUCT_TARGET = 0.01
#: steady when Q changes by less than this over a window
DUCT_STEADY_TOLERANCE = 1.0e-4


def duct_steady_window(width: float, height: float, nu: float) -> float:
    """1/lambda_11 [s], the e-folding time of the duct's slowest mode: 1 / (nu pi^2 (1/W^2 + 1/H^2))."""
    return 1.0 / (nu * math.pi**2 * (1.0 / width**2 + 1.0 / height**2))


def corner_checks(sim) -> dict:
    """The wall blocks seen from the fluid, before the first step: min/max over the fluid
    particles of the run's own kernel sum sum_j V_j W_ij (fluid and dummies; 1 where the
    support is full, short of 1 by a gap, over by a double layer), the nearest spacing [dx] and
    the count of edge dummies (the blocks beyond two walls)."""
    domain = sim.case.domain
    fluid = sim.case.particles.kind == FLUID
    _, ksum = sim.sample_velocity(sim.case.particles.position[fluid])
    nearest = geometry.nearest_spacing(domain) / domain.dx
    return {"kernel_sum_min": float(ksum.min()), "kernel_sum_max": float(ksum.max()),
            "nearest_spacing_min_dx": float(nearest.min()),
            "edge_particles": int(np.count_nonzero(domain.part == domain.parts.index("edges")))}


def interpolated_flow_rate(sim, case, slices: int = 3) -> float:
    """Q [m^3/s] of the SPH-interpolated velocity (Shepard, the dummies' wall velocities
    included) integrated over the duct's cross-section: the midpoint rule on a grid of twice the
    particles' density, averaged over ``slices`` sections along x."""
    info = case.info
    n = 2 * info["n_across"]
    y = (np.arange(round(n * info["width"] / min(info["width"], info["height"]))) + 0.5) * info["dx"] / 2
    z = (np.arange(round(n * info["height"] / min(info["width"], info["height"]))) + 0.5) * info["dx"] / 2
    Y, Z = np.meshgrid(y, z)
    rates = []
    for x in (np.arange(slices) + 0.37) * info["length"] / slices:
        u, _ = sim.sample_velocity(np.column_stack([np.full(Y.size, x), Y.ravel(), Z.ravel()]))
        rates.append(u[:, 0].mean() * info["width"] * info["height"])
    return float(np.mean(rates))


def particle_errors(sim, info: dict) -> dict:
    """The fluid particles' u_x against the series at their own positions: the mean slip
    (u - u_exact) / u_axis of the first layer more than 3 dx from the edges and of the four edge
    particles' columns (both walls within dx), the L2 over all of them / u_axis, and the series
    summed by the particles' quadrature, (1/L) sum V u_exact [m^3/s]."""
    s = sim.state
    fluid = s.kind.numpy() == FLUID
    x = s.x.numpy()[fluid].astype(np.float64)
    u = s.v.numpy()[fluid, 0].astype(np.float64)
    volume = sim.model.mass.numpy()[fluid].astype(np.float64) / (sim.params.fluid.density
                                                                 + s.drho.numpy()[fluid].astype(np.float64))
    W, H, dx = info["width"], info["height"], info["dx"]
    args = (W, H, info["body_force"], info["kinematic_viscosity"])
    exact = duct_velocity(x[:, 1], x[:, 2], *args)
    axis = duct_centre_velocity(*args)
    near = np.minimum(np.minimum(x[:, 1], W - x[:, 1]), np.minimum(x[:, 2], H - x[:, 2]))
    far = np.maximum(np.minimum(x[:, 1], W - x[:, 1]), np.minimum(x[:, 2], H - x[:, 2]))
    wall, edge = (near < dx) & (far > 3 * dx), far < dx
    return {"wall_slip": float(np.mean(u[wall] - exact[wall]) / axis),
            "edge_slip": float(np.mean(u[edge] - exact[edge]) / axis),
            "l2_particles": float(np.sqrt(np.mean((u - exact) ** 2)) / axis),
            "flow_rate_exact_particles": float(np.sum(volume * exact) / info["length"])}


def validate_duct(n_across: int = 20, scheme: str = "default", precision: str = "fp32", device: str = "cpu",
                  end_time: float | None = None, threads: int | None = None, json_path=None, log=print,
                  rel_tol: float = DUCT_STEADY_TOLERANCE, wall_velocity: str = "second_order", **case_kwargs) -> dict:
    """Run the duct to a steady flow rate (or to ``end_time`` [s]) and compare it with the series.

    Returns (and with ``json_path`` writes, after each check and on error) {"case", "scheme",
    "particles", "steps", "wall_time_s", "particle_steps_per_s", "width", "height", "body_force",
    "kinematic_viscosity", "flow_rate_sph", "flow_rate_exact", "rel_error"} and the run's details
    (resolution, neighbours, the corner checks, Q(t), :func:`particle_errors`); wall_velocity:
    the dummies' model (``NumericsParams.wall_velocity``; "extrapolated" is Adami et al.'s)."""
    result = {"case": "duct", "scheme": scheme, "precision": precision, "device": device, "particles": 0, "steps": 0,
              "wall_time_s": 0.0, "particle_steps_per_s": 0.0, "complete": False}
    start = time.perf_counter()
    sim = None
    with recorded(result, json_path, on_error=lambda r: r.update(wall_time_s=time.perf_counter() - start)) as save:
        try:
            case = CASES["duct"].builder(n_across=n_across, scheme=scheme, precision=precision,
                                         wall_velocity=wall_velocity, **case_kwargs)
            info = case.info
            nu = info["kinematic_viscosity"]
            result.update(n_across=n_across, dx=info["dx"], width=info["width"], height=info["height"],
                          length=info["length"], body_force=info["body_force"], kinematic_viscosity=nu,
                          centre_velocity_exact=duct_centre_velocity(info["width"], info["height"],
                                                                     info["body_force"], nu),
                          flow_rate_exact=info["flow_rate_exact"], kernel=case.params.numerics.kernel,
                          wall_velocity=case.params.numerics.wall_velocity,
                          morris_regularisation=case.params.numerics.morris_regularisation)
            sim = Simulation(case, device=device, threads=threads)
            result["particles"] = sim.n_particles
            result["corners"] = corner_checks(sim)
            save()
            window = duct_steady_window(info["width"], info["height"], nu)
            run = run_to_steady(sim, flow_rate, window, rel_tol=rel_tol, max_time=end_time or 40.0 * window,
                                min_time=0.0 if end_time is None else end_time,
                                log=None if log is None else (lambda s: log(s + "  (Q)")))
            q = run["value"]
            _, u = sim.profile()
            q_field = interpolated_flow_rate(sim, case)
            result.update(flow_rate_interpolated=q_field, rel_error_interpolated=q_field / info["flow_rate_exact"] - 1.0)
            result.update(particle_errors(sim, info))
            result.update(rel_error_quadrature=result["flow_rate_exact_particles"] / info["flow_rate_exact"] - 1.0,
                          rel_error_on_quadrature=q / result["flow_rate_exact_particles"] - 1.0)
            result.update(steps=sim.steps, flow_rate_sph=q, rel_error=q / info["flow_rate_exact"] - 1.0,
                          steady=run["steady"], time=sim.time, steady_window_s=window, flow_rate_history=run["history"],
                          centre_velocity_sph=float(np.interp(0.5 * info["width"], case.probe_y, u)),
                          neighbours=neighbour_counts(sim), compute_time_s=run["compute_time_s"],
                          wall_time_s=time.perf_counter() - start,
                          particle_steps_per_s=sim.n_particles * sim.steps / max(run["compute_time_s"], 1e-12))
            result["complete"] = True
            save()
            return result
        finally:
            if sim is not None:
                sim.close()


def duct_passed(result) -> bool:
    return result.get("rel_error") is not None and abs(result["rel_error"]) <= DUCT_TARGET and result.get("steady", False)


def format_duct(result) -> str:
    c = result.get("corners", {})
    return "\n".join([
        f"duct ({result['scheme']} scheme, {result.get('wall_velocity')} dummies, {result.get('kernel')}, "
        f"{result.get('n_across')} across, "
        f"{result['particles']} particles, {result['steps']} steps, {result['particle_steps_per_s']:.3g} "
        f"particle-steps/s, {result['wall_time_s']:.0f} s)",
        f"  Q_sph = {result.get('flow_rate_sph', math.nan):.6e} m^3/s  Q_exact = {result.get('flow_rate_exact', math.nan):.6e}"
        f" m^3/s  error = {result.get('rel_error', math.nan):+.3%}  (target {DUCT_TARGET:.0%}; steady: {result.get('steady')})",
        f"  the series on the particles' quadrature: {result.get('rel_error_quadrature', math.nan):+.3%} of Q_exact; "
        f"Q_sph against it {result.get('rel_error_on_quadrature', math.nan):+.3%}",
        f"  particles against the series / u_axis: first-layer slip {result.get('wall_slip', math.nan):+.3%}, "
        f"at the edges {result.get('edge_slip', math.nan):+.3%}, L2 {result.get('l2_particles', math.nan):.3%}",
        f"  the interpolated field's flux: error {result.get('rel_error_interpolated', math.nan):+.3%}",
        f"  corners: kernel sum {c.get('kernel_sum_min', math.nan):.5f}-{c.get('kernel_sum_max', math.nan):.5f} at the fluid, "
        f"nearest spacing {c.get('nearest_spacing_min_dx', math.nan):.3f} dx, {c.get('edge_particles')} edge dummies"])


def _duct_runner(args):
    if args.across < 4:
        raise ParameterError(f"n_across must be an integer >= 4 (particles across the duct), got {args.across!r}")
    return validate_duct(n_across=args.across, scheme=args.scheme, precision=args.precision, device=args.device,
                         end_time=args.end_time, threads=args.threads, json_path=args.json_path,
                         log=None if args.quiet else print, wall_velocity=args.wall_velocity)


def default_across_20(parser) -> None:
    """The 3D validations' default resolution: 20 across (issue 15's)."""
    parser.set_defaults(across=20)


def _duct_options(parser) -> None:
    from ..schemes import wall_velocity_models

    default_across_20(parser)
    parser.add_argument("--wall-velocity", choices=wall_velocity_models(), default="second_order",
                        help="the dummies' velocity model (default second_order; extrapolated: Adami et al.'s)")


def register(register_validation) -> None:
    """Add ``duct`` to the command line's validations (``cli_validate.register``)."""
    register_validation("duct", _duct_runner, format_duct, duct_passed,
                        "3D steady flow in a square duct periodic along x against the exact series for the flow rate "
                        "(White); corner treatment of the wall blocks checked", _duct_options,
                        target=f"|Q_sph / Q_exact - 1| <= {DUCT_TARGET:.0%}, steady")
