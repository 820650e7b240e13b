"""Vectorised 2D geometry kernels (numpy + scipy.spatial.cKDTree).

All lengths in metres; points are (N, 2) float64 arrays, segments are given
by their start and end points a, b (S, 2).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def perp_right(t: np.ndarray) -> np.ndarray:
    """Rotate directions (..., 2) by -90 degrees: the right-hand normal."""
    return np.stack([t[..., 1], -t[..., 0]], axis=-1)


def unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(n > 0, n, 1.0)


def signed_area(poly: np.ndarray) -> float:
    """Shoelace area of a closed polygon (K, 2) [m^2]; > 0 for counter-clockwise."""
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def points_in_polygon(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Even-odd rule for the closed boundary made of segments a->b (any number of loops).

    Returns a bool (N,) array.  Points are sorted by y once, so each segment
    only visits the points whose y lies in its span (a contiguous slice).
    """
    x, y = points[:, 0], points[:, 1]
    order = np.argsort(y, kind="stable")
    xs, ys = x[order], y[order]
    inside = np.zeros(len(points), dtype=bool)
    lo = np.searchsorted(ys, np.minimum(a[:, 1], b[:, 1]), side="left")
    hi = np.searchsorted(ys, np.maximum(a[:, 1], b[:, 1]), side="left")
    for k in np.nonzero(hi > lo)[0]:                  # y in [min, max): the edge straddles the ray
        (xa, ya), (xb, yb) = a[k], b[k]
        sl = slice(lo[k], hi[k])
        xc = xa + (ys[sl] - ya) * (xb - xa) / (yb - ya)
        inside[sl] ^= xs[sl] < xc
    out = np.empty_like(inside)
    out[order] = inside
    return out


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Distance from p (N, 2) to segments a->b (N, 2) pairwise; returns (dist, closest point)."""
    ab = b - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
    c = a + t[:, None] * ab
    return np.linalg.norm(p - c, axis=1), c


def nearest_segment(points: np.ndarray, a: np.ndarray, b: np.ndarray, cutoff: float):
    """Distance from each point to the nearest segment, for distances up to cutoff.

    Returns (dist (N,), seg (N,) int, closest (N, 2)); dist = inf and seg = -1
    where no segment is within cutoff.  Candidate segments are found with a
    KD-tree on segment mid-points (exact for segments no longer than their
    mid-point search margin), then measured exactly.
    """
    n = len(points)
    dist = np.full(n, np.inf)
    seg = np.full(n, -1, dtype=np.int64)
    closest = np.full((n, 2), np.nan)
    if n == 0 or len(a) == 0:
        return dist, seg, closest
    mid = 0.5 * (a + b)
    half = 0.5 * float(np.linalg.norm(b - a, axis=1).max())
    pairs = cKDTree(points).sparse_distance_matrix(cKDTree(mid), cutoff + half, output_type="ndarray")
    if len(pairs) == 0:
        return dist, seg, closest
    i, j = pairs["i"].astype(np.int64), pairs["j"].astype(np.int64)
    d, c = point_segment_distance(points[i], a[j], b[j])
    keep = d <= cutoff
    i, j, d, c = i[keep], j[keep], d[keep], c[keep]
    order = np.lexsort((d, i))                       # by point, nearest first
    i, j, d, c = i[order], j[order], d[order], c[order]
    first = np.concatenate([[True], i[1:] != i[:-1]]) if len(i) else np.zeros(0, bool)
    dist[i[first]], seg[i[first]], closest[i[first]] = d[first], j[first], c[first]
    return dist, seg, closest


def segment_intersections(a1, b1, a2, b2):
    """Pairwise proper intersections of segments a1->b1 (P,) and a2->b2 (P,).

    Returns (hit (P,) bool, point (P, 2)).  Touching at end points counts.
    """
    r, s = b1 - a1, b2 - a2
    den = r[:, 0] * s[:, 1] - r[:, 1] * s[:, 0]
    qp = a2 - a1
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (qp[:, 0] * s[:, 1] - qp[:, 1] * s[:, 0]) / den
        u = (qp[:, 0] * r[:, 1] - qp[:, 1] * r[:, 0]) / den
    eps = 1e-12
    hit = (np.abs(den) > 0) & (t >= -eps) & (t <= 1 + eps) & (u >= -eps) & (u <= 1 + eps)
    return hit, a1 + np.nan_to_num(t)[:, None] * r


def thin(points: np.ndarray, r_min: float, priority: np.ndarray):
    """Greedy thinning: drop points closer than r_min to a kept point of higher priority.

    priority: (N,) sortable key, smaller = kept first.  Returns (keep (N,) bool,
    merged_into (N,) int: for each dropped point the kept one it was dropped for, -1 else).
    Only conflicting pairs (corners) are visited in Python.
    """
    n = len(points)
    keep = np.ones(n, dtype=bool)
    merged = np.full(n, -1, dtype=np.int64)
    if n < 2:
        return keep, merged
    pairs = cKDTree(points).query_pairs(r_min, output_type="ndarray")
    if len(pairs) == 0:
        return keep, merged
    rank = np.empty(n, dtype=np.int64)
    rank[np.lexsort((np.arange(n), priority))] = np.arange(n)
    lo = np.where(rank[pairs[:, 0]] < rank[pairs[:, 1]], pairs[:, 0], pairs[:, 1])
    hi = np.where(rank[pairs[:, 0]] < rank[pairs[:, 1]], pairs[:, 1], pairs[:, 0])
    order = np.lexsort((rank[hi], rank[lo]))
    for i, j in zip(lo[order], hi[order]):
        if keep[i] and keep[j]:
            keep[j] = False
            merged[j] = i
    return keep, merged
