"""Particle kinds: one IntEnum shared by the host code, the kernels and the writers."""

from __future__ import annotations

from enum import IntEnum


class ParticleKind(IntEnum):
    """What a slot of the fixed-capacity particle arrays holds.

    The integer values are part of the file formats (USD, checkpoints) and of the kernels,
    which compare ``kind[i]`` against these values as compile-time constants.
    """

    FLUID = 0  #: interior fluid: integrates position, velocity and density
    WALL = 1  #: fixed dummy particle behind a solid wall: integrates density only
    ENTRY = 2  #: entry layer upstream of an inlet: prescribed velocity, becomes FLUID on entry
    EXIT = 3  #: exit layer downstream of an outlet: velocity from the neighbouring fluid
    INACTIVE = 4  #: a free slot: never a neighbour, never written out


FLUID = int(ParticleKind.FLUID)
WALL = int(ParticleKind.WALL)
ENTRY = int(ParticleKind.ENTRY)
EXIT = int(ParticleKind.EXIT)
INACTIVE = int(ParticleKind.INACTIVE)
