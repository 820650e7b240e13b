"""The densities and pressures of the ``tvf`` scheme, set at each evaluation rather than
integrated: summation density for the fluid and the dummies' pressure from the fluid's (Adami,
Hu & Adams 2012).

* :func:`summation_density`: fluid rho_i = s sum_j m_j W_ij over every active j, i itself
  included, with s = ``P.summation_scale`` = 1 / (the sum on the initial square lattice), so
  that the initial state has rho = rho0 exactly; p_i from eq. 7.
* :func:`wall_state`: each dummy takes v = 2 v_wall - <v> (as ``wall_velocity.py``) and
  p = <p>, the Shepard averages over its fluid, entry and exit neighbours, and the density of
  that pressure (eq. 7 inverted). Adami et al.'s eq. 27 adds (g - a_w) . sum_f rho_f x_wf W_wf,
  the hydrostatic part of a body force balanced by a pressure gradient; here the body force
  stands for the mean pressure gradient and is balanced by viscosity, not by a pressure
  gradient, so the term is left out (PySPH's periodic_cylinders example sets gx = 0 in its
  wall condition for the same reason). A dummy with no such neighbour keeps v_wall and its
  density.
"""


import functools

import warp as wp

from ..kinds import FLUID, WALL
from . import common, eos


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    Params, Particles, Neighbours, Pair, Index = k.Params, k.Particles, k.Neighbours, k.Pair, k.Index
    W = k.W
    pressure_of = eos.build(scalar)
    density_of = eos.build_inverse(scalar)
    zero = scalar(0.0)

    @wp.func
    def mass_pair(P: Params, S: Particles, N: Neighbours, c: Index, nb: Pair, acc: scalar):
        return acc + S.mass[nb.j] * W(wp.sqrt(nb.r2), P)

    mass_loop = common.verlet_sum(config, mass_pair, Index, scalar)

    @common.kernel
    def summation_density(P: Params, S: Particles, N: Neighbours, offset: int):
        """Fluid: drho_i = s (m_i W(0) + sum_j m_j W_ij) - rho0, p_i from eq. 7. Reads positions
        and masses only, so it runs in place."""
        i = wp.tid() + offset
        if S.kind[i] != FLUID:
            return
        total = mass_loop(P, S, N, i, Index(i), S.mass[i] * W(zero, P))
        d = P.summation_scale * total - P.rho0
        S.drho[i] = d
        S.pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)

    @wp.struct
    class Averages:
        velocity: vec3  # sum_f W_if v_f
        pressure: scalar  # sum_f W_if p_f
        weight: scalar  # sum_f W_if

    @wp.func
    def average_pair(P: Params, S: Particles, N: Neighbours, c: Index, nb: Pair, acc: Averages):
        w = W(wp.sqrt(nb.r2), P)
        acc.velocity = acc.velocity + w * S.v[nb.j]
        acc.pressure = acc.pressure + w * S.pressure[nb.j]
        acc.weight = acc.weight + w
        return acc

    average_loop = common.verlet_sum(config, average_pair, Index, Averages, common.not_wall)

    @common.kernel
    def wall_state(P: Params, S: Particles, N: Neighbours, offset: int):
        """Dummies: v = 2 v_wall - <v>, p = <p>, drho from p (module docstring). Reads non-wall,
        writes wall particles only, so it runs in place."""
        i = wp.tid() + offset
        if S.kind[i] != WALL:
            return
        acc = average_loop(P, S, N, i, Index(i), Averages())
        if acc.weight > zero:
            S.v[i] = scalar(2.0) * S.wall_velocity[i] - acc.velocity / acc.weight
            p = acc.pressure / acc.weight
            S.pressure[i] = p
            S.drho[i] = density_of(p, P.rho0, P.bulk_modulus)
        else:
            S.v[i] = S.wall_velocity[i]

    return summation_density, wall_state


def record_summation(ctx):
    return ctx.launcher.record(build(ctx.config)[0], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset])


def record_wall_state(ctx):
    return ctx.launcher.record(build(ctx.config)[1], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset])
