"""warpsph: weakly compressible SPH for viscous flow in rough rock fractures, in NVIDIA Warp."""

import warp as _wp

# Warp's start-up and module-load lines would interleave with tables and JSON on stdout
# (warp >= 1.12 reads log_level; older versions read quiet)
_wp.config.quiet = True
if hasattr(_wp, "LOG_WARNING"):
    _wp.config.log_level = _wp.LOG_WARNING

from .builder import ParticleArrays
from .case import Case
from .cases import couette, poiseuille
from .errors import CapacityError, InstabilityError, ParameterError
from .kinds import ParticleKind
from .params import FlowScales, FluidParams, NumericsParams
from .resolved import ResolvedParams, resolve
from .simulation import Simulation

__version__ = "0.1.0"

__all__ = [
    "Case",
    "CapacityError",
    "FlowScales",
    "FluidParams",
    "InstabilityError",
    "NumericsParams",
    "ParameterError",
    "ParticleArrays",
    "ParticleKind",
    "ResolvedParams",
    "Simulation",
    "couette",
    "poiseuille",
    "resolve",
]
