"""Tests for geometry/: curves, sampling, cases, checks, file input, 3D layers (fast, CPU only)."""
from __future__ import annotations

import dataclasses
import time

import numpy as np
import pytest
from scipy.spatial import cKDTree

import geometry as g
from geometry import GeometryError, WallCurve
from geometry._geom import nearest_segment, points_in_polygon

DX = 2.5e-5
XY = r"\(x, y\) = \("          # every error names a place
#: the kernel support the domains are built for [dx]: warpsph's Gaussian, 3 h at h = 1.1 dx
#: (geometry knows no kernel; its caller passes the support)
SUPPORT_DX = 3.3


def all_points(dom):
    return np.vstack([dom.fluid.points, dom.walls.points, dom.port_layers.points])


def min_spacing(p):
    return cKDTree(p).query(p, k=2)[0][:, 1].min()


def same_set(a, b, tol):
    """Point sets a and b equal up to tol (any order)."""
    if len(a) != len(b):
        return False
    return cKDTree(b).query(a)[0].max() <= tol and cKDTree(a).query(b)[0].max() <= tol


# ----------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def cases():
    """The paper's cases at the paper's dx (each builds in well under a second)."""
    t = time.perf_counter()
    out = {
        "plates": g.parallel_plates(support_dx=SUPPORT_DX),
        "aperture": g.varying_aperture(1e-4, support_dx=SUPPORT_DX),
        "cross": g.orthogonal_intersection(support_dx=SUPPORT_DX),
        "asym30": g.asymmetric_intersection(30, support_dx=SUPPORT_DX),
        "asym45": g.asymmetric_intersection(45, support_dx=SUPPORT_DX),
        "asym60": g.asymmetric_intersection(60, dx=2e-5, support_dx=SUPPORT_DX),
    }
    out["_build_s"] = (time.perf_counter() - t) / 6
    return out


CASES = ["plates", "aperture", "cross", "asym30", "asym45", "asym60"]


# ------------------------------------------------------------------- curves
def test_resample_keeps_corners_and_even_spacing():
    c = WallCurve.from_points([[0, 0], [1.03e-3, 0], [1.03e-3, 0.51e-3]], name="L")
    r = c.resampled(1e-4)
    assert np.allclose(r.points[0], [0, 0]) and np.allclose(r.points[-1], [1.03e-3, 0.51e-3])
    assert any(np.allclose(p, [1.03e-3, 0]) for p in r.points)          # corner kept exactly
    step = np.linalg.norm(np.diff(r.points, axis=0), axis=1)
    assert np.allclose(step[:10], 1.03e-4) and np.allclose(step[10:], 0.51e-3 / 5)


def test_resample_smooth_curve_and_closed():
    c = WallCurve.from_function(lambda x: 1e-4 * np.sin(2000 * np.pi * x), 0, 1e-3, n=2001)
    r = c.resampled(2.5e-5)
    assert len(c.corner_indices()) == 0
    step = np.linalg.norm(np.diff(r.points, axis=0), axis=1)
    assert step.max() / step.min() < 1.05 and abs(step.mean() - 2.5e-5) < 0.2 * 2.5e-5
    circ = WallCurve.from_parametric(lambda t: (1e-4 * np.cos(t), 1e-4 * np.sin(t)), 0, 2 * np.pi, 200,
                                     closed=True, name="grain")
    rc = circ.resampled(2e-5)
    assert rc.closed and abs(len(rc.points) - round(circ.length / 2e-5)) <= 1
    sq = WallCurve.from_points([[0, 0], [1, 0], [1, 1], [0, 1]], closed=True).resampled(0.25)
    assert len(sq.points) == 16 and len(sq.corner_indices()) == 4


def test_curve_validation():
    with pytest.raises(GeometryError, match="lower wall: needs at least 2 distinct points at " + XY):
        WallCurve.from_points([[1e-3, 0], [1e-3, 0]], name="lower wall")
    with pytest.raises(GeometryError, match="upper wall: vertex 1 is not finite"):
        WallCurve.from_points([[0, 0], [np.nan, 0]], name="upper wall")
    with pytest.raises(GeometryError, match=r"grain: an open wall curve where a closed one is required; "
                                            r"it starts at \(x, y\) = \(0\.000e\+00, 0\.000e\+00\) m"):
        WallCurve.from_points([[0, 0], [1e-3, 0]], name="grain").require_closed()


