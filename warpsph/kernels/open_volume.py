"""Open boundaries after the corrector: the fluid's volume held to the domain's.

The particles of an open domain tile it: sum_i m_i / rho_i over the particles between the
port segments equals the domain's area (2D, per unit depth). The continuity equation (eq. 8)
keeps this only approximately: in a flow that is not parallel (a wavy fracture, a junction)
its discrete divergence is biased, and the fluid 'compresses' by about 1.6 % per second at
Re ~ 1 in a periodic wavelength of the eq. 17 fracture, with no particle gained
(docs/open_boundaries.md, "The outlet drain"). With pressure held at the ports, that phantom
compression is pushed out as an outflow exceeding the inflow. Here the densities of the fluid
are rescaled after each step by the ratio of the weighted volume to its value at attach, so
the density stays consistent with the particles in the domain, as a summation density would
be on average, while the local density field is the continuity equation's.

* :func:`weighted_volume` (one launch, not chunked: the fp64 atomic sum is then exact and
  reproducible on the CPU): sum of w_i m_i / rho_i over FLUID, ENTRY and EXIT particles, with
  w_i = clamp(1/2 - s_out / dx, 0, 1) for a particle within a port's layers or just inside it
  (s_out: its distance outward across the segment), 1 elsewhere. A particle's weight rises
  from 0 to 1 over the dx in which it crosses an inlet (and falls as it crosses an outlet),
  and the ramps of a row of particles dx apart sum to a constant, so the sum changes by the
  flow in minus the flow out, smoothly, not one particle at a time.
* :func:`scale_density`: rho_i <- rho_i f for FLUID particles (pressure updated).
"""


import functools

import warp as wp

from ..kinds import ENTRY, EXIT, FLUID
from . import common, eos, ports as ports_kernels
from .ports import INLET


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    scalar = k.scalar
    Params, Particles = k.Params, k.Particles
    Ports, _, port_coords, _ = ports_kernels.build(scalar)
    pressure_of = eos.build(scalar)
    zero = scalar(0.0)
    half = scalar(0.5)
    one = scalar(1.0)

    @wp.func
    def volume_weight(x: k.vec3, ports: Ports):
        """w of the module docstring: 1 inside the domain, 0 one half dx beyond a port."""
        w = one
        for b in range(ports.count):
            s, t = port_coords(x, ports, b)
            tol = scalar(1.0e-6) * ports.length[b]
            if t < -tol or t > ports.length[b] + tol:
                continue
            s_out = s
            if ports.kind[b] == INLET:
                s_out = -s
            if s_out > -ports.layer_dx and s_out < ports.depth[b] + ports.layer_dx:
                w = wp.min(w, wp.clamp(half - s_out / ports.layer_dx, zero, one))
        return w

    @common.kernel
    def weighted_volume(P: Params, S: Particles, ports: Ports, total: wp.array(dtype=wp.float64)):
        """total[0] += w_i m_i / rho_i over FLUID, ENTRY and EXIT particles."""
        i = wp.tid()
        ki = S.kind[i]
        if ki != FLUID and ki != ENTRY and ki != EXIT:
            return
        w = volume_weight(S.x[i], ports)
        if w > zero:
            wp.atomic_add(total, 0, wp.float64(w * S.mass[i] / (P.rho0 + S.drho[i])))

    @common.kernel
    def scale_density(P: Params, S: Particles, factor: wp.array(dtype=wp.float64), offset: int):
        """rho_i <- rho_i factor[0] for FLUID particles."""
        i = wp.tid() + offset
        if S.kind[i] != FLUID:
            return
        f = scalar(factor[0])
        d = S.drho[i] * f + P.rho0 * (f - one)
        S.drho[i] = d
        S.pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)

    return weighted_volume, scale_density


def record(ctx, ports, total, factor):
    """(measure, rescale): the weighted volume into ``total`` (zero it first), and the density
    rescale by ``factor[0]`` (chunked)."""
    weighted_volume, scale_density = build(ctx.config)
    measure = wp.launch(weighted_volume, ctx.capacity, inputs=[ctx.params, ctx.particles, ports, total],
                        device=ctx.device, record_cmd=True)
    rescale = ctx.launcher.record(scale_density, ctx.capacity,
                                  lambda offset, chunk: [ctx.params, ctx.particles, factor, offset])
    return measure, rescale
