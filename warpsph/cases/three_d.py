"""3D cases (dim = 3): start-up Poiseuille and Couette flow between plates periodic in x and
y, and steady flow in a rectangular duct periodic along x; :func:`case_from_domain3d` turns
any ``geometry.ParticleDomain3D`` into a Case (the rough fractures use it too,
:mod:`.rough_fracture`).

The particles are geometry's (``geometry/domain3d.py``): columns of evenly spaced chains
between the plates, one lattice through the duct and its four wall blocks (the edge blocks
once, so the corners have neither gaps nor double layers). The fluid is given as
``FluidParams`` is: ``density`` rho0 [kg/m^3] and the dynamic ``viscosity`` mu [Pa s].
"""

from __future__ import annotations

import math

import numpy as np

import geometry

from .. import exact
from ..builder import ParticleArrays
from ..case import Case
from ..errors import require_nonnegative
from ..kinds import FLUID, WALL
from ..params import FlowScales, FluidParams, NumericsParams
from ..resolved import resolve
from .arguments import numerics_for, positive, spacing
from .domain_case import from_geometry


def periodic_box(domain) -> tuple:
    """((lo, L) | None) per axis of the domain's periodic box, as ``resolve(periodic=...)`` takes it."""
    return tuple((float(domain.box_lo[a]), float(domain.box_hi[a] - domain.box_lo[a])) if domain.periodic[a]
                 else None for a in range(3))


def min_periodic_cells(numerics: NumericsParams) -> int:
    """The fewest dx along a periodic axis: just over 2 (support + skin), the images' condition."""
    return math.ceil(2.2 * (numerics.support_radius + 0.1 * numerics.dx) / numerics.dx) + 1


def plane_mesh(corners) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (4, 3), faces (2, 3)) of the quadrilateral with ``corners`` in order."""
    return np.asarray(corners, dtype=np.float64), np.array([[0, 1, 2], [0, 2, 3]])


def case_from_domain3d(domain, params, name: str, info: dict, wall_velocity=None, probe=None, exact_velocity=None,
                       surfaces=(), velocity=None) -> Case:
    """A Case of a ``geometry.ParticleDomain3D``: FLUID and WALL particles with masses rho0 *
    volume, the domain's periodic box, the hash-grid extent around it.

    wall_velocity: (N, 3) prescribed velocities [m/s] (default rest); velocity: (N, 3) initial
    velocities [m/s] (default rest); probe: (points (M, 3),
    coordinate (M,)) of the velocity profile [m]; exact_velocity: u_x(coordinate, t) [m/s];
    surfaces: [(name, vertices (V, 3), faces (F, 3))] wall meshes for the output.
    """
    kind = np.where(domain.kind == geometry.FLUID, FLUID, WALL)
    particles = ParticleArrays(position=domain.positions, kind=kind, volume=domain.volume, velocity=velocity,
                               wall_velocity=wall_velocity, wall_offset=domain.wall_offset)
    margin = (domain.n_layers + 2) * domain.dx
    extent = (domain.box_lo - margin, domain.box_hi + margin)
    points, coordinate = (None, None) if probe is None else probe
    full_info = {"case": name, "domain": domain.name, "dim": 3, "dx": domain.dx, "wall_layers": domain.n_layers,
                 "n_fluid": domain.n_fluid, "n_wall": domain.n_wall,
                 "periodic": [bool(p) for p in domain.periodic],
                 "box": [domain.box_lo.tolist(), domain.box_hi.tolist()]}
    full_info.update(info)
    return Case(name=name, particles=particles, params=params, extent=extent, probe_y=coordinate,
                probe_points=points, exact=exact_velocity, info=full_info, domain=domain,
                surfaces=tuple(surfaces))


def _plates(name: str, n_across: int, gap: float, length, viscosity, density, body_force, top_velocity, series,
            scheme, numerics_kwargs) -> Case:
    dx = spacing(gap, n_across)
    require_nonnegative("body_force", body_force)
    fluid = FluidParams(density=density, viscosity=viscosity)
    nu = fluid.kinematic_viscosity
    numerics = numerics_for(name, scheme, dx, numerics_kwargs, dim=3)
    n_along = max(min_periodic_cells(numerics), 0 if length is None else round(positive("length", length) / dx))
    L = n_along * dx
    domain = from_geometry(geometry.parallel_plates_3d, gap, L, L, dx, numerics.support_radius,
                           n_layers=numerics.wall_layers)
    velocity_scale = max(top_velocity, body_force * gap * gap / (8.0 * nu))
    scales = FlowScales(velocity=velocity_scale, length=gap, body_force=body_force)
    params = resolve(fluid, numerics, scales, body_force=(body_force, 0.0, 0.0), periodic=periodic_box(domain))
    wall_velocity = np.zeros((len(domain), 3))
    wall_velocity[domain.part == domain.parts.index("upper surface"), 0] = top_velocity
    z = (np.arange(n_across) + 0.5) * dx
    xy = np.floor(0.5 * n_along) * dx  # between two columns, as the 2D probe line
    points = np.column_stack([np.full(n_across, xy), np.full(n_across, xy), z])
    surfaces = [(part, *plane_mesh([[0, 0, h], [L, 0, h], [L, L, h], [0, L, h]]))
                for part, h in (("lower surface", 0.0), ("upper surface", gap))]
    info = {"gap": gap, "n_across": n_across, "n_along": n_along, "length": L, "width": L,
            "kinematic_viscosity": nu, "body_force": body_force, "plate_velocity": top_velocity}
    return case_from_domain3d(domain, params, name, info, wall_velocity=wall_velocity, probe=(points, z),
                              exact_velocity=lambda zz, t: series(zz, t, nu), surfaces=surfaces)


def poiseuille_3d(n_across: int = 20, gap: float = 1.0e-3, length: float | None = None,
                  body_force: float = 2.0e-4, viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER,
                  scheme: str = "default", **numerics_kwargs) -> Case:
    """3D start-up Poiseuille flow between plates at z = 0 and z = gap, periodic in x and y,
    driven by a body force along x from rest (Morris et al.'s parameters by default: 1 mm gap,
    water, F = 2e-4 m/s^2, u_max = 2.5e-5 m/s). Exact: Morris et al.'s series, as in 2D.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: side of the periodic box in x and y [m], > 0 (None: the shortest the periodic images allow)
        body_force: driving acceleration along x [m/s^2], >= 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    return _plates("poiseuille_3d", n_across, gap, length, viscosity, density, body_force, 0.0,
                   lambda z, t, nu: exact.poiseuille_velocity(z, t, body_force, nu, gap), scheme, numerics_kwargs)