# ----------------------------------------------------------- parallel plates
def test_parallel_plates_layout():
    d = g.parallel_plates(support_dx=SUPPORT_DX)
    dx = d.dx
    assert len(d.fluid) == 200 * 40 == 8000
    f = d.fluid.points
    assert np.allclose(np.unique(np.round(f[:, 1] / dx, 6)), np.arange(40) + 0.5)
    assert np.allclose(np.unique(np.round(f[:, 0] / dx, 6)), np.arange(200) + 0.5)
    assert np.allclose(d.fluid.volume, dx * dx) and not d.fluid.normals.any()
    # dummies: rows at -(k+1/2) dx and e + (k+1/2) dx, extended 4 dx beyond both ports
    w = d.walls
    lower = w.points[w.group == 0]
    assert np.allclose(np.unique(np.round(lower[:, 1] / dx, 6)), -(np.arange(4)[::-1] + 0.5))
    assert np.isclose(lower[:, 0].min(), -3.5 * dx) and np.isclose(lower[:, 0].max(), 5e-3 + 3.5 * dx)
    assert np.allclose(w.normals[w.group == 0], [0, -1]) and np.allclose(w.normals[w.group == 1], [0, 1])
    assert np.array_equal(np.bincount(w.layer), [208 * 2] * 4)
    assert len(w) == 2 * 4 * (200 + 8)
    # ports: inlet 'left' (+x), outlet 'right' (+x), 4 x 40 layer particles each
    left, right = d.ports
    assert (left.name, left.kind, right.name, right.kind) == ("left", "inlet", "right", "outlet")
    assert np.allclose(left.direction, [1, 0]) and np.allclose(right.direction, [1, 0])
    assert left.width == pytest.approx(1e-3) and np.allclose(left.centre, [0, 5e-4])
    assert len(left.layers) == len(right.layers) == 160
    assert np.allclose(np.unique(np.round(left.layers.points[:, 0] / dx, 6)), -(np.arange(4)[::-1] + 0.5))
    s, dd = left.local_coords(left.layers.points)
    assert s.min() >= 0 and s.max() <= left.width and np.all(dd < 0)
    assert np.allclose(-dd, (left.layers.layer + 0.5) * dx)
    s, dd = right.local_coords(right.layers.points)
    assert np.allclose(dd, (right.layers.layer + 0.5) * dx)
    # rows of the entry layers continue the fluid rows
    assert np.allclose(np.sort(np.unique(np.round(left.layers.points[:, 1] / dx, 6))), np.arange(40) + 0.5)
    lo, hi = d.bounds
    assert np.allclose(lo, [-3.5 * dx, -3.5 * dx]) and np.allclose(hi, [5e-3 + 3.5 * dx, 1e-3 + 3.5 * dx])
    assert d.inlets == [left] and d.outlets == [right]


def test_varying_aperture_zero_is_parallel_plates():
    a0 = g.varying_aperture(0.0, support_dx=SUPPORT_DX)
    pp = g.parallel_plates(length=3e-3, aperture=0.75e-3, support_dx=SUPPORT_DX)
    tol = 1e-9 * DX
    assert same_set(a0.fluid.points, pp.fluid.points, tol)
    assert same_set(a0.walls.points, pp.walls.points, tol)
    for pa, pb in zip(a0.ports, pp.ports):
        assert pa.name == pb.name and same_set(pa.layers.points, pb.layers.points, tol)
    assert len(a0.fluid) == 120 * 30


def test_varying_aperture_follows_eq17():
    a = 1e-4
    d = g.varying_aperture(a, support_dx=SUPPORT_DX)
    lower, upper = d.wall_curves
    x = lower.points[:, 0]
    inside = (x >= 0) & (x <= 3e-3)
    assert np.allclose(lower.points[inside, 1], a * np.cos(2000 * np.pi * x[inside] + 0.00025), atol=1e-3 * DX)
    xu = upper.points[:, 0]
    iu = (xu >= 0) & (xu <= 3e-3)
    assert np.allclose(upper.points[iu, 1], 0.00075 - a * np.cos(2000 * np.pi * xu[iu] + 0.00025), atol=1e-3 * DX)


