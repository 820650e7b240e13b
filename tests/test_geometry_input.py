"""Geometry from a user's own input: the errors of walls that cannot hold a flow, polylines,
SVG and DXF files and their errors, 3D wall layers behind meshes and height maps, and geometry
as plain numpy."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial import cKDTree

import geometry as g
from geometry import GeometryError, WallCurve
from geometry.surface3d import sample_surface_layers

DX = 2.5e-5
#: the kernel support the domains are built for [dx] (as in test_geometry.py)
SUPPORT_DX = 3.3


def min_spacing(p):
    return cKDTree(p).query(p, k=2)[0][:, 1].min()


# ------------------------------------------------------------------ errors
def test_wall_crossing_the_other_wall():
    lower = WallCurve.from_points([[0, 0], [2e-3, 1.5e-3]])
    upper = WallCurve.from_points([[0, 1e-3], [2e-3, 1e-3]])
    with pytest.raises(GeometryError, match=r"lower wall crosses upper wall at \(x, y\) = "
                                            r"\(1\.333e-03, 1\.000e-03\) m"):
        g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [((2e-3, 1.5e-3), (2e-3, 1e-3))], dx=1e-4,
                         support_dx=SUPPORT_DX)


def test_aperture_smaller_than_4dx():
    lower = WallCurve.from_points([[0, 0], [1e-3, 0], [1.2e-3, 0.8e-3], [1.8e-3, 0.8e-3], [2e-3, 0], [3e-3, 0]])
    upper = WallCurve.from_points([[0, 1e-3], [3e-3, 1e-3]])
    with pytest.raises(GeometryError, match=r"aperture 2\.000e-04 m between lower wall and upper wall is "
                                            r"smaller than 4 dx = 4\.000e-04 m at \(x, y\) = \(1\.[2-8]\d\de-03, "
                                            r"9\.000e-04\) m"):
        g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [((3e-3, 0), (3e-3, 1e-3))], dx=1e-4,
                         support_dx=SUPPORT_DX)


def test_varying_aperture_pinched_shut():
    # a < 0 narrows the middle of each period: aperture 0.75 mm - 2|a| = 0.05 mm = 2 dx at x = 0.5, 1.5, 2.5 mm
    with pytest.raises(GeometryError, match=r"varying_aperture\(a=-0.00035\): aperture 5\.\d{3}e-05 m between "
                                            r"(upper wall and lower wall|lower wall and upper wall) is smaller than "
                                            r"4 dx = 1\.000e-04 m at \(x, y\) = \([0-9.]+e-0[34], 3\.7\d\de-04\) m"):
        g.varying_aperture(-3.5e-4, support_dx=SUPPORT_DX)


def test_port_narrower_than_4dx():
    with pytest.raises(GeometryError, match=r"inlet 'left': width 7\.500e-05 m is smaller than 4 dx = "
                                            r"1\.000e-04 m at \(x, y\) = \(0\.000e\+00, 3\.750e-05\) m"):
        g.parallel_plates(aperture=3 * DX, support_dx=SUPPORT_DX)


def test_inlet_not_touching_the_domain():
    lower = WallCurve.from_points([[0, 0], [2e-3, 0]])
    upper = WallCurve.from_points([[0, 1e-3], [2e-3, 1e-3]])
    with pytest.raises(GeometryError, match=r"inlet 'in' does not touch the fluid domain: its end \(x, y\) = "
                                            r"\(-1\.000e-03, 0\.000e\+00\) m"):
        g.from_polylines(lower, upper, {"in": ((-1e-3, 0), (-1e-3, 1e-3))}, [((2e-3, 0), (2e-3, 1e-3))], dx=1e-4,
                         support_dx=SUPPORT_DX)


def test_open_obstacle_rejected():
    lower = WallCurve.from_points([[0, 0], [2e-3, 0]])
    upper = WallCurve.from_points([[0, 1e-3], [2e-3, 1e-3]])
    grain = WallCurve.from_points([[1e-3, 4e-4], [1.2e-3, 6e-4]], name="grain")
    with pytest.raises(GeometryError, match="grain: an open wall curve where a closed one is required"):
        g.from_polylines(lower, upper, [((0, 0), (0, 1e-3))], [((2e-3, 0), (2e-3, 1e-3))], dx=1e-4,
                         obstacles=[grain], support_dx=SUPPORT_DX)


# ------------------------------------------------------------- user input
def test_from_polylines_files_and_obstacle(tmp_path):
    x = np.linspace(0, 2e-3, 81)
    np.savetxt(tmp_path / "lower.csv", np.column_stack([x, 5e-5 * np.sin(3000 * x)]), delimiter=",",
               header="x,y")
    np.save(tmp_path / "upper.npy", np.column_stack([x, 1e-3 + 5e-5 * np.cos(2000 * x)]))
    t = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    grain = WallCurve.from_points(np.column_stack([1e-3 + 1.5e-4 * np.cos(t), 5e-4 + 1.5e-4 * np.sin(t)]),
                                  closed=True, name="grain")
    lo0, up0 = (0.0, 0.0), (0.0, 1e-3 + 5e-5)
    lo1, up1 = (2e-3, 5e-5 * np.sin(6.0)), (2e-3, 1e-3 + 5e-5 * np.cos(4.0))
    d = g.from_polylines(tmp_path / "lower.csv", tmp_path / "upper.npy", [(lo0, up0)], [(lo1, up1)],
                         dx=5e-5, obstacles=[grain], support_dx=SUPPORT_DX)
    assert [c.name for c in d.wall_curves][2] == "grain"
    assert d.wall_curves[0].name.startswith("lower wall")
    gp = d.walls.points[d.walls.group == 2]
    r = np.linalg.norm(gp - [1e-3, 5e-4], axis=1)
    assert len(gp) > 0 and r.max() < 1.5e-4 and r.min() > 1.5e-4 - 4 * 5e-5   # dummies inside the grain
    rf = np.linalg.norm(d.fluid.points - [1e-3, 5e-4], axis=1)
    assert rf.min() >= 1.5e-4 + 0.45 * 5e-5                                   # fluid outside it
    assert min_spacing(d.walls.points) >= 0.5 * d.dx
    assert g.coverage_holes(d)[1].max() <= 0.85 * d.dx


def svg_text():
    return ('<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
            '<path d="M 0 0 L 10 0 L 10 5" fill="none" stroke="black"/>'
            '<path d="M 2 2 L 4 2 L 4 4 L 2 4 Z" fill="none" stroke="black"/></svg>')


def dxf_text():
    ents = []

    def lw(pts, closed):
        s = ["0", "LWPOLYLINE", "8", "0", "90", str(len(pts)), "70", "1" if closed else "0"]
        for x, y in pts:
            s += ["10", repr(x), "20", repr(y)]
        return s
    ents += lw([(0.0, 0.0), (1.0, 0.0), (2.0, 0.5)], False)
    ents += ["0", "LINE", "8", "0", "10", "0.0", "20", "1.0", "11", "2.0", "21", "1.0"]
    ents += lw([(0.5, 0.3), (0.7, 0.3), (0.7, 0.6), (0.5, 0.6)], True)
    return "\n".join(["0", "SECTION", "2", "ENTITIES"] + ents + ["0", "ENDSEC", "0", "EOF"]) + "\n"


def test_load_svg(tmp_path):
    pytest.importorskip("lxml")
    f = tmp_path / "walls.svg"
    f.write_text(svg_text())
    curves = sorted(g.load_wall_curves(f, scale=1e-4), key=lambda c: c.closed)
    assert [c.closed for c in curves] == [False, True]
    assert np.allclose(curves[0].points, np.array([[0, 0], [10, 0], [10, 5]]) * 1e-4)
    assert len(curves[1].points) == 4 and str(f) in curves[1].name


def test_load_dxf(tmp_path):
    f = tmp_path / "walls.dxf"
    f.write_text(dxf_text())
    curves = g.load_wall_curves(f, scale=1e-3)
    opened = [c for c in curves if not c.closed]
    closed = [c for c in curves if c.closed]
    assert len(opened) == 2 and len(closed) == 1
    assert any(np.allclose(c.points, np.array([[0, 0], [1, 0], [2, 0.5]]) * 1e-3) for c in opened)
    assert np.allclose(np.sort(closed[0].points[:, 0]), np.array([0.5, 0.5, 0.7, 0.7]) * 1e-3)


def test_load_errors(tmp_path):
    with pytest.raises(GeometryError, match=re.escape(str(tmp_path / "missing.svg")) + ": does not exist"):
        g.load_wall_curves(tmp_path / "missing.svg")
    (tmp_path / "empty.dxf").write_text("")
    with pytest.raises(GeometryError, match=re.escape(str(tmp_path / "empty.dxf")) + ": is empty"):
        g.load_wall_curves(tmp_path / "empty.dxf")
    (tmp_path / "none.svg").write_text('<svg xmlns="http://www.w3.org/2000/svg"></svg>')
    with pytest.raises(GeometryError, match=re.escape(str(tmp_path / "none.svg")) + ": is empty"):
        g.load_wall_curves(tmp_path / "none.svg")
    (tmp_path / "junk.dxf").write_text("this is\nnot a dxf\n")
    with pytest.raises(GeometryError, match=re.escape(str(tmp_path / "junk.dxf")) + ": does not load"):
        g.load_wall_curves(tmp_path / "junk.dxf")
    (tmp_path / "bad.csv").write_text("1,2\n3,x\n")
    with pytest.raises(GeometryError, match="bad.csv: does not load"):
        g.load_wall_curves(tmp_path / "bad.csv")
    with pytest.raises(GeometryError, match=r"lower wall \(.*missing.csv\)|missing.csv: does not exist"):
        g.from_polylines(tmp_path / "missing.csv", tmp_path / "missing.csv", [], [], dx=1e-4,
                         support_dx=SUPPORT_DX)


# ------------------------------------------------------------------- 3D
def test_surface_layers_plane_mesh():
    trimesh = pytest.importorskip("trimesh")
    L, dx = 1e-3, 1e-4
    plane = trimesh.Trimesh(vertices=[[0, 0, 0], [L, 0, 0], [L, L, 0], [0, L, 0]], faces=[[0, 1, 2], [0, 2, 3]])
    s = sample_surface_layers(plane, dx, 3)
    assert s.points.shape[1] == 3 and s.normals.shape == s.points.shape
    for k in range(3):
        assert np.allclose(s.points[s.layer == k, 2], -(k + 0.5) * dx)      # fluid above (+z normals)
    assert np.allclose(s.normals, [0, 0, -1])
    assert min_spacing(s.points) >= 0.5 * dx
    n0 = (s.layer == 0).sum()
    assert 0.5 * (L / dx) ** 2 < n0 < 2 * (L / dx) ** 2
    rev = sample_surface_layers(plane, dx, 3, fluid_side="reverse")
    assert np.allclose(rev.points[rev.layer == 0, 2], 0.5 * dx)


def test_surface_layers_box():
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=(1e-3, 1e-3, 1e-3))
    s = sample_surface_layers(box, 1e-4, 2)
    assert min_spacing(s.points) >= 0.5 * 1e-4
    assert np.abs(s.points).max() < 0.5e-3                                  # inside the solid box
    assert set(np.unique(s.layer)) == {0, 1}


def test_surface_layers_heightmap():
    dx = 2e-5
    z = np.zeros((11, 21))                                                   # flat, 0.2 mm x 0.4 mm
    s = sample_surface_layers(z, dx, 4, spacing=2e-5)
    assert len(s.points) == 4 * 11 * 21
    assert np.allclose(np.sort(np.unique(s.points[:, 2])), -(np.arange(4)[::-1] + 0.5) * dx)
    slope = 0.3
    x = np.arange(21) * 2e-5
    zs = np.tile(slope * x, (11, 1))
    s2 = sample_surface_layers(zs, dx, 2, spacing=2e-5)
    # each layer sits (k+1/2) dx from the inclined plane z = slope x, on its lower side
    dist = (slope * s2.points[:, 0] - s2.points[:, 2]) / np.sqrt(1 + slope ** 2)
    assert np.allclose(dist, (s2.layer + 0.5) * dx)
    assert len(sample_surface_layers(z, dx, 2)) == 3                       # spacing defaults to dx
    with pytest.raises(GeometryError, match=r"height map: needs at least 2x2 finite values"):
        sample_surface_layers(np.zeros((1, 5)), dx, 2)


def test_geometry_is_plain_numpy():
    import subprocess
    import sys
    code = ("import sys, geometry; bad = [m for m in sys.modules if m.split('.')[0] in ('warp', 'warpsph')]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
