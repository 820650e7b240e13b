"""The 3D passes (dim = 3) against the O(N^2) float64 numpy references of tests/reference.py,
on a perturbed slab between two walls, periodic in x and y (so pairs are seen through the
images of both axes and their diagonal), for the Gaussian and Wendland C2 kernels: continuity,
momentum with Morris's and the strain-rate viscous term (3x3 strain), the body force, the
repulsive wall force, the dummy velocities and the shifting gradient; then the neighbour
lists and the hash-grid loop with periodic images in two and three axes against a periodic
k-d tree."""

import functools

import numpy as np
import pytest
import warp as wp
from scipy.spatial import cKDTree

import reference as R
from kernel_setup import TOL64, rel_err
from warpsph import builder
from warpsph.kernels import common
from warpsph.kinds import FLUID, WALL
from warpsph.neighbours import NeighbourGrid
from warpsph.params import FlowScales, FluidParams, NumericsParams
from warpsph.resolved import resolve
from warpsph.solver import Solver

DX = 1.0e-4
N_SIDE = 8  # L = 8 dx > 2 (support + skin) = 6.8 dx (Gaussian, h = 1.1 dx)
N_FLUID = 4
RHO0, MU = 1000.0, 1.0e-3
V_SCALE = 2.5e-5
BODY_FORCE = (2.0e-4, -1.0e-4, 0.5e-4)


class Slab:
    """Fluid layers between walls at z = 0 and z = N_FLUID dx, periodic in x and y."""

    def __init__(self, kernel="gaussian", viscosity_model="morris", wall_velocity="extrapolated", seed=0,
                 repulsion_strength=0.0, jitter=0.15, pair_lists=None):
        numerics = NumericsParams(dx=DX, dim=3, kernel=kernel, viscosity_model=viscosity_model,
                                  wall_velocity=wall_velocity, precision="fp64",
                                  repulsion_strength=repulsion_strength)
        layers = numerics.wall_layers
        L = N_SIDE * DX
        i, j, k = np.meshgrid(np.arange(N_SIDE), np.arange(N_SIDE), np.arange(-layers, N_FLUID + layers),
                              indexing="ij")
        x = (np.column_stack([i.ravel(), j.ravel(), k.ravel()]) + 0.5) * DX
        kind = np.where((k.ravel() >= 0) & (k.ravel() < N_FLUID), FLUID, WALL)
        rng = np.random.default_rng(seed)
        n = len(x)
        x = x + jitter * DX * rng.uniform(-1, 1, (n, 3))
        self.v0 = V_SCALE * rng.uniform(-1, 1, (n, 3))
        self.v_wall = np.zeros((n, 3))
        self.v_wall[(kind == WALL) & (x[:, 2] > N_FLUID * DX), 0] = V_SCALE  # a moving upper wall
        # each dummy's offset to its plate (the second-order model reads it); every 7th left
        # without one, so that the model's fall-back to Adami's extrapolation is covered too
        self.wall_offset = np.zeros((n, 3))
        self.wall_offset[:, 2] = np.where(x[:, 2] < 0, -x[:, 2], N_FLUID * DX - x[:, 2])
        self.wall_offset[(kind != WALL) | (np.arange(n) % 7 == 0)] = 0.0
        self.drho0 = 1e-2 * rng.uniform(-1, 1, n)
        self.kind, self.n, self.h, self.kernel = kind, n, numerics.smoothing_length, kernel
        self.m = RHO0 * DX**3 * np.ones(n)
        self.D = repulsion_strength
        self.viscosity_model, self.wall_mode = viscosity_model, wall_velocity
        self.box = ((0.0, L), (0.0, L), None)
        particles = builder.ParticleArrays(position=x, kind=kind, volume=DX**3, velocity=self.v0,
                                           wall_velocity=self.v_wall, wall_offset=self.wall_offset)
        scales = FlowScales(velocity=V_SCALE, length=N_FLUID * DX, body_force=2e-4)
        self.params = resolve(FluidParams(density=RHO0, viscosity=MU), numerics, scales, body_force=BODY_FORCE,
                              periodic=self.box)
        self.model, self.state = builder.build(particles, self.params, "cpu")
        drho = wp.array(self.drho0, dtype=wp.float64, device="cpu")
        wp.copy(self.state.drho, drho)
        margin = (layers + 2) * DX
        extent = (np.array([-margin] * 3), np.array([L + margin, L + margin, N_FLUID * DX + margin]))
        self.solver = Solver(self.model, self.state, self.params, extent, threads=1, pair_lists=pair_lists)
        self.solver.rebuild()

    def run(self):
        s = self.solver
        s.update_pressure()
        s.evaluate()
        n = self.n
        return dict(v=self.state.v.numpy()[:n], drho_rate=s.rates.drho_rate.numpy()[:n],
                    accel=s.rates.accel.numpy()[:n], strain=self.state.strain.numpy()[:n],
                    interactions=s.rates.interactions.numpy()[:n],
                    concentration_gradient=s.rates.concentration_gradient.numpy()[:n],
                    x=self.state.x.numpy()[:n])

    def reference(self, x):
        pk = dict(h=self.h, name=self.kernel, dim=3, periodic_x=self.box)
        drho = self.drho0
        v = R.wall_velocity(x, self.v0, self.kind, self.v_wall, mode=self.wall_mode, wall_offset=self.wall_offset,
                            nu=MU / RHO0, body_force=BODY_FORCE, **pk)
        rho = RHO0 + drho
        p = R.pressure(drho, RHO0, self.params.bulk_modulus)
        eps = R.strain_rate(x, v, self.m, rho, self.kind, **pk)
        acc = R.acceleration(x, v, self.m, rho, p, self.kind, MU, viscosity=self.viscosity_model, eps=eps,
                             body_force=BODY_FORCE, D=self.D, r0=DX,
                             morris_regularisation=self.params.numerics.morris_regularisation, **pk)
        rate = R.density_rate(x, v, self.m, self.kind, v_wall=self.v_wall, **pk)
        grad_c = R.concentration_gradient(x, self.m, RHO0, self.kind, **pk)
        _, r = R.pair_vectors(x, self.box)
        pairs = ((r < R.support_radius(self.h, self.kernel)) & (r > 0)).sum(axis=1)
        return dict(v=v, drho_rate=rate, accel=acc, strain=eps, interactions=pairs, concentration_gradient=grad_c)