# ------------------------------------------------------ generic properties
@pytest.mark.parametrize("name", CASES)
def test_spacing(cases, name):
    d = cases[name]
    assert min_spacing(d.walls.points) >= 0.5 * d.dx
    assert min_spacing(all_points(d)) >= 0.5 * d.dx * (1 - 1e-6)
    if name in ("plates", "cross"):                 # lattice-aligned walls: the plain lattice
        assert np.isclose(min_spacing(d.fluid.points), d.dx)
    else:                                          # conforming rows: thinned / cleared at 0.65 dx
        assert min_spacing(d.fluid.points) >= 0.65 * d.dx * (1 - 1e-9)
    for p in d.ports:
        assert np.all(cKDTree(d.walls.points).query(p.layers.points)[0] >= 0.5 * d.dx)


@pytest.mark.parametrize("name", CASES)
def test_no_fluid_outside_domain(cases, name):
    d = cases[name]
    assert points_in_polygon(d.fluid.points, d.boundary_a, d.boundary_b).all()
    a = np.vstack([c.segments()[0] for c in d.wall_curves])
    b = np.vstack([c.segments()[1] for c in d.wall_curves])
    dist, _, _ = nearest_segment(d.fluid.points, a, b, d.dx)
    assert np.nanmin(np.where(np.isfinite(dist), dist, np.inf)) >= 0.5 * d.dx * (1 - 1e-9)
    # and no dummy inside the fluid region
    assert not points_in_polygon(d.walls.points, d.boundary_a, d.boundary_b).any()


@pytest.mark.parametrize("name", CASES)
def test_wall_coverage(cases, name):
    d = cases[name]
    sites, dist, owner = g.coverage_holes(d)
    assert len(sites) > 0
    assert dist.max() <= 0.8 * d.dx            # measured: <= 0.76 dx over dx = 1e-4 .. 1.7e-5
    d.check()


def test_build_is_fast(cases):
    assert cases["_build_s"] < 2.0


def test_coverage_check_catches_a_missing_layer(cases):
    d = cases["aperture"]
    broken = dataclasses.replace(d, walls=d.walls.subset(~((d.walls.layer == 0) & (d.walls.group == 1))))
    with pytest.raises(GeometryError, match="hole in the wall layers behind the fluid particle at " + XY):
        broken.check()


def test_check_catches_fluid_outside_and_close_walls(cases):
    d = cases["plates"]
    extra = g.ParticleSet.make(np.vstack([d.fluid.points, [[1e-3, 1.2e-3]]]), dx=d.dx)
    with pytest.raises(GeometryError, match=r"fluid particle outside the domain at \(x, y\) = "
                                            r"\(1\.000e-03, 1\.200e-03\) m"):
        dataclasses.replace(d, fluid=extra).check()
    near = g.ParticleSet.make(np.vstack([d.fluid.points, [[1e-3, 0.2 * d.dx]]]), dx=d.dx)
    with pytest.raises(GeometryError, match=r"fluid particle 5\.000e-06 m from lower wall \(< dx/2\) at " + XY):
        dataclasses.replace(d, fluid=near).check()
    w = d.walls
    dup = g.ParticleSet.concat([w, w.subset(np.arange(len(w)) == 10)])
    with pytest.raises(GeometryError, match="wall particles of lower wall closer than dx/2 at " + XY):
        dataclasses.replace(d, walls=dup).check()


# ------------------------------------------------------------ intersections
def mirror(p):
    return p[:, ::-1]


@pytest.mark.parametrize("part", ["fluid", "walls", "ports"])
def test_orthogonal_intersection_symmetric_about_diagonal(cases, part):
    d = cases["cross"]
    p = d.port_layers.points if part == "ports" else getattr(d, part).points
    assert same_set(mirror(p), p, 1e-12 * 1e-3)


def test_orthogonal_intersection_mirror_maps_normals_and_layers(cases):
    d = cases["cross"]
    for ps in (d.walls, d.port_layers):
        dist, idx = cKDTree(ps.points).query(mirror(ps.points))
        assert dist.max() < 1e-15
        assert np.allclose(mirror(ps.normals), ps.normals[idx], atol=1e-12)
        assert np.array_equal(ps.layer, ps.layer[idx])


