"""Plain-numpy references one level up from tests/reference.py: the predictor-corrector step
over the reference rates, the periodic channel set-ups the kernel tests use, and Morris et
al. (1997)'s start-up series. Imports neither warp nor warpsph."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from reference import (FLUID, WALL, acceleration, concentration_gradient, density_diffusion, density_rate,
                       pressure, shift, support_radius, time_step, wall_velocity, wrap_positions)


# --------------------------------------------------------------------------- stepping
@dataclass
class State:
    x: np.ndarray       # (N, 3)
    v: np.ndarray       # (N, 3)
    drho: np.ndarray    # (N,) rho - rho0
    m: np.ndarray       # (N,)
    kind: np.ndarray    # (N,) int
    v_wall: np.ndarray  # (N, 3) prescribed wall velocity (zero for non-walls)
    time: float = 0.0

    def copy(self):
        return State(self.x.copy(), self.v.copy(), self.drho.copy(), self.m.copy(),
                     self.kind.copy(), self.v_wall.copy(), self.time)


@dataclass
class Params:
    rho0: float
    mu: float
    K: float
    h: float
    c0: float
    kernel: str = "gaussian"
    dim: int = 2
    periodic_x: tuple | None = None
    body_force: tuple = (0.0, 0.0, 0.0)
    D: float = 0.0
    r0: float | None = None
    n1: int = 12
    n2: int = 4
    viscosity: str = "morris"
    wall_mode: str = "extrapolated"
    dt: float | None = None  # fixed dt, or None for the adaptive one
    density_diffusion: float = 0.0  # delta (the coefficient is delta h c0)
    shifting: float = 0.0  # A of the shift -A h |v| dt grad C
    shift_max: float = math.inf  # [m]
    morris_regularisation: float = 0.001  # eta^2 / h^2 of the Morris term (warpsph's default)

    @property
    def nu(self):
        return self.mu / self.rho0


def rates(state: State, params: Params, v=None, x=None, drho=None):
    """Wall velocities, then (acceleration, density rate) at the given stage.

    Returns (v_with_walls, acc, drho_dt).
    """
    P = params
    x = state.x if x is None else x
    v = state.v if v is None else v
    drho = state.drho if drho is None else drho
    v = wall_velocity(x, v, state.kind, state.v_wall, P.h, P.kernel, P.dim, P.periodic_x,
                      P.wall_mode)
    rho = P.rho0 + drho
    p = pressure(drho, P.rho0, P.K)
    acc = acceleration(x, v, state.m, rho, p, state.kind, P.mu, P.h, P.kernel, P.dim,
                       P.periodic_x, viscosity=P.viscosity, body_force=P.body_force,
                       D=P.D, r0=P.r0, n1=P.n1, n2=P.n2, morris_regularisation=P.morris_regularisation)
    dr = density_rate(x, v, state.m, state.kind, P.h, P.kernel, P.dim, P.periodic_x, v_wall=state.v_wall)
    if P.density_diffusion:
        dr = dr + density_diffusion(x, drho, state.m, rho, state.kind, P.h, P.density_diffusion * P.h * P.c0,
                                    P.kernel, P.dim, P.periodic_x)
    return v, acc, dr


def pc_stages(state: State, params: Params):
    """The predictor-corrector of one step without the shift: (xs, x1, v1, dr1, dt), xs the
    predicted positions (where the shift's gradient is taken), x1 / v1 / dr1 the state n+1
    before any shift and the positions' wrap."""
    P = params
    kind = state.kind
    fl = (kind == FLUID)[:, None]
    dens = (kind == FLUID) | (kind == WALL)

    # 1. rates at n, dt from a^n
    vn, an, rn = rates(state, P)
    if P.dt is not None:
        dt = float(P.dt)
    else:
        amax = float(np.max(np.linalg.norm(an[kind == FLUID], axis=1), initial=0.0))
        dt = time_step(amax, P.h, P.nu, P.c0)
    h2 = 0.5 * dt
    xn, drn = state.x, state.drho

    # 2. predictor
    xs = wrap_positions(np.where(fl, xn + h2 * vn, xn), P.periodic_x)
    vs = np.where(fl, vn + h2 * an, vn)
    drs = np.where(dens, drn + h2 * rn, drn)

    # 3. rates at the predicted state
    vs, a_s, r_s = rates(state, P, v=vs, x=xs, drho=drs)

    # 4. corrector
    vc = np.where(fl, vn + h2 * a_s, vs)
    drc = np.where(dens, drn + h2 * r_s, drn)
    xc = np.where(fl, xn + h2 * vc, xn)

    # 5. extrapolation to n+1
    v1 = np.where(fl, 2.0 * vc - vn, vs)
    dr1 = np.where(dens, 2.0 * drc - drn, drn)
    x1 = np.where(fl, 2.0 * xc - xn, xn)
    return xs, x1, v1, dr1, dt


def pc_step(state: State, params: Params):
    """One predictor-corrector step (Monaghan 1994) per docs/physics.md.

    Fluid particles integrate x, v and drho; WALL particles integrate drho only (fixed
    position, velocity from the wall model, stored as set at the predicted stage);
    ENTRY/EXIT/INACTIVE particles are left unchanged (the spec gives them no update).
    Returns (new_state, dt).
    """
    P = params
    kind = state.kind
    xs, x1, v1, dr1, dt = pc_stages(state, P)
    if P.shifting:
        grad_c = concentration_gradient(xs, state.m, P.rho0, kind, P.h, P.kernel, P.dim, P.periodic_x)
        x1 = np.where((kind == FLUID)[:, None], x1 + shift(grad_c, v1, dt, P.shifting, P.h, P.shift_max), x1)
    x1 = wrap_positions(x1, P.periodic_x)
    new = State(x1, v1, dr1, state.m.copy(), kind.copy(), state.v_wall.copy(),
                state.time + dt)
    return new, dt


# --------------------------------------------------------------------------- builder
@dataclass
class Channel:
    x: np.ndarray
    kind: np.ndarray
    m: np.ndarray
    dx: float
    h: float
    periodic_x: tuple
    n_layers: int
    gap: float
    kernel: str
    rho0: float


def channel(n_across, n_along, gap, n_layers=None, h_factor=1.1, kernel="gaussian",
            rho0=1000.0):
    """Periodic plane channel: fluid rows at y = (k+0.5)dx, k < n_across, x = (i+0.5)dx,
    i < n_along, dx = gap/n_across, L_x = n_along dx; n_layers (default ceil(support/dx))
    rows of WALL dummies at y = -(k+0.5)dx and gap + (k+0.5)dx; m = rho0 dx^2.
    Order: fluid first (row by row in y), then the lower walls, then the upper walls.
    """
    dx = gap / n_across
    h = h_factor * dx
    if n_layers is None:
        n_layers = int(math.ceil(support_radius(h, kernel) / dx - 1e-12))
    xs = (np.arange(n_along) + 0.5) * dx
    ys_f = (np.arange(n_across) + 0.5) * dx
    ys_lo = -(np.arange(n_layers) + 0.5) * dx
    ys_hi = gap + (np.arange(n_layers) + 0.5) * dx

    def rows(ys):
        yy, xx = np.meshgrid(ys, xs, indexing="ij")
        return np.stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)], axis=1)

    pf, plo, phi = rows(ys_f), rows(ys_lo), rows(ys_hi)
    x = np.concatenate([pf, plo, phi])
    kind = np.concatenate([np.full(len(pf), FLUID), np.full(len(plo) + len(phi), WALL)])
    m = np.full(len(x), rho0 * dx * dx)
    return Channel(x, kind.astype(np.int32), m, dx, h, (0.0, n_along * dx), n_layers, gap,
                   kernel, rho0)


