"""The 3D cases at coarse resolution: the start-up plate flows and the duct against their exact
solutions (the full-resolution runs are benchmarks/validation_3d.py's), the duct series itself,
the geometry of the 3D builders (periodic box, corners, the 2D counterpart of the extruded eq. 17
case, the local cubic law's initial field), the periodic-flux monitor, the walls in the outputs,
and bad input through the command line (exit 2, one line naming the part and the place)."""

import json
import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from warpsph import cli
from warpsph.analysis.validation import validate_channel
from warpsph.analysis.validation_3d import validate_duct
from warpsph.cases import (duct, extruded_varying_aperture, poiseuille_3d, rough_fracture,
                           varying_aperture_columns)
from warpsph.cases.three_d import duct_centre_velocity, duct_flow_rate, duct_velocity
from warpsph.errors import ParameterError
from warpsph.kinds import FLUID, WALL
from warpsph.simulation import Simulation

NU = 1.0e-6


# ---------------------------------------------------------------------------- exact
def _poisson_duct(width, height, n):
    """Q of -lap u = F / nu (F = nu) on an n x n cell-centred grid, u = 0 on the walls (second order)."""
    hy, hz = width / n, height / n
    N = n * n
    idx = np.arange(N).reshape(n, n)
    rows, cols, vals = [], [], []
    for (dj, di, h) in ((0, 1, hy), (0, -1, hy), (1, 0, hz), (-1, 0, hz)):
        j, i = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        jj, ii = j + dj, i + di
        inside = (jj >= 0) & (jj < n) & (ii >= 0) & (ii < n)
        # (u_i - u_j) / h^2 to a neighbour cell; 2 u_i / h^2 to a wall half a cell away
        rows += [idx[inside], idx[inside], idx[~inside]]
        cols += [idx[inside], idx[jj[inside], ii[inside]], idx[~inside]]
        vals += [np.full(inside.sum(), 1.0 / h**2), np.full(inside.sum(), -1.0 / h**2),
                 np.full((~inside).sum(), 2.0 / h**2)]
    A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(N, N))
    u = spsolve(A.tocsc(), np.ones(N))
    return u.sum() * hy * hz


@pytest.mark.parametrize("width, height", [(1.0, 1.0), (1.0, 0.4)])
def test_duct_series_against_a_finite_difference_solve(width, height):
    """White's series (F = nu = 1) against a second-order solve, Richardson-extrapolated."""
    q64, q128 = _poisson_duct(width, height, 64), _poisson_duct(width, height, 128)
    assert duct_flow_rate(width, height, 1.0, 1.0) == pytest.approx((4 * q128 - q64) / 3, rel=2e-5)


def test_duct_series_limits():
    """A wide duct tends to the plates, 2b (2a)^3 F / (12 nu) (less the end correction 0.63 a/b);
    a square one has Q = 0.03514 W^4 F / nu and the axis velocity 0.07367 W^2 F / nu."""
    a, b = 0.5e-3, 50e-3
    plates = 2 * b * (2 * a) ** 3 / (12 * NU)
    assert duct_flow_rate(2 * a, 2 * b, 1.0, NU) == pytest.approx(plates * (1 - 0.630 * a / b), rel=1e-4)
    assert duct_flow_rate(1e-3, 1e-3, 1.0, NU) * NU / 1e-12 == pytest.approx(0.035144, rel=1e-4)
    assert duct_centre_velocity(1e-3, 1e-3, 1.0, NU) * NU / 1e-6 == pytest.approx(0.073671, rel=1e-4)


@pytest.mark.parametrize("width, height", [(1.0e-3, 1.0e-3), (1.0e-3, 0.4e-3)])
def test_duct_velocity_field(width, height):
    """The velocity series: zero on the four walls, the axis value of duct_centre_velocity, and
    its midpoint-rule integral over the section converges (second order) to duct_flow_rate.
    On the walls z = 0, H the terms fall as 1/n^3 only: 100 terms leave ~1e-6 of the axis value."""
    F = 1.0e-3
    tol = 1e-5
    y = np.linspace(0.0, width, 41)
    assert np.abs(duct_velocity(y, 0.0 * y, width, height, F, NU)).max() < tol * duct_centre_velocity(width, height, F, NU)
    assert np.abs(duct_velocity(y, height + 0.0 * y, width, height, F, NU)).max() < tol * duct_centre_velocity(
        width, height, F, NU)
    z = np.linspace(0.0, height, 41)
    assert np.abs(duct_velocity(0.0 * z, z, width, height, F, NU)).max() < tol * duct_centre_velocity(width, height, F, NU)
    assert duct_velocity(width / 2, height / 2, width, height, F, NU) == pytest.approx(
        duct_centre_velocity(width, height, F, NU), rel=1e-9)
    errors = []
    for n in (40, 80):
        yc, zc = np.meshgrid((np.arange(n) + 0.5) * width / n, (np.arange(n) + 0.5) * height / n)
        q = duct_velocity(yc, zc, width, height, F, NU).sum() * width * height / n**2
        errors.append(q / duct_flow_rate(width, height, F, NU) - 1.0)
    assert 0 < errors[1] < errors[0] and errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)


