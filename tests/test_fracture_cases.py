"""Fracture cases (warpsph.cases.fracture) built from geometry domains, and coarse end-to-end runs."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from geometry import GeometryError
from warpsph import exact
from warpsph.cases import fracture as fc
from warpsph.config import OutputSettings
from warpsph.runner import Run
from warpsph.runner.flow_monitor import SectionFlowMonitor
from warpsph.simulation import Simulation
from warpsph.errors import ParameterError
from warpsph.kinds import ENTRY, EXIT, FLUID, WALL

N = 8  # particles across the aperture / branch width: coarse


def build_all():
    return {
        "plates": fc.parallel_plates_case(gradient=1e-3, n_across=N, length=2e-3),
        "va0": fc.varying_aperture_case(0.0, gradient=1e-3, n_across=N),
        "va1": fc.varying_aperture_case(1e-4, gradient=1e-3, n_across=N),
        "ortho": fc.orthogonal_intersection_case(1e-3, n_across=N),
        "asym30": fc.asymmetric_intersection_case(30, 1e-3, n_across=N),
        "asym45": fc.asymmetric_intersection_case(45, 1e-3, n_across=N),
        "asym60": fc.asymmetric_intersection_case(60, 1e-3, n_across=N),
        "poly": fc.polyline_case([[0, 0], [2e-3, 1e-4], [4e-3, 0]], [[0, 6e-4], [2e-3, 7e-4], [4e-3, 6e-4]],
                                 [[[0, 0], [0, 6e-4]]], {"out": [[4e-3, 0], [4e-3, 6e-4]]}, dx=6e-4 / N,
                                 inlet_velocity=1e-3),
    }


@pytest.fixture(scope="module")
def cases():
    return build_all()


def test_kinds_volumes_velocities(cases):
    for name, c in cases.items():
        p = c.particles
        dx = c.info["dx"]
        assert set(np.unique(p.kind)) == {FLUID, WALL, ENTRY, EXIT}, name
        assert p.count(FLUID) == c.info["n_fluid"] == len(c.domain.fluid)
        assert p.count(WALL) == len(c.domain.walls)
        spec = c.open_boundaries
        n_cols = {q.name: round(q.width / dx) for q in spec.ports}
        assert p.count(ENTRY) == sum(4 * n_cols[q.name] for q in spec.ports if q.kind == "inlet")
        assert p.count(EXIT) == sum(4 * n_cols[q.name] for q in spec.ports if q.kind == "outlet")
        np.testing.assert_allclose(p.volume[p.kind == WALL], dx * dx)
        # fluid next to curved or oblique walls follows them (geometry's conforming rows) and
        # carries its own volume; the fluid volumes sum to the domain's area
        a, b = c.domain.boundary_a, c.domain.boundary_b
        area = 0.5 * float(np.sum(a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]))
        assert p.volume[p.kind == FLUID].sum() == pytest.approx(area, rel=1e-9), name
        np.testing.assert_allclose(p.volume[p.kind == FLUID], c.domain.fluid.volume)
        for q in spec.ports:   # each port layer column carries exactly its share of the width
            s, t = q.coords(p.position)
            sel = ((p.kind == ENTRY) | (p.kind == EXIT)) & (np.abs(s) < 4 * dx) & (t > 0) & (t < q.width)
            assert p.volume[sel].sum() == pytest.approx(4 * dx * q.width, rel=1e-9), (name, q.name)
        assert not p.wall_velocity[p.kind == WALL].any()
        assert not p.velocity[(p.kind == FLUID) | (p.kind == EXIT)].any()
        assert c.params.numerics.wall_layers == c.domain.n_layers == 4
        assert c.params.numerics.dx == dx
        assert c.params.fluid.density == 1000.0 and c.params.fluid.viscosity == pytest.approx(1e-3)
        lo, hi = c.extent
        assert (p.position[:, :2] >= lo[:2]).all() and (p.position[:, :2] <= hi[:2]).all()
        assert c.capacity > len(p)
        assert [q.name for q in c.open_boundaries.ports] == [q.name for q in c.domain.ports]
        json.dumps(c.info)  # plain types


def test_no_overlaps(cases):
    for name, c in cases.items():
        pos = c.particles.position[:, :2]
        d = cKDTree(pos).query(pos, k=2)[0][:, 1]
        assert d.min() >= 0.5 * c.info["dx"], name


def test_geometric_checks(cases):
    """The domains behind the cases pass geometry's checks at the coarse dx (spacing, coverage,
    no fluid outside the loop or within dx/2 of a wall) and the fluid count is the domain's."""
    from geometry import coverage_holes
    from geometry._geom import points_in_polygon

    for name, c in cases.items():
        c.domain.check()
        holes = coverage_holes(c.domain)
        gaps = holes[1] if isinstance(holes, tuple) else np.asarray(holes)
        if np.size(gaps):
            assert np.max(gaps) < 0.85 * c.info["dx"], name
        fluid = c.particles.position[c.particles.kind == FLUID, :2]
        assert points_in_polygon(fluid, c.domain.boundary_a, c.domain.boundary_b).all(), name


