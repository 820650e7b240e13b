"""Plain-numpy O(N^2) references of the delta_plus and tvf schemes' kernels (warpsph/kernels/
delta_plus.py, transport_velocity.py, tvf_state.py, kick_drift_kick.py), in the style of
tests/reference.py, on which they build: Sun et al.'s shifting gradient and its ramp next to
entry/exit layers, summation density, the dummies' state from the fluid, the transport
acceleration, the A term, one tvf evaluation and its kick-drift-kick step, and the delta_plus
predictor-corrector step. Imports neither warp nor warpsph."""

from __future__ import annotations

import math

import numpy as np

from reference import (FLUID, INACTIVE, WALL, acceleration, concentration_gradient, density_diffusion, density_rate,
                       grad_w, kernel_w, pair_vectors, pressure, shift, support_radius, time_step, wall_velocity,
                       wrap_positions)
from reference_step import State

ENTRY, EXIT = 2, 3


# --------------------------------------------------------------------------- delta+
def sun_shifting_gradient(x, m, rho0, kind, h, dx, ratio=0.2, name="gaussian", dim=2, periodic_x=None):
    """sum_j [1 + R (W_ij / W(dx))^4] (m_j / rho0) grad_i W_ij over every active j (Sun et al. 2017)."""
    g = grad_w(x, h, name, dim, periodic_x, kind)
    _, r = pair_vectors(x, periodic_x)
    s = kernel_w(r, h, name, dim) / float(kernel_w(np.array(dx), h, name, dim))
    vol = np.asarray(m, np.float64) / rho0
    return np.einsum("j,ij,ijk->ik", vol, 1.0 + ratio * s**4, g)


def port_ramp(x, kind, h, name="gaussian", periodic_x=None):
    """min(1, r / support) with r the distance of each row to the nearest ENTRY/EXIT row (1 where
    none is within the support): the factor of the shift next to the open boundaries' layers."""
    kind = np.asarray(kind)
    _, r = pair_vectors(x, periodic_x)
    support = support_radius(h, name)
    r = np.where(((kind == ENTRY) | (kind == EXIT))[None, :] & (r > 0), r, np.inf)
    return np.minimum(1.0, r.min(axis=1) / support)


def wall_tangential(grad, x, m, kind, h, name="gaussian", dim=2, periodic_x=None):
    """``grad`` less min(1, 2 (1 - r_w / support)) of its component along n, per fluid row: r_w the
    distance to the nearest WALL row within the support, n the direction of sum_walls m_j
    grad_i W_ij (rows without a wall within the support keep ``grad``)."""
    kind = np.asarray(kind)
    _, r = pair_vectors(x, periodic_x)
    support = support_radius(h, name)
    wall = (kind == WALL)[None, :] & (r > 0) & (r < support)
    g = grad_w(x, h, name, dim, periodic_x, kind)
    direction = np.einsum("j,ij,ijk->ik", np.asarray(m, np.float64), wall, g)
    length = np.linalg.norm(direction, axis=1)
    n = direction / np.where(length > 0, length, 1.0)[:, None]
    closeness = np.max(np.where(wall, 1.0 - r / support, 0.0), axis=1)
    fraction = np.where(length > 0, np.minimum(1.0, 2.0 * closeness), 0.0)
    return grad - (fraction * np.sum(grad * n, axis=1))[:, None] * n


def delta_plus_gradient(x, m, rho0, kind, h, dx, ratio=0.2, name="gaussian", dim=2, periodic_x=None,
                        tangential=False):
    """The delta_plus schemes' shifting gradient: Sun's (with ``tangential``, as
    delta_plus_tangential, without its wall-normal part next to walls), ramped off at ports."""
    grad = sun_shifting_gradient(x, m, rho0, kind, h, dx, ratio, name, dim, periodic_x)
    if tangential:
        grad = wall_tangential(grad, x, m, kind, h, name, dim, periodic_x)
    return grad * port_ramp(x, kind, h, name, periodic_x)[:, None]


