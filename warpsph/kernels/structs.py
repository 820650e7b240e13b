"""The ``wp.struct``s every kernel takes instead of loose arrays.

* ``Params`` (``P`` in the kernels): the run's parameters, filled once by
  `warpsph.resolved.ResolvedParams.to_warp` from the frozen parameter dataclasses; all SI.
* ``Particles`` (``S``): the particle arrays, one slot per particle -- the state that the
  step evolves and the static per-slot data (mass, prescribed wall velocity) beside it.
* ``Neighbours`` (``N``): the hash grid, the Verlet lists built from it and the positions
  they were built from.
* ``Rates`` (``R``): what one rate evaluation writes and the integrator reads.
* ``PairSums`` (``H``): with half lists, the rate sums per chunk of the launch (each pair is
  added to both of its particles, and a particle's pairs can lie in several chunks): chunk c
  adds into row c only, so no two threads write one element; the pass that finishes the rates
  adds the rows in chunk order (bit-stable for a given number of threads) and zeroes them.
  ``ramps`` holds the same for the closeness that delta+ ramps its shift by.
* ``StepControl`` (``T``): the step's dt and the fluid's speed read back with it (one-element
  device arrays, so that a recorded launch or a CUDA graph reads the current value) and the
  per-chunk maxima the corrector reduces into (displacement since the grid build, |v|).

Each is built per scalar type (float32 / float64), so the arithmetic in the kernels never
mixes precisions, and filled on the host (``warpsph.state``, ``warpsph.solver``).
"""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def param_struct(scalar):
    """Return the parameter struct type for ``scalar`` (``wp.float32`` or ``wp.float64``)."""
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class SPHParams:
        inv_h: scalar  # 1/h [1/m]
        kernel_norm: scalar  # alpha_D of the smoothing kernel [1/m^dim]
        support: scalar  # support radius (3h for the Gaussian) [m]
        query_radius: scalar  # support + neighbour skin: the hash-grid query radius [m]
        rho0: scalar  # reference density [kg/m^3]
        mu: scalar  # dynamic viscosity [Pa s]
        bulk_modulus: scalar  # K of eq. 7 [Pa]
        body_force: vec3  # F of eq. 9 [m/s^2]
        repulsion_strength: scalar  # D of eq. 12 [m^2/s^2]
        repulsion_cutoff: scalar  # r0 of eq. 12 [m]
        density_diffusion: scalar  # delta h c0 of the density diffusion term; 0: none [m^2/s]
        shifting_coefficient: scalar  # A of the particle shift -A h |v| dt grad C; 0: no shifting [-]
        shift_max: scalar  # cap on one step's shift [m]
        eta2: scalar  # eta^2 = morris_regularisation h^2 (default 0.001 h^2), Morris's regularisation of 1/r^2 [m^2]
        periodic_lo: vec3  # lower corner of the periodic box [m] (read along the periodic axes only)
        period: vec3  # periodic length along each axis [m]; 0 along an axis that is not periodic
        # the options of the schemes in warpsph/schemes (Scheme.fill_params); 0 where a scheme has none
        shift_kernel_ratio: scalar  # R of Sun et al. (2017)'s shift weight 1 + R (W_ij / W(dx))^4; 0: none [-]
        inv_w_dx: scalar  # 1 / W(dx) [m^dim]
        shift_flow_speed: int  # 1: the shift scales with the fluid's max |v| (StepControl.flow_speed); 0: |v_i|
        background_pressure: scalar  # p_b of the transport velocity (Adami, Hu & Adams 2013); 0: none [Pa]
        transport_stress: scalar  # coefficient of the A = rho v (x) (v~ - v) term of the transport velocity [-]
        summation_scale: scalar  # 1 / (sum_j W_ij dx^dim on the initial lattice): summation density's rho0 [-]

    return SPHParams


