"""Issue 11's features in the library: the cost estimate and its calibration (which must not
change the run), checkpoints at Ctrl-C and by the clock, the output-folder rule, ids and
colours in the outputs, the true maxima of an unstable run, the plots, and the messages."""

import io
import json
import signal
import textwrap
import time

import numpy as np
import pytest

pxr = pytest.importorskip("pxr")

from warpsph import cli, config, guard, runner  # noqa: E402
from warpsph.errors import InstabilityError, ParameterError  # noqa: E402
from warpsph.io.checkpoint import load_checkpoint  # noqa: E402
from warpsph.io.usd import read_point_cache  # noqa: E402
from warpsph.kinds import FLUID, WALL  # noqa: E402


def case_text(end_time, builder="poiseuille", extra="", output=""):
    return textwrap.dedent(f"""
        [case]
        builder = "{builder}"
        n_across = 8
        {extra}
        [run]
        end_time = {end_time}
        threads = 1
        [output]
        interval = 0.01
        {output}
        """)


def make_run(out, end_time, progress="none", **kw):
    text_kw = {k: kw.pop(k) for k in ("builder", "extra", "output") if k in kw}
    cfg = config.loads_case(case_text(end_time, **text_kw), "t.toml")
    return runner.Run.from_config(cfg, out, progress=progress, **kw)


def same_state(a, b):
    sa, sb = a.sim.state.to_arrays(), b.sim.state.to_arrays()
    return all(np.array_equal(sa[k], sb[k]) for k in sa) and a.sim.steps == b.sim.steps


@pytest.mark.parametrize("builder,extra", [("poiseuille", ""), ("poiseuille_open", "body_force = 2e-2")])
def test_calibration_leaves_the_run_bit_for_bit(tmp_path, builder, extra):
    """The estimate's timing steps are undone: a run that measured them ends where one that did
    not does, bit for bit (periodic and open boundaries)."""
    quiet = make_run(tmp_path / "a", 0.1, builder=builder, extra=extra)
    quiet.run()
    shown = make_run(tmp_path / "b", 0.1, progress="log", stream=io.StringIO(), builder=builder, extra=extra)
    summary = shown.run()
    assert summary["estimate"]["calibration_steps"] >= 3 and quiet.estimate_done is None
    assert same_state(quiet, shown)
    if builder == "poiseuille_open":
        assert shown.sim.boundaries.created == quiet.sim.boundaries.created > 0


def test_estimate_counts_steps_and_memory(tmp_path):
    from warpsph import cost

    run = make_run(tmp_path, 0.05)
    e = run.estimate(measure=False)
    p = run.sim.params
    assert e.particles == {"fluid": 8 * 9, "wall": 2 * 4 * 9, "entry": 0, "exit": 0} and e.capacity == 144
    assert e.dt == min(p.viscous_dt_limit, p.acoustic_dt_limit, p.force_dt_limit(2e-4)) and e.frames == 6
    assert e.steps == int(np.ceil(0.05 / e.dt)) + 6 and e.seconds_per_step is None
    # the neighbour list is the one solver.py allocates
    assert cost.neighbour_list_width(p.numerics) == run.sim.solver.max_neighbours
    assert e.memory == 144 * cost.bytes_per_slot(p.numerics)
    run.run()
    assert e.steps >= run.sim.steps  # the flow's accelerations can only shorten the step


def test_first_eta_excludes_compilation(tmp_path, monkeypatch):
    """The bar opens after the timing steps (which compile the kernels): a slow first step does
    not show in its elapsed time or its ETA."""
    from warpsph.runner import estimate

    real = estimate.calibrate

    def slow(sim, **kw):
        time.sleep(1.5)  # as a cold kernel cache would
        return real(sim, **kw)

    monkeypatch.setattr(estimate, "calibrate", slow)
    stream = io.StringIO()
    make_run(tmp_path, 0.02, progress="log", stream=stream, log_every=0.0).run()
    lines = [line for line in stream.getvalue().splitlines() if line.startswith("warpsph: t = ")]
    assert lines[0].startswith("warpsph: t = 0/0.02 s (0%), 00:00 elapsed")
    assert lines[-1].startswith("warpsph: t = 0.02/0.02 s (100%), 00:00 elapsed")