def test_entry_velocity_is_the_inlet_profile(cases):
    c = cases["ortho"]
    p = c.particles
    for port in c.open_boundaries.ports:
        s, t = port.coords(p.position)
        sel = (p.kind == ENTRY) & (s < 0) & (s > -4.01 * c.info["dx"]) & (t > 0) & (t < port.width)
        if port.kind != "inlet":
            assert not sel.any()
            continue
        v = p.velocity[sel, :2]
        assert np.allclose(v @ port.direction, 6e-3 * (t[sel] / port.width) * (1 - t[sel] / port.width), rtol=2e-3)
        np.testing.assert_allclose(p.wall_velocity[sel], p.velocity[sel])
        # the lattice mean of the sampled parabola is close to the prescribed mean
        assert np.mean(v @ port.direction) == pytest.approx(1e-3, rel=0.05)


def test_symmetric_intersection_is_symmetric(cases):
    c = cases["ortho"]
    p = c.particles
    for k in (FLUID, WALL, ENTRY, EXIT):
        a = p.position[p.kind == k, :2]
        b = a[:, ::-1]
        assert cKDTree(a).query(b)[0].max() < 1e-9 * 1e-3
        va, vb = p.velocity[p.kind == k, :2], None
        idx = cKDTree(a).query(b)[1]
        vb = va[idx][:, ::-1]          # velocity of the mirror particle, mirrored
        np.testing.assert_allclose(va, vb, atol=1e-12)


def test_a0_equals_parallel_plates():
    va = fc.varying_aperture_case(0.0, gradient=1e-3, n_across=N)
    pp = fc.parallel_plates_case(gradient=1e-3, aperture=fc.VA_APERTURE, length=fc.VA_LENGTH, n_across=N)
    for k in (FLUID, WALL, ENTRY, EXIT):
        a = va.particles.position[va.particles.kind == k]
        b = pp.particles.position[pp.particles.kind == k]
        assert len(a) == len(b)
        assert cKDTree(a).query(b)[0].max() < 1e-12
    assert va.params == pp.params


