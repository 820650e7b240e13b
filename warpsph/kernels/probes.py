"""Sampling the particle field at arbitrary points (profiles, mean velocities)."""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

from ..kinds import INACTIVE
from . import passes


@functools.lru_cache(maxsize=None)
def build(config: passes.KernelConfig):
    k = passes.build(config)
    scalar, vec3 = k.types.scalar, k.types.vec3
    Params, W, image_point = k.Params, k.W, k.image_point
    n_images = 3 if config.periodic else 1

    @wp.kernel
    def sample_velocity(
        grid: wp.uint64,
        x: wp.array(dtype=vec3),
        v: wp.array(dtype=vec3),
        drho: wp.array(dtype=scalar),
        kind: wp.array(dtype=wp.int32),
        mass: wp.array(dtype=scalar),
        P: Params,
        points: wp.array(dtype=vec3),
        velocity: wp.array(dtype=vec3),
        weight: wp.array(dtype=scalar),
    ):
        """Shepard-normalised SPH velocity at ``points`` [m/s] over every active particle,
        dummies included with the velocities the wall model gives them (so the no-slip
        condition the scheme imposes is part of the interpolant: a fluid-only sum is one-sided
        next to a wall and reads the first row ~60% high at 20 across);
        ``weight`` = sum (m/rho) W (about 1 inside the domain, 0 far from any particle)."""
        s = wp.tid()
        support2 = P.support * P.support
        acc = vec3()
        wsum = scalar(0.0)
        for image in range(n_images):
            q, needed = image_point(points[s], image, P)
            if needed:
                for j in wp.hash_grid_query(grid, q, P.query_radius):
                    if kind[j] == INACTIVE:
                        continue
                    d = q - x[j]
                    r2 = wp.dot(d, d)
                    if r2 >= support2:
                        continue
                    w = mass[j] / (P.rho0 + drho[j]) * W(wp.sqrt(r2), P.inv_h, P.kernel_norm)
                    acc += w * v[j]
                    wsum += w
        weight[s] = wsum
        if wsum > scalar(0.0):
            velocity[s] = acc / wsum
        else:
            velocity[s] = vec3()

    return sample_velocity
