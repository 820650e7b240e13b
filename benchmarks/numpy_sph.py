"""Plain numpy + scipy.spatial.cKDTree implementation of the warpsph step (docs/physics.md).

The CPU baseline for the benchmark: the same full predictor-corrector step as the Warp
solver (neighbour search, dummy-wall velocities, continuity, momentum with the chosen viscous
term and the repulsive wall force, the dt reduction, both stages), vectorised over pair
lists from ``cKDTree.query_pairs`` (periodic along x through ``boxsize``).  No warp, no
warpsph import; written independently of the Warp kernels.

    python benchmarks/numpy_sph.py --across 20 --steps 50
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.spatial import cKDTree

FLUID, WALL, ENTRY, EXIT, INACTIVE = 0, 1, 2, 3, 4


# --------------------------------------------------------------------------- kernels
def support_radius(h, name):
    return 3.0 * h if name == "gaussian" else 2.0 * h


def _factor2d(h, name):
    if name == "gaussian":
        return 1.0 / (math.pi * h * h)
    if name == "cubic_spline":
        return 10.0 / (7.0 * math.pi * h * h)
    if name == "wendland_c2":
        return 7.0 / (4.0 * math.pi * h * h)
    raise ValueError(f"unknown kernel {name!r}")


def kernel_w_dwdr(r, h, name):
    """(W, dW/dr) in 2D, zero for r >= support."""
    a = _factor2d(h, name)
    q = r / h
    if name == "gaussian":
        e = np.exp(-q * q) * (q < 3.0)
        return a * e, a * (-2.0 * q) * e / h
    if name == "cubic_spline":
        inner = q < 1.0
        outer = (q >= 1.0) & (q < 2.0)
        t = np.clip(2.0 - q, 0.0, None)
        w = np.where(inner, a * (1.0 - 1.5 * q * q + 0.75 * q**3), 0.0)
        w = np.where(outer, a * 0.25 * t**3, w)
        d = np.where(inner, a * (-3.0 * q + 2.25 * q * q) / h, 0.0)
        d = np.where(outer, -0.75 * a * t * t / h, d)
        return w, d
    if name == "wendland_c2":
        t = np.clip(1.0 - 0.5 * q, 0.0, None)
        return a * t**4 * (2.0 * q + 1.0), -5.0 * a * q * t**3 / h
    raise ValueError(f"unknown kernel {name!r}")


def morris_series(y, t, F, L, nu, n_terms=200):
    """Morris et al. (1997) start-up Poiseuille series."""
    y = np.asarray(y, dtype=np.float64)
    u = F / (2.0 * nu) * y * (L - y)
    for n in range(n_terms):
        k = 2 * n + 1
        u = u - (4.0 * F * L * L / (nu * math.pi**3 * k**3) * np.sin(math.pi * y * k / L)
                 * math.exp(-k * k * math.pi**2 * nu * t / (L * L)))
    return u


def _segsum(idx, vals, n):
    """sum of vals (P,) or (P, k) into n bins by idx."""
    if vals.ndim == 1:
        return np.bincount(idx, weights=vals, minlength=n)
    return np.stack([np.bincount(idx, weights=vals[:, c], minlength=n)
                     for c in range(vals.shape[1])], axis=1)


class NumpySPH:
    """2D periodic Poiseuille channel, one predictor-corrector step per ``step()``.

    Layout (as tests/reference.py ``channel``): fluid rows at y = (k+0.5)dx, k < n_across,
    x = (i+0.5)dx, i < n_along, dx = gap/n_across, L_x = n_along dx; ceil(support/dx) rows of
    wall dummies below 0 and above gap; m = rho0 dx^2; fluid and walls at rest, drho = 0.
    Defaults (docs/physics.md): c0 from Morris's criteria with delta = 0.01, V = F gap^2/(8nu),
    L = gap; K = rho0 c0^2; D = V^2; r0 = dx; n1 = 12, n2 = 4; Morris's eta^2 = 0.001 h^2.
    Positions are stored as (N, 2) (z = 0 implicitly).
    """

    def __init__(self, n_across, gap=1e-3, n_along=None, body_force=2e-4, nu=1e-6,
                 rho0=1000.0, h_factor=1.1, kernel="gaussian", viscosity="morris",
                 wall_mode="extrapolated", dtype=np.float64, c0=None, K=None, D=None,
                 dt=None, morris_regularisation=0.001):
        self.morris_regularisation = morris_regularisation
        self.dtype = np.dtype(dtype)
        self.kernel = kernel
        self.viscosity = viscosity
        self.wall_mode = wall_mode
        if viscosity not in ("morris", "strain"):
            raise ValueError(f"unknown viscosity scheme {viscosity!r}")
        if wall_mode not in ("prescribed", "extrapolated"):
            raise ValueError(f"unknown wall mode {wall_mode!r}")
        self.gap = float(gap)
        self.n_across = int(n_across)
        self.dx = self.gap / self.n_across
        self.h = h_factor * self.dx
        self.rs = support_radius(self.h, kernel)
        if n_along is None:
            n_along = max(self.n_across, int(math.ceil(2.0 * self.rs / self.dx)) + 1)
        self.n_along = int(n_along)
        self.Lx = self.n_along * self.dx
        if self.Lx <= 2.0 * self.rs:
            raise ValueError("L_x must exceed twice the support radius")
        self.x_min = 0.0
        self.n_layers = int(math.ceil(self.rs / self.dx - 1e-12))
        self.rho0 = float(rho0)
        self.nu = float(nu)
        self.mu = self.nu * self.rho0
        self.F = np.array([body_force, 0.0], dtype=np.float64)
        V = body_force * self.gap**2 / (8.0 * self.nu)
        self.V = V
        if c0 is None:
            c0 = math.sqrt(max(V * V, self.nu * V / self.gap, body_force * self.gap) / 0.01)
        self.c0 = float(c0)
        self.K = self.rho0 * self.c0**2 if K is None else float(K)
        self.D = V * V if D is None else float(D)
        self.r0 = self.dx
        self.n1, self.n2 = 12, 4
        self.fixed_dt = dt

        xs = (np.arange(self.n_along) + 0.5) * self.dx
        rows = [(np.arange(self.n_across) + 0.5) * self.dx,
                -(np.arange(self.n_layers) + 0.5) * self.dx,
                self.gap + (np.arange(self.n_layers) + 0.5) * self.dx]
        pos = []
        for ys in rows:
            yy, xx = np.meshgrid(ys, xs, indexing="ij")
            pos.append(np.stack([xx.ravel(), yy.ravel()], axis=1))
        nf = len(pos[0])
        self.x = np.concatenate(pos).astype(self.dtype)
        n = len(self.x)
        self.kind = np.full(n, WALL, dtype=np.int32)
        self.kind[:nf] = FLUID
        self.m = np.full(n, self.rho0 * self.dx**2, dtype=self.dtype)
        self.v = np.zeros((n, 2), dtype=self.dtype)
        self.v_wall = np.zeros((n, 2), dtype=self.dtype)
        self.drho = np.zeros(n, dtype=self.dtype)
        self.time = 0.0
        self.n_steps = 0
        self.last_dt = None
        self.n_interactions = 0
        self.y_off = self.n_layers * self.dx + self.rs  # shift so that y >= 0 in the tree
        self.box_y = self.gap + 2.0 * self.y_off + 4.0 * self.rs  # no wrap along y
        self._fluid = self.kind == FLUID
        self._wall = self.kind == WALL
        self._dens = self._fluid | self._wall

    @property
    def n_particles(self):
        return int(np.count_nonzero(self.kind != INACTIVE))

    # ------------------------------------------------------------------ pieces
    def wrap(self, x):
        w = np.mod(x[:, 0] - self.x_min, self.Lx)
        w = np.where(w >= self.Lx, w - self.Lx, w)
        x = x.copy()
        x[:, 0] = self.x_min + w
        return x

    def neighbours(self, x):
        """Unordered pairs (i < j) within the support; returns i, j, x_ij, r, W, dW/dr."""
        act = np.flatnonzero(self.kind != INACTIVE)
        pts = np.empty((len(act), 2))
        pts[:, 0] = x[act, 0] - self.x_min
        pts[:, 1] = x[act, 1] + self.y_off
        tree = cKDTree(pts, boxsize=[self.Lx, self.box_y])
        pr = tree.query_pairs(self.rs, output_type="ndarray")
        i, j = act[pr[:, 0]], act[pr[:, 1]]
        xij = (x[i] - x[j]).astype(np.float64)
        xij[:, 0] -= self.Lx * np.round(xij[:, 0] / self.Lx)
        r = np.sqrt(np.einsum("pk,pk->p", xij, xij))
        keep = r < self.rs
        i, j, xij, r = i[keep], j[keep], xij[keep], r[keep]
        w, dw = kernel_w_dwdr(r, self.h, self.kernel)
        self.n_interactions = 2 * len(i)  # directed pairs of this evaluation
        return i, j, xij, r, w, dw

    def wall_velocities(self, v, nb):
        v = v.astype(np.float64, copy=True)
        wall = self._wall
        if self.wall_mode == "prescribed":
            v[wall] = self.v_wall[wall]
            return v
        i, j, _, _, w, _ = nb
        n = len(v)
        src = (self.kind != WALL) & (self.kind != INACTIVE)
        # wall i gathers non-wall j, and wall j gathers non-wall i
        a = wall[i] & src[j]
        b = wall[j] & src[i]
        idx = np.concatenate([i[a], j[b]])
        wt = np.concatenate([w[a], w[b]])
        vs = np.concatenate([v[j[a]], v[i[b]]])
        den = np.bincount(idx, weights=wt, minlength=n)
        num = _segsum(idx, vs * wt[:, None], n)
        has = den > 0.0
        vt = np.zeros_like(num)
        vt[has] = num[has] / den[has][:, None]
        new = np.where(has[:, None], 2.0 * self.v_wall - vt, self.v_wall)
        v[wall] = new[wall]
        return v

    def rates(self, x, v, drho):
        """Wall velocities then (v_with_walls, acceleration, density rate) at one stage."""
        nb = self.neighbours(x)
        v = self.wall_velocities(v, nb)
        i, j, xij, r, w, dw = nb
        n = len(x)
        m = self.m.astype(np.float64)
        drho = drho.astype(np.float64)
        rho = self.rho0 + drho
        p = self.K * drho / rho
        with np.errstate(divide="ignore", invalid="ignore"):
            g = (np.where(r > 0.0, dw / r, 0.0))[:, None] * xij  # grad_i W_ij
        vij = v[i] - v[j]

        # continuity: both directions give m_other v_ij . g, with each dummy at its wall's
        # (prescribed) velocity; the wall model's velocities are for the viscous term only
        v_cont = v.copy()
        v_cont[self._wall] = self.v_wall[self._wall]
        vg = np.einsum("pk,pk->p", v_cont[i] - v_cont[j], g)
        drate = (np.bincount(i, weights=m[j] * vg, minlength=n)
                 + np.bincount(j, weights=m[i] * vg, minlength=n))

        # pressure
        pr = p / rho**2
        fp = (pr[i] + pr[j])[:, None] * g
        acc = -_segsum(i, m[j][:, None] * fp, n) + _segsum(j, m[i][:, None] * fp, n)

        # viscosity
        if self.viscosity == "morris":
            xg = np.einsum("pk,pk->p", xij, g)
            t = 2.0 * self.mu * xg / (rho[i] * rho[j] * (r * r + self.morris_regularisation * self.h**2))
            tv = t[:, None] * vij
            acc += _segsum(i, m[j][:, None] * tv, n) - _segsum(j, m[i][:, None] * tv, n)
        else:
            vji = -vij
            M = g[:, :, None] * vji[:, None, :]
            M = M + np.transpose(M, (0, 2, 1))  # g^a v^b + v^a g^b
            tr = np.einsum("pk,pk->p", vji, g)
            M[:, 0, 0] -= (2.0 / 3.0) * tr
            M[:, 1, 1] -= (2.0 / 3.0) * tr
            vol = m / rho
            eps = (_segsum(i, (vol[j][:, None] * M.reshape(-1, 4)), n)
                   + _segsum(j, (vol[i][:, None] * M.reshape(-1, 4)), n)).reshape(n, 2, 2)
            s = (self.mu / rho**2)[:, None, None] * eps
            fv = np.einsum("pab,pb->pa", s[i] + s[j], g)
            acc += _segsum(i, m[j][:, None] * fv, n) - _segsum(j, m[i][:, None] * fv, n)

        acc += self.F[None, :]

        # repulsive wall force per unit mass on fluid, for r < r0
        if self.D != 0.0:
            close = (r < self.r0) & (r > 0.0)
            a = close & self._fluid[i] & self._wall[j]
            b = close & self._fluid[j] & self._wall[i]
            sel = a | b
            rr = r[sel]
            f = self.D * ((self.r0 / rr) ** self.n1 - (self.r0 / rr) ** self.n2) / rr**2
            fx = f[:, None] * xij[sel]
            ia = a[sel]
            idx = np.where(ia, i[sel], j[sel])
            sgn = np.where(ia, 1.0, -1.0)
            acc += _segsum(idx, sgn[:, None] * fx, n)

        acc[~self._fluid] = 0.0
        drate[self.kind == INACTIVE] = 0.0
        return v, acc, drate

    def time_step(self, acc):
        amax = float(np.sqrt(np.max(np.einsum("pk,pk->p", acc[self._fluid], acc[self._fluid]),
                                    initial=0.0)))
        lim = [math.inf, 0.125 * self.h**2 / self.nu, 0.25 * self.h / self.c0]
        if amax > 0.0:
            lim[0] = 0.25 * math.sqrt(self.h / amax)
        return min(lim)

    # ------------------------------------------------------------------ stepping
    def step(self, dt_max=None):
        """One predictor-corrector step; returns the dt used (capped by dt_max if given)."""
        fl = self._fluid[:, None]
        dens = self._dens
        xn = self.x.astype(np.float64)
        drn = self.drho.astype(np.float64)
        vn, an, rn = self.rates(xn, self.v, drn)
        dt = self.fixed_dt if self.fixed_dt is not None else self.time_step(an)
        if dt_max is not None:
            dt = min(dt, dt_max)
        h2 = 0.5 * dt
        xs = self.wrap(np.where(fl, xn + h2 * vn, xn))
        vs = np.where(fl, vn + h2 * an, vn)
        drs = np.where(dens, drn + h2 * rn, drn)
        vs, a_s, r_s = self.rates(xs, vs, drs)
        vc = np.where(fl, vn + h2 * a_s, vs)
        drc = np.where(dens, drn + h2 * r_s, drn)
        xc = np.where(fl, xn + h2 * vc, xn)
        self.v = np.where(fl, 2.0 * vc - vn, vs).astype(self.dtype)
        self.drho = np.where(dens, 2.0 * drc - drn, drn).astype(self.dtype)
        self.x = self.wrap(np.where(fl, 2.0 * xc - xn, xn)).astype(self.dtype)
        self.time += dt
        self.n_steps += 1
        self.last_dt = dt
        return dt

    def run(self, n_steps):
        for _ in range(int(n_steps)):
            self.step()
        return self

    def run_to(self, t_end):
        """Adaptive steps, the last one shortened to land on t_end."""
        while self.time < t_end * (1.0 - 1e-12):
            self.step(dt_max=t_end - self.time)
        return self

    def profile(self, x_probe, y_samples):
        """Shepard-normalised u over fluid at (x_probe, y_k) (docs/physics.md, Probes)."""
        y = np.asarray(y_samples, dtype=np.float64)
        fl = self._fluid
        xf = self.x[fl].astype(np.float64)
        vol = (self.m[fl] / (self.rho0 + self.drho[fl].astype(np.float64)))
        tree = cKDTree(np.stack([xf[:, 0] - self.x_min, xf[:, 1] + self.y_off], axis=1),
                       boxsize=[self.Lx, self.box_y])
        px = np.mod(x_probe - self.x_min, self.Lx)
        out = np.zeros(len(y))
        for k, yk in enumerate(y):
            idx = np.asarray(tree.query_ball_point([px, yk + self.y_off], self.rs), dtype=int)
            if len(idx) == 0:
                continue
            d = np.stack([x_probe - xf[idx, 0], yk - xf[idx, 1]], axis=1)
            d[:, 0] -= self.Lx * np.round(d[:, 0] / self.Lx)
            w, _ = kernel_w_dwdr(np.sqrt(np.sum(d * d, axis=1)), self.h, self.kernel)
            den = np.sum(vol[idx] * w)
            if den > 0.0:
                out[k] = np.sum(vol[idx] * w * self.v[fl][idx, 0]) / den
        return out


def validate_startup(n_across=20, t_end=0.0225, y_samples=None, details=False, **kw):
    """Start-up Poiseuille (F = 2e-4, nu = 1e-6, gap = 1 mm, fluid and walls at rest at t=0).

    Runs NumpySPH(n_across, **kw) to t_end (last step shortened to land on it) and returns
    the relative L2 error ||u_sph - u_exact|| / ||u_exact|| of the mid-channel probe
    (x = L_x / 2, Shepard-normalised over fluid, docs/physics.md "Probes") against the
    Morris series, at y_samples (default: the fluid row heights (k+0.5) dx).

    The probe's one-sided Shepard sum overestimates u in the first row next to each wall
    (by ~60% at 20 across), which dominates that error; with details=True a dict is returned
    that also holds the L-inf error, the error of the probe without the two wall rows and the
    error of the particle velocities themselves (row means).
    """
    sim = NumpySPH(n_across, **kw)
    sim.run_to(t_end)
    rows = (np.arange(sim.n_across) + 0.5) * sim.dx
    y = rows if y_samples is None else np.asarray(y_samples, dtype=np.float64)
    F, L, nu = sim.F[0], sim.gap, sim.nu

    def errs(u, ue):
        return (float(np.linalg.norm(u - ue) / np.linalg.norm(ue)),
                float(np.max(np.abs(u - ue)) / np.max(np.abs(ue))))

    u = sim.profile(0.5 * sim.Lx, y)
    l2, linf = errs(u, morris_series(y, sim.time, F, L, nu))
    if not details:
        return l2
    yi = rows[1:-1]
    l2_inner, _ = errs(sim.profile(0.5 * sim.Lx, yi), morris_series(yi, sim.time, F, L, nu))
    fl = sim._fluid
    yf = sim.x[fl, 1].astype(np.float64)
    k = np.clip(np.round(yf / sim.dx - 0.5).astype(int), 0, sim.n_across - 1)
    um = np.bincount(k, weights=sim.v[fl, 0], minlength=sim.n_across) / np.bincount(
        k, minlength=sim.n_across)
    l2_part, linf_part = errs(um, morris_series(rows, sim.time, F, L, nu))
    return {"l2": l2, "linf": linf, "l2_probe_without_wall_rows": l2_inner,
            "l2_particles": l2_part, "linf_particles": linf_part, "time": sim.time,
            "steps": sim.n_steps, "n_particles": sim.n_particles}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--across", type=int, default=20, help="fluid particles across the gap")
    ap.add_argument("--along", type=int, default=None, help="particles along x (default: across)")
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--kernel", default="gaussian")
    ap.add_argument("--viscosity", default="morris", choices=["morris", "strain"])
    ap.add_argument("--wall-mode", default="extrapolated", choices=["extrapolated", "prescribed"])
    ap.add_argument("--float32", action="store_true")
    ap.add_argument("--validate", action="store_true", help="also run validate_startup")
    a = ap.parse_args(argv)
    sim = NumpySPH(a.across, n_along=a.along, kernel=a.kernel, viscosity=a.viscosity,
                   wall_mode=a.wall_mode, dtype=np.float32 if a.float32 else np.float64)
    sim.step()  # warm-up
    t0 = time.perf_counter()
    sim.run(a.steps)
    el = time.perf_counter() - t0
    pps = sim.n_particles * a.steps / el
    print(f"numpy+cKDTree: {sim.n_particles} particles, {sim.n_interactions} directed pairs "
          f"per evaluation, {a.steps} steps in {el:.3f} s: {pps:.4g} particle-steps/s")
    if a.validate:
        d = validate_startup(a.across, kernel=a.kernel, viscosity=a.viscosity,
                             wall_mode=a.wall_mode, details=True)
        print("validate_startup(n_across=%d, t_end=0.0225): " % a.across
              + ", ".join(f"{k}={v:.4g}" for k, v in d.items()))
    return pps


if __name__ == "__main__":
    main()