def test_bad_input_names_part_and_place(tmp_path):
    with pytest.raises(ParameterError, match=r"aperture .* between upper wall and lower wall .*\(x, y\)"):
        fc.polyline_case([[0, 0], [1e-3, 3e-4], [2e-3, 0]], [[0, 5e-4], [2e-3, 5e-4]], [[[0, 0], [0, 5e-4]]],
                         [[[2e-3, 0], [2e-3, 5e-4]]], dx=6.25e-5, inlet_velocity=1e-3)   # 3.2 dx in the middle
    with pytest.raises(ParameterError, match=r"amplitude a = 0.00035 m leaves a narrowest aperture of 5e-05 m = "
                                             r"0.53 dx, under the 4 dx a gap needs"):
        fc.varying_aperture_case(3.5e-4, gradient=1e-3, n_across=N)      # 0.05 mm where cos = 1
    with pytest.raises(ParameterError, match=r"amplitude a = 0.0004 m makes the walls cross: .* falls to -5e-05 m"):
        fc.varying_aperture_case(4e-4, gradient=1e-3, n_across=N)
    with pytest.raises(GeometryError, match=r"cross.*\(x, y\)"):
        fc.polyline_case([[0, 0], [1e-3, 8e-4], [2e-3, 0]], [[0, 5e-4], [2e-3, 5e-4]], [[[0, 0], [0, 5e-4]]],
                         [[[2e-3, 0], [2e-3, 5e-4]]], dx=6.25e-5, inlet_velocity=1e-3)
    with pytest.raises(ParameterError, match=r"inlet .*does not touch.*\(x, y\)"):
        fc.polyline_case([[0, 0], [2e-3, 0]], [[0, 5e-4], [2e-3, 5e-4]], [[[0, 0], [0, 4e-4]]],
                         [[[2e-3, 0], [2e-3, 5e-4]]], dx=6.25e-5, inlet_velocity=1e-3)
    empty = tmp_path / "empty.txt"
    empty.write_text("")
    with pytest.raises(ParameterError, match="empty.txt"):
        fc.polyline_case(empty, [[0, 5e-4], [2e-3, 5e-4]], [[[0, 0], [0, 5e-4]]], [[[2e-3, 0], [2e-3, 5e-4]]],
                         dx=6.25e-5, inlet_velocity=1e-3)
    with pytest.raises(ParameterError, match="inlet_velocity"):
        fc.orthogonal_intersection_case(inlet_velocity={"left": 1e-3}, n_across=N)
    with pytest.raises(ParameterError, match="gradient"):
        fc.varying_aperture_case(0.0, gradient=0.0, n_across=N)


def test_polyline_files(tmp_path):
    lo, up = tmp_path / "lower.txt", tmp_path / "upper.csv"
    lo.write_text("# x y [mm]\n0 0\n2 0.1\n4 0\n")
    up.write_text("x,y\n0,0.6\n2,0.7\n4,0.6\n")
    c = fc.polyline_case(lo, up, [[[0, 0], [0, 0.6]]], [[[4, 0], [4, 0.6]]], dx=0.6e-3 / N, scale=1e-3,
                         inlet_velocity=1e-3)
    assert c.particles.position[:, 0].max() > 4e-3 and c.info["ports"][0]["width"] == pytest.approx(6e-4)


def test_network_counterpart():
    net = exact.network_for_intersection(0.5e-3, 1e-3, {"left": 1e-3, "down": 1e-3})
    sol = net.solve()
    shares = sol.outflow_shares()
    assert shares["right"] == pytest.approx(0.5) and shares["up"] == pytest.approx(0.5)
    assert sum(sol.boundary_flow.values()) == pytest.approx(0.0, abs=1e-15)


# --------------------------------------------------------------------- end to end (coarse)
def measure(case, out_dir, end_time: float, samples: int = 3) -> dict:
    """The section-flow monitor's result of a Run of ``case`` to ``end_time``, sampled at
    ``samples`` frames (what every study point measures)."""
    run = Run(Simulation(case, threads=1), out_dir, end_time, output=OutputSettings(interval=end_time / samples),
              progress="none", monitors=[SectionFlowMonitor(samples=samples)])
    try:
        return run.run()["monitors"]["section_flow"]
    finally:
        run.sim.close()


def test_varying_aperture_runs_and_measures(tmp_path):
    c = fc.varying_aperture_case(5e-5, gradient=2e-3, n_across=N)
    r = measure(c, tmp_path, 0.03)
    assert r["steps"] >= 90 and r["time"] == pytest.approx(0.03) and np.isfinite(r["flow_rate"])
    assert r["flow_rate"] > 0                       # the gradient drives flow along +x
    assert set(r["sections"]) == {s["name"] for s in c.info["sections"]}
    assert [h["time"] for h in r["history"]] == pytest.approx([0.01, 0.02, 0.03])


