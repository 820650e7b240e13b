"""Open-boundary ports on the device: the ``Ports`` and ``Slots`` structs and the port geometry.

A port is a segment (origin p0, unit tangent, length) with a unit flow direction ``d``
normal to it (into the domain at an inlet, out of it at an outlet) and a layer depth
``depth = n_layers dx``. A point x has the port coordinates

    s = (x - p0) . d      (signed distance along the flow)
    t = (x - p0) . tangent (lateral position, in [0, length] on the segment)

Entry layers fill -depth <= s < 0 of an inlet, exit layers 0 <= s < depth of an outlet.
The kernels that use them: ``open_layers.py`` (layer and wall states before each rate
evaluation) and ``open_transitions.py`` (kind changes and new entry particles after a step);
the host side is ``warpsph.boundaries``.
"""


import functools

import warp as wp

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
def build(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class Ports:
        count: int
        kind: wp.array(dtype=wp.int32)  # INLET | OUTLET
        origin: wp.array(dtype=vec3)  # p0 [m]
        direction: wp.array(dtype=vec3)  # unit flow direction d
        tangent: wp.array(dtype=vec3)  # unit (p1 - p0) / length
        length: wp.array(dtype=scalar)  # |p1 - p0| [m]
        depth: wp.array(dtype=scalar)  # layer depth [m]
        velocity_mode: wp.array(dtype=wp.int32)  # VELOCITY_PRESCRIBED | VELOCITY_FROM_FLUID
        density_mode: wp.array(dtype=wp.int32)  # DENSITY_FROM_FLUID | DENSITY_PRESCRIBED
        drho_value: wp.array(dtype=scalar)  # prescribed rho - rho0 [kg/m^3]
        profile: wp.array(dtype=scalar)  # (count * table_size,) inlet speeds at t_k = k length / (n - 1) [m/s]
        inflow_scale: wp.array(dtype=scalar)  # (1,): the inflow ramp's factor of the profile now (host-set)
        table_size: int
        sample_depth: scalar  # how far inside the domain from-fluid layers sample the fluid [m]
        layer_dx: scalar  # layer spacing [m]
        all_walls: int  # 1: every wall dummy takes the fluid's density; 0: those alongside the layers

    @wp.struct
    class Slots:
        free_list: wp.array(dtype=wp.int32)  # stack of INACTIVE slots, top at counters[0]
        counters: wp.array(dtype=wp.int32)  # see N_COUNTERS
        request_parent: wp.array(dtype=wp.int32)  # per replacement request: the particle that entered
        request_port: wp.array(dtype=wp.int32)  # ... and its inlet
        request_capacity: int
        mass_crossed: wp.array(dtype=scalar)  # per port: cumulative crossed mass [kg]

    @wp.func
    def port_coords(x: vec3, ports: Ports, b: int):
        """(s, t) of x for port b (see the module docstring)."""
        d = x - ports.origin[b]
        return wp.dot(d, ports.direction[b]), wp.dot(d, ports.tangent[b])

    @wp.func
    def find_port(x: vec3, want: int, s_lo: scalar, s_hi: scalar, ports: Ports):
        """First port of kind ``want`` whose lateral range holds x and with
        s_lo*depth <= s < s_hi*depth (-1 if none)."""
        for b in range(ports.count):
            if ports.kind[b] != want:
                continue
            s, t = port_coords(x, ports, b)
            tol = scalar(1.0e-6) * ports.length[b]
            if t < -tol or t > ports.length[b] + tol:
                continue
            if s >= s_lo * ports.depth[b] and s < s_hi * ports.depth[b]:
                return b
        return -1

    return Ports, Slots, port_coords, find_port
