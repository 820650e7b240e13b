"""warpsph.config: TOML case files -> parameters and a case; every error names file and key."""

from pathlib import Path

import pytest

from warpsph import config
from warpsph.cases import CASES
from warpsph.errors import ParameterError

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

GOOD = """
[case]
builder = "poiseuille"
n_across = 8
gap = 2.0e-3
body_force = 1.0e-4

[fluid]
density = 1200.0
viscosity = 2.4e-3

[numerics]
scheme = "paper"
kernel = "wendland_c2"
precision = "fp64"

[run]
end_time = 0.2
threads = 1

[output]
interval = 0.05
format = ["usd", "vtu"]
usda = true
checkpoint_every = 10

[guard]
density_tolerance = 0.02
"""


def write(tmp_path, text, name="case.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_good_file_maps_onto_the_dataclasses(tmp_path):
    cfg = config.load_case_file(write(tmp_path, GOOD))
    assert cfg.builder == "poiseuille" and cfg.case_kwargs == {"n_across": 8, "gap": 2.0e-3, "body_force": 1.0e-4}
    assert cfg.run == config.RunSettings(end_time=0.2, device="cpu", threads=1)
    assert cfg.output == config.OutputSettings(interval=0.05, format=("usd", "vtu"), usda=True, plot=False,
                                               checkpoint_every=10)
    assert cfg.guard.density_tolerance == 0.02 and cfg.guard.check_every == 50
    case = cfg.build()
    p = case.params
    assert p.fluid.density == 1200.0 and p.fluid.viscosity == pytest.approx(2.4e-3)
    assert p.numerics.dx == pytest.approx(2.0e-3 / 8)
    assert p.numerics.scheme == "paper" and p.numerics.kernel == "wendland_c2" and p.numerics.precision == "fp64"
    assert p.body_force[0] == 1.0e-4
    assert case.info["kinematic_viscosity"] == pytest.approx(2.0e-6)
    assert cfg.raw["doc"]["case"]["builder"] == "poiseuille"  # kept for checkpoints


def test_sound_speed_and_viscous_model_applied_after_the_build():
    cfg = config.loads_case('[case]\nbuilder = "couette"\nn_across = 6\n[fluid]\nsound_speed = 0.02\n'
                            '[numerics]\nviscosity_model = "strain"\n[run]\nend_time = 1\n', "c.toml")
    p = cfg.build().params
    assert p.sound_speed == 0.02 and p.bulk_modulus == pytest.approx(1000.0 * 0.02**2)
    assert p.numerics.viscosity_model == "strain" and p.numerics.wall_velocity == "extrapolated"


@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.stem)
def test_examples_load_and_build(path):
    cfg = config.load_case_file(path)
    case = cfg.build()
    assert cfg.builder == path.stem and cfg.run.end_time > 0 and "usd" in cfg.output.format
    assert case.name.replace("-", "_").startswith(path.stem.split("_")[0])


def test_every_paper_case_has_an_example():
    have = {p.stem for p in EXAMPLES.glob("*.toml")}
    assert {"couette", "poiseuille"} <= have
    # every registered case has one (polyline_fracture's with its wall files in examples/walls/)
    assert set(CASES) <= have


def test_builtin_config_and_overrides():
    cfg = config.builtin_config("poiseuille", overrides={"run": {"end_time": 0.1, "threads": None},
                                                         "output": {"format": ["vtu"], "usda": None}})
    assert cfg.run.end_time == 0.1 and cfg.output.format == ("vtu",) and cfg.output.usda is False
    assert config.builtin_config("couette").run.end_time == CASES["couette"].default_end_time == 0.5
    with pytest.raises(ParameterError, match=r"'nope' is neither a case file nor a built-in case \(built-in: .*couette, .*poiseuille"):
        config.builtin_config("nope")


