"""Plain-numpy O(N^2) brute-force references for the formulas of docs/physics.md.

Written independently of warpsph's Warp kernels (this module imports neither warp nor
warpsph).  Everything is float64 and meant for small N (a few hundred particles): every
function builds dense (N, N) / (N, N, 3) pair arrays.

Conventions (docs/physics.md):
  * positions x and velocities v are (N, 3) arrays; in 2D (dim=2) z = 0;
  * kind is an (N,) int array with FLUID=0, WALL=1, ENTRY=2, EXIT=3, INACTIVE=4;
    inactive particles are never neighbours and get zero rates;
  * periodic_x is None, (x_min, L_x) for a box periodic along x, or one entry per axis
    ((lo, L) or None for x, y and z) for a box periodic along any of them: x_ij uses the
    minimum image along each periodic axis, x_ij -= L round(x_ij / L), and positions are
    wrapped into [lo, lo + L) there;
  * x_ij = x_i - x_j, v_ij = v_i - v_j, grad_i W_ij = dW/dr(r_ij) x_ij / r_ij (0 at r = 0);
  * the kernels vanish for r >= support (the Gaussian is truncated at 3h without
    renormalisation).
"""

from __future__ import annotations

import math
import numpy as np

FLUID, WALL, ENTRY, EXIT, INACTIVE = 0, 1, 2, 3, 4

KERNELS = ("gaussian", "cubic_spline", "wendland_c2")


# --------------------------------------------------------------------------- kernels
def support_radius(h, name="gaussian"):
    """Support radius: 3h for the Gaussian, 2h for the cubic spline and Wendland C2."""
    if name == "gaussian":
        return 3.0 * h
    if name in ("cubic_spline", "wendland_c2"):
        return 2.0 * h
    raise ValueError(f"unknown kernel {name!r}")


def _factor(h, name, dim):
    if dim not in (2, 3):
        raise ValueError("dim must be 2 or 3")
    if name == "gaussian":
        return 1.0 / (math.pi * h**2) if dim == 2 else 1.0 / (math.pi**1.5 * h**3)
    if name == "cubic_spline":
        return 10.0 / (7.0 * math.pi * h**2) if dim == 2 else 1.0 / (math.pi * h**3)
    if name == "wendland_c2":
        return 7.0 / (4.0 * math.pi * h**2) if dim == 2 else 21.0 / (16.0 * math.pi * h**3)
    raise ValueError(f"unknown kernel {name!r}")


def kernel_w(r, h, name="gaussian", dim=2):
    """W(r, h) per the table of docs/physics.md; 0 for r >= support."""
    r = np.asarray(r, dtype=np.float64)
    a = _factor(h, name, dim)
    q = r / h
    if name == "gaussian":
        w = a * np.exp(-q * q)
        return np.where(q < 3.0, w, 0.0)
    if name == "cubic_spline":
        inner = a * (1.0 - 1.5 * q**2 + 0.75 * q**3)
        outer = a * 0.25 * (2.0 - q) ** 3
        return np.where(q < 1.0, inner, np.where(q < 2.0, outer, 0.0))
    if name == "wendland_c2":
        w = a * (1.0 - 0.5 * q) ** 4 * (2.0 * q + 1.0)
        return np.where(q < 2.0, w, 0.0)
    raise ValueError(f"unknown kernel {name!r}")


def kernel_dwdr(r, h, name="gaussian", dim=2):
    """dW/dr(r, h); 0 for r >= support."""
    r = np.asarray(r, dtype=np.float64)
    a = _factor(h, name, dim)
    q = r / h
    if name == "gaussian":
        d = a * (-2.0 * q) * np.exp(-q * q) / h
        return np.where(q < 3.0, d, 0.0)
    if name == "cubic_spline":
        inner = a * (-3.0 * q + 2.25 * q**2) / h
        outer = -0.75 * a * (2.0 - q) ** 2 / h
        return np.where(q < 1.0, inner, np.where(q < 2.0, outer, 0.0))
    if name == "wendland_c2":
        # d/dq [(1-q/2)^4 (2q+1)] = -5 q (1-q/2)^3
        d = -5.0 * a * q * (1.0 - 0.5 * q) ** 3 / h
        return np.where(q < 2.0, d, 0.0)
    raise ValueError(f"unknown kernel {name!r}")


