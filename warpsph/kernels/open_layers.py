"""Open boundaries before each rate evaluation (section 3.3.2 of the paper): the velocity and
density of the entry and exit layers, and the density of the wall dummies beside them.

* :func:`set_layer_state`: entry/exit velocities and densities, either prescribed (an inlet
  profile table over t, a prescribed pressure) or taken from the neighbouring fluid (a
  weighted linear fit over FLUID particles around the point one ``sample_depth`` inside the
  domain at the same lateral position: linear in t for the density and at outlets; at inlets
  linear in t and s and evaluated on the segment, s = 0; normal velocity component only, so
  a column of layer particles moves as one and stays a column).
* :func:`set_port_wall_density`: wall dummies take the Shepard average of their non-wall
  neighbours' density.

Port coordinates (s, t) and the structs: ``kernels/ports.py``.
"""


import functools

import warp as wp

from ..kinds import ENTRY, EXIT, WALL
from . import common, eos, ports as ports_kernels
from .ports import DENSITY_FROM_FLUID, DENSITY_PRESCRIBED, INLET, OUTLET, VELOCITY_FROM_FLUID, VELOCITY_PRESCRIBED


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar, vec3 = k.scalar, k.vec3
    Params, Particles, Neighbours, Pair, Index = k.Params, k.Particles, k.Neighbours, k.Pair, k.Index
    Ports, _, port_coords, find_port = ports_kernels.build(scalar)
    pressure_of = eos.build(scalar)
    zero = scalar(0.0)
    one = scalar(1.0)

    @wp.struct
    class FitFrame:
        direction: vec3  # d of the port: ds = (x_j - q) . d / dx
        tangent: vec3  # dt = (x_j - q) . tangent / dx
        inv_dx: scalar

    @wp.struct
    class FitSums:
        """Weighted moments of the fit u = c0 + c1 dt (+ c2 ds at inlets), weights w."""
        s0: scalar  # sum w
        s1: scalar  # sum w dt
        s2: scalar  # sum w dt^2
        rv0: vec3  # sum w v
        rv1: vec3  # sum w dt v
        rd0: scalar  # sum w drho
        rd1: scalar  # sum w dt drho
        a_s: scalar  # sum w ds
        a_ts: scalar  # sum w dt ds
        a_ss: scalar  # sum w ds^2
        rv2: vec3  # sum w ds v

    @wp.func
    def fit_pair(P: Params, S: Particles, N: Neighbours, c: FitFrame, nb: Pair, acc: FitSums):
        """Weights exp(-(ds/dx)^2 - (dt/(dx/2))^2) over the fluid within 3 dx of q."""
        dq = -nb.x_ij  # x_j - q
        ds = wp.dot(dq, c.direction) * c.inv_dx
        dt = wp.dot(dq, c.tangent) * c.inv_dx
        if ds * ds + dt * dt > scalar(9.0):
            return acc
        j = nb.j
        w = wp.exp(-ds * ds - scalar(4.0) * dt * dt)
        acc.s0 = acc.s0 + w
        acc.s1 = acc.s1 + w * dt
        acc.s2 = acc.s2 + w * dt * dt
        acc.rv0 = acc.rv0 + w * S.v[j]
        acc.rv1 = acc.rv1 + (w * dt) * S.v[j]
        acc.rd0 = acc.rd0 + w * S.drho[j]
        acc.rd1 = acc.rd1 + w * dt * S.drho[j]
        acc.a_s = acc.a_s + w * ds
        acc.a_ts = acc.a_ts + w * dt * ds
        acc.a_ss = acc.a_ss + w * ds * ds
        acc.rv2 = acc.rv2 + (w * ds) * S.v[j]
        return acc

    fit_loop = common.grid_sum(config, fit_pair, FitFrame, FitSums, common.fluid_only, "query")

    @wp.func
    def solve_fit(f: FitSums, along_flow: int, ds_segment: scalar):
        """(velocity, drho) of the fit at q: the constant term of the fit linear in dt (the
        mean where the lateral spread is degenerate); with ``along_flow`` the velocity from
        the fit linear in dt and ds (a 3x3 solve by cofactors), taken at ds = ``ds_segment``."""
        det = f.s0 * f.s2 - f.s1 * f.s1
        v_fit = f.rv0 / f.s0
        d_fit = f.rd0 / f.s0
        if det > scalar(1.0e-6) * f.s0 * f.s0:
            v_fit = (f.s2 * f.rv0 - f.s1 * f.rv1) / det
            d_fit = (f.s2 * f.rd0 - f.s1 * f.rd1) / det
        if along_flow != 0:
            m00 = f.s2 * f.a_ss - f.a_ts * f.a_ts
            m01 = f.s1 * f.a_ss - f.a_ts * f.a_s
            m02 = f.s1 * f.a_ts - f.s2 * f.a_s
            det3 = f.s0 * m00 - f.s1 * m01 + f.a_s * m02
            if det3 > scalar(1.0e-6) * f.s0 * f.s0 * f.s0:
                c0 = (m00 * f.rv0 - f.s1 * (f.a_ss * f.rv1 - f.a_ts * f.rv2)
                      + f.a_s * (f.a_ts * f.rv1 - f.s2 * f.rv2)) / det3
                c2 = (f.s0 * (f.s2 * f.rv2 - f.a_ts * f.rv1) - f.s1 * (f.s1 * f.rv2 - f.a_s * f.rv1)
                      + m02 * f.rv0) / det3
                v_fit = c0 + ds_segment * c2
        return v_fit, d_fit

    @wp.func
    def profile_speed(ports: Ports, b: int, t: scalar):
        """The inlet table at lateral position t: linear between nodes t_k = k length / (n - 1),
        times the inflow ramp's factor."""
        n = ports.table_size
        u = wp.clamp(t / ports.length[b], zero, one) * scalar(n - 1)
        k0 = wp.min(int(wp.floor(u)), n - 2)
        f = u - scalar(k0)
        base = b * n
        return ((one - f) * ports.profile[base + k0] + f * ports.profile[base + k0 + 1]) * ports.inflow_scale[0]

    @common.kernel
    def set_layer_state(P: Params, S: Particles, N: Neighbours, ports: Ports, offset: int):
        """Velocity and density of entry and exit particles (reads FLUID, writes ENTRY/EXIT)."""
        i = wp.tid() + offset
        ki = S.kind[i]
        b = int(-1)
        inward = one
        if ki == ENTRY:
            b = find_port(S.x[i], INLET, scalar(-2.0), scalar(0.5), ports)
        elif ki == EXIT:
            b = find_port(S.x[i], OUTLET, scalar(-0.5), scalar(2.0), ports)
            inward = -one
        if b < 0:
            return
        d_b = ports.direction[b]
        s, t = port_coords(S.x[i], ports, b)
        vmode = ports.velocity_mode[b]
        dmode = ports.density_mode[b]
        if vmode == VELOCITY_PRESCRIBED:
            S.v[i] = profile_speed(ports, b, t) * d_b
        if vmode == VELOCITY_FROM_FLUID or dmode == DENSITY_FROM_FLUID:
            # A weighted linear fit in the lateral coordinate of the FLUID particles near q (one
            # sample depth inside the domain). Exact for a linear profile (also next to a wall,
            # where it extrapolates from one side, and when the fluid rows have drifted
            # sideways); a kernel (Shepard) average would be biased low by u'' <dt^2>/2 -- 2.5%
            # at 10 across -- and one-sided next to walls.
            q = ports.origin[b] + t * ports.tangent[b] + (inward * ports.sample_depth) * d_b
            frame = FitFrame(d_b, ports.tangent[b], one / ports.layer_dx)
            fit = fit_loop(P, S, N, q, frame, FitSums())
            if fit.s0 > scalar(1.0e-12):
                # Inlets: the velocity is fitted linearly along the flow too (u = c0 + c1 dt + c2 ds)
                # and taken on the segment (ds = -sample_depth/dx), not one sample depth inside.
                # Where the walls diverge behind the inlet (a fracture throat at the port), the
                # fluid one dx inside moves slower than at the throat (the section is wider); a
                # copy of that velocity fed the domain at a deficit (4% per pass at 8 across),
                # the deficit made a suction at the inlet and the inflow fell further -- at 10
                # across in the eq. 17 fracture it reversed. On the segment the fit carries the
                # velocity with which the fluid leaves the port. Exact for a linear field; it agrees
                # with the lateral-only fit where the flow does not change along d (straight channels).
                # Outlets keep the zero-gradient copy (fluid crossing them is converted whatever
                # the layer's speed; extrapolated there, the exit layers ran ahead of the fluid).
                v_fit, d_fit = solve_fit(fit, wp.where(ports.kind[b] == INLET, 1, 0),
                                         -(ports.sample_depth * frame.inv_dx))
                if vmode == VELOCITY_FROM_FLUID:
                    S.v[i] = wp.dot(v_fit, d_b) * d_b
                if dmode == DENSITY_FROM_FLUID:
                    S.drho[i] = d_fit
        if dmode == DENSITY_PRESCRIBED:
            S.drho[i] = ports.drho_value[b]
        S.pressure[i] = pressure_of(S.drho[i], P.rho0, P.bulk_modulus)

    Shepard, density_pair = common.shepard_pair(config, k.drho_of, scalar)
    density_loop = common.grid_sum(config, density_pair, Index, Shepard, common.not_wall)

    @wp.func
    def beside_layers(x: vec3, ports: Ports, reach: scalar):
        """Whether x lies within ``reach`` of a port's layers (laterally and along the flow)."""
        found = int(0)
        for b in range(ports.count):
            s, t = port_coords(x, ports, b)
            if t < -reach or t > ports.length[b] + reach:
                continue
            if ports.kind[b] == INLET:
                if s < zero and s >= -ports.depth[b] - reach:
                    found = 1
            elif s >= zero and s < ports.depth[b] + reach:
                found = 1
        return found

    @common.kernel
    def set_port_wall_density(P: Params, S: Particles, N: Neighbours, ports: Ports, offset: int):
        """Density of wall dummies (all of them if ``ports.all_walls``, else those alongside the
        layers): the Shepard average over their fluid, entry and exit neighbours (reads
        non-wall, writes wall) -- a zero-normal-gradient pressure, as Adami et al. (2012)
        extrapolate it (their body-force term vanishes for walls parallel to the force).

        Integrated by continuity, a dummy's density never relaxes: alongside the layers its sum
        is one-sided (nothing lies beyond their end) and along a developing flow it picks up
        du/dx, so the walls of an open channel drift by tens of percent and push on the fluid."""
        i = wp.tid() + offset
        if S.kind[i] != WALL:
            return
        if ports.all_walls == 0 and beside_layers(S.x[i], ports, P.support) == 0:
            return
        sums = density_loop(P, S, N, S.x[i], Index(i), Shepard())
        if sums.weight > zero:
            S.drho[i] = sums.total / sums.weight
            S.pressure[i] = pressure_of(S.drho[i], P.rho0, P.bulk_modulus)

    return set_layer_state, set_port_wall_density


def record_layer_state(ctx, ports):
    """The recorded (chunked) launch; ``ports``: the ``Ports`` struct of the runtime."""
    return ctx.launcher.record(build(ctx.config)[0], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ports, offset], neighbours=True)


def record_wall_density(ctx, ports):
    return ctx.launcher.record(build(ctx.config)[1], ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, ports, offset], neighbours=True)