# ---------------------------------------------------------------------------- validations
@pytest.mark.parametrize("name", ["poiseuille-3d", "couette-3d"])
def test_plates_3d_at_10_across(name, tmp_path):
    """The start-up flows between plates periodic in x and y at 10 across, to the paper's three
    times, through the 2D JSON contract (measured 2.9-3.6 % at t = 0.0225 s, falling with time,
    as the 2D channel at 10 across; benchmarks/validation_3d.py holds the 1 % at 20 across)."""
    path = tmp_path / "r.json"
    r = validate_channel(name, n_across=10, end_time=0.1125, json_path=path, log=None)
    data = json.loads(path.read_text())
    for key in ("case", "scheme", "particles", "steps", "wall_time_s", "particle_steps_per_s", "dt", "profiles"):
        assert key in data
    assert data["parameters"]["numerics"]["dim"] == 3 and data["info"]["periodic"] == [True, True, False]
    errors = [p["l2_rel_error"] for p in r["profiles"]]
    assert len(errors) == 3 and max(errors) < 0.05 and errors[-1] < errors[0]
    assert len(r["profiles"][0]["y"]) == 10


def test_duct_at_8_across(tmp_path, capsys):
    """`warpsph validate duct` (second-order dummies): the JSON keys, a steady flow rate within 4 %
    of the series at 8 across (measured +2.27 %, of which +1.85 % is the particles' midpoint
    quadrature of the exact field; 16-20 across in benchmarks/results.md), and corners without
    gaps or double layers (one kernel sum at every fluid particle, 0.9995 as on the full lattice;
    nearest spacing dx)."""
    path = tmp_path / "duct.json"
    rc = cli.main(["validate", "duct", "--across", "8", "--json", str(path), "--quiet"])
    data = json.loads(path.read_text())
    for key in ("case", "scheme", "particles", "steps", "wall_time_s", "particle_steps_per_s", "width", "height",
                "body_force", "kinematic_viscosity", "flow_rate_sph", "flow_rate_exact", "rel_error"):
        assert key in data, key
    assert data["case"] == "duct" and data["steady"]
    assert data["wall_velocity"] == "second_order"
    assert abs(data["rel_error"]) < 0.04 and rc == 1  # the 1 % target is for 16-20 across
    assert data["rel_error_quadrature"] == pytest.approx(0.0185, abs=0.002)
    assert abs(data["wall_slip"]) < 0.01
    c = data["corners"]
    assert c["kernel_sum_max"] - c["kernel_sum_min"] < 1e-5 and c["nearest_spacing_min_dx"] == pytest.approx(1.0)
    assert c["kernel_sum_min"] == pytest.approx(0.9995, abs=2e-4)
    assert data["centre_velocity_sph"] == pytest.approx(1e-4, rel=0.1)
    assert "Q_sph" in capsys.readouterr().out


def test_duct_slip_of_adami_dummies_at_8_across():
    """Adami et al.'s dummies let the whole section slide: +4.7 % of u_axis on the first layer
    and +10.6 % on Q at 8 across (a second-order error, ~0.2 F dx^2 / nu), which the
    second-order model takes to +0.5 % (test_duct_at_8_across); the quadrature's bias is the same."""
    r = validate_duct(n_across=8, wall_velocity="extrapolated", log=None)
    assert r["steady"] and r["wall_velocity"] == "extrapolated"
    assert 0.03 < r["wall_slip"] < 0.07 and 0.08 < r["rel_error"] < 0.13
    assert r["rel_error_quadrature"] == pytest.approx(0.0185, abs=0.002)


def test_second_order_dummies_need_planar_walls():
    """A rough fracture's geometry gives no wall offsets: the model is refused in one line."""
    with pytest.raises(ParameterError, match="wall_velocity = 'second_order' needs the dummies' offsets"):
        Simulation(rough_fracture(n_across=4, mean_aperture=1e-4, length=0.4e-3, relative_std=0.1, seed=1,
                                  surface_cells=32, body_force=1e-3, wall_velocity="second_order"))


