"""Every command of the README runs as written, at a tiny size.

The commands are read from the README itself (its ```bash blocks, one command a line, `&&`
joining several), so this test follows the README: each is run from a scratch folder that has
the checkout's examples/ and benchmarks/ (as a fresh clone has), with `warpsph` as
`python -m warpsph` of this checkout, and with the options of TINY appended (a later option
wins in argparse, so they shrink the run and change nothing else). A README command that no
rule of TINY matches fails the test: give it its tiny size here. The install commands are
checked against pyproject (the extras they name exist, meshio is in the default install); the
test command is the one this suite is. The ```python blocks run as they are, the ```toml block
loads, and every option of the ```text synopsis is one the parsers know.
"""

import os
import re
import shlex
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

#: (pattern a command must match, options appended to run it at a tiny size, exit codes it may give)
TINY = [
    (r"^warpsph run (--list|--describe)", "", (0,)),
    (r"^warpsph run --resume runs/p ", "--end-time 0.004", (0,)),
    (r"^warpsph run .*--estimate-only", "--end-time 0.002", (0,)),
    (r"^warpsph run examples/(rough_fracture|fracture_from_maps)", "--end-time 0.0002 --output-interval 0.0001", (0,)),
    (r"^warpsph run ", "--end-time 0.002 --output-interval 0.001", (0,)),
    (r"^warpsph validate parallel-plate ", "--across 8 --end-time 0.002", (0, 1)),
    (r"^warpsph validate ", "--across 8 --end-time 0.0225", (0, 1)),  # 1: the 1 % target at 8 across
    (r"^python examples/fig2_couette_poiseuille.py", "--across 8", (0,)),
    (r"^python examples/fig4_parallel_plate.py", "--across 8 --gradients 0.001", (0,)),
    # the paper's studies are CPU-hours and the cluster recipe needs a cluster: their files and options are
    # checked (the points are listed), not run; tests/test_study.py runs studies on a LocalCluster
    (r"^(WARP_CACHE_PATH=\S+ )?warpsph study ", "--dry-run", (0,)),
    (r"^python benchmarks/ensemble.py", "--end-time 0.002 --re 1 --a 0", (0,)),
    (r"^python examples/fig_rough_fracture.py", "--across 4 --rel-tol 0.2", (0,)),
    (r"^python -m warpsph.analysis.rough_fracture_study", "--quick", (0,)),
    (r"^python benchmarks/validation_3d.py", "--across 8 --duct-across 8 --kernels wendland_c2 --no-record", (0,)),
    (r"^python benchmarks/extruded_eq17.py", "--a 5e-5 --across 6 --rel-tol 0.01 --no-record", (0,)),
    (r"^python benchmarks/core_validation.py", "--cases poiseuille --schemes default --across 8 --end-time 0.0225 "
                                               "--no-record", (0,)),
    (r"^python benchmarks/accuracy.py", "--across 8 --cases poiseuille --schemes default --no-record", (0,)),
    (r"^python benchmarks/open_boundaries.py", "--gradients 0.001 --across 8 --coarse-across 8 --skip-channels "
                                               "--no-record", (0,)),
    (r"^python benchmarks/throughput.py", "--across 8 --precision fp32 --min-steps 3 --min-seconds 0.1 "
                                          "--numpy-max-across 8 --no-record", (0,)),
    (r"^python benchmarks/stability.py", "--quick", (0,)),
    (r"^python benchmarks/memory_order.py", "--across 8 --rounds 1 --seconds 0.05 --no-record", (0,)),
    (r"^python benchmarks/spin_wait.py", "--across 8 --rounds 1 --seconds 0.05 --no-record", (0,)),
]
INSTALL = re.compile(r'^python -m pip install -e "\.(\[(?P<extra>\w+)\])?"$')
TEST_COMMAND = "WARP_CACHE_PATH=.warp_cache python -m pytest"


