"""The default scheme's rate pass: one loop for continuity (eq. 8, every particle) and, for
fluid, the momentum equation (eq. 9) with Morris et al. (1997)'s viscous term, the body force,
the repulsive wall force (eq. 12) and the particle-concentration gradient of the shifting
(both only need the state's velocities and pressures, so they share the loop).

The shifting gradient's pair term is a parameter of the build: Lind et al.'s grad C for the
default scheme, Sun et al.'s weighted one for delta+ (``kernels/delta_plus.py``), which also
ramps it down next to the open boundaries' layers (``port_ramp``) and drops its wall-normal
part next to walls (``wall_tangential``)."""


import functools
from types import SimpleNamespace

import warp as wp

from ..kinds import ENTRY, EXIT, FLUID, INACTIVE, WALL
from . import common, continuity, momentum, shifting, viscosity, walls


@functools.lru_cache(maxsize=None)
def lind_term(config: common.KernelConfig):
    """``term(P, x_ij, r2, m_j, grad) -> vec3``: Lind et al.'s m_j grad_i W_ij (``shifting.py``)."""
    k = common.build(config)
    concentration_gradient_pair = shifting.build(k.scalar)

    @wp.func
    def term(P: k.Params, x_ij: k.vec3, r2: k.scalar, m_j: k.scalar, grad: k.vec3):
        return concentration_gradient_pair(m_j, grad)

    return term


@functools.lru_cache(maxsize=None)
def build_ramps(config: common.KernelConfig, port_ramp: bool, wall_tangential: bool):
    """The ramps of :func:`build`'s shift, on a fluid particle's ``RampSum`` (both list kinds use them):

    * ``involves(kind_j) -> bool``: whether a neighbour of that kind adds to the sum;
    * ``add(P, kind_j, m_j, r2, grad, ramp) -> RampSum``: neighbour j's part (the closeness
      1 - r / support to entry/exit and to wall particles, maxima; the walls' direction, a sum
      of m_j grad_i W_ij);
    * ``apply(g, ramp) -> vec3``: the gradient with the ramps."""
    k = common.build(config)
    scalar, vec3, RampSum = k.scalar, k.vec3, k.RampSum
    one, two = scalar(1.0), scalar(2.0)

    @wp.func
    def involves(kind_j: int):
        if wp.static(port_ramp):
            if kind_j == ENTRY or kind_j == EXIT:
                return True
        if wp.static(wall_tangential):
            if kind_j == WALL:
                return True
        return False

    @wp.func
    def add(P: k.Params, kind_j: int, m_j: scalar, r2: scalar, grad: vec3, ramp: RampSum):
        if wp.static(port_ramp):
            if kind_j == ENTRY or kind_j == EXIT:
                ramp.port_closeness = wp.max(ramp.port_closeness, one - wp.sqrt(r2) / P.support)
        if wp.static(wall_tangential):
            if kind_j == WALL:
                ramp.wall_closeness = wp.max(ramp.wall_closeness, one - wp.sqrt(r2) / P.support)
                ramp.wall_direction = ramp.wall_direction + m_j * grad
        return ramp

    @wp.func
    def tangential_near_walls(g: vec3, wall_direction: vec3, wall_closeness: scalar):
        """g less min(1, 2 closeness) of its component along the wall normal."""
        length = wp.length(wall_direction)
        if length > scalar(0.0):
            n = wall_direction / length
            g = g - (wp.min(one, two * wall_closeness) * wp.dot(g, n)) * n
        return g

    @wp.func
    def apply(g: vec3, ramp: RampSum):
        if wp.static(wall_tangential):
            g = tangential_near_walls(g, ramp.wall_direction, ramp.wall_closeness)
        if wp.static(port_ramp):
            g = (one - ramp.port_closeness) * g
        return g

    return SimpleNamespace(involves=involves, add=add, apply=apply, any=port_ramp or wall_tangential)


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig, shift_term=None, port_ramp: bool = False, wall_tangential: bool = False):
    """The rate kernel; ``shift_term(P, x_ij, r2, m_j, grad) -> vec3`` is one pair's part of rho0 times
    the shifting gradient (None: :func:`lind_term`); with ``port_ramp`` the gradient of a fluid
    particle is scaled by min(1, r / support), r its distance to the nearest entry or exit
    particle, so that it vanishes at the layers and is whole one support away from them.

    With ``wall_tangential`` the gradient's component along the wall normal n is taken away by
    the fraction min(1, 2 (1 - r_w / support)), r_w the distance to the nearest wall particle:
    all of it within half a support of the dummies (the first row, r_w ~ dx, and most of the
    second), nothing one support away; n is the direction of sum_walls m_j grad_i W_ij."""
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    DensityCentre, density_centre, add_density_terms = continuity.build_terms(config)
    pressure_pair = momentum.build(scalar)
    morris_pair = viscosity.build(scalar, config.dim).morris_pair
    repulsion_pair = walls.build(scalar)
    shift_pair = lind_term(config) if shift_term is None else shift_term
    ramps = build_ramps(config, port_ramp, wall_tangential)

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
        ramp: k.RampSum  # the ramps' closeness and the walls' direction (build_ramps)

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: Centre, nb: k.Pair, acc: Sums):
        grad = k.grad_W(nb.x_ij, nb.r2, P)
        acc.rate = add_density_terms(P, S, c.density, nb, grad, acc.rate)
        acc.count = acc.count + 1
        if c.fluid != 0:
            j = nb.j
            m_j = S.mass[j]
            rho_j = P.rho0 + S.drho[j]
            acc.grad_c = acc.grad_c + shift_pair(P, nb.x_ij, nb.r2, m_j, grad)
            if wp.static(ramps.any):
                acc.ramp = ramps.add(P, nb.kind, m_j, nb.r2, grad, acc.ramp)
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
            g = acc.grad_c / P.rho0
            if wp.static(ramps.any):
                g = ramps.apply(g, acc.ramp)
            R.concentration_gradient[i] = g
            wp.atomic_max(accel_max, chunk, wp.length(a))
        else:
            R.accel[i] = vec3()

    return rates_morris


def record(ctx, accel_max, shift_term=None, port_ramp: bool = False, wall_tangential: bool = False):
    """The recorded (chunked) launch; ``accel_max``: the per-chunk slots of this evaluation's max |a|;
    the shift's term and ramps as :func:`build`'s."""
    return ctx.launcher.record(
        build(ctx.config, shift_term, port_ramp, wall_tangential), ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, accel_max, offset, chunk],
        neighbours=True)
