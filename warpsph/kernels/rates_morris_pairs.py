"""The default scheme's rate pass over half lists (``KernelConfig.pair_lists = "half"``): the
terms of ``kernels/rates_morris.py`` -- continuity (eq. 8) and its density diffusion, the
pressure and Morris viscous terms of the momentum equation (eq. 9), the repulsive wall force
(eq. 12) and the concentration gradient of the shifting -- evaluated once per pair and applied
to both particles.

With x_ji = -x_ij and grad_j W_ji = -grad_i W_ij (bitwise: rounding is symmetric under
negation), j's term is the pair function called with the roles swapped, the same number the
full-list pass computes in j's row; only the order in which a particle's terms are summed
differs (its own pairs in list order, after the pairs of the rows before it).

A launch chunk runs its rows in order on one thread: row i adds j's terms into chunk c's row
of ``PairSums`` (a plain add on the CPU), and its own sums into its slot at the end. The
finishing pass (:func:`finish_rates`: a kernel after the evaluation at n, the corrector's
first step after the one at *) adds the chunk rows in chunk order, the body force and
max |a|, and zeroes the rows for the next evaluation.

The shifting gradient's pair term and its ramps are the build's, as for ``rates_morris.build``:
Lind's grad C (the default scheme), or Sun et al.'s weighted one with the ramps next to the
port layers and walls (delta+). A ramp's closeness is a maximum over a particle's neighbours,
so it is the full-list pass's to the bit (the walls' direction, a sum, to its rounding); both
go into ``H.ramps``.

``fuse_walls``: a wall row first extrapolates its dummy velocity (``kernels/wall_velocity.py``)
-- its list holds every non-wall neighbour, and only its own row reads the dummy's velocity
(every pair of a wall with a fluid particle is the wall's) -- so the separate wall pass and its
launch go.
"""


