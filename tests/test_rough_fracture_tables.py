"""The rough-fracture study's committed tables: they render as Markdown, and the rows say what
docs/rough_fractures.md reads from them (the SPH aperture below the Reynolds equation's)."""

import json

import numpy as np

import pytest
from pathlib import Path

from warpsph.analysis.rough_fracture_fits import convergence, forchheimer, measured_onset
from warpsph.analysis.rough_fracture_study import markdown_tables

TABLES = Path(__file__).resolve().parents[1] / "benchmarks" / "studies" / "rough_fracture" / "rough_fracture.json"


def test_the_committed_study_renders():
    result = json.loads(TABLES.read_text())
    text = markdown_tables(result)
    rows = [r for r in result["rows"] if not r.get("error")]
    assert len(rows) >= 6
    assert text.count("\n| 0.") >= len(rows)  # one Markdown row per study row (and per fit / pair)
    for r in rows:
        assert 0 < r["e_h_sph_over_mean"] < r["e_h_reynolds_over_mean"]


def test_fits_and_pairs_from_rows():
    base = {"seed": 1, "relative_std": 0.1, "mean_aperture": 2e-4, "body_force": 1.0, "error": None, "particles": 100}
    rows = [dict(base, n_across=10, reynolds_target=re, q_sph=q, re_sph=q / 1e-6, minus_grad_p=1e9 * q + 1e12 * q * q,
                 e_h_sph=1.9e-4) for re, q in ((0.1, 1e-7), (1.0, 1e-6))]
    fit, = forchheimer(rows)
    assert abs(fit["A"] / 1e9 - 1) < 1e-9 and abs(fit["B"] / 1e12 - 1) < 1e-9
    rows.append(dict(rows[0], n_across=15, e_h_sph=1.881e-4))
    pair, = convergence(rows)
    assert (pair["coarse"], pair["fine"]) == (10, 15) and abs(pair["e_h_change"] + 0.01) < 1e-12


def test_the_measured_onset_interpolates_the_points_without_a_law():
    """On an exact Forchheimer law R = A + B q the share 1 - R_0 / R crosses 0.1 near A / (9 B)
    (R_0 at Re 0.01, so the share there is ~1e-4 short of 0); between two points the answer is the
    straight line through their shares; a law whose share stays below 0.1 has no onset."""
    A, B, nu = 1.0, 0.01, 1.0          # onset of the law: q* = A / (9 B) = 11.1
    re = np.array([0.01, 1.0, 5.0, 10.0, 11.0, 11.2, 20.0])
    onset = measured_onset(re, A + B * re * nu)
    assert onset == pytest.approx(A / (9 * B), rel=2e-3)
    shares = 1 - (A + B * 0.01) / (A + B * np.array([11.0, 11.2]))
    assert onset == pytest.approx(11.0 + 0.2 * (0.1 - shares[0]) / (shares[1] - shares[0]), rel=1e-12)
    assert measured_onset(re[::-1], (A + B * re * nu)[::-1]) == onset  # the order of the rows does not matter
    assert measured_onset(re[:4], A + B * re[:4] * nu) is None


def test_the_fit_rows_carry_the_measured_onset():
    base = {"seed": 1, "relative_std": 0.3, "mean_aperture": 2e-4, "body_force": 1.0, "error": None, "particles": 1}
    rows = [dict(base, n_across=10, reynolds_target=re, q_sph=re * 1e-6, re_sph=re,
                 minus_grad_p=1e9 * re * 1e-6 * (1 + re / 9.0)) for re in (0.1, 0.5, 2.0)]
    fit, = forchheimer(rows)
    assert fit["re_range"][0] == pytest.approx(0.1)  # the measured onset's reference point
    assert 0.5 < fit["re_nonlinear_10pct_measured"] < 2.0
    line, = [x for x in markdown_tables({"rows": [], "forchheimer": [fit], "convergence": []}).splitlines()
             if x.startswith("| 0.3 | 1 | 10 | default | 3 |")]
    assert line.endswith(f"| {fit['re_nonlinear_10pct_measured']:.3g} |")


def test_the_plan_has_the_large_run_at_the_committed_point():
    """The >= 200k-particle point the committed table holds (sigma 0.2, seed 1, 21 across, Re 1)
    is one the study's own plan runs, so --resume reproduces it rather than another."""
    from warpsph.analysis.rough_fracture_study import fracture_key, plan

    rows = json.loads(TABLES.read_text())["rows"]
    large = [r for r in rows if r.get("particles", 0) >= 200_000]
    assert large
    planned = {(fracture_key(p), p["reynolds"]) for p in plan()}
    for r in large:
        assert (fracture_key(r), r["reynolds_target"]) in planned


