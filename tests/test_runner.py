"""warpsph.runner and ``warpsph run``: outputs, summary, checkpoints, resume, Ctrl-C and SIGTERM,
progress (the guard: tests/test_guard.py)."""

import io
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pxr = pytest.importorskip("pxr")
from pxr import Usd, UsdGeom  # noqa: E402

from warpsph import config, runner  # noqa: E402
from warpsph.cases import CASES  # noqa: E402
from warpsph.errors import ParameterError  # noqa: E402
from warpsph.io.checkpoint import load_checkpoint  # noqa: E402
from warpsph.io.usd import read_point_cache  # noqa: E402
from warpsph.kinds import FLUID, WALL  # noqa: E402

from run_cases import INTERVAL, ROOT, case_text, make_run  # noqa: E402


def test_outputs_usd_paraview_and_summary(tmp_path):
    run = make_run(tmp_path, 0.1, formats='["usd", "vtu"]', usda="true")
    summary = run.run()
    sim = run.sim
    n_frames = 6  # t = 0, 0.02, ..., 0.1
    path = tmp_path / "particles.usda"
    stage = Usd.Stage.Open(str(path))
    assert stage.GetStartTimeCode() == 0 and stage.GetEndTimeCode() == n_frames - 1
    assert stage.GetTimeCodesPerSecond() == pytest.approx(1.0 / INTERVAL)
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    data = read_point_cache(path)
    assert list(data["time_codes"]) == list(range(n_frames))
    np.testing.assert_allclose(data["time"], INTERVAL * np.arange(n_frames), rtol=1e-12, atol=1e-15)
    assert data["time"][-1] == sim.time
    # the last frame is the final state, as float32
    kind = sim.state.kind.numpy()
    last = data["frames"][-1]
    for k, name in ((FLUID, "fluid"), (WALL, "wall")):
        mask = kind == k
        np.testing.assert_array_equal(last[name]["position"], sim.state.x.numpy()[mask].astype(np.float32))
        np.testing.assert_array_equal(last[name]["velocity"], sim.state.v.numpy()[mask].astype(np.float32))
        rho = (1000.0 + sim.state.drho.numpy()[mask].astype(np.float64)).astype(np.float32)
        np.testing.assert_allclose(last[name]["density"], rho, rtol=1e-7)
    assert data["params"]["case"] == "poiseuille" and data["params"]["numerics"]["dx"] == pytest.approx(1.25e-4)
    # the first frame is the initial state: fluid at rest
    assert np.all(data["frames"][0]["fluid"]["speed"] == 0)
    # ParaView series with the same frames
    from warpsph.io.paraview import read_pvd

    series = read_pvd(tmp_path / "particles.pvd")
    assert [t for t, _ in series] == list(data["time"])
    assert len(series[-1][1].points) == int(np.count_nonzero(kind != 4))
    # summary.json
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk == summary
    assert summary["status"] == "finished" and summary["case"] == "poiseuille"
    assert summary["steps"] == sim.steps > 0 and summary["frames"] == n_frames
    assert summary["particles"]["fluid"] == 8 * sim.case.info["n_along"] == sim.fluid_count() and summary["particles"]["total"] == sim.n_particles
    assert summary["parameters"]["fluid"]["viscosity"] == pytest.approx(1e-3)
    assert summary["dt"]["min"] > 0 and summary["dt"]["max"] >= summary["dt"]["mean"] >= summary["dt"]["min"]
    assert summary["wall_time_s"] > 0 and summary["time"] == pytest.approx(0.1)
    mon = summary["monitored"]
    assert 0 < mon["max_speed"] < 2.5e-5 and 0 <= mon["max_density_deviation"] < 0.01
    assert 0 < mon["final_profile_l2_rel_error"] < 0.1
    assert summary["case_document"]["case"]["n_across"] == 8
    assert set(summary["outputs"]) == {"usd", "vtu", "checkpoint"}  # a checkpoint at the end by default


def straight(tmp_path, end_time):
    run = make_run(tmp_path / "straight", end_time)
    run.run()
    return run


def assert_same_state(a, b):
    sa, sb = a.sim.state.to_arrays(), b.sim.state.to_arrays()
    for name in sa:
        assert np.array_equal(sa[name], sb[name]), name
    assert a.sim.time == b.sim.time and a.sim.steps == b.sim.steps
    assert np.array_equal(a.sim.solver.x_at_build.numpy(), b.sim.solver.x_at_build.numpy())


