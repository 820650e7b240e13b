"""Wall curves: construction, validation, loading from files and resampling.

A :class:`WallCurve` is a polyline in the x-y plane [m].  Open curves bound a
channel (the fluid lies on one side); closed curves are obstacles or complete
outlines.  Resampling places nodes at an even arc-length spacing ``ds ~ dx``
while keeping corners (turns sharper than ``corner_deg``) exactly.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .errors import GeometryError, fmt_xy

#: a vertex whose direction turns by more than this [deg] is a corner kept exactly
CORNER_DEG = 20.0


@dataclass(frozen=True)
class WallCurve:
    """A wall polyline.

    points: (M, 2) float64 vertices [m]; for a closed curve the last vertex is
        *not* repeated (the closing segment is implied).
    closed: whether the last vertex connects back to the first.
    name: used in every error message ("lower wall", "upper-right wall", ...).
    """

    points: np.ndarray
    closed: bool = False
    name: str = "wall"

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise GeometryError(f"{self.name}: points must have shape (M, 2), got {pts.shape}")
        bad = ~np.isfinite(pts).all(axis=1)
        if bad.any():
            raise GeometryError(f"{self.name}: vertex {int(np.argmax(bad))} is not finite")
        # drop repeated consecutive vertices (zero-length segments)
        if len(pts) > 1:
            scale = max(np.ptp(pts, axis=0).max(), 1e-300)
            step = np.linalg.norm(np.diff(pts, axis=0), axis=1)
            pts = pts[np.concatenate([[True], step > 1e-12 * scale])]
        closed = bool(self.closed)
        if len(pts) > 2 and np.linalg.norm(pts[-1] - pts[0]) <= 1e-12 * max(np.ptp(pts, axis=0).max(), 1e-300):
            pts, closed = pts[:-1], True          # an explicitly repeated first vertex closes it
        if len(pts) < 2:
            where = f" at {fmt_xy(pts[0])}" if len(pts) else ""
            raise GeometryError(f"{self.name}: needs at least 2 distinct points{where}")
        if closed and len(pts) < 3:
            raise GeometryError(f"{self.name}: a closed curve needs at least 3 distinct points at {fmt_xy(pts[0])}")
        pts.setflags(write=False)
        object.__setattr__(self, "points", pts)
        object.__setattr__(self, "closed", closed)

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_points(cls, arr, closed: bool = False, name: str = "wall") -> "WallCurve":
        """From an (M, 2) array of vertices [m]."""
        return cls(np.asarray(arr, dtype=float), closed, name)

    @classmethod
    def from_function(cls, f: Callable, x0: float, x1: float, n: int = 1001, name: str = "wall") -> "WallCurve":
        """The graph y = f(x) for x in [x0, x1] [m], sampled at n points (f is vectorised)."""
        x = np.linspace(x0, x1, int(n))
        y = np.broadcast_to(np.asarray(f(x), dtype=float), x.shape)
        return cls(np.column_stack([x, y]), False, name)

    @classmethod
    def from_parametric(cls, fn: Callable, t0: float, t1: float, n: int = 1001,
                        closed: bool = False, name: str = "wall") -> "WallCurve":
        """The curve (x, y) = fn(t) for t in [t0, t1]; fn returns (x, y) arrays or an (n, 2) array."""
        t = np.linspace(t0, t1, int(n))
        out = fn(t)
        pts = np.column_stack(out) if isinstance(out, (tuple, list)) else np.asarray(out, dtype=float)
        return cls(pts, closed, name)

    # ------------------------------------------------------------- properties
    @property
    def vertices(self) -> np.ndarray:
        """(M, 2) vertices, with the first repeated at the end when closed."""
        return np.vstack([self.points, self.points[:1]]) if self.closed else self.points

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return float(np.linalg.norm(np.diff(self.vertices, axis=0), axis=1).sum())

    def segments(self):
        """(a, b): segment start and end points, each (S, 2)."""
        v = self.vertices
        return v[:-1], v[1:]

    def reversed(self) -> "WallCurve":
        return WallCurve(self.points[::-1].copy(), self.closed, self.name)

    def renamed(self, name: str) -> "WallCurve":
        return WallCurve(self.points, self.closed, name)

    def require_closed(self) -> "WallCurve":
        """Return self, or raise when this is an open curve where a closed one is required."""
        if not self.closed:
            raise GeometryError(
                f"{self.name}: an open wall curve where a closed one is required; "
                f"it starts at {fmt_xy(self.points[0])} and ends at {fmt_xy(self.points[-1])}")
        return self

    # ------------------------------------------------------------- resampling
    def corner_indices(self, corner_deg: float = CORNER_DEG) -> np.ndarray:
        """Indices of vertices where the direction turns by more than corner_deg."""
        v = self.points
        if self.closed:
            d_in = v - np.roll(v, 1, axis=0)
            d_out = np.roll(v, -1, axis=0) - v
            idx = np.arange(len(v))
        else:
            d_in, d_out, idx = v[1:-1] - v[:-2], v[2:] - v[1:-1], np.arange(1, len(v) - 1)
        if len(idx) == 0:
            return idx
        cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
        dot = (d_in * d_out).sum(axis=1)
        turn = np.abs(np.degrees(np.arctan2(cross, dot)))
        return idx[turn > corner_deg]

    def resampled(self, ds: float, corner_deg: float = CORNER_DEG) -> "WallCurve":
        """Nodes at even arc length ~ds [m] along each piece between corners.

        Corners and the end points of an open curve are kept exactly; each piece
        gets round(piece_length / ds) (at least 1) equal segments.
        """
        corners = self.corner_indices(corner_deg)
        v = self.points
        if self.closed:
            start = int(corners[0]) if len(corners) else 0
            v = np.roll(v, -start, axis=0)
            v = np.vstack([v, v[:1]])                       # walk once round the loop
            breaks = np.concatenate([(corners - start) % len(self.points), [len(self.points)]])
            breaks = np.unique(np.concatenate([[0], breaks]))
        else:
            breaks = np.unique(np.concatenate([[0], corners, [len(v) - 1]]))
        pieces = [_resample_piece(v[a:b + 1], ds) for a, b in zip(breaks[:-1], breaks[1:])]
        out = np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])
        if self.closed:
            out = out[:-1]
        return WallCurve(out, self.closed, self.name)


def _resample_piece(v: np.ndarray, ds: float) -> np.ndarray:
    """Resample the polyline v (K, 2) at even arc length closest to ds; ends kept."""
    seg = np.linalg.norm(np.diff(v, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(1, int(round(s[-1] / ds)))
    if len(v) == 2:                                          # straight: exact linear interpolation
        f = np.linspace(0.0, 1.0, n + 1)[:, None]
        out = v[0] * (1.0 - f) + v[1] * f
    else:
        st = np.linspace(0.0, s[-1], n + 1)
        out = np.column_stack([np.interp(st, s, v[:, 0]), np.interp(st, s, v[:, 1])])
    out[0], out[-1] = v[0], v[-1]
    return out


# ------------------------------------------------------------------ file input
def load_wall_curves(path, scale: float = 1.0, name: str | None = None) -> list[WallCurve]:
    """Wall curves from a file; coordinates are multiplied by ``scale`` to give metres.

    DXF and SVG go through ``trimesh.load_path`` (open and closed paths; touching
    entities are chained into one polyline).  ``.txt``/``.csv``/``.dat``/``.xy``
    hold two columns x y (comma or whitespace separated, ``#`` comments) and
    ``.npy`` an (M, 2) array: one open polyline each (closed if the last row
    repeats the first).  Curves are named ``"<name or file> [i]"``.
    A missing, unreadable or empty file raises GeometryError naming the file.
    Note SVG's y axis points down: flip it (scale the points) if that matters.
    """
    path = Path(path)
    label = name or str(path)
    if not path.is_file():
        raise GeometryError(f"wall file {path}: does not exist")
    if path.stat().st_size == 0:
        raise GeometryError(f"wall file {path}: is empty (0 bytes)")
    suffix = path.suffix.lower()
    try:
        if suffix in (".dxf", ".svg"):
            polylines = _polylines_from_trimesh(path)
        elif suffix == ".npy":
            polylines = [np.load(path, allow_pickle=False)]
        else:
            polylines = [_load_columns(path)]
    except GeometryError:
        raise
    except Exception as exc:                                 # any parser failure: name the file
        raise GeometryError(f"wall file {path}: does not load ({type(exc).__name__}: {exc})") from exc
    polylines = [np.asarray(p, dtype=float) for p in polylines if np.asarray(p).size]
    if not polylines:
        raise GeometryError(f"wall file {path}: is empty (no curves found)")
    curves = []
    for i, p in enumerate(polylines):
        if p.ndim != 2 or p.shape[1] < 2:
            raise GeometryError(f"wall file {path}: curve {i} is not two columns x y (shape {p.shape})")
        nm = label if len(polylines) == 1 else f"{label} [{i}]"
        curves.append(WallCurve(p[:, :2] * scale, False, nm))
    return curves


def _load_columns(path: Path) -> np.ndarray:
    text = path.read_text()
    lines = [ln.split("#")[0].replace(",", " ").split() for ln in text.splitlines()]
    rows = [ln for ln in lines if ln]
    if not rows:
        return np.zeros((0, 2))
    try:
        return np.array([[float(c) for c in r[:2]] for r in rows], dtype=float)
    except ValueError:                                       # a header line: skip the first row
        return np.array([[float(c) for c in r[:2]] for r in rows[1:]], dtype=float)


def _polylines_from_trimesh(path: Path) -> list[np.ndarray]:
    import trimesh  # local: only file input needs it

    p = trimesh.load_path(str(path))
    if p is None or len(getattr(p, "entities", [])) == 0:
        return []
    parts = [np.asarray(e.discrete(p.vertices), dtype=float)[:, :2] for e in p.entities]
    return chain_polylines([q for q in parts if len(q) >= 2])


def chain_polylines(parts: list[np.ndarray], tol: float | None = None) -> list[np.ndarray]:
    """Join polylines whose end points coincide (within tol) into longer ones."""
    if not parts:
        return []
    if tol is None:
        scale = max(np.ptp(np.vstack(parts), axis=0).max(), 1e-300)
        tol = 1e-9 * scale
    todo = [np.asarray(q) for q in parts]
    out = []
    while todo:
        cur = todo.pop(0)
        grown = True
        while grown and np.linalg.norm(cur[-1] - cur[0]) > tol:
            grown = False
            for i, q in enumerate(todo):
                if np.linalg.norm(q[0] - cur[-1]) <= tol:
                    cur = np.vstack([cur, q[1:]])
                elif np.linalg.norm(q[-1] - cur[-1]) <= tol:
                    cur = np.vstack([cur, q[::-1][1:]])
                elif np.linalg.norm(q[-1] - cur[0]) <= tol:
                    cur = np.vstack([q, cur[1:]])
                elif np.linalg.norm(q[0] - cur[0]) <= tol:
                    cur = np.vstack([q[::-1], cur[1:]])
                else:
                    continue
                todo.pop(i)
                grown = True
                break
        out.append(cur)
    return out
