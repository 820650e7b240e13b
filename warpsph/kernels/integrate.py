"""Predictor-corrector time integration (Monaghan 1994) and the bookkeeping around it.

Per step n -> n+1 (see docs/physics.md):
  predictor  x* = x + dt/2 v,  v* = v + dt/2 a,  rho* = rho + dt/2 drho/dt   (saving x, v, rho)
  corrector  v' = v0 + dt/2 a*, rho' = rho0 + dt/2 drho*/dt, x' = x0 + dt/2 v'
             then v = 2v' - v0, rho = 2rho' - rho0, x = 2x' - x0,
             and, with shifting on, fluid x += -A h |v| dt grad C (``kernels/shifting.py``;
             |v| the fluid's max speed T.flow_speed where P.shift_flow_speed, ``kernels/delta_plus.py``).
Fluid integrates x, v and rho; entry and exit particles move with their (externally set)
velocity and integrate rho; walls integrate rho only. dt is read from a one-element device
array (``StepControl.dt[0]``) so that the host can change it without re-recording launches and a
CUDA graph of the step stays valid.
"""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import common, eos, shifting


@functools.lru_cache(maxsize=None)
def build_correct(config: common.KernelConfig):
    """``correct(P, S, R, N, T, i, chunk)``: the corrector of particle i (a kernel that finishes
    the rates of the evaluation at * first calls it after them: ``kernels/rates_morris_pairs.py``)."""
    k = common.build(config)
    scalar = k.scalar
    Params, Particles, Neighbours, Rates, StepControl = k.Params, k.Particles, k.Neighbours, k.Rates, k.StepControl
    pressure_of = eos.build(scalar)
    shift_displacement = shifting.build_shift(scalar)
    half = scalar(0.5)
    two = scalar(2.0)

    @wp.func
    def correct(P: Params, S: Particles, R: Rates, N: Neighbours, T: StepControl, i: int, chunk: int):
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        dt = T.dt[0]
        hdt = half * dt
        if ki == FLUID:
            v_half = S.v_saved[i] + hdt * R.accel[i]
            S.v[i] = two * v_half - S.v_saved[i]
            x_new = S.x_saved[i] + dt * v_half
            if P.shifting_coefficient > scalar(0.0):
                speed = wp.length(S.v[i])
                if P.shift_flow_speed != 0:  # Sun et al. (2017): the flow's speed, not the particle's
                    speed = T.flow_speed[0]
                x_new = x_new + shift_displacement(R.concentration_gradient[i], speed, dt,
                                                   P.shifting_coefficient, scalar(1.0) / P.inv_h, P.shift_max)
            S.x[i] = x_new
        elif ki != WALL:
            S.x[i] = S.x_saved[i] + dt * S.v[i]
        d = S.drho_saved[i] + dt * R.drho_rate[i]
        S.drho[i] = d
        S.pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)
        if ki != WALL:
            wp.atomic_max(T.displacement_max, chunk, wp.length(S.x[i] - N.x_at_build[i]))
            wp.atomic_max(T.speed_max, chunk, wp.length(S.v[i]))

    return correct


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    Params, Particles, Neighbours, Rates, StepControl = k.Params, k.Particles, k.Neighbours, k.Rates, k.StepControl
    pressure_of = eos.build(scalar)
    half = scalar(0.5)
    periodic = len(config.periodic) > 0
    correct = build_correct(config)

    @common.kernel
    def predictor(P: Params, S: Particles, R: Rates, T: StepControl, offset: int):
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        S.x_saved[i] = S.x[i]
        S.v_saved[i] = S.v[i]
        S.drho_saved[i] = S.drho[i]
        hdt = half * T.dt[0]
        if ki != WALL:
            S.x[i] = S.x[i] + hdt * S.v[i]
        if ki == FLUID:
            S.v[i] = S.v[i] + hdt * R.accel[i]
        d = S.drho[i] + hdt * R.drho_rate[i]
        S.drho[i] = d
        S.pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)

    @common.kernel
    def corrector(P: Params, S: Particles, R: Rates, N: Neighbours, T: StepControl, offset: int, chunk: int):
        """The corrector; max displacement since the grid build and max |v| into slot ``chunk``
        of ``T.displacement_max`` and ``T.speed_max``."""
        correct(P, S, R, N, T, wp.tid() + offset, chunk)

    @wp.func
    def wrapped(x: scalar, lo: scalar, length: scalar):
        """x moved into [lo, lo + length) by whole periods (unchanged where length = 0)."""
        if length <= scalar(0.0):
            return x
        y = x - wp.floor((x - lo) / length) * length
        # floor() can land exactly on lo + L in rounding; keep [lo, lo + L)
        if y >= lo + length:
            y = y - length
        return y

    @common.kernel
    def wrap_and_snapshot(P: Params, S: Particles, N: Neighbours, offset: int):
        """Wrap positions into the periodic box (along its periodic axes) and remember them as
        the positions the neighbour grid is built from (the skin criterion measures from here)."""
        i = wp.tid() + offset
        if S.kind[i] == INACTIVE:
            return
        p = S.x[i]
        if periodic:
            lo, length = P.periodic_lo, P.period
            p = vec3(wrapped(p[0], lo[0], length[0]), wrapped(p[1], lo[1], length[1]), wrapped(p[2], lo[2], length[2]))
            S.x[i] = p
        N.x_at_build[i] = p

    return predictor, corrector, wrap_and_snapshot


def record_predictor(ctx):
    return ctx.launcher.record(build(ctx.config)[0], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.rates, ctx.control, offset])


def record_corrector(ctx):
    return ctx.launcher.record(
        build(ctx.config)[1], ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.rates, ctx.neighbours, ctx.control, offset, chunk])


def record_wrap(ctx):
    return ctx.launcher.record(build(ctx.config)[2], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset])
