"""Flow domains: ports, the assembled boundary, particle generation and checks.

A 2D flow domain is bounded by one closed loop made of open wall curves and
straight port segments (inlets/outlets), plus optional closed obstacles.
:func:`build_domain` chains the parts, orients the loop counter-clockwise
(fluid on the left of every wall), resamples the walls at ~dx, extends every
wall n_layers*dx beyond each port it touches (so entry/exit particles have
walls beside them), and generates the fluid (rows conforming to the walls
plus the lattice), the dummy wall layers and the port layers.  :meth:`FlowDomain.check` validates the result.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ._geom import (nearest_segment, perp_right, point_segment_distance, points_in_polygon,
                    segment_intersections, signed_area, unit)
from .curves import WallCurve
from .errors import GeometryError, fmt_xy
from ._geom import thin
from .sampling import (CLEARANCE_RTOL, CONFORM_CLEAR, CONFORM_ROWS, CONFORM_THIN, ParticleSet,
                       conforming_candidates, lattice_points, port_layer_points, thin_walls,
                       wall_candidates)

#: kernel support radius used by the coverage check [dx]
SUPPORT_RADIUS = 3.3
#: smallest allowed aperture [dx]
MIN_APERTURE = 4.0
#: every point of the dummy band must have a wall/port particle within this [dx]
#: (a complete square layering at dx leaves at most 0.707 dx)
HOLE_RADIUS = 0.85
#: dummies nearer than this [dx] to any wall line are dropped
DUMMY_WALL_CLEARANCE = 0.3
#: check tolerance on the dx/2 clearances
CHECK_RTOL = 1e-6


@dataclass(frozen=True)
class PortSpec:
    """A port as given by the user: segment end points [m], kind and name."""

    p0: tuple
    p1: tuple
    kind: str            # "inlet" | "outlet"
    name: str

    @property
    def label(self) -> str:
        return f"{self.kind} '{self.name}'"


@dataclass(frozen=True)
class Port:
    """An inlet or outlet: a straight segment of the domain boundary.

    p0, p1: (2,) segment end points [m] (counter-clockwise along the boundary)
    direction: (2,) unit flow direction, into the domain for an inlet, out of it for an outlet
    layers: entry particles upstream of an inlet / exit particles downstream of
        an outlet; layer k at (k+1/2) dx beyond the segment, normals = direction
    """

    name: str
    kind: str
    p0: np.ndarray
    p1: np.ndarray
    direction: np.ndarray
    layers: ParticleSet

    @property
    def label(self) -> str:
        return f"{self.kind} '{self.name}'"

    @property
    def width(self) -> float:
        return float(np.linalg.norm(self.p1 - self.p0))

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.p0 + self.p1)

    @property
    def tangent(self) -> np.ndarray:
        return (self.p1 - self.p0) / self.width

    @property
    def outward(self) -> np.ndarray:
        """Unit normal pointing out of the fluid domain."""
        return self.direction if self.kind == "outlet" else -self.direction

    def local_coords(self, points) -> tuple[np.ndarray, np.ndarray]:
        """(s, d) [m]: s along the segment from p0 (in [0, width] across it) and d along direction."""
        rel = np.asarray(points, float).reshape(-1, 2) - self.p0
        return rel @ self.tangent, rel @ self.direction


@dataclass(frozen=True)
class FlowDomain:
    """A 2D SPH flow domain.

    dx: particle spacing [m]
    fluid: fluid particles (the lattice plus near-wall rows conforming to non-aligned walls)
    walls: dummy wall particles, group = index into wall_curves
    wall_curves: resampled WallCurve objects, fluid on their left, extended
        n_layers*dx beyond the ports they touch (the lines the dummies back)
    ports: Port objects (inlets and outlets), group of their layers = index here
    name: case name
    boundary: (K, 2) closed boundary loop(s) of the fluid region (CCW, holes CW),
        as segments boundary_a -> boundary_b
    boundary_part: (K,) int: wall index >= 0, or -(port index + 1)
    n_layers: dummy / port layers
    support_dx: kernel support radius [in dx] the coverage check fills (3.3)
    """

    dx: float
    fluid: ParticleSet
    walls: ParticleSet
    wall_curves: list
    ports: list
    name: str
    boundary_a: np.ndarray = field(repr=False, default=None)
    boundary_b: np.ndarray = field(repr=False, default=None)
    boundary_part: np.ndarray = field(repr=False, default=None)
    n_layers: int = 4
    support_dx: float = SUPPORT_RADIUS

    @property
    def inlets(self) -> list:
        return [p for p in self.ports if p.kind == "inlet"]

    @property
    def outlets(self) -> list:
        return [p for p in self.ports if p.kind == "outlet"]

    @property
    def port_layers(self) -> ParticleSet:
        return ParticleSet.concat(p.layers for p in self.ports)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo (2,), hi (2,)) over all particles [m]."""
        pts = np.vstack([self.fluid.points, self.walls.points, self.port_layers.points])
        return pts.min(axis=0), pts.max(axis=0)

    def part_name(self, part: int) -> str:
        return self.wall_curves[part].name if part >= 0 else self.ports[-part - 1].label

    def check(self) -> None:
        """Raise GeometryError naming the problem, the part and the place (x, y)."""
        check_crossings(self)
        check_aperture(self)
        check_fluid(self)
        check_walls(self)
        check_ports(self)
        check_coverage(self)


