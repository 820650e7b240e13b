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

    @wp.func
    def density_diffusion_pair(coefficient: scalar, drho_i: scalar, drho_j: scalar, volume_j: scalar,
                               x_ij: vec3, r2: scalar, grad_w: vec3):
        """delta h c0 * 2 V_j (rho_i - rho_j) (x_ij . grad_i W_ij) / r^2 [kg/(m^3 s)]
        (``coefficient`` = delta h c0 [m^2/s]): Molteni & Colagrossi (2009)'s density diffusion,
        the Brookshaw Laplacian of rho times delta h c0. Pairwise antisymmetric, so it moves
        mass density between particles and conserves sum_i V_i rho_i."""
        return coefficient * scalar(2.0) * volume_j * (drho_i - drho_j) * wp.dot(x_ij, grad_w) / r2

    return density_rate_pair, density_diffusion_pair
