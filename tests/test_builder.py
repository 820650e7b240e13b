"""Host particle arrays: bad input is refused with a message naming the field and the particle."""

import numpy as np
import pytest

from warpsph.builder import ParticleArrays
from warpsph.errors import ParameterError


def arrays(**override):
    kw = dict(position=np.zeros((3, 2)) + np.arange(3)[:, None], kind=[0, 0, 1], volume=1e-10)
    kw.update(override)
    return ParticleArrays(**kw)


def test_nan_position_names_the_particle():
    pos = np.zeros((3, 2)) + np.arange(3)[:, None]
    pos[1, 0] = np.nan
    with pytest.raises(ParameterError, match=r"particle position is not finite at particle 1"):
        arrays(position=pos)


def test_nan_velocity_names_the_field():
    vel = np.zeros((3, 3))
    vel[2, 1] = np.inf
    with pytest.raises(ParameterError, match=r"particle velocity is not finite at particle 2"):
        arrays(velocity=vel)


@pytest.mark.parametrize("volume, message", [(0.0, "volume must be positive"), (-1e-10, "volume must be positive")])
def test_non_positive_volume(volume, message):
    with pytest.raises(ParameterError, match=message):
        arrays(volume=volume)


def test_unknown_kind_and_bad_shape():
    with pytest.raises(ParameterError, match=r"unknown particle kinds \[7\]"):
        arrays(kind=[0, 7, 1])
    with pytest.raises(ParameterError, match=r"positions must be \(N, 2\) or \(N, 3\)"):
        arrays(position=np.zeros((3, 4)))


def test_two_dimensional_input_gets_z_zero():
    p = arrays()
    assert p.position.shape == (3, 3) and not p.position[:, 2].any()
    assert p.velocity.shape == (3, 3) and p.volume.shape == (3,)
