"""Verlet neighbour lists built from the ``wp.HashGrid``.

At each grid build every particle stores the particles within the query radius (support +
skin) of it, each as ``j * 4 + image`` (image 0: itself, 1: x_i + L_x, 2: x_i - L_x for the
periodic box). The rate passes then loop over a contiguous list instead of walking hash
cells (the cells of a 3x3 block hold ~2.9 times the particles of the support disc) and
re-check the distance against the support. The list stays valid until some particle has
moved half the skin (the solver's rebuild criterion).
"""

import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})

from ..kinds import INACTIVE
from . import passes


@functools.lru_cache(maxsize=None)
def build(config: passes.KernelConfig):
    k = passes.build(config)
    vec3 = k.types.vec3
    Params, image_point = k.Params, k.image_point
    n_images = 3 if config.periodic else 1

    @wp.kernel
    def build_lists(
        grid: wp.uint64,
        x: wp.array(dtype=vec3),
        kind: wp.array(dtype=wp.int32),
        P: Params,
        offset: int,
        chunk: int,
        neighbours: wp.array2d(dtype=wp.int32),
        counts: wp.array(dtype=wp.int32),
        count_max: wp.array(dtype=wp.int32),
    ):
        i = wp.tid() + offset
        if kind[i] == INACTIVE:
            counts[i] = 0
            return
        capacity = neighbours.shape[1]
        radius2 = P.query_radius * P.query_radius
        n = int(0)
        for image in range(n_images):
            q, needed = image_point(x[i], image, P)
            if needed:
                for j in wp.hash_grid_query(grid, q, P.query_radius):
                    if kind[j] == INACTIVE:
                        continue
                    if j == i and image == 0:
                        continue
                    d = q - x[j]
                    if wp.dot(d, d) < radius2:
                        if n < capacity:
                            neighbours[i, n] = j * 4 + image
                        n += 1
        counts[i] = wp.min(n, capacity)
        # the true count, so the host can name the shortfall if the list overflowed
        wp.atomic_max(count_max, chunk, n)

    return build_lists