def test_section_flow_is_averaged_over_the_frame_interval(tmp_path, monkeypatch):
    """The slab fluxes and the port layers' fluxes are read after every ``every`` steps as well
    as at each frame, and a frame's sample is their mean over the interval since the previous
    frame: with the readings replaced by the step count, each sample is the mean step number of
    its readings."""
    import warpsph.runner.flow_monitor as fm

    c = fc.parallel_plates_case(gradient=1e-3, n_across=N, length=2e-3)
    seen = []

    def reading(frame, volume, section, half_thickness):
        return float(seen[-1])

    monitor = SectionFlowMonitor(samples=3, every=2)
    original = monitor.sample

    def sample(run):
        seen.append(run.sim.steps)
        return original(run)

    monkeypatch.setattr(fm, "slab_flow_rate", reading)
    def port_reading(sim, frame=None, mass=None):
        return {"inlet": 2.0 * seen[-1], "outlet": 3.0 * seen[-1]}

    monkeypatch.setattr(fm, "port_mass_fluxes", port_reading)
    monitor.sample = sample
    end = 0.03
    run = Run(Simulation(c, threads=1), tmp_path, end, output=OutputSettings(interval=end / 3), progress="none",
              monitors=[monitor])
    try:
        run.run()
    finally:
        run.sim.close()
    history = monitor.history
    assert [h["time"] for h in history] == pytest.approx([end / 3, 2 * end / 3, end])
    frame_steps = [h["steps"] for h in history]
    start = 0
    for h, stop in zip(history, frame_steps):
        readings = [k for k in seen if start < k <= stop]
        assert readings[-1] == stop and len(readings) >= 2  # between the frames, and the frame itself
        for value in h["sections"].values():
            assert value == pytest.approx(np.mean(readings))
        rho0 = c.params.fluid.density  # and the port layers' fluxes, / rho0
        assert h["port_flux"] == pytest.approx({"inlet": 2.0 * np.mean(readings) / rho0,
                                                "outlet": 3.0 * np.mean(readings) / rho0})
        start = stop


def test_intersections_run_end_to_end(tmp_path):
    for c in (fc.orthogonal_intersection_case(2e-3, n_across=N), fc.asymmetric_intersection_case(45, 2e-3, n_across=N)):
        r = measure(c, tmp_path / c.name, 0.024)
        assert r["steps"] >= 250
        assert all(np.isfinite(v) for v in r["sections"].values())
        counts = r["counts"]
        assert counts["fluid"] > 0.9 * c.info["n_fluid"]   # no leak through walls or ports
        if c.info["alpha_deg"] == 0:
            q = r["sections"]
            assert q["right"] == pytest.approx(q["up"], rel=1e-2)   # mirror images


def test_warpsph_run_of_a_fracture_case_measures_its_sections(tmp_path):
    """Run's default monitors: a case with sections gets the section-flow monitor, which
    reports without stopping the run (steady or not)."""
    c = fc.parallel_plates_case(gradient=1e-3, n_across=N, length=2e-3)
    run = Run(Simulation(c, threads=1), tmp_path, 0.004, progress="none")
    try:
        summary = run.run()
    finally:
        run.sim.close()
    flow = summary["monitors"]["section_flow"]
    assert summary["stopped_by"] is None and summary["time"] == pytest.approx(0.004)
    assert flow["samples_taken"] == 50 and flow["flow_rate"] > 0


