"""The neighbour loops of one rate evaluation, composed from the small pair functions.

Each kernel loops over one particle i's Verlet list (built from the ``wp.HashGrid`` at radius
support + skin by ``neighbour_list.py``; the distance is re-checked against the support) and
accumulates what the step needs:

* :func:`extrapolate_wall_velocity` — dummy velocities of Adami, Hu & Adams (2012)
* ``rates_morris`` — continuity (eq. 8) for every particle and, for fluid, the momentum
  equation (eq. 9) with Morris et al.'s viscous term, the body force and the repulsive wall
  force (eq. 12) — one fused loop, since both only need the state's velocities and pressures
* ``strain_and_density_rate`` + ``momentum_strain`` — the paper's scheme: eq. 10 needs its own
  pass before eq. 9 can use eps_j.

Periodicity along x: a list entry is ``j * 4 + image``, image 1 or 2 meaning j is seen from
x_i + L_x or x_i - L_x; each pair is seen once as long as L_x > 2 (support + skin).

Every kernel takes ``offset`` (i = tid + offset) so the host can launch it in chunks from
several threads; per-chunk reductions go to slot ``chunk`` of a small array, so no two
threads ever write the same element.
"""


import functools
from dataclasses import dataclass
from types import SimpleNamespace

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

from ..kinds import FLUID, INACTIVE, WALL
from . import continuity, dims, eos, momentum, shifting, smoothing, structs, viscosity, walls


@dataclass(frozen=True)
class KernelConfig:
    """Compile-time choices: one set of kernels is built (and cached) per distinct config."""

    precision: str = "fp32"  # "fp32" | "fp64"
    dim: int = 2
    smoothing: str = "gaussian"  # see smoothing.SUPPORT_FACTOR
    viscosity: str = "morris"  # "morris" | "strain"
    periodic: bool = False

    @property
    def scalar(self):
        return dims.SCALARS[self.precision]