def test_orthogonal_intersection_layout(cases):
    d = cases["cross"]
    names = {p.name: p for p in d.ports}
    assert {n: p.kind for n, p in names.items()} == {"left": "inlet", "down": "inlet",
                                                      "right": "outlet", "up": "outlet"}
    assert np.allclose(names["left"].direction, [1, 0]) and np.allclose(names["down"].direction, [0, 1])
    assert np.allclose(names["right"].direction, [1, 0]) and np.allclose(names["up"].direction, [0, 1])
    # 20 x 20 centre square + 4 branches of 40 x 20
    assert len(d.fluid) == 20 * 20 + 4 * 40 * 20
    # normals of the 4 x 4 block behind a junction corner are the mean of the two walls'
    w = d.walls
    blk = (w.points[:, 0] > 0.25e-3) & (w.points[:, 0] < 0.25e-3 + 4 * DX) & \
          (w.points[:, 1] > 0.25e-3) & (w.points[:, 1] < 0.25e-3 + 4 * DX)
    assert blk.sum() == 16 and np.allclose(w.normals[blk], [2 ** -0.5, 2 ** -0.5])


@pytest.mark.parametrize("alpha", [30, 45, 60])
def test_asymmetric_intersection_rotates_right_branch_about_its_mouth(cases, alpha):
    """The right branch keeps its mouth x = w/2, -w/2 <= y <= w/2 and turns clockwise:
    walls through the junction corners along u = (cos a, -sin a), normal width w cos a,
    outlet perpendicular to u, branch_length along the axis from (w/2, 0)."""
    d = cases[f"asym{alpha}"]
    w, h, L = 0.5e-3, 0.25e-3, 1e-3
    right = [p for p in d.ports if p.name == "right"][0]
    al = np.radians(alpha)
    u = np.array([np.cos(al), -np.sin(al)])
    nrm = np.array([np.sin(al), np.cos(al)])
    assert np.allclose(right.direction, u)                                # down and to the right
    assert np.isclose(right.width, w * np.cos(al))                        # the effective aperture
    assert np.allclose(right.centre, [h, 0.0] + L * u)
    assert abs(np.dot(right.p1 - right.p0, right.direction)) < 1e-15     # outlet perpendicular to the axis
    s, dd = right.local_coords(right.layers.points)
    assert np.allclose(dd, (right.layers.layer + 0.5) * d.dx)
    walls = {c.name: c.points for c in d.wall_curves}
    for corner, end in (((h, -h), right.p0), ((h, h), right.p1)):
        # both outlet ends lie on the lines through the junction corners along u
        assert abs(np.dot(np.asarray(end) - corner, nrm)) < 1e-15
    # the walls still pass through the junction corners: the mouth spans -w/2..w/2 at x = w/2
    assert any(np.allclose(p, [h, -h]) for p in walls["lower-right wall"])
    assert any(np.allclose(p, [h, h]) for p in walls["upper-right wall"])
    # the lower wall leaves the corner down-right, clear of the down branch's wall x = w/2
    lo = walls["lower-right wall"]
    assert (lo[lo[:, 1] > -h + 1e-12][:, 0] >= h - 1e-15).all()
    # fluid across the branch: the lattice row through the axis half way along it
    mid = np.array([h, 0.0]) + 0.5 * L * u
    rel = d.fluid.points - mid
    band = (np.abs(rel @ u) < 2 * d.dx) & (np.abs(rel @ nrm) < 0.5 * w * np.cos(al) + 3 * d.dx)
    across = np.abs(rel[band] @ nrm)
    assert 0.5 * w * np.cos(al) - 1.2 * d.dx < across.max() <= 0.5 * w * np.cos(al) - 0.5 * d.dx * (1 - 1e-9)


def test_asymmetric_alpha_zero_is_the_orthogonal_cross(cases):
    d0 = g.asymmetric_intersection(0, support_dx=SUPPORT_DX)
    d = cases["cross"]
    for a, b in ((d0.fluid, d.fluid), (d0.walls, d.walls), (d0.port_layers, d.port_layers)):
        assert len(a) == len(b) and np.array_equal(a.points, b.points)


