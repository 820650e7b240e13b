"""Continuity equation (eq. 8): one pair's contribution to d(rho_i)/dt."""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def build(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.func
    def density_rate_pair(mass_j: scalar, v_ij: vec3, grad_w: vec3):
        """m_j v_ij . grad_i W_ij [kg/(m^3 s)] (2D: per unit depth)."""
        return mass_j * wp.dot(v_ij, grad_w)

    return density_rate_pair
