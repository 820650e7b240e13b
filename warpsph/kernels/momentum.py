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
        """-m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij [m/s^2]."""
        return -mass_j * (p_i / (rho_i * rho_i) + p_j / (rho_j * rho_j)) * grad_w

    return pressure_pair