def couette_3d(n_across: int = 20, gap: float = 1.0e-3, length: float | None = None,
               plate_velocity: float = 2.5e-5, viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER,
               scheme: str = "default", **numerics_kwargs) -> Case:
    """3D start-up Couette flow between plates periodic in x and y: the upper plate z = gap moves
    along x from t = 0. Exact: Morris et al.'s series, as in 2D.

    Arguments:
        n_across: particles across the gap, integer >= 4
        gap: distance between the plates [m], > 0
        length: side of the periodic box in x and y [m], > 0 (None: the shortest the periodic images allow)
        plate_velocity: velocity of the upper plate along x [m/s], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("plate_velocity", plate_velocity)
    return _plates("couette_3d", n_across, gap, length, viscosity, density, 0.0, plate_velocity,
                   lambda z, t, nu: exact.couette_velocity(z, t, plate_velocity, nu, gap), scheme, numerics_kwargs)


def duct_flow_rate(width: float, height: float, body_force: float, nu: float, terms: int = 200) -> float:
    """Steady volume flow rate Q [m^3/s] through a rectangular duct width x height driven by a
    body force F [m/s^2] along it (White, Viscous Fluid Flow, eq. 3-48, half-sides a, b):

        Q = 4 b a^3 F / (3 nu) [1 - (192 a / (pi^5 b)) sum_{n odd} tanh(n pi b / (2 a)) / n^5],

    with a = the half of the smaller side (the series converges fastest that way round). For
    b >> a it tends to the plates' 2 b (2a)^3 F / (12 nu): the bracket to 1 - 0.63 a / b."""
    for name, value in (("width", width), ("height", height), ("body_force", body_force), ("nu", nu)):
        positive(name, value)
    a, b = 0.5 * min(width, height), 0.5 * max(width, height)
    n = np.arange(1, 2 * terms, 2, dtype=np.float64)
    series = np.sum(np.tanh(n * np.pi * b / (2.0 * a)) / n**5)
    return 4.0 * b * a**3 * body_force / (3.0 * nu) * (1.0 - 192.0 * a / (np.pi**5 * b) * series)


