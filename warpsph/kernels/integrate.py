"""Predictor-corrector time integration (Monaghan 1994) and the bookkeeping around it.

Per step n -> n+1 (see docs/physics.md):
  predictor  x* = x + dt/2 v,  v* = v + dt/2 a,  rho* = rho + dt/2 drho/dt   (saving x, v, rho)
  corrector  v' = v0 + dt/2 a*, rho' = rho0 + dt/2 drho*/dt, x' = x0 + dt/2 v'
             then v = 2v' - v0, rho = 2rho' - rho0, x = 2x' - x0,
             and, with shifting on, fluid x += -A h |v| dt grad C (``kernels/shifting.py``).
Fluid integrates x, v and rho; entry and exit particles move with their (externally set)
velocity and integrate rho; walls integrate rho only. dt is read from a one-element device
array (``dt_value[0]``) so that the host can change it without re-recording launches and a
CUDA graph of the step stays valid.
"""


import functools
from types import SimpleNamespace

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

from ..kinds import FLUID, INACTIVE, WALL
from . import dims, eos, shifting, structs


@functools.lru_cache(maxsize=None)
def build(precision: str):
    scalar = dims.SCALARS[precision]
    vec3 = wp.types.vector(3, scalar)
    Params = structs.param_struct(scalar)
    pressure_of = eos.build(scalar)
    shift_displacement = shifting.build_shift(scalar)
    half = scalar(0.5)
    two = scalar(2.0)

    @wp.kernel
    def predictor(
        kind: wp.array(dtype=wp.int32),
        accel: wp.array(dtype=vec3),
        drho_rate: wp.array(dtype=scalar),
        dt_value: wp.array(dtype=scalar),
        P: Params,
        offset: int,
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
        x_saved: wp.array(dtype=vec3),
        v_saved: wp.array(dtype=vec3),
        drho_saved: wp.array(dtype=scalar),
    ):
        i = wp.tid() + offset
        k = kind[i]
        if k == INACTIVE:
            return
        x_saved[i] = x[i]
        v_saved[i] = v[i]
        drho_saved[i] = drho[i]
        hdt = half * dt_value[0]
        if k != WALL:
            x[i] = x[i] + hdt * v[i]
        if k == FLUID:
            v[i] = v[i] + hdt * accel[i]
        d = drho[i] + hdt * drho_rate[i]
        drho[i] = d
        pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)

    @wp.kernel
    def corrector(
        kind: wp.array(dtype=wp.int32),
        accel: wp.array(dtype=vec3),
        drho_rate: wp.array(dtype=scalar),
        x_saved: wp.array(dtype=vec3),
        v_saved: wp.array(dtype=vec3),
        drho_saved: wp.array(dtype=scalar),
        x_at_build: wp.array(dtype=vec3),
        concentration_gradient: wp.array(dtype=vec3),
        dt_value: wp.array(dtype=scalar),
        P: Params,
        offset: int,
        chunk: int,
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
        displacement_max: wp.array(dtype=scalar),
        speed_max: wp.array(dtype=scalar),
    ):
        i = wp.tid() + offset
        k = kind[i]
        if k == INACTIVE:
            return
        dt = dt_value[0]
        hdt = half * dt
        if k == FLUID:
            v_half = v_saved[i] + hdt * accel[i]
            v[i] = two * v_half - v_saved[i]
            x_new = x_saved[i] + dt * v_half
            if P.shifting_coefficient > scalar(0.0):
                x_new = x_new + shift_displacement(concentration_gradient[i], wp.length(v[i]), dt,
                                                   P.shifting_coefficient, scalar(1.0) / P.inv_h, P.shift_max)
            x[i] = x_new
        elif k != WALL:
            x[i] = x_saved[i] + dt * v[i]
        d = drho_saved[i] + dt * drho_rate[i]
        drho[i] = d
        pressure[i] = pressure_of(d, P.rho0, P.bulk_modulus)
        if k != WALL:
            wp.atomic_max(displacement_max, chunk, wp.length(x[i] - x_at_build[i]))
            wp.atomic_max(speed_max, chunk, wp.length(v[i]))

    @wp.kernel
    def wrap_and_snapshot(
        kind: wp.array(dtype=wp.int32),
        P: Params,
        offset: int,
        x: wp.array(dtype=vec3),
        x_at_build: wp.array(dtype=vec3),
    ):
        """Wrap positions into the periodic box (when there is one) and remember them as the
        positions the neighbour grid is built from (the skin criterion measures from here)."""
        i = wp.tid() + offset
        if kind[i] == INACTIVE:
            return
        p = x[i]
        if P.period > scalar(0.0):
            s = (p[0] - P.x_min) / P.period
            p = vec3(p[0] - wp.floor(s) * P.period, p[1], p[2])
            # floor() can land exactly on x_min + L in rounding; keep [x_min, x_min + L)
            if p[0] >= P.x_min + P.period:
                p = vec3(p[0] - P.period, p[1], p[2])
            x[i] = p
        x_at_build[i] = p

    return SimpleNamespace(predictor=predictor, corrector=corrector, wrap_and_snapshot=wrap_and_snapshot)
