"""Transport-velocity formulation (Adami, Hu & Adams 2013, JCP 241:292): its pair terms and the
rate pass of the ``tvf`` scheme.

A weakly compressible fluid with zero background pressure (eq. 7) has nothing that keeps its
particles evenly spaced. Adami et al. add a constant background pressure p_b, but only to the
velocity the particles are advected with, never to the momentum of the fluid:

    a_b,i = -p_b sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad_i W_ij     (transport acceleration)
    v~_i  = v_i + dt/2 a_b,i,   dx_i/dt = v~_i                       (advection velocity)

On a uniform particle distribution a_b vanishes; where the particles crowd it pushes them
apart. Advecting with v~ instead of v leaves a momentum flux rho v (x) (v~ - v) unaccounted
for; Adami et al. put its divergence back into the momentum equation,

    dv_i/dt += sum_j m_j (A_i / rho_i^2 + A_j / rho_j^2) . grad_i W_ij,   A = rho v (x) (v~ - v),

over fluid neighbours, as PySPH's MomentumEquationArtificialStress. The pass here sums, for
fluid i, the pressure term, Morris et al.'s viscous term, the repulsive wall force, the body
force, a_b (over every active j) and the A term (``P.transport_stress`` times it); the
densities come from ``tvf_state.py`` (summation density, dummies' pressure from the fluid), so
no particle integrates continuity. Next to entry and exit layers a_b is ramped to zero as the
delta+ shift is (``rates_morris.build``'s ``port_ramp``). The time integration is
``kick_drift_kick.py``'s.
"""


import functools
from types import SimpleNamespace

import warp as wp

from ..kinds import ENTRY, EXIT, FLUID, INACTIVE, WALL
from . import common, momentum, viscosity, walls


@functools.lru_cache(maxsize=None)
def build_pairs(scalar):
    vec3 = wp.types.vector(3, scalar)
    half = scalar(0.5)

    @wp.func
    def background_pressure_pair(mass_j: scalar, background_pressure: scalar, rho_i: scalar, rho_j: scalar,
                                 grad_w: vec3):
        """-p_b (1/rho_i^2 + 1/rho_j^2) m_j grad_i W_ij [m/s^2]: one pair's part of a_b,i (m_j grad W
        first, as in ``momentum.pressure_pair``, so that no intermediate falls below float32's
        normal range)."""
        return -(background_pressure / (rho_i * rho_i) + background_pressure / (rho_j * rho_j)) * (mass_j * grad_w)

    @wp.func
    def transport_stress_pair(mass_j: scalar, rho_i: scalar, v_i: vec3, offset_i: vec3, rho_j: scalar, v_j: vec3,
                              offset_j: vec3, grad_w: vec3):
        """m_j (A_i / rho_i^2 + A_j / rho_j^2) . grad_i W_ij [m/s^2] with A = rho v (x) (v~ - v), so
        A . g = rho v ((v~ - v) . g); ``offset`` is v~ - v. One pair's part of div(A) / rho."""
        return mass_j * ((wp.dot(offset_i, grad_w) / rho_i) * v_i + (wp.dot(offset_j, grad_w) / rho_j) * v_j)

    @wp.func
    def transport_offset(transport_accel: vec3, dt: scalar):
        """v~ - v = dt/2 a_b [m/s] (Adami et al. 2013, eq. 15; PySPH's TransportVelocityStep)."""
        return (half * dt) * transport_accel

    return SimpleNamespace(background_pressure_pair=background_pressure_pair,
                           transport_stress_pair=transport_stress_pair, transport_offset=transport_offset)