def test_resume_continues_each_fracture_from_its_saved_state(tmp_path, monkeypatch):
    """Each fracture's last steady state is kept under OUT/states/, so that a resumed study
    continues its next point from it, as the uninterrupted run would; a point that fails
    drops it, so that the next one starts afresh, as it would have."""
    import numpy as np

    from warpsph.analysis import rough_fracture_study as study
    from warpsph.errors import InstabilityError

    calls = []

    def fake_point(point, start=None, threads=None, log=None, earlier=None):
        calls.append((point["relative_std"], point["reynolds"], None if start is None else start["re_sph"]))
        if point["reynolds"] == 20.0:
            raise InstabilityError("unstable")
        n = 4
        row = {"relative_std": point["relative_std"], "seed": point["seed"], "reynolds_target": point["reynolds"],
               "n_across": point["n_across"], "steady": True, "error": ""}
        state = {"x": np.full((n, 3), point["reynolds"]), "v": np.zeros((n, 3)), "drho": np.zeros(n),
                 "point": dict(point), "body_force": 1.0, "bulk_modulus": 1.0, "re_sph": point["reynolds"],
                 "speed_max": 0.1}
        return row, state

    monkeypatch.setattr(study, "study_point", fake_point)
    monkeypatch.setattr(study, "write_tables", lambda rows, out_dir, stem="rough_fracture": {"rows": rows})
    points = study.plan((0.1, 0.2), (1,), (1.0, 10.0, 20.0), 10, 0)
    first = [p for p in points if p["reynolds"] == 1.0]
    rows = study.run_study(first, tmp_path, log=None)["rows"]
    assert calls == [(0.1, 1.0, None), (0.2, 1.0, None)]
    saved = study.load_state(tmp_path, (0.1, 1, 10, "default"))
    assert saved["re_sph"] == 1.0 and np.array_equal(saved["x"], np.full((4, 3), 1.0))
    calls.clear()
    study.run_study(points, tmp_path, log=None, rows=rows)
    # the Re 1 rows are kept; Re 10 continues from the saved Re 1 states, Re 20 from Re 10's
    assert calls == [(0.1, 10.0, 1.0), (0.2, 10.0, 1.0), (0.1, 20.0, 10.0), (0.2, 20.0, 10.0)]
    assert not study.state_path(tmp_path, (0.1, 1, 10, "default")).exists()  # the failed Re 20 point dropped it


def _forchheimer_rows(A=2e9, B=3e14, nu=1e-6, rho=1e3, ratio=0.8):
    """Rows of one fracture on -grad p = A q + B q^2 exactly, with q_Reynolds = q / ratio at Re 1."""
    rows = []
    for re in (0.1, 1.0, 10.0):
        q = re * nu
        g = A * q + B * q * q
        q_reynolds = (nu / ratio) * (g / (A * nu + B * nu * nu))      # linear in the force
        rows.append({"relative_std": 0.1, "seed": 1, "n_across": 10, "reynolds_target": re, "steady": True,
                     "error": "", "q_sph": q, "re_sph": re, "minus_grad_p": g, "body_force": g / rho,
                     "q_over_q_reynolds": q / q_reynolds, "mean_aperture": 2e-4})
    return rows


def test_the_driving_of_a_point_without_a_state_comes_from_its_fractures_fit():
    """A fracture's measured rows give the body force of a new Re by their Forchheimer fit, and
    the flow expected as a fraction of the Reynolds equation's at that force."""
    from warpsph.analysis.rough_fracture_study import driving_from_rows

    A, B, nu, rho = 2e9, 3e14, 1e-6, 1e3
    rows = _forchheimer_rows(A, B, nu, rho)
    force, ratio = driving_from_rows(rows, 20.0)
    q = 20.0 * nu
    assert force == pytest.approx((A * q + B * q * q) / rho, rel=1e-9)
    q_reynolds_at_force = (nu / 0.8) * (force * rho / (A * nu + B * nu * nu))
    assert ratio == pytest.approx(q / q_reynolds_at_force, rel=1e-9)
    one, = [r for r in rows if r["reynolds_target"] == 10.0]
    force1, _ = driving_from_rows([one], 20.0)              # one row: its permeability
    assert force1 == pytest.approx(one["body_force"] * 2.0)
    unsteady = [dict(r, steady=False) for r in rows]
    assert driving_from_rows(unsteady, 20.0) is None        # only steady rows count