import functools

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import common, continuity, integrate, momentum, rates_morris, viscosity, walls
from . import wall_velocity as wall_velocity_kernels


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig, fuse_walls: bool, shift_term=None, port_ramp: bool = False,
          wall_tangential: bool = False):
    """The pair pass; ``shift_term``, ``port_ramp``, ``wall_tangential``: as ``rates_morris.build``'s."""
    if config.pair_lists != "half":
        raise ValueError(f"rates_morris_pairs needs half lists, not {config.pair_lists!r}")
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    PairSum, PairSums = k.PairSum, k.PairSums
    density_rate_pair, density_diffusion_pair, continuity_velocity = continuity.build(scalar)
    pressure_pair = momentum.build(scalar)
    morris_pair = viscosity.build(scalar, config.dim).morris_pair
    repulsion_pair = walls.build(scalar)
    shift_pair = rates_morris.lind_term(config) if shift_term is None else shift_term
    ramps = rates_morris.build_ramps(config, port_ramp, wall_tangential)
    extrapolated = wall_velocity_kernels.build_extrapolation(config)

    @wp.struct
    class Centre:
        H: PairSums
        chunk: int
        index: int
        kind: int
        fluid: int
        diffuse: int  # 1: fluid with density diffusion on
        mass: scalar
        v: vec3
        v_continuity: vec3  # the velocity in eq. 8 (a dummy's prescribed one)
        drho: scalar
        rho: scalar
        p: scalar

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: Centre, nb: k.Pair, acc: PairSum):
        j = nb.j
        kj = nb.kind
        grad = k.grad_W(nb.x_ij, nb.r2, P)  # grad_i W_ij; grad_j W_ji = -grad
        m_j = S.mass[j]
        drho_j = S.drho[j]
        rho_j = P.rho0 + drho_j
        fluid_j = kj == FLUID
        v_c = c.v_continuity - continuity_velocity(kj, j, S.v[j], S.wall_velocity)
        rate_i = density_rate_pair(m_j, v_c, grad)
        rate_j = density_rate_pair(c.mass, -v_c, -grad)
        if c.diffuse != 0 and fluid_j:
            rate_i = rate_i + density_diffusion_pair(P.density_diffusion, c.drho, drho_j, m_j / rho_j, nb.x_ij,
                                                     nb.r2, grad)
            rate_j = rate_j + density_diffusion_pair(P.density_diffusion, drho_j, c.drho, c.mass / c.rho, -nb.x_ij,
                                                     nb.r2, -grad)
        acc.drho_rate = acc.drho_rate + rate_i
        acc.interactions = acc.interactions + 1
        t = c.H.sums[c.chunk, j]
        t.drho_rate = t.drho_rate + rate_j
        t.interactions = t.interactions + 1
        if c.fluid != 0 or fluid_j:
            v_ij = c.v - S.v[j]
            p_j = S.pressure[j]
            if c.fluid != 0:
                acc.concentration_gradient = acc.concentration_gradient + shift_pair(P, nb.x_ij, nb.r2, m_j, grad)
                if wp.static(ramps.any):
                    if ramps.involves(kj):
                        c.H.ramps[c.chunk, c.index] = ramps.add(P, kj, m_j, nb.r2, grad, c.H.ramps[c.chunk, c.index])
                acc.accel = acc.accel + pressure_pair(m_j, c.p, c.rho, p_j, rho_j, grad)
                acc.accel = acc.accel + morris_pair(m_j, P.mu, P.mu, c.rho, rho_j, nb.x_ij, nb.r2, P.eta2, grad,
                                                    v_ij)
                if kj == WALL and nb.r2 < P.repulsion_cutoff * P.repulsion_cutoff:
                    acc.accel = acc.accel + repulsion_pair(nb.x_ij, wp.sqrt(nb.r2), P.repulsion_strength,
                                                           P.repulsion_cutoff)
            if fluid_j:
                t.concentration_gradient = t.concentration_gradient + shift_pair(P, -nb.x_ij, nb.r2, c.mass, -grad)
                if wp.static(ramps.any):
                    if ramps.involves(c.kind):
                        c.H.ramps[c.chunk, j] = ramps.add(P, c.kind, c.mass, nb.r2, -grad, c.H.ramps[c.chunk, j])
                a_j = pressure_pair(c.mass, p_j, rho_j, c.p, c.rho, -grad)
                a_j = a_j + morris_pair(c.mass, P.mu, P.mu, rho_j, c.rho, -nb.x_ij, nb.r2, P.eta2, -grad, -v_ij)
                if c.kind == WALL and nb.r2 < P.repulsion_cutoff * P.repulsion_cutoff:
                    a_j = a_j + repulsion_pair(-nb.x_ij, wp.sqrt(nb.r2), P.repulsion_strength, P.repulsion_cutoff)
                t.accel = t.accel + a_j
        c.H.sums[c.chunk, j] = t
        return acc

    loop = common.verlet_own_sum(config, pair, Centre, PairSum)

    @common.kernel
    def rates_morris_pairs(P: k.Params, S: k.Particles, N: k.Neighbours, H: PairSums, offset: int, chunk: int):
        """Row i's pairs into ``H.sums[chunk]`` (both particles' terms); with ``fuse_walls``,
        a wall row's dummy velocity first."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        if fuse_walls and ki == WALL:
            S.v[i] = extrapolated(P, S, N, i)
        c = Centre()
        c.H = H
        c.chunk = chunk
        c.index = i
        c.kind = ki
        c.fluid = wp.where(ki == FLUID, 1, 0)
        c.diffuse = wp.where(ki == FLUID and P.density_diffusion > scalar(0.0), 1, 0)
        c.mass = S.mass[i]
        c.v = S.v[i]
        c.v_continuity = continuity_velocity(ki, i, c.v, S.wall_velocity)
        c.drho = S.drho[i]
        c.rho = P.rho0 + c.drho
        c.p = S.pressure[i]
        acc = loop(P, S, N, i, c, PairSum())
        t = H.sums[chunk, i]
        t.accel = t.accel + acc.accel
        t.concentration_gradient = t.concentration_gradient + acc.concentration_gradient
        t.drho_rate = t.drho_rate + acc.drho_rate
        t.interactions = t.interactions + acc.interactions
        H.sums[chunk, i] = t

    return rates_morris_pairs


@functools.lru_cache(maxsize=None)
def build_finish(config: common.KernelConfig, port_ramp: bool = False, wall_tangential: bool = False):
    """(finish_rates kernel, corrector that finishes the rates first); the ramps as :func:`build`'s."""
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    PairSum, PairSums, Rates, RampSum = k.PairSum, k.PairSums, k.Rates, k.RampSum
    correct = integrate.build_correct(config)
    ramps = rates_morris.build_ramps(config, port_ramp, wall_tangential)

    @wp.func
    def ramped_gradient(H: PairSums, g: vec3, i: int):
        """g with the ramps of the chunk rows' sums (zeroed): maxima of the closeness, the sum of
        the walls' direction."""
        total = RampSum()
        for c in range(H.ramps.shape[0]):
            t = H.ramps[c, i]
            total.port_closeness = wp.max(total.port_closeness, t.port_closeness)
            total.wall_closeness = wp.max(total.wall_closeness, t.wall_closeness)
            total.wall_direction = total.wall_direction + t.wall_direction
            H.ramps[c, i] = RampSum()
        return ramps.apply(g, total)

    @wp.func
    def finish(P: k.Params, S: k.Particles, H: PairSums, R: Rates, accel_max: wp.array(dtype=scalar), i: int,
               chunk: int):
        """The rates of particle i from the chunk rows (in chunk order), which are zeroed."""
        ki = S.kind[i]
        if ki == INACTIVE:
            return
        total = PairSum()
        for c in range(H.sums.shape[0]):
            t = H.sums[c, i]
            total.accel = total.accel + t.accel
            total.concentration_gradient = total.concentration_gradient + t.concentration_gradient
            total.drho_rate = total.drho_rate + t.drho_rate
            total.interactions = total.interactions + t.interactions
            H.sums[c, i] = PairSum()
        R.drho_rate[i] = total.drho_rate
        R.interactions[i] = wp.int64(total.interactions)
        if ki == FLUID:
            a = total.accel + P.body_force
            R.accel[i] = a
            g = total.concentration_gradient / P.rho0
            if wp.static(ramps.any):
                g = ramped_gradient(H, g, i)
            R.concentration_gradient[i] = g
            wp.atomic_max(accel_max, chunk, wp.length(a))
        else:
            R.accel[i] = vec3()

    @common.kernel
    def finish_rates(P: k.Params, S: k.Particles, H: PairSums, R: Rates, accel_max: wp.array(dtype=scalar),
                     offset: int, chunk: int):
        """The rates (``R``) and max |a| into ``accel_max[chunk]`` from the chunk rows."""
        finish(P, S, H, R, accel_max, wp.tid() + offset, chunk)

    @common.kernel
    def finish_and_correct(P: k.Params, S: k.Particles, H: PairSums, R: Rates, N: k.Neighbours,
                           T: k.StepControl, accel_max: wp.array(dtype=scalar), offset: int, chunk: int):
        """The rates at * as :func:`finish_rates`, then the corrector (``kernels/integrate.py``)."""
        i = wp.tid() + offset
        finish(P, S, H, R, accel_max, i, chunk)
        correct(P, S, R, N, T, i, chunk)

    return finish_rates, finish_and_correct