def morris_c0(F, gap, nu, delta=0.01):
    """c0 from Morris et al. (1997): c0^2 = max(V^2, nu V/L, F L)/delta, V = F L^2/(8 nu)."""
    V = F * gap * gap / (8.0 * nu)
    return math.sqrt(max(V * V, nu * V / gap, F * gap) / delta), V


def poiseuille_state_params(n_across, n_along, gap=1e-3, body_force=2e-4, nu=1e-6,
                            rho0=1000.0, h_factor=1.1, kernel="gaussian",
                            viscosity="morris", wall_mode="extrapolated", dt=None):
    """Fluid at rest between walls at rest, with the Morris-criteria defaults."""
    ch = channel(n_across, n_along, gap, h_factor=h_factor, kernel=kernel, rho0=rho0)
    c0, V = morris_c0(body_force, gap, nu)
    n = len(ch.x)
    st = State(ch.x.copy(), np.zeros((n, 3)), np.zeros(n), ch.m.copy(), ch.kind.copy(),
               np.zeros((n, 3)))
    pa = Params(rho0=rho0, mu=nu * rho0, K=rho0 * c0 * c0, h=ch.h, c0=c0, kernel=kernel,
                dim=2, periodic_x=ch.periodic_x, body_force=(body_force, 0.0, 0.0),
                D=V * V, r0=ch.dx, viscosity=viscosity, wall_mode=wall_mode, dt=dt)
    return st, pa, ch


def morris_series(y, t, F, L, nu, n_terms=200):
    """Startup Poiseuille flow (Morris et al. 1997)."""
    y = np.asarray(y, dtype=np.float64)
    u = F / (2.0 * nu) * y * (L - y)
    for n in range(n_terms):
        k = 2 * n + 1
        u = u - (4.0 * F * L * L / (nu * math.pi**3 * k**3) * np.sin(math.pi * y * k / L)
                 * math.exp(-k * k * math.pi**2 * nu * t / (L * L)))
    return u


__all__ = ["State", "Params", "rates", "pc_step", "Channel", "channel", "morris_c0", "poiseuille_state_params",
           "morris_series"]
