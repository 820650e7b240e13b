"""Smoothing kernels W(r, h) and dW/dr as ``wp.func``.

Each kernel is written in terms of q = r/h with its normalisation alpha_D passed in
(precomputed on the host by :func:`normalisation`), so the per-pair cost is one exp or one
polynomial. Values and derivatives are exactly zero outside the support.
"""


import functools
import math
from types import SimpleNamespace

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

#: support radius in units of h
SUPPORT_FACTOR = {"gaussian": 3.0, "cubic_spline": 2.0, "wendland_c2": 2.0}


def normalisation(name: str, dim: int, h: float) -> float:
    """alpha_D [1/m^dim] so that the kernel integrates to one (eq. 11 for the Gaussian)."""
    if name not in SUPPORT_FACTOR:
        raise ValueError(f"unknown smoothing kernel {name!r}; choose one of {sorted(SUPPORT_FACTOR)}")
    if dim not in (2, 3):
        raise ValueError(f"dim must be 2 or 3, got {dim}")
    if name == "gaussian":
        return 1.0 / (math.pi * h * h) if dim == 2 else 1.0 / (math.pi**1.5 * h**3)
    if name == "cubic_spline":
        return 10.0 / (7.0 * math.pi * h * h) if dim == 2 else 1.0 / (math.pi * h**3)
    return 7.0 / (4.0 * math.pi * h * h) if dim == 2 else 21.0 / (16.0 * math.pi * h**3)


@functools.lru_cache(maxsize=None)
def build(name: str, scalar):
    """``SimpleNamespace(value, dwdr)``: wp.funcs ``f(r, inv_h, norm) -> scalar``."""
    one = scalar(1.0)
    two = scalar(2.0)

    if name == "gaussian":
        q_max = scalar(3.0)

        @wp.func
        def value(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q >= q_max:
                return scalar(0.0)
            return norm * wp.exp(-q * q)

        @wp.func
        def dwdr(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q >= q_max:
                return scalar(0.0)
            return -two * q * inv_h * norm * wp.exp(-q * q)

    elif name == "cubic_spline":

        @wp.func
        def value(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q < one:
                return norm * (one - scalar(1.5) * q * q + scalar(0.75) * q * q * q)
            if q < two:
                s = two - q
                return norm * scalar(0.25) * s * s * s
            return scalar(0.0)

        @wp.func
        def dwdr(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q < one:
                return norm * inv_h * (scalar(-3.0) * q + scalar(2.25) * q * q)
            if q < two:
                s = two - q
                return scalar(-0.75) * norm * inv_h * s * s
            return scalar(0.0)

    elif name == "wendland_c2":
        half = scalar(0.5)

        @wp.func
        def value(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q >= two:
                return scalar(0.0)
            s = one - half * q
            return norm * s * s * s * s * (two * q + one)

        @wp.func
        def dwdr(r: scalar, inv_h: scalar, norm: scalar):
            q = r * inv_h
            if q >= two:
                return scalar(0.0)
            s = one - half * q
            return scalar(-5.0) * q * s * s * s * norm * inv_h

    else:
        raise ValueError(f"unknown smoothing kernel {name!r}; choose one of {sorted(SUPPORT_FACTOR)}")

    if name == "gaussian":
        q2_max = scalar(9.0)

        @wp.func
        def grad_factor(r2: scalar, inv_h: scalar, norm: scalar):
            """(1/r) dW/dr from r^2: grad_i W_ij = grad_factor * x_ij; no sqrt for the Gaussian."""
            q2 = r2 * inv_h * inv_h
            if q2 >= q2_max:
                return scalar(0.0)
            return -two * inv_h * inv_h * norm * wp.exp(-q2)

    else:

        @wp.func
        def grad_factor(r2: scalar, inv_h: scalar, norm: scalar):
            """(1/r) dW/dr from r^2: grad_i W_ij = grad_factor * x_ij (r > 0)."""
            r = wp.sqrt(r2)
            return dwdr(r, inv_h, norm) / r

    return SimpleNamespace(value=value, dwdr=dwdr, grad_factor=grad_factor, name=name)


def value_numpy(name: str, dim: int, h: float, r):
    """W(r, h) on the host (numpy; the formulas of :func:`build`'s ``value``)."""
    import numpy as np

    q = np.asarray(r, dtype=np.float64) / h
    a = normalisation(name, dim, h)
    if name == "gaussian":
        return np.where(q < 3.0, a * np.exp(-q * q), 0.0)
    if name == "cubic_spline":
        return a * np.where(q < 1.0, 1.0 - 1.5 * q * q + 0.75 * q**3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))
    return np.where(q < 2.0, a * (1.0 - 0.5 * q) ** 4 * (2.0 * q + 1.0), 0.0)


def lattice_sum(name: str, dim: int, h: float, dx: float) -> float:
    """sum_j W(|x_j|) dx^dim over a square (cubic) lattice of spacing dx, the origin included: what
    the SPH density sum gives, in units of rho0, on the initial lattice (0.99998 for the Gaussian
    truncated at 3h with h = 1.1 dx)."""
    import numpy as np

    n = int(math.ceil(SUPPORT_FACTOR[name] * h / dx)) + 1
    k = np.arange(-n, n + 1) * dx
    grids = np.meshgrid(*([k] * dim), indexing="ij")
    r = np.sqrt(sum(g * g for g in grids))
    return float(value_numpy(name, dim, h, r).sum() * dx**dim)