# --------------------------------------------------------------------- build
def build_domain(walls, ports, dx: float, n_layers: int = 4, name: str = "domain",
                 obstacles=(), lattice_origin=None, check: bool = True,
                 support_dx: float = SUPPORT_RADIUS) -> FlowDomain:
    """Assemble a FlowDomain.

    walls: open WallCurve objects which, with the port segments, form one
        closed loop (any order and orientation; end points are matched within dx/2).
    ports: PortSpec objects; each must join two wall ends.
    obstacles: closed WallCurve objects inside the fluid (fluid outside them).
    lattice_origin: (2,) the fluid lattice is origin + (i+1/2, j+1/2) dx;
        default: the first boundary vertex.
    support_dx: kernel support radius [in dx] that check() requires the layers to fill.
    """
    dx = float(dx)
    n_layers = int(n_layers)
    if not dx > 0 or n_layers < 1:
        raise GeometryError(f"{name}: need dx > 0 and n_layers >= 1 (got dx={dx}, n_layers={n_layers})")
    walls = list(walls)
    for w in walls:
        if w.closed:
            raise GeometryError(f"{w.name}: a closed wall curve cannot bound a channel; pass it as an obstacle")
    obstacles = [o.require_closed() for o in obstacles]
    ports = list(ports)
    loop = _chain(walls, ports, tol=0.5 * dx)
    # groups follow the order the caller gave walls and ports in, not the loop order
    order = {id(o): i for i, o in enumerate(walls)}
    order.update({id(o): i for i, o in enumerate(ports)})
    # orient counter-clockwise: the fluid is left of every part
    poly = np.vstack([pts[:-1] for _, _, pts in loop])
    if signed_area(poly) < 0:
        loop = [(kind, obj, pts[::-1]) for kind, obj, pts in reversed(loop)]
    wall_objs, port_specs = [None] * len(walls), [None] * len(ports)
    seq = []                                            # ("wall"|"port", index) around the loop
    for kind, obj, pts in loop:
        i = order[id(obj)]
        seq.append((kind, i))
        if kind == "wall":
            wall_objs[i] = WallCurve(pts, False, obj.name).resampled(dx)
        else:
            port_specs[i] = (obj, pts[0].copy(), pts[-1].copy())
    for o in obstacles:                                 # fluid outside: clockwise
        o = o.resampled(dx)
        wall_objs.append(o if signed_area(o.points) < 0 else o.reversed())
    # boundary segments (un-extended), tagged with their part
    seg_a, seg_b, seg_part = [], [], []
    for kind, idx in seq:
        if kind == "wall":
            a, b = wall_objs[idx].segments()
            part = idx
        else:
            _, p0, p1 = port_specs[idx]
            a, b, part = p0[None], p1[None], -(idx + 1)
        seg_a.append(a); seg_b.append(b); seg_part.append(np.full(len(a), part))
    for i in range(len(wall_objs) - len(obstacles), len(wall_objs)):
        a, b = wall_objs[i].segments()
        seg_a.append(a); seg_b.append(b); seg_part.append(np.full(len(a), i))
    seg_a, seg_b, seg_part = np.vstack(seg_a), np.vstack(seg_b), np.concatenate(seg_part)

    origin = seg_a[0] if lattice_origin is None else np.asarray(lattice_origin, float)
    ports_out = [_make_port(spec, p0, p1, k, dx, n_layers, origin)
                 for k, (spec, p0, p1) in enumerate(port_specs)]
    ext_curves = _extend_walls(wall_objs, seq, ports_out, dx, n_layers)
    fluid = _fill_fluid(seg_a, seg_b, seg_part, dx, origin, wall_objs)
    wall_ps = _wall_particles(ext_curves, seg_a, seg_b, ports_out, dx, n_layers)
    dom = FlowDomain(dx, fluid, wall_ps, ext_curves, ports_out, name,
                     seg_a, seg_b, seg_part, n_layers, float(support_dx))
    if check:
        dom.check()
    return dom


