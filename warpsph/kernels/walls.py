"""Wall terms: the repulsive force of eq. 12 (one pair)."""


import functools

import warp as wp

# forward kernels only: no adjoints to generate or compile
wp.set_module_options({"enable_backward": False})


@functools.lru_cache(maxsize=None)
def build(scalar):
    vec3 = wp.types.vector(3, scalar)

    @wp.func
    def repulsion_pair(x_ij: vec3, r: scalar, strength: scalar, cutoff: scalar):
        """D [(r0/r)^12 - (r0/r)^4] x_ij / r^2 for r < r0, else 0 [m/s^2] (eq. 12, read so that it repels)."""
        if r >= cutoff:
            return vec3()
        s = cutoff / r
        s2 = s * s
        s4 = s2 * s2
        s12 = s4 * s4 * s4
        return strength * (s12 - s4) / (r * r) * x_ij

    return repulsion_pair
