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


def record(ctx):
    """The recorded (chunked) launch over every slot; ``ctx``: the solver's context."""
    return ctx.launcher.record(build(ctx.config), ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset], neighbours=True)