def _chain(walls, ports, tol):
    """Order walls and ports into one closed loop; returns [(kind, obj, (K,2) points)]."""
    if not walls:
        raise GeometryError("no wall curves given")
    ends = np.array([[w.points[0], w.points[-1]] for w in walls])        # (W, 2, 2)
    for p in ports:                                                        # each port end on a wall end
        for end in (p.p0, p.p1):
            d = np.linalg.norm(ends - np.asarray(end, float), axis=2)
            if d.min() > tol:
                raise GeometryError(
                    f"{p.label} does not touch the fluid domain: its end {fmt_xy(end)} is "
                    f"{d.min():.3e} m from the nearest wall end")
    parts = [("wall", w, w.points.copy()) for w in walls] + \
            [("port", p, np.array([p.p0, p.p1], float)) for p in ports]
    used = [False] * len(parts)
    loop = [parts[0]]
    used[0] = True
    start = parts[0][2][0]
    while True:
        cur = loop[-1][2][-1]
        best, flip, dbest = None, False, np.inf
        for i, (_, _, pts) in enumerate(parts):
            if used[i]:
                continue
            for fl, end in ((False, pts[0]), (True, pts[-1])):
                d = np.linalg.norm(end - cur)
                if d < dbest:
                    best, flip, dbest = i, fl, d
        d_close = np.linalg.norm(cur - start)
        if len(loop) > 1 and d_close <= tol and (best is None or d_close <= dbest):
            break
        if best is None or dbest > tol:
            raise GeometryError(
                f"the boundary is open after {_label(loop[-1])}: nothing continues it at {fmt_xy(cur)}")
        kind, obj, pts = parts[best]
        pts = pts[::-1].copy() if flip else pts.copy()
        if kind == "port":
            pts[0] = cur                                  # snap ports onto the wall ends
        elif loop[-1][0] == "port":
            loop[-1][2][-1] = pts[0]
        loop.append((kind, obj, pts))
        used[best] = True
    if loop[-1][0] == "port":
        loop[-1][2][-1] = start
    if not all(used):
        left = [_label(p) for p, u in zip(parts, used) if not u]
        where = fmt_xy(parts[used.index(False)][2][0])
        raise GeometryError(f"{', '.join(left)} not connected to the boundary loop (starts at {where})")
    return loop


def _label(part) -> str:
    kind, obj, _ = part
    return obj.name if kind == "wall" else obj.label


def _make_port(spec: PortSpec, p0, p1, index, dx, n_layers, origin) -> Port:
    """The Port for spec on the CCW loop segment p0 -> p1, with its entry/exit layers."""
    if spec.kind not in ("inlet", "outlet"):
        raise GeometryError(f"port '{spec.name}': kind must be 'inlet' or 'outlet', not {spec.kind!r}")
    w = np.linalg.norm(p1 - p0)
    if w < MIN_APERTURE * dx * (1 - CHECK_RTOL):
        raise GeometryError(f"{spec.label}: width {w:.3e} m is smaller than {MIN_APERTURE:g} dx "
                            f"= {MIN_APERTURE * dx:.3e} m at {fmt_xy(0.5 * (p0 + p1))}")
    outward = perp_right((p1 - p0) / w)                  # CCW loop: fluid on the left
    direction = outward if spec.kind == "outlet" else -outward
    pts, layer = port_layer_points(p0, p1, outward, dx, n_layers, origin)
    layers = ParticleSet.make(pts, np.broadcast_to(direction, pts.shape), layer, dx, index)
    return Port(spec.name, spec.kind, p0, p1, direction, layers)


