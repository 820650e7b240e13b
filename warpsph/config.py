"""TOML case files -> the frozen parameter dataclasses and a ready-to-run case.

A case file (Python 3.11 ``tomllib``)::

    [case]                      # required
    builder = "poiseuille"      # required: a name in CASE_BUILDERS
    n_across = 20               # any keyword argument of the builder
    gap = 1.0e-3

    [fluid]                     # optional; defaults: the builder's (water)
    density = 1000.0            # rho0 [kg/m^3]
    viscosity = 1.0e-3          # dynamic viscosity mu [Pa s]
    # sound_speed = 0.5         # c0 [m/s]   (or bulk_modulus [Pa]; not both)

    [numerics]                  # optional; every NumericsParams field but dx and dim
    scheme = "default"          # "default" | "paper" (or viscosity_model + wall_velocity)
    kernel = "gaussian"
    precision = "fp32"

    [run]
    end_time = 0.5              # required [s]
    device = "cpu"
    threads = 2

    [output]
    interval = 0.05             # [s]; default end_time / 50
    format = ["usd"]            # "usd" and/or "xdmf" (the ParaView VTU+PVD series)
    usda = false                # text USD instead of binary
    plot = false                # PNG plots beside the outputs
    checkpoint_every = 0        # steps; 0: no checkpoints

    [guard]                     # the instability guard of warpsph.runner
    check_every = 50            # steps between checks
    density_tolerance = 0.05    # stop once |rho - rho0| > this fraction of rho0
    wall_tolerance = 1.0        # [dx] beyond the initial fluid region ("through a wall")

Every error names the file and the key, e.g. ``case.toml: [fluid] viscosity must be
positive, got -1``. The spacing ``dx`` is the builder's (e.g. gap / n_across).

Cases are looked up by name in :data:`CASE_BUILDERS` (name -> callable returning a
:class:`~warpsph.cases.base.Case`); other modules add theirs with :func:`register_case`.
The [fluid] values reach a builder through its keyword arguments ``density`` and
``kinematic_viscosity`` (or ``viscosity``); ``sound_speed``/``bulk_modulus`` and the
viscous scheme are applied to the built case's parameters (they do not change the
particle layout).
"""

from __future__ import annotations

import inspect
import math
import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Callable

from .errors import ParameterError
from .params import SCHEMES, FluidParams, NumericsParams, PRECISIONS, VISCOSITY_MODELS, WALL_VELOCITY_MODELS, resolve

#: case name -> builder(**kwargs) -> Case. Add with register_case (or assign directly).
CASE_BUILDERS: dict[str, Callable] = {}

#: simulated end time [s] used when a built-in case is run by name without --end-time
DEFAULT_END_TIMES: dict[str, float] = {}

FORMATS = ("usd", "xdmf")
SECTIONS = ("case", "fluid", "numerics", "run", "output", "guard")


def register_case(name: str, builder: Callable, default_end_time: float | None = None) -> None:
    """Make ``builder`` available as ``[case] builder = name`` and ``warpsph run name``."""
    CASE_BUILDERS[name] = builder
    if default_end_time is not None:
        DEFAULT_END_TIMES[name] = float(default_end_time)


def _register_builtin() -> None:
    from .cases import channel

    # start-up channel flows: the paper's Fig. 2 times run to ~0.5 s for the 1 mm gap
    register_case("couette", channel.couette, 0.5)
    register_case("poiseuille", channel.poiseuille, 0.5)
    from .cases import fracture

    # fracture cases (section 5): ~2x the start-up time across the aperture / branch width
    register_case("parallel_plates", fracture.parallel_plates_case, 1.0)
    register_case("varying_aperture", fracture.varying_aperture_case, 0.5)
    register_case("orthogonal_intersection", fracture.orthogonal_intersection_case, 0.25)
    register_case("asymmetric_intersection", fracture.asymmetric_intersection_case, 0.25)
    register_case("polyline_fracture", fracture.polyline_case, 0.25)


_register_builtin()


def builtin_cases() -> dict[str, str]:
    """Name -> first docstring line of each registered builder."""
    out = {}
    for name, fn in sorted(CASE_BUILDERS.items()):
        doc = (inspect.getdoc(fn) or "").strip().splitlines()
        out[name] = doc[0] if doc else ""
    return out


