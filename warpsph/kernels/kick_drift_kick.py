"""Kick-drift-kick time integration with the transport velocity (Adami, Hu & Adams 2013,
eqs. 14-17; PySPH's TransportVelocityStep): one rate evaluation per step.

Per step n -> n+1, with a^n, a_b^n the rates of the last evaluation:
  kick_drift  v^{n+1/2} = v^n + dt/2 a^n,   v~ - v = dt/2 a_b^n,
              x^{n+1}   = x^n + dt (v^{n+1/2} + v~ - v)                       (fluid)
              x^{n+1}   = x^n + dt v                        (entry/exit; walls stay)
  [the evaluation at x^{n+1} with v^{n+1/2}: ``tvf_state`` then ``transport_velocity``]
  kick        v^{n+1}   = v^{n+1/2} + dt/2 a^{n+1}                             (fluid)
The evaluation sees the half-step velocity, as PySPH's does. ``kick_drift`` also reduces the
displacement since the grid build and max |v~| into ``StepControl`` as the corrector does.
"""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import common, transport_velocity


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar = k.scalar
    Params, Particles, Neighbours, Rates, StepControl = k.Params, k.Particles, k.Neighbours, k.Rates, k.StepControl
    Transport = transport_velocity.transport_struct(scalar)
    transport_offset = transport_velocity.build_pairs(scalar).transport_offset
    half = scalar(0.5)

    @common.kernel
    def kick_drift(P: Params, S: Particles, R: Rates, X: Transport, N: Neighbours, T: StepControl, offset: int,
                   chunk: int):
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE or ki == WALL:
            return
        dt = T.dt[0]
        if ki == FLUID:
            v_half = S.v[i] + (half * dt) * R.accel[i]
            S.v[i] = v_half
            d_v = transport_offset(X.accel[i], dt)
            X.offset[i] = d_v
            S.x[i] = S.x[i] + dt * (v_half + d_v)
            wp.atomic_max(T.speed_max, chunk, wp.length(v_half + d_v))
        else:
            S.x[i] = S.x[i] + dt * S.v[i]
            wp.atomic_max(T.speed_max, chunk, wp.length(S.v[i]))
        wp.atomic_max(T.displacement_max, chunk, wp.length(S.x[i] - N.x_at_build[i]))

    @common.kernel
    def kick(S: Particles, R: Rates, T: StepControl, offset: int):
        i = wp.tid() + offset
        if S.kind[i] == FLUID:
            S.v[i] = S.v[i] + (half * T.dt[0]) * R.accel[i]

    return kick_drift, kick


def record_kick_drift(ctx, transport):
    return ctx.launcher.record(
        build(ctx.config)[0], ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.rates, transport, ctx.neighbours, ctx.control, offset,
                               chunk])


def record_kick(ctx):
    return ctx.launcher.record(build(ctx.config)[1], ctx.capacity,
                               lambda offset, chunk: [ctx.particles, ctx.rates, ctx.control, offset])