def duct_centre_velocity(width: float, height: float, body_force: float, nu: float, terms: int = 200) -> float:
    """Steady velocity on the duct's axis [m/s] (the same series solution at y = z = 0):
    u = (F a^2 / (2 nu)) [1 - (32 / pi^3) sum_{n odd} (-1)^((n-1)/2) / (n^3 cosh(n pi b / (2 a)))]."""
    a, b = 0.5 * min(width, height), 0.5 * max(width, height)
    n = np.arange(1, 2 * terms, 2, dtype=np.float64)
    sign = np.where(((n - 1) // 2) % 2 == 0, 1.0, -1.0)
    x = n * np.pi * b / (2.0 * a)
    series = np.sum(sign * 2.0 * np.exp(-x) / (n**3 * (1.0 + np.exp(-2.0 * x))))  # 1 / cosh(x), no overflow
    return body_force * a * a / (2.0 * nu) * (1.0 - 32.0 / np.pi**3 * series)


def duct_velocity(y, z, width: float, height: float, body_force: float, nu: float, terms: int = 100) -> np.ndarray:
    """Steady velocity u_x(y, z) [m/s] in the duct 0 < y < width, 0 < z < height (the series of
    :func:`duct_centre_velocity`, centred: s = y - W/2, t = z - H/2, a = W/2, b = H/2):
    u = (F / (2 nu)) (a^2 - s^2) - (16 F a^2 / (nu pi^3)) sum_{n odd} (-1)^((n-1)/2)
    cosh(n pi t / (2a)) cos(n pi s / (2a)) / (n^3 cosh(n pi b / (2a)))."""
    a, b = 0.5 * width, 0.5 * height
    s = np.asarray(y, dtype=np.float64) - a
    t = np.asarray(z, dtype=np.float64) - b
    u = body_force / (2.0 * nu) * (a * a - s * s)
    for m in range(terms):
        n = 2 * m + 1
        k = n * np.pi / (2.0 * a)
        # cosh(k t) / cosh(k b) = exp(k (|t| - b)) (1 + exp(-2 k |t|)) / (1 + exp(-2 k b)), no overflow
        ratio = np.exp(k * (np.abs(t) - b)) * (1.0 + np.exp(-2.0 * k * np.abs(t))) / (1.0 + np.exp(-2.0 * k * b))
        u = u - (-1) ** m * 16.0 * body_force * a * a / (nu * np.pi**3 * n**3) * ratio * np.cos(k * s)
    return u


def duct(n_across: int = 20, width: float = 1.0e-3, height: float | None = None, length: float | None = None,
         centre_velocity: float = 1.0e-4, viscosity: float = exact.MU_WATER, density: float = exact.RHO_WATER,
         scheme: str = "default", **numerics_kwargs) -> Case:
    """Steady flow in a rectangular duct 0 < y < width, 0 < z < height (default a 1 mm square),
    periodic along x, driven by the body force that gives the centre velocity on its axis (1e-4
    m/s: F = 1.36e-3 m/s^2 for 1 mm of water). Exact: White's series for the flow rate.

    Arguments:
        n_across: particles across the shorter side, integer >= 4
        width: side along y [m], > 0
        height: side along z [m], > 0 (None: the width)
        length: periodic length along x [m], > 0 (None: the shortest the periodic images allow)
        centre_velocity: steady velocity on the duct's axis [m/s], > 0
        viscosity: dynamic viscosity mu [Pa s], > 0
        density: reference density rho0 [kg/m^3], > 0
        scheme: the named scheme, one of default, paper, delta_plus, delta_plus_tangential, tvf
        **numerics_kwargs: NumericsParams fields (a case file's numerics table: kernel, precision, ...)
    """
    positive("width", width)
    height = width if height is None else positive("height", height)
    dx = spacing(min(width, height), n_across, "duct's shorter side")
    fluid = FluidParams(density=density, viscosity=viscosity)
    nu = fluid.kinematic_viscosity
    numerics = numerics_for("duct", scheme, dx, numerics_kwargs, dim=3)
    n_along = max(min_periodic_cells(numerics), 0 if length is None else round(positive("length", length) / dx))
    L = n_along * dx
    force = positive("centre_velocity", centre_velocity) / duct_centre_velocity(width, height, 1.0, nu)
    domain = from_geometry(geometry.square_duct, width, height, L, dx, numerics.support_radius,
                           n_layers=numerics.wall_layers)
    scales = FlowScales(velocity=centre_velocity, length=min(width, height), body_force=force)
    params = resolve(fluid, numerics, scales, body_force=(force, 0.0, 0.0), periodic=periodic_box(domain))
    y = (np.arange(round(width / dx)) + 0.5) * dx
    points = np.column_stack([np.full(len(y), np.floor(0.5 * n_along) * dx), y, np.full(len(y), 0.5 * height)])
    walls = [("wall y=0", [[0, 0, 0], [L, 0, 0], [L, 0, height], [0, 0, height]]),
             ("wall y=width", [[0, width, 0], [0, width, height], [L, width, height], [L, width, 0]]),
             ("wall z=0", [[0, 0, 0], [0, width, 0], [L, width, 0], [L, 0, 0]]),
             ("wall z=height", [[0, 0, height], [L, 0, height], [L, width, height], [0, width, height]])]
    info = {"width": width, "height": height, "n_across": n_across, "n_along": n_along, "length": L,
            "kinematic_viscosity": nu, "body_force": force, "centre_velocity": centre_velocity,
            "flow_rate_exact": duct_flow_rate(width, height, force, nu)}
    return case_from_domain3d(domain, params, "duct", info, probe=(points, y),
                              surfaces=[(n, *plane_mesh(c)) for n, c in walls])