@functools.lru_cache(maxsize=None)
def build(config: KernelConfig):
    scalar = config.scalar
    t = dims.build(scalar, config.dim)
    vec3, matd = t.vec3, t.matd
    Params = structs.param_struct(scalar)
    kern = smoothing.build(config.smoothing, scalar)
    W, dWdr, grad_factor = kern.value, kern.dwdr, kern.grad_factor
    pressure_of = eos.build(scalar)
    density_rate_pair, density_diffusion_pair = continuity.build(scalar)
    pressure_pair = momentum.build(scalar)
    visc = viscosity.build(scalar, config.dim)
    repulsion_pair = walls.build(scalar)
    concentration_gradient_pair = shifting.build(scalar)
    zero = scalar(0.0)

    @wp.func
    def image_point(x_i: vec3, image: int, P: Params):
        """Query point for image 0 (x_i), 1 (x_i + L) or 2 (x_i - L), and whether it can have neighbours."""
        if image == 1:
            return x_i + vec3(P.period, zero, zero), x_i[0] - P.query_radius < P.x_min
        if image == 2:
            return x_i - vec3(P.period, zero, zero), x_i[0] + P.query_radius >= P.x_min + P.period
        return x_i, True

    @wp.func
    def continuity_velocity(k: int, index: int, v: vec3, wall_velocity: wp.array(dtype=vec3)):
        """The velocity a particle has in the continuity equation: a wall dummy's prescribed
        (wall) velocity, whatever the dummy-velocity model gives it for the viscous term.

        Adami, Hu & Adams (2012) extrapolate the dummies' velocity for the no-slip viscous
        term only. In the density rate it mirrors every fluid velocity fluctuation at the wall
        (v_dummy = 2 v_wall - <v_fluid>), which doubles the apparent normal divergence there:
        in a periodic channel at Re ~ 80 (10 across, F = 0.98 m/s^2) the density then grew
        exponentially (e-folding ~1 ms) until the run failed at t ~ 0.03 s, while the
        prescribed velocity in the density rate stays stable (docs/physics.md)."""
        if k == WALL:
            return wall_velocity[index]  # read only for walls: one load fewer per fluid pair
        return v

    @wp.func
    def pair_vector(x_i: vec3, x_j: vec3, image: int, P: Params):
        """x_ij = x_i - x_j with j seen through ``image`` of the periodic box."""
        d = x_i - x_j
        if image == 1:
            d = vec3(d[0] + P.period, d[1], d[2])
        elif image == 2:
            d = vec3(d[0] - P.period, d[1], d[2])
        return d

    @wp.kernel
    def extrapolate_wall_velocity(
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        kind: wp.array(dtype=wp.int32),
        wall_velocity: wp.array(dtype=vec3),
        P: Params,
        offset: int,
        v: wp.array(dtype=vec3),
    ):
        """v_i = 2 v_wall,i - sum_f v_f W_if / sum_f W_if for wall particles i (Adami et al. 2012).

        Reads only non-wall velocities and writes only wall velocities, so it can run in place.
        """
        i = wp.tid() + offset
        if kind[i] != WALL:
            return
        support2 = P.support * P.support
        weighted = vec3()
        weight = zero
        x_i = x[i]
        for n in range(counts[i]):
            entry = neighbours[i, n]
            j = entry >> 2
            kj = kind[j]
            if kj == WALL or kj == INACTIVE:
                continue
            d = pair_vector(x_i, x[j], entry & 3, P)
            r2 = wp.dot(d, d)
            if r2 >= support2:
                continue
            w = W(wp.sqrt(r2), P.inv_h, P.kernel_norm)
            weighted += w * v[j]
            weight += w
        if weight > zero:
            v[i] = scalar(2.0) * wall_velocity[i] - weighted / weight
        else:
            v[i] = wall_velocity[i]

    @wp.kernel
    def rates_morris(
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        mass: wp.array(dtype=scalar),
        wall_velocity: wp.array(dtype=vec3),
        P: Params,
        offset: int,
        chunk: int,
        drho_rate: wp.array(dtype=scalar),
        accel: wp.array(dtype=vec3),
        accel_max: wp.array(dtype=scalar),
        interactions: wp.array(dtype=wp.int64),
        concentration_gradient: wp.array(dtype=vec3),
    ):
        """Continuity for every particle; momentum with Morris viscosity and the particle
        concentration gradient (for shifting) for fluid (one loop)."""
        i = wp.tid() + offset
        ki = kind[i]
        if ki == INACTIVE:
            return
        support2 = P.support * P.support
        x_i = x[i]
        v_i = v[i]
        v_i_continuity = continuity_velocity(ki, i, v_i, wall_velocity)
        drho_i = drho[i]
        rho_i = P.rho0 + drho_i
        p_i = pressure[i]
        is_fluid = ki == FLUID
        rate = zero
        a = vec3()
        grad_c = vec3()
        count = int(0)
        for n in range(counts[i]):
            entry = neighbours[i, n]
            j = entry >> 2
            kj = kind[j]
            if kj == INACTIVE:
                continue
            x_ij = pair_vector(x_i, x[j], entry & 3, P)
            r2 = wp.dot(x_ij, x_ij)
            if r2 >= support2 or r2 == zero:
                continue
            grad = grad_factor(r2, P.inv_h, P.kernel_norm) * x_ij
            v_j = v[j]
            v_ij = v_i - v_j
            m_j = mass[j]
            rate += density_rate_pair(m_j, v_i_continuity - continuity_velocity(kj, j, v_j, wall_velocity), grad)
            count += 1
            if is_fluid:
                rho_j = P.rho0 + drho[j]
                if kj == FLUID and P.density_diffusion > zero:
                    rate += density_diffusion_pair(P.density_diffusion, drho_i, drho[j], m_j / rho_j, x_ij, r2, grad)
                grad_c += concentration_gradient_pair(m_j, grad)
                a += pressure_pair(m_j, p_i, rho_i, pressure[j], rho_j, grad)
                a += visc.morris_pair(m_j, P.mu, P.mu, rho_i, rho_j, x_ij, r2, P.eta2, grad, v_ij)
                if kj == WALL and r2 < P.repulsion_cutoff * P.repulsion_cutoff:
                    a += repulsion_pair(x_ij, wp.sqrt(r2), P.repulsion_strength, P.repulsion_cutoff)
        drho_rate[i] = rate
        interactions[i] = wp.int64(count)
        if is_fluid:
            a += P.body_force
            accel[i] = a
            concentration_gradient[i] = grad_c / P.rho0
            wp.atomic_max(accel_max, chunk, wp.length(a))
        else:
            accel[i] = vec3()

    @wp.kernel
    def strain_and_density_rate(
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        mass: wp.array(dtype=scalar),
        wall_velocity: wp.array(dtype=vec3),
        P: Params,
        offset: int,
        drho_rate: wp.array(dtype=scalar),
        strain: wp.array(dtype=matd),
        interactions: wp.array(dtype=wp.int64),
        concentration_gradient: wp.array(dtype=vec3),
    ):
        """Continuity (eq. 8), the strain rate (eq. 10) and the concentration gradient (for
        shifting) for every particle, one loop."""
        i = wp.tid() + offset
        ki = kind[i]
        if ki == INACTIVE:
            return
        support2 = P.support * P.support
        x_i = x[i]
        v_i = v[i]
        v_i_continuity = continuity_velocity(ki, i, v_i, wall_velocity)
        drho_i = drho[i]
        diffuse = ki == FLUID and P.density_diffusion > zero
        rate = zero
        eps = matd()
        grad_c = vec3()
        count = int(0)
        for n in range(counts[i]):
            entry = neighbours[i, n]
            j = entry >> 2
            kj = kind[j]
            if kj == INACTIVE:
                continue
            x_ij = pair_vector(x_i, x[j], entry & 3, P)
            r2 = wp.dot(x_ij, x_ij)
            if r2 >= support2 or r2 == zero:
                continue
            grad = grad_factor(r2, P.inv_h, P.kernel_norm) * x_ij
            v_j = v[j]
            v_ij = v_i - v_j
            m_j = mass[j]
            rate += density_rate_pair(m_j, v_i_continuity - continuity_velocity(kj, j, v_j, wall_velocity), grad)
            rho_j = P.rho0 + drho[j]
            if diffuse and kj == FLUID:
                rate += density_diffusion_pair(P.density_diffusion, drho_i, drho[j], m_j / rho_j, x_ij, r2, grad)
            eps += visc.strain_pair(m_j / rho_j, -v_ij, grad)
            grad_c += concentration_gradient_pair(m_j, grad)
            count += 1
        drho_rate[i] = rate
        strain[i] = eps
        concentration_gradient[i] = grad_c / P.rho0
        interactions[i] = wp.int64(count)

    @wp.kernel
    def momentum_strain(
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        pressure: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        mass: wp.array(dtype=scalar),
        strain: wp.array(dtype=matd),
        P: Params,
        offset: int,
        chunk: int,
        accel: wp.array(dtype=vec3),
        accel_max: wp.array(dtype=scalar),
    ):
        """Momentum (eq. 9) for fluid with the paper's strain-rate viscous term."""
        i = wp.tid() + offset
        if kind[i] != FLUID:
            if kind[i] != INACTIVE:
                accel[i] = vec3()
            return
        support2 = P.support * P.support
        x_i = x[i]
        rho_i = P.rho0 + drho[i]
        p_i = pressure[i]
        eps_i = strain[i]
        a = vec3()
        for n in range(counts[i]):
            entry = neighbours[i, n]
            j = entry >> 2
            kj = kind[j]
            if kj == INACTIVE:
                continue
            x_ij = pair_vector(x_i, x[j], entry & 3, P)
            r2 = wp.dot(x_ij, x_ij)
            if r2 >= support2 or r2 == zero:
                continue
            grad = grad_factor(r2, P.inv_h, P.kernel_norm) * x_ij
            m_j = mass[j]
            rho_j = P.rho0 + drho[j]
            a += pressure_pair(m_j, p_i, rho_i, pressure[j], rho_j, grad)
            a += visc.strain_stress_pair(m_j, P.mu, eps_i, rho_i, P.mu, strain[j], rho_j, grad)
            if kj == WALL and r2 < P.repulsion_cutoff * P.repulsion_cutoff:
                a += repulsion_pair(x_ij, wp.sqrt(r2), P.repulsion_strength, P.repulsion_cutoff)
        a += P.body_force
        accel[i] = a
        wp.atomic_max(accel_max, chunk, wp.length(a))

    @wp.kernel
    def summation_density(
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        x: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        mass: wp.array(dtype=scalar),
        P: Params,
        offset: int,
        drho_out: wp.array(dtype=scalar),
    ):
        """drho_out_i = sum_j m_j W_ij - rho0 (j = i included, every active j) for fluid; the
        other kinds copy drho. The density re-initialisation of ``NumericsParams.density_reinit_every``:
        continuity only sees velocities, so where the particles thin out (or crowd) without a
        velocity divergence the SPH sum does, its density drifts from the particles' own."""
        i = wp.tid() + offset
        if kind[i] != FLUID:
            drho_out[i] = drho[i]
            return
        support2 = P.support * P.support
        x_i = x[i]
        total = mass[i] * W(zero, P.inv_h, P.kernel_norm)
        for n in range(counts[i]):
            entry = neighbours[i, n]
            j = entry >> 2
            if kind[j] == INACTIVE:
                continue
            d = pair_vector(x_i, x[j], entry & 3, P)
            r2 = wp.dot(d, d)
            if r2 >= support2 or r2 == zero:
                continue
            total += mass[j] * W(wp.sqrt(r2), P.inv_h, P.kernel_norm)
        drho_out[i] = total - P.rho0

    @wp.kernel
    def update_pressure(
        drho: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        P: Params,
        offset: int,
        pressure: wp.array(dtype=scalar),
    ):
        """p_i from the equation of state (eq. 7)."""
        i = wp.tid() + offset
        if kind[i] != INACTIVE:
            pressure[i] = pressure_of(drho[i], P.rho0, P.bulk_modulus)

    return SimpleNamespace(
        config=config,
        types=t,
        Params=Params,
        extrapolate_wall_velocity=extrapolate_wall_velocity,
        rates_morris=rates_morris,
        strain_and_density_rate=strain_and_density_rate,
        momentum_strain=momentum_strain,
        update_pressure=update_pressure,
        summation_density=summation_density,
        pressure_of=pressure_of,
        pair_vector=pair_vector,
        image_point=image_point,
        W=W,
        dWdr=dWdr,
    )
