"""The slip of the dummy-velocity models on the discrete viscous operator alone: steady body-force
flow between plates solved exactly (a linear solve, no time stepping) for Morris et al.'s
viscous term on the 3D lattice (Gaussian, h = 1.1 dx, cut at 3h, eta^2 = 0.001 h^2; x and y
periodic, so the unknowns are one velocity per layer), with the dummies' velocities as each
model makes them from the fluid's:

* extrapolated: Adami et al. (2012), v_d = -<u>_W over the fluid in the dummy's support;
* mirrored: v_d = -u at the mirror point (a fluid layer on this lattice);
* second_order: the model of warpsph/kernels/wall_velocity.py, exact for the parabola
  u = gamma y + beta y^2 with beta = -F / (2 nu) (what the momentum equation fixes on the wall).

Reported: the first layer's and the centre's excess over the exact profile in F dx^2 / nu
(a constant there is a slip of the whole section), the flow rate's error, the midpoint rule's
own bias on the exact profile, and the interior operator's Laplacian of the exact parabola
against -F / nu (its lattice sums and the kernel's cut, at every resolution).

    python benchmarks/wall_slip_model.py                # 10, 12, 16, 20 across; appends the table
    python benchmarks/wall_slip_model.py --across 16 --no-record
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from common import append_results  # noqa: E402

H_FACTOR, Q_MAX, ETA2_FACTOR, LAYERS = 1.1, 3.0, 0.001, 4


def operator(n: int):
    """(A, S, z, fluid): the Morris coupling 2 nu V w(r) summed over each pair of layers' in-plane
    lattice offsets (dx = nu = F = 1), the kernel sums V W likewise, the layers' z, fluid mask."""
    h = H_FACTOR
    support = Q_MAX * h
    m = int(np.ceil(support)) + 1
    ox, oy = (g.ravel() for g in np.meshgrid(np.arange(-m, m + 1.0), np.arange(-m, m + 1.0)))
    z = np.concatenate([-(np.arange(LAYERS)[::-1] + 0.5), np.arange(n) + 0.5, n + np.arange(LAYERS) + 0.5])
    fluid = (z > 0) & (z < n)
    A = np.zeros((len(z), len(z)))
    S = np.zeros_like(A)
    norm = 1.0 / (np.pi**1.5 * h**3)
    for a, za in enumerate(z):
        r = np.sqrt(ox**2 + oy**2 + (za - z[:, None]) ** 2)
        inside = r < support
        W = np.where(inside, norm * np.exp(-(r / h) ** 2), 0.0)
        # -W'(r) / r * r^2 / (r^2 + eta^2), the Morris weight; 2 nu V with V = dx^3 = 1
        with np.errstate(invalid="ignore", divide="ignore"):
            w = np.where(inside & (r > 0), 2.0 / h**2 * W * r**2 / (r**2 + ETA2_FACTOR * h * h), 0.0)
        A[a] = 2.0 * w.sum(axis=1)
        S[a] = W.sum(axis=1)
    return A, S, z, fluid


def dummy_models(S, z, fluid, n):
    """{name: (D, b)}: dummy velocities = D @ u_fluid + b for each model."""
    zf = z[fluid]
    dummies = np.flatnonzero(~fluid)
    depth = np.where(z[dummies] < 0, -z[dummies], z[dummies] - n)
    beta = -0.5
    models = {name: (np.zeros((len(dummies), n)), np.zeros(len(dummies)))
              for name in ("extrapolated", "mirrored", "second_order")}
    for row, a in enumerate(dummies):
        w = S[a, fluid]
        y = np.where(z[a] < 0, zf, n - zf)      # the fluid's distance from this dummy's wall
        if w.sum() > 0:
            models["extrapolated"][0][row] = -w / w.sum()
            D, b = models["second_order"]
            d = depth[row]
            D[row] = -d * w / (w * y).sum()
            b[row] = beta * d * ((w * y * y).sum() / (w * y).sum() + d)
        models["mirrored"][0][row, np.argmin(np.abs(y - depth[row]))] = -1.0
    return models


def solve(n: int) -> list[dict]:
    A, S, z, fluid = operator(n)
    f, d = np.flatnonzero(fluid), np.flatnonzero(~fluid)
    zf = z[fluid]
    exact = 0.5 * zf * (n - zf)                  # F = nu = dx = 1
    q_exact = n**3 / 12.0
    laplacian = (A[np.ix_(f, f)] @ exact - A[f][:, f].sum(axis=1) * exact)[n // 2]
    rows = []
    for name, (D, b) in dummy_models(S, z, fluid, n).items():
        M = A[np.ix_(f, f)] + A[np.ix_(f, d)] @ D - np.diag(A[f].sum(axis=1))
        u = np.linalg.solve(M, -np.ones(n) - A[np.ix_(f, d)] @ b)
        rows.append({"model": name, "n": n, "slip_wall": u[0] - exact[0], "slip_centre": u[n // 2] - exact[n // 2],
                     "q_error": u.sum() / q_exact - 1.0, "midpoint": exact.sum() / q_exact - 1.0,
                     "laplacian": -laplacian})
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--across", type=int, nargs="+", default=[10, 12, 16, 20])
    p.add_argument("--no-record", action="store_true")
    args = p.parse_args(argv)
    lines = ["Steady plates, the discrete Morris operator solved exactly per dummy model (Gaussian, h = 1.1 dx, "
             "cut at 3h, eta^2 = 0.001 h^2, 3D lattice periodic in x and y); excess over the exact profile in "
             "F dx^2 / nu on the first layer and at the centre; Q error against F e^3 / (12 nu); the midpoint "
             "rule's own bias on the exact profile; the interior operator's Laplacian of the exact parabola "
             "over -F / nu.", "",
             "| across | dummies | first layer | centre | Q error | midpoint rule | interior Laplacian |",
             "|---|---|---|---|---|---|---|"]
    for n in args.across:
        for r in solve(n):
            lines.append(f"| {n} | {r['model']} | {r['slip_wall']:+.4f} | {r['slip_centre']:+.4f} | "
                         f"{r['q_error']:+.3%} | {r['midpoint']:+.3%} | {r['laplacian']:.5f} |")
    table = "\n".join(lines)
    print(table)
    if not args.no_record:
        append_results("Dummy-velocity models on the discrete viscous operator: steady plates", table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
