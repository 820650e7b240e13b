"""The paper's fracture cases (section 5) as warpsph Cases built from ``geometry`` flow domains.

Each builder makes a :class:`geometry.FlowDomain` for the kernel's support (``n_layers =
NumericsParams.wall_layers``, so a particle next to a wall or a port has a full support) and
converts it with :func:`~warpsph.cases.domain_case.case_from_domain`, which describes the
particles, the open boundaries and the driving ("body-force" or "velocity").

Units are SI. Water by default: ``density`` rho0 = 1000 kg/m^3, the dynamic ``viscosity``
mu = 1e-3 Pa s (as in ``FluidParams``).
"""

from __future__ import annotations

import math

import numpy as np

import geometry

from .. import exact
from ..case import Case
from ..errors import ParameterError
from .arguments import MIN_ACROSS, numerics_for, positive, spacing
from .domain_case import case_from_domain, check_choices, check_size, from_geometry, kernel_reach

#: the paper's varying-aperture fracture (eq. 17): mean aperture [m] and length [m]
VA_APERTURE = 0.75e-3
VA_LENGTH = 3.0e-3
#: the walls' wavelength in eq. 17 (cos(2000 pi x)) [m]
VA_WAVELENGTH = 1.0e-3


def _dx_from(dx, n_across, width, across="aperture"):
    return positive("dx", dx) if dx is not None else spacing(width, n_across, across)


def _channel_sections(x_positions, y_lower, y_upper, margin=0.0, half_thickness=None):
    return [(f"x={x:.4g}", (x, float(y_lower(x))), (x, float(y_upper(x))), (1.0, 0.0), margin, half_thickness)
            for x in x_positions]