def _extend_walls(walls, seq, ports, dx, n_layers):
    """Continue each wall n_layers*dx beyond every port it touches, along the port's outward normal."""
    out = list(walls)
    n = len(seq)
    steps = np.arange(1, n_layers + 1) * dx
    for pos, (kind, idx) in enumerate(seq):
        if kind != "wall":
            continue
        pts = walls[idx].points
        prev_kind, prev_idx = seq[pos - 1]
        next_kind, next_idx = seq[(pos + 1) % n]
        if prev_kind == "port":
            o = ports[prev_idx].outward
            pts = np.vstack([(pts[0] + steps[::-1, None] * o), pts])
        if next_kind == "port":
            o = ports[next_idx].outward
            pts = np.vstack([pts, pts[-1] + steps[:, None] * o])
        out[idx] = WallCurve(pts, False, walls[idx].name)
    return out


def _fill_fluid(seg_a, seg_b, seg_part, dx, origin, walls=()) -> ParticleSet:
    """Fluid particles: near-wall rows conforming to the walls plus the lattice inside.

    walls: the (un-extended, resampled) wall curves, fluid on their left.
    Behind every wall piece that is not lattice-aligned, CONFORM_ROWS rows on
    offset curves at (k+1/2) dx inside the wall (see
    :func:`sampling.conforming_candidates`) are kept if they are inside the
    loop and at least dx/2 from every wall and port segment, then thinned at
    CONFORM_THIN dx.  The lattice points origin + (i+1/2, j+1/2) dx inside
    the loop, at least dx/2 from every segment and at least CONFORM_CLEAR dx
    from every conforming particle fill the rest.  Volumes: dx*dx on the
    lattice, row spacing * dx on the conforming rows, then (only when there
    are conforming rows) one factor so that they sum to the area of the loop.
    """
    lo, hi = np.minimum(seg_a.min(0), seg_b.min(0)), np.maximum(seg_a.max(0), seg_b.max(0))
    clear = 0.5 * dx * (1 - CLEARANCE_RTOL)
    is_wall = seg_part >= 0

    def admissible(p):
        ok = points_in_polygon(p, seg_a, seg_b)
        d, _, _ = nearest_segment(p, seg_a[is_wall], seg_b[is_wall], clear)
        ok &= ~np.isfinite(d) | (d >= clear)
        for a, b in zip(seg_a[~is_wall], seg_b[~is_wall]):      # ports: few long segments
            dp, _ = point_segment_distance(p, np.broadcast_to(a, p.shape), np.broadcast_to(b, p.shape))
            ok &= dp >= clear
        return ok

    cand = lattice_points(lo, hi, dx, origin)
    cand = cand[(cand >= lo).all(1) & (cand <= hi).all(1)]
    cand = cand[admissible(cand)]
    cp, crow, csp = [], [], []
    for w in walls:
        p, r, sp = conforming_candidates(w.points, w.closed, dx, CONFORM_ROWS, origin)
        cp.append(p); crow.append(r); csp.append(sp)
    cp = np.vstack(cp) if cp else np.zeros((0, 2))
    if len(cp) == 0:
        return ParticleSet.make(cand, dx=dx)
    crow, csp = np.concatenate(crow), np.concatenate(csp)
    ok = admissible(cp)
    cp, crow, csp = cp[ok], crow[ok], csp[ok]
    keep, _ = thin(cp, CONFORM_THIN * dx, crow)
    cp, csp = cp[keep], csp[keep]
    if len(cp):
        dc, _ = cKDTree(cp).query(cand, distance_upper_bound=CONFORM_CLEAR * dx)
        cand = cand[~(dc < CONFORM_CLEAR * dx)]
    pts = np.vstack([cand, cp])
    vol = np.concatenate([np.full(len(cand), dx * dx), csp * dx])
    area = 0.5 * float(np.sum(seg_a[:, 0] * seg_b[:, 1] - seg_b[:, 0] * seg_a[:, 1]))
    vol *= area / vol.sum()
    n = len(pts)
    return ParticleSet(pts, np.zeros((n, 2)), np.zeros(n, np.int64), vol, np.zeros(n, np.int64))