def record(ctx, fuse_walls: bool, shift_term=None, port_ramp: bool = False, wall_tangential: bool = False):
    """The recorded (chunked) pair pass; ``fuse_walls``: extrapolate the dummy velocities in it;
    the shift's term and ramps as :func:`build`'s."""
    return ctx.launcher.record(
        build(ctx.config, fuse_walls, shift_term, port_ramp, wall_tangential), ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ctx.pair_sums, offset, chunk],
        neighbours=True)


def record_finish(ctx, accel_max, port_ramp: bool = False, wall_tangential: bool = False):
    """The pass that finishes the rates; ``accel_max``: this evaluation's per-chunk max |a| slots."""
    return ctx.launcher.record(
        build_finish(ctx.config, port_ramp, wall_tangential)[0], ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.pair_sums, ctx.rates, accel_max, offset, chunk])


def record_finish_and_correct(ctx, accel_max, port_ramp: bool = False, wall_tangential: bool = False):
    """The corrector, finishing the rates of the evaluation at * first."""
    return ctx.launcher.record(
        build_finish(ctx.config, port_ramp, wall_tangential)[1], ctx.capacity,
        lambda offset, chunk: [ctx.params, ctx.particles, ctx.pair_sums, ctx.rates, ctx.neighbours, ctx.control,
                               accel_max, offset, chunk])
