"""3D wall layers from a surface mesh or a height map (for a later 3D solver).

The surface is sampled at ~dx and offset into the solid the same way as the
2D walls: layer k at (k+1/2) dx along the outward normal (away from the
fluid); candidates closer than 0.65 dx are merged, inner layers first.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.interpolate import RegularGridInterpolator

from ._geom import thin, unit
from .errors import GeometryError
from .sampling import THIN_RADIUS


class SurfaceLayers(NamedTuple):
    """points (N, 3) [m]; normals (N, 3) unit, away from the fluid; layer (N,) int."""

    points: np.ndarray
    normals: np.ndarray
    layer: np.ndarray


def sample_surface_layers(source, dx: float, n_layers: int = 4, spacing=None, origin=(0.0, 0.0),
                          fluid_side: str = "normal") -> SurfaceLayers:
    """Dummy wall layers behind a 3D surface.

    source: a trimesh.Trimesh (or anything trimesh.load gives a mesh for, e.g.
        a file path), or a height map: a 2D array z[j, i] [m] on the grid
        x = origin[0] + i*spacing_x, y = origin[1] + j*spacing_y.
    dx: particle spacing [m]; n_layers: layers behind the surface.
    spacing: height-map grid spacing [m], scalar or (sx, sy); default dx.
    fluid_side: "normal": the fluid is on the side the mesh face normals
        point to (outside a closed solid; ABOVE a height map); "reverse": the other side.
    """
    if not dx > 0 or int(n_layers) < 1:
        raise GeometryError(f"surface layers: need dx > 0 and n_layers >= 1 (got {dx}, {n_layers})")
    if isinstance(source, np.ndarray) and source.ndim == 2:
        pts, n_fluid = _heightmap_samples(source, dx, spacing, origin)
    else:
        pts, n_fluid = _mesh_samples(_as_mesh(source), dx)
    if fluid_side == "reverse":
        n_fluid = -n_fluid
    elif fluid_side != "normal":
        raise GeometryError(f"surface layers: fluid_side must be 'normal' or 'reverse', not {fluid_side!r}")
    outward = -n_fluid
    r = (np.arange(int(n_layers)) + 0.5) * dx
    P = (pts[None] + r[:, None, None] * outward[None]).reshape(-1, 3)
    N = np.broadcast_to(outward[None], (len(r),) + outward.shape).reshape(-1, 3)
    L = np.repeat(np.arange(int(n_layers)), len(pts))
    keep, _ = thin(P, THIN_RADIUS * dx, L)
    return SurfaceLayers(P[keep], np.ascontiguousarray(N[keep]), L[keep])


def _as_mesh(source):
    import trimesh

    mesh = source
    if not hasattr(source, "faces"):
        try:
            mesh = trimesh.load(source, force="mesh")
        except Exception as exc:
            raise GeometryError(f"surface file {source}: does not load ({exc})") from exc
    if mesh is None or len(getattr(mesh, "faces", [])) == 0:
        raise GeometryError(f"surface {source!r}: is empty (no faces)")
    return mesh


def _mesh_samples(mesh, dx: float):
    """Points ~dx apart on every face: centroids of a barycentric subdivision (deterministic)."""
    tri = np.asarray(mesh.triangles, dtype=float)                 # (F, 3, 3)
    nrm = unit(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    # n^2 sub-triangles of area <= dx^2/2: about two centroids per dx^2, thinned afterwards
    nsub = np.maximum(1, np.ceil(np.sqrt(2.0 * area) / dx)).astype(int)
    pts, nrms = [], []
    for n in np.unique(nsub):
        sel = np.nonzero(nsub == n)[0]
        i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        up = (i + j) <= n - 1                                    # upright sub-triangles
        dn = (i + j) <= n - 2                                    # inverted ones
        bu = np.column_stack([i[up] + 1 / 3, j[up] + 1 / 3]) / n
        bd = np.column_stack([i[dn] + 2 / 3, j[dn] + 2 / 3]) / n
        bc = np.vstack([bu, bd])                                 # (S, 2) barycentric (u, v)
        w0 = 1.0 - bc.sum(1)
        t = tri[sel]
        p = (w0[None, :, None] * t[:, None, 0] + bc[None, :, 0, None] * t[:, None, 1]
             + bc[None, :, 1, None] * t[:, None, 2])
        pts.append(p.reshape(-1, 3))
        nrms.append(np.repeat(nrm[sel], len(bc), axis=0))
    return np.vstack(pts), np.vstack(nrms)


def _heightmap_samples(z: np.ndarray, dx: float, spacing, origin):
    """Regular dx grid over the height map, heights and normals bilinearly interpolated."""
    if spacing is None:
        spacing = dx
    sx, sy = np.broadcast_to(np.asarray(spacing, dtype=float), (2,))
    z = np.asarray(z, dtype=float)
    if z.shape[0] < 2 or z.shape[1] < 2 or not np.isfinite(z).all():
        raise GeometryError(f"height map: needs at least 2x2 finite values, got shape {z.shape}")
    x = origin[0] + sx * np.arange(z.shape[1])
    y = origin[1] + sy * np.arange(z.shape[0])
    gy, gx = np.gradient(z, sy, sx)
    X, Y = np.meshgrid(np.arange(x[0], x[-1] + 1e-9 * dx, dx), np.arange(y[0], y[-1] + 1e-9 * dx, dx))
    q = np.column_stack([Y.ravel(), X.ravel()])
    Z = RegularGridInterpolator((y, x), z)(q)
    hx = RegularGridInterpolator((y, x), gx)(q)
    hy = RegularGridInterpolator((y, x), gy)(q)
    n_up = unit(np.column_stack([-hx, -hy, np.ones_like(hx)]))     # toward the fluid above
    return np.column_stack([X.ravel(), Y.ravel(), Z]), n_up
