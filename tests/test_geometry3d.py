"""3D particle sets (geometry/domain3d.py, geometry/contacts.py): plates, square duct, rough fracture."""
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from geometry import GeometryError
from geometry.domain3d import (FLUID, WALL, fracture_domain, kernel_sum, nearest_spacing, parallel_plates_3d,
                               square_duct)
from geometry.height_maps import FractureSurfaces
from geometry.rough_surfaces import rough_fracture

DX = 1e-5
SUPPORT = 3.3 * DX          # the Gaussian's 3h at h = 1.1 dx, as in 2D


def test_new_geometry_modules_import_nothing_of_warpsph():
    code = ("import sys\n"
            "import geometry.height_maps, geometry.rough_surfaces, geometry.contacts, geometry.domain3d\n"
            "bad = [k for k in sys.modules if k.split('.')[0] in ('warpsph', 'warp')]\n"
            "assert not bad, bad\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_kind_codes_mirror_warpsph():
    from warpsph.kinds import ParticleKind

    assert (FLUID, WALL) == (int(ParticleKind.FLUID), int(ParticleKind.WALL))


def _without(dom, drop):
    keep = ~drop
    return replace(dom, positions=dom.positions[keep], kind=dom.kind[keep], volume=dom.volume[keep],
                   layer=dom.layer[keep], part=dom.part[keep])


def test_parallel_plates_are_the_plain_lattice():
    d = parallel_plates_3d(20 * DX, 8 * DX, 7 * DX, DX, SUPPORT)
    n = int(np.ceil(SUPPORT / DX))
    assert d.n_layers == n == 4 and d.periodic == (True, True, False)
    assert d.n_fluid == 8 * 7 * 20 and d.n_wall == 8 * 7 * 2 * n
    np.testing.assert_allclose(d.volume, DX ** 3, rtol=1e-12)
    z = np.sort(np.unique(np.round(d.positions[:, 2] / DX, 9)))
    np.testing.assert_allclose(z, np.arange(-n, 20 + n) + 0.5)
    fz = d.positions[d.kind == FLUID, 2] / DX
    assert fz.min() == pytest.approx(0.5) and fz.max() == pytest.approx(19.5)
    assert np.all(d.positions[:, :2] > 0) and np.all(d.positions[:, 0] < 8 * DX)
    assert nearest_spacing(d).min() == pytest.approx(DX, rel=1e-9)
    ks = kernel_sum(d)
    assert ks.min() > 0.999 and ks.max() < 1.0
    # the check sees a missing layer
    holed = _without(d, (d.kind == WALL) & (d.layer == 1) & (d.part == 0))
    assert kernel_sum(holed).min() < 0.99
    np.testing.assert_allclose(d.aperture, 20 * DX)


def test_square_duct_corners_are_filled_once():
    w, h, length = 12 * DX, 10 * DX, 7 * DX
    d = square_duct(w, h, length, DX, SUPPORT)
    n = d.n_layers
    assert d.n_fluid == 7 * 12 * 10
    assert len(d) == 7 * (12 + 2 * n) * (10 + 2 * n)
    edges = d.part == d.parts.index("edges")
    y, z = d.positions[:, 1], d.positions[:, 2]
    beyond_two = ((y < 0) | (y > w)) & ((z < 0) | (z > h))
    assert np.array_equal(edges, beyond_two) and edges.sum() == 7 * 4 * n * n
    # each side wall holds n layers over the fluid's width, nothing else
    assert (d.part == 0).sum() == (d.part == 1).sum() == 7 * n * 10
    assert (d.part == 2).sum() == (d.part == 3).sum() == 7 * n * 12
    # no duplicates (periodic along x), and every fluid particle has a full support
    sp = nearest_spacing(d)
    assert sp.min() == pytest.approx(DX, rel=1e-9)
    ks = kernel_sum(d)
    assert ks.min() > 0.999 and ks.max() < 1.0
    # without the edge blocks the corner fluid would be short
    assert kernel_sum(_without(d, edges)).min() < 0.99


def test_wall_offsets_reach_the_planes():
    """Each single-wall dummy's offset lands on its wall plane along the normal, into the fluid;
    the duct's edge blocks and every fluid particle have none; rough walls give none at all."""
    w, h = 12 * DX, 10 * DX
    d = square_duct(w, h, 7 * DX, DX, SUPPORT)
    foot = d.positions + d.wall_offset
    for part, axis, plane in ((0, 1, 0.0), (1, 1, w), (2, 2, 0.0), (3, 2, h)):
        sel = d.part == part
        np.testing.assert_allclose(foot[sel, axis], plane, atol=1e-15)
        np.testing.assert_allclose(np.abs(d.wall_offset[sel, axis]), (d.layer[sel] + 0.5) * DX, rtol=1e-12)
        assert np.count_nonzero(d.wall_offset[sel]) == sel.sum()  # one component each
    assert not d.wall_offset[(d.part == d.parts.index("edges")) | (d.kind == FLUID)].any()
    plates = parallel_plates_3d(20 * DX, 8 * DX, 8 * DX, DX, SUPPORT)
    walls = plates.kind == WALL
    top = plates.part == 1
    np.testing.assert_allclose((plates.positions + plates.wall_offset)[walls, 2], np.where(top[walls], 20 * DX, 0.0),
                               atol=1e-15)
    assert fracture_domain(_rough(0.1), DX, SUPPORT).wall_offset is None


def _rough(rel=0.2, seed=1, n=40, e0=16 * DX, lam=None):
    L = n * DX
    return rough_fracture(n, n, L, L, hurst=0.8, mean_aperture=e0, relative_std=rel,
                          mismatch_wavelength=lam or L / 2, seed=seed)


@pytest.mark.parametrize("rel", [0.1, 0.3])
def test_rough_fracture_columns_fill_the_aperture_and_the_supports(rel):
    s = _rough(rel)
    d = fracture_domain(s, DX, SUPPORT)
    assert d.periodic == (True, True, False)
    e = d.aperture
    assert e.min() >= 4 * DX * (1 - 1e-12)
    # every column holds round(e/dx) fluid particles, and the fluid volume is the pore volume exactly
    fl = d.kind == FLUID
    col = (np.floor(d.positions[fl, 1] / DX) * 40 + np.floor(d.positions[fl, 0] / DX)).astype(int)
    np.testing.assert_array_equal(np.bincount(col, minlength=1600), np.rint(e / DX).ravel())
    assert d.volume[fl].sum() == pytest.approx(e.sum() * DX * DX, rel=1e-12)
    # the fluid lies between the walls, half a spacing clear of them
    zl = d.lower.ravel()[col]
    zu = d.upper.ravel()[col]
    s_c = (e.ravel() / np.rint(e / DX).ravel())[col]
    z = d.positions[fl, 2]
    assert np.all(z - zl >= 0.5 * s_c * (1 - 1e-9)) and np.all(zu - z >= 0.5 * s_c * (1 - 1e-9))
    # no duplicates or double layers; full supports everywhere
    assert nearest_spacing(d).min() > 0.87 * DX
    ks = kernel_sum(d)
    assert ks.min() > 0.998 and ks.max() < 1.001
    # matches the statistics asked for (no contact at 0.1; clipping moved the mean by < 1 % at 0.3)
    assert d.contact.mean_before == pytest.approx(16 * DX, rel=1e-12)
    assert abs(d.contact.volume_change) < 0.01


def test_steep_walls_get_deeper_dummies():
    n, L = 40, 40 * DX
    x = (np.arange(n) + 0.5) * DX
    X, _ = np.meshgrid(x, x)
    wave = 6 * DX * np.sin(2 * np.pi * X / (10 * DX))           # slope up to 3.8
    s = FractureSurfaces.from_arrays(wave, wave + 12 * DX, L, L)
    d = fracture_domain(s, DX, SUPPORT)
    assert d.layer.max() >= d.n_layers + 3
    ks = kernel_sum(d)
    assert ks.min() > 0.998
    # only n_layers behind the wall would leave holes in the supports
    assert kernel_sum(_without(d, (d.kind == WALL) & (d.layer >= d.n_layers))).min() < 0.97


def test_contact_clip_reports_what_it_changed():
    s = _rough(0.35, seed=4)
    e = s.aperture
    short = e < 4 * DX
    assert short.any()
    d = fracture_domain(s, DX, SUPPORT, contact="clip")
    r = d.contact
    assert r.n_short == short.sum() and r.area_fraction == pytest.approx(short.mean())
    assert d.aperture.min() == pytest.approx(4 * DX)
    np.testing.assert_allclose(d.aperture[~short], e[~short], rtol=1e-12)
    assert r.mean_after == pytest.approx(np.where(short, 4 * DX, e).mean(), rel=1e-12) and r.volume_change > 0
    np.testing.assert_allclose((d.lower + d.upper)[short], (s.lower.z + s.upper.z)[short], rtol=1e-12, atol=1e-18)
    assert "columns" in r.summary() and "%" in r.summary()


def test_contact_error_names_the_place_and_the_aperture():
    s = _rough(0.35, seed=4)
    e = s.aperture
    j, i = np.unravel_index(np.argmin(e), e.shape)
    xy = f"\\(x, y\\) = \\({(i + 0.5) * DX:.3e}, {(j + 0.5) * DX:.3e}\\) m"
    with pytest.raises(GeometryError, match=f"fracture: aperture {e.min():.3e} m at {xy} is below the minimum "
                                            f"4.000e-05 m; {(e < 4 * DX).sum()} of 1600 columns"):
        fracture_domain(s, DX, SUPPORT, contact="error")


def test_contact_obstacles_are_solid_pillars_with_full_supports():
    s = _rough(0.35, seed=4)
    short = s.aperture < 4 * DX
    d = fracture_domain(s, DX, SUPPORT, contact="obstacle")
    assert np.all(d.aperture[short] == 0) and np.all(d.aperture[~short] == s.aperture[~short])
    fl = d.kind == FLUID
    col = (np.floor(d.positions[:, 1] / DX) * 40 + np.floor(d.positions[:, 0] / DX)).astype(int)
    assert not np.any(short.ravel()[col[fl]])                 # no fluid in a contact column
    assert np.all(d.part[short.ravel()[col]] == d.parts.index("contact"))
    assert d.contact.volume_change < 0
    assert nearest_spacing(d).min() > 0.87 * DX
    assert kernel_sum(d).min() > 0.998


def test_a_finer_height_map_is_resampled_to_the_column_grid():
    fine = _rough(0.1, n=80, e0=16 * DX)          # 80 x 80 cells over 40 dx
    L = 80 * DX
    s = FractureSurfaces.from_arrays(fine.lower.z, fine.upper.z, L / 2, L / 2)
    d = fracture_domain(s, DX, SUPPORT)
    assert d.aperture.shape == (40, 40)
    np.testing.assert_allclose(d.lower, s.lower.resampled(40, 40).z)


@pytest.mark.parametrize("make, match", [
    (lambda: fracture_domain(_rough(0.1, e0=3.5 * DX), DX, SUPPORT),
     r"dx = 1\.0000e-05 m is larger than a quarter of the mean aperture <e> = 3\.5000e-05 m"),
    (lambda: fracture_domain(_rough(0.1, n=6, e0=8 * DX, lam=3 * DX), DX, SUPPORT),
     r"periodic length Lx = 6\.0000e-05 m is shorter than twice the kernel support \(2 x 3\.3000e-05"),
    (lambda: fracture_domain(_rough(0.1), 0.7 * DX, SUPPORT), r"Lx = 4\.000000e-04 m is not a whole number of dx"),
    (lambda: fracture_domain(_rough(0.1), DX, SUPPORT, contact="melt"), "contact must be one of"),
    (lambda: fracture_domain(_rough(0.1), DX, SUPPORT, min_aperture=2 * DX), "min_aperture .* is below 4 dx"),
    (lambda: parallel_plates_3d(3 * DX, 10 * DX, 10 * DX, DX, SUPPORT), "larger than a quarter of the mean"),
    (lambda: square_duct(12 * DX, 10.5 * DX, 7 * DX, DX, SUPPORT), "height = .* is not a whole number of dx"),
    (lambda: square_duct(12 * DX, 10 * DX, 6 * DX, DX, SUPPORT), "length = 6.0000e-05 m is shorter than twice"),
    (lambda: square_duct(3 * DX, 10 * DX, 7 * DX, DX, SUPPORT), "at least 4 dx"),
])
def test_bad_geometry_is_a_one_line_error_naming_the_part(make, match):
    with pytest.raises(GeometryError, match=match) as exc:
        make()
    assert "\n" not in str(exc.value)
