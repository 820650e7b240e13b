"""3D particle sets: a fracture between two rough walls, parallel plates and a square duct.

Fracture and plates (periodic in x and y).  The particles stand in columns at the cell centres
((i + 1/2) dx, (j + 1/2) dx) of the Lx x Ly box, so the lattice tiles the periods.  Each column
is one evenly spaced chain z = z_lower + (m + 1/2) s_c: the n_c = round(e_c / dx) fluid
particles fill the aperture e_c exactly (s_c = e_c / n_c, within dx/(2 n_c) of dx), and the
same chain continues beyond each wall as its dummy layers, so every wall lies midway between
its last fluid particle and its first dummy and the dummies follow the surface.  Volumes are
dx^2 s_c (dx^3 where the aperture is a whole number of dx, as for the plates).

Depth of the dummies: at least n_layers = ceil(support / dx) behind each wall, and deeper
wherever a neighbouring column's fluid reaches further: the chain below column c goes down
to min over columns c' within the support radius R of (lowest fluid of c') - sqrt(R^2 - r^2)
(a min-plus erosion over the column grid, periodic), so a steep wall has no gaps in the
support of the fluid above its foot.  Columns never overlap, so there are no double layers.

Square duct (periodic in x): one lattice at (i + 1/2) dx over the fluid box and n_layers beyond
each of the four walls; the edge blocks (beyond two walls) are part of the same lattice, so the
corners are filled exactly once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .contacts import ContactReport, treat_contacts
from .errors import GeometryError
from .height_maps import FractureSurfaces, HeightMap

# Particle kind codes: the same integers as warpsph.kinds.ParticleKind (FLUID = 0, WALL = 1),
# mirrored here because geometry/ imports nothing of warpsph.
FLUID = 0
WALL = 1

#: relative tolerance for "a whole number of dx"
_MULTIPLE_RTOL = 1e-9


@dataclass(frozen=True)
class ParticleDomain3D:
    """Particles of a 3D domain as plain arrays (SI units).

    positions (N, 3) [m]; kind (N,) FLUID/WALL; volume (N,) [m^3] (mass = rho0 * volume);
    layer (N,): 0 for fluid, k for the k-th dummy behind a wall (0 nearest); part (N,): -1 for
    fluid, else an index into parts; periodic: which axes are periodic, with period box_hi - box_lo
    (particles in [box_lo, box_hi) there); box_lo/box_hi along other axes bound the particles.
    Fracture/plates also carry the wall heights and the aperture (ny, nx) at the column centres
    as used (after the contact treatment; 0 at solid columns) and the ContactReport.
    wall_offset (N, 3) [m]: from each dummy to the nearest point of its wall (its depth along the
    wall's normal into the fluid) where the walls are planes: the duct (zero in its edge blocks,
    behind two walls) and flat plates; None for rough walls, where the offset along the vertical
    is not the normal one (the second-order dummy model blew up on them, docs/physics.md).
    """

    name: str
    dx: float
    support: float
    n_layers: int
    positions: np.ndarray
    kind: np.ndarray
    volume: np.ndarray
    layer: np.ndarray
    part: np.ndarray
    parts: tuple
    periodic: tuple
    box_lo: np.ndarray
    box_hi: np.ndarray
    lower: np.ndarray | None = None
    upper: np.ndarray | None = None
    aperture: np.ndarray | None = None
    contact: ContactReport | None = None
    wall_offset: np.ndarray | None = None

    def __post_init__(self):
        for f in ("positions", "kind", "volume", "layer", "part", "box_lo", "box_hi", "lower", "upper", "aperture",
                  "wall_offset"):
            a = getattr(self, f)
            if a is not None:
                a = np.ascontiguousarray(a)
                a.setflags(write=False)
                object.__setattr__(self, f, a)

    def __len__(self):
        return len(self.positions)

    @property
    def n_fluid(self) -> int:
        return int((self.kind == FLUID).sum())

    @property
    def n_wall(self) -> int:
        return int((self.kind == WALL).sum())

    @property
    def period(self) -> np.ndarray:
        """(3,) period along each periodic axis [m], 0 along the others."""
        return np.where(self.periodic, self.box_hi - self.box_lo, 0.0)

    def surface(self, which: str) -> HeightMap:
        """The lower or upper wall as a HeightMap over the column grid (for meshes: .triangles())."""
        z = {"lower": self.lower, "upper": self.upper}.get(which)
        if z is None:
            raise GeometryError(f"{self.name}: no {which!r} surface (a fracture/plates domain has 'lower', 'upper')")
        return HeightMap(z, *(self.box_hi - self.box_lo)[:2], f"{which} surface")


def _cells(length: float, dx: float, what: str, name: str) -> int:
    n = int(round(length / dx))
    if n < 1 or abs(n * dx - length) > _MULTIPLE_RTOL * length:
        raise GeometryError(f"{name}: {what} = {length:.6e} m is not a whole number of dx = {dx:.6e} m "
                            f"({what}/dx = {length / dx:.6g}); the lattice must tile it")
    return n


def _check_spacing(dx, support, name):
    if not (dx > 0 and support > 0):
        raise GeometryError(f"{name}: need dx > 0 and support > 0, got dx = {dx}, support = {support}")


def check_period(length: float, support: float, what: str, name: str) -> None:
    """A periodic length must be at least twice the kernel support (no particle meets itself)."""
    if length < 2 * support * (1 - _MULTIPLE_RTOL):
        raise GeometryError(f"{name}: periodic length {what} = {length:.4e} m is shorter than twice the "
                            f"kernel support (2 x {support:.4e} = {2 * support:.4e} m)")


def _layers(n_layers, dx, support):
    return int(np.ceil(support / dx - 1e-9)) if n_layers is None else int(n_layers)


def fracture_domain(surfaces: FractureSurfaces, dx: float, support: float, *, n_layers: int | None = None,
                    contact: str = "clip", min_aperture: float | None = None,
                    name: str | None = None) -> ParticleDomain3D:
    """Fluid between two periodic rough walls and the dummy layers behind them.

    surfaces: the two walls on one periodic grid (resampled bilinearly to the dx column grid
        unless it is that grid); Lx and Ly must be whole numbers of dx and >= 2 support.
    support: kernel support radius [m]; n_layers: minimum dummy layers (default ceil(support/dx)).
    contact: "clip" | "obstacle" | "error" for columns with aperture < min_aperture (default 4 dx);
        see geometry/contacts.py.
    """
    name = name or surfaces.name
    _check_spacing(dx, support, name)
    nx, ny = _cells(surfaces.Lx, dx, "Lx", name), _cells(surfaces.Ly, dx, "Ly", name)
    check_period(surfaces.Lx, support, "Lx", name)
    check_period(surfaces.Ly, support, "Ly", name)
    mean_e = surfaces.mean_aperture
    if dx > 0.25 * mean_e * (1 + 1e-12):
        raise GeometryError(f"{name}: dx = {dx:.4e} m is larger than a quarter of the mean aperture "
                            f"<e> = {mean_e:.4e} m (the scheme needs at least 4 particles across)")
    min_aperture = 4.0 * dx if min_aperture is None else float(min_aperture)
    if min_aperture < 4.0 * dx * (1 - 1e-12):
        raise GeometryError(f"{name}: min_aperture = {min_aperture:.4e} m is below 4 dx = {4 * dx:.4e} m")
    grid = surfaces.resampled(nx, ny)
    lo, up, solid, report = treat_contacts(grid.lower.z, grid.upper.z, (dx, dx), min_aperture, contact, name)
    n_layers = _layers(n_layers, dx, support)
    pos, kind, vol, layer, part, offset = _column_particles(lo, up, solid, dx, support, n_layers)
    lo_box = np.array([0.0, 0.0, pos[:, 2].min() - 0.5 * dx])
    hi_box = np.array([nx * dx, ny * dx, pos[:, 2].max() + 0.5 * dx])
    aperture = np.where(solid, 0.0, up - lo)
    flat = not solid.any() and np.ptp(lo) == 0.0 and np.ptp(up) == 0.0
    return ParticleDomain3D(name, float(dx), float(support), n_layers, pos, kind, vol, layer, part,
                            ("lower surface", "upper surface", "contact"), (True, True, False), lo_box, hi_box,
                            lo, up, aperture, report, offset if flat else None)


def _support_stencil(dx, support):
    m = int(np.ceil(support / dx))
    di, dj = np.meshgrid(np.arange(-m, m + 1), np.arange(-m, m + 1), indexing="ij")
    r = dx * np.hypot(di, dj).ravel()
    keep = r < support
    return di.ravel()[keep], dj.ravel()[keep], np.sqrt(support ** 2 - r[keep] ** 2)


def _column_particles(lo, up, solid, dx, support, n_layers):
    """Chains z = lo + (m + 1/2) s per column (see the module docstring); arrays sorted fluid first."""
    ny, nx = lo.shape
    e = up - lo
    n_fluid = np.where(solid, 0, np.rint(e / dx)).astype(np.int64)
    s = np.where(solid, dx, e / np.maximum(n_fluid, 1))
    z_first = np.where(solid, np.inf, lo + 0.5 * s)          # lowest fluid particle of each column
    z_last = np.where(solid, -np.inf, up - 0.5 * s)          # highest
    need_lo = np.full(lo.shape, np.inf)
    need_hi = np.full(lo.shape, -np.inf)
    for di, dj, reach in zip(*_support_stencil(dx, support)):
        need_lo = np.minimum(need_lo, np.roll(z_first, (-dj, -di), axis=(0, 1)) - reach)
        need_hi = np.maximum(need_hi, np.roll(z_last, (-dj, -di), axis=(0, 1)) + reach)

    def count(depth):       # chain sites (k + 1/2) s strictly inside `depth`
        x = np.where(np.isfinite(depth), depth / s - 0.5, 0.0)
        return np.maximum(np.ceil(x - 1e-9), 0).astype(np.int64)

    floor = np.where(solid, 0, n_layers)
    n_lo = np.maximum(count(lo - need_lo), floor)
    n_up = np.maximum(count(need_hi - up), floor)
    total = (n_lo + n_fluid + n_up).ravel()
    col = np.repeat(np.arange(nx * ny), total)
    m = np.arange(total.sum()) - np.repeat(np.cumsum(total) - total, total) - n_lo.ravel()[col]
    nf = n_fluid.ravel()[col]
    sc = s.ravel()[col]
    j, i = np.divmod(col, nx)
    pos = np.column_stack([(i + 0.5) * dx, (j + 0.5) * dx, lo.ravel()[col] + (m + 0.5) * sc])
    is_fluid = (m >= 0) & (m < nf)
    kind = np.where(is_fluid, FLUID, WALL).astype(np.int32)
    layer = np.where(m < 0, -m - 1, np.where(is_fluid, 0, m - nf)).astype(np.int32)
    part = np.where(is_fluid, -1, np.where(m < 0, 0, 1)).astype(np.int32)
    part[solid.ravel()[col]] = 2
    vol = dx * dx * sc
    offset = np.zeros_like(pos)      # vertical, to the column's own surface (the normal one on flat walls)
    offset[:, 2] = np.where(part == 0, lo.ravel()[col] - pos[:, 2], np.where(part == 1, up.ravel()[col] - pos[:, 2], 0.0))
    order = np.argsort(kind, kind="stable")
    return pos[order], kind[order], vol[order], layer[order], part[order], offset[order]


def parallel_plates_3d(aperture: float, Lx: float, Ly: float, dx: float, support: float, *,
                       n_layers: int | None = None) -> ParticleDomain3D:
    """Plates z = 0 and z = aperture, periodic in x and y; the lattice (dx, dx, aperture / round(aperture/dx))."""
    name = "parallel_plates_3d"
    _check_spacing(dx, support, name)
    nx, ny = _cells(Lx, dx, "Lx", name), _cells(Ly, dx, "Ly", name)
    surfaces = FractureSurfaces.from_arrays(np.zeros((ny, nx)), np.full((ny, nx), float(aperture)), Lx, Ly, name)
    return fracture_domain(surfaces, dx, support, n_layers=n_layers, contact="error", name=name)


def square_duct(width: float, height: float, length: float, dx: float, support: float, *,
                n_layers: int | None = None) -> ParticleDomain3D:
    """A rectangular duct 0 < y < width, 0 < z < height, periodic along x over `length` [m]."""
    name = "square_duct"
    _check_spacing(dx, support, name)
    nx = _cells(length, dx, "length", name)
    ny, nz = _cells(width, dx, "width", name), _cells(height, dx, "height", name)
    check_period(length, support, "length", name)
    if min(ny, nz) < 4:
        raise GeometryError(f"{name}: width and height must be at least 4 dx, got {ny} dx x {nz} dx")
    n = _layers(n_layers, dx, support)
    i, j, k = np.meshgrid(np.arange(nx), np.arange(-n, ny + n), np.arange(-n, nz + n), indexing="ij")
    i, j, k = i.ravel(), j.ravel(), k.ravel()
    pos = (np.column_stack([i, j, k]) + 0.5) * dx
    ly = np.where(j < 0, -j - 1, np.where(j >= ny, j - ny, -1))     # layer behind a y wall, -1 inside
    lz = np.where(k < 0, -k - 1, np.where(k >= nz, k - nz, -1))
    kind = np.where((ly < 0) & (lz < 0), FLUID, WALL).astype(np.int32)
    part = np.full(len(pos), -1, np.int32)
    part[(ly >= 0) & (j < 0)] = 0
    part[(ly >= 0) & (j >= ny)] = 1
    part[(lz >= 0) & (k < 0)] = 2
    part[(lz >= 0) & (k >= nz)] = 3
    part[(ly >= 0) & (lz >= 0)] = 4
    layer = np.maximum(np.maximum(ly, lz), 0).astype(np.int32)
    offset = np.zeros_like(pos)      # to the one wall a dummy is behind; none for the edge blocks
    offset[:, 1] = np.where(part == 0, -pos[:, 1], np.where(part == 1, width - pos[:, 1], 0.0))
    offset[:, 2] = np.where(part == 2, -pos[:, 2], np.where(part == 3, height - pos[:, 2], 0.0))
    order = np.argsort(kind, kind="stable")
    box_lo = np.array([0.0, -n * dx, -n * dx])
    box_hi = np.array([length, width + n * dx, height + n * dx])
    return ParticleDomain3D(name, float(dx), float(support), n, pos[order], kind[order],
                            np.full(len(pos), dx ** 3), layer[order], part[order],
                            ("wall y=0", "wall y=width", "wall z=0", "wall z=height", "edges"),
                            (True, False, False), box_lo, box_hi, wall_offset=offset[order])


def _periodic_tree(domain: ParticleDomain3D, points):
    """cKDTree over all particles with the periodic axes wrapped (the others padded far apart)."""
    lo = domain.box_lo
    span = domain.box_hi - lo
    box = np.where(domain.periodic, span, 4 * span + 8 * domain.support)
    shift = np.where(domain.periodic, 0.0, 2 * domain.support + span)
    wrap = np.where(domain.periodic, span, np.inf)

    def prep(p):
        q = p - lo
        q = np.where(np.isfinite(wrap), np.mod(q, np.where(np.isfinite(wrap), wrap, 1.0)), q)
        return q + shift

    return cKDTree(prep(domain.positions), boxsize=box), prep(points)


def kernel_sum(domain: ParticleDomain3D, support: float | None = None, chunk: int = 20000) -> np.ndarray:
    """Sum of volume * W over all particles (fluid and dummies) at every fluid particle (n_fluid,).

    W: the Gaussian kernel with h = support / 3, cut at the support, 3D-normalised; 1 (to 4e-4)
    where the support is full, ~0.5 at a wall without dummies.  A geometry check, not the solver's sum.
    """
    R = domain.support if support is None else float(support)
    h = R / 3.0
    fluid = domain.positions[domain.kind == FLUID]
    tree, q = _periodic_tree(domain, fluid)
    out = np.empty(len(fluid))
    norm = 1.0 / (np.pi ** 1.5 * h ** 3)
    for a in range(0, len(fluid), chunk):
        sub = cKDTree(q[a:a + chunk], boxsize=tree.boxsize)
        d = sub.sparse_distance_matrix(tree, R, output_type="ndarray")      # keeps the self pair (r = 0)
        w = domain.volume[d["j"]] * norm * np.exp(-(d["v"] / h) ** 2)
        out[a:a + chunk] = np.bincount(d["i"], w, len(sub.data))
    return out


def nearest_spacing(domain: ParticleDomain3D) -> np.ndarray:
    """Distance from every particle to its nearest other particle (periodic) [m], (N,)."""
    tree, q = _periodic_tree(domain, domain.positions)
    d, _ = tree.query(q, k=2)
    return d[:, 1]
