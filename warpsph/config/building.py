"""The [case] table against its builder's signature, and the build: the builder called with
[case] (+ [fluid], [numerics]) keyword arguments."""

from __future__ import annotations

import inspect
from dataclasses import fields, replace
from pathlib import Path

from ..cases import CASES
from ..cases.arguments import RENAMED
from ..errors import ParameterError
from ..params import FluidParams
from ..resolved import resolve
from .schema import keys

#: [fluid] keys (FluidParams fields) and the [numerics] keys a builder does not take as arguments:
#: applied to the built case's parameters (they change neither the particles nor the spacing)
_FLUID_KEYS = tuple(f.name for f in fields(FluidParams))
_AFTER_BUILD_FLUID = ("sound_speed", "bulk_modulus")
_AFTER_BUILD_NUMERICS = ("viscosity_model", "wall_velocity")


def builder_signature(builder: str):
    """({name: Parameter} of the builder's keyword arguments, whether it takes **kwargs)."""
    sig = inspect.signature(CASES[builder].builder)
    named = {n: p for n, p in sig.parameters.items() if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    return named, any(p.kind == p.VAR_KEYWORD for p in sig.parameters.values())


def check_case_table(source: str, builder: str, case: dict, fluid: dict, numerics: dict) -> None:
    """Every [case] key an argument of the builder of the type of its default; the fluid's and
    the numerics' keys in their own tables; [fluid] and [numerics] values the builder can take."""
    named, var_kw = builder_signature(builder)
    where = f"{source}: [case]"
    numerics_keys = keys("numerics")
    for key, value in case.items():
        if key in numerics_keys:
            raise ParameterError(f"{where} {key} belongs in [numerics]")
        if key in _FLUID_KEYS:
            raise ParameterError(f"{where} {key} belongs in [fluid]")
        if key in RENAMED:
            raise ParameterError(f"{where} {key} belongs in [fluid] (as {RENAMED[key]})")
        if key in named:
            default = named[key].default
            if default is not inspect.Parameter.empty and default is not None:
                _check_like_default(where, key, value, default)
            continue
        if key in ("dx", "dim"):
            raise ParameterError(f"{where} {key} is set by the case builder, not the file")
        arguments = [n for n in named if n not in _FLUID_KEYS and n not in numerics_keys]
        raise ParameterError(f"{where} unknown key {key!r} for builder {builder!r} "
                             f"(known: builder, {', '.join(arguments)})")
    for key, p in named.items():
        if p.default is inspect.Parameter.empty and key not in case and key not in _FLUID_KEYS:
            raise ParameterError(f"{where} {key} is required by builder {builder!r}")
    for key in fluid:
        if key not in named and key not in _AFTER_BUILD_FLUID:
            raise ParameterError(f"{source}: [fluid] builder {builder!r} does not take {key}")
    passed = [k for k in numerics if k not in _AFTER_BUILD_NUMERICS]
    missing = [k for k in passed if k not in named]
    if missing and not var_kw:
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


def builder_kwargs(cfg) -> dict:
    """The builder's keyword arguments: [case], the [fluid] values it takes, [numerics] but the
    viscous model (applied after the build)."""
    named, _ = builder_signature(cfg.builder)
    kwargs = dict(cfg.case_kwargs)
    for key, value in kwargs.items():
        if key in named and isinstance(named[key].default, float) and isinstance(value, int):
            kwargs[key] = float(value)
    kwargs.update(resolved_paths(cfg, kwargs))
    kwargs.update({k: v for k, v in cfg.fluid.items() if k in named})
    kwargs.update({k: v for k, v in cfg.numerics.items() if k not in _AFTER_BUILD_NUMERICS})
    return kwargs


def resolved_paths(cfg, kwargs: dict) -> dict:
    """The builder's file arguments (``RegisteredCase.path_arguments``) given as relative paths,
    taken from the case file's folder (the working folder for a document without a file)."""
    path = (cfg.raw or {}).get("path")
    if not path:
        return {}
    folder = Path(path).parent
    out = {}
    for key in CASES[cfg.builder].path_arguments:
        value = kwargs.get(key)
        if isinstance(value, str) and value and not Path(value).expanduser().is_absolute():
            out[key] = str(folder / value)
    return out


def build_case(cfg):
    """Call the builder; apply [fluid] sound_speed / bulk_modulus and the viscous model when the
    builder does not take them."""
    named, _ = builder_signature(cfg.builder)
    try:
        case = CASES[cfg.builder].builder(**builder_kwargs(cfg))
    except ParameterError as exc:
        raise ParameterError(f"{cfg.source}: [case] {exc}") from exc
    except TypeError as exc:
        raise ParameterError(f"{cfg.source}: [case] builder {cfg.builder!r}: {exc}") from exc
    p = case.params
    fluid_changes = {k: cfg.fluid[k] for k in _AFTER_BUILD_FLUID if k in cfg.fluid and k not in named}
    numerics_changes = {k: cfg.numerics[k] for k in _AFTER_BUILD_NUMERICS if k in cfg.numerics}
    if fluid_changes or numerics_changes:
        fluid = p.fluid
        if fluid_changes:
            fluid = replace(fluid, **{"sound_speed": None, "bulk_modulus": None, **fluid_changes})
        try:
            numerics = replace(p.numerics, **numerics_changes)
        except ParameterError as exc:
            raise ParameterError(f"{cfg.source}: {exc}") from exc
        case = replace(case, params=resolve(fluid, numerics, p.scales, body_force=p.body_force, periodic=p.periodic))
    return case
