"""Types for a given scalar precision and spatial dimension.

Positions and velocities are always ``vec3`` (z = 0 in 2D) because ``wp.HashGrid`` is 3D; the
strain-rate tensor is ``dim x dim`` (2x2 in 2D, 3x3 in 3D), so these helpers move vectors
between the two.
"""


import functools
from types import SimpleNamespace

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

SCALARS = {"fp32": wp.float32, "fp64": wp.float64}


@functools.lru_cache(maxsize=None)
def build(scalar, dim: int):
    vec3 = wp.types.vector(3, scalar)
    vecd = wp.types.vector(dim, scalar)
    matd = wp.types.matrix((dim, dim), scalar)

    if dim == 2:

        @wp.func
        def to_dim(v: vec3):
            return vecd(v[0], v[1])

        @wp.func
        def from_dim(v: vecd):
            return vec3(v[0], v[1], scalar(0.0))

    else:

        @wp.func
        def to_dim(v: vec3):
            return v

        @wp.func
        def from_dim(v: vecd):
            return v

    return SimpleNamespace(scalar=scalar, vec3=vec3, vecd=vecd, matd=matd, dim=dim, to_dim=to_dim, from_dim=from_dim)
