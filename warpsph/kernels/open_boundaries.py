"""Open boundaries: entry and exit particle layers (section 3.3.2 of the paper).

A port is a segment (origin p0, unit tangent, length) with a unit flow direction ``d``
normal to it (into the domain at an inlet, out of it at an outlet) and a layer depth
``depth = n_layers dx``. A point x has the port coordinates

    s = (x - p0) . d      (signed distance along the flow)
    t = (x - p0) . tangent (lateral position, in [0, length] on the segment)

Entry layers fill -depth <= s < 0 of an inlet, exit layers 0 <= s < depth of an outlet.

Kernels (host side: ``warpsph.boundaries``):

* :func:`set_layer_state` (before each rate evaluation): entry/exit velocities and densities,
  either prescribed (an inlet profile table over t, a prescribed pressure) or taken from the
  neighbouring fluid (a weighted linear fit over FLUID particles around the point one
  ``sample_depth`` inside the domain at the same lateral position: linear in t for the density
  and at outlets; at inlets linear in t and s and evaluated on the segment, s = 0; normal
  velocity component only, so a column of layer particles moves as one and stays a column).
* :func:`transitions` (after the corrector, one launch over all slots): ENTRY with s >= 0
  becomes FLUID and asks for a replacement; FLUID with s >= 0 at an outlet becomes EXIT;
  EXIT with s >= depth becomes INACTIVE (its slot is pushed on the free-slot stack); EXIT
  back at s < 0 becomes FLUID again. Crossed mass is accumulated per port.
* :func:`create_entries`: one thread per request pops a free slot and writes a new ENTRY
  particle ``depth`` behind its parent (same lateral position), copying its velocity,
  density, mass and prescribed velocity. An empty stack counts the deficit (the host raises
  CapacityError with the number of slots needed).

The transitions use ``wp.atomic_add`` on small counters; they are launched as one launch (not
chunked over host threads), so they are exact on the CPU (sequential) and on CUDA (atomics).
"""


import functools
from types import SimpleNamespace

import warp as wp

from ..kinds import ENTRY, EXIT, FLUID, INACTIVE, WALL
from . import passes

#: port kinds and modes (ints in the port arrays)
INLET = 0
OUTLET = 1
VELOCITY_PRESCRIBED = 0
VELOCITY_FROM_FLUID = 1
DENSITY_FROM_FLUID = 0
DENSITY_PRESCRIBED = 1

#: counters[0]: free-slot stack top; counters[1]: replacement requests this step;
#: counters[2]: creations that found no free slot (capacity deficit); counters[3]: removals (total);
#: counters[4]: creations (total)
N_COUNTERS = 5