def parallel_plates_case(
    gradient: float = 1.0e-3,
    inlet_velocity: float | None = None,
    aperture: float = 1.0e-3,
    length: float = 5.0e-3,
    n_across: int = 40,
    dx: float | None = None,
    driving: str = "body-force",
    profile: str = "poiseuille",
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """Parallel plates (section 4.2) built by geometry.parallel_plates: walls y = 0 and
    y = aperture, an inlet at x = 0 and an outlet at x = length with open layers. Driven by the
    hydraulic gradient as a body force (default 1e-3: the cubic law gives a mean velocity of
    0.82 mm/s, Re 0.8) or by a prescribed inlet velocity.

    Arguments:
        gradient: hydraulic gradient dh/dx for driving "body-force" [-], > 0
        inlet_velocity: mean inlet velocity for driving "velocity" [m/s] (None: not velocity-driven)
        aperture: distance between the plates [m], > 0
        length: plate length [m], > 0
        n_across: particles across the aperture, integer >= 4
        dx: particle spacing [m], > 0 (None: aperture / n_across)
        driving: what drives the flow, one of body-force, velocity
        profile: inlet velocity profile for driving "velocity", one of poiseuille, uniform
        density: reference density rho0 [kg/m^3], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("aperture", aperture)
    positive("length", length)
    check_choices(driving, profile)
    dx = _dx_from(dx, n_across, aperture)
    numerics = numerics_for("parallel-plates", scheme, dx, numerics_kwargs)
    check_size("parallel-plates", length * aperture, 2 * length, numerics)
    dom = from_geometry(geometry.parallel_plates, length=length, aperture=aperture, dx=dx, **kernel_reach(numerics))
    xs = [0.25 * length, 0.5 * length, 0.75 * length]
    return case_from_domain(dom, numerics, "parallel-plates", driving, inlet_velocity, gradient, profile=profile,
                            density=density, viscosity=viscosity,
                            sections=_channel_sections(xs, lambda x: 0.0, lambda x: aperture),
                            info={"aperture": aperture, "length": length, "mechanical_aperture": aperture},
                            probe=(0.5 * length, np.unique(dom.fluid.points[:, 1])))


def varying_aperture_walls(a: float):
    """(y_lower(x), y_upper(x)) of eq. 17 [m]."""
    def lower(x):
        return a * np.cos(2000.0 * np.pi * np.asarray(x) + 0.00025)

    def upper(x):
        return VA_APERTURE - lower(x)

    return lower, upper


def varying_aperture_case(
    a: float = 0.0,
    gradient: float = 3.0e-3,
    inlet_velocity: float | None = None,
    length: float = VA_LENGTH,
    n_across: int = 30,
    dx: float | None = None,
    driving: str = "body-force",
    profile: str = "poiseuille",
    inflow_ramp_time: float = 0.0,
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """The varying-aperture fracture of the paper's eq. 17 (section 5.1): walls y = a cos(2000 pi x
    + 0.00025) and 0.75 mm minus that, so the mechanical aperture e(x) = 0.75 mm - 2 a cos(2000 pi
    x + 0.00025) has the mean 0.75 mm (a = 0: parallel plates 0.75 mm apart). Driven by the
    hydraulic gradient as a body force (default 3e-3: the cubic law at e = 0.75 mm gives
    1.4 mm/s, Re 1.0) or by a prescribed inlet velocity.

    Arguments:
        a: amplitude of the walls' cosine [m], >= 0 (below 0.375 mm, where the walls would cross)
        gradient: hydraulic gradient dh/dx for driving "body-force" [-], > 0
        inlet_velocity: mean inlet velocity for driving "velocity" [m/s] (None: not velocity-driven)
        length: fracture length [m], > 0
        n_across: particles across the mean aperture 0.75 mm, integer >= 4 (30: the paper's 0.025 mm)
        dx: particle spacing [m], > 0 (None: 0.75 mm / n_across)
        driving: what drives the flow, one of body-force, velocity
        profile: inlet velocity profile for driving "velocity", one of poiseuille, uniform
        inflow_ramp_time: the inlet velocities (driving velocity) rise from zero over this time [s], >= 0 (0: at once)
        density: reference density rho0 [kg/m^3], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    if isinstance(a, bool) or not (isinstance(a, (int, float)) and math.isfinite(a) and a >= 0):
        raise ParameterError(f"amplitude a must be >= 0 [m], got {a!r}")
    positive("length", length)
    check_choices(driving, profile)
    dx = _dx_from(dx, n_across, VA_APERTURE, "mean aperture")
    narrowest = VA_APERTURE - 2.0 * a
    if narrowest <= 0:
        raise ParameterError(f"amplitude a = {a:g} m makes the walls cross: the aperture 0.75 mm - 2 a cos(2000 pi x "
                             f"+ 0.00025) falls to {narrowest:.3g} m where the cosine is 1; a must be below "
                             f"{VA_APERTURE / 2:g} m")
    if narrowest < MIN_ACROSS * dx * (1 - 1e-9):
        raise ParameterError(f"amplitude a = {a:g} m leaves a narrowest aperture of {narrowest:.3g} m = "
                             f"{narrowest / dx:.2g} dx, under the {MIN_ACROSS} dx a gap needs (dx = {dx:.3g} m): "
                             f"lower a or raise n_across")
    numerics = numerics_for("varying-aperture", scheme, dx, numerics_kwargs)
    check_size("varying-aperture", length * VA_APERTURE, 2 * length * (1 + 4 * math.pi * a / 1e-3), numerics)
    dom = from_geometry(geometry.varying_aperture, a, length=length, dx=dx, **kernel_reach(numerics))
    lower, upper = varying_aperture_walls(a)
    xs = np.linspace(0.0, length, 7)[1:-1]                 # 5 sections away from the ports
    x = np.linspace(0.0, length, 4001)
    e = upper(x) - lower(x)
    probe_x = 0.5 * length
    probe_y = np.linspace(float(lower(probe_x)), float(upper(probe_x)), 2 * round(VA_APERTURE / dx) + 1)[1:-1]
    return case_from_domain(dom, numerics, f"varying-aperture(a={a:g})", driving, inlet_velocity, gradient,
                            profile=profile, density=density, viscosity=viscosity,
                            inflow_ramp_time=inflow_ramp_time, length_scale=float(e.min()),
                            # each section's slab spans one wavelength: Q is the same at every x,
                            # so its mean over a period is Q, whatever the wall's phase at the
                            # section, while a few-dx slab reads the rounding of the particle
                            # columns to the local aperture (tests/test_fracture_cases.py)
                            sections=_channel_sections(xs, lower, upper, margin=2.0 * a + 2.0 * dx,
                                                       half_thickness=VA_WAVELENGTH / 2),
                            info={"a": a, "length": length, "mechanical_aperture": float(e.mean()),
                                  "min_aperture": float(e.min()), "max_aperture": float(e.max()),
                                  # the local cubic law's effective aperture (1 / mean(1/e^3))^(1/3)
                                  "local_cubic_law_aperture": float(np.mean(e ** -3.0) ** (-1.0 / 3.0))},
                            probe=(probe_x, probe_y))


def _walled_lengths(alpha_deg, width, branch_length) -> dict:
    """Length [m] of each branch's straight part, measured from its port inward: the part
    where both its walls run parallel to its axis (the sections sit half way along it, the
    pressure fits between 20 % and 80 % of it).

    'left', 'down', 'up': ``branch_length`` (their walls run from the junction corners to the
    port). 'right' (docs/geometry.md, the rotated branch): walls from the junction corners
    (w/2, -w/2) and (w/2, +w/2) along u = (cos a, -sin a), outlet perpendicular to u at
    ``branch_length`` from the mouth centre (w/2, 0). Along u from the mouth centre the corners
    sit at s = +-(w/2) sin a, so both walls exist from s = (w/2) |sin a| to the outlet:
    ``branch_length - (w/2) |sin a|``. The down branch's right wall ends at the corner
    (w/2, -w/2), where the rotated lower wall starts, so 'down' keeps its full length."""
    out = {name: float(branch_length) for name in ("left", "down", "up", "right")}
    if alpha_deg:
        out["right"] = float(branch_length - 0.5 * width * abs(math.sin(math.radians(alpha_deg))))
    return out


def _intersection_sections(domain, walled):
    """A cross-section across each branch, half way along its straight part (``walled``: its
    length from the port), parallel to the port, so perpendicular to the branch axis and
    spanning the branch's walls; normal = the flow direction of the port (into the domain at
    inlets, out of it at outlets)."""
    out = []
    for port in domain.ports:
        centre = port.centre - port.outward * 0.5 * walled[port.name]
        half = 0.5 * port.width * port.tangent
        out.append((port.name, tuple(centre - half), tuple(centre + half), tuple(port.direction)))
    return out


def _intersection_case(dom, alpha, width, branch_length, numerics, driving, inlet_velocity, profile, density,
                       viscosity, name, inflow_ramp_time):
    if driving != "velocity":
        raise ParameterError(f"{name}: an intersection is driven by its inlet velocities (driving 'velocity')")
    walled = _walled_lengths(alpha, width, branch_length)
    case = case_from_domain(dom, numerics, name, "velocity", inlet_velocity, profile=profile, density=density,
                            viscosity=viscosity,
                            sections=_intersection_sections(dom, walled),
                            info={"width": width, "branch_length": branch_length, "alpha_deg": alpha,
                                  "walled_length": walled,
                                  "mechanical_aperture": width},
                            inflow_ramp_time=inflow_ramp_time)
    return case


def orthogonal_intersection_case(
    inlet_velocity=1.0e-3,
    width: float = 0.5e-3,
    branch_length: float = 1.0e-3,
    n_across: int = 20,
    dx: float | None = None,
    profile: str = "poiseuille",
    driving: str = "velocity",
    inflow_ramp_time: float = 0.0,
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """The orthogonal intersection of the paper's section 5.2: four branches of width 0.5 mm and
    1 mm long meeting in a square; the inlets 'left' and 'down' carry the mean velocity
    inlet_velocity, the outlets 'right' and 'up' hold p = 0.

    Arguments:
        inlet_velocity: mean velocity of each inlet [m/s], > 0 (or a table inlet name -> velocity)
        width: width of every branch [m], > 0
        branch_length: length of each branch beyond the junction square [m], > 0
        n_across: particles across a branch, integer >= 4
        dx: particle spacing [m], > 0 (None: width / n_across)
        profile: inlet velocity profile, one of poiseuille, uniform
        driving: what drives the flow, one of velocity
        inflow_ramp_time: the inlet velocities rise from zero over this time [s], >= 0 (0: an impulsive start)
        density: reference density rho0 [kg/m^3], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    check_choices(driving, profile, ("velocity",))
    positive("width", width)
    positive("branch_length", branch_length)
    dx = _dx_from(dx, n_across, width, "branch width")
    numerics = numerics_for("orthogonal-intersection", scheme, dx, numerics_kwargs)
    check_size("orthogonal-intersection", width * (4 * branch_length + width), 8 * branch_length, numerics)
    dom = from_geometry(geometry.orthogonal_intersection, width=width, branch_length=branch_length, dx=dx,
                  **kernel_reach(numerics))
    return _intersection_case(dom, 0.0, width, branch_length, numerics, driving, inlet_velocity, profile, density,
                              viscosity, "orthogonal-intersection", inflow_ramp_time)


def asymmetric_intersection_case(
    alpha_deg: float = 45.0,
    inlet_velocity=1.0e-3,
    width: float = 0.5e-3,
    branch_length: float = 1.0e-3,
    n_across: int = 20,
    dx: float | None = None,
    profile: str = "poiseuille",
    driving: str = "velocity",
    inflow_ramp_time: float = 0.0,
    density: float = exact.RHO_WATER,
    viscosity: float = exact.MU_WATER,
    scheme: str = "default",
    **numerics_kwargs,
) -> Case:
    """The asymmetric intersection of the paper's section 5.3: the orthogonal intersection with
    the right (outlet) branch rotated clockwise by alpha_deg about its mouth (30, 45 and 60 deg in
    the paper; docs/geometry.md shows the sense), so its normal aperture is width cos(alpha).

    Arguments:
        alpha_deg: rotation of the right branch, clockwise [deg], >= 0 (below 90)
        inlet_velocity: mean velocity of each inlet [m/s], > 0 (or a table inlet name -> velocity)
        width: width of every branch [m], > 0
        branch_length: length of each branch beyond the junction square [m], > 0
        n_across: particles across a branch, integer >= 4
        dx: particle spacing [m], > 0 (None: width / n_across)
        profile: inlet velocity profile, one of poiseuille, uniform
        driving: what drives the flow, one of velocity
        inflow_ramp_time: the inlet velocities rise from zero over this time [s], >= 0 (0: an impulsive start)
        density: reference density rho0 [kg/m^3], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    if isinstance(alpha_deg, bool) or not isinstance(alpha_deg, (int, float)) or not math.isfinite(alpha_deg):
        raise ParameterError(f"alpha_deg must be a number of degrees, got {alpha_deg!r}")
    if not 0.0 <= alpha_deg < 90.0:
        raise ParameterError(f"alpha_deg must be >= 0 and below 90 [deg], got {alpha_deg!r}")
    check_choices(driving, profile, ("velocity",))
    positive("width", width)
    positive("branch_length", branch_length)
    dx = _dx_from(dx, n_across, width, "branch width")
    numerics = numerics_for("asymmetric-intersection", scheme, dx, numerics_kwargs)
    check_size("asymmetric-intersection", width * (4 * branch_length + width), 8 * branch_length, numerics)
    dom = from_geometry(geometry.asymmetric_intersection, float(alpha_deg), width=width, branch_length=branch_length,
                  dx=dx, **kernel_reach(numerics))
    return _intersection_case(dom, float(alpha_deg), width, branch_length, numerics, driving, inlet_velocity,
                              profile, density, viscosity, f"asymmetric-intersection(alpha={alpha_deg:g})",
                              inflow_ramp_time)


from .polyline import polyline_case  # noqa: E402  (a user's fracture, in its own module)

__all__ = ["parallel_plates_case", "varying_aperture_case", "orthogonal_intersection_case",
           "asymmetric_intersection_case", "polyline_case", "varying_aperture_walls", "VA_APERTURE", "VA_LENGTH"]
