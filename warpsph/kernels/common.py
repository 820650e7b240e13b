"""What every pass shares: the compile-time configuration, the types, the smoothing kernel,
the periodic images, and the one neighbour-loop template.

A pass is a kernel that prepares its particle's own data (a small ``Centre`` struct), folds
a pair body over the neighbours into an accumulator struct, and writes the result. The loop
itself -- which neighbours, their pair vector through the periodic box, the distance check --
is written once here, in two variants:

* :func:`verlet_sum`: over particle i's Verlet list (``kernels/neighbour_list.py``), for the
  rate passes. A list entry is ``j << image_bits | image``; ``image`` holds two bits per axis
  (bits 2a, 2a + 1 for axis a): 0 for j itself, 1 or 2 for j seen from x_i + L_a or x_i - L_a.
  Each pair is seen once as long as every period is longer than 2 (support + skin).
  :func:`verlet_own_sum` is the same loop over whatever i's list holds: with half lists
  (``KernelConfig.pair_lists = "half"``) the pairs i owns (:func:`owns_pair`), which a pair
  body then applies to both particles (``kernels/rates_morris_pairs.py``).
* :func:`grid_sum`: a ``wp.HashGrid`` query around any point (probes, open-boundary layers,
  the list build), with the query repeated from the point's periodic images: 3^k of them for
  k periodic axes, each tried only where the query sphere crosses that face of the box.

Periodic along x only (the 2D channels) keeps two image bits and the x-only pair vector, so
that path compiles to the loop it had before other axes could be periodic.

Both call ``pair(P, S, N, c, nb, acc) -> acc`` for every neighbour that passes the kind filter
and lies within the cut-off, with ``nb`` a :class:`Pair` (j, its kind, the image, x_ij =
x_i - x_j, r^2). The pair bodies are ``wp.func``s closed over at build time; Warp inlines
them, so a template pass compiles to the loop it replaces.
"""


import functools
from dataclasses import dataclass
from types import SimpleNamespace

import warp as wp

from ..kinds import FLUID, INACTIVE, WALL
from . import dims, smoothing, structs


#: What a Verlet list holds. "full": every neighbour j of i, so a pair is in both lists; a pass
#: sums over i's list and writes only i (any number of threads, any device). "half": each pair
#: once, in the list of the particle that owns it (:func:`owns_pair`); a pass evaluates the
#: pair once and applies it to both particles (``kernels/rates_morris_pairs.py``): half the
#: pair work, for writes to other particles' slots -- which a CPU launch, one thread running
#: its rows in order, makes without atomics.
PAIR_LISTS = ("full", "half")


@dataclass(frozen=True)
class KernelConfig:
    """Compile-time choices: one set of kernels is built (and cached) per distinct config."""

    precision: str = "fp32"  # "fp32" | "fp64"
    dim: int = 2
    smoothing: str = "gaussian"  # see smoothing.SUPPORT_FACTOR
    periodic: tuple = ()  # the periodic axes, e.g. (0,) or (0, 1)
    pair_lists: str = "full"  # "full": every neighbour in every list | "half": each pair once (PAIR_LISTS)

    def __post_init__(self):
        if self.pair_lists not in PAIR_LISTS:
            raise ValueError(f"pair_lists must be one of {', '.join(PAIR_LISTS)}; got {self.pair_lists!r}")
        axes = tuple(sorted({int(a) for a in self.periodic}))
        if any(a < 0 or a >= self.dim for a in axes):
            raise ValueError(f"periodic axes {self.periodic!r} must lie in 0 .. dim - 1 = {self.dim - 1}")
        object.__setattr__(self, "periodic", axes)

    @property
    def scalar(self):
        return dims.SCALARS[self.precision]

    @property
    def image_bits(self) -> int:
        """Low bits of a list entry that hold the image: two per axis up to the last periodic one."""
        return 2 * (max(self.periodic) + 1) if self.periodic else 2

    @property
    def n_images(self) -> int:
        return 3 ** len(self.periodic)


def kernel(f):
    """``wp.kernel`` for the generated kernels: forward only, and each in a Warp module of its
    own, so its compiled code is cached under its own hash whatever else a process builds."""
    return wp.kernel(f, enable_backward=False, module="unique")