def test_asymmetric_60_at_paper_dx():
    """There was a 0.854 dx hole at the oblique outlet's corner (limit 0.85 dx): now the largest
    gap behind walls and ports is a complete layering's, and the probes reach that corner."""
    d = g.asymmetric_intersection(60, support_dx=SUPPORT_DX)
    sites, dist, _ = g.coverage_holes(d)
    assert dist.max() <= 0.8 * d.dx                     # measured 0.75 dx
    outlet = next(p for p in d.ports if p.name == "right")
    corners = np.minimum(*(np.linalg.norm(sites - c, axis=1) for c in (outlet.p0, outlet.p1)))
    near = corners < d.support_dx * d.dx                # the probes around the outlet's two corners
    assert near.sum() > 50 and dist[near].max() <= 0.8 * d.dx  # measured 149 probes, 0.64 dx at most


@pytest.mark.parametrize("dx", [2.5e-5, 5e-5])
@pytest.mark.parametrize("alpha", [15, 30, 45, 50, 60])
def test_oblique_port_layers_join_the_wall_layers(alpha, dx):
    """The rotated outlet's layers are spread evenly across it (ceil(width/dx) columns at
    (i + 1/2) width/n), so they meet the walls' dummies beside the port without a hole
    (before: 0.935, 0.953, 0.854 dx at 15, 50, 60 deg, dx = 2.5e-5; limit 0.85 dx)."""
    d = g.asymmetric_intersection(alpha, dx=dx, support_dx=SUPPORT_DX)   # builds: check() passed
    assert g.coverage_holes(d)[1].max() <= 0.8 * dx       # measured <= 0.76 dx
    right = [p for p in d.ports if p.name == "right"][0]
    s, dd = right.local_coords(right.layers.points)
    n = int(np.ceil(right.width / dx - 1e-9))
    assert np.bincount(right.layers.layer).tolist() == [n] * d.n_layers
    assert np.allclose(np.sort(s[right.layers.layer == 0]), (np.arange(n) + 0.5) * right.width / n)
    assert min_spacing(all_points(d)) >= 0.5 * dx * (1 - 1e-6)


def test_asymmetric_alpha_too_large():
    with pytest.raises(GeometryError, match=r"right branch's aperture w cos\(alpha\).*alpha = 80 deg.*"
                                            r"smaller than 4 dx.*" + XY + r".*alpha is too large"):
        g.asymmetric_intersection(80, support_dx=SUPPORT_DX)
    with pytest.raises(GeometryError, match=r"alpha must be in \[0, 90\)"):
        g.asymmetric_intersection(90, support_dx=SUPPORT_DX)


def test_step_channel_with_grains_corners():
    """Backward-facing step (a concave and a convex fluid corner) plus a square and a triangular grain."""
    dx = 5e-5
    lower = WallCurve.from_points([[0, 0], [1e-3, 0], [1e-3, -0.5e-3], [3e-3, -0.5e-3]])
    upper = WallCurve.from_points([[0, 1e-3], [3e-3, 1e-3]])
    sq = WallCurve.from_points([[2e-3, 2e-4], [2.3e-3, 2e-4], [2.3e-3, 5e-4], [2e-3, 5e-4]], closed=True,
                               name="square grain")
    tri = WallCurve.from_points([[1.5e-3, -2e-4], [1.7e-3, -2e-4], [1.6e-3, 0.3e-3]], closed=True,
                                name="triangle grain")
    d = g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [((3e-3, -0.5e-3), (3e-3, 1e-3))], dx=dx,
                         obstacles=[sq, tri], support_dx=SUPPORT_DX)
    assert min_spacing(d.walls.points) >= 0.5 * dx
    assert min_spacing(all_points(d)) >= 0.5 * dx
    assert g.coverage_holes(d)[1].max() <= 0.8 * dx
    # the fan round the convex fluid corner at the foot of the step: layer 3 at 3.5 dx from (1e-3, -0.5e-3)
    w = d.walls
    foot = w.points[(w.group == 0) & (w.points[:, 0] < 1e-3) & (w.points[:, 1] < -0.5e-3)]
    assert len(foot) > 0
    assert np.all(np.linalg.norm(foot - [1e-3, -0.5e-3], axis=1) <= 3.5 * dx * (1 + 1e-9))
    # a grain too close to the wall is an aperture error naming both parts
    with pytest.raises(GeometryError, match=r"aperture 3\.000e-04 m between lower wall and triangle grain .* at " + XY):
        g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [((3e-3, -0.5e-3), (3e-3, 1e-3))], dx=1e-4,
                         obstacles=[tri], support_dx=SUPPORT_DX)