def test_ctrl_c_checkpoints_the_step_under_way(tmp_path):
    run = make_run(tmp_path, 1.0)
    real_step = run.sim.step

    def step(dt_max=None):
        if run.sim.steps == 50:
            signal.raise_signal(signal.SIGINT)  # the handler only takes note: the step goes on
        return real_step(dt_max)

    run.sim.step = step
    with pytest.raises(KeyboardInterrupt):
        run.run()
    _, meta = load_checkpoint(tmp_path / runner.CHECKPOINT_NAME)
    assert meta["solver"]["step"] == 51 == run.sim.steps
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "step 51" in summary["message"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back
    resumed = runner.Run.resume(tmp_path, end_time=0.2, progress="none")
    assert resumed.sim.steps == 51


def test_sigterm_is_ctrl_c_where_the_command_line_says_so(tmp_path):
    """Under ``sigterm_as_ctrl_c`` (the command line's), a first SIGTERM lets the step under way
    finish and checkpoints it, as Ctrl-C does; both handlers are put back afterwards."""
    from warpsph.runner.interrupt import sigterm_as_ctrl_c, terminate_as_interrupt

    before = signal.getsignal(signal.SIGTERM)
    run = make_run(tmp_path, 1.0)
    real_step = run.sim.step

    def step(dt_max=None):
        if run.sim.steps == 30:
            signal.raise_signal(signal.SIGTERM)
        return real_step(dt_max)

    run.sim.step = step
    with sigterm_as_ctrl_c():
        assert signal.getsignal(signal.SIGTERM) is terminate_as_interrupt
        with pytest.raises(KeyboardInterrupt):
            run.run()
        assert signal.getsignal(signal.SIGTERM) is terminate_as_interrupt
    assert signal.getsignal(signal.SIGTERM) is before
    _, meta = load_checkpoint(tmp_path / runner.CHECKPOINT_NAME)
    assert meta["solver"]["step"] == 31 == run.sim.steps
    assert json.loads((tmp_path / "summary.json").read_text())["status"] == "interrupted"


def test_checkpoints_by_the_clock(tmp_path):
    every_step = make_run(tmp_path / "a", 0.01, output="checkpoint_wall_interval = 1e-9")
    every_step.run()
    assert every_step.record.checkpoints_written == every_step.sim.steps + 1  # each step, and the end
    none = make_run(tmp_path / "b", 0.01, output="checkpoint_wall_interval = 0")
    none.run()
    assert none.record.checkpoints_written == 1  # the end only
    assert config.OutputSettings().checkpoint_wall_interval == 300.0


def test_output_folder_rule(tmp_path):
    from warpsph.runner.folder import prepare_folder

    out = tmp_path / "o"
    first = make_run(out, 0.01, output='format = ["usd", "vtu"]')
    first.run()
    (out / "mine.txt").write_text("keep")
    (out / "particles_frames" / "my_picture.png").write_text("keep")
    with pytest.raises(ParameterError, match=r"output folder .*o is not empty \(checkpoint.npz, mine.txt, "
                                             r"particles.pvd, particles.usdc and 2 more\): .*overwrite=True"):
        make_run(out, 0.01).run()
    prepare_folder(out, overwrite=True)
    assert sorted(p.name for p in out.rglob("*")) == ["mine.txt", "my_picture.png", "particles_frames"]
    with pytest.raises(ParameterError, match="output folder .*mine.txt is a file"):
        prepare_folder(out / "mine.txt")


def test_unstable_run_reports_true_maxima(tmp_path):
    """The guard stops a run whose speed blew up before any monitor ran: the summary's
    max_speed is the speed it reached, not 0."""
    run = make_run(tmp_path, 0.1, guard=config.GuardSettings(check_every=10))
    sim = run.sim
    real_step = sim.step

    def step(dt_max=None):
        dt = real_step(dt_max)
        if sim.steps == 5:
            import warp as wp

            v = sim.state.v.numpy()
            v[3] = (3834.0, 0.0, 0.0)
            drho = sim.state.drho.numpy()
            drho[4] = np.nan
            wp.copy(sim.state.v, wp.array(v, dtype=sim.state.v.dtype, device=sim.state.v.device))
            wp.copy(sim.state.drho, wp.array(drho, dtype=sim.state.drho.dtype, device=sim.state.drho.device))
        return dt

    sim.step = step
    with pytest.raises(InstabilityError, match="non-finite drho at particle 4"):
        run.run()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "unstable"
    assert summary["monitored"]["max_speed"] == pytest.approx(3834.0, rel=1e-6)
    assert summary["monitored"]["final_max_speed"] == pytest.approx(3834.0, rel=1e-6)


def test_instability_names_the_cell_reynolds_number(tmp_path):
    run = make_run(tmp_path, 0.1)
    sim = run.sim
    import warp as wp

    v = sim.state.v.numpy()
    v[sim.state.kind.numpy() == FLUID] = (0.1, 0.0, 0.0)  # 0.1 m/s at dx = 1.25e-4 m, nu = 1e-6: Re_cell 12.5
    drho = sim.state.drho.numpy()
    drho[7] = 80.0
    wp.copy(sim.state.v, wp.array(v, dtype=sim.state.v.dtype, device=sim.state.v.device))
    wp.copy(sim.state.drho, wp.array(drho, dtype=sim.state.drho.dtype, device=sim.state.drho.device))
    with pytest.raises(InstabilityError, match=r"cell Reynolds number u_max dx/nu = 12.5 \(u_max = 0.1 m/s\), above "
                                               r"the ~6 where the particles stay ordered \(default scheme\): it needs dx <= 6 nu/u_max = "
                                               r"6e-05 m \(>= 17 particles across 0.001 m; now dx = 0.000125 m\)"):
        guard.check_state(sim, config.GuardSettings())
    assert guard.cell_reynolds(sim)[0] == pytest.approx(12.5)


def test_missing_packages_are_named_before_the_run(tmp_path, monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name in ("meshio", "matplotlib")
                        else real(name, *a))
    with pytest.raises(ParameterError, match=r"format vtu needs meshio, which is not installed: pip install meshio"):
        make_run(tmp_path / "a", 0.01, output='format = ["vtu"]').run()
    with pytest.raises(ParameterError, match=r"--plot needs matplotlib, which is not installed: pip install"):
        make_run(tmp_path / "b", 0.01, output="plot = true").run()
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_ids_and_colours_in_the_outputs(tmp_path):
    from warpsph.io.colors import WALL_GREY, speed_colors
    from warpsph.io.paraview import read_pvd

    run = make_run(tmp_path, 0.02, output='format = ["usd", "vtu"]')
    run.run()
    data = read_point_cache(tmp_path / "particles.usdc")
    kind = run.sim.state.kind.numpy()
    last = data["frames"][-1]
    np.testing.assert_array_equal(last["fluid"]["id"], np.flatnonzero(kind == FLUID))  # the slots, for now
    np.testing.assert_array_equal(last["wall"]["id"], np.flatnonzero(kind == WALL))
    scale = run.sim.params.scales.velocity
    np.testing.assert_allclose(last["fluid"]["color"], speed_colors(last["fluid"]["speed"], scale), atol=1e-6)
    assert np.allclose(last["wall"]["color"], WALL_GREY)
    assert len(np.unique(last["fluid"]["color"], axis=0)) > 1  # the flow shows
    assert data["meta"]["display_color"]["speed_scale"] == pytest.approx(scale)
    _, mesh = read_pvd(tmp_path / "particles.pvd")[-1]
    np.testing.assert_array_equal(np.sort(mesh.point_data["id"]), np.flatnonzero(kind != 4))


def test_a_frame_may_carry_its_own_ids(tmp_path):
    from warpsph.io.paraview import ParaviewSeriesWriter, read_pvd
    from warpsph.io.usd import UsdPointCacheWriter

    n = 6
    frame = {"time": 0.0, "position": np.random.default_rng(0).random((n, 3)), "velocity": np.ones((n, 3)),
             "density": np.full(n, 1000.0), "pressure": np.zeros(n), "kind": np.array([0, 0, 0, 1, 1, 4]),
             "id": np.array([40, 41, 57, 3, 4, 99])}
    with UsdPointCacheWriter(tmp_path / "p.usda", 0.1) as w:
        w.write_frame(frame, index=7)
    data = read_point_cache(tmp_path / "p.usda")
    assert list(data["time_codes"]) == [7.0]
    assert data["frames"][0]["fluid"]["id"].tolist() == [40, 41, 57] and data["frames"][0]["wall"]["id"].tolist() == [3, 4]
    with ParaviewSeriesWriter(tmp_path / "p.pvd") as w:
        path = w.write_frame(frame, index=7)
    assert path.name == "p_000007.vtu"
    assert read_pvd(tmp_path / "p.pvd")[0][1].point_data["id"].tolist() == [40, 41, 57, 3, 4]


def test_profile_plot_in_mm_with_the_curve_wall_to_wall(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from warpsph.io import plots

    figures = []
    real_save = plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path: (figures.append(fig), real_save(fig, path))[1])
    run = make_run(tmp_path, 0.02, output="plot = true")
    summary = run.run()
    assert summary["outputs"]["profiles"] == "profiles.png" and summary["outputs"]["velocity_field"] == "velocity_field.png"
    profile_fig, field_fig = figures
    ax = profile_fig.axes[0]
    assert ax.get_ylabel() == "y (mm)" and ax.get_xlabel() == "u (mm/s)"
    curves = [line for line in ax.get_lines() if line.get_linestyle() == "-"]
    assert curves and all(line.get_ydata()[0] == 0.0 and line.get_ydata()[-1] == pytest.approx(1.0) for line in curves)
    legend = ax.get_legend()
    assert legend.get_bbox_to_anchor().x0 >= ax.get_window_extent().x1  # beside the axes, over no curve
    bar = field_fig.axes[1]
    assert field_fig.axes[0].get_xlabel() == "x (mm)" and "speed (mm/s)" in (bar.get_xlabel(), bar.get_ylabel())


def test_xdmf_is_a_deprecated_name_for_vtu(tmp_path, capsys):
    case = tmp_path / "c.toml"
    case.write_text(case_text(0.01))
    assert cli.main(["run", str(case), "--out", str(tmp_path / "o"), "--format", "usd,xdmf", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert err.strip() == ("warpsph: warning: output format 'xdmf' is now called 'vtu' (it writes ParaView VTU files "
                           "and a PVD series); 'xdmf' still works for now")
    assert (tmp_path / "o" / "particles.pvd").exists()
    assert json.loads((tmp_path / "o" / "summary.json").read_text())["outputs"]["vtu"] == "particles.pvd"


def test_geometry_refuses_non_positive_lengths():
    import geometry

    with pytest.raises(geometry.GeometryError, match=r"parallel_plates: aperture must be a positive length \[m\], "
                                                     r"got -0.001"):
        geometry.parallel_plates(aperture=-1e-3, support_dx=3.3)
    with pytest.raises(geometry.GeometryError, match="the walls cross"):
        geometry.varying_aperture(4e-4, support_dx=3.3)
    with pytest.raises(geometry.GeometryError, match="width must be a positive length"):
        geometry.orthogonal_intersection(width=0.0, support_dx=3.3)


def test_a_run_of_a_simulation_checkpoints_by_default(tmp_path):
    """runner.Run(sim, ...) with its defaults can be resumed (the end state is checkpointed)."""
    import warpsph

    def sim():
        return warpsph.Simulation(warpsph.couette(n_across=6), threads=1)

    out = config.OutputSettings(interval=0.01)  # the frame times of both legs are the straight run's
    ref = runner.Run(sim(), tmp_path / "a", 0.04, output=out, progress="none")
    ref.run()
    first = runner.Run(sim(), tmp_path / "b", 0.02, output=out, progress="none")
    first.run()
    assert (tmp_path / "b" / runner.CHECKPOINT_NAME).exists() and first.record.checkpoints_written == 1
    resumed = runner.Run.resume(tmp_path / "b", end_time=0.04, sim=sim(), progress="none")
    resumed.run()
    assert same_state(ref, resumed)
