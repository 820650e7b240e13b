"""What the solver and the kernels use, derived once from the run's parameters: :func:`resolve`
turns ``FluidParams``, ``NumericsParams`` and ``FlowScales`` (``warpsph.params``) into
``ResolvedParams`` (h, support, c0, K, the time-step limits, the periodic box), whose
:meth:`ResolvedParams.to_warp` fills the one ``wp.struct`` every kernel takes.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import asdict, dataclass

from .errors import ParameterError
from .kernels import smoothing
from .params import (ACOUSTIC_FACTOR, AXES, FORCE_FACTOR, VISCOUS_FACTOR, FlowScales, FluidParams, NumericsParams,
                     _positive, morris_sound_speed)


@dataclass(frozen=True)
class ResolvedParams:
    """Everything derived, in SI units; what the solver and the kernels use."""

    fluid: FluidParams
    numerics: NumericsParams
    scales: FlowScales
    body_force: tuple[float, float, float]
    periodic: tuple  # per axis x, y, z: (lower end, period) [m], or None where not periodic
    smoothing_length: float
    support_radius: float
    neighbour_skin: float
    sound_speed: float
    bulk_modulus: float
    repulsion_strength: float
    repulsion_cutoff: float

    @property
    def periodic_x(self) -> tuple[float, float] | None:
        """(x_min, L_x) [m] of a box periodic along x, else None."""
        return self.periodic[0]

    @property
    def periodic_axes(self) -> tuple[int, ...]:
        """The axes along which the box is periodic, e.g. (0,) or (0, 1)."""
        return tuple(a for a, p in enumerate(self.periodic) if p is not None)

    @property
    def viscous_dt_limit(self) -> float:
        """eq. 14: 0.125 h^2 / nu [s]."""
        return VISCOUS_FACTOR * self.smoothing_length**2 / self.fluid.kinematic_viscosity

    @property
    def acoustic_dt_limit(self) -> float:
        """0.25 h / c0 [s]."""
        return ACOUSTIC_FACTOR * self.smoothing_length / self.sound_speed

    def force_dt_limit(self, accel_max: float) -> float:
        """eq. 13: 0.25 sqrt(h / max|a|) [s]."""
        if not accel_max > 0.0:
            return math.inf
        return FORCE_FACTOR * math.sqrt(self.smoothing_length / accel_max)

    def time_step(self, accel_max: float) -> float:
        """The step [s]: min of eqs. 13, 14 and the acoustic limit, or the forced one."""
        if self.numerics.fixed_dt is not None:
            return self.numerics.fixed_dt
        return min(self.force_dt_limit(accel_max), self.viscous_dt_limit, self.acoustic_dt_limit)

    def check_fixed_dt(self) -> list[str]:
        """Which static limits a forced dt breaks (also warned about)."""
        dt = self.numerics.fixed_dt
        broken = []
        if dt is None:
            return broken
        if dt > self.viscous_dt_limit:
            broken.append(f"viscous limit 0.125 h^2/nu = {self.viscous_dt_limit:.3e} s (eq. 14)")
        if dt > self.acoustic_dt_limit:
            broken.append(f"acoustic limit 0.25 h/c0 = {self.acoustic_dt_limit:.3e} s")
        force = math.sqrt(sum(c * c for c in self.body_force))
        if dt > self.force_dt_limit(force):
            broken.append(f"force limit 0.25 sqrt(h/|F|) = {self.force_dt_limit(force):.3e} s (eq. 13)")
        return broken

    def to_warp(self):
        """The kernels' parameter struct, in the run's precision."""
        from .kernels import dims, structs

        scalar = dims.SCALARS[self.numerics.precision]
        p = structs.param_struct(scalar)()
        h = self.smoothing_length
        p.inv_h = 1.0 / h
        p.kernel_norm = smoothing.normalisation(self.numerics.kernel, self.numerics.dim, h)
        p.support = self.support_radius
        p.query_radius = self.support_radius + self.neighbour_skin
        p.rho0 = self.fluid.density
        p.mu = self.fluid.viscosity
        p.bulk_modulus = self.bulk_modulus
        p.body_force = wp_vec3(scalar, self.body_force)
        p.repulsion_strength = self.repulsion_strength
        p.repulsion_cutoff = self.repulsion_cutoff
        p.eta2 = self.numerics.morris_regularisation * h * h
        p.density_diffusion = self.numerics.density_diffusion * h * self.sound_speed
        p.shifting_coefficient = self.numerics.shifting_coefficient
        p.shift_max = self.numerics.shift_max_fraction * self.numerics.dx
        p.periodic_lo = wp_vec3(scalar, [0.0 if a is None else a[0] for a in self.periodic])
        p.period = wp_vec3(scalar, [0.0 if a is None else a[1] for a in self.periodic])
        self.numerics.make_scheme().fill_params(p, self)
        return p

    def as_dict(self) -> dict:
        """Plain-type summary for JSON / USD layer data."""
        return {
            "fluid": asdict(self.fluid),
            "numerics": asdict(self.numerics),
            "scheme": self.numerics.label,
            "scales": asdict(self.scales),
            "body_force": list(self.body_force),
            "periodic_x": list(self.periodic_x) if self.periodic_x else None,
            "periodic": [list(a) if a else None for a in self.periodic],
            "smoothing_length": self.smoothing_length,
            "support_radius": self.support_radius,
            "sound_speed": self.sound_speed,
            "bulk_modulus": self.bulk_modulus,
            "repulsion_strength": self.repulsion_strength,
            "repulsion_cutoff": self.repulsion_cutoff,
            "dt_limits": {"viscous": self.viscous_dt_limit, "acoustic": self.acoustic_dt_limit},
        }


def _periodic_box(periodic_x, periodic, dim: int, reach: float) -> tuple:
    """((lo, L) | None) x 3 from ``resolve``'s periodic_x / periodic, each period checked."""
    if periodic_x is not None and periodic is not None:
        raise ParameterError("give periodic_x or periodic, not both")
    if periodic is None:
        periodic = (periodic_x, None, None)
    periodic = tuple(periodic) + (None,) * (3 - len(tuple(periodic)))
    if len(periodic) != 3:
        raise ParameterError(f"periodic must give (lo, L) or None for each of x, y, z, got {periodic!r}")
    out = []
    for axis, entry in enumerate(periodic):
        if entry is None:
            out.append(None)
            continue
        name = f"periodic_{AXES[axis]}"
        if axis >= dim:
            raise ParameterError(f"{name}: a {dim}D run cannot be periodic along {AXES[axis]}")
        lo, length = (float(v) for v in entry)
        _positive(f"{name} length", length)
        if length <= 2.0 * reach:
            raise ParameterError(
                f"periodic length {length:.4g} m along {AXES[axis]} must exceed twice the support radius plus "
                f"skin (2 x {reach:.4g} m) so that each pair is seen once")
        out.append((lo, length))
    return tuple(out)


