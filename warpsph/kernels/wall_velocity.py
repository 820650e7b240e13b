"""Dummy velocities extrapolated from the fluid (Adami, Hu & Adams 2012): the no-slip wall
model of the default scheme (the paper's keeps the prescribed velocities)."""


import functools

import warp as wp

from ..kinds import WALL
from . import common


@functools.lru_cache(maxsize=None)
def build_extrapolation(config: common.KernelConfig):
    """``extrapolated(P, S, N, i) -> v``: wall i's extrapolated velocity from the velocities its
    list holds. Full and half lists both hold every fluid, entry and exit neighbour of a wall
    (``common.owns_pair``), so either gives the same sum in the same order; a half-list rate
    pass calls this for its wall rows (``kernels/rates_morris_pairs.py``)."""
    k = common.build(config)
    Shepard, pair = common.shepard_pair(config, k.velocity_of, k.vec3)
    loop = common.verlet_own_sum(config, pair, k.Index, Shepard, common.not_wall)

    @wp.func
    def extrapolated(P: k.Params, S: k.Particles, N: k.Neighbours, i: int):
        """2 v_wall,i - sum_f v_f W_if / sum_f W_if over i's fluid, entry and exit neighbours f
        (v_wall,i without any)."""
        acc = loop(P, S, N, i, k.Index(i), Shepard())
        if acc.weight > k.scalar(0.0):
            return k.scalar(2.0) * S.wall_velocity[i] - acc.total / acc.weight
        return S.wall_velocity[i]

    return extrapolated


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    extrapolated = build_extrapolation(config)

    @common.kernel
    def extrapolate_wall_velocity(P: k.Params, S: k.Particles, N: k.Neighbours, offset: int):
        """v_i = 2 v_wall,i - sum_f v_f W_if / sum_f W_if for wall particles i, over their
        fluid, entry and exit neighbours f (v_wall,i without any).

        Reads only non-wall velocities and writes only wall velocities, so it can run in place.
        """
        i = wp.tid() + offset
        if S.kind[i] != WALL:
            return
        S.v[i] = extrapolated(P, S, N, i)

    return extrapolate_wall_velocity


def _record(ctx, kernel):
    """The recorded (chunked) launch of a wall-velocity ``kernel`` over every slot (the argument
    order of both models' kernels); ``ctx``: the solver's context."""
    return ctx.launcher.record(kernel, ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset], neighbours=True)


def record(ctx):
    """The recorded launch of the "extrapolated" (Adami) model."""
    return _record(ctx, build(ctx.config))


@functools.lru_cache(maxsize=None)
def build_second_order_extrapolation(config: common.KernelConfig):
    """``second_order(P, S, N, i) -> v``: wall i's velocity continued through its wall to second
    order, from the fluid it sees and its offset s_i to the wall (``Particles.wall_offset``).

    Near a fixed flat no-slip wall u = v_w + gamma y + beta y^2 along the normal n (y: distance
    from the wall into the fluid), and on the wall the momentum equation leaves
    d^2u/dn^2 = -g_t / nu (the tangential body force; the pressure gradient is not included),
    so beta = -g_t / (2 nu) is known. Fitting gamma to i's Shepard moments of the fluid,
    <u> - v_w = gamma <y> + beta <y^2> (weights W_if), and evaluating at y = -d:

        v_i = v_w - (d / <y>) (<u> - v_w) + beta d (<y^2> / <y> + d),   d = |s_i|.

    This is exact for that parabola, where Adami et al.'s 2 v_w - <u> (:func:`build_extrapolation`)
    leaves the fluid sliding by ~0.2 g dx^2 / nu (docs/physics.md, the square duct). A dummy
    without an offset (s_i = 0, e.g. the edge blocks beyond two walls) keeps Adami's value."""
    k = common.build(config)
    adami = build_extrapolation(config)
    scalar, vec3 = k.scalar, k.vec3

    @wp.struct
    class Wall:
        normal: vec3  # unit normal of i's wall, into the fluid
        depth: scalar  # d: i's distance behind the wall [m]

    @wp.struct
    class Moments:
        velocity: vec3  # sum_f W_if v_f
        y: scalar  # sum_f W_if y_f
        y2: scalar  # sum_f W_if y_f^2
        weight: scalar  # sum_f W_if

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: Wall, nb: k.Pair, acc: Moments):
        w = k.W(wp.sqrt(nb.r2), P)
        y = -wp.dot(nb.x_ij, c.normal) - c.depth  # x_f - x_i along n, less the depth
        acc.velocity = acc.velocity + w * k.velocity_of(S, nb.j)
        acc.y = acc.y + w * y
        acc.y2 = acc.y2 + w * y * y
        acc.weight = acc.weight + w
        return acc

    loop = common.verlet_own_sum(config, pair, Wall, Moments, common.not_wall)

    @wp.func
    def second_order(P: k.Params, S: k.Particles, N: k.Neighbours, i: int):
        s = S.wall_offset[i]
        d = wp.length(s)
        if d == scalar(0.0):
            return adami(P, S, N, i)
        c = Wall()
        c.normal = s / d
        c.depth = d
        acc = loop(P, S, N, i, c, Moments())
        v_w = S.wall_velocity[i]
        if acc.weight <= scalar(0.0) or acc.y <= scalar(0.0):
            return v_w
        y_mean = acc.y / acc.weight
        g = P.body_force
        beta = (wp.dot(g, c.normal) * c.normal - g) * (P.rho0 / (scalar(2.0) * P.mu))
        return (v_w - (d / y_mean) * (acc.velocity / acc.weight - v_w)
                + beta * (d * (acc.y2 / acc.y + d)))

    return second_order


@functools.lru_cache(maxsize=None)
def build_second_order(config: common.KernelConfig):
    k = common.build(config)
    second_order = build_second_order_extrapolation(config)

    @common.kernel
    def second_order_wall_velocity(P: k.Params, S: k.Particles, N: k.Neighbours, offset: int):
        """v_i of wall particles i continued to second order through their wall
        (:func:`build_second_order_extrapolation`); reads non-wall velocities only."""
        i = wp.tid() + offset
        if S.kind[i] != WALL:
            return
        S.v[i] = second_order(P, S, N, i)

    return second_order_wall_velocity


def record_second_order(ctx):
    """The recorded launch of the "second_order" model."""
    return _record(ctx, build_second_order(ctx.config))
