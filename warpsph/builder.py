"""Host particle arrays (from a case or ``geometry``) -> ``Model`` + ``State`` on a device."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .errors import ParameterError
from .kinds import INACTIVE, ParticleKind
from .resolved import ResolvedParams
from .state import Model, State, allocate


@dataclass
class ParticleArrays:
    """Initial particles on the host.

    position: (N, 2) or (N, 3) [m]; kind: (N,) ParticleKind values; volume: (N,) [m^2 in 2D];
    velocity: (N, 3) initial velocity [m/s] or None (rest);
    wall_velocity: (N, 3) prescribed velocity [m/s] (walls: plate velocity; entry: inflow) or None.
    wall_offset: (N, 3) from each wall dummy to the nearest point of its wall [m] or None (zero:
        not known; the "second_order" dummy-velocity model needs it, ``kernels/wall_velocity.py``).
    """

    position: np.ndarray
    kind: np.ndarray
    volume: np.ndarray
    velocity: np.ndarray | None = None
    wall_velocity: np.ndarray | None = None
    wall_offset: np.ndarray | None = None

    def __post_init__(self):
        pos = np.asarray(self.position, dtype=np.float64)
        if pos.ndim != 2 or pos.shape[1] not in (2, 3):
            raise ParameterError(f"particle positions must be (N, 2) or (N, 3), got shape {pos.shape}")
        if pos.shape[1] == 2:
            pos = np.column_stack([pos, np.zeros(len(pos))])
        n = len(pos)
        self.position = pos
        self.kind = np.asarray(self.kind, dtype=np.int32).reshape(n)
        self.volume = np.broadcast_to(np.asarray(self.volume, dtype=np.float64), (n,)).copy()
        self.velocity = _vec3(self.velocity, n, "velocity")
        self.wall_velocity = _vec3(self.wall_velocity, n, "wall_velocity")
        self.wall_offset = _vec3(self.wall_offset, n, "wall_offset")
        for name in ("position", "volume", "velocity", "wall_velocity", "wall_offset"):
            bad = ~np.isfinite(getattr(self, name)).reshape(n, -1).all(axis=1)
            if bad.any():
                i = int(np.flatnonzero(bad)[0])
                raise ParameterError(f"particle {name} is not finite at particle {i} (position {pos[i, :2]})")
        if (self.volume <= 0).any():
            i = int(np.flatnonzero(self.volume <= 0)[0])
            raise ParameterError(f"particle volume must be positive; particle {i} has {self.volume[i]!r}")
        valid = set(int(k) for k in ParticleKind)
        if not set(np.unique(self.kind).tolist()) <= valid:
            raise ParameterError(f"unknown particle kinds {sorted(set(np.unique(self.kind).tolist()) - valid)}")

    def __len__(self) -> int:
        return len(self.position)

    def count(self, kind) -> int:
        return int(np.count_nonzero(self.kind == int(kind)))


def _vec3(values, n: int, name: str) -> np.ndarray:
    if values is None:
        return np.zeros((n, 3))
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 1:
        arr = np.broadcast_to(arr, (n, arr.shape[0]))
    if arr.shape[0] != n or arr.shape[1] not in (2, 3):
        raise ParameterError(f"particle {name} must be (N, 2) or (N, 3) with N = {n}, got {arr.shape}")
    if arr.shape[1] == 2:
        arr = np.column_stack([arr, np.zeros(n)])
    return arr.copy()


def build(
    particles: ParticleArrays, params: ResolvedParams, device: str, capacity: int | None = None
) -> tuple[Model, State]:
    """Allocate capacity slots (default: exactly the particles) and fill the first N."""
    n = len(particles)
    capacity = n if capacity is None else int(capacity)
    if capacity < n:
        raise ParameterError(f"capacity {capacity} is smaller than the {n} initial particles")
    numerics = params.numerics
    walls = particles.kind == int(ParticleKind.WALL)
    if numerics.wall_velocity == "second_order" and walls.any() and not particles.wall_offset[walls].any():
        raise ParameterError("numerics.wall_velocity = 'second_order' needs the dummies' offsets to their walls "
                             "(ParticleArrays.wall_offset), which this case's geometry does not give (planar walls "
                             "only: the duct and the 3D plates); use 'extrapolated'")
    model, state = allocate(capacity, numerics.dim, numerics.precision, device)
    np_scalar = np.float32 if numerics.precision == "fp32" else np.float64

    def fill(target: wp.array, values: np.ndarray, pad) -> None:
        full = np.empty((capacity,) + values.shape[1:], dtype=values.dtype)
        full[:n] = values
        full[n:] = pad
        wp.copy(target, wp.array(full.astype(np_scalar if values.dtype.kind == "f" else values.dtype),
                                 dtype=target.dtype, device=device))

    # dummies start at their prescribed velocity (the extrapolated model overwrites it per stage)
    velocity = particles.velocity.copy()
    velocity[walls] = particles.wall_velocity[walls]
    rho0 = params.fluid.density
    fill(model.mass, rho0 * particles.volume, 0.0)
    fill(model.wall_velocity, particles.wall_velocity, 0.0)
    fill(model.wall_offset, np.where(walls[:, None], particles.wall_offset, 0.0), 0.0)
    fill(state.x, particles.position, 0.0)
    fill(state.v, velocity, 0.0)
    fill(state.kind, particles.kind, INACTIVE)
    fill(state.id, np.arange(n, dtype=np.int32), -1)
    for name in ("x", "v"):
        wp.copy(getattr(state, name + "_saved"), getattr(state, name))
    return model, state