def test_varying_aperture_a0_is_the_cubic_law_and_a_reduces_flow(tmp_path):
    """Coarse (8 across, ~1000 steps each, two study points run here): a = 0 gives the cubic
    law within 4 %, a = 1e-4 m a mean velocity clearly below it (the paper's finding), and
    the e_h follows."""
    from warpsph.study import engine, point, study_from_dict

    study = study_from_dict({"study": {"end_time": 0.26, "samples": 10},
                             "case": {"builder": "varying_aperture", "dx": fc.VA_APERTURE / N},
                             "sweep": {"case.a": [0.0, 1e-4], "re": [1.0]}})
    points, _ = engine.prepare(study, tmp_path)
    flat, rough = (point.run_point(engine.point_spec(study, p, tmp_path, None)) for p in points)
    assert flat["v_ratio"] == pytest.approx(1.0, abs=0.04)
    assert flat["e_h_over_e_mech"] == pytest.approx(1.0, abs=0.015)
    assert rough["v_ratio"] < 0.9 and rough["e_hydraulic"] < flat["e_hydraulic"]


def test_network_counterpart_rotated_branch():
    """The rotated right branch has aperture w cos(alpha) over its axial length: less flow as alpha grows."""
    shares = [exact.network_for_intersection(0.5e-3, 1e-3, {"left": 1e-3, "down": 1e-3}, alpha_deg=a).solve()
              .outflow_shares()["right"] for a in (0, 30, 45, 60)]
    assert shares[0] == pytest.approx(0.5) and shares[2] == pytest.approx(0.2888, abs=1e-3)
    assert shares[0] > shares[1] > shares[2] > shares[3]
    assert exact.right_branch_aperture(0.5e-3, 60) == pytest.approx(0.25e-3)


def test_intersection_sections_sit_mid_way_along_each_straight_branch(cases):
    """The rotated right branch (docs/geometry.md): walls from the junction corners (w/2, -+w/2)
    along u = (cos a, -sin a), outlet perpendicular to u at branch_length from the mouth centre
    (w/2, 0). Each branch's section lies inside its fluid, perpendicular to its axis, spanning
    its walls, half way along its straight part; the pressure-fit window stays inside it."""
    from geometry._geom import points_in_polygon

    for name in ("ortho", "asym30", "asym45", "asym60"):
        c = cases[name]
        w, bl, dx = c.info["width"], c.info["branch_length"], c.info["dx"]
        al = np.radians(c.info["alpha_deg"])
        h = 0.5 * w
        u = np.array([np.cos(al), -np.sin(al)])
        axes = {"left": (np.array([1.0, 0.0]), np.array([-h - bl, 0.0])),          # (axis, port centre)
                "down": (np.array([0.0, 1.0]), np.array([0.0, -h - bl])),
                "up": (np.array([0.0, 1.0]), np.array([0.0, h + bl])),
                "right": (u, np.array([h, 0.0]) + bl * u)}
        # straight part along each axis (right: from the mouth centre (w/2, 0), where its lower
        # wall starts at (w/2) sin a; the others from the centre, walls from the corners at w/2)
        straight = {"left": (-h - bl, -h), "down": (-h - bl, -h), "up": (h, h + bl), "right": (h * abs(np.sin(al)), bl)}
        ports = {p.name: p for p in c.domain.ports}
        fluid = c.particles.position[c.particles.kind == FLUID, :2]
        for sec in c.info["sections"]:
            b = sec["name"]
            axis, pc = axes[b]
            p0, p1, n = (np.asarray(sec[k]) for k in ("p0", "p1", "normal"))
            assert ports[b].centre == pytest.approx(pc, abs=1e-12), (name, b)
            # perpendicular to the axis, normal along it, spanning the branch's normal aperture
            assert abs(np.dot(p1 - p0, axis)) < 1e-12 and abs(abs(np.dot(n, axis)) - 1.0) < 1e-12, (name, b)
            assert np.linalg.norm(p1 - p0) == pytest.approx(w * np.cos(al) if b == "right" else w, rel=1e-9)
            # half way along the straight part, in the branch's own axial coordinate
            origin = np.array([h, 0.0]) if b == "right" else np.zeros(2)
            s_lo, s_hi = straight[b]
            s_mid = float(np.dot(0.5 * (p0 + p1) - origin, axis))
            assert s_mid == pytest.approx(0.5 * (s_lo + s_hi), abs=1e-12), (name, b)
            # inside the fluid: the section's interior lies inside the domain, and the fluid the
            # slab (4 dx thick) collects is a full-width block of this branch only
            pts = p0 + np.linspace(0.02, 0.98, 50)[:, None] * (p1 - p0)
            assert points_in_polygon(pts, c.domain.boundary_a, c.domain.boundary_b).all(), (name, b)
            length = np.linalg.norm(p1 - p0)
            t = (fluid - p0) @ ((p1 - p0) / length)
            s = (fluid - p0) @ n
            slab = (np.abs(s) < 2 * dx) & (t > 0) & (t < length)
            vol = c.particles.volume[c.particles.kind == FLUID][slab].sum()
            assert vol == pytest.approx(4 * dx * length, rel=0.15), (name, b)   # 0.89-1.12 on the rotated branch
            sa = (fluid[slab] - origin) @ axis
            assert sa.min() > s_lo and sa.max() < s_hi, (name, b)
            # the pressure fit (20-80 % of the straight length from the port) stays inside it
            wl = c.info["walled_length"][b]
            assert wl == pytest.approx(s_hi - s_lo, abs=1e-12), (name, b)
            inward = np.array([0.2, 0.8]) * wl
            s_fit = s_lo + inward if b in ("left", "down") else s_hi - inward     # ports at s_lo / s_hi
            assert (s_fit > s_lo).all() and (s_fit < s_hi).all(), (name, b)