@functools.lru_cache(maxsize=None)
def build(config: KernelConfig) -> SimpleNamespace:
    """Types, structs and ``wp.func``s of ``config`` (see the module docstring)."""
    scalar = config.scalar
    t = dims.build(scalar, config.dim)
    vec3 = t.vec3
    Params = structs.param_struct(scalar)
    kern = smoothing.build(config.smoothing, scalar)
    Particles = structs.particle_struct(scalar, config.dim)
    zero = scalar(0.0)

    @wp.struct
    class Pair:
        j: int
        kind: int  # kind[j]
        image: int  # two bits per axis: 0, or 1 / 2: j seen from x_i + L_a / x_i - L_a
        x_ij: vec3  # x_i - x_j through the image [m]
        r2: scalar  # |x_ij|^2 [m^2]

    @wp.struct
    class Index:
        i: int  # the centre of a pass that needs nothing else of it

    x_only = config.periodic in ((), (0,))
    radix_x, radix_y = (3 if axis in config.periodic else 1 for axis in range(2))

    if x_only:

        @wp.func
        def image_point(x_i: vec3, image: int, P: Params):
            """Query point for image 0 (x_i), 1 (x_i + L_x) or 2 (x_i - L_x), and whether it can have neighbours."""
            if image == 1:
                return x_i + vec3(P.period[0], zero, zero), x_i[0] - P.query_radius < P.periodic_lo[0]
            if image == 2:
                return x_i - vec3(P.period[0], zero, zero), x_i[0] + P.query_radius >= P.periodic_lo[0] + P.period[0]
            return x_i, True

        @wp.func
        def pair_vector(x_i: vec3, x_j: vec3, image: int, P: Params):
            """x_ij = x_i - x_j with j seen through ``image`` of the periodic box."""
            d = x_i - x_j
            if image == 1:
                d = vec3(d[0] + P.period[0], d[1], d[2])
            elif image == 2:
                d = vec3(d[0] - P.period[0], d[1], d[2])
            return d

        @wp.func
        def image_code(index: int):
            return index

    else:

        @wp.func
        def shift(code: int, length: scalar):
            """The offset of image code 1 (+L) or 2 (-L) along one axis; 0 for code 0."""
            if code == 1:
                return length
            if code == 2:
                return -length
            return zero

        @wp.func
        def crosses(code: int, x: scalar, lo: scalar, length: scalar, reach: scalar):
            """Whether the query sphere around x, seen through image ``code`` along one axis, can
            reach particles in the box [lo, lo + length)."""
            if code == 1:
                return x - reach < lo
            if code == 2:
                return x + reach >= lo + length
            return True

        @wp.func
        def image_offset(image: int, P: Params):
            return vec3(shift(image & 3, P.period[0]), shift((image >> 2) & 3, P.period[1]),
                        shift((image >> 4) & 3, P.period[2]))

        @wp.func
        def image_point(x_i: vec3, image: int, P: Params):
            """Query point x_i + the image's offset (two bits per axis: 0, +L_a, -L_a), and
            whether it can have neighbours (the sphere crosses every face it is shifted through)."""
            r = P.query_radius
            lo, length = P.periodic_lo, P.period
            needed = (crosses(image & 3, x_i[0], lo[0], length[0], r)
                      and crosses((image >> 2) & 3, x_i[1], lo[1], length[1], r)
                      and crosses((image >> 4) & 3, x_i[2], lo[2], length[2], r))
            return x_i + image_offset(image, P), needed

        @wp.func
        def pair_vector(x_i: vec3, x_j: vec3, image: int, P: Params):
            """x_ij = x_i - x_j with j seen through ``image`` of the periodic box."""
            return x_i - x_j + image_offset(image, P)

        @wp.func
        def image_code(index: int):
            """The index-th of the 3^k images (base-3 digits over the periodic axes) as its code."""
            cx = index % radix_x
            rest = index // radix_x
            cy = rest % radix_y
            cz = rest // radix_y
            return cx | (cy << 2) | (cz << 4)

    @wp.func
    def W(r: scalar, P: Params):
        """W(r, h) [1/m^dim]."""
        return kern.value(r, P.inv_h, P.kernel_norm)

    @wp.func
    def grad_W(x_ij: vec3, r2: scalar, P: Params):
        """grad_i W_ij [1/m^(dim+1)]."""
        return kern.grad_factor(r2, P.inv_h, P.kernel_norm) * x_ij

    @wp.func
    def velocity_of(S: Particles, j: int):
        return S.v[j]

    @wp.func
    def drho_of(S: Particles, j: int):
        return S.drho[j]

    @wp.func
    def support_cutoff2(P: Params):
        return P.support * P.support

    @wp.func
    def query_cutoff2(P: Params):
        return P.query_radius * P.query_radius

    return SimpleNamespace(config=config, types=t, scalar=scalar, vec3=vec3, matd=t.matd, Params=Params,
                           Particles=Particles, velocity_of=velocity_of, drho_of=drho_of,
                           Neighbours=structs.neighbour_struct(scalar), Rates=structs.rates_struct(scalar),
                           PairSum=structs.pair_sum_struct(scalar), PairSums=structs.pair_sums_struct(scalar),
                           RampSum=structs.ramp_sum_struct(scalar),
                           StepControl=structs.control_struct(scalar), Pair=Pair, Index=Index,
                           n_images=config.n_images, image_bits=config.image_bits, image_point=image_point,
                           image_code=image_code, pair_vector=pair_vector, W=W, grad_W=grad_W, smoothing=kern,
                           cutoffs={"support": support_cutoff2, "query": query_cutoff2})