@functools.lru_cache(maxsize=None)
def slab(kernel, viscosity_model, wall_velocity, repulsion_strength=0.0, pair_lists=None):
    return Slab(kernel, viscosity_model, wall_velocity, repulsion_strength=repulsion_strength, pair_lists=pair_lists)


@pytest.mark.parametrize("pair_lists", ["full", "half"])
@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c2"])
def test_morris_extrapolated(kernel, pair_lists):
    s = slab(kernel, "morris", "extrapolated", repulsion_strength=V_SCALE**2, pair_lists=pair_lists)
    got = s.run()
    ref = s.reference(got["x"])
    # the images of both periodic axes are in use: pairs across x, y and the xy diagonal
    d = got["x"][:, None, :2] - got["x"][None, :, :2]
    wraps = np.abs(d) > 0.5 * N_SIDE * DX
    support = R.support_radius(s.h, kernel)
    _, r = R.pair_vectors(got["x"], s.box)
    near = (r < support) & (r > 0)
    assert (near & wraps[..., 0] & ~wraps[..., 1]).any() and (near & wraps[..., 1] & ~wraps[..., 0]).any()
    assert (near & wraps[..., 0] & wraps[..., 1]).any()
    np.testing.assert_array_equal(got["interactions"], ref["interactions"])
    wall = s.kind == WALL
    assert rel_err(got["v"][wall], ref["v"][wall]) < TOL64
    assert rel_err(got["drho_rate"], ref["drho_rate"]) < TOL64
    fluid = s.kind == FLUID
    assert rel_err(got["accel"][fluid], ref["accel"][fluid]) < TOL64
    assert np.all(got["accel"][wall] == 0)
    assert rel_err(got["concentration_gradient"][fluid], ref["concentration_gradient"][fluid]) < TOL64
    # the test is not vacuous: the z velocity is driven and the lattice has the 3D neighbour count
    assert np.max(np.abs(got["accel"][fluid, 2])) > 0
    lattice = {"gaussian": 4 / 3 * np.pi * 3.3**3, "wendland_c2": 4 / 3 * np.pi * 2.2**3}[kernel]
    assert got["interactions"][fluid].mean() == pytest.approx(lattice, rel=0.15)


@pytest.mark.parametrize("pair_lists", ["full", "half"])
def test_morris_second_order_walls(pair_lists):
    """The second-order dummy velocities (kernels/wall_velocity.py) and the rates they give,
    against the numpy reference; the body force has components along and across the plates."""
    s = slab("gaussian", "morris", "second_order", pair_lists=pair_lists)
    got = s.run()
    ref = s.reference(got["x"])
    wall = s.kind == WALL
    assert rel_err(got["v"][wall], ref["v"][wall]) < TOL64
    fluid = s.kind == FLUID
    assert rel_err(got["accel"][fluid], ref["accel"][fluid]) < TOL64
    # not vacuous: the offsets change the dummies against Adami's (and the fall-back rows match it)
    adami = R.wall_velocity(got["x"], s.v0, s.kind, s.v_wall, h=s.h, name="gaussian", dim=3, periodic_x=s.box)
    has = wall & (np.linalg.norm(s.wall_offset, axis=1) > 0) & (np.abs(adami - s.v_wall).max(axis=1) > 0)
    assert np.abs(got["v"][has] - adami[has]).max() > 0.1 * V_SCALE
    none = wall & (np.linalg.norm(s.wall_offset, axis=1) == 0)
    assert none.any() and rel_err(got["v"][none], adami[none]) < TOL64