@functools.lru_cache(maxsize=None)
def particle_struct(scalar, dim: int):
    """Particle arrays: (capacity,) each; kinds are ``warpsph.kinds`` values."""
    vec3 = wp.types.vector(3, scalar)
    matd = wp.types.matrix((dim, dim), scalar)

    @wp.struct
    class Particles:
        x: wp.array(dtype=vec3)  # position [m] (z = 0 in 2D)
        v: wp.array(dtype=vec3)  # velocity [m/s]
        drho: wp.array(dtype=scalar)  # rho - rho0 [kg/m^3]
        pressure: wp.array(dtype=scalar)  # [Pa]
        kind: wp.array(dtype=wp.int32)  # ParticleKind
        mass: wp.array(dtype=scalar)  # [kg] (2D: per unit depth)
        wall_velocity: wp.array(dtype=vec3)  # prescribed velocity of dummies / entry particles [m/s]
        wall_offset: wp.array(dtype=vec3)  # dummy -> nearest point of its wall [m]; 0: not known (Model)
        strain: wp.array(dtype=matd)  # strain rate of eq. 10 [1/s] (the paper's viscous term)
        x_saved: wp.array(dtype=vec3)  # the predictor's copies of step n
        v_saved: wp.array(dtype=vec3)
        drho_saved: wp.array(dtype=scalar)
        id: wp.array(dtype=wp.int32)  # persistent particle id (open boundaries give new ones; see state.py)

    return Particles


@functools.lru_cache(maxsize=None)
def neighbour_struct(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class Neighbours:
        grid: wp.uint64  # wp.HashGrid id, cell = query radius
        entries: wp.array2d(dtype=wp.int32)  # (capacity, max neighbours): j << image_bits | image
        counts: wp.array(dtype=wp.int32)  # list length per particle
        count_max: wp.array(dtype=wp.int32)  # per chunk: the longest list found (before clipping)
        x_at_build: wp.array(dtype=vec3)  # positions the lists were built from [m]

    return Neighbours


@functools.lru_cache(maxsize=None)
def rates_struct(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class Rates:
        drho_rate: wp.array(dtype=scalar)  # d(rho)/dt [kg/(m^3 s)]
        accel: wp.array(dtype=vec3)  # dv/dt [m/s^2]
        concentration_gradient: wp.array(dtype=vec3)  # grad C (shifting) [1/m]
        interactions: wp.array(dtype=wp.int64)  # pairs within the support per particle

    return Rates


@functools.lru_cache(maxsize=None)
def pair_sum_struct(scalar):
    """One particle's rate sums (an element of ``PairSums.sums``, and a pass's accumulator):
    the fields a pair adds to sit in one 32-byte record (fp32), one cache line per scatter."""
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class PairSum:
        accel: vec3  # sum of the pair terms of dv/dt, body force not included [m/s^2]
        concentration_gradient: vec3  # rho0 grad C [kg/m^4]
        drho_rate: scalar  # d(rho)/dt [kg/(m^3 s)]
        interactions: wp.int32  # pairs within the support

    return PairSum


@functools.lru_cache(maxsize=None)
def ramp_sum_struct(scalar):
    """One fluid particle's neighbourhood for the ramps of delta+'s shift (``kernels/rates_morris.py``):
    maxima, so their order does not matter, and the direction toward the walls."""
    vec3 = wp.types.vector(3, scalar)

    @wp.struct
    class RampSum:
        port_closeness: scalar  # max over entry/exit neighbours of 1 - r / support
        wall_closeness: scalar  # max over wall neighbours of 1 - r / support
        wall_direction: vec3  # sum over wall neighbours of m_j grad_i W_ij

    return RampSum


@functools.lru_cache(maxsize=None)
def pair_sums_struct(scalar):
    PairSum = pair_sum_struct(scalar)
    RampSum = ramp_sum_struct(scalar)

    @wp.struct
    class PairSums:
        sums: wp.array2d(dtype=PairSum)  # (chunks, capacity): chunk c's partial sums per particle
        ramps: wp.array2d(dtype=RampSum)  # as sums, for a shift with ramps ((1, 1) when none: unread)

    return PairSums


@functools.lru_cache(maxsize=None)
def control_struct(scalar):
    @wp.struct
    class StepControl:
        dt: wp.array(dtype=scalar)  # (1,): this step's dt [s]
        displacement_max: wp.array(dtype=scalar)  # per chunk: max |x - x_at_build| [m]
        speed_max: wp.array(dtype=scalar)  # per chunk: max |v| [m/s]
        flow_speed: wp.array(dtype=scalar)  # (1,): the max |v| read back at this step [m/s] (Sun's shift)

    return StepControl
