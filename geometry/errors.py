"""Errors raised by the geometry package."""
from __future__ import annotations

import numpy as np


class GeometryError(ValueError):
    """A geometry that cannot be turned into a valid SPH particle set.

    Messages name the part ("lower wall", "inlet 'left'", a file path) and,
    where there is one, the place as ``(x, y) = (1.234e-03, 5.000e-04) m``.
    """


def fmt_xy(p) -> str:
    """Format a 2D (or 3D) point in metres the way every message does."""
    p = np.asarray(p, dtype=float).ravel()
    if p.size == 3:
        return "(x, y, z) = ({:.3e}, {:.3e}, {:.3e}) m".format(*p)
    return "(x, y) = ({:.3e}, {:.3e}) m".format(p[0], p[1])