# ---------------------------------------------------------------------------- geometry of the cases
def test_duct_corners_and_box():
    case = duct(n_across=8)
    d = case.domain
    n, layers = 8, case.params.numerics.wall_layers
    per_slice = (n + 2 * layers) ** 2
    assert len(case.particles) == per_slice * case.info["n_along"]
    assert case.particles.count(FLUID) == n * n * case.info["n_along"]
    assert case.params.periodic[0] == (0.0, case.info["length"]) and case.params.periodic[1:] == (None, None)
    assert np.count_nonzero(d.part == d.parts.index("edges")) == 4 * layers**2 * case.info["n_along"]
    assert len(case.surfaces) == 4


def test_plates_box_and_exact_limit():
    case = poiseuille_3d(n_across=10)
    L = case.info["length"]
    assert case.params.periodic == ((0.0, L), (0.0, L), None)
    assert L > 2 * (case.params.support_radius + case.params.neighbour_skin)
    assert case.params.numerics.kernel == "gaussian" and case.params.numerics.morris_regularisation == 0.001
    z = case.probe_y
    assert case.exact(z, math.inf) == pytest.approx(2e-4 * z * (1e-3 - z) / (2 * NU))


def test_extruded_eq17_and_its_2d_counterpart():
    """The 2D case is the 3D case's row y = dx/2: same x and z, volumes over dx, same force and c0."""
    three = extruded_varying_aperture(1e-4, n_across=8, kernel="gaussian")
    two = varying_aperture_columns(1e-4, n_across=8)
    dx = three.info["dx"]
    row = np.abs(three.particles.position[:, 1] - 0.5 * dx) < 1e-12
    np.testing.assert_allclose(two.particles.position[:, 0], three.particles.position[row, 0])
    np.testing.assert_allclose(two.particles.position[:, 1], three.particles.position[row, 2])
    np.testing.assert_allclose(two.particles.volume, three.particles.volume[row] / dx)
    assert two.params.body_force == three.params.body_force and two.params.sound_speed == three.params.sound_speed
    assert two.params.numerics.dim == 2 and three.params.numerics.dim == 3
    ny = round(three.info["width"] / dx)
    assert row.sum() * ny == len(three.particles)


def test_rough_fracture_initial_field_carries_the_reynolds_flow():
    """initial_flow="reynolds": the particles' mean flux is the Reynolds equation's q (to the
    column discretisation), along x; the driving gives the target Re in that equation."""
    case = rough_fracture(n_across=6, length=4e-4, mean_aperture=1e-4, relative_std=0.2,
                          mismatch_wavelength=2e-4, surface_cells=32, reynolds=2.0, initial_flow="reynolds")
    p = case.particles
    fluid = p.kind == FLUID
    L, W = case.info["length"], case.info["width"]
    q = np.sum(p.volume[fluid] * p.velocity[fluid, 0]) / (L * W)
    assert q == pytest.approx(case.info["reynolds_flow_rate"], rel=0.02)
    assert case.info["reynolds_number_reynolds_eq"] == pytest.approx(2.0)
    assert np.all(p.velocity[p.kind == WALL] == 0)
    assert 0 < case.info["reynolds_hydraulic_aperture"] < case.info["mean_aperture"]
    assert [s[0] for s in case.surfaces] == ["lower surface", "upper surface"]



def test_an_expected_flow_ratio_scales_the_start_and_the_sound_speeds_velocity():
    """expected_flow_ratio r: the local cubic law's start is r times the Reynolds field, and the
    velocity that sizes the sound speed is r times the Reynolds peak; the driving is unchanged."""
    kwargs = dict(n_across=6, length=4e-4, mean_aperture=1e-4, relative_std=0.2, mismatch_wavelength=2e-4,
                  surface_cells=32, body_force=50.0, initial_flow="reynolds")
    full, third = rough_fracture(**kwargs), rough_fracture(expected_flow_ratio=1 / 3, **kwargs)
    assert np.allclose(third.particles.velocity, full.particles.velocity / 3, rtol=1e-12, atol=0)
    assert third.info["body_force"] == full.info["body_force"] == 50.0
    assert third.params.scales.velocity == pytest.approx(full.params.scales.velocity / 3)
    assert third.info["expected_flow_ratio"] == pytest.approx(1 / 3)
    with pytest.raises(ParameterError, match="expected_flow_ratio"):
        rough_fracture(expected_flow_ratio=0.0, **kwargs)