# -- settings -----------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSettings:
    """end_time [s]; device "cpu" | "cuda[:N]"; threads: CPU threads (None: the default)."""

    end_time: float
    device: str = "cpu"
    threads: int | None = None


@dataclass(frozen=True)
class OutputSettings:
    """interval [s] between frames (None: end_time / 50); formats: "usd", "xdmf";
    usda: text USD; plot: PNGs; checkpoint_every: steps between checkpoints (0: none)."""

    interval: float | None = None
    formats: tuple[str, ...] = ("usd",)
    usda: bool = False
    plot: bool = False
    checkpoint_every: int = 0


@dataclass(frozen=True)
class GuardSettings:
    """check_every: steps between instability checks (0: only at frames and the end);
    density_tolerance: largest |rho - rho0| / rho0 of a fluid particle;
    wall_tolerance: how far [in dx] a fluid particle may go beyond the initial fluid region
    on a non-periodic axis before it counts as having gone through a wall."""

    check_every: int = 50
    density_tolerance: float = 0.05
    wall_tolerance: float = 1.0
    enabled: bool = True


@dataclass(frozen=True)
class CaseConfig:
    """A parsed case file. ``raw`` is the parsed TOML (plain types), kept for checkpoints."""

    source: str
    builder: str
    case_kwargs: dict
    fluid: dict  # the [fluid] values given (validated)
    numerics: dict  # the [numerics] values given (validated)
    run: RunSettings
    output: OutputSettings = OutputSettings()
    guard: GuardSettings = GuardSettings()
    raw: dict = field(default_factory=dict)

    def build(self):
        """The Case: the builder called with [case] (+ [fluid], [numerics]) keyword arguments."""
        return build_case(self)


# -- the schema ---------------------------------------------------------------------------
class _F:
    """One key: kind "float" | "int" | "str" | "bool" | "str_list"; check: None | "positive"
    | "nonneg" | tuple of choices; required; nullable."""

    def __init__(self, kind, check=None, required=False):
        self.kind, self.check, self.required = kind, check, required


_SCHEMA = {
    "fluid": {
        "density": _F("float", "positive"),
        "viscosity": _F("float", "positive"),
        "sound_speed": _F("float", "positive"),
        "bulk_modulus": _F("float", "positive"),
    },
    "numerics": {
        "scheme": _F("str", tuple(SCHEMES)),
        "viscosity_model": _F("str", VISCOSITY_MODELS),
        "wall_velocity": _F("str", WALL_VELOCITY_MODELS),
        "h_factor": _F("float", "positive"),
        "kernel": _F("str", None),  # checked against the kernel table below
        "precision": _F("str", PRECISIONS),
        "fixed_dt": _F("float", "positive"),
        "density_variation": _F("float", "positive"),
        "repulsion_strength": _F("float", "nonneg"),
        "repulsion_cutoff": _F("float", "positive"),
        "neighbour_skin": _F("float", "nonneg"),
        "morris_regularisation": _F("float", "nonneg"),
        "density_diffusion": _F("float", "nonneg"),
        "shifting_coefficient": _F("float", "nonneg"),
        "shift_max_fraction": _F("float", "nonneg"),
        "density_reinit_every": _F("int", "nonneg"),
    },
    "run": {
        "end_time": _F("float", "positive", required=True),
        "device": _F("str"),
        "threads": _F("int", "positive"),
    },
    "output": {
        "interval": _F("float", "positive"),
        "format": _F("str_list", FORMATS),
        "usda": _F("bool"),
        "plot": _F("bool"),
        "checkpoint_every": _F("int", "nonneg"),
    },
    "guard": {
        "check_every": _F("int", "nonneg"),
        "density_tolerance": _F("float", "positive"),
        "wall_tolerance": _F("float", "nonneg"),
        "enabled": _F("bool"),
    },
}

_TYPE_WORDS = {"float": "a number", "int": "an integer", "str": "a string", "bool": "true or false",
               "str_list": "a list of strings"}


def _where(source: str, section: str) -> str:
    return f"{source}: [{section}]"