def test_register_case_adds_a_builder():
    from warpsph.cases import channel

    def wide(n_across: int = 6, gap: float = 1e-3, **numerics):
        """A test builder."""
        return channel.poiseuille(n_across=n_across, gap=gap, **numerics)

    config.register_case("test_wide", wide)
    try:
        cfg = config.loads_case('[case]\nbuilder = "test_wide"\ngap = 3e-3\n[numerics]\nkernel = "cubic_spline"\n'
                                '[run]\nend_time = 1\n', "w.toml")
        case = cfg.build()
        assert case.params.numerics.dx == pytest.approx(5e-4) and case.params.numerics.kernel == "cubic_spline"
        assert CASES["test_wide"].summary == "A test builder."
    finally:
        CASES.pop("test_wide")


RUN = "[run]\nend_time = 1\n"
CASE = '[case]\nbuilder = "poiseuille"\n'


@pytest.mark.parametrize(
    "text, message",
    [
        # unknown keys / sections
        (CASE + "[fluid]\nviscosty = 1e-3\n" + RUN, r"case\.toml: \[fluid\] unknown key 'viscosty' \(known: density, viscosity"),
        (CASE + "n_acros = 8\n" + RUN, r"case\.toml: \[case\] unknown key 'n_acros' for builder 'poiseuille' \(known: builder, n_across"),
        (CASE + RUN + "[outputs]\ninterval = 1\n", r"case\.toml: unknown section \[outputs\] \(known: case, fluid"),
        (CASE + RUN + "[output]\nfromat = 'usd'\n", r"case\.toml: \[output\] unknown key 'fromat'"),
        (CASE + RUN + "[guard]\ntolerance = 1\n", r"case\.toml: \[guard\] unknown key 'tolerance'"),
        # wrong types
        (CASE + "[fluid]\ndensity = 'water'\n" + RUN, r"case\.toml: \[fluid\] density must be a number, got 'water' \(str\)"),
        (CASE + "n_across = 8.5\n" + RUN, r"case\.toml: \[case\] n_across must be an integer, got 8\.5 \(float\)"),
        (CASE + "gap = '1mm'\n" + RUN, r"case\.toml: \[case\] gap must be a number, got '1mm'"),
        (CASE + "[run]\nend_time = '1'\n", r"case\.toml: \[run\] end_time must be a number, got '1' \(str\)"),
        (CASE + RUN + "threads = 1.5\n", r"case\.toml: \[run\] threads must be an integer, got 1\.5"),
        (CASE + RUN + "[output]\nusda = 1\n", r"case\.toml: \[output\] usda must be true or false, got 1 \(int\)"),
        (CASE + RUN + "[output]\ncheckpoint_every = true\n", r"case\.toml: \[output\] checkpoint_every must be an integer, got True"),
        ('[case]\nbuilder = 3\n' + RUN, r"case\.toml: \[case\] builder must be a string, got 3"),
        ("case = 3\n" + RUN, r"case\.toml: case must be a table \[case\]"),
        # missing required values
        (RUN, r"case\.toml: \[case\] is required"),
        ("[case]\nn_across = 8\n" + RUN, r"case\.toml: \[case\] builder is required"),
        (CASE, r"case\.toml: \[run\] end_time is required"),
        (CASE + "[run]\ndevice = 'cpu'\n", r"case\.toml: \[run\] end_time is required"),
        # out of range / bad choices
        (CASE + "[fluid]\nviscosity = -1\n" + RUN, r"case\.toml: \[fluid\] viscosity must be positive, got -1"),
        (CASE + "[fluid]\ndensity = 0\n" + RUN, r"case\.toml: \[fluid\] density must be positive, got 0"),
        (CASE + "[fluid]\nsound_speed = 1\nbulk_modulus = 1e3\n" + RUN, r"case\.toml: \[fluid\] give sound_speed or bulk_modulus, not both"),
        (CASE + "[run]\nend_time = -0.5\n", r"case\.toml: \[run\] end_time must be positive, got -0\.5"),
        (CASE + "[run]\nend_time = inf\n", r"case\.toml: \[run\] end_time must be finite"),
        (CASE + RUN + "[output]\ninterval = 0\n", r"case\.toml: \[output\] interval must be positive, got 0"),
        (CASE + RUN + "[output]\ninterval = 2\n", r"case\.toml: \[output\] interval must not exceed \[run\] end_time"),
        (CASE + RUN + "[output]\ncheckpoint_every = -3\n", r"case\.toml: \[output\] checkpoint_every must be >= 0, got -3"),
        (CASE + RUN + "[output]\nformat = ['usd', 'vtk']\n", r"case\.toml: \[output\] format must be one of usd, vtu; got 'vtk'"),
        (CASE + RUN + "[guard]\ndensity_tolerance = -0.1\n", r"case\.toml: \[guard\] density_tolerance must be positive"),
        (CASE + "[numerics]\nkernel = 'quintic'\n" + RUN, r"case\.toml: \[numerics\] kernel must be one of gaussian"),
        (CASE + "[numerics]\nscheme = 'fast'\n" + RUN, r"case\.toml: \[numerics\] scheme must be one of default, paper, delta_plus, delta_plus_tangential, tvf; got 'fast'"),
        (CASE + "[numerics]\nprecision = 'fp16'\n" + RUN, r"case\.toml: \[numerics\] precision must be one of fp32, fp64"),
        (CASE + "[numerics]\nh_factor = -1.1\n" + RUN, r"case\.toml: \[numerics\] h_factor must be positive, got -1\.1"),
        (CASE + "[numerics]\nscheme = 'paper'\nwall_velocity = 'prescribed'\n" + RUN, r"case\.toml: \[numerics\] give scheme or viscosity_model"),
        (CASE + "[numerics]\ndx = 1e-4\n" + RUN, r"case\.toml: \[numerics\] unknown key 'dx'"),
        # misplaced keys and the builder's own checks
        (CASE + "kinematic_viscosity = 1e-6\n" + RUN, r"case\.toml: \[case\] kinematic_viscosity belongs in \[fluid\]"),
        (CASE + "kernel = 'gaussian'\n" + RUN, r"case\.toml: \[case\] kernel belongs in \[numerics\]"),
        (CASE + "scheme = 'paper'\n" + RUN, r"case\.toml: \[case\] scheme belongs in \[numerics\]"),
        (CASE + "dx = 1e-4\n" + RUN, r"case\.toml: \[case\] dx is set by the case builder"),
        ('[case]\nbuilder = "channel"\n' + RUN, r"case\.toml: \[case\] builder 'channel' is not a known case \(known: .*couette, .*poiseuille"),
        (CASE + "n_across = 2\n" + RUN, r"case\.toml: \[case\] n_across must be an integer >= 4"),
        ('[case]\nbuilder = "couette"\nplate_velocity = -1.0\n' + RUN, r"case\.toml: \[case\] plate_velocity must be positive"),
        # syntax
        (CASE + "end_time = = 1\n", r"case\.toml: not valid TOML"),
    ],
)
def test_errors_name_the_file_and_the_key(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(ParameterError, match=message):
        config.load_case_file(path).build()


def test_missing_file():
    with pytest.raises(FileNotFoundError, match="case file .*nowhere.toml does not exist"):
        config.load_case_file("nowhere.toml")


@pytest.mark.parametrize("table", ["fluid", "numerics", "run", "output", "guard"])
def test_the_schema_is_the_dataclass_fields(table):
    """A table's keys are its dataclass's fields (numerics: but dx and dim, plus the scheme
    preset); a key is required exactly where the field has no default."""
    import dataclasses

    from warpsph.config import schema

    cls = schema.TABLES[table]
    fields = {f.name: f for f in dataclasses.fields(cls)}
    expected = set(fields) - {"dx", "dim"} | ({"scheme"} if table == "numerics" else set())
    keys = schema.keys(table)
    assert set(keys) == expected
    for name, key in keys.items():
        if name in fields:
            f = fields[name]
            assert key.required == (f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
    assert [k for k, key in schema.keys("run").items() if key.required] == ["end_time"]


@pytest.mark.parametrize(
    "text, message",
    [
        # bounds from the dataclasses' own checks, re-worded to name the file and the key
        (CASE + RUN + "[guard]\ndt_collapse_fraction = 0\n", r"case\.toml: \[guard\] dt_collapse_fraction must be positive, got 0"),
        (CASE + "[numerics]\ndensity_reinit_every = -1\n" + RUN,
         r"case\.toml: \[numerics\] density_reinit_every must be an integer >= 0 \(steps; 0: never\), got -1"),
        (CASE + "[numerics]\nreorder_every = -2\n" + RUN,
         r"case\.toml: \[numerics\] reorder_every must be an integer >= 0 \(grid builds; 0: never\), got -2"),
        (CASE + "[run]\nend_time = 1\nthreads = 0\n", r"case\.toml: \[run\] threads must be >= 1, got 0"),
        (CASE + "[numerics]\nfixed_dt = nan\n" + RUN, r"case\.toml: \[numerics\] fixed_dt must be finite, got nan"),
    ],
)
def test_bounds_come_from_the_dataclasses(tmp_path, text, message):
    with pytest.raises(ParameterError, match=message):
        config.load_case_file(write(tmp_path, text))


def test_one_name_for_the_viscosity():
    """[fluid] viscosity is the dynamic mu [Pa s] from the file to the builder to FluidParams;
    the exact solution takes nu = mu / rho0. The builders refuse the old kinematic argument."""
    import numpy as np

    import warpsph
    from warpsph import exact

    cfg = config.loads_case(CASE + "n_across = 6\n[fluid]\nviscosity = 2e-3\ndensity = 1000.0\n" + RUN, "v.toml")
    case = cfg.build()
    assert case.params.fluid.viscosity == 2e-3 and case.params.fluid.kinematic_viscosity == pytest.approx(2e-6)
    y = np.linspace(0.0, 1e-3, 9)
    np.testing.assert_array_equal(case.exact(y, 0.05), exact.poiseuille_velocity(y, 0.05, 2e-4, 2e-6, 1e-3))
    with pytest.raises(ParameterError, match=r"poiseuille: no argument 'kinematic_viscosity': give viscosity \(the "
                                             r"dynamic viscosity mu \[Pa s\]"):
        warpsph.poiseuille(n_across=6, kinematic_viscosity=1e-6)
    with pytest.raises(ParameterError, match=r"polyline: unknown argument 'n_acros' \(numerics: "):
        from warpsph.cases import polyline_case

        polyline_case([[0, 0], [1e-3, 0]], [[0, 5e-4], [1e-3, 5e-4]], [], [], n_acros=8)


def test_a_builder_without_fluid_arguments_refuses_fluid_values():
    def dry(n_across: int = 6, **numerics):
        """A builder that sets its own fluid."""
        from warpsph.cases import channel

        return channel.poiseuille(n_across=n_across, **numerics)

    config.register_case("test_dry", dry)
    try:
        with pytest.raises(ParameterError, match=r"d\.toml: \[fluid\] builder 'test_dry' does not take density"):
            config.loads_case('[case]\nbuilder = "test_dry"\n[fluid]\ndensity = 1200.0\n' + RUN, "d.toml")
        assert config.loads_case('[case]\nbuilder = "test_dry"\n[fluid]\nsound_speed = 0.1\n' + RUN,
                                 "d.toml").build().params.sound_speed == 0.1   # applied after the build
    finally:
        CASES.pop("test_dry")


def test_every_registered_case_runs_by_name_with_its_end_time():
    for name, entry in CASES.items():
        if entry.default_end_time is None or name == "polyline_fracture":   # the walls are required
            continue
        cfg = config.builtin_config(name)
        assert cfg.builder == name and cfg.run.end_time == entry.default_end_time and entry.summary.endswith(".")