def _in_port_boxes(points, ports, dx, depth_layers):
    """Points inside the entry/exit boxes (width x depth) beyond the ports."""
    inside = np.zeros(len(points), dtype=bool)
    for p in ports:
        rel = points - p.p0
        s, d = rel @ p.tangent, rel @ p.outward
        inside |= (s > 0) & (s < p.width) & (d >= 0) & (d <= depth_layers * dx)
    return inside


def _wall_particles(curves, seg_a, seg_b, ports, dx, n_layers) -> ParticleSet:
    """Dummy layers: offset candidates, kept outside the fluid and dx/2 from every wall, thinned."""
    pts, nrm, lay, grp = [], [], [], []
    for g, c in enumerate(curves):
        p, n, l = wall_candidates(c.points, c.closed, dx, n_layers)
        pts.append(p); nrm.append(n); lay.append(l); grp.append(np.full(len(l), g))
    pts, nrm, lay, grp = np.vstack(pts), np.vstack(nrm), np.concatenate(lay), np.concatenate(grp)
    # outside the fluid and its entry/exit boxes
    fluid_side = points_in_polygon(pts, seg_a, seg_b) | _in_port_boxes(pts, ports, dx, n_layers + 1)
    # not close to another wall line (thin solid wedges between branches); the
    # margin is below dx/2 because layer 0 of a curved wall sits a little
    # nearer than dx/2 to the neighbouring (rotated) chords of its own wall
    all_a = np.vstack([c.segments()[0] for c in curves])
    all_b = np.vstack([c.segments()[1] for c in curves])
    clear = DUMMY_WALL_CLEARANCE * dx
    d, _, _ = nearest_segment(pts, all_a, all_b, clear)
    ok = ~fluid_side & (~np.isfinite(d) | (d >= clear))
    p, n, l, g = thin_walls(pts[ok], nrm[ok], lay[ok], grp[ok], dx)
    return ParticleSet.make(p, n, l, dx, g)


# -------------------------------------------------------------------- checks
def check_crossings(dom: FlowDomain) -> None:
    """No wall segment may cross another part of the boundary (other than its neighbours)."""
    a, b, part = dom.boundary_a, dom.boundary_b, dom.boundary_part
    mid = 0.5 * (a + b)
    w = np.nonzero(part >= 0)[0]
    r = float(np.linalg.norm(b[w] - a[w], axis=1).max())        # wall segments are ~dx long
    pairs = w[cKDTree(mid[w]).query_pairs(r * (1 + 1e-9), output_type="ndarray")].reshape(-1, 2)
    ports = np.nonzero(part < 0)[0]                              # few long port segments: all pairs
    pp = np.array(np.meshgrid(ports, np.arange(len(a)), indexing="ij")).reshape(2, -1).T
    pairs = np.vstack([pairs, pp[pp[:, 0] != pp[:, 1]]])
    if len(pairs) == 0:
        return
    i, j = pairs[:, 0], pairs[:, 1]
    # segments that share an end point are neighbours along the loop
    share = np.zeros(len(i), bool)
    for u in (a, b):
        for v in (a, b):
            share |= np.linalg.norm(u[i] - v[j], axis=1) <= 1e-9 * dom.dx
    i, j = i[~share], j[~share]
    hit, where = segment_intersections(a[i], b[i], a[j], b[j])
    if hit.any():
        k = int(np.argmax(hit))
        n1, n2 = dom.part_name(int(part[i[k]])), dom.part_name(int(part[j[k]]))
        what = f"{n1} crosses itself" if n1 == n2 else f"{n1} crosses {n2}"
        raise GeometryError(f"{dom.name}: {what} at {fmt_xy(where[k])}")