def _check_value(source: str, section: str, key: str, value, spec: _F):
    where = _where(source, section)
    kind = spec.kind
    ok = {
        "float": isinstance(value, (int, float)) and not isinstance(value, bool),
        "int": isinstance(value, int) and not isinstance(value, bool),
        "str": isinstance(value, str),
        "bool": isinstance(value, bool),
        "str_list": isinstance(value, (list, str)),
    }[kind]
    if not ok:
        raise ParameterError(f"{where} {key} must be {_TYPE_WORDS[kind]}, got {value!r} ({type(value).__name__})")
    if kind == "float":
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(f"{where} {key} must be finite, got {value!r}")
    if kind == "str_list":
        items = [s.strip() for s in value.split(",")] if isinstance(value, str) else list(value)
        for item in items:
            if not isinstance(item, str):
                raise ParameterError(f"{where} {key} must be {_TYPE_WORDS[kind]}, got {value!r}")
        if not items:
            raise ParameterError(f"{where} {key} must name at least one of {', '.join(spec.check)}")
        for item in items:
            if item not in spec.check:
                raise ParameterError(f"{where} {key} must be one of {', '.join(spec.check)}; got {item!r}")
        return tuple(dict.fromkeys(items))
    check = spec.check
    if check == "positive" and not value > 0:
        raise ParameterError(f"{where} {key} must be positive, got {_fmt(value)}")
    if check == "nonneg" and not value >= 0:
        raise ParameterError(f"{where} {key} must be >= 0, got {_fmt(value)}")
    if isinstance(check, tuple) and value not in check:
        raise ParameterError(f"{where} {key} must be one of {', '.join(check)}; got {value!r}")
    return value


def _fmt(value) -> str:
    return repr(int(value)) if isinstance(value, float) and value.is_integer() else repr(value)


def _section(source: str, doc: dict, name: str) -> dict:
    """The validated values of one schema section (only keys given)."""
    raw = doc.get(name, {})
    if not isinstance(raw, dict):
        raise ParameterError(f"{source}: {name} must be a table [{name}], got {raw!r}")
    schema = _SCHEMA[name]
    out = {}
    for key, value in raw.items():
        if key not in schema:
            raise ParameterError(
                f"{_where(source, name)} unknown key {key!r} (known: {', '.join(schema)})"
            )
        out[key] = _check_value(source, name, key, value, schema[key])
    for key, spec in schema.items():
        if spec.required and key not in out:
            raise ParameterError(f"{_where(source, name)} {key} is required")
    return out


