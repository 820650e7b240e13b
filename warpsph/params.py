"""Run parameters: frozen dataclasses in SI units, validated on creation.

``FluidParams``, ``NumericsParams`` and ``FlowScales`` describe a run; ``warpsph.resolved``
derives from them what the kernels need (h, support, c0, K, D, r0, the time-step limits).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import schemes
from .errors import ParameterError
from .kernels import smoothing

PRECISIONS = ("fp32", "fp64")
DIMENSIONS = (2, 3)
#: the smoothing kernel when NumericsParams.kernel is not given, per dimension: the Gaussian in
#: 3D too. Wendland C2 at h = 1.1 dx has 37 neighbours against the Gaussian's 157 and runs 4-5
#: times the particle-steps per second, and is as accurate on the plates and the duct, but on
#: sloped walls it is neither steady nor right (eq. 17 extruded: 3.6 % below its own 2D run,
#: the Gaussian 0.002 %) and a rough fracture at Re 10 went unstable with it (12 across), so it
#: stays an option for flat-walled low-Re runs (benchmarks/results.md, "3D kernels")
DEFAULT_KERNEL = {2: "gaussian", 3: "gaussian"}
#: eta^2 / h^2 of Morris's viscous term when NumericsParams.morris_regularisation is not given:
#: 0.001 in 2D and 3D. Morris et al.'s 0.01 weakens the nearest neighbours' viscous coupling by
#: ~1.2 %, a floor that does not shrink with dx: the steady Poiseuille profile 0.70 / 0.76 % fast
#: at 40 / 80 across, the periodic plates' flow rate +1.1 % at 30 and 40 across, the cubic-law
#: plates +0.6 %; with 0.001 the periodic Couette/Poiseuille errors fall at second order to 40
#: across (steady 0.254 / 0.057 %) and the plates' flow rate goes +0.9 -> +0.4 % from 20 to 30
#: across (benchmarks/results.md, "Accuracy: Morris eta^2" and "Morris eta^2 in the fracture runs")
DEFAULT_MORRIS_REGULARISATION = {2: 0.001, 3: 0.001}
AXES = "xyz"

#: time-step safety factors: eq. 13 (force), eq. 14 (viscous), acoustic
FORCE_FACTOR = 0.25
VISCOUS_FACTOR = 0.125
ACOUSTIC_FACTOR = 0.25


def _positive(name: str, value, allow_none: bool = False) -> None:
    if value is None and allow_none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name} must be positive and finite, got {value!r}")


def _choice(name: str, value, choices) -> None:
    if value not in choices:
        raise ParameterError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")


@dataclass(frozen=True)
class FluidParams:
    """The fluid (defaults: water at 20 C).

    density: reference density rho0 [kg/m^3].
    viscosity: dynamic viscosity mu [Pa s].
    bulk_modulus: K of eq. 7 [Pa]; None derives K = rho0 c0^2 (artificial compressibility).
        The physical value for water, 2.15e9 Pa, is allowed but needs dt ~ 0.25 h / 1466 m/s.
    sound_speed: c0 [m/s]; None derives it from Morris et al. (1997)'s criteria.
    """

    density: float = 1000.0
    viscosity: float = 1.0e-3
    bulk_modulus: float | None = None
    sound_speed: float | None = None

    def __post_init__(self):
        _positive("fluid.density", self.density)
        _positive("fluid.viscosity", self.viscosity)
        _positive("fluid.bulk_modulus", self.bulk_modulus, allow_none=True)
        _positive("fluid.sound_speed", self.sound_speed, allow_none=True)
        if self.bulk_modulus is not None and self.sound_speed is not None:
            raise ParameterError("give fluid.bulk_modulus or fluid.sound_speed, not both (K = rho0 c0^2)")

    @property
    def kinematic_viscosity(self) -> float:
        """nu = mu / rho0 [m^2/s]."""
        return self.viscosity / self.density


@dataclass(frozen=True)
class FlowScales:
    """The scales Morris et al.'s sound-speed criteria need.

    velocity: largest expected speed V [m/s]; length: the length scale L (the gap) [m];
    body_force: magnitude of the driving acceleration F [m/s^2].
    """

    velocity: float
    length: float
    body_force: float = 0.0

    def __post_init__(self):
        _positive("scales.velocity", self.velocity)
        _positive("scales.length", self.length)
        if not math.isfinite(self.body_force) or self.body_force < 0.0:
            raise ParameterError(f"scales.body_force must be >= 0 and finite, got {self.body_force!r}")


def morris_sound_speed(scales: FlowScales, nu: float, density_variation: float = 0.01) -> float:
    """c0 [m/s] such that the density varies by ~``density_variation`` (Morris et al. 1997):
    c0^2 = max(V^2, nu V / L, F L) / delta."""
    v, length, force = scales.velocity, scales.length, scales.body_force
    return math.sqrt(max(v * v, nu * v / length, force * length) / density_variation)


@dataclass(frozen=True)
class NumericsParams:
    """Discretisation and scheme.

    dx: initial particle spacing [m]; h_factor: h = h_factor dx (1.1 in the paper).
    scheme: a name in ``warpsph.schemes.names()`` ("default", "paper", "delta_plus", "tvf"):
        the passes and integrator stages, and the defaults of the options said to be the scheme's.
    kernel: "gaussian" (eq. 11), "cubic_spline" or "wendland_c2"; None: ``DEFAULT_KERNEL[dim]``
        (the Gaussian in 2D; the 3D choice is measured in benchmarks/results.md, "3D kernels").
    viscosity_model: "morris" or "strain" (the paper's eqs. 9-10); None: the scheme's.
    wall_velocity: "extrapolated" (Adami et al. 2012), "prescribed" (the paper's) or
        "second_order" (Adami's continued through the wall with the body-force curvature; needs
        the geometry's wall offsets: the 3D duct and plates, docs/physics.md); None: the scheme's.
    precision: "fp32" (default) or "fp64".
    dim: 2 or 3 (positions and velocities are always 3-vectors; z = 0 in 2D).
    fixed_dt: force this step [s] (a warning says which limit it breaks); None: adaptive.
    density_variation: delta of Morris's sound-speed criteria.
    repulsion_strength: D of eq. 12 [m^2/s^2]; None: V^2.
    repulsion_cutoff: r0 of eq. 12 [m]; None: dx.
    neighbour_skin: extra query radius [m] so the grid need not be rebuilt every step;
        None: 0.1 dx. The grid is rebuilt once any particle moved half of it.
    morris_regularisation: eta^2 / h^2 in Morris's 1/(r^2 + eta^2) (0.01 in Morris et al.
        1997, which weakens the nearest-neighbour coupling by ~1.2% at h = 1.1 dx: a ~0.7% too
        fast steady Poiseuille profile at any resolution, benchmarks/results.md);
        None: ``DEFAULT_MORRIS_REGULARISATION[dim]`` (0.001).
    density_diffusion: delta of Molteni & Colagrossi (2009)'s density diffusion, a term
        delta h c0 lap(rho) in the continuity equation between fluid particles; 0 switches it
        off; None: the scheme's (delta_plus 0.1, the others 0).
    shifting_coefficient: A of the particle shift -A h |v| dt grad C after each step (Lind et
        al. 2012; Skillen et al. 2013's velocity scaling); 0 switches it off; None: the
        scheme's (default 5, paper 0; docs/physics.md).
    shift_max_fraction: one step's shift is capped at this fraction of dx.
    density_reinit_every: every this many steps the fluid densities are replaced by the SPH
        sum sum_j m_j W_ij (walls and layers included); 0 (default): never.
    reorder_every: before every this many grid builds the particle slots are re-sorted along a
        Morton curve of the grid's cells, so that neighbours in space stay near in memory
        (``warpsph.slot_order``); 0 (default): never.

    The scheme's options left None are filled from the scheme on creation, so an instance
    always holds the values the run uses (``replace(n, scheme=...)`` keeps them: build a
    NumericsParams for another scheme with :meth:`for_scheme`).
    """

    dx: float
    scheme: str = "default"
    h_factor: float = 1.1
    kernel: str | None = None
    viscosity_model: str | None = None
    wall_velocity: str | None = None
    precision: str = "fp32"
    dim: int = 2
    fixed_dt: float | None = None
    density_variation: float = 0.01
    repulsion_strength: float | None = None
    repulsion_cutoff: float | None = None
    neighbour_skin: float | None = None
    morris_regularisation: float | None = None
    density_diffusion: float | None = None
    shifting_coefficient: float | None = None
    shift_max_fraction: float = 0.1
    density_reinit_every: int = 0
    reorder_every: int = 0

    def __post_init__(self):
        _positive("numerics.dx", self.dx)
        _positive("numerics.h_factor", self.h_factor)
        _choice("numerics.scheme", self.scheme, schemes.names())
        for option, value in schemes.get(self.scheme).option_defaults().items():
            if getattr(self, option) is None:
                object.__setattr__(self, option, value)
        _choice("numerics.dim", self.dim, DIMENSIONS)
        if self.kernel is None:
            object.__setattr__(self, "kernel", DEFAULT_KERNEL[self.dim])
        if self.morris_regularisation is None:
            object.__setattr__(self, "morris_regularisation", DEFAULT_MORRIS_REGULARISATION[self.dim])
        _choice("numerics.kernel", self.kernel, tuple(smoothing.SUPPORT_FACTOR))
        _choice("numerics.viscosity_model", self.viscosity_model, schemes.viscosity_models())
        _choice("numerics.wall_velocity", self.wall_velocity, schemes.wall_velocity_models())
        _choice("numerics.precision", self.precision, PRECISIONS)
        _positive("numerics.fixed_dt", self.fixed_dt, allow_none=True)
        _positive("numerics.density_variation", self.density_variation)
        if self.repulsion_strength is not None and (
            not math.isfinite(self.repulsion_strength) or self.repulsion_strength < 0
        ):
            raise ParameterError(f"numerics.repulsion_strength must be >= 0, got {self.repulsion_strength!r}")
        _positive("numerics.repulsion_cutoff", self.repulsion_cutoff, allow_none=True)
        if not (isinstance(self.morris_regularisation, (int, float)) and math.isfinite(self.morris_regularisation)
                and self.morris_regularisation >= 0):
            raise ParameterError(f"numerics.morris_regularisation must be >= 0, got {self.morris_regularisation!r}")
        for name in ("density_diffusion", "shifting_coefficient", "shift_max_fraction"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ParameterError(f"numerics.{name} must be a number >= 0, got {value!r}")
        if isinstance(self.density_reinit_every, bool) or not isinstance(self.density_reinit_every, int) \
                or self.density_reinit_every < 0:
            raise ParameterError(f"numerics.density_reinit_every must be an integer >= 0 (steps; 0: never), "
                                 f"got {self.density_reinit_every!r}")
        if isinstance(self.reorder_every, bool) or not isinstance(self.reorder_every, int) or self.reorder_every < 0:
            raise ParameterError(f"numerics.reorder_every must be an integer >= 0 (grid builds; 0: never), "
                                 f"got {self.reorder_every!r}")
        if self.neighbour_skin is not None and (not math.isfinite(self.neighbour_skin) or self.neighbour_skin < 0):
            raise ParameterError(f"numerics.neighbour_skin must be >= 0, got {self.neighbour_skin!r}")
        self.make_scheme()  # a scheme's own checks of its options (ParameterError naming the key)

    @classmethod
    def for_scheme(cls, scheme: str, dx: float, **kwargs) -> "NumericsParams":
        """Numerics of the named scheme (``warpsph.schemes.names()``); ``kwargs`` override."""
        return cls(dx=dx, scheme=scheme, **kwargs)

    def make_scheme(self) -> "schemes.Scheme":
        """The scheme object, with this instance's options."""
        return schemes.get(self.scheme)(self)

    @property
    def label(self) -> str:
        """The scheme's name, with the options that differ from its own, e.g.
        "default (shifting_coefficient=0.0)"."""
        return self.make_scheme().label()

    @property
    def smoothing_length(self) -> float:
        """h [m]."""
        return self.h_factor * self.dx

    @property
    def support_radius(self) -> float:
        """Kernel support [m] (3h for the Gaussian)."""
        return smoothing.SUPPORT_FACTOR[self.kernel] * self.smoothing_length

    @property
    def wall_layers(self) -> int:
        """Dummy layers a wall needs so a fluid particle next to it has a full support: ceil(support/dx)."""
        return math.ceil(self.support_radius / self.dx - 1e-9)


__all__ = [
    "FluidParams",
    "FlowScales",
    "NumericsParams",
    "morris_sound_speed",
]