# --------------------------------------------------------------------------- pairs
def periodic_axes(periodic_x):
    """[(axis, lo, L)] of the periodic axes of ``periodic_x`` (see the module docstring)."""
    if periodic_x is None:
        return []
    entries = list(periodic_x)
    if len(entries) == 2 and all(np.isscalar(v) for v in entries):
        return [(0, float(entries[0]), float(entries[1]))]
    return [(a, float(e[0]), float(e[1])) for a, e in enumerate(entries) if e is not None]


def min_image(d, periodic_x):
    """Apply the minimum image along the periodic axes to an array of difference vectors (..., 3)."""
    d = np.array(d, dtype=np.float64, copy=True)
    for axis, _, length in periodic_axes(periodic_x):
        d[..., axis] -= length * np.round(d[..., axis] / length)
    return d


def wrap_positions(x, periodic_x):
    """Wrap the periodic coordinates into [lo, lo + L)."""
    x = np.array(x, dtype=np.float64, copy=True)
    for axis, lo, length in periodic_axes(periodic_x):
        w = np.mod(x[:, axis] - lo, length)
        w = np.where(w >= length, w - length, w)  # np.mod(-tiny, L) can round to L
        x[:, axis] = lo + w
    return x


def pair_vectors(x, periodic_x=None):
    """xij[i, j] = x_i - x_j (minimum image), r[i, j] = |xij|."""
    x = np.asarray(x, dtype=np.float64)
    xij = min_image(x[:, None, :] - x[None, :, :], periodic_x)
    r = np.sqrt(np.sum(xij * xij, axis=-1))
    return xij, r


def _active_mask(kind, n):
    if kind is None:
        return np.ones(n, dtype=bool)
    return np.asarray(kind) != INACTIVE


def _pair_mask(kind, n):
    """mask[i, j]: both active and i != j."""
    act = _active_mask(kind, n)
    m = act[:, None] & act[None, :]
    np.fill_diagonal(m, False)
    return m


def w_matrix(x, h, name="gaussian", dim=2, periodic_x=None, kind=None):
    """W_ij as (N, N) (W_ii = W(0) kept); rows/columns of inactive particles zeroed."""
    _, r = pair_vectors(x, periodic_x)
    w = kernel_w(r, h, name, dim)
    act = _active_mask(kind, len(x))
    return w * (act[:, None] & act[None, :])


def grad_w(x, h, name="gaussian", dim=2, periodic_x=None, kind=None):
    """grad_i W_ij as (N, N, 3); zero on the diagonal, beyond support and for inactive."""
    xij, r = pair_vectors(x, periodic_x)
    n = len(x)
    mask = _pair_mask(kind, n) & (r > 0.0)
    dw = kernel_dwdr(r, h, name, dim)
    with np.errstate(divide="ignore", invalid="ignore"):
        fac = np.where(mask, dw / np.where(r > 0.0, r, 1.0), 0.0)
    return fac[:, :, None] * xij


# --------------------------------------------------------------------------- models
def pressure(drho, rho0, K):
    """Eq. 7: p = K (1 - rho0/rho) = K drho / (rho0 + drho)."""
    drho = np.asarray(drho, dtype=np.float64)
    return K * drho / (rho0 + drho)


