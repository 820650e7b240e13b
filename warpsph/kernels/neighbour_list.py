"""Verlet neighbour lists built from the ``wp.HashGrid``.

At each grid build every particle stores the particles within the query radius (support +
skin) of it, each as ``j << image_bits | image`` (the image through the periodic box:
``kernels/common.py``). The rate passes then loop over a contiguous list instead of walking hash
cells (the cells of a 3x3 block hold ~2.9 times the particles of the support disc, a 3x3x3 block ~6.4
times those of the support sphere) and
re-check the distance against the support. The list stays valid until some particle has
moved half the skin (the solver's rebuild criterion).

With half lists (``KernelConfig.pair_lists = "half"``) a pair is stored once, in the list of
the particle that owns it (``common.owns_pair``).
"""

import functools

import warp as wp

from ..kinds import INACTIVE
from . import common


@functools.lru_cache(maxsize=None)
def build(config: common.KernelConfig):
    k = common.build(config)
    Params, Particles, Neighbours, Pair = k.Params, k.Particles, k.Neighbours, k.Pair
    bits = config.image_bits
    half = config.pair_lists == "half"

    @wp.struct
    class Row:
        i: int
        kind: int  # kind[i]
        capacity: int  # entries a list holds

    @wp.func
    def add_entry(P: Params, S: Particles, N: Neighbours, c: Row, nb: Pair, n: int):
        if nb.j == c.i and nb.image == 0:
            return n
        if half:
            if not common.owns_pair(c.i, c.kind, nb.j, nb.kind):
                return n
        if n < c.capacity:
            N.entries[c.i, n] = (nb.j << bits) | nb.image
        return n + 1

    loop = common.grid_sum(config, add_entry, Row, int, common.active, "query")

    @common.kernel
    def build_lists(P: Params, S: Particles, N: Neighbours, offset: int, chunk: int):
        """Particle i's list, and its true length (before clipping to the capacity) into
        ``N.count_max[chunk]``, so that the host can name the shortfall of an overflow."""
        i = wp.tid() + offset
        ki = S.kind[i]
        if ki == INACTIVE:
            N.counts[i] = 0
            return
        capacity = N.entries.shape[1]
        n = loop(P, S, N, S.x[i], Row(i, ki, capacity), int(0))
        N.counts[i] = wp.min(n, capacity)
        wp.atomic_max(N.count_max, chunk, n)

    return build_lists


def record(ctx):
    return ctx.launcher.record(build(ctx.config), ctx.capacity,
                               lambda offset, chunk: [ctx.params, ctx.particles, ctx.neighbours, offset, chunk],
                               neighbours=True, balanced=False)  # its cost is the grid's cells, not the lists
