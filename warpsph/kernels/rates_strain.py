"""The paper's viscous term as two passes: eq. 10's strain rate (with continuity, eq. 8, and the
shifting's concentration gradient in the same loop) for every particle, then the momentum
equation (eq. 9), which needs the neighbours' strain rates eps_j."""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import common, continuity, momentum, shifting, viscosity, walls


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3, matd = k.scalar, k.vec3, k.matd
    DensityCentre, density_centre, add_density_terms = continuity.build_terms(config)
    pressure_pair = momentum.build(scalar)
    visc = viscosity.build(scalar, config.dim)
    repulsion_pair = walls.build(scalar)
    concentration_gradient_pair = shifting.build(scalar)

    @wp.struct
    class StrainCentre:
        density: DensityCentre
        v: vec3

    @wp.struct
    class StrainSums:
        rate: scalar
        strain: matd
        grad_c: vec3
        count: int

    @wp.func
    def strain_pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: StrainCentre, nb: k.Pair, acc: StrainSums):
        grad = k.grad_W(nb.x_ij, nb.r2, P)
        j = nb.j
        m_j = S.mass[j]
        acc.rate = add_density_terms(P, S, c.density, nb, grad, acc.rate)
        acc.strain = acc.strain + visc.strain_pair(m_j / (P.rho0 + S.drho[j]), -(c.v - S.v[j]), grad)
        acc.grad_c = acc.grad_c + concentration_gradient_pair(m_j, grad)
        acc.count = acc.count + 1
        return acc

    strain_loop = common.verlet_sum(config, strain_pair, StrainCentre, StrainSums)

    @common.kernel
    def strain_and_density_rate(P: k.Params, S: k.Particles, N: k.Neighbours, R: k.Rates, offset: int):
        """Continuity (eq. 8), the strain rate (eq. 10) and the concentration gradient (for
        shifting) for every particle, one loop."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        acc = strain_loop(P, S, N, i, StrainCentre(density_centre(P, S, i, ki), S.v[i]), StrainSums())
        R.drho_rate[i] = acc.rate
        S.strain[i] = acc.strain
        R.concentration_gradient[i] = acc.grad_c / P.rho0
        R.interactions[i] = wp.int64(acc.count)

    @wp.struct
    class MomentumCentre:
        rho: scalar
        p: scalar
        strain: matd

    @wp.func
    def momentum_pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: MomentumCentre, nb: k.Pair, acc: vec3):
        grad = k.grad_W(nb.x_ij, nb.r2, P)
        j = nb.j
        m_j = S.mass[j]
        rho_j = P.rho0 + S.drho[j]
        a = acc + pressure_pair(m_j, c.p, c.rho, S.pressure[j], rho_j, grad)
        a = a + visc.strain_stress_pair(m_j, P.mu, c.strain, c.rho, P.mu, S.strain[j], rho_j, grad)
        if nb.kind == WALL and nb.r2 < P.repulsion_cutoff * P.repulsion_cutoff:
            a = a + repulsion_pair(nb.x_ij, wp.sqrt(nb.r2), P.repulsion_strength, P.repulsion_cutoff)
        return a

    momentum_loop = common.verlet_sum(config, momentum_pair, MomentumCentre, vec3)

    @common.kernel
    def momentum_strain(P: k.Params, S: k.Particles, N: k.Neighbours, R: k.Rates, accel_max: wp.array(dtype=scalar),
                        offset: int, chunk: int):
        """Momentum (eq. 9) for fluid with the paper's strain-rate viscous term; max |a| into
        ``accel_max[chunk]``."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki != FLUID:
            if ki != INACTIVE:
                R.accel[i] = vec3()
            return
        c = MomentumCentre(P.rho0 + S.drho[i], S.pressure[i], S.strain[i])
        a = momentum_loop(P, S, N, i, c, vec3()) + P.body_force
        R.accel[i] = a
        wp.atomic_max(accel_max, chunk, wp.length(a))

    return strain_and_density_rate, momentum_strain


def record(ctx, accel_max):
    """The two recorded (chunked) launches, in order; ``accel_max``: the per-chunk slots of
    this evaluation's max |a|."""
    strain, momentum_pass = build(ctx.config)
    return [
        ctx.launcher.record(strain, ctx.capacity,
                            lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, offset],
                            neighbours=True),
        ctx.launcher.record(momentum_pass, ctx.capacity,
                            lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, accel_max,
                                                   offset, chunk], neighbours=True),
    ]