def test_a_resumed_study_keeps_the_rows_it_does_not_rerun(tmp_path, monkeypatch):
    """Resuming keeps every earlier row; a point that runs again (its row not steady) replaces
    its row, and one outside the plan stays as it was, steady or not."""
    import numpy as np

    from warpsph.analysis import rough_fracture_study as study

    seen = []

    def fake_point(point, start=None, threads=None, log=None, earlier=None):
        seen.append((point["reynolds"], len(earlier or [])))
        row = {"relative_std": point["relative_std"], "seed": point["seed"], "reynolds_target": point["reynolds"],
               "n_across": point["n_across"], "steady": True, "error": "", "new": True}
        state = {"x": np.zeros((1, 3)), "v": np.zeros((1, 3)), "drho": np.zeros(1), "point": dict(point),
                 "body_force": 1.0, "bulk_modulus": 1.0, "re_sph": point["reynolds"], "speed_max": 0.1}
        return row, state

    monkeypatch.setattr(study, "study_point", fake_point)
    monkeypatch.setattr(study, "write_tables", lambda rows, out_dir, stem="rough_fracture": {"rows": rows})
    old = _forchheimer_rows()
    old[0]["steady"] = False                                 # Re 0.1: not steady, not in the plan
    old[1]["steady"] = False                                 # Re 1: not steady, in the plan
    points = study.plan((0.1,), (1,), (1.0, 20.0), 10, 0)
    rows = study.run_study(points, tmp_path, log=None, rows=old)["rows"]
    assert [r for r in seen] == [(1.0, 3), (20.0, 3)]
    by_re = {r["reynolds_target"]: r for r in rows}
    assert set(by_re) == {0.1, 1.0, 10.0, 20.0} and len(rows) == 4
    assert by_re[0.1] is old[0] and by_re[10.0] is old[2] and by_re[1.0].get("new") and by_re[20.0].get("new")


def test_a_point_started_from_the_fit_sizes_its_sound_speed_with_a_margin():
    """The fit's start: the local cubic law's field times the expected ratio, and the sound
    speed's velocity START_SPEED_FACTOR times that field's scaled peak."""
    from warpsph.analysis import rough_fracture_study as study
    from warpsph.cases import rough_fracture

    small = dict(relative_std=0.1, seed=1, n_across=6, length=4e-4, mean_aperture=1e-4, surface_cells=32)
    rows = _forchheimer_rows()
    for r in rows:
        r["n_across"] = 6
    force, ratio = study.driving_from_rows(rows, 20.0)
    case, _ = study._case(dict(small, reynolds=20.0), None, rows)
    plain = rough_fracture(body_force=force, initial_flow="reynolds", expected_flow_ratio=ratio,
                           **{k: small[k] for k in small if k != "n_across"}, n_across=6)
    assert case.info["body_force"] == pytest.approx(force)
    assert case.params.scales.velocity == pytest.approx(study.START_SPEED_FACTOR * plain.params.scales.velocity)
    assert case.info["expected_flow_ratio"] == pytest.approx(ratio)


def test_each_scheme_keeps_its_own_states_fits_and_pairs(tmp_path, monkeypatch):
    """The study's scheme is part of a fracture's identity: a delta_plus point neither continues
    from the default's state nor joins its fit, and two resolutions pair only within a scheme.
    Rows written before the study took a scheme are the default's."""
    from warpsph.analysis import rough_fracture_study as study

    starts = []

    def fake_point(point, start=None, threads=None, log=None, earlier=None):
        starts.append((point.get("scheme"), point["reynolds"], None if start is None else start["point"]["scheme"]))
        row = {"relative_std": 0.1, "seed": 1, "reynolds_target": point["reynolds"], "n_across": point["n_across"],
               "scheme": point["scheme"], "steady": True, "error": ""}
        state = {"x": np.zeros((1, 3)), "v": np.zeros((1, 3)), "drho": np.zeros(1), "point": dict(point),
                 "body_force": 1.0, "bulk_modulus": 1.0, "re_sph": point["reynolds"], "speed_max": 0.1}
        return row, state

    monkeypatch.setattr(study, "study_point", fake_point)
    monkeypatch.setattr(study, "write_tables", lambda rows, out_dir, stem="rough_fracture": {"rows": rows})
    points = [p for scheme in ("default", "delta_plus") for p in study.plan((0.1,), (1,), (1.0, 10.0), 10, 0,
                                                                            scheme=scheme)]
    study.run_study(points, tmp_path, log=None)
    assert sorted(starts) == [("default", 1.0, None), ("default", 10.0, "default"),
                              ("delta_plus", 1.0, None), ("delta_plus", 10.0, "delta_plus")]
    assert study.state_path(tmp_path, (0.1, 1, 10, "default")).name == "sigma0.1_seed1_across10.npz"
    assert study.load_state(tmp_path, (0.1, 1, 10, "delta_plus"))["point"]["scheme"] == "delta_plus"

    old = _forchheimer_rows()                                       # no "scheme": the default's
    new = [dict(r, scheme="delta_plus", minus_grad_p=2 * r["minus_grad_p"]) for r in old]
    fits = {f["scheme"]: f for f in forchheimer(old + new)}
    assert set(fits) == {"default", "delta_plus"} and fits["delta_plus"]["A"] == pytest.approx(2 * fits["default"]["A"])
    finer = dict(new[0], n_across=15, e_h_sph=1.0, particles=1)
    rows = [dict(r, e_h_sph=1.0, particles=1) for r in old + new] + [finer]
    pair, = convergence(rows)
    assert pair["scheme"] == "delta_plus" and (pair["coarse"], pair["fine"]) == (10, 15)
    text = markdown_tables({"rows": [dict(new[0], error="stopped")], "forchheimer": list(fits.values()),
                            "convergence": [pair]})
    assert "| 0.1 | 1 | 10 | delta_plus | | 0.1 | stopped |" in text
    assert "| 0.1 | 1 | 10 | delta_plus | 3 |" in text and "| 0.1 | 1 | 0.1 | delta_plus | 10 -> 15 |" in text