# ---------------------------------------------------------------------------- outputs and the monitor
def test_a_3d_run_writes_walls_and_its_flux(tmp_path):
    from warpsph.io.usd import read_point_cache
    from warpsph.runner import Run
    from warpsph.simulation import Simulation

    case = rough_fracture(n_across=6, length=4e-4, mean_aperture=1e-4, relative_std=0.1,
                          mismatch_wavelength=2e-4, surface_cells=32, initial_flow="reynolds")
    from warpsph.config import OutputSettings

    run = Run(Simulation(case, threads=1), tmp_path / "out", 2e-4,
              output=OutputSettings(interval=1e-4, format=("usd", "vtu")), progress="none")
    summary = run.run()
    run.sim.close()
    flux = summary["monitors"]["periodic_flux"]
    assert flux["samples_taken"] >= 2 and flux["flow_rate"] == pytest.approx(case.info["reynolds_flow_rate"], rel=0.1)
    data = read_point_cache(tmp_path / "out" / "particles.usdc")
    assert set(data["surfaces"]) == {"lower surface", "upper surface"}
    v, f = data["surfaces"]["upper surface"]
    assert f.max() < len(v) and v[:, 2].mean() == pytest.approx(case.domain.upper.mean(), rel=0.05)
    import meshio

    walls = meshio.read(tmp_path / "out" / "particles_surfaces.vtu")
    assert len(walls.cells_dict["triangle"]) == 2 * len(f)


# ---------------------------------------------------------------------------- bad input
MAPS_CASE = """
[case]
builder = "fracture_from_maps"
lower = "{lower}"
upper = "{upper}"
spacing = 2.5e-5
z_scale = 1e-6
n_across = 6
{extra}
[run]
end_time = 1e-4
threads = 1
"""


def _maps(tmp_path, lower, upper):
    np.savetxt(tmp_path / "lo.csv", lower, delimiter=",")
    np.savetxt(tmp_path / "up.csv", upper, delimiter=",")
    return "lo.csv", "up.csv"


def _run(tmp_path, text, capsys):
    (tmp_path / "case.toml").write_text(text)
    rc = cli.main(["run", str(tmp_path / "case.toml"), "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return rc, err


@pytest.mark.parametrize("what, message", [
    ("nan", r"lower surface \(.*lo.csv\): height map has NaN at index \[j, i\] = \[3, 5\], \(x, y\) = \(1.375e-04, 8.750e-05\) m"),
    ("grids", "the grids of the two surfaces differ"),
    ("dx", "larger than a quarter of the mean aperture"),
    ("period", "periodic length Ly"),
    ("enclose", "enclose no fluid region"),
])
def test_bad_maps_are_one_line_errors(tmp_path, capsys, what, message):
    rng = np.random.default_rng(0)
    lower = 5.0 * rng.standard_normal((32, 32))
    upper = lower + 200.0
    extra = ""
    if what == "nan":
        lower[3, 5] = np.nan
    elif what == "grids":
        upper = upper[:, :12]
    elif what == "dx":
        extra = "dx = 8.0e-5"
    elif what == "period":
        lower, upper = lower[:4], upper[:4]   # Ly = 100 um = 3 dx < 2 (support + skin)
    elif what == "enclose":
        upper = lower - 1.0
    lo, up = _maps(tmp_path, lower, upper)
    rc, err = _run(tmp_path, MAPS_CASE.format(lower=lo, upper=up, extra=extra), capsys)
    assert rc == 2 and err.startswith("warpsph: error: case.toml: [case] ")
    import re

    assert re.search(message, err), err


def test_a_fluid_mesh_that_is_not_closed(tmp_path, capsys):
    import trimesh

    box = trimesh.creation.box(extents=(1e-3, 1e-3, 2e-4))
    box.apply_translation((5e-4, 5e-4, 1e-4))
    open_box = trimesh.Trimesh(box.vertices, box.faces[:-2])
    open_box.export(tmp_path / "fluid.stl")
    text = ('[case]\nbuilder = "fracture_from_maps"\nfluid_mesh = "fluid.stl"\nlength = 1e-3\nwidth = 1e-3\n'
            'mesh_cells = 16\nn_across = 6\n[run]\nend_time = 1e-4\n')
    rc, err = _run(tmp_path, text, capsys)
    assert rc == 2 and "is not watertight" in err and "does not enclose a fluid region" in err
