"""The scheme registry: which passes and integrator stages a named scheme runs.

``names()`` are the choices of ``NumericsParams.scheme``, the TOML ``[numerics] scheme`` and
the CLI's ``--scheme``; ``get(name)`` is the :class:`~warpsph.schemes.base.Scheme` subclass. A
new scheme is one subclass (plus its kernels) added with :func:`register`.
"""

from __future__ import annotations

from ..errors import ParameterError
from .base import VISCOUS_TERMS, WALL_MODELS, Scheme, StepPlan
from .default import DefaultScheme
from .delta_plus import DeltaPlusScheme, DeltaPlusTangentialScheme
from .paper import PaperScheme
from .tvf import TransportVelocityScheme

_SCHEMES: dict[str, type[Scheme]] = {}


def register(cls: type[Scheme]) -> type[Scheme]:
    """Add a Scheme subclass under ``cls.name`` (usable as a class decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Scheme) and cls.name):
        raise TypeError(f"{cls!r} is not a named Scheme subclass")
    _SCHEMES[cls.name] = cls
    return cls


def unregister(name: str) -> None:
    """Remove a scheme added with :func:`register` (the built-in ones stay)."""
    if name in (DefaultScheme.name, PaperScheme.name, DeltaPlusScheme.name, TransportVelocityScheme.name,
                DeltaPlusTangentialScheme.name):
        raise ValueError(f"the built-in scheme {name!r} cannot be removed")
    _SCHEMES.pop(name, None)


def names() -> tuple[str, ...]:
    return tuple(_SCHEMES)


def get(name: str) -> type[Scheme]:
    try:
        return _SCHEMES[name]
    except (KeyError, TypeError):
        raise ParameterError(f"scheme must be one of {', '.join(_SCHEMES)}; got {name!r}") from None


def viscosity_models() -> tuple[str, ...]:
    """The viscous terms a scheme's ``viscosity_model`` can name."""
    return tuple(VISCOUS_TERMS)


def wall_velocity_models() -> tuple[str, ...]:
    """The dummy-velocity models a scheme's ``wall_velocity`` can name."""
    return tuple(WALL_MODELS)


register(DefaultScheme)
register(PaperScheme)
register(DeltaPlusScheme)
register(DeltaPlusTangentialScheme)
register(TransportVelocityScheme)

__all__ = ["Scheme", "StepPlan", "DefaultScheme", "PaperScheme", "DeltaPlusScheme", "DeltaPlusTangentialScheme", "TransportVelocityScheme", "register", "unregister", "names", "get",
           "viscosity_models", "wall_velocity_models"]