def check_aperture(dom: FlowDomain) -> None:
    """The gap between wall lines that face each other across the fluid must be >= 4 dx."""
    a, b, part = dom.boundary_a, dom.boundary_b, dom.boundary_part
    w = part >= 0
    a, b, part = a[w], b[w], part[w]
    t = unit(b - a)
    n_in = -perp_right(t)                                  # into the fluid
    mid = 0.5 * (a + b)
    gap = MIN_APERTURE * dom.dx * (1 - CHECK_RTOL)
    half = 0.5 * float(np.linalg.norm(b - a, axis=1).max())
    pairs = cKDTree(mid).query_pairs(gap + half, output_type="ndarray")
    if len(pairs) == 0:
        return
    pairs = np.vstack([pairs, pairs[:, ::-1]])
    i, j = pairs[:, 0], pairs[:, 1]
    d, c = point_segment_distance(mid[i], a[j], b[j])
    v = unit(c - mid[i])
    cos30 = np.cos(np.radians(30.0))
    facing = ((v * n_in[i]).sum(1) > cos30) & ((-v * n_in[j]).sum(1) > cos30)
    bad = facing & (d < gap) & (d > 0)
    if bad.any():
        k = np.nonzero(bad)[0][np.argmin(d[bad])]
        n1, n2 = dom.part_name(int(part[i[k]])), dom.part_name(int(part[j[k]]))
        between = f"{n1} and {n2}" if n1 != n2 else f"two sides of {n1}"
        raise GeometryError(
            f"{dom.name}: aperture {d[k]:.3e} m between {between} is smaller than "
            f"{MIN_APERTURE:g} dx = {MIN_APERTURE * dom.dx:.3e} m at {fmt_xy(0.5 * (mid[i[k]] + c[k]))}")


def check_fluid(dom: FlowDomain) -> None:
    """Every fluid particle inside the boundary and at least dx/2 from every wall line."""
    pts = dom.fluid.points
    if len(pts) == 0:
        raise GeometryError(f"{dom.name}: no fluid particles (is the domain narrower than dx?)")
    inside = points_in_polygon(pts, dom.boundary_a, dom.boundary_b)
    if not inside.all():
        k = int(np.argmin(inside))
        raise GeometryError(f"{dom.name}: fluid particle outside the domain at {fmt_xy(pts[k])}")
    a = np.vstack([c.segments()[0] for c in dom.wall_curves])
    b = np.vstack([c.segments()[1] for c in dom.wall_curves])
    g = np.concatenate([np.full(len(c.segments()[0]), i) for i, c in enumerate(dom.wall_curves)])
    clear = 0.5 * dom.dx * (1 - CHECK_RTOL)
    d, s, _ = nearest_segment(pts, a, b, clear)
    bad = np.isfinite(d) & (d < clear)
    if bad.any():
        k = int(np.nonzero(bad)[0][0])
        raise GeometryError(f"{dom.name}: fluid particle {d[k]:.3e} m from {dom.wall_curves[g[s[k]]].name} "
                            f"(< dx/2) at {fmt_xy(pts[k])}")


def _too_close(pa, pb, r):
    """Pairs (i in pa, j in pb) closer than r (the first few)."""
    if len(pa) == 0 or len(pb) == 0:
        return np.zeros((0, 2), int)
    m = cKDTree(pa).sparse_distance_matrix(cKDTree(pb), r, output_type="ndarray")
    return np.column_stack([m["i"], m["j"]])


def check_walls(dom: FlowDomain) -> None:
    """No two wall particles closer than dx/2."""
    w = dom.walls
    r = 0.5 * dom.dx * (1 - CHECK_RTOL)
    pairs = cKDTree(w.points).query_pairs(r, output_type="ndarray")
    if len(pairs):
        i, j = pairs[0]
        n1, n2 = dom.wall_curves[w.group[i]].name, dom.wall_curves[w.group[j]].name
        who = n1 if n1 == n2 else f"{n1} and {n2}"
        raise GeometryError(f"{dom.name}: wall particles of {who} closer than dx/2 at {fmt_xy(w.points[i])}")


def check_ports(dom: FlowDomain) -> None:
    """Entry/exit particles at least dx/2 from wall particles, fluid and each other."""
    r = 0.5 * dom.dx * (1 - CHECK_RTOL)
    for p in dom.ports:
        if len(p.layers) == 0:
            raise GeometryError(f"{dom.name}: {p.label} has no entry/exit particles at {fmt_xy(p.centre)}")
        for other, what in ((dom.walls.points, "wall particles"), (dom.fluid.points, "fluid particles")):
            bad = _too_close(p.layers.points, other, r)
            if len(bad):
                raise GeometryError(f"{dom.name}: {p.label} layer particle closer than dx/2 to {what} "
                                    f"at {fmt_xy(p.layers.points[bad[0, 0]])}")
    pl = dom.port_layers
    pairs = cKDTree(pl.points).query_pairs(r, output_type="ndarray") if len(pl) else []
    if len(pairs):
        i, j = pairs[0]
        raise GeometryError(f"{dom.name}: {dom.ports[pl.group[i]].label} and {dom.ports[pl.group[j]].label} "
                            f"layers overlap at {fmt_xy(pl.points[i])}")


