"""The instability guard: one check of a running Simulation, used by ``Simulation.check_finite``
(``advance_to``, the validations and studies) and by ``runner.Run`` (``warpsph run``).

It stops a run, with an :class:`~warpsph.errors.InstabilityError` naming the particle, where
and when it is and the likely cause, once

* a field of an active particle is NaN/Inf,
* a fluid particle left the region the fluid may be in (through a wall),
* a fluid particle's density is further from rho0 than ``density_tolerance`` (the sound speed is
  sized for ``NumericsParams.density_variation``, 1 %: beyond a few times that the flow is no
  longer weakly compressible), or
* the force-limited step (eq. 13) collapsed below ``dt_collapse_fraction`` of the static limits
  (eq. 14, acoustic): forces ~10^4 times the acoustic scale, particles colliding; the run would
  crawl on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import InstabilityError, ParameterError, require_count, require_nonnegative, require_positive
from .kinds import ENTRY, EXIT, FLUID, INACTIVE

__all__ = ["CELL_REYNOLDS_LIMIT", "GuardSettings", "cell_reynolds", "check_state", "fluid_bounds"]

#: the cell Reynolds number u_max dx / nu up to which the particles stay ordered (measured:
#: docs/open_boundaries.md, Limits; README, Resolution); beyond it a run needs a finer dx
CELL_REYNOLDS_LIMIT = 6.0


@dataclass(frozen=True)
class GuardSettings:
    """check_every: steps between checks in a Run (0: only at frames and the end);
    density_tolerance: largest |rho - rho0| / rho0 of a fluid particle;
    wall_tolerance: how far [in dx] a fluid particle may go beyond the initial fluid region
    on a non-periodic axis before it counts as having gone through a wall;
    dt_collapse_fraction: smallest force-limited step (eq. 13) as a fraction of the static
    limits (ignored with a fixed dt);
    enabled: False switches the guard off in a Run."""

    check_every: int = 50
    density_tolerance: float = 0.05
    wall_tolerance: float = 1.0
    dt_collapse_fraction: float = 1.0e-2
    enabled: bool = True

    def __post_init__(self):
        require_count("guard.check_every", self.check_every)
        require_positive("guard.density_tolerance", self.density_tolerance)
        require_nonnegative("guard.wall_tolerance", self.wall_tolerance)
        require_positive("guard.dt_collapse_fraction", self.dt_collapse_fraction)
        if not isinstance(self.enabled, bool):
            raise ParameterError(f"guard.enabled must be true or false, got {self.enabled!r}")


def fluid_bounds(sim, settings: GuardSettings) -> tuple[np.ndarray, np.ndarray]:
    """Where fluid may be: the box of the initial fluid and entry/exit particles (the layers
    it comes from and goes to) grown by ``wall_tolerance`` dx, clipped to the case extent; the
    periodic axes and the axes beyond the dimension are bounded by the extent only."""
    case = sim.case
    lo_ext, hi_ext = (np.asarray(a, dtype=np.float64) for a in case.extent)
    pos = np.asarray(case.particles.position, dtype=np.float64)
    fluid = np.isin(np.asarray(case.particles.kind), (FLUID, ENTRY, EXIT))
    if not fluid.any():
        return lo_ext.copy(), hi_ext.copy()
    tol = settings.wall_tolerance * sim.params.numerics.dx
    lo, hi = pos[fluid].min(axis=0) - tol, pos[fluid].max(axis=0) + tol
    lo, hi = np.maximum(lo, lo_ext), np.minimum(hi, hi_ext)
    for axis in sim.params.periodic_axes:
        lo[axis], hi[axis] = lo_ext[axis], hi_ext[axis]
    dim = sim.params.numerics.dim
    lo[dim:], hi[dim:] = -np.inf, np.inf
    return lo, hi


def check_state(sim, settings: GuardSettings, bounds=None) -> None:
    """Raise InstabilityError if ``sim``'s state breaks one of the criteria of the module doc.
    ``bounds``: :func:`fluid_bounds` if already computed (a Run computes them once)."""
    s = sim.state
    kind = s.kind.numpy()
    x = s.x.numpy().astype(np.float64)
    v = s.v.numpy()
    drho = s.drho.numpy().astype(np.float64)
    when = f"at t = {sim.time:.6g} s, step {sim.steps}"
    _finite(sim, kind, {"x": x, "v": v, "drho": drho, "pressure": s.pressure.numpy()}, when)
    fluid = kind == FLUID
    if not fluid.any():
        return
    _inside(sim, fluid, x, v, fluid_bounds(sim, settings) if bounds is None else bounds, when)
    _density(sim, fluid, x, v, drho, settings.density_tolerance, when)
    _time_step(sim, settings.dt_collapse_fraction, when)


def _finite(sim, kind, fields: dict, when: str) -> None:
    active = kind != INACTIVE
    for name, values in fields.items():
        bad = active & ~np.isfinite(values.reshape(len(values), -1)).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise InstabilityError(
                f"non-finite {name} at particle {i} (kind {int(kind[i])}, position {_xy(fields['x'][i])} m) {when} "
                f"({int(bad.sum())} particles affected); likely cause: the time step is too large for the "
                f"sound speed or the forces, or the spacing too coarse: {_causes(sim)}"
            )


def _inside(sim, fluid, x, v, bounds, when: str) -> None:
    lo, hi = bounds
    outside = fluid & ((x < lo) | (x > hi)).any(axis=1)
    if outside.any():
        i = int(np.flatnonzero(outside)[0])
        axis = int(np.flatnonzero((x[i] < lo) | (x[i] > hi))[0])
        side, limit = ("below", lo[axis]) if x[i, axis] < lo[axis] else ("above", hi[axis])
        raise InstabilityError(
            f"fluid particle {i} left the domain through a wall: position {_xy(x[i])} m is {side} "
            f"{'xyz'[axis]} = {limit:.6g} m (velocity {_xy(v[i])} m/s) {when} "
            f"({int(outside.sum())} particles outside); likely cause: the wall repulsion or the sound speed "
            f"is too weak to hold the fluid, or the time step too large: {_causes(sim)}"
        )


def _density(sim, fluid, x, v, drho, tolerance: float, when: str) -> None:
    rho0 = sim.params.fluid.density
    deviation = np.where(fluid, np.abs(drho) / rho0, 0.0)
    i = int(np.argmax(deviation))
    if deviation[i] > tolerance:
        speed = float(np.linalg.norm(v[fluid].astype(np.float64), axis=1).max())
        delta = sim.params.numerics.density_variation
        raise InstabilityError(
            f"density of fluid particle {i} at {_xy(x[i])} m deviates {deviation[i]:.1%} from rho0 = {rho0:g} "
            f"kg/m^3 (rho = {rho0 + drho[i]:.6g}; limit {tolerance:.1%}) {when}; likely cause: the sound "
            f"speed is too low for the flow (it is sized for {delta:.0%}; max |v| = {speed:.3e} m/s, "
            f"Mach {speed / sim.params.sound_speed:.3f}) or the time step too large, or the run is unstable or "
            f"under-resolved (raise the resolution, or lower the velocity){_impulsive_start(sim)}: {_causes(sim)}"
        )


def _impulsive_start(sim) -> str:
    """A hint for a start-up transient: inlet velocities switched on at once."""
    runtime = getattr(sim, "boundaries", None)
    spec = getattr(runtime, "spec", None)
    if spec is None or spec.inflow_ramp_time > 0 or not any(p.velocity is not None for p in spec.ports):
        return ""
    return (", or the start-up transient of the inflow switched on at once (ramp it: [case] inflow_ramp_time, "
            "a few times the sound's crossing of the domain)")


def _time_step(sim, fraction: float, when: str) -> None:
    p = sim.params
    if p.numerics.fixed_dt is not None:
        return
    static = min(p.viscous_dt_limit, p.acoustic_dt_limit)
    accel = sim.solver.accel_max
    force_dt = p.force_dt_limit(accel)
    if force_dt < fraction * static:
        raise InstabilityError(
            f"the time step collapsed {when}: max |a| = {accel:.3g} m/s^2 limits dt to {force_dt:.3e} s "
            f"(eq. 13), below {fraction:g} of the static limit {static:.3e} s; likely cause: the particles "
            f"are colliding (numerically unstable: raise the resolution, or lower the velocity); "
            f"{_resolution(sim)}"
        )


def cell_reynolds(sim) -> tuple[float, float] | None:
    """(u_max dx / nu, u_max [m/s]) over the fluid particles whose velocity is finite; None
    when there are none or the fluid is at rest."""
    s = sim.state
    fluid = s.kind.numpy() == FLUID
    speed = np.linalg.norm(s.v.numpy()[fluid].astype(np.float64), axis=1)
    speed = speed[np.isfinite(speed)]
    if not speed.size or not speed.max() > 0:
        return None
    u_max = float(speed.max())
    return u_max * sim.params.numerics.dx / sim.params.fluid.kinematic_viscosity, u_max


def _resolution(sim) -> str:
    """The cell Reynolds number and, past CELL_REYNOLDS_LIMIT, the spacing it would take."""
    found = cell_reynolds(sim)
    if found is None:
        return "the fluid is at rest (cell Reynolds number 0)"
    re_cell, u_max = found
    # a scheme that keeps its particles ordered further says how far (Scheme.cell_reynolds_limit)
    limit = getattr(sim.solver.scheme, "cell_reynolds_limit", None) or CELL_REYNOLDS_LIMIT
    text = f"cell Reynolds number u_max dx/nu = {re_cell:.3g} (u_max = {u_max:.3g} m/s)"
    if re_cell <= limit:
        return text + f", within the ~{limit:g} where the particles stay ordered"
    p = sim.params
    dx_needed = limit * p.fluid.kinematic_viscosity / u_max
    width = sim.case.info.get("gap") or sim.case.info.get("mechanical_aperture") or p.scales.length
    return (text + f", above the ~{limit:g} where the particles stay ordered ({sim.params.numerics.scheme} "
            f"scheme): it needs dx <= {limit:g} nu/u_max = {dx_needed:.3g} m (>= {math.ceil(width / dx_needed)} "
            f"particles across {width:.3g} m; now dx = {p.numerics.dx:.3g} m), or a lower velocity")


def _causes(sim) -> str:
    p = sim.params
    dt = sim.solver.last_dt
    dt_text = f"{dt:.3e} s" if math.isfinite(dt) else "(no step yet)"
    return (f"dt = {dt_text} (viscous limit {p.viscous_dt_limit:.3e} s, acoustic {p.acoustic_dt_limit:.3e} s), "
            f"c0 = {p.sound_speed:.3e} m/s, dx = {p.numerics.dx:.3e} m; {_resolution(sim)}")


def _xy(a) -> str:
    a = np.asarray(a, dtype=np.float64).reshape(-1)
    return "(" + ", ".join(f"{v:.6g}" for v in a[:2]) + ")"