@pytest.mark.parametrize("numerics, support_dx, layers", [({}, 3.3, 4), ({"kernel": "wendland_c2"}, 2.2, 3),
                                                           ({"h_factor": 1.5}, 4.5, 5)])
def test_the_geometry_is_checked_for_the_kernels_support(numerics, support_dx, layers):
    """The builders hand geometry the kernel's support radius (geometry knows no kernel): the
    coverage check fills that support, with the layers the kernel needs."""
    c = fc.parallel_plates_case(n_across=8, length=2e-3, **numerics)
    assert c.domain.support_dx == pytest.approx(support_dx) == c.params.support_radius / c.params.numerics.dx
    assert c.domain.n_layers == layers == c.params.numerics.wall_layers
    assert set(np.unique(c.domain.walls.layer)) == set(range(layers))


def test_varying_aperture_sections_read_the_flow_rate_whatever_the_wall_phase():
    """On the case's own particles at the paper's dx, with u_x = Q / e(x) (the same flow rate Q
    through every x), a section's slab of one wavelength reads Q within 0.5 % at each of the
    five sections, throats and crests alike (measured: 0.27 % at most, a = 0.05 mm); a 4-dx
    slab reads the rounding of the particle columns to the local aperture, which alone spreads
    the sections by more than the 1 % the study holds them to (measured 3.4 %), so a spread
    there is a measuring error, not a leak."""
    from warpsph.runner.flow_monitor import slab_flow_rate

    a, q = 5.0e-5, 1.0e-6
    c = fc.varying_aperture_case(a=a, dx=2.5e-5)
    kind, x = c.particles.kind, c.particles.position
    lower, upper = fc.varying_aperture_walls(a)
    velocity = np.zeros_like(x)
    fluid = kind == 0
    velocity[fluid, 0] = q / (upper(x[fluid, 0]) - lower(x[fluid, 0]))
    frame = {"kind": kind, "position": x, "velocity": velocity}
    volume = c.particles.volume
    wide = [slab_flow_rate(frame, volume, s, s["half_thickness"]) for s in c.info["sections"]]
    assert all(s["half_thickness"] == pytest.approx(fc.VA_WAVELENGTH / 2) for s in c.info["sections"])
    assert np.max(np.abs(np.array(wide) / q - 1)) < 5e-3
    thin = [slab_flow_rate(frame, volume, s, 2 * c.params.numerics.dx) for s in c.info["sections"]]
    assert np.ptp(thin) / np.mean(thin) > 0.01