# -- loading ------------------------------------------------------------------------------
def load_case_file(path, overrides: dict | None = None) -> CaseConfig:
    """Parse and check a TOML case file. ``overrides``: {section: {key: value}} applied on top
    of the file (e.g. from the command line) and checked the same way."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"case file {path} does not exist")
    try:
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path.name}: not valid TOML: {exc}") from exc
    return config_from_dict(doc, source=path.name, overrides=overrides, path=str(path.resolve()))


def loads_case(text: str, source: str = "<string>", overrides: dict | None = None) -> CaseConfig:
    """:func:`load_case_file` for TOML text."""
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not valid TOML: {exc}") from exc
    return config_from_dict(doc, source=source, overrides=overrides)


def builtin_config(name: str, overrides: dict | None = None) -> CaseConfig:
    """The config of a registered case run by name with its defaults."""
    if name not in CASE_BUILDERS:
        raise ParameterError(
            f"{name!r} is neither a case file nor a built-in case (built-in: {', '.join(sorted(CASE_BUILDERS))})"
        )
    doc: dict = {"case": {"builder": name}}
    ov = overrides or {}
    if "end_time" not in ov.get("run", {}):
        if name not in DEFAULT_END_TIMES:
            raise ParameterError(f"case {name!r} has no default end time: give --end-time")
        doc["run"] = {"end_time": DEFAULT_END_TIMES[name]}
    return config_from_dict(doc, source=f"built-in case {name!r}", overrides=overrides)


def _merge(doc: dict, overrides: dict | None) -> dict:
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in doc.items()}
    for sec, values in (overrides or {}).items():
        target = out.setdefault(sec, {})
        if isinstance(target, dict):
            target.update({k: v for k, v in values.items() if v is not None})
    return out


def config_from_dict(doc: dict, source: str = "<dict>", overrides: dict | None = None,
                     path: str | None = None) -> CaseConfig:
    """Check a parsed case document (what tomllib returns) and make the CaseConfig."""
    doc = _merge(doc, overrides)
    for sec in doc:
        if sec not in SECTIONS:
            raise ParameterError(f"{source}: unknown section [{sec}] (known: {', '.join(SECTIONS)})")
    case = doc.get("case")
    if case is None:
        raise ParameterError(f"{source}: [case] is required (with builder = one of {', '.join(sorted(CASE_BUILDERS))})")
    if not isinstance(case, dict):
        raise ParameterError(f"{source}: case must be a table [case], got {case!r}")
    case = dict(case)
    if "builder" not in case:
        raise ParameterError(f"{source}: [case] builder is required (one of {', '.join(sorted(CASE_BUILDERS))})")
    builder = case.pop("builder")
    if not isinstance(builder, str):
        raise ParameterError(f"{source}: [case] builder must be a string, got {builder!r}")
    if builder not in CASE_BUILDERS:
        raise ParameterError(
            f"{source}: [case] builder {builder!r} is not a known case (known: {', '.join(sorted(CASE_BUILDERS))})"
        )
    fluid = _section(source, doc, "fluid")
    numerics = _section(source, doc, "numerics")
    run = _section(source, doc, "run")
    output = _section(source, doc, "output")
    guard = _section(source, doc, "guard")

    if "sound_speed" in fluid and "bulk_modulus" in fluid:
        raise ParameterError(f"{source}: [fluid] give sound_speed or bulk_modulus, not both (K = rho0 c0^2)")
    if "kernel" in numerics:
        from .kernels import smoothing

        kernels = tuple(smoothing.SUPPORT_FACTOR)
        if numerics["kernel"] not in kernels:
            raise ParameterError(
                f"{source}: [numerics] kernel must be one of {', '.join(kernels)}; got {numerics['kernel']!r}"
            )
    if "scheme" in numerics and ({"viscosity_model", "wall_velocity"} & set(numerics)):
        raise ParameterError(f"{source}: [numerics] give scheme or viscosity_model/wall_velocity, not both")
    _check_case_kwargs(source, builder, case, fluid, numerics)

    out_kwargs = {}
    if "interval" in output:
        out_kwargs["interval"] = output["interval"]
    if "format" in output:
        out_kwargs["formats"] = output["format"]
    for key in ("usda", "plot", "checkpoint_every"):
        if key in output:
            out_kwargs[key] = output[key]
    if "interval" in output and output["interval"] > run["end_time"]:
        raise ParameterError(
            f"{source}: [output] interval must not exceed [run] end_time ({run['end_time']!r} s), "
            f"got {output['interval']!r}"
        )
    return CaseConfig(
        source=source,
        builder=builder,
        case_kwargs=case,
        fluid=fluid,
        numerics=numerics,
        run=RunSettings(**run),
        output=OutputSettings(**out_kwargs),
        guard=GuardSettings(**guard),
        raw={"doc": _plain(doc), "source": source, "path": path},
    )


def _plain(value):
    """TOML values as JSON-able plain types (dates become strings)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None:
        return value
    return str(value)


# -- building -----------------------------------------------------------------------------
_FLUID_ARGS = ("density", "kinematic_viscosity", "viscosity", "sound_speed", "bulk_modulus", "fluid")
_POST_BUILD_NUMERICS = ("viscosity_model", "wall_velocity")


def _builder_signature(builder: str):
    fn = CASE_BUILDERS[builder]
    sig = inspect.signature(fn)
    named = {n: p for n, p in sig.parameters.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    var_kw = any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values())
    return named, var_kw


def _check_case_kwargs(source: str, builder: str, case: dict, fluid: dict, numerics: dict) -> None:
    named, var_kw = _builder_signature(builder)
    where = _where(source, "case")
    for key, value in case.items():
        if key in _SCHEMA["numerics"]:
            raise ParameterError(f"{where} {key} belongs in [numerics]")
        if key in _FLUID_ARGS and key in named:
            section_key = {"kinematic_viscosity": "viscosity (dynamic, mu = rho0 nu)"}.get(key, key)
            raise ParameterError(f"{where} {key} belongs in [fluid] (as {section_key})")
        if key in named:
            default = named[key].default
            if default is not inspect.Parameter.empty and default is not None:
                _check_like_default(where, key, value, default)
            continue
        if key in ("dx", "dim"):
            raise ParameterError(f"{where} {key} is set by the case builder, not the file")
        raise ParameterError(
            f"{where} unknown key {key!r} for builder {builder!r} "
            f"(known: builder, {', '.join(n for n in named if n not in _FLUID_ARGS and n not in _SCHEMA['numerics'])})"
        )
    for key, p in named.items():
        if p.default is inspect.Parameter.empty and key not in case and key not in _FLUID_ARGS:
            raise ParameterError(f"{where} {key} is required by builder {builder!r}")
    passthrough = [k for k in numerics if k not in _POST_BUILD_NUMERICS and k != "scheme"]
    if "scheme" in numerics and "scheme" not in named:
        passthrough.append("scheme")
    if passthrough and not var_kw and not all(k in named for k in passthrough):
        missing = [k for k in passthrough if k not in named]
        raise ParameterError(f"{source}: [numerics] builder {builder!r} does not take {', '.join(missing)}")