# -- neighbour filters (on kind[j]) -----------------------------------------------------------
@wp.func
def active(k: int):
    return k != INACTIVE


@wp.func
def fluid_only(k: int):
    return k == FLUID


@wp.func
def not_wall(k: int):
    """Fluid, entry and exit particles: what dummies extrapolate from."""
    return k != WALL and k != INACTIVE


@wp.func
def owns_pair(i: int, ki: int, j: int, kj: int):
    """Whether the pair (i, j) is stored in i's half list: a wall dummy owns its pairs with
    non-walls (so a dummy's list holds every fluid, entry and exit neighbour, all that its
    extrapolated velocity needs), any other pair belongs to the lower slot index. Walls never
    change kind, and the other kind changes keep the rule, so a list stays valid until its rebuild."""
    if ki == WALL and kj != WALL:
        return True
    if kj == WALL and ki != WALL:
        return False
    return i < j


# -- the loop template ------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def verlet_sum(config: KernelConfig, pair, Centre, Acc, wanted=active):
    """``loop(P, S, N, i, c, acc) -> acc``: ``pair`` folded over particle i's Verlet list,
    over the j whose kind passes ``wanted`` and with 0 < r < support: every neighbour of i,
    so ``config`` must have full lists (see :func:`verlet_own_sum` for half lists)."""
    if config.pair_lists != "full":
        raise ValueError("verlet_sum folds over every neighbour: it needs full lists (KernelConfig.pair_lists"
                         f" = 'full'), not {config.pair_lists!r}; a half-list pass uses verlet_own_sum")
    return _verlet_loop(config, pair, Centre, Acc, wanted)


@functools.lru_cache(maxsize=None)
def verlet_own_sum(config: KernelConfig, pair, Centre, Acc, wanted=active):
    """``loop(P, S, N, i, c, acc) -> acc`` as :func:`verlet_sum`, over the entries stored in
    i's list whatever the lists hold: with full lists every neighbour, with half lists the pairs
    i owns (:func:`owns_pair`), which a pair body applies to both particles -- or, for a wall
    dummy i and ``wanted = not_wall``, every neighbour that its extrapolation reads."""
    return _verlet_loop(config, pair, Centre, Acc, wanted)


