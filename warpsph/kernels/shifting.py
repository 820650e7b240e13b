"""Particle shifting (Lind et al. 2012, with the velocity-scaled coefficient of Skillen et al. 2013).

Not in the paper. A weakly compressible SPH fluid with zero background pressure (eq. 7) has no
force that keeps its particles evenly spaced: in a shear flow at cell Reynolds numbers
u dx / nu of a few and above, the particles pair up and leave voids, and the disordered
configuration dissipates momentum (docs/open_boundaries.md, "Limits"). Shifting moves each
fluid particle a small distance down the gradient of the particle concentration
C_i = sum_j V_j W_ij, after each step:

    delta_x_i = -D_i grad C_i,   grad C_i = sum_j (m_j / rho0) grad_i W_ij,
    D_i = A h |v_i| dt,

capped at ``shift_max``. The displacement per unit distance travelled is A h |grad C|, so it
scales with how far the flow has carried the particles, not with the number of steps; a
uniform lattice (grad C = 0) is left alone. Walls (dummies), entry and exit particles count in
grad C, so a full kernel support next to them gives no shift toward or away from them.
"""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def build(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.func
    def concentration_gradient_pair(mass_j: scalar, grad_w: vec3):
        """m_j grad_i W_ij [kg/m^3 / m]: one pair's part of rho0 grad C_i (the caller divides the
        sum by rho0 once: V_j = m_j / rho0 instead of m_j / rho_j saves a division per pair and
        changes the shift by the density variation, ~1 %)."""
        return mass_j * grad_w

    return concentration_gradient_pair


@functools.lru_cache(maxsize=None)
def build_shift(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.func
    def shift_displacement(grad_c: vec3, speed: scalar, dt: scalar, coefficient: scalar, h: scalar,
                           shift_max: scalar):
        """-A h |v| dt grad C, its length capped at shift_max [m]."""
        d = -(coefficient * h * speed * dt) * grad_c
        length = wp.length(d)
        if length > shift_max:
            d = d * (shift_max / length)
        return d

    return shift_displacement