@pytest.mark.parametrize("kernel", ["gaussian", "wendland_c2"])
def test_strain_prescribed(kernel):
    """The paper's viscous term: the full 3x3 strain rate (eq. 10) and the momentum it gives."""
    s = slab(kernel, "strain", "prescribed")
    got = s.run()
    ref = s.reference(got["x"])
    assert rel_err(got["strain"], ref["strain"]) < TOL64
    assert np.max(np.abs(got["strain"][:, :, 2])) > 0.1 * np.max(np.abs(got["strain"]))  # z components count
    fluid = s.kind == FLUID
    assert rel_err(got["accel"][fluid], ref["accel"][fluid]) < TOL64


# ------------------------------------------------------------------- neighbours in 3D
@functools.lru_cache(maxsize=None)
def _list_kernel(periodic):
    from warpsph.kernels import neighbour_list

    config = common.KernelConfig(precision="fp64", dim=3, periodic=periodic)
    return config, common.build(config), neighbour_list.build(config)


def verlet_lists_3d(points, support, skin, box, periodic):
    """The solver's lists on ``points`` (periodic along ``periodic`` over ``box``), decoded to
    per-particle (j, image code) arrays."""
    config, k, build_lists = _list_kernel(periodic)
    n = len(points)
    x = wp.array(points, dtype=k.vec3, device="cpu")
    grid = NeighbourGrid(k.scalar, support + skin, np.zeros(3), box, 3, "cpu")
    grid.build(x)
    S = k.Particles()
    S.x, S.kind = x, wp.zeros(n, dtype=wp.int32, device="cpu")
    N = k.Neighbours()
    N.grid = grid.id
    N.entries = wp.full((n, 400), -1, dtype=wp.int32, device="cpu")
    N.counts = wp.zeros(n, dtype=wp.int32, device="cpu")
    N.count_max = wp.zeros(1, dtype=wp.int32, device="cpu")
    P = k.Params()
    P.support, P.query_radius = support, support + skin
    P.periodic_lo = k.vec3(0.0, 0.0, 0.0)
    P.period = k.vec3(*[box[a] if a in periodic else 0.0 for a in range(3)])
    wp.launch(build_lists, n, inputs=[P, S, N, 0, 0], device="cpu")
    entries, counts = N.entries.numpy(), N.counts.numpy()
    bits = config.image_bits
    return [(entries[i, :counts[i]] >> bits, entries[i, :counts[i]] & ((1 << bits) - 1)) for i in range(n)]


@pytest.mark.parametrize("periodic", [(0, 1), (0, 1, 2), (1, 2), (2,)])
def test_verlet_lists_3d(periodic):
    """Each list holds exactly the particles within support + skin (minimum image along the
    periodic axes), each once, with the image code whose offset brings j close; the 3^k
    images are all exercised."""
    support, skin = 3.3 * DX, 0.1 * DX
    box = np.array([8.0, 9.0, 10.0]) * DX
    rng = np.random.default_rng(7)
    pts = rng.uniform(0, 1, (700, 3)) * box
    lists = verlet_lists_3d(pts, support, skin, box, periodic)
    size = np.where(np.isin(np.arange(3), periodic), box, 1e3)
    tree = cKDTree(pts, boxsize=size)
    codes_seen = set()
    for i, (j, code) in enumerate(lists):
        expect = set(tree.query_ball_point(pts[i], support + skin)) - {i}
        assert len(set(j.tolist())) == len(j), f"particle {i}: listed twice"
        assert set(j.tolist()) == expect, i
        offset = np.zeros((len(j), 3))
        for a in range(3):
            c = (code >> (2 * a)) & 3
            assert a in periodic or np.all(c == 0)
            offset[:, a] = np.select([c == 1, c == 2], [box[a], -box[a]], 0.0)
        r = np.linalg.norm(pts[i] + offset - pts[j], axis=1)
        assert np.all(r < support + skin), i
        codes_seen.update(code.tolist())
    assert len(codes_seen) == 3 ** len(periodic)