def test_a_points_scheme_reaches_its_case():
    from warpsph.analysis import rough_fracture_study as study

    small = dict(relative_std=0.1, seed=1, n_across=6, length=4e-4, mean_aperture=1e-4, surface_cells=32)
    case, p = study._case(dict(small, reynolds=1.0, scheme="delta_plus"), None)
    assert case.params.numerics.scheme == "delta_plus" and p["scheme"] == "delta_plus"
    case, p = study._case(dict(small, reynolds=1.0), None)
    assert case.params.numerics.scheme == "default" == p["scheme"]


@pytest.mark.parametrize("option", ["--scheme", "--kernel"])
def test_the_study_command_refuses_an_unknown_scheme_or_kernel_in_one_line(option, capsys, tmp_path):
    from warpsph.analysis import rough_fracture_study as study

    assert study.main([option, "nope", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and option in err and "'nope'" in err
    assert not (tmp_path / "out").exists()


def test_render_shows_the_rows_of_the_sigmas_and_seeds_asked_for(capsys):
    from warpsph.analysis import rough_fracture_study as study

    assert study.main(["--render", str(TABLES), "--sigma", "0.3", "--seeds", "2"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| 0.")]
    assert rows and all(line.startswith("| 0.3 | 2 |") for line in rows)
    assert study.main(["--render", str(TABLES)]) == 0
    everything = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| 0.")]
    assert {line[:10] for line in everything} >= {"| 0.1 | 1 ", "| 0.2 | 2 ", "| 0.3 | 2 "}


def test_a_point_continued_to_a_lower_re_sizes_its_sound_speed_for_the_scaled_pressure():
    """Continued from a state at a higher Re, the velocity of the sound speed is at least
    sqrt(max |p| / rho0) of the state's pressure scaled to the new force, so that the density
    deviates by no more than the design's; going up, the speed's own margin still rules."""
    from warpsph.analysis import rough_fracture_study as study

    small = dict(relative_std=0.1, seed=1, n_across=6, length=4e-4, mean_aperture=1e-4, surface_cells=32)
    rho0, c0 = 1000.0, 0.6
    start = {"body_force": 2.0, "re_sph": 8.0, "speed_max": 0.05, "bulk_modulus": rho0 * c0**2, "density": rho0,
             "drho": np.array([0.5, -30.0, 2.0])}                # |p| up to 10.8 Pa at the start's force
    case, _ = study._case(dict(small, reynolds=2.0), start)
    p_scaled = c0**2 * 30.0 * (2.0 / 8.0)
    assert case.params.scales.velocity == pytest.approx(np.sqrt(p_scaled / rho0))
    assert case.params.scales.velocity > study.SPEED_MARGIN * 0.05 * 2.0 / 8.0
    assert rho0 * p_scaled / case.params.bulk_modulus <= case.params.numerics.density_variation * rho0 * (1 + 1e-9)
    up, _ = study._case(dict(small, reynolds=16.0), dict(start, drho=np.array([0.1])))
    assert up.params.scales.velocity == pytest.approx(study.SPEED_MARGIN * 0.05 * 2.0)
