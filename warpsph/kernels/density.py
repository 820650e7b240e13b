"""Pressure from the equation of state (eq. 7), and the SPH density sum of the optional
density re-initialisation (``NumericsParams.density_reinit_every``)."""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE
from . import common, eos


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar = k.scalar
    Params, Particles, Neighbours, Rates, Pair, Index = k.Params, k.Particles, k.Neighbours, k.Rates, k.Pair, k.Index
    W = k.W
    pressure_of = eos.build(scalar)
    zero = scalar(0.0)

    @common.kernel
    def update_pressure(P: Params, S: Particles, offset: int):
        """p_i from the equation of state (eq. 7)."""
        i = wp.tid() + offset
        if S.kind[i] != INACTIVE:
            S.pressure[i] = pressure_of(S.drho[i], P.rho0, P.bulk_modulus)

    @wp.func
    def mass_pair(P: Params, S: Particles, N: Neighbours, c: Index, nb: Pair, acc: scalar):
        if nb.r2 == zero:
            return acc  # i itself: its term starts the sum (the Verlet loop skips r = 0 too)
        return acc + S.mass[nb.j] * W(wp.sqrt(nb.r2), P)

    if config.pair_lists == "full":
        neighbours = common.verlet_sum(config, mass_pair, Index, scalar)

        @wp.func
        def loop(P: Params, S: Particles, N: Neighbours, i: int, c: Index, acc: scalar):
            return neighbours(P, S, N, i, c, acc)

    else:
        # a half list lacks the lower slots and the walls: query the grid (valid until the
        # rebuild, as the lists are), in its order of neighbours
        neighbours = common.grid_sum(config, mass_pair, Index, scalar)

        @wp.func
        def loop(P: Params, S: Particles, N: Neighbours, i: int, c: Index, acc: scalar):
            return neighbours(P, S, N, S.x[i], c, acc)

    @common.kernel
    def summation_density(P: Params, S: Particles, N: Neighbours, R: Rates, offset: int):
        """``R.drho_rate`` (free after the corrector) = sum_j m_j W_ij - rho0 (j = i included,
        every active j) for fluid; the other kinds copy drho. Continuity only sees velocities,
        so where the particles thin out (or crowd) without a velocity divergence the SPH sum
        does, its density drifts from the particles' own."""
        i = wp.tid() + offset
        if S.kind[i] != FLUID:
            R.drho_rate[i] = S.drho[i]
            return
        total = loop(P, S, N, i, Index(i), S.mass[i] * W(zero, P))
        R.drho_rate[i] = total - P.rho0

    return update_pressure, summation_density


def record_pressure(ctx):
    return ctx.launcher.record(build(ctx.config)[0], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, offset])


def record_summation(ctx):
    return ctx.launcher.record(build(ctx.config)[1], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, offset],
                               neighbours=True)
