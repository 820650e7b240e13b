"""Property-based tests of the case-file loader (hypothesis): random TOML documents built from
the schema's keys (warpsph.config.schema, derived from the dataclasses) and the builders'
arguments, each with at least one defect (a wrong type, an out-of-range value, an unknown key
or section), give a ParameterError naming the file and never another exception; at the command
line that is exit 2 with one line."""

import contextlib
import datetime
import inspect
import io
import json
import math
import operator
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from warpsph import cli, config
from warpsph.cases import CASES
from warpsph.config.schema import TABLES, keys
from warpsph.errors import ParameterError

SOURCE = "random.toml"
NAMES = st.text(string.ascii_lowercase + "_", min_size=1, max_size=12)
TEXT = st.text(string.ascii_letters + string.digits + " -_.", max_size=12)


def toml_value(v) -> str:
    """A TOML literal (the test's own writer: tomllib only reads)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (datetime.date, datetime.datetime)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_text(doc: dict) -> str:
    lines = []
    for table, values in doc.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {toml_value(v)}" for k, v in values.items()]
    return "\n".join(lines) + "\n"


ANY = st.one_of(
    st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True), TEXT,
    st.dates(), st.lists(st.integers(-5, 5), max_size=3), st.dictionaries(NAMES, st.integers(0, 3), max_size=2))

#: a value of the right type and in range, per schema type (where the key has choices, the
#: first choice; the loader takes any of these)
GOOD = {float: st.floats(1e-3, 1e-2), int: st.integers(1, 5), bool: st.booleans(), str: None, tuple: None}
#: a value of the wrong type for each schema type
WRONG = {
    float: st.one_of(TEXT, st.booleans(), st.lists(st.floats(0, 1), max_size=2), st.dates()),
    int: st.one_of(TEXT, st.booleans(), st.floats(0.5, 9.5).filter(lambda f: not f.is_integer()), st.dates()),
    bool: st.one_of(st.integers(0, 1), TEXT, st.floats(0, 1)),
    str: st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(), st.lists(TEXT, max_size=2)),
    tuple: st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(), st.lists(st.integers(), min_size=1)),
}
#: out of range for every numeric key of the schema (each is positive or >= 0, an integer >= 0
#: or 1), and non-finite floats
OUT_OF_RANGE = {
    float: st.one_of(st.floats(-1e6, -1e-9), st.just(math.nan), st.just(math.inf), st.just(-math.inf)),
    int: st.integers(-10**6, -1),
}
#: values a [numerics] or [output] string key can take
CHOICES = {("numerics", "scheme"): "default", ("numerics", "kernel"): "gaussian",
           ("numerics", "viscosity_model"): "morris", ("numerics", "wall_velocity"): "extrapolated",
           ("numerics", "precision"): "fp32", ("run", "device"): "cpu", ("output", "format"): ["usd"]}


def good_value(table, key):
    k = keys(table)[key]
    if (table, key) in CHOICES:
        return st.just(CHOICES[(table, key)])
    return GOOD[k.kind]


def good_tables():
    """Valid values for a random subset of each table's keys ([numerics] and [fluid] keys that
    change what is built are left out: the documents stay cheap to build)."""
    safe = {"fluid": [], "numerics": ["precision"], "run": ["device"],
            "output": ["format", "usda", "plot", "checkpoint_every"], "guard": list(keys("guard"))}
    return st.fixed_dictionaries({
        t: st.just({}) if not safe[t] else
        st.lists(st.sampled_from(safe[t]), unique=True, max_size=len(safe[t])).flatmap(
            lambda names, t=t: st.fixed_dictionaries({n: good_value(t, n) for n in names}))
        for t in TABLES})


@st.composite
def defect(draw):
    """(table, key, value): one thing the loader must refuse."""
    kind = draw(st.sampled_from(["wrong type", "out of range", "unknown key", "unknown table"]))
    if kind == "unknown table":
        name = draw(NAMES.filter(lambda n: n not in ("case", *TABLES)))
        return name, draw(NAMES), draw(ANY)
    table = draw(st.sampled_from(list(TABLES)))
    schema = keys(table)
    if kind == "unknown key":
        return table, draw(NAMES.filter(lambda n: n not in schema)), draw(ANY)
    if kind == "wrong type":
        key = draw(st.sampled_from(list(schema)))
        return table, key, draw(WRONG[schema[key].kind])
    numeric = [k for k, v in schema.items() if v.kind in OUT_OF_RANGE]
    key = draw(st.sampled_from(numeric))
    return table, key, draw(OUT_OF_RANGE[schema[key].kind])


@st.composite
def bad_documents(draw):
    builder = draw(st.sampled_from(sorted(CASES)))
    doc = {"case": {"builder": builder}, **{t: v for t, v in draw(good_tables()).items() if v}}
    doc.setdefault("run", {})["end_time"] = 0.01
    doc.get("output", {}).pop("interval", None)
    for table, key, value in draw(st.lists(defect(), min_size=1, max_size=3)):
        doc.setdefault(table, {})[key] = value
    return doc


@settings(max_examples=300, deadline=None)
@given(bad_documents())
def test_a_defective_document_is_a_parameter_error(doc):
    text = toml_text(doc)
    with pytest.raises(ParameterError) as info:
        config.loads_case(text, SOURCE).build()
    assert str(info.value).startswith(f"{SOURCE}: ") and "\n" not in str(info.value)


# -- the builders' own arguments ----------------------------------------------------------------
LOWER = [[0.0, 0.0], [1e-3, 4e-5], [2e-3, 0.0]]
UPPER = [[0.0, 5e-4], [1e-3, 5.6e-4], [2e-3, 5e-4]]
POLYLINE = {"lower": LOWER, "upper": UPPER, "inlets": [[[0.0, 0.0], [0.0, 5e-4]]],
            "outlets": [[[2e-3, 0.0], [2e-3, 5e-4]]], "dx": 6.25e-5, "inlet_velocity": 1e-3}


def coarse(builder: str) -> dict:
    """A valid, cheap [case] table for the builder."""
    if builder == "polyline_fracture":
        return dict(POLYLINE)
    return {"n_across": 8} if "n_across" in inspect.signature(CASES[builder].builder).parameters else {}


@st.composite
def bad_case_tables(draw):
    """A coarse valid [case] with one argument broken: of another type, negative, zero or not
    finite, or an argument the builder does not have."""
    builder = draw(st.sampled_from(sorted(CASES)))
    case = {"builder": builder, **coarse(builder)}
    params = [n for n, p in inspect.signature(CASES[builder].builder).parameters.items()
              if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and n not in ("density", "viscosity")]
    if draw(st.booleans()):
        case[draw(NAMES.filter(lambda n: n not in params and n != "builder"))] = draw(ANY)
    else:
        key = draw(st.sampled_from(params))
        default = inspect.signature(CASES[builder].builder).parameters[key].default
        numeric = default is None or (isinstance(default, (int, float)) and not isinstance(default, bool))
        bad = st.one_of(st.just(-1), st.just(0), st.just(-1.5), st.just(math.nan), st.just(math.inf),
                        st.just("x"), st.just(True), st.dates(), st.just({"q": 1}))
        if not numeric:
            bad = st.one_of(st.just(3), st.just(-2.5), st.just(True), st.dates(), st.just("no-such"),
                            st.just({"q": 1}), st.just([]))
        value = draw(bad)
        if key in ("lower", "upper") and value == "no-such":
            value = "no-such-wall-file.csv"
        case[key] = value
    return case


def documented_as_taking_zero(builder: str, key: str) -> bool:
    """Whether the builder's docstring gives the argument's range as ">= 0"."""
    doc = inspect.getdoc(CASES[builder].builder) or ""
    return any(line.strip().startswith(f"{key}:") and ">= 0" in line for line in doc.splitlines())


def accepted(case: dict) -> bool:
    """Values a builder rightly takes although the strategy drew them as 'bad': zero where the
    builder documents the argument as >= 0 (an amplitude a = 0 is the parallel plates, alpha_deg
    = 0 the orthogonal intersection, seed 0 a seed), and a zero gradient for the
    velocity-driven polyline case (its default)."""
    def is_zero(key):
        return case.get(key) == 0 and not isinstance(case.get(key), bool)

    if case["builder"] == "polyline_fracture" and is_zero("gradient"):
        return True
    return any(is_zero(key) and documented_as_taking_zero(case["builder"], key) for key in case if key != "builder")


@settings(max_examples=150, deadline=None)
@given(bad_case_tables())
def test_a_broken_builder_argument_is_a_parameter_error(case):
    text = toml_text({"case": case, "run": {"end_time": 0.01}})
    try:
        config.loads_case(text, SOURCE).build()
    except ParameterError as exc:
        assert str(exc).startswith(f"{SOURCE}: ") and "\n" not in str(exc)
        return
    assert accepted(case), f"accepted: {case}"


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.one_of(bad_documents(), bad_case_tables().map(lambda c: {"case": c, "run": {"end_time": 0.01}})))
def test_the_command_line_answers_with_exit_2(tmp_path_factory, doc):
    if "builder" in doc.get("case", {}) and accepted(doc["case"]):
        return
    path = tmp_path_factory.mktemp("docs") / "random.toml"
    path.write_text(toml_text(doc))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = cli.main(["run", str(path), "--estimate-only", "--quiet"])
    lines = err.getvalue().strip().splitlines()
    assert rc == 2 and len(lines) == 1 and lines[0].startswith("warpsph: error: random.toml: "), err.getvalue()


BAD_VALUES = [-1, 0, -1.5, math.nan, math.inf, "x", True, datetime.date(2020, 1, 2), {"q": 1}, [], [3]]


def within_bound(builder, key, value) -> bool:
    """A number the argument's documented bound allows (e.g. 0 for ">= 0")."""
    from warpsph.cases.describe import arguments

    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return False
    arg = next(a for a in arguments(CASES[builder].builder) if a.name == key)
    checks = [(op, v) for op, v in arg.checks() if op in (">", ">=", "<", "<=")]
    ops = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}
    return bool(checks) and all(ops[op](value, v) for op, v in checks)


def test_every_builder_argument_refuses_every_bad_value():
    """The sweep behind the random one: each argument of each builder, each bad value."""
    missed = []
    for builder in sorted(CASES):
        params = [n for n, p in inspect.signature(CASES[builder].builder).parameters.items()
                  if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
        for key in params:
            for value in BAD_VALUES:
                case = {"builder": builder, **coarse(builder), key: value}
                if accepted(case) or within_bound(builder, key, value):
                    continue
                text = toml_text({"case": case, "run": {"end_time": 0.01}})
                try:
                    config.loads_case(text, SOURCE).build()
                except ParameterError as exc:
                    assert str(exc).startswith(f"{SOURCE}: ") and "\n" not in str(exc)
                    continue
                except Exception as exc:  # noqa: BLE001 - the point: nothing but a ParameterError
                    missed.append((builder, key, value, f"{type(exc).__name__}: {exc}"))
                    continue
                missed.append((builder, key, value, "accepted"))
    assert missed == [], "\n".join(map(str, missed))
