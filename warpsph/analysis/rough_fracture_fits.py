"""What the rough-fracture study's rows say together: per fracture the Forchheimer fit of
-grad p = A q + B q^2 and the Reynolds number where the flow turns non-linear, and the change of
e_h between two resolutions of the same point.

The non-linear onset is given two ways. The fit's, A s / (B (1 - s)) / nu, holds only as far as
the two-term law does: on the rougher fractures -grad p / q rises faster than linearly in q at
Re ~1 and slower beyond, so the fit's onset moves with the range fitted (sigma 0.2, seed 2: 3.8
to Re 4.6, 6.2 to Re 22). The measured one interpolates between the points themselves: the
share 1 - R_0 / R of the resistance R = -grad p / q above its value R_0 at the fracture's
lowest Re, linearly in Re between the two points where it crosses s. It assumes no law, only
that the lowest point is in the Darcy regime (its Re is the first of the fit's Re range).
"""

from __future__ import annotations

import numpy as np

from .rough_fracture_states import fracture_key, scheme_of

#: the non-linear share of -grad p whose Re the study reports
NONLINEAR_SHARE = 0.1


def measured_onset(re: np.ndarray, resistance: np.ndarray, share: float = NONLINEAR_SHARE) -> float | None:
    """The Re where 1 - R_0 / R first reaches ``share``, R_0 the resistance at the lowest Re,
    linear between the points that bracket it; None if no point reaches it."""
    order = np.argsort(re)
    re, resistance = np.asarray(re, float)[order], np.asarray(resistance, float)[order]
    shares = 1.0 - resistance[0] / resistance
    for k in range(1, len(re)):
        if shares[k] >= share:
            f = (share - shares[k - 1]) / (shares[k] - shares[k - 1])
            return float(re[k - 1] + f * (re[k] - re[k - 1]))
    return None


def forchheimer(rows: list[dict]) -> list[dict]:
    """Per fracture (sigma, seed, resolution) with >= 2 points: -grad p = A q + B q^2 fitted by
    least squares on -grad p / q = A + B q (each point weighted alike); e_h of A, (12 mu / A)^(1/3);
    the Re (= q / nu) at which B q^2 is NONLINEAR_SHARE of -grad p, q* = A s / (B (1 - s)); and
    the measured onset (:func:`measured_onset`), whose reference point is the first of ``re_range``."""
    groups: dict = {}
    for r in rows:
        if not r.get("error") and r.get("q_sph", 0) > 0:
            groups.setdefault(fracture_key(r), []).append(r)
    fits = []
    for key, rs in sorted(groups.items()):
        if len(rs) < 2:
            continue
        q = np.array([r["q_sph"] for r in rs])
        g = np.array([r["minus_grad_p"] for r in rs])
        B, A = np.polyfit(q, g / q, 1)
        nu = rs[0]["q_sph"] / rs[0]["re_sph"]
        mu = rs[0]["minus_grad_p"] / rs[0]["body_force"] * nu           # rho nu
        s = NONLINEAR_SHARE
        re_star = A * s / (B * (1.0 - s)) / nu if B > 0 else float("inf")
        re = q / nu
        re_max = float(re.max())
        e_linear = float((12.0 * mu / A) ** (1.0 / 3.0))
        fits.append({"relative_std": key[0], "seed": key[1], "n_across": key[2], "scheme": key[3], "points": len(rs),
                     "A": float(A), "B": float(B), "e_h_linear": e_linear,
                     "e_h_linear_over_mean": e_linear / rs[0]["mean_aperture"],
                     "re_nonlinear_10pct": float(re_star), "re_range": [float(re.min()), re_max],
                     "extrapolated": bool(not re_star <= re_max),
                     "nonlinear_share_at_max_re": float(B * q.max() / (A + B * q.max())),
                     "re_nonlinear_10pct_measured": measured_onset(re, g / q, s)})
    return fits


def convergence(rows: list[dict]) -> list[dict]:
    """The same fracture, scheme and Re at two resolutions: e_h(finer) / e_h(coarser) - 1."""
    out = []
    by = {}
    for r in rows:
        if not r.get("error"):
            by.setdefault((r["relative_std"], r["seed"], r["reynolds_target"], scheme_of(r)), []).append(r)
    for key, rs in sorted(by.items()):
        rs = sorted(rs, key=lambda r: r["n_across"])
        for a, b in zip(rs, rs[1:]):
            out.append({"relative_std": key[0], "seed": key[1], "reynolds_target": key[2], "scheme": key[3],
                        "coarse": a["n_across"],
                        "fine": b["n_across"], "particles_fine": b["particles"],
                        "e_h_change": b["e_h_sph"] / a["e_h_sph"] - 1.0})
    return out