def delta_plus_pc_step(state: State, P, dx, speed_before: float, ratio=0.2, tangential=False):
    """One delta_plus step: tests/reference_step.pc_stages's predictor-corrector with the density
    diffusion, and Sun's shift -A h U dt grad_sun (the gradient at the predicted positions, with
    ``tangential`` without its wall-normal part next to walls, ramped next to entry/exit rows)
    with U = ``speed_before``, the max |v| of the non-wall rows over the steps before this one
    (the solver's read-back, without a grid rebuild between).
    Returns (new_state, dt, speed_after)."""
    from reference_step import pc_stages

    kind = state.kind
    fl = (kind == FLUID)[:, None]
    xs, x1, v1, dr1, dt = pc_stages(state, P)
    grad = delta_plus_gradient(xs, state.m, P.rho0, kind, P.h, dx, ratio, P.kernel, P.dim, P.periodic_x,
                               tangential)
    speed = np.tile([speed_before, 0.0, 0.0], (len(v1), 1))
    x1 = np.where(fl, x1 + shift(grad, speed, dt, P.shifting, P.h, P.shift_max), x1)
    moving = (kind != WALL) & (kind != INACTIVE)
    speed_after = max(speed_before, float(np.max(np.linalg.norm(v1[moving], axis=1), initial=0.0)))
    new = State(wrap_positions(x1, P.periodic_x), v1, dr1, state.m.copy(), kind.copy(), state.v_wall.copy(),
                state.time + dt)
    return new, dt, speed_after


# --------------------------------------------------------------------------- tvf
def lattice_sum(h, dx, name="gaussian", dim=2):
    """sum_j W(|x_j|) dx^dim over the square lattice of spacing dx, origin included."""
    n = int(math.ceil(support_radius(h, name) / dx)) + 1
    k = np.arange(-n, n + 1) * dx
    grids = np.meshgrid(*([k] * dim), indexing="ij")
    r = np.sqrt(sum(g * g for g in grids))
    return float(kernel_w(r, h, name, dim).sum() * dx**dim)


def summation_density(x, drho, m, kind, h, rho0, scale, name="gaussian", dim=2, periodic_x=None):
    """FLUID rows: scale * sum_j m_j W_ij - rho0 (j = i and every active j); others keep ``drho``."""
    kind = np.asarray(kind)
    _, r = pair_vectors(x, periodic_x)
    active = kind != INACTIVE
    w = kernel_w(r, h, name, dim) * active[None, :]
    out = np.array(drho, dtype=np.float64)
    fluid = kind == FLUID
    out[fluid] = scale * (w @ np.asarray(m, np.float64))[fluid] - rho0
    return out


def density_of_pressure(p, rho0, K):
    """Eq. 7 inverted: drho = rho0 p / (K - p)."""
    p = np.asarray(p, np.float64)
    return rho0 * p / (K - p)


def wall_state(x, v, p, drho, kind, v_wall, h, rho0, K, name="gaussian", dim=2, periodic_x=None):
    """(v, p, drho) with WALL rows set from their FLUID/ENTRY/EXIT neighbours: v = 2 v_wall -
    <v>, p = <p> (Shepard averages), drho = eq. 7 inverted; a wall with none keeps v_wall, p, drho."""
    kind = np.asarray(kind)
    _, r = pair_vectors(x, periodic_x)
    w = kernel_w(r, h, name, dim) * ((kind != WALL) & (kind != INACTIVE))[None, :]
    den = w.sum(axis=1)
    v, p, drho = (np.array(a, dtype=np.float64) for a in (v, p, drho))
    wall = kind == WALL
    has = wall & (den > 0)
    v[wall] = v_wall[wall]
    v[has] = 2.0 * v_wall[has] - (w @ v)[has] / den[has, None]
    p_avg = (w @ p)[has] / den[has]
    p[has] = p_avg
    drho[has] = density_of_pressure(p_avg, rho0, K)
    return v, p, drho


def transport_acceleration(x, m, rho, kind, pb, h, name="gaussian", dim=2, periodic_x=None):
    """a_b,i = -p_b sum_j m_j (1/rho_i^2 + 1/rho_j^2) grad_i W_ij over every active j, FLUID rows
    (Adami, Hu & Adams 2013); zero elsewhere."""
    g = grad_w(x, h, name, dim, periodic_x, kind)
    inv = 1.0 / np.asarray(rho, np.float64) ** 2
    a = -pb * np.einsum("j,ij,ijk->ik", np.asarray(m, np.float64), inv[:, None] + inv[None, :], g)
    a[np.asarray(kind) != FLUID] = 0.0
    return a