@functools.lru_cache(maxsize=None)
def transport_struct(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class Transport:
        accel: wp.array(dtype=vec3)  # a_b of the last evaluation [m/s^2]
        offset: wp.array(dtype=vec3)  # v~ - v of the last drift [m/s]

    return Transport


def make_transport(ctx):
    """A Transport struct over fresh zeroed arrays of the solver's capacity."""
    k = common.build(ctx.config)
    t = transport_struct(k.scalar)()
    t.accel = wp.zeros(ctx.capacity, dtype=k.vec3, device=ctx.device)
    t.offset = wp.zeros(ctx.capacity, dtype=k.vec3, device=ctx.device)
    ctx.slot_arrays.extend([t.accel, t.offset])  # both carried to the next step
    return t


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    Transport = transport_struct(scalar)
    tvf = build_pairs(scalar)
    pressure_pair = momentum.build(scalar)
    morris_pair = viscosity.build(scalar, config.dim).morris_pair
    repulsion_pair = walls.build(scalar)
    one = scalar(1.0)

    @wp.struct
    class Centre:
        v: vec3
        rho: scalar
        p: scalar
        offset: vec3  # v~ - v of i
        offsets: wp.array(dtype=vec3)  # every particle's v~ - v (Transport.offset)

    @wp.struct
    class Sums:
        accel: vec3
        transport_accel: vec3
        count: int
        port_closeness: scalar  # max over entry/exit neighbours of 1 - r / support

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: Centre, nb: k.Pair, acc: Sums):
        j = nb.j
        grad = k.grad_W(nb.x_ij, nb.r2, P)
        m_j = S.mass[j]
        rho_j = P.rho0 + S.drho[j]
        v_j = S.v[j]
        acc.count = acc.count + 1
        acc.accel = acc.accel + pressure_pair(m_j, c.p, c.rho, S.pressure[j], rho_j, grad)
        acc.accel = acc.accel + morris_pair(m_j, P.mu, P.mu, c.rho, rho_j, nb.x_ij, nb.r2, P.eta2, grad, c.v - v_j)
        if nb.kind == WALL and nb.r2 < P.repulsion_cutoff * P.repulsion_cutoff:
            acc.accel = acc.accel + repulsion_pair(nb.x_ij, wp.sqrt(nb.r2), P.repulsion_strength, P.repulsion_cutoff)
        acc.transport_accel = acc.transport_accel + tvf.background_pressure_pair(m_j, P.background_pressure, c.rho,
                                                                                 rho_j, grad)
        if nb.kind == FLUID:
            acc.accel = acc.accel + P.transport_stress * tvf.transport_stress_pair(m_j, c.rho, c.v, c.offset, rho_j,
                                                                                   v_j, c.offsets[j], grad)
        elif nb.kind == ENTRY or nb.kind == EXIT:
            acc.port_closeness = wp.max(acc.port_closeness, one - wp.sqrt(nb.r2) / P.support)
        return acc

    loop = common.verlet_sum(config, pair, Centre, Sums)

    @common.kernel
    def rates_transport(P: k.Params, S: k.Particles, N: k.Neighbours, R: k.Rates, X: Transport,
                        accel_max: wp.array(dtype=scalar), offset: int, chunk: int):
        """Fluid: dv/dt (pressure, Morris viscosity, wall repulsion, body force, A term) into
        ``R.accel``, a_b into ``X.accel``, max |a| into ``accel_max[chunk]``; every other
        particle: zero rates (their densities are set, not integrated)."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        R.drho_rate[i] = scalar(0.0)
        if ki != FLUID:
            R.accel[i] = vec3()
            X.accel[i] = vec3()
            R.interactions[i] = wp.int64(0)
            return
        c = Centre()
        c.v = S.v[i]
        c.rho = P.rho0 + S.drho[i]
        c.p = S.pressure[i]
        c.offset = X.offset[i]
        c.offsets = X.offset
        acc = loop(P, S, N, i, c, Sums())
        a = acc.accel + P.body_force
        R.accel[i] = a
        X.accel[i] = (one - acc.port_closeness) * acc.transport_accel
        R.interactions[i] = wp.int64(acc.count)
        wp.atomic_max(accel_max, chunk, wp.length(a))

    return rates_transport


def record(ctx, transport, accel_max):
    """The recorded (chunked) launch; ``transport``: the scheme's Transport struct."""
    return ctx.launcher.record(
        build(ctx.config), ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.rates, transport, accel_max, offset,
                               chunk])