def _check_like_default(where: str, key: str, value, default) -> None:
    if isinstance(default, bool):
        ok, word = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, word = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        ok, word = isinstance(value, (int, float)) and not isinstance(value, bool), "a number"
    elif isinstance(default, str):
        ok, word = isinstance(value, str), "a string"
    else:
        return
    if not ok:
        raise ParameterError(f"{where} {key} must be {word}, got {value!r} ({type(value).__name__})")


def _builder_kwargs(cfg: CaseConfig) -> dict:
    named, var_kw = _builder_signature(cfg.builder)
    kwargs = dict(cfg.case_kwargs)
    for key, value in kwargs.items():
        if key in named and isinstance(named[key].default, float) and isinstance(value, int):
            kwargs[key] = float(value)
    fluid = cfg.fluid
    if "density" in fluid and "density" in named:
        kwargs["density"] = fluid["density"]
    if "viscosity" in fluid:
        if "kinematic_viscosity" in named:
            rho = fluid.get("density", named["density"].default if "density" in named else 1000.0)
            kwargs["kinematic_viscosity"] = fluid["viscosity"] / rho
        elif "viscosity" in named:
            kwargs["viscosity"] = fluid["viscosity"]
    elif "density" in fluid and "kinematic_viscosity" in named:
        # keep the dynamic viscosity of the defaults (water, 1e-3 Pa s) when only rho0 changes
        kwargs["kinematic_viscosity"] = FluidParams().viscosity / fluid["density"]
    if "fluid" in named:
        kwargs["fluid"] = FluidParams(**fluid)
    for key in ("sound_speed", "bulk_modulus"):
        if key in fluid and key in named:
            kwargs[key] = fluid[key]
    for key, value in cfg.numerics.items():
        if key in _POST_BUILD_NUMERICS:
            continue
        if key == "scheme" and "scheme" in named:
            kwargs["scheme"] = value
            continue
        kwargs[key] = value
    return kwargs


def build_case(cfg: CaseConfig):
    """Call the builder; apply [fluid] sound_speed/bulk_modulus and the viscous model."""
    kwargs = _builder_kwargs(cfg)
    try:
        case = CASE_BUILDERS[cfg.builder](**kwargs)
    except ParameterError as exc:
        raise ParameterError(f"{cfg.source}: [case] {exc}") from exc
    except TypeError as exc:
        raise ParameterError(f"{cfg.source}: [case] builder {cfg.builder!r}: {exc}") from exc
    p = case.params
    fluid = p.fluid
    named, _ = _builder_signature(cfg.builder)
    changes = {k: cfg.fluid[k] for k in ("sound_speed", "bulk_modulus") if k in cfg.fluid and k not in named}
    numerics = p.numerics
    num_changes = {k: cfg.numerics[k] for k in _POST_BUILD_NUMERICS if k in cfg.numerics}
    if changes or num_changes:
        try:
            fluid = replace(fluid, **{"sound_speed": None, "bulk_modulus": None, **changes}) if changes else fluid
            numerics = replace(numerics, **num_changes)
        except ParameterError as exc:
            raise ParameterError(f"{cfg.source}: {exc}") from exc
        case.params = resolve(fluid, numerics, p.scales, body_force=p.body_force, periodic_x=p.periodic_x)
    return case


def numerics_fields() -> list[str]:
    return [f.name for f in fields(NumericsParams)]


__all__ = [
    "CASE_BUILDERS",
    "DEFAULT_END_TIMES",
    "CaseConfig",
    "GuardSettings",
    "OutputSettings",
    "RunSettings",
    "build_case",
    "builtin_cases",
    "builtin_config",
    "config_from_dict",
    "load_case_file",
    "loads_case",
    "register_case",
]
