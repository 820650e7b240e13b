"""The default scheme's rate pass: one loop for continuity (eq. 8, every particle) and, for
fluid, the momentum equation (eq. 9) with Morris et al. (1997)'s viscous term, the body force,
the repulsive wall force (eq. 12) and the particle-concentration gradient of the shifting
(both only need the state's velocities and pressures, so they share the loop)."""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import common, continuity, momentum, shifting, viscosity, walls


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    DensityCentre, density_centre, add_density_terms = continuity.build_terms(config)
    pressure_pair = momentum.build(scalar)
    morris_pair = viscosity.build(scalar, config.dim).morris_pair
    repulsion_pair = walls.build(scalar)
    concentration_gradient_pair = shifting.build(scalar)

    @wp.struct
    class Centre:
        density: DensityCentre
        v: vec3
        rho: scalar
        p: scalar
        fluid: int

    @wp.struct
    class Sums:
        rate: scalar
        accel: vec3
        grad_c: vec3
        count: int

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: Centre, nb: k.Pair, acc: Sums):
        grad = k.grad_W(nb.x_ij, nb.r2, P)
        acc.rate = add_density_terms(P, S, c.density, nb, grad, acc.rate)
        acc.count = acc.count + 1
        if c.fluid != 0:
            j = nb.j
            m_j = S.mass[j]
            rho_j = P.rho0 + S.drho[j]
            acc.grad_c = acc.grad_c + concentration_gradient_pair(m_j, grad)
            acc.accel = acc.accel + pressure_pair(m_j, c.p, c.rho, S.pressure[j], rho_j, grad)
            acc.accel = acc.accel + morris_pair(m_j, P.mu, P.mu, c.rho, rho_j, nb.x_ij, nb.r2, P.eta2, grad,
                                                c.v - S.v[j])
            if nb.kind == WALL and nb.r2 < P.repulsion_cutoff * P.repulsion_cutoff:
                acc.accel = acc.accel + repulsion_pair(nb.x_ij, wp.sqrt(nb.r2), P.repulsion_strength,
                                                       P.repulsion_cutoff)
        return acc

    loop = common.verlet_sum(config, pair, Centre, Sums)

    @common.kernel
    def rates_morris(P: k.Params, S: k.Particles, N: k.Neighbours, R: k.Rates, accel_max: wp.array(dtype=scalar),
                     offset: int, chunk: int):
        """Continuity for every particle; momentum with Morris viscosity and the particle
        concentration gradient (for shifting) for fluid; max |a| into ``accel_max[chunk]``."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        c = Centre()
        c.density = density_centre(P, S, i, ki)
        c.v = S.v[i]
        c.rho = P.rho0 + c.density.drho
        c.p = S.pressure[i]
        c.fluid = wp.where(ki == FLUID, 1, 0)
        acc = loop(P, S, N, i, c, Sums())
        R.drho_rate[i] = acc.rate
        R.interactions[i] = wp.int64(acc.count)
        if ki == FLUID:
            a = acc.accel + P.body_force
            R.accel[i] = a
            R.concentration_gradient[i] = acc.grad_c / P.rho0
            wp.atomic_max(accel_max, chunk, wp.length(a))
        else:
            R.accel[i] = vec3()

    return rates_morris


def record(ctx, accel_max):
    """The recorded (chunked) launch; ``accel_max``: the per-chunk slots of this evaluation's max |a|."""
    return ctx.launcher.record(
        build(ctx.config), ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, accel_max, offset, chunk],
        neighbours=True)
