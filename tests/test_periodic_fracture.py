"""One periodic wavelength of eq. 17 (geometry/periodic.py, warpsph/cases/periodic_fracture.py):
the particles continue across the periodic seam, fill the channel's area, keep their distance,
and a = 0 gives the plates' lattice."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import geometry.periodic as gp
from geometry.errors import GeometryError
from warpsph.cases.periodic_fracture import (MEAN_APERTURE, WAVELENGTH, eq17_walls, mean_velocity,
                                            periodic_varying_aperture)
from warpsph.errors import ParameterError
from warpsph.kinds import FLUID, WALL


def nearest(points, period):
    images = np.vstack([points + [k * period, 0.0] for k in (-1, 0, 1)])
    d, _ = cKDTree(images).query(points, k=2)
    return d[:, 1]


@pytest.mark.parametrize("a,n_across", [(0.0, 20), (5e-5, 20), (1e-4, 30)])
def test_particles_fill_one_wavelength(a, n_across):
    case = periodic_varying_aperture(a=a, reynolds=10, n_across=n_across)
    dx = case.info["dx"]
    assert WAVELENGTH / dx == pytest.approx(round(WAVELENGTH / dx), abs=1e-9)
    x = case.particles.position[:, :2]
    kind = case.particles.kind
    fluid = kind == FLUID
    assert np.all((x[:, 0] >= 0) & (x[:, 0] < WAVELENGTH))
    lower, upper = eq17_walls(a)
    # fluid strictly inside, at least dx/2 (to rounding) from the wall line vertically-or-along-the-normal
    assert np.all(x[fluid, 1] > lower(x[fluid, 0])) and np.all(x[fluid, 1] < upper(x[fluid, 0]))
    # walls outside
    w = kind == WALL
    below = x[w, 1] < lower(x[w, 0])
    above = x[w, 1] > upper(x[w, 0])
    assert np.all(below | above)
    # the fluid's volumes add up to the channel's area (mean aperture x wavelength)
    assert case.particles.volume[fluid].sum() == pytest.approx(MEAN_APERTURE * WAVELENGTH, rel=1e-12)
    # no two particles closer than the geometry's merge radius, across the seam included
    d = nearest(x, WAVELENGTH)
    assert d.min() > 0.6 * dx
    # each wall layer has one particle per dx of its arc, which is 1 to 1.1 wavelengths long here
    per_layer = np.count_nonzero(w) / (2 * 4)
    assert WAVELENGTH / dx - 1 <= per_layer <= 1.1 * WAVELENGTH / dx


def test_flat_channel_is_the_lattice():
    """a = 0 at 30 across: rows at (k + 1/2) dx, every nearest-neighbour distance dx."""
    case = periodic_varying_aperture(a=0.0, reynolds=1, n_across=30)
    dx = case.info["dx"]
    x = case.particles.position[:, :2]
    fluid = case.particles.kind == FLUID
    rows = np.unique(np.round(x[fluid, 1] / dx - 0.5, 9))
    np.testing.assert_allclose(rows, np.arange(30), atol=1e-9)
    np.testing.assert_allclose(nearest(x, WAVELENGTH), dx, rtol=1e-9)


def test_offset_rows_are_periodic():
    """An offset row has a whole number of points per period, evenly spaced along the curve,
    so its spacing across the seam x = L -> 0 equals the spacing inside."""
    lower, _ = eq17_walls(1e-4)
    dx = gp.periodic_spacing(WAVELENGTH, 2.5e-5)
    p, spacing = gp.offset_row(lower, WAVELENGTH, dx, 1.5 * dx, -1.0)
    order = np.argsort(p[:, 0])
    q = p[order]
    steps = np.linalg.norm(np.diff(np.vstack([q, q[:1] + [WAVELENGTH, 0.0]]), axis=0), axis=1)
    assert steps.max() / steps.min() < 1.01  # chords of an evenly resampled curve
    assert spacing == pytest.approx(dx, rel=0.1)


def test_errors():
    with pytest.raises(GeometryError, match="divide"):
        lower, upper = eq17_walls(0.0)
        gp.periodic_channel(lower, upper, WAVELENGTH, 3.75e-5, 4)
    with pytest.raises(ParameterError, match="a must be >= 0"):
        periodic_varying_aperture(a=-1e-5)
    with pytest.raises(ParameterError, match="reynolds"):
        periodic_varying_aperture(reynolds=0)
    with pytest.raises(ParameterError, match="n_across = 8: the offset .* folds over"):
        periodic_varying_aperture(a=1e-4, n_across=8)


def test_mean_velocity_of_a_uniform_flow():
    """V = sum_i V_i u_i / (L e0): a uniform u gives u back (the volumes fill the area)."""
    import warpsph

    case = periodic_varying_aperture(a=5e-5, reynolds=1, n_across=20)
    case.particles.velocity[case.particles.kind == FLUID, 0] = 0.01
    sim = warpsph.Simulation(case, threads=1)
    try:
        assert mean_velocity(sim) == pytest.approx(0.01, rel=1e-6)
    finally:
        sim.close()