def wp_vec3(scalar, values):
    import warp as wp

    return wp.types.vector(3, scalar)(*[float(v) for v in values])


def resolve(
    fluid: FluidParams,
    numerics: NumericsParams,
    scales: FlowScales,
    body_force=(0.0, 0.0, 0.0),
    periodic_x: tuple[float, float] | None = None,
    warn: bool = True,
    periodic=None,
) -> ResolvedParams:
    """Derive h, support, c0, K, D, r0 and check the combination.

    periodic_x: (x_min, L_x) [m] of a box periodic along x; periodic: the same per axis,
    ((lo, L) or None for x, y, z), for boxes periodic along other or several axes (give one
    of the two)."""
    body_force = tuple(float(c) for c in body_force) + (0.0,) * (3 - len(body_force))
    if len(body_force) != 3 or not all(math.isfinite(c) for c in body_force):
        raise ParameterError(f"body_force must be 2 or 3 finite numbers [m/s^2], got {body_force!r}")
    nu = fluid.kinematic_viscosity
    if fluid.bulk_modulus is not None:
        c0 = math.sqrt(fluid.bulk_modulus / fluid.density)
    elif fluid.sound_speed is not None:
        c0 = fluid.sound_speed
    else:
        c0 = morris_sound_speed(scales, nu, numerics.density_variation)
    support = numerics.support_radius
    skin = 0.1 * numerics.dx if numerics.neighbour_skin is None else numerics.neighbour_skin
    periodic = _periodic_box(periodic_x, periodic, numerics.dim, support + skin)
    resolved = ResolvedParams(
        fluid=fluid,
        numerics=numerics,
        scales=scales,
        body_force=body_force,
        periodic=periodic,
        smoothing_length=numerics.smoothing_length,
        support_radius=support,
        neighbour_skin=skin,
        sound_speed=c0,
        bulk_modulus=fluid.density * c0 * c0,
        repulsion_strength=(
            scales.velocity**2 if numerics.repulsion_strength is None else numerics.repulsion_strength
        ),
        repulsion_cutoff=numerics.dx if numerics.repulsion_cutoff is None else numerics.repulsion_cutoff,
    )
    broken = resolved.check_fixed_dt()
    if broken and warn:
        warnings.warn(f"fixed dt {numerics.fixed_dt:.3e} s breaks: " + "; ".join(broken), stacklevel=2)
    return resolved


__all__ = ["ResolvedParams", "resolve"]