def blocks(language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", README, flags=re.S)


def commands() -> list[str]:
    """The README's commands in order: each line of a bash block, its comment cut, split at &&."""
    out = []
    for block in blocks("bash"):
        for line in block.replace("\\\n", " ").splitlines():
            line = re.split(r"\s+#", line)[0].strip()
            if line and not line.startswith("#"):
                out += [part.strip() for part in line.split(" && ")]
    return out


def tiny(command: str):
    for pattern, extra, codes in TINY:
        if re.search(pattern, command):
            return extra, codes
    raise AssertionError(f"README command without a tiny size in tests/test_readme.py TINY: {command}")


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    """A scratch folder laid out as a fresh clone for the commands: examples/ and benchmarks/."""
    root = tmp_path_factory.mktemp("clone")
    for name in ("examples", "benchmarks"):
        (root / name).symlink_to(ROOT / name)
    return root


def env():
    return {**os.environ, "PYTHONPATH": str(ROOT), "WARP_CACHE_PATH": os.environ.get(
        "WARP_CACHE_PATH", str(ROOT / ".warp_cache"))}


def test_install_and_test_commands_are_this_checkout():
    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = pyproject["optional-dependencies"]
    installs = [c for c in commands() if c.startswith("python -m pip")]
    assert installs, "the README shows how to install"
    for command in installs:
        m = INSTALL.match(command)
        assert m, command
        assert m.group("extra") is None or m.group("extra") in extras, command
    assert any(dep.startswith("meshio") for dep in pyproject["dependencies"])  # --format vtu works after install
    assert "matplotlib>=3.7" in extras["plot"] and any(d.startswith("hypothesis") for d in extras["test"])
    assert TEST_COMMAND in commands()
    assert ["warpsph = \"warpsph.cli:main\""] == [line.strip() for line in (ROOT / "pyproject.toml").read_text()
                                                  .splitlines() if line.strip().startswith("warpsph =")]


RUNNABLE = [c for c in commands() if not c.startswith("python -m pip") and c != TEST_COMMAND]


def test_every_command_has_a_tiny_size():
    for command in RUNNABLE:
        tiny(command)


@pytest.mark.parametrize("command", RUNNABLE, ids=range(len(RUNNABLE)))
def test_readme_command_runs(command, clone):
    extra, codes = tiny(command)
    argv = shlex.split(command) + shlex.split(extra)
    variables = {}
    while "=" in argv[0]:  # VAR=value before the command
        name, value = argv.pop(0).split("=", 1)
        variables[name] = os.path.expandvars(value)
    if argv[0] == "warpsph":
        argv = [sys.executable, "-m", "warpsph", *argv[1:]]
    elif argv[0] == "python":
        argv = [sys.executable, *argv[1:]]
    proc = subprocess.run(argv, cwd=clone, env={**env(), **variables}, capture_output=True, text=True, timeout=600)
    assert proc.returncode in codes and "Traceback" not in proc.stderr, (
        f"{command} {extra}\nexit {proc.returncode}\n{proc.stdout[-2000:]}\n{proc.stderr[-3000:]}")


#: a ```python block whose first line names a file (``# slurm_cluster.py``) is a script for the
#: user's own machine (a cluster): it is compiled, not run
SCRIPT = re.compile(r"^# [\w-]+\.py\n")


@pytest.mark.parametrize("index", range(len(blocks("python"))))
def test_readme_python_runs(index, clone):
    code = blocks("python")[index]
    if SCRIPT.match(code):
        compile(code, SCRIPT.match(code).group(0)[2:].strip(), "exec")
        return
    proc = subprocess.run([sys.executable, "-c", code], cwd=clone, env=env(),
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]


def test_readme_case_file_loads():
    from warpsph import config

    (text,) = [b for b in blocks("toml") if b.startswith("[case]")]
    cfg = config.loads_case(text, "README.md")
    assert cfg.builder == "poiseuille" and cfg.run.end_time == 0.5 and cfg.output.interval == 0.025


def test_readme_study_file_loads(tmp_path):
    from warpsph.study import expand, load_study

    (text,) = [b for b in blocks("toml") if b.startswith("[study]")]
    (tmp_path / "studies").mkdir()
    (tmp_path / "varying_aperture.toml").write_text((ROOT / "examples" / "varying_aperture.toml").read_text())
    (tmp_path / "studies" / "readme.toml").write_text(text)
    study = load_study(tmp_path / "studies" / "readme.toml")
    assert len(expand(study)) == 4 * 5


def test_synopsis_options_exist():
    from warpsph import cli

    parser = cli.build_parser()
    known = set()

    def collect(p):
        for action in p._actions:
            known.update(action.option_strings)
            for sub in (action.choices or {}).values() if isinstance(action.choices, dict) else ():
                collect(sub)

    collect(parser)
    synopsis = "".join(b for b in blocks("text") if b.startswith("warpsph "))
    options = set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", synopsis))
    assert options and options <= known, sorted(options - known)


def test_the_paper_is_cited():
    """Defect 10: the venue as far as the copy lets us tell, no invented title or authors."""
    for text in (README, (ROOT / "docs" / "paper_readings.md").read_text()):
        assert "ISRM International Symposium SinoRock 2013" in text and "ISRM-SINOROCK-2013-074" in text
        assert "onepetro.org/ISRMSINOROCK/proceedings/SINOROCK13/All-SINOROCK13/ISRM-SINOROCK-2013-074" in text
        assert "no title and no author lines" in text
