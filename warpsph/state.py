"""Static per-particle data (``Model``) and what changes each step (``State``).

Both hold Warp arrays of one fixed capacity; slots not in use have kind INACTIVE, so open
boundaries can create and remove particles without reallocating (see docs/physics.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from .kernels import dims, structs
from .kinds import INACTIVE


@dataclass
class Model:
    """Per-slot data that the step does not change.

    mass: (capacity,) particle mass [kg] (2D: per unit depth, rho0 * area).
    wall_velocity: (capacity,) vec3 prescribed velocity [m/s]: the plate velocity of a wall
        dummy (zero for a fixed wall), the inflow velocity of an entry particle.
    wall_offset: (capacity,) vec3 from a wall dummy to the nearest point of its wall [m] (the
        wall normal times the dummy's depth; zero where the geometry does not give it), read by
        the "second_order" dummy-velocity model (``kernels/wall_velocity.py``).
    """

    capacity: int
    dim: int
    precision: str
    device: str
    mass: wp.array
    wall_velocity: wp.array
    wall_offset: wp.array

    @property
    def scalar(self):
        return dims.SCALARS[self.precision]


@dataclass
class State:
    """The evolving particle state, one slot per particle.

    x: (capacity,) vec3 position [m] (z = 0 in 2D); v: vec3 velocity [m/s];
    drho: density deviation rho - rho0 [kg/m^3] (evolved instead of rho: see docs/physics.md);
    pressure [Pa]; strain: (capacity,) dim x dim strain rate [1/s] (eq. 10, the paper's scheme);
    kind: int32 ParticleKind; x_saved, v_saved, drho_saved: the predictor's copies of step n;
    id: int32 persistent particle id, so that a particle can be followed in the output where
    open boundaries recycle slots: the initial particles are 0 .. N-1, a particle an inlet
    creates gets capacity + (creations so far), an INACTIVE slot -1 until it is reused.
    time [s] and step count are host scalars.
    """

    x: wp.array
    v: wp.array
    drho: wp.array
    pressure: wp.array
    strain: wp.array
    kind: wp.array
    x_saved: wp.array
    v_saved: wp.array
    drho_saved: wp.array
    id: wp.array
    time: float = 0.0
    step: int = 0

    ARRAY_FIELDS = ("x", "v", "drho", "pressure", "strain", "kind", "x_saved", "v_saved", "drho_saved", "id")

    @property
    def capacity(self) -> int:
        return self.x.shape[0]

    def numpy(self, name: str) -> np.ndarray:
        """A host copy of one field."""
        return getattr(self, name).numpy().copy()

    def count(self, kind: int) -> int:
        return int(np.count_nonzero(self.kind.numpy() == int(kind)))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """Every field as numpy, for checkpoints."""
        return {name: self.numpy(name) for name in self.ARRAY_FIELDS}

    def load_arrays(self, arrays: dict[str, np.ndarray]) -> None:
        """Overwrite the fields in place from :meth:`to_arrays` output (same capacity)."""
        for name in self.ARRAY_FIELDS:
            target = getattr(self, name)
            src = np.asarray(arrays[name])
            if src.shape[0] != target.shape[0]:
                raise ValueError(f"state field {name}: capacity {src.shape[0]} != {target.shape[0]}")
            wp.copy(target, wp.array(src, dtype=target.dtype, device=target.device))


def particle_struct(model: Model, state: State):
    """The kernels' ``Particles`` struct (``kernels/structs.py``) over these arrays (no copy)."""
    p = structs.particle_struct(model.scalar, model.dim)()
    for name in ("x", "v", "drho", "pressure", "kind", "strain", "x_saved", "v_saved", "drho_saved", "id"):
        setattr(p, name, getattr(state, name))
    p.mass = model.mass
    p.wall_velocity = model.wall_velocity
    p.wall_offset = model.wall_offset
    return p


def allocate(capacity: int, dim: int, precision: str, device: str) -> tuple[Model, State]:
    """Zeroed Model and State; every slot INACTIVE."""
    t = dims.build(dims.SCALARS[precision], dim)
    scalar, vec3, matd = t.scalar, t.vec3, t.matd

    def zeros(dtype):
        return wp.zeros(capacity, dtype=dtype, device=device)

    model = Model(capacity, dim, precision, device, mass=zeros(scalar), wall_velocity=zeros(vec3),
                  wall_offset=zeros(vec3))
    kind = wp.full(capacity, INACTIVE, dtype=wp.int32, device=device)
    state = State(
        x=zeros(vec3),
        v=zeros(vec3),
        drho=zeros(scalar),
        pressure=zeros(scalar),
        strain=zeros(matd),
        kind=kind,
        x_saved=zeros(vec3),
        v_saved=zeros(vec3),
        drho_saved=zeros(scalar),
        id=wp.full(capacity, -1, dtype=wp.int32, device=device),
    )
    return model, state
