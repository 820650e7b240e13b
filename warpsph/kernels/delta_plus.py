"""delta+-SPH (Sun, Colagrossi, Marrone & Zhang 2017, CMAME 315:25): its shifting pair term,
for the Morris rate passes (``rates_morris.py`` on full lists, ``rates_morris_pairs.py`` on half).

delta+-SPH is delta-SPH (a density diffusion in the continuity equation; here Molteni &
Colagrossi 2009's form, ``continuity.density_diffusion_pair``) with a particle shift after
every step,

    delta_x_i = -A h U dt sum_j [1 + R (W_ij / W(dx))^4] V_j grad_i W_ij,

R = 0.2 (Monaghan 2000's anti-clumping ratio, Sun et al.'s n = 4: the shift grows where two
particles come closer than dx, which plain grad C hardly sees). U is the flow's speed, here the
fluid's present max |v| (``StepControl.flow_speed``, TrixiParticles' ``v_max_factor = 1``),
not the particle's own |v_i| as in Lind/Skillen's shift (``shifting.py``): the slow rows next
to a wall, where the shear is largest and the disorder starts, are shifted as much as the
core. Sun et al. write A h U dt as CFL Ma (2h)^2, i.e. A = 4 (``delta_plus``); the
``delta_plus_tangential`` variant takes 8 (``schemes/delta_plus.py``). The shift itself is the
corrector's (``integrate.py``, with ``P.shift_flow_speed``).

The rate pass is the Morris one with this pair term in place of Lind's, and with the
shift ramped to zero next to the open boundaries' entry and exit layers (a truncated support
there has a grad C that points out of the domain, and a shift along it would carry fluid out
through the port); in the ``delta_plus_tangential`` variant also without its wall-normal part
next to walls: within half a support of the dummies none of it, fading to all of it one support
away (``rates_morris.build``'s ``wall_tangential``). Along a curved wall the normal part, which sets how far the first rows sit
from the dummies, ran the channel 1.6-2.4 % fast at 20 across (one periodic wavelength of eq. 17,
benchmarks/wavy_periodic.py; docs/physics.md); along a flat wall it is what keeps those rows from
pairing at high cell Reynolds numbers, which A = 8 (``schemes/delta_plus.py``) does without it.
"""


import functools

import warp as wp

from . import common, smoothing

#: R of Sun et al. (2017)'s shift weight 1 + R (W_ij / W(dx))^4 (their n = 4)
KERNEL_RATIO = 0.2


@functools.lru_cache(maxsize=None)
def build_pair(scalar):
    vec3 = wp.types.vector(3, scalar)
    one = scalar(1.0)

    @wp.func
    def sun_concentration_pair(mass_j: scalar, w: scalar, inv_w_dx: scalar, kernel_ratio: scalar, grad_w: vec3):
        """[1 + R (W_ij / W(dx))^4] m_j grad_i W_ij [kg/m^3 / m]: one pair's part of rho0 times Sun
        et al.'s shifting gradient (the caller divides the sum by rho0, as for grad C)."""
        s = w * inv_w_dx
        s2 = s * s
        return (one + kernel_ratio * s2 * s2) * (mass_j * grad_w)

    return sun_concentration_pair


@functools.lru_cache(maxsize=None)
def sun_term(config: common.KernelConfig):
    """``term(P, x_ij, r2, m_j, grad) -> vec3`` for ``rates_morris.build`` and
    ``rates_morris_pairs.build``: the pair above with W_ij."""
    k = common.build(config)
    scalar = k.scalar
    sun_concentration_pair = build_pair(scalar)

    if config.smoothing == "gaussian":
        minus_half = scalar(-0.5)

        @wp.func
        def w_ij(P: k.Params, x_ij: k.vec3, r2: scalar, grad: k.vec3):
            """W_ij from the gradient the pass has already formed: the Gaussian's grad_i W_ij =
            -2 W_ij / h^2 x_ij, so W_ij = -h^2/2 (grad . x_ij) / r^2 (no second exp, no sqrt)."""
            return minus_half * wp.dot(grad, x_ij) / (r2 * P.inv_h * P.inv_h)

    else:

        @wp.func
        def w_ij(P: k.Params, x_ij: k.vec3, r2: scalar, grad: k.vec3):
            return k.W(wp.sqrt(r2), P)

    @wp.func
    def term(P: k.Params, x_ij: k.vec3, r2: scalar, m_j: scalar, grad: k.vec3):
        return sun_concentration_pair(m_j, w_ij(P, x_ij, r2, grad), P.inv_w_dx, P.shift_kernel_ratio, grad)

    return term


def inverse_w_at_dx(kernel: str, dim: int, h: float, dx: float) -> float:
    """1 / W(dx, h) [m^dim] (``Params.inv_w_dx``)."""
    return 1.0 / float(smoothing.value_numpy(kernel, dim, h, dx))