def transport_stress(x, v, dv, m, rho, kind, h, name="gaussian", dim=2, periodic_x=None):
    """sum_{j fluid} m_j (A_i/rho_i^2 + A_j/rho_j^2) . grad_i W_ij with A = rho v (x) dv
    (A^ab = rho v^a dv^b, contracted on b), FLUID rows; zero elsewhere."""
    kind = np.asarray(kind)
    g = grad_w(x, h, name, dim, periodic_x, kind) * (kind == FLUID)[None, :, None]
    rho = np.asarray(rho, np.float64)
    v, dv, m = (np.asarray(a, np.float64) for a in (v, dv, m))
    S = (rho[:, None, None] * v[:, :, None] * dv[:, None, :]) / (rho**2)[:, None, None]
    out = np.einsum("j,iab,ijb->ia", m, S, g) + np.einsum("j,jab,ijb->ia", m, S, g)
    out[kind != FLUID] = 0.0
    return out


def tvf_evaluation(state: State, P, x, v, drho, dv, pb, dx, a_coefficient=1.0):
    """One tvf evaluation in the kernels' order: summation density, the dummies' state, then the
    rates. Returns (v, drho, p, acc, a_b): v and drho as the evaluation leaves them."""
    kind = state.kind
    pk = dict(name=P.kernel, dim=P.dim, periodic_x=P.periodic_x)
    scale = 1.0 / lattice_sum(P.h, dx, P.kernel, P.dim)
    drho = summation_density(x, drho, state.m, kind, P.h, P.rho0, scale, **pk)
    p = pressure(drho, P.rho0, P.K)
    v, p, drho = wall_state(x, v, p, drho, kind, state.v_wall, P.h, P.rho0, P.K, **pk)
    rho = P.rho0 + drho
    acc = acceleration(x, v, state.m, rho, p, kind, P.mu, P.h, P.kernel, P.dim, P.periodic_x, viscosity="morris",
                       body_force=P.body_force, D=P.D, r0=P.r0, n1=P.n1, n2=P.n2,
                       morris_regularisation=P.morris_regularisation)
    acc = acc + a_coefficient * transport_stress(x, v, dv, state.m, rho, kind, P.h, **pk)
    a_b = transport_acceleration(x, state.m, rho, kind, pb, P.h, **pk)
    a_b = a_b * port_ramp(x, kind, P.h, P.kernel, P.periodic_x)[:, None]
    acc[kind != FLUID] = 0.0
    return v, drho, p, acc, a_b


def kdk_step(state: State, P, pb, dx, carry=None):
    """One kick-drift-kick step of the tvf scheme. ``carry`` = (acc, a_b) of the last evaluation;
    None evaluates at n first (with v~ - v = 0). Returns (new_state, dt, carry, dv)."""
    kind = state.kind
    fl = (kind == FLUID)[:, None]
    if carry is None:
        v, drho, _, acc, a_b = tvf_evaluation(state, P, state.x, state.v, state.drho, np.zeros_like(state.v), pb, dx)
        state = State(state.x, v, drho, state.m, kind, state.v_wall, state.time)
        carry = (acc, a_b)
    acc, a_b = carry
    dt = float(P.dt) if P.dt is not None else time_step(
        float(np.max(np.linalg.norm(acc[kind == FLUID], axis=1), initial=0.0)), P.h, P.nu, P.c0)
    h2 = 0.5 * dt
    v_half = np.where(fl, state.v + h2 * acc, state.v)
    dv = np.where(fl, h2 * a_b, 0.0)
    moving = (kind == ENTRY) | (kind == EXIT)
    x1 = np.where(fl, state.x + dt * (v_half + dv), np.where(moving[:, None], state.x + dt * state.v, state.x))
    x1 = wrap_positions(x1, P.periodic_x)
    v2, drho2, _, acc2, a_b2 = tvf_evaluation(state, P, x1, v_half, state.drho, dv, pb, dx)
    v1 = np.where(fl, v2 + h2 * acc2, v2)
    new = State(x1, v1, drho2, state.m.copy(), kind.copy(), state.v_wall.copy(), state.time + dt)
    return new, dt, (acc2, a_b2), dv


__all__ = ["sun_shifting_gradient", "port_ramp", "wall_tangential", "delta_plus_gradient", "delta_plus_pc_step",
           "lattice_sum", "summation_density", "density_of_pressure", "wall_state", "transport_acceleration", "transport_stress", "tvf_evaluation",
           "kdk_step", "concentration_gradient", "density_rate", "density_diffusion", "wall_velocity"]
