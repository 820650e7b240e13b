"""Viscous terms: the paper's strain-rate form (eqs. 9-10) and Morris et al. (1997)'s."""


import functools
from types import SimpleNamespace

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

from . import dims


@functools.lru_cache(maxsize=None)
def build(scalar, dim: int):
    t = dims.build(scalar, dim)
    vec3, matd = t.vec3, t.matd
    to_dim, from_dim = t.to_dim, t.from_dim
    two_thirds = scalar(2.0 / 3.0)

    @wp.func
    def morris_pair(
        mass_j: scalar,
        mu_i: scalar,
        mu_j: scalar,
        rho_i: scalar,
        rho_j: scalar,
        x_ij: vec3,
        r2: scalar,
        eta2: scalar,
        grad_w: vec3,
        v_ij: vec3,
    ):
        """m_j (mu_i + mu_j) (x_ij . grad W) / (rho_i rho_j (r^2 + eta^2)) v_ij [m/s^2] (Morris et al. 1997)."""
        return mass_j * (mu_i + mu_j) * wp.dot(x_ij, grad_w) / (rho_i * rho_j * (r2 + eta2)) * v_ij

    @wp.func
    def strain_pair(volume_j: scalar, v_ji: vec3, grad_w: vec3):
        """One pair's part of eq. 10: (m_j/rho_j) [v_ji (x) g + g (x) v_ji - 2/3 (v_ji . g) I] [1/s]."""
        g = to_dim(grad_w)
        u = to_dim(v_ji)
        return volume_j * (wp.outer(g, u) + wp.outer(u, g) - two_thirds * wp.dot(u, g) * wp.identity(n=dim, dtype=scalar))

    @wp.func
    def strain_stress_pair(
        mass_j: scalar,
        mu_i: scalar,
        eps_i: matd,
        rho_i: scalar,
        mu_j: scalar,
        eps_j: matd,
        rho_j: scalar,
        grad_w: vec3,
    ):
        """m_j (mu_i eps_i / rho_i^2 + mu_j eps_j / rho_j^2) . grad_i W_ij [m/s^2] (eq. 9, viscous part as a sum)."""
        tau = (mu_i / (rho_i * rho_i)) * eps_i + (mu_j / (rho_j * rho_j)) * eps_j
        return mass_j * from_dim(tau * to_dim(grad_w))

    return SimpleNamespace(morris_pair=morris_pair, strain_pair=strain_pair, strain_stress_pair=strain_stress_pair)
