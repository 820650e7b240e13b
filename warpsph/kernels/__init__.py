"""Warp code only: ``@wp.func`` / ``@wp.kernel`` definitions, no allocation, no launches.

Kernels are built per compile-time configuration (precision, dimension, smoothing kernel,
viscous scheme, periodicity) by the ``build`` functions of each module and cached.
"""

from .passes import KernelConfig

__all__ = ["KernelConfig"]
