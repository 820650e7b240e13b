"""A channel between two walls y = y_lower(x), y_upper(x) that repeat with period L in x,
sampled for an x-periodic SPH box [0, L) (one wavelength of the paper's eq. 17, say).

The layout follows the open domains' (``sampling.py``): dummy layer k on the offset of the wall
at (k + 1/2) dx along its outward normal, CONFORM_ROWS fluid rows on the offsets at (k + 1/2) dx
along the inward normal, and the lattice ((i + 1/2) dx, (j + 1/2) dx) in between, at least dx/2
from both walls and CONFORM_CLEAR dx from the conforming rows. What differs is periodicity:
each offset row is resampled at even arc length with a whole number of points per period, so
it continues across x = 0 / x = L exactly, and the lattice needs L / dx to be a whole number
(:func:`periodic_spacing` gives the spacing nearest a wanted one).
Volumes: dx^2 for the lattice and the dummies, arc spacing x dx for the conforming rows, then
one factor for the fluid so that it sums to the channel's area (as ``domain._fill_fluid``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.spatial import cKDTree

from .errors import GeometryError
from .sampling import CONFORM_CLEAR, CONFORM_ROWS

#: points per period on which the walls and their offsets are resolved before resampling
FINE = 8192


@dataclass(frozen=True)
class PeriodicChannel:
    """fluid (F, 2) [m], fluid_volume (F,) [m^2], walls (W, 2) [m], wall_layer (W,), wall_side (W,)
    (-1 below the lower wall, +1 above the upper), period L [m], dx [m], area [m^2]."""

    fluid: np.ndarray
    fluid_volume: np.ndarray
    walls: np.ndarray
    wall_layer: np.ndarray
    wall_side: np.ndarray
    period: float
    dx: float
    area: float


def periodic_spacing(period: float, dx: float) -> float:
    """The spacing nearest dx that divides the period a whole number of times [m]."""
    if not (period > 0 and dx > 0):
        raise GeometryError(f"period and dx must be positive, got {period!r}, {dx!r}")
    return period / max(1, round(period / dx))


def offset_row(y: Callable, period: float, dx: float, offset: float, side: float) -> tuple[np.ndarray, float]:
    """Points on the curve at distance ``offset`` from y = y(x) along its normal toward
    ``side`` (+1: +y, -1: -y), at even arc length with round(S / dx) points per period
    (S: the offset curve's length over one period), x wrapped into [0, L). Returns
    (points (M, 2), spacing S / M)."""
    x = np.arange(FINE) * (period / FINE)
    step = period / FINE
    yy = y(x)
    slope = (y(x + step) - y(x - step)) / (2.0 * step)
    norm = np.sqrt(1.0 + slope * slope)
    p = np.column_stack([x - side * offset * slope / norm, yy + side * offset / norm])
    q = np.vstack([p, p[:1] + [period, 0.0]])
    seg = np.linalg.norm(np.diff(q, axis=0), axis=1)
    if np.any(np.diff(q[:, 0]) <= 0):
        raise GeometryError(f"the offset {offset:.3g} m of a wall folds over (curvature radius below it)")
    s = np.concatenate([[0.0], np.cumsum(seg)])
    m = max(1, int(round(s[-1] / dx)))
    st = (np.arange(m) + 0.5) * (s[-1] / m)
    out = np.column_stack([np.interp(st, s, q[:, 0]), np.interp(st, s, q[:, 1])])
    out[:, 0] = np.mod(out[:, 0], period)
    return out, s[-1] / m


def _wall_tree(y: Callable, period: float):
    x = np.arange(FINE) * (period / FINE)
    pts = np.column_stack([x, y(x)])
    return cKDTree(np.vstack([pts + [k * period, 0.0] for k in (-1, 0, 1)]))


def _images(points: np.ndarray, period: float) -> np.ndarray:
    return np.vstack([points + [k * period, 0.0] for k in (-1, 0, 1)])


def periodic_channel(y_lower: Callable, y_upper: Callable, period: float, dx: float, n_layers: int,
                     conform_rows: int = CONFORM_ROWS) -> PeriodicChannel:
    """The particles of one period of the channel y_lower(x) < y < y_upper(x) (see the module
    docstring); dx must divide the period (:func:`periodic_spacing`)."""
    n_x = period / dx
    if abs(n_x - round(n_x)) > 1e-9 * n_x:
        raise GeometryError(f"dx = {dx:.6g} m does not divide the period {period:.6g} m; use periodic_spacing()")
    x_fine = np.arange(FINE) * (period / FINE)
    gap = y_upper(x_fine) - y_lower(x_fine)
    if gap.min() < (2 * conform_rows + 1) * dx:
        raise GeometryError(f"the channel narrows to {gap.min():.3g} m, under {2 * conform_rows + 1} dx = "
                            f"{(2 * conform_rows + 1) * dx:.3g} m")
    walls, layer, side = [], [], []
    for curve, out in ((y_lower, -1.0), (y_upper, 1.0)):
        for k in range(n_layers):
            p, _ = offset_row(curve, period, dx, (k + 0.5) * dx, out)
            walls.append(p)
            layer.append(np.full(len(p), k))
            side.append(np.full(len(p), int(out)))
    conform, conform_vol = [], []
    for curve, inward in ((y_lower, 1.0), (y_upper, -1.0)):
        for k in range(conform_rows):
            p, spacing = offset_row(curve, period, dx, (k + 0.5) * dx, inward)
            conform.append(p)
            conform_vol.append(np.full(len(p), spacing * dx))
    conform, conform_vol = np.vstack(conform), np.concatenate(conform_vol)
    clear = 0.5 * dx * (1.0 - 1e-9)
    xs = (np.arange(round(n_x)) + 0.5) * dx
    ys = (np.arange(int(np.floor(y_lower(x_fine).min() / dx)) - 1, int(np.ceil(y_upper(x_fine).max() / dx)) + 1)
          + 0.5) * dx
    X, Y = np.meshgrid(xs, ys, indexing="xy")
    lattice = np.column_stack([X.ravel(), Y.ravel()])
    inside = (lattice[:, 1] > y_lower(lattice[:, 0])) & (lattice[:, 1] < y_upper(lattice[:, 0]))
    lattice = lattice[inside]
    for curve in (y_lower, y_upper):
        d, _ = _wall_tree(curve, period).query(lattice)
        lattice = lattice[d >= clear]
    d, _ = cKDTree(_images(conform, period)).query(lattice)
    lattice = lattice[d >= CONFORM_CLEAR * dx]
    fluid = np.vstack([lattice, conform])
    volume = np.concatenate([np.full(len(lattice), dx * dx), conform_vol])
    area = float(np.mean(gap) * period)
    volume *= area / volume.sum()
    return PeriodicChannel(fluid=fluid, fluid_volume=volume, walls=np.vstack(walls), wall_layer=np.concatenate(layer),
                           wall_side=np.concatenate(side), period=period, dx=dx, area=area)
