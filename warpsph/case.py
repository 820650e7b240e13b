"""What a case hands the simulation: particles, parameters, where to probe, the exact answer.

``Case`` is data: the builders in :mod:`warpsph.cases` make one, :class:`~warpsph.simulation.Simulation`
consumes it, so it sits below both."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable

import numpy as np

from .builder import ParticleArrays
from .resolved import ResolvedParams

if TYPE_CHECKING:
    from geometry import FlowDomain

    from .boundaries import OpenBoundaries


@dataclass
class Case:
    """A ready-to-run set-up.

    particles: initial particles; params: resolved parameters;
    extent: ((3,), (3,)) bounds of where particles can be [m] (sizes the hash grid);
    probe_x [m], probe_y (M,) [m]: the sampling line of the velocity profile;
    probe_points: (M, 3) [m] the profile's points where they are not (probe_x, probe_y) (3D
    cases), probe_y then the coordinate across the flow at each [m];
    exact: u_x(y, t) [m/s] of the analytic solution (t = inf: steady), or None;
    info: plain-type description for summaries;
    open_boundaries: the entry/exit ports (``warpsph.boundaries.OpenBoundaries``), or None;
    capacity: particle slots the run needs (None: exactly the particles; open boundaries
    need spare slots for the particles they create);
    domain: the ``geometry.FlowDomain`` (2D) or ``geometry.ParticleDomain3D`` (3D) the
    particles were sampled from, or None;
    surfaces: the walls as meshes for the output, ((name, vertices (V, 3) [m], faces (F, 3)), ...).
    """

    name: str
    particles: ParticleArrays
    params: ResolvedParams
    extent: tuple[np.ndarray, np.ndarray]
    probe_x: float | None = None
    probe_y: np.ndarray | None = None
    exact: Callable | None = None
    info: dict = field(default_factory=dict)
    open_boundaries: "OpenBoundaries | None" = None
    capacity: int | None = None
    domain: "FlowDomain | None" = None
    probe_points: np.ndarray | None = None
    surfaces: tuple = ()