def test_open_boundary_and_closed_channel_wall():
    lower = WallCurve.from_points([[0, 0], [2e-3, 0]])
    upper = WallCurve.from_points([[0, 1e-3], [2e-3, 1e-3]])
    with pytest.raises(GeometryError, match=r"the boundary is open after (lower|upper) wall: nothing continues "
                                            r"it at " + XY):
        g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [], dx=1e-4, support_dx=SUPPORT_DX)
    ring = WallCurve.from_points([[0, 0], [1e-3, 0], [1e-3, 1e-3]], closed=True, name="ring")
    with pytest.raises(GeometryError, match="ring: a closed wall curve cannot bound a channel"):
        g.build_domain([ring], [], 1e-4, support_dx=SUPPORT_DX)


def test_the_caller_gives_the_support():
    """geometry knows no kernel: every builder needs the support radius; the layers follow it."""
    with pytest.raises(TypeError, match="support_dx"):
        g.parallel_plates(dx=1e-4)
    assert [g.layers_for(s) for s in (2.0, 2.2, 3.3, 4.0)] == [2, 3, 4, 4]
    assert g.layers_for(3.3, n_layers=6) == 6
    with pytest.raises(GeometryError, match="support_dx .* must be positive, got 0"):
        g.parallel_plates(dx=1e-4, support_dx=0)
    assert g.parallel_plates(dx=1e-4, support_dx=2.2).n_layers == 3


def test_too_few_layers_for_the_support():
    with pytest.raises(GeometryError, match=r"hole in the wall layers .*\(n_layers = 2 is too few for a support "
                                            r"of 3\.3 dx"):
        g.parallel_plates(dx=1e-4, n_layers=2, support_dx=SUPPORT_DX)
    d = g.parallel_plates(dx=1e-4, n_layers=2, support_dx=2.0)      # a 2 dx kernel needs only 2 layers
    assert d.support_dx == 2.0 and set(np.unique(d.walls.layer)) == {0, 1}
    g.parallel_plates(dx=1e-4, n_layers=3, support_dx=SUPPORT_DX)      # 3 layers cover 3.3 dx


@pytest.mark.parametrize("name", ["plates", "asym45"])
def test_particle_set_shapes_and_dtypes(cases, name):
    d = cases[name]
    for ps in [d.fluid, d.walls] + [p.layers for p in d.ports]:
        n = len(ps)
        assert ps.points.shape == (n, 2) and ps.points.dtype == np.float64
        assert ps.normals.shape == (n, 2) and ps.layer.shape == ps.volume.shape == ps.group.shape == (n,)
        assert np.issubdtype(ps.layer.dtype, np.integer) and np.issubdtype(ps.group.dtype, np.integer)
        assert np.allclose(ps.volume, d.dx ** 2)
    assert np.allclose(np.linalg.norm(d.walls.normals, axis=1), 1.0)
    assert set(np.unique(d.walls.group)) == set(range(len(d.wall_curves)))
    assert set(np.unique(d.walls.layer)) == set(range(d.n_layers))
    for k, p in enumerate(d.ports):
        assert np.all(p.layers.group == k) and np.allclose(p.layers.normals, p.direction)
    assert not d.fluid.layer.any() and not d.fluid.group.any()


# ------------------------------------------------- conforming near-wall fill
def _area(d):
    a, b = d.boundary_a, d.boundary_b
    return 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))


def _first_row_kernel_sum(d, corner_clear=True):
    """Gaussian (h = 1.1 dx, support 3h) sum of volume * W over fluid + dummies at the fluid
    particles within 1 dx of a wall, away from the ports (and from wall corners)."""
    dx = d.dx
    h = 1.1 * dx
    R = 3 * h
    P = np.vstack([d.fluid.points, d.walls.points])
    V = np.concatenate([d.fluid.volume, d.walls.volume])
    f = d.fluid.points
    a = np.vstack([c.segments()[0] for c in d.wall_curves])
    b = np.vstack([c.segments()[1] for c in d.wall_curves])
    dw, _, _ = nearest_segment(f, a, b, 2 * dx)
    far = np.ones(len(f), bool)
    for p in d.ports:
        far &= np.linalg.norm(f - p.centre, axis=1) > 0.5 * p.width + R + dx
    if corner_clear:
        corners = [c.points[c.corner_indices()] for c in d.wall_curves if len(c.corner_indices())]
        if corners:
            far &= cKDTree(np.vstack(corners)).query(f)[0] > R
    sel = np.nonzero((dw < dx) & far)[0]
    m = cKDTree(f[sel]).sparse_distance_matrix(cKDTree(P), R, output_type="ndarray")
    w = V[m["j"]] * np.exp(-(m["v"] / h) ** 2) / (np.pi * h * h)
    return np.bincount(m["i"], w, minlength=len(sel))