@functools.lru_cache(maxsize=None)
def _verlet_loop(config: KernelConfig, pair, Centre, Acc, wanted):
    k = build(config)
    Params, Particles, Neighbours, Pair = k.Params, k.Particles, k.Neighbours, k.Pair
    pair_vector = k.pair_vector
    zero = k.scalar(0.0)
    bits = config.image_bits
    mask = (1 << bits) - 1

    @wp.func
    def loop(P: Params, S: Particles, N: Neighbours, i: int, c: Centre, acc: Acc):
        support2 = P.support * P.support
        x_i = S.x[i]
        for n in range(N.counts[i]):
            entry = N.entries[i, n]
            j = entry >> bits
            kj = S.kind[j]
            if not wanted(kj):
                continue
            image = entry & mask
            x_ij = pair_vector(x_i, S.x[j], image, P)
            r2 = wp.dot(x_ij, x_ij)
            if r2 >= support2 or r2 == zero:
                continue
            acc = pair(P, S, N, c, Pair(j, kj, image, x_ij, r2), acc)
        return acc

    return loop


@functools.lru_cache(maxsize=None)
def grid_sum(config: KernelConfig, pair, Centre, Acc, wanted=active, cutoff: str = "support"):
    """``loop(P, S, N, x, c, acc) -> acc``: ``pair`` folded over the hash-grid neighbours of
    the point x (and of its periodic images), over the j whose kind passes ``wanted`` and
    with r < the support (``cutoff="support"``) or the query radius (``"query"``); r = 0
    included (x is any point, not necessarily a particle)."""
    k = build(config)
    Params, Particles, Neighbours, Pair, vec3 = k.Params, k.Particles, k.Neighbours, k.Pair, k.vec3
    image_point, image_code, cutoff2 = k.image_point, k.image_code, k.cutoffs[cutoff]
    n_images = k.n_images

    @wp.func
    def query(P: Params, S: Particles, N: Neighbours, x: vec3, image: int, radius2: k.scalar, c: Centre, acc: Acc):
        q, needed = image_point(x, image, P)
        if needed:
            for j in wp.hash_grid_query(N.grid, q, P.query_radius):
                kj = S.kind[j]
                if not wanted(kj):
                    continue
                d = q - S.x[j]
                r2 = wp.dot(d, d)
                if r2 >= radius2:
                    continue
                acc = pair(P, S, N, c, Pair(j, kj, image, d, r2), acc)
        return acc

    if n_images <= 3:

        @wp.func
        def loop(P: Params, S: Particles, N: Neighbours, x: vec3, c: Centre, acc: Acc):
            radius2 = cutoff2(P)
            for image in range(n_images):
                acc = query(P, S, N, x, image_code(image), radius2, c, acc)
            return acc

    else:

        @wp.func
        def loop(P: Params, S: Particles, N: Neighbours, x: vec3, c: Centre, acc: Acc):
            # a while loop: Warp unrolls constant ranges, and 9 or 27 copies of the pair body
            # only cost compile time
            radius2 = cutoff2(P)
            t = int(0)
            while t < n_images:
                acc = query(P, S, N, x, image_code(t), radius2, c, acc)
                t = t + 1
            return acc

    return loop


# -- Shepard averages -------------------------------------------------------------------------
@functools.lru_cache(maxsize=None)
def shepard_pair(config: KernelConfig, value, value_type, volume_weighted: bool = False):
    """(Shepard struct, pair): the pair body that sums w_ij value(S, j) and w_ij, with w_ij =
    W_ij or (with ``volume_weighted``) (m_j / rho_j) W_ij; ``value`` is a ``wp.func (S, j)``."""
    k = build(config)
    scalar, W = k.scalar, k.W

    @wp.struct
    class Shepard:
        total: value_type  # sum_j w_ij value_j
        weight: scalar  # sum_j w_ij

    if volume_weighted:

        @wp.func
        def weight(P: k.Params, S: k.Particles, nb: k.Pair):
            return S.mass[nb.j] / (P.rho0 + S.drho[nb.j]) * W(wp.sqrt(nb.r2), P)

    else:

        @wp.func
        def weight(P: k.Params, S: k.Particles, nb: k.Pair):
            return W(wp.sqrt(nb.r2), P)

    @wp.func
    def pair(P: k.Params, S: k.Particles, N: k.Neighbours, c: k.Index, nb: k.Pair, acc: Shepard):
        w = weight(P, S, nb)
        acc.total = acc.total + w * value(S, nb.j)
        acc.weight = acc.weight + w
        return acc

    return Shepard, pair