def test_resume_is_bit_for_bit(tmp_path):
    end = 0.32  # end / 2 is a frame time: the first half's last step lands where the straight run's does
    ref = straight(tmp_path, end)
    assert ref.sim.solver.grid.builds >= 4  # rebuilds happen inside both halves
    # first half with checkpoints every 37 steps (the last one lands between grid builds),
    # then a final checkpoint at t = end / 2
    half = make_run(tmp_path / "split", end / 2, checkpoint_every=37)
    half.run()
    _, meta = load_checkpoint(tmp_path / "split" / runner.CHECKPOINT_NAME)
    assert meta["solver"]["step"] == half.sim.steps and meta["run"]["next_frame"] == 9
    assert 0 < meta["solver"]["steps_since_build"]  # resumed between two grid builds
    assert half.sim.solver.grid.builds >= 2
    resumed = runner.Run.resume(tmp_path / "split", end_time=end, progress="none")
    assert resumed.sim is not half.sim
    resumed.run()
    assert_same_state(ref, resumed)
    data = read_point_cache(tmp_path / "split" / "particles.usdc")
    np.testing.assert_allclose(data["time"], INTERVAL * np.arange(17), rtol=1e-12, atol=1e-15)
    ref_data = read_point_cache(tmp_path / "straight" / "particles.usdc")
    for fa, fb in zip(ref_data["frames"], data["frames"]):
        assert np.array_equal(fa["fluid"]["position"], fb["fluid"]["position"])
    summary = json.loads((tmp_path / "split" / "summary.json").read_text())
    assert summary["resumed_from"]["step"] == half.sim.steps and summary["steps"] == ref.sim.steps


