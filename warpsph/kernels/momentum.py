"""Pressure part of the momentum equation (eq. 9): one pair's contribution to dv_i/dt."""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def build(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.func
    def pressure_pair(mass_j: scalar, p_i: scalar, rho_i: scalar, p_j: scalar, rho_j: scalar, grad_w: vec3):
        """-m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij [m/s^2].

        m_j grad W is formed first: in SI units p/rho^2 can be ~1e-31 near rest, and m_j times
        that falls below float32's normal range (1.2e-38); denormal arithmetic made the whole
        pass 2-3x slower at 80 across (benchmarks/results.md)."""
        return -(p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)) * (mass_j * grad_w)

    return pressure_pair
