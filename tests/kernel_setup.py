"""The shared set-up of the kernel tests: a perturbed periodic channel of a few hundred
particles on the Warp side (Model, State, Solver) with the inputs of the numpy references
(tests/reference.py), run through the Solver's public API."""

import numpy as np
import pytest
import warp as wp

import reference as R
import reference_step as RS
from warpsph import builder
from warpsph.kinds import WALL
from warpsph.params import FlowScales, FluidParams, NumericsParams
from warpsph.resolved import resolve
from warpsph.solver import Solver

GAP = 1.0e-3
N_ACROSS, N_ALONG = 8, 10  # dx = 1.25e-4, L = 10 dx > 2 (3.3 + 0.1) dx; 80 fluid + 80 wall
RHO0, MU = 1000.0, 1.0e-3
V_SCALE = 2.5e-5  # m/s: Morris's Poiseuille velocity scale


class Setup:
    """A perturbed channel on the Warp side (Model, State, Solver) and the reference inputs."""

    def __init__(self, viscosity_model="morris", wall_velocity="extrapolated", precision="fp64", seed=0,
                 repulsion_strength=0.0, body_force=0.0, threads=1, capacity=None, jitter=0.1,
                 plate_velocity=0.0, kernel="gaussian", density_diffusion=0.0, shifting=0.0, density_reinit_every=0,
                 pair_lists=None, scheme="default"):
        ch = RS.channel(N_ACROSS, N_ALONG, GAP, kernel=kernel, n_layers=4 if kernel == "gaussian" else None)
        self.ch, self.dx, self.h = ch, ch.dx, ch.h
        rng = np.random.default_rng(seed)
        n = len(ch.x)
        x = ch.x.copy()
        x[:, :2] += jitter * ch.dx * rng.uniform(-1, 1, (n, 2))
        v = np.zeros((n, 3))
        v[:, :2] = V_SCALE * rng.uniform(-1, 1, (n, 2))
        v_wall = np.zeros((n, 3))
        v_wall[(ch.kind == WALL) & (ch.x[:, 1] > GAP), 0] = plate_velocity
        self.drho0 = 1e-2 * rng.uniform(-1, 1, n)  # kg/m^3, ~1e-5 of rho0
        self.v0 = v
        particles = builder.ParticleArrays(position=x, kind=ch.kind, volume=ch.dx**2, velocity=v,
                                           wall_velocity=v_wall)
        fluid = FluidParams(density=RHO0, viscosity=MU)
        numerics = NumericsParams(dx=ch.dx, scheme=scheme, kernel=kernel, viscosity_model=viscosity_model,
                                  wall_velocity=wall_velocity, precision=precision,
                                  repulsion_strength=repulsion_strength, density_diffusion=density_diffusion,
                                  shifting_coefficient=shifting, density_reinit_every=density_reinit_every)
        scales = FlowScales(velocity=V_SCALE, length=GAP, body_force=2e-4)
        L = ch.periodic_x[1]
        self.params = resolve(fluid, numerics, scales, body_force=(body_force, 0.0, 0.0), periodic_x=(0.0, L))
        self.model, self.state = builder.build(particles, self.params, "cpu", capacity=capacity)
        self.n = n
        self.set_drho(self.drho0)
        margin = 6 * ch.dx
        extent = (np.array([-margin, -margin, 0.0]), np.array([L + margin, GAP + margin, 0.0]))
        self.solver = Solver(self.model, self.state, self.params, extent, threads=threads, pair_lists=pair_lists)
        self.solver.rebuild()
        self.kind = ch.kind
        self.v_wall = v_wall
        self.m = ch.m
        self.D = repulsion_strength
        self.body_force = (body_force, 0.0, 0.0)
        self.viscosity_model, self.wall_mode, self.kernel = viscosity_model, wall_velocity, kernel
        self.density_diffusion, self.shifting = density_diffusion, shifting
        self.np_scalar = np.float64 if precision == "fp64" else np.float32

    # -- inputs --------------------------------------------------------------------------
    def set_drho(self, drho):
        full = np.zeros(self.state.capacity)
        full[: self.n] = drho
        wp.copy(self.state.drho, wp.array(full.astype(self.state.drho.numpy().dtype), dtype=self.state.drho.dtype,
                                          device="cpu"))

    def set_v(self, v):
        full = np.zeros((self.state.capacity, 3))
        full[: self.n] = v
        wall = np.flatnonzero(self.kind == WALL)
        full[wall] = self.v_wall[wall]  # as the builder does: dummies start at their prescribed velocity
        wp.copy(self.state.v, wp.array(full.astype(self.np_scalar), dtype=self.state.v.dtype, device="cpu"))

    # -- Warp side -----------------------------------------------------------------------
    def run(self):
        """EOS, wall velocities and the rates at the current state, as the step does at n."""
        s = self.solver
        s.update_pressure()
        accel_max = s.evaluate()
        rates = s.rates
        n = self.n
        return dict(
            v=self.state.v.numpy()[:n].astype(np.float64),
            pressure=self.state.pressure.numpy()[:n].astype(np.float64),
            drho_rate=rates.drho_rate.numpy()[:n].astype(np.float64),
            accel=rates.accel.numpy()[:n].astype(np.float64),
            strain=self.state.strain.numpy()[:n].astype(np.float64),
            interactions=rates.interactions.numpy()[:n],
            concentration_gradient=rates.concentration_gradient.numpy()[:n].astype(np.float64),
            accel_max=accel_max,
        )

    # -- reference -----------------------------------------------------------------------
    def reference(self, v_in):
        """Reference at the Warp state's own positions (wrapped, and rounded in fp32)."""
        n = self.n
        x = self.state.x.numpy()[:n].astype(np.float64)
        drho = self.state.drho.numpy()[:n].astype(np.float64)
        v_in = np.array(v_in, dtype=np.float64)
        pk = dict(h=self.h, name=self.kernel, dim=2, periodic_x=self.ch.periodic_x)
        v = R.wall_velocity(x, v_in, self.kind, self.v_wall, mode=self.wall_mode, **pk)
        rho = RHO0 + drho
        p = R.pressure(drho, RHO0, self.params.bulk_modulus)
        eps = R.strain_rate(x, v, self.m, rho, self.kind, **pk)
        acc = R.acceleration(x, v, self.m, rho, p, self.kind, MU, viscosity=self.viscosity_model, eps=eps,
                             body_force=self.body_force, D=self.D, r0=self.dx,
                             morris_regularisation=self.params.numerics.morris_regularisation, **pk)
        rate = R.density_rate(x, v, self.m, self.kind, v_wall=self.v_wall, **pk)
        if self.density_diffusion:
            rate = rate + R.density_diffusion(x, drho, self.m, rho, self.kind, self.h,
                                              self.density_diffusion * self.h * self.params.sound_speed, **{
                                                  k: pk[k] for k in ("name", "dim", "periodic_x")})
        grad_c = R.concentration_gradient(x, self.m, RHO0, self.kind, **pk)
        _, r = R.pair_vectors(x, self.ch.periodic_x)
        support = R.support_radius(self.h, self.kernel)
        pairs = ((r < support) & (r > 0)).sum(axis=1)
        return dict(v=v, pressure=p, drho_rate=rate, accel=acc, strain=eps[:, :2, :2], interactions=pairs, x=x,
                    concentration_gradient=grad_c)


def rel_err(got, ref):
    """max |got - ref| / max |ref| (the term's own scale)."""
    scale = np.max(np.abs(ref))
    assert scale > 0, "reference term is identically zero: the test would be vacuous"
    return float(np.max(np.abs(got - ref)) / scale)


# fp64: the sums run over ~35 neighbours in a different order than numpy's; with terms of
# alternating sign cancellation costs a few digits, so 1e-9 of the term's scale is generous
# against roundoff (measured ~1e-13) yet catches any wrong factor, sign or neighbour.
TOL64 = 1e-9


#: both layouts of the Verlet lists (kernels/common.py): the Morris pass exists for each
PAIR_LISTS = ("full", "half")


@pytest.fixture(scope="module", params=PAIR_LISTS)
def morris_extrapolated(request):
    return Setup("morris", "extrapolated", pair_lists=request.param)


@pytest.fixture(scope="module")
def strain_prescribed():
    return Setup("strain", "prescribed", plate_velocity=V_SCALE)