def test_sigterm_stops_a_background_run_cleanly(tmp_path):
    """A run started as ``&`` or nohup start it (SIGINT ignored) and stopped with SIGTERM, as a
    batch scheduler or ``kill`` stops it: exit 130 with the one-line message, no traceback, a
    checkpoint of the last whole step and an "interrupted" summary."""
    out = tmp_path / "stopped"
    case = tmp_path / "case.toml"
    case.write_text(case_text(5.0, checkpoint_every=25))
    proc = subprocess.Popen(
        [sys.executable, "-m", "warpsph.cli", "run", str(case), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    try:
        deadline = time.time() + 60
        ckpt = out / runner.CHECKPOINT_NAME
        while time.time() < deadline and not (ckpt.exists() and load_checkpoint(ckpt)[1]["solver"]["step"] >= 50):
            assert proc.poll() is None, proc.stderr.read()
            time.sleep(0.05)
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=60)[1]
    finally:
        proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    summary = json.loads((out / runner.SUMMARY_NAME).read_text())
    _, meta = load_checkpoint(out / runner.CHECKPOINT_NAME)
    assert summary["status"] == "interrupted" and meta["solver"]["step"] >= 50


def test_killed_run_keeps_usd_and_checkpoint_and_resumes(tmp_path):
    out = tmp_path / "killed"
    case = tmp_path / "case.toml"
    case.write_text(case_text(5.0, checkpoint_every=25))
    proc = subprocess.Popen(
        [sys.executable, "-m", "warpsph.cli", "run", str(case), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, cwd=ROOT,
    )
    try:
        deadline = time.time() + 60
        ckpt = out / runner.CHECKPOINT_NAME
        while time.time() < deadline:
            if ckpt.exists() and proc.poll() is None:
                _, meta = load_checkpoint(ckpt)
                if meta["solver"]["step"] >= 75:
                    break
            assert proc.poll() is None, proc.stderr.read().decode()
            time.sleep(0.05)
        else:
            pytest.fail("no checkpoint at step 75 within 60 s")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    assert not (out / runner.SUMMARY_NAME).exists()
    data = read_point_cache(out / "particles.usdc")  # readable, with the frames so far
    n = len(data["time"])
    assert n >= 2 and list(data["time_codes"]) == list(range(n))
    np.testing.assert_allclose(data["time"], INTERVAL * np.arange(n), rtol=1e-12, atol=1e-15)
    arrays, meta = load_checkpoint(out / runner.CHECKPOINT_NAME)
    step, t_ckpt = meta["solver"]["step"], meta["solver"]["time"]
    assert step % 25 == 0 and arrays["state.x"].shape[0] == arrays["solver.x_at_build"].shape[0]
    # resume (through the CLI) a short way past the checkpoint; compare with a straight run
    end = round(t_ckpt + 2 * INTERVAL, 10)
    from warpsph.cli import main

    assert main(["run", "--resume", str(out), "--end-time", str(end), "--quiet"]) == 0
    summary = json.loads((out / runner.SUMMARY_NAME).read_text())
    assert summary["status"] == "finished" and summary["resumed_from"]["step"] == step
    ref = straight(tmp_path, end)
    resumed_state = load_checkpoint(out / runner.CHECKPOINT_NAME)[0]
    for name, value in ref.sim.state.to_arrays().items():
        assert np.array_equal(value, resumed_state[f"state.{name}"]), name
    data = read_point_cache(out / "particles.usdc")
    ref_data = read_point_cache(tmp_path / "straight" / "particles.usdc")
    assert np.array_equal(data["time"], ref_data["time"])  # frames after the checkpoint rewritten once
    assert np.array_equal(data["frames"][-1]["fluid"]["position"], ref_data["frames"][-1]["fluid"]["position"])


def test_resume_a_run_made_without_a_case_file(tmp_path):
    import warpsph

    def sim():
        return warpsph.Simulation(warpsph.couette(n_across=6), threads=1)

    out = config.OutputSettings(interval=INTERVAL, checkpoint_every=15)
    ref = runner.Run(sim(), tmp_path / "a", 0.16, output=out, progress="none")
    ref.run()
    runner.Run(sim(), tmp_path / "b", 0.08, output=out, progress="none").run()
    with pytest.raises(ParameterError, match="holds no case document .* pass sim=Simulation"):
        runner.Run.resume(tmp_path / "b")
    resumed = runner.Run.resume(tmp_path / "b", end_time=0.16, sim=sim(), progress="none")
    resumed.run()
    assert_same_state(ref, resumed)


def test_ctrl_c_keeps_checkpoint_and_frames(tmp_path):
    run = make_run(tmp_path, 1.0, checkpoint_every=20)
    real_step = run.sim.step

    def step(dt_max=None):
        if run.sim.steps == 50:
            raise KeyboardInterrupt
        return real_step(dt_max)

    run.sim.step = step
    with pytest.raises(KeyboardInterrupt):
        run.run()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted" and "step 50" in summary["message"]
    _, meta = load_checkpoint(tmp_path / runner.CHECKPOINT_NAME)
    assert meta["solver"]["step"] == 40
    data = read_point_cache(tmp_path / "particles.usdc")
    assert len(data["time"]) == summary["frames"] >= 2


def test_progress_is_tqdm_in_every_mode():
    """A bar on a terminal, tqdm's own status as whole lines on a log, nothing when quiet."""
    from tqdm import tqdm

    from warpsph.runner.progress import advance, note, open_progress

    class Tty(io.StringIO):
        def isatty(self):
            return True

    bar = Tty()
    p = open_progress(1.0, "auto", bar)
    assert isinstance(p, tqdm) and p.warpsph_mode == "bar"
    advance(p, 0.5, 100, 2000.0)
    p.refresh()
    note(p, "warpsph: a line of its own")
    advance(p, 1.0, 200)
    p.close()
    text = bar.getvalue()
    # tqdm's bar: carriage returns, percentage, simulated time, our postfix and tqdm's ETA
    assert "\r" in text and " 50%|" in text and "100%|" in text and text.endswith("\n")
    assert "t = 0.5/1 s" in text and "step 100, 2000 steps/s" in text and "t = 1/1 s" in text and "<" in text
    assert "\nwarpsph: a line of its own\n" in text.replace("\r", "\n")
    log = io.StringIO()
    p = open_progress(1.0, "auto", log, log_every=0.0)
    assert p.warpsph_mode == "log"
    advance(p, 0.25, 10)
    advance(p, 0.5, 20)
    p.close()
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and all(line.startswith("warpsph: t = ") and "ETA" in line for line in lines)
    assert any(line.startswith("warpsph: t = 0.25/1 s (25%)") and "step 10" in line for line in lines)
    assert lines[-1].startswith("warpsph: t = 0.5/1 s (50%)")
    slow = io.StringIO()
    p = open_progress(1.0, "log", slow, log_every=3600.0)
    advance(p, 0.25, 10)
    advance(p, 0.5, 20)  # within log_every of the first line: none
    assert len(slow.getvalue().splitlines()) == 1
    quiet = io.StringIO()
    p = open_progress(1.0, "none", quiet)
    advance(p, 0.5, 10)
    note(p, "x")
    p.close()
    assert quiet.getvalue() == ""
    with pytest.raises(ParameterError, match="progress mode must be one of auto, bar, log, none; got 'loud'"):
        open_progress(1.0, "loud")
    import warpsph.runner as package

    assert not hasattr(package, "Progress")  # no hand-written progress class left


def test_run_logs_when_not_a_tty(tmp_path):
    """On a log: the cost estimate first (a measured rate), then tqdm's status lines."""
    stream = io.StringIO()
    run = make_run(tmp_path, 0.04, progress="auto", stream=stream, log_every=0.0)
    summary = run.run()
    lines = stream.getvalue().splitlines()
    head = lines.index(f"warpsph: poiseuille in {tmp_path}: estimate")
    table = lines[head + 1:head + 8]
    assert [row.split()[0] for row in table] == ["particles", "time", "steps", "step", "wall", "memory", "frames"]
    assert "steps/s" in table[3] and "measured" in table[3]
    log = lines[head + 8:]
    assert log and all(line.startswith("warpsph: t = ") for line in log)
    assert log[-1].startswith("warpsph: t = 0.04/0.04 s (100%)")
    est = summary["estimate"]
    assert est["steps"] >= summary["steps"] > 0 and est["seconds_per_step"] > 0 and est["calibration_steps"] >= 3


def test_cli_list_run_and_errors(tmp_path, capsys):
    from warpsph.cli import main

    assert main(["run", "--list"]) == 0
    out = capsys.readouterr().out
    assert "couette" in out and "poiseuille" in out
    case = tmp_path / "case.toml"
    case.write_text(case_text(0.04))
    assert main(["run", str(case), "--out", str(tmp_path / "o"), "--format", "usd,vtu", "--quiet",
                 "--output-interval", "0.01", "--checkpoint-every", "10", "--plot"]) == 0
    o = tmp_path / "o"
    assert len(read_point_cache(o / "particles.usdc")["time"]) == 5
    assert (o / "particles.pvd").exists() and (o / runner.CHECKPOINT_NAME).exists()
    assert (o / "profiles.png").stat().st_size > 0 and (o / "velocity_field.png").stat().st_size > 0
    assert capsys.readouterr().err == ""  # --quiet
    # a built-in case by name
    assert main(["run", "couette", "--out", str(tmp_path / "c"), "--end-time", "0.02", "--quiet",
                 "--usda", "--threads", "1"]) == 0
    assert json.loads((tmp_path / "c" / "summary.json").read_text())["case"] == "couette"
    assert (tmp_path / "c" / "particles.usda").exists()
    # errors: exit code 2 and a message naming what is wrong
    bad = tmp_path / "bad.toml"
    bad.write_text('[case]\nbuilder = "poiseuille"\n[fluid]\nviscosity = -1\n[run]\nend_time = 1\n')
    for argv, message in [
        ([str(bad), "--out", str(tmp_path / "b")], "bad.toml: [fluid] viscosity must be positive, got -1"),
        (["nope", "--out", str(tmp_path / "b")], "'nope' is neither a case file nor a built-in case"),
        ([str(case), "--out", str(tmp_path / "b"), "--format", "usd,vtk"], "--format must list usd and/or vtu"),
        ([str(case), "--out", str(tmp_path / "b"), "--end-time", "-1"], "--end-time must be positive"),
        ([str(case)], "--out DIR is required"),
        (["--resume", str(tmp_path / "nothing")], "nothing: no such folder"),
        (["--resume", str(tmp_path)], "no checkpoint.npz there"),
        (["--resume", str(o), "--output-interval", "0.05"], "--output-interval cannot change on --resume"),
        (["--resume", str(o), "--usda"], "--usda cannot change on --resume"),
        ([str(case), "--resume", str(o)], "--resume DIR takes the case from DIR's checkpoint"),
    ]:
        assert main(["run", *argv]) == 2
        assert message in capsys.readouterr().err


def test_run_rejects_bad_settings(tmp_path):
    cfg = config.loads_case(case_text(0.1), "t.toml")
    with pytest.raises(ParameterError, match="end time must be positive"):
        runner.Run.from_config(cfg, tmp_path, end_time=-1.0)
    with pytest.raises(ParameterError, match="output.format must be one of usd, vtu; got 'vtk'"):
        runner.Run.from_config(cfg, tmp_path, output=config.OutputSettings(format=("vtk",)))


def test_resume_with_open_boundaries_is_bit_for_bit(tmp_path):
    """The open-boundary runtime (free-slot stack, counters, history) is checkpointed too."""
    open_channel = pytest.importorskip("warpsph.cases.open_channel")
    config.register_case("test_poiseuille_open", open_channel.poiseuille_open)  # as a case file names it
    try:
        def text(end, every):
            return (f'[case]\nbuilder = "test_poiseuille_open"\nn_across = 8\nbody_force = 2e-2\n'
                    f'[run]\nend_time = {end}\nthreads = 1\n[output]\ninterval = 0.01\ncheckpoint_every = {every}\n')

        ref = runner.Run.from_config(config.loads_case(text(0.2, 0), "o.toml"), tmp_path / "a", progress="none")
        ref.run()
        half = runner.Run.from_config(config.loads_case(text(0.1, 33), "o.toml"), tmp_path / "b", progress="none")
        half.run()
        assert half.sim.boundaries.created > 0  # particles entered before the checkpoint
        resumed = runner.Run.resume(tmp_path / "b", end_time=0.2, progress="none")
        assert resumed.sim.boundaries.created == half.sim.boundaries.created
        resumed.run()
        assert_same_state(ref, resumed)
        assert resumed.sim.boundaries.created == ref.sim.boundaries.created > half.sim.boundaries.created
        assert np.array_equal(resumed.sim.boundaries.free_list.numpy(), ref.sim.boundaries.free_list.numpy())
    finally:
        CASES.pop("test_poiseuille_open", None)
