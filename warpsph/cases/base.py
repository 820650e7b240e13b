"""What a case hands the simulation: particles, parameters, where to probe, the exact answer."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from ..builder import ParticleArrays
from ..params import ResolvedParams


@dataclass
class Case:
    """A ready-to-run set-up.

    particles: initial particles; params: resolved parameters;
    extent: ((3,), (3,)) bounds of where particles can be [m] (sizes the hash grid);
    probe_x [m], probe_y (M,) [m]: the sampling line of the velocity profile;
    exact: u_x(y, t) [m/s] of the analytic solution (t = inf: steady), or None;
    info: plain-type description for summaries.
    """

    name: str
    particles: ParticleArrays
    params: ResolvedParams
    extent: tuple[np.ndarray, np.ndarray]
    probe_x: float | None = None
    probe_y: np.ndarray | None = None
    exact: Callable | None = None
    info: dict = field(default_factory=dict)