def wall_velocity(x, v, kind, v_wall, h, name="gaussian", dim=2, periodic_x=None,
                  mode="extrapolated", wall_offset=None, nu=None, body_force=(0.0, 0.0, 0.0)):
    """Velocities with the WALL rows replaced by the dummy-velocity model.

    prescribed:   v_i = v_wall,i
    extrapolated: v_i = 2 v_wall,i - vt_i, vt_i = sum_{j not wall} v_j W_ij / sum W_ij over
                  fluid/entry/exit neighbours in the support; v_wall,i if none.
    second_order: with s_i = wall_offset_i, d = |s_i|, n = s_i / d and y_j = (x_j - x_i).n - d
                  (weights W_ij over the same neighbours): v_i = v_wall,i - (d / <y>) (vt_i -
                  v_wall,i) + beta d (<y^2> / <y> + d), beta = -(g - (g.n) n) / (2 nu);
                  extrapolated where s_i = 0, v_wall,i without neighbours or with <y> <= 0.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.array(v, dtype=np.float64, copy=True)
    kind = np.asarray(kind)
    n = len(x)
    v_wall = np.broadcast_to(np.asarray(v_wall, dtype=np.float64), (n, 3))
    wall = kind == WALL
    if mode == "prescribed":
        v[wall] = v_wall[wall]
        return v
    if mode not in ("extrapolated", "second_order"):
        raise ValueError(f"unknown wall mode {mode!r}")
    xij, r = pair_vectors(x, periodic_x)
    w = kernel_w(r, h, name, dim)
    src = (kind != WALL) & (kind != INACTIVE)
    w = w * src[None, :]
    den = w.sum(axis=1)
    num = w @ np.asarray(v, dtype=np.float64)
    has = den > 0.0
    vt = np.zeros_like(v)
    vt[has] = num[has] / den[has][:, None]
    new = np.where(has[:, None], 2.0 * v_wall - vt, v_wall)
    if mode == "second_order":
        g = np.asarray(body_force, dtype=np.float64)
        for i in np.flatnonzero(wall):
            d = np.linalg.norm(wall_offset[i])
            if d == 0.0:
                continue
            normal = wall_offset[i] / d
            y = -(xij[i] @ normal) - d          # x_ij = x_i - x_j
            y_sum, y2_sum = (w[i] * y).sum(), (w[i] * y * y).sum()
            if not (den[i] > 0.0 and y_sum > 0.0):
                new[i] = v_wall[i]
                continue
            beta = -(g - (g @ normal) * normal) / (2.0 * nu)
            new[i] = v_wall[i] - (d * den[i] / y_sum) * (vt[i] - v_wall[i]) + beta * d * (y2_sum / y_sum + d)
    v[wall] = new[wall]
    return v


def density_rate(x, v, m, kind, h, name="gaussian", dim=2, periodic_x=None, v_wall=None):
    """Eq. 8: drho_i/dt = sum_j m_j v_ij . grad_i W_ij, for every non-inactive i.

    ``v_wall``: when given, WALL rows take these (prescribed) velocities in this sum,
    whatever the dummy-velocity model gave them for the viscous term."""
    v = np.array(v, dtype=np.float64)
    if v_wall is not None:
        wall = np.asarray(kind) == WALL
        v[wall] = np.asarray(v_wall, dtype=np.float64)[wall]
    m = np.asarray(m, dtype=np.float64)
    g = grad_w(x, h, name, dim, periodic_x, kind)
    vij = v[:, None, :] - v[None, :, :]
    rate = np.einsum("j,ijk,ijk->i", m, vij, g)
    rate[~_active_mask(kind, len(x))] = 0.0
    return rate


def density_diffusion(x, drho, m, rho, kind, h, coefficient, name="gaussian", dim=2, periodic_x=None):
    """Molteni & Colagrossi (2009): coefficient * 2 sum_j V_j (rho_i - rho_j) x_ij . grad_i W_ij / r^2
    over FLUID-FLUID pairs (``coefficient`` = delta h c0); zero for other particles."""
    d, r = pair_vectors(x, periodic_x)
    g = grad_w(x, h, name, dim, periodic_x, kind)
    fluid = np.asarray(kind) == FLUID
    pair = fluid[:, None] & fluid[None, :] & (r > 0) & (r < support_radius(h, name))
    with np.errstate(divide="ignore", invalid="ignore"):
        term = np.where(pair, np.einsum("ijk,ijk->ij", d, g) / np.where(r > 0, r * r, 1.0), 0.0)
    vol = np.asarray(m, np.float64) / np.asarray(rho, np.float64)
    drho = np.asarray(drho, np.float64)
    return coefficient * 2.0 * np.einsum("j,ij,ij->i", vol, drho[:, None] - drho[None, :], term)


def summation_density(x, drho, m, kind, h, rho0, name="gaussian", dim=2, periodic_x=None):
    """drho of the density re-initialisation: sum_j m_j W_ij - rho0 (j = i included, all active j)
    for FLUID rows; other rows keep ``drho``."""
    w = w_matrix(x, h, name, dim, periodic_x, kind)
    _, r = pair_vectors(x, periodic_x)
    w = np.where(r > 0, w, 0.0)  # self term added below, once
    m = np.asarray(m, np.float64)
    total = w @ m + m * kernel_w(np.zeros(1), h, name, dim)[0]
    out = np.array(drho, dtype=np.float64)
    fluid = np.asarray(kind) == FLUID
    out[fluid] = total[fluid] - rho0
    return out


def concentration_gradient(x, m, rho0, kind, h, name="gaussian", dim=2, periodic_x=None):
    """grad C_i = sum_j (m_j / rho0) grad_i W_ij over all active j (the shifting gradient)."""
    g = grad_w(x, h, name, dim, periodic_x, kind)
    vol = np.asarray(m, np.float64) / rho0
    return np.einsum("j,ijk->ik", vol, g)


def shift(grad_c, v, dt, coefficient, h, shift_max):
    """-A h |v| dt grad C per particle, its length capped at shift_max [m]."""
    d = -(coefficient * h * dt) * np.linalg.norm(v, axis=1)[:, None] * grad_c
    length = np.linalg.norm(d, axis=1)
    scale = np.where(length > shift_max, shift_max / np.where(length > 0, length, 1.0), 1.0)
    return d * scale[:, None]


def strain_rate(x, v, m, rho, kind, h, name="gaussian", dim=2, periodic_x=None):
    """Eq. 10 as (N, 3, 3), for every non-inactive particle (zero rows for inactive).

    eps^ab = sum_j (m_j/rho_j)[v_ji^b d_a W + v_ji^a d_b W] - 2/3 delta^ab sum_j (m_j/rho_j) v_ji.grad W
    In 2D the z-gradient is zero, so eps_xz = eps_yz = 0 and eps_zz = -(2/3) div, the same formula
    applied to the (2, 2) entry; only the upper 2x2 block enters the 2D momentum equation.
    """
    v = np.asarray(v, dtype=np.float64)
    vol = np.asarray(m, dtype=np.float64) / np.asarray(rho, dtype=np.float64)
    g = grad_w(x, h, name, dim, periodic_x, kind)
    vji = v[None, :, :] - v[:, None, :]
    t = np.einsum("j,ija,ijb->iab", vol, g, vji)  # t[a, b] = sum vol g^a v^b
    div = np.einsum("j,ijk,ijk->i", vol, vji, g)
    eps = t + np.transpose(t, (0, 2, 1)) - (2.0 / 3.0) * div[:, None, None] * np.eye(3)
    eps[~_active_mask(kind, len(x))] = 0.0
    return eps


def acceleration(x, v, m, rho, p, kind, mu, h, name="gaussian", dim=2, periodic_x=None,
                 viscosity="morris", eps=None, body_force=(0.0, 0.0, 0.0), D=0.0,
                 r0=None, n1=12, n2=4, morris_regularisation=0.01):
    """Eq. 9 for fluid particles (zero rows for every other kind).

    a_i = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2) grad_i W_ij + visc_i + F
          + sum_{j wall, r_ij < r0} D[(r0/r)^n1 - (r0/r)^n2] x_ij / r^2
    viscosity "morris": visc_i = sum_j m_j (mu_i+mu_j)(x_ij.grad_i W_ij)/(rho_i rho_j (r^2+eta^2)) v_ij,
                        eta^2 = morris_regularisation h^2 (0.01 h^2 in Morris et al.)
    viscosity "strain": visc_i^a = sum_j m_j (mu_i eps_i^ab/rho_i^2 + mu_j eps_j^ab/rho_j^2) d_b W_ij
    mu may be a scalar or an (N,) array.  eps (strain scheme) is computed if not given.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(v, dtype=np.float64)
    m = np.asarray(m, dtype=np.float64)
    rho = np.asarray(rho, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    kind = np.asarray(kind)
    n = len(x)
    mu = np.broadcast_to(np.asarray(mu, dtype=np.float64), (n,))
    xij, r = pair_vectors(x, periodic_x)
    g = grad_w(x, h, name, dim, periodic_x, kind)

    # pressure
    pr = p / rho**2
    acc = -np.einsum("j,ij,ijk->ik", m, pr[:, None] + pr[None, :], g)

    # viscosity
    if viscosity == "morris":
        vij = v[:, None, :] - v[None, :, :]
        xg = np.sum(xij * g, axis=-1)
        coef = (m[None, :] * (mu[:, None] + mu[None, :]) * xg
                / (rho[:, None] * rho[None, :] * (r**2 + morris_regularisation * h**2)))
        acc += np.einsum("ij,ijk->ik", coef, vij)
    elif viscosity == "strain":
        if eps is None:
            eps = strain_rate(x, v, m, rho, kind, h, name, dim, periodic_x)
        s = (mu / rho**2)[:, None, None] * eps  # (N, 3, 3)
        acc += np.einsum("j,ijab,ijb->ia", m, s[:, None, :, :] + s[None, :, :, :], g)
    else:
        raise ValueError(f"unknown viscosity scheme {viscosity!r}")

    acc += np.asarray(body_force, dtype=np.float64)[None, :]

    # repulsive wall force (per unit mass), fluid i, wall j, r < r0
    if D != 0.0:
        if r0 is None:
            raise ValueError("r0 (the initial spacing) is needed for the wall force")
        wallj = (kind == WALL)[None, :] & (r < r0) & (r > 0.0)
        rs = np.where(wallj, r, r0)
        f = np.where(wallj, D * ((r0 / rs) ** n1 - (r0 / rs) ** n2) / rs**2, 0.0)
        acc += np.einsum("ij,ijk->ik", f, xij)

    acc[kind != FLUID] = 0.0
    return acc


def time_step(acc_max, h, nu, c0):
    """min(0.25 sqrt(h/|a|max) (eq. 13), 0.125 h^2/nu (eq. 14), 0.25 h/c0)."""
    lim = [math.inf, math.inf, math.inf]
    if acc_max > 0.0:
        lim[0] = 0.25 * math.sqrt(h / acc_max)
    if nu > 0.0:
        lim[1] = 0.125 * h * h / nu
    if c0 > 0.0:
        lim[2] = 0.25 * h / c0
    return min(lim)


# --------------------------------------------------------------------------- probes
def profile(x, v, m, rho, kind, h, name="gaussian", dim=2, periodic_x=None,
            x_probe=0.0, y_samples=()):
    """u(y_k) = sum_{j fluid} (m_j/rho_j) u_j W / sum_{j fluid} (m_j/rho_j) W at (x_probe, y_k)."""
    x = np.asarray(x, dtype=np.float64)
    y_samples = np.asarray(y_samples, dtype=np.float64)
    fl = np.asarray(kind) == FLUID
    probes = np.zeros((len(y_samples), 3))
    probes[:, 0] = x_probe
    probes[:, 1] = y_samples
    d = min_image(probes[:, None, :] - x[None, fl, :], periodic_x)
    w = kernel_w(np.sqrt(np.sum(d * d, axis=-1)), h, name, dim)
    vol = (np.asarray(m, dtype=np.float64) / np.asarray(rho, dtype=np.float64))[fl]
    den = w @ vol
    num = w @ (vol * np.asarray(v, dtype=np.float64)[fl, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)


# --------------------------------------------------------------------------- open boundaries
# docs/open_boundaries.md: a port is a segment p0 + t tangent (0 <= t <= length) with a unit
# flow direction d normal to it; s = (x - p0) . d, t = (x - p0) . tangent.
def layer_fit(q, x, v, drho, kind, direction, tangent, dx, cutoff, along_flow, ds_segment):
    """The from-fluid layer state at the sample point q: weighted least squares over the FLUID
    particles within ``cutoff`` of q and within 3 dx in the port frame, weights
    w = exp(-(ds/dx)^2 - 4 (dt/dx)^2) with ds, dt the frame coordinates of x_j - q over dx.

    Returns (velocity (3,), drho) or None if no fluid is in reach: the velocity and drho of
    the fit linear in dt, at dt = 0 (the weighted mean where the lateral spread is
    degenerate); with ``along_flow`` the velocity of the fit linear in dt and ds, at ds =
    ``ds_segment`` (where that 3x3 system is not degenerate), both solved with
    numpy.linalg.lstsq on the weighted design matrix."""
    dq = x - q
    ds = dq @ direction / dx
    dt = dq @ tangent / dx
    keep = (kind == FLUID) & (np.einsum("ij,ij->i", dq, dq) < cutoff**2) & (ds * ds + dt * dt <= 9.0)
    if not keep.any():
        return None
    ds, dt, vk, dk = ds[keep], dt[keep], v[keep], drho[keep]
    w = np.exp(-ds * ds - 4.0 * dt * dt)
    s0, s1, s2 = w.sum(), (w * dt).sum(), (w * dt * dt).sum()
    sw = np.sqrt(w)
    if s0 * s2 - s1 * s1 > 1e-6 * s0 * s0:
        a = np.column_stack([np.ones_like(dt), dt]) * sw[:, None]
        coef_v = np.linalg.lstsq(a, vk * sw[:, None], rcond=None)[0]
        coef_d = np.linalg.lstsq(a, dk * sw, rcond=None)[0]
        vel, d_fit = coef_v[0], coef_d[0]
    else:
        vel, d_fit = (w[:, None] * vk).sum(0) / s0, (w * dk).sum() / s0
    if along_flow:
        a3 = np.column_stack([np.ones_like(dt), dt, ds])
        m = a3.T @ (w[:, None] * a3)
        if np.linalg.det(m) > 1e-6 * s0**3:
            coef = np.linalg.solve(m, a3.T @ (w[:, None] * vk))
            vel = coef[0] + ds_segment * coef[2]
    return vel, d_fit


def shepard_density(x, drho, kind, h, name="gaussian", dim=2):
    """sum_j W_ij drho_j / sum_j W_ij over the fluid, entry and exit j of every particle i
    (NaN where the sum is empty)."""
    _, r = pair_vectors(x)
    w = kernel_w(r, h, name, dim) * ((kind != WALL) & (kind != INACTIVE))[None, :]
    wsum = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (w @ drho) / wsum


__all__ = [
    "FLUID", "WALL", "ENTRY", "EXIT", "INACTIVE", "KERNELS", "support_radius", "kernel_w",
    "kernel_dwdr", "periodic_axes", "min_image", "wrap_positions", "pair_vectors", "w_matrix", "grad_w",
    "pressure", "wall_velocity", "density_rate", "density_diffusion", "summation_density",
    "concentration_gradient", "shift", "strain_rate", "acceleration", "time_step", "profile",
    "layer_fit", "shepard_density", "port_volume_weight", "open_weighted_volume",
]


def port_volume_weight(x, ports, dx):
    """The weight of ``kernels/open_volume.py`` for points x (N, 2|3): 1 inside the domain,
    clamp(1/2 - s_out/dx, 0, 1) within a port's layers or one dx inside it (s_out: the distance
    outward across the segment; ports: ``OpenPort``s with ``depth`` [m] set on each)."""
    x = np.asarray(x, dtype=np.float64)[:, :2]
    w = np.ones(len(x))
    for port in ports:
        s, t = port.coords(x)
        tol = 1e-6 * port.width
        s_out = -s if port.kind == "inlet" else s
        near = (t >= -tol) & (t <= port.width + tol) & (s_out > -dx) & (s_out < port.depth + dx)
        w[near] = np.minimum(w[near], np.clip(0.5 - s_out[near] / dx, 0.0, 1.0))
    return w


def open_weighted_volume(x, mass, drho, kind, rho0, ports, dx):
    """sum_i w_i m_i / (rho0 + drho_i) over FLUID, ENTRY and EXIT particles (kernels/open_volume.py)."""
    sel = (kind == FLUID) | (kind == ENTRY) | (kind == EXIT)
    w = port_volume_weight(x[sel], ports, dx)
    return float(np.sum(w * mass[sel] / (rho0 + drho[sel])))