@functools.lru_cache(maxsize=None)
def build(config: passes.KernelConfig):
    k = passes.build(config)
    scalar, vec3 = k.types.scalar, k.types.vec3
    Params, W = k.Params, k.W
    pressure_of = k.pressure_of
    zero = scalar(0.0)
    one = scalar(1.0)

    @wp.func
    def port_coords(x: vec3, origin: vec3, direction: vec3, tangent: vec3):
        d = x - origin
        return wp.dot(d, direction), wp.dot(d, tangent)

    @wp.func
    def find_port(
        x: vec3,
        want: int,
        s_lo: scalar,
        s_hi: scalar,
        n_ports: int,
        port_type: wp.array(dtype=wp.int32),
        origin: wp.array(dtype=vec3),
        direction: wp.array(dtype=vec3),
        tangent: wp.array(dtype=vec3),
        length: wp.array(dtype=scalar),
        depth: wp.array(dtype=scalar),
    ):
        """First port of type ``want`` whose lateral range holds x and with
        s_lo*depth <= s < s_hi*depth (-1 if none)."""
        for b in range(n_ports):
            if port_type[b] != want:
                continue
            s, t = port_coords(x, origin[b], direction[b], tangent[b])
            tol = scalar(1.0e-6) * length[b]
            if t < -tol or t > length[b] + tol:
                continue
            if s >= s_lo * depth[b] and s < s_hi * depth[b]:
                return b
        return -1

    @wp.kernel
    def set_layer_state(
        grid: wp.uint64,
        x: wp.array(dtype=vec3),
        kind: wp.array(dtype=wp.int32),
        P: Params,
        n_ports: int,
        port_type: wp.array(dtype=wp.int32),
        origin: wp.array(dtype=vec3),
        direction: wp.array(dtype=vec3),
        tangent: wp.array(dtype=vec3),
        length: wp.array(dtype=scalar),
        depth: wp.array(dtype=scalar),
        velocity_mode: wp.array(dtype=wp.int32),
        density_mode: wp.array(dtype=wp.int32),
        drho_value: wp.array(dtype=scalar),
        profile: wp.array(dtype=scalar),
        table_size: int,
        sample_depth: scalar,
        layer_dx: scalar,
        offset: int,
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
    ):
        """Velocity and density of entry and exit particles (reads FLUID, writes ENTRY/EXIT)."""
        i = wp.tid() + offset
        ki = kind[i]
        b = int(-1)
        inward = one
        if ki == ENTRY:
            b = find_port(x[i], INLET, scalar(-2.0), scalar(0.5), n_ports, port_type, origin, direction,
                          tangent, length, depth)
        elif ki == EXIT:
            b = find_port(x[i], OUTLET, scalar(-0.5), scalar(2.0), n_ports, port_type, origin, direction,
                          tangent, length, depth)
            inward = -one
        if b < 0:
            return
        d_b = direction[b]
        s, t = port_coords(x[i], origin[b], d_b, tangent[b])
        vmode = velocity_mode[b]
        dmode = density_mode[b]
        if vmode == VELOCITY_PRESCRIBED:
            # linear interpolation in the profile table: nodes at t_k = k length / (n - 1)
            u = wp.clamp(t / length[b], zero, one) * scalar(table_size - 1)
            k0 = wp.min(int(wp.floor(u)), table_size - 2)
            f = u - scalar(k0)
            base = b * table_size
            speed = (one - f) * profile[base + k0] + f * profile[base + k0 + 1]
            v[i] = speed * d_b
        if vmode == VELOCITY_FROM_FLUID or dmode == DENSITY_FROM_FLUID:
            # The neighbouring fluid layer at the same lateral position: a weighted linear fit
            # in the lateral coordinate of the FLUID particles near q (one sample depth inside
            # the domain), weights exp(-(ds/dx)^2 - (dt/(dx/2))^2). Exact for a linear profile
            # (also next to a wall, where it extrapolates from one side, and when the fluid rows
            # have drifted sideways); a kernel (Shepard) average would be biased low by
            # u'' <dt^2>/2 -- 2.5% at 10 across -- and one-sided next to walls.
            q = origin[b] + t * tangent[b] + (inward * sample_depth) * d_b
            tan_b = tangent[b]
            inv_dx = one / layer_dx
            s0 = zero
            s1 = zero
            s2 = zero
            rv0 = vec3()
            rv1 = vec3()
            rd0 = zero
            rd1 = zero
            a_s = zero
            a_ts = zero
            a_ss = zero
            rv2 = vec3()
            for j in wp.hash_grid_query(grid, q, P.query_radius):
                if kind[j] != FLUID:
                    continue
                dq = x[j] - q
                ds = wp.dot(dq, d_b) * inv_dx
                dt = wp.dot(dq, tan_b) * inv_dx
                if ds * ds + dt * dt > scalar(9.0):
                    continue
                w = wp.exp(-ds * ds - scalar(4.0) * dt * dt)
                s0 += w
                s1 += w * dt
                s2 += w * dt * dt
                rv0 += w * v[j]
                rv1 += (w * dt) * v[j]
                rd0 += w * drho[j]
                rd1 += w * dt * drho[j]
                a_s += w * ds
                a_ts += w * dt * ds
                a_ss += w * ds * ds
                rv2 += (w * ds) * v[j]
            if s0 > scalar(1.0e-12):
                det = s0 * s2 - s1 * s1
                v_fit = rv0 / s0
                d_fit = rd0 / s0
                if det > scalar(1.0e-6) * s0 * s0:
                    v_fit = (s2 * rv0 - s1 * rv1) / det
                    d_fit = (s2 * rd0 - s1 * rd1) / det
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
                if port_type[b] == INLET:
                    m00 = s2 * a_ss - a_ts * a_ts
                    m01 = s1 * a_ss - a_ts * a_s
                    m02 = s1 * a_ts - s2 * a_s
                    det3 = s0 * m00 - s1 * m01 + a_s * m02
                    if det3 > scalar(1.0e-6) * s0 * s0 * s0:
                        c0 = (m00 * rv0 - s1 * (a_ss * rv1 - a_ts * rv2) + a_s * (a_ts * rv1 - s2 * rv2)) / det3
                        c2 = (s0 * (s2 * rv2 - a_ts * rv1) - s1 * (s1 * rv2 - a_s * rv1) + m02 * rv0) / det3
                        v_fit = c0 - (sample_depth * inv_dx) * c2
                if vmode == VELOCITY_FROM_FLUID:
                    v[i] = wp.dot(v_fit, d_b) * d_b
                if dmode == DENSITY_FROM_FLUID:
                    drho[i] = d_fit
        if dmode == DENSITY_PRESCRIBED:
            drho[i] = drho_value[b]
        pressure[i] = pressure_of(drho[i], P.rho0, P.bulk_modulus)

    @wp.kernel
    def set_port_wall_density(
        grid: wp.uint64,
        x: wp.array(dtype=vec3),
        kind: wp.array(dtype=wp.int32),
        P: Params,
        n_ports: int,
        port_type: wp.array(dtype=wp.int32),
        origin: wp.array(dtype=vec3),
        direction: wp.array(dtype=vec3),
        tangent: wp.array(dtype=vec3),
        length: wp.array(dtype=scalar),
        depth: wp.array(dtype=scalar),
        all_walls: int,
        offset: int,
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
    ):
        """Density of wall dummies (all of them if ``all_walls``, else those alongside the
        layers): the Shepard average over their fluid, entry and exit neighbours (reads
        non-wall, writes wall) -- a zero-normal-gradient pressure, as Adami et al. (2012)
        extrapolate it (their body-force term vanishes for walls parallel to the force).

        Integrated by continuity, a dummy's density never relaxes: alongside the layers its sum
        is one-sided (nothing lies beyond their end) and along a developing flow it picks up
        du/dx, so the walls of an open channel drift by tens of percent and push on the fluid."""
        i = wp.tid() + offset
        if kind[i] != WALL:
            return
        found = all_walls
        for b in range(n_ports):
            s, t = port_coords(x[i], origin[b], direction[b], tangent[b])
            if t < -P.support or t > length[b] + P.support:
                continue
            if port_type[b] == INLET:
                if s < zero and s >= -depth[b] - P.support:
                    found = 1
            elif s >= zero and s < depth[b] + P.support:
                found = 1
        if found == 0:
            return
        support2 = P.support * P.support
        dsum = zero
        wsum = zero
        for j in wp.hash_grid_query(grid, x[i], P.query_radius):
            kj = kind[j]
            if kj == WALL or kj == INACTIVE:
                continue
            dq = x[i] - x[j]
            r2 = wp.dot(dq, dq)
            if r2 >= support2:
                continue
            w = W(wp.sqrt(r2), P.inv_h, P.kernel_norm)
            dsum += w * drho[j]
            wsum += w
        if wsum > zero:
            drho[i] = dsum / wsum
            pressure[i] = pressure_of(drho[i], P.rho0, P.bulk_modulus)

    @wp.kernel
    def transitions(
        x: wp.array(dtype=vec3),
        mass: wp.array(dtype=scalar),
        n_ports: int,
        port_type: wp.array(dtype=wp.int32),
        origin: wp.array(dtype=vec3),
        direction: wp.array(dtype=vec3),
        tangent: wp.array(dtype=vec3),
        length: wp.array(dtype=scalar),
        depth: wp.array(dtype=scalar),
        request_capacity: int,
        kind: wp.array(dtype=wp.int32),
        free_list: wp.array(dtype=wp.int32),
        counters: wp.array(dtype=wp.int32),
        request_parent: wp.array(dtype=wp.int32),
        request_port: wp.array(dtype=wp.int32),
        mass_crossed: wp.array(dtype=scalar),
    ):
        """Kind changes after a step; see the module docstring."""
        i = wp.tid()
        ki = kind[i]
        if ki == ENTRY:
            b = find_port(x[i], INLET, scalar(-2.0), scalar(1.0e6), n_ports, port_type, origin, direction,
                          tangent, length, depth)
            if b >= 0:
                s, t = port_coords(x[i], origin[b], direction[b], tangent[b])
                if s >= zero:
                    kind[i] = FLUID
                    wp.atomic_add(mass_crossed, b, mass[i])
                    r = wp.atomic_add(counters, 1, 1)
                    if r < request_capacity:
                        request_parent[r] = i
                        request_port[r] = b
                    else:
                        wp.atomic_add(counters, 2, 1)
        elif ki == FLUID:
            # only the strip just beyond the outlet (< 2 depths): fluid elsewhere in the lateral
            # range of the segment's line (other branches of an intersection) is not touched
            b = find_port(x[i], OUTLET, zero, scalar(2.0), n_ports, port_type, origin, direction,
                          tangent, length, depth)
            if b >= 0:
                kind[i] = EXIT
                wp.atomic_add(mass_crossed, b, mass[i])
        elif ki == EXIT:
            b = find_port(x[i], OUTLET, scalar(-1.0), scalar(1.0e6), n_ports, port_type, origin, direction,
                          tangent, length, depth)
            if b >= 0:
                s, t = port_coords(x[i], origin[b], direction[b], tangent[b])
                if s >= depth[b]:
                    kind[i] = INACTIVE
                    top = wp.atomic_add(counters, 0, 1)
                    free_list[top] = i
                    wp.atomic_add(counters, 3, 1)
                elif s < zero:
                    kind[i] = FLUID  # flowed back into the domain
                    wp.atomic_sub(mass_crossed, b, mass[i])

    @wp.kernel
    def create_entries(
        request_parent: wp.array(dtype=wp.int32),
        request_port: wp.array(dtype=wp.int32),
        direction: wp.array(dtype=vec3),
        depth: wp.array(dtype=scalar),
        P: Params,
        counters: wp.array(dtype=wp.int32),
        free_list: wp.array(dtype=wp.int32),
        kind: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
        x_saved: wp.array(dtype=vec3),
        v_saved: wp.array(dtype=vec3),
        drho_saved: wp.array(dtype=scalar),
        mass: wp.array(dtype=scalar),
        wall_velocity: wp.array(dtype=vec3),
    ):
        """A new ENTRY particle one layer-stack depth behind each parent that became FLUID."""
        r = wp.tid()
        if r >= counters[1]:
            return
        top = wp.atomic_sub(counters, 0, 1)
        if top <= 0:
            wp.atomic_add(counters, 2, 1)
            return
        slot = free_list[top - 1]
        parent = request_parent[r]
        b = request_port[r]
        p = x[parent] - depth[b] * direction[b]
        x[slot] = p
        x_saved[slot] = p
        v[slot] = v[parent]
        v_saved[slot] = v[parent]
        drho[slot] = drho[parent]
        drho_saved[slot] = drho[parent]
        pressure[slot] = pressure_of(drho[parent], P.rho0, P.bulk_modulus)
        mass[slot] = mass[parent]
        wall_velocity[slot] = wall_velocity[parent]
        kind[slot] = ENTRY
        wp.atomic_add(counters, 4, 1)

    return SimpleNamespace(
        set_layer_state=set_layer_state,
        set_port_wall_density=set_port_wall_density,
        transitions=transitions,
        create_entries=create_entries,
        port_coords=port_coords,
    )