def support_stencil(radius_dx: float = SUPPORT_RADIUS) -> np.ndarray:
    """Lattice offsets (S, 2) [in dx] within radius_dx of a lattice site, the site itself excluded."""
    k = int(np.ceil(radius_dx))
    i, j = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    off = np.column_stack([i.ravel(), j.ravel()]).astype(float)
    r2 = (off ** 2).sum(1)
    return off[(r2 > 0) & (r2 <= radius_dx ** 2 * (1 + 1e-12))]


def coverage_holes(dom: FlowDomain, radius_dx: float | None = None):
    """Probe the kernel support behind the walls and ports for holes.

    For every fluid particle within one support radius (radius_dx, default
    dom.support_dx, in dx) of a wall line, the fluid lattice continued into
    its support gives probe sites.  Every site outside the fluid region and
    at least dx/2 from the wall lines should have a wall or port particle
    nearby: behind a wall that takes n_layers deep enough for the support,
    beside and beyond a port the wall extensions and the entry/exit layers.
    Sites nearer than dx/2 to a wall line are not probed (the first layer
    sits at dx/2, and the tip of a sharp solid wedge has no room for
    dummies), nor are sites inside the fluid left empty by the lattice next
    to an oblique wall (the staircase).
    Returns (probe points (P, 2), distance to the nearest wall/port particle (P,),
    index into dom.fluid of the particle whose support it is (P,)).
    """
    dx = dom.dx
    R = (dom.support_dx if radius_dx is None else radius_dx) * dx
    a = np.vstack([c.segments()[0] for c in dom.wall_curves])
    b = np.vstack([c.segments()[1] for c in dom.wall_curves])
    d, _, _ = nearest_segment(dom.fluid.points, a, b, R)
    near = np.nonzero(np.isfinite(d))[0]
    stencil = dx * support_stencil(R / dx)
    sites = (dom.fluid.points[near][:, None, :] + stencil[None]).reshape(-1, 2)
    owner = np.repeat(near, len(stencil))
    sites, idx = np.unique(np.round(sites / (1e-6 * dx)).astype(np.int64), axis=0, return_index=True)
    sites, owner = sites * (1e-6 * dx), owner[idx]
    clear = 0.5 * dx * (1 - CHECK_RTOL)
    dw, _, _ = nearest_segment(sites, a, b, clear)
    off_wall = ~np.isfinite(dw) | (dw >= clear)
    probe = off_wall & ~points_in_polygon(sites, dom.boundary_a, dom.boundary_b)
    sites, owner = sites[probe], owner[probe]
    others = np.vstack([dom.walls.points, dom.port_layers.points])
    dist, _ = cKDTree(others).query(sites)
    return sites, dist, owner


def check_coverage(dom: FlowDomain) -> None:
    """Every fluid particle within one support of a wall has full dummy layers behind it."""
    sites, dist, owner = coverage_holes(dom)
    bad = dist > HOLE_RADIUS * dom.dx
    if bad.any():
        k = int(np.argmax(np.where(bad, dist, -1)))
        hint = ""
        # layers reach (n_layers - 1/2 + HOLE_RADIUS) dx behind a wall; a fluid particle
        # dx/2 inside needs (support - 1/2) dx
        if dom.n_layers - 0.5 + HOLE_RADIUS < dom.support_dx - 0.5:
            hint = f" (n_layers = {dom.n_layers} is too few for a support of {dom.support_dx:g} dx)"
        raise GeometryError(
            f"{dom.name}: hole in the wall layers behind the fluid particle at "
            f"{fmt_xy(dom.fluid.points[owner[k]])}: no wall or port particle within "
            f"{HOLE_RADIUS:g} dx of {fmt_xy(sites[k])}{hint}")