@pytest.mark.parametrize("builder, dx", [(lambda dx: g.varying_aperture(1e-4, dx=dx, support_dx=SUPPORT_DX), 1e-4),
                                         (lambda dx: g.varying_aperture(1e-4, dx=dx, support_dx=SUPPORT_DX), 6.25e-5),
                                         (lambda dx: g.asymmetric_intersection(45, dx=dx, support_dx=SUPPORT_DX), 5e-5)],
                         ids=["va-1e-4", "va-6.25e-5", "asym45-5e-5"])
def test_fill_conforms_to_curved_and_oblique_walls(builder, dx):
    """Next to curved/oblique walls the first two fluid rows lie on offset curves at (k+1/2) dx
    inside the wall, so the fluid fills the true aperture (before: the global lattice left a
    staircase between dx/2 and 1.5 dx from the wall, kernel sum 0.74-0.80 at the first row and
    the fill 8-15 % short at 8-10 across)."""
    d = builder(dx)
    ks = _first_row_kernel_sum(d)
    assert len(ks) >= 8
    assert ks.min() >= 0.93 and abs(ks.mean() - 1) < 0.03      # measured min 0.94-1.00, mean 1.00-1.02
    A = _area(d)
    assert abs(len(d.fluid) / (A / dx ** 2) - 1) < 0.04        # measured 0.972-0.992 (before 0.853-0.979)
    assert d.fluid.volume.sum() == pytest.approx(A, rel=1e-9)
    assert (d.fluid.volume > 0.5 * dx * dx).all() and (d.fluid.volume < 2 * dx * dx).all()
    # the first conforming row: exactly dx/2 from the wall line (not the staircase's 0.5 .. 1.5 dx)
    a = np.vstack([c.segments()[0] for c in d.wall_curves])
    b = np.vstack([c.segments()[1] for c in d.wall_curves])
    dw, _, _ = nearest_segment(d.fluid.points, a, b, 3 * dx)
    corners = [c.points[c.corner_indices()] for c in d.wall_curves if len(c.corner_indices())]
    off_corner = cKDTree(np.vstack(corners)).query(d.fluid.points)[0] > dx if corners else True
    near = np.isfinite(dw) & (dw < 0.75 * dx) & off_corner      # (a reflex corner's lattice point: 0.71 dx)
    assert near.sum() > 20 and np.allclose(dw[near], 0.5 * dx, rtol=1e-6)
    # spacing and clearances still hold
    assert min_spacing(all_points(d)) >= 0.5 * dx * (1 - 1e-6)
    assert min_spacing(d.fluid.points) >= 0.65 * dx * (1 - 1e-9)
    assert np.nanmin(dw) >= 0.5 * dx * (1 - 1e-9)
    assert points_in_polygon(d.fluid.points, d.boundary_a, d.boundary_b).all()


def test_fill_kernel_sum_at_flat_walls_and_volumes(cases):
    """Lattice-aligned walls keep the plain lattice (rows at (k+1/2) dx, volume dx^2 exactly);
    every case's fluid volumes sum to the area of the loop."""
    for name in ("plates", "cross"):
        d = cases[name]
        assert np.array_equal(d.fluid.volume, np.full(len(d.fluid), d.dx * d.dx))
        assert _first_row_kernel_sum(d).min() > 0.999
    for name in CASES:
        d = cases[name]
        assert d.fluid.volume.sum() == pytest.approx(_area(d), rel=1e-9), name
    assert np.array_equal(g.varying_aperture(0.0, support_dx=SUPPORT_DX).fluid.volume, np.full(3600, DX * DX))
