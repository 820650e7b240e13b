"""The rough-fracture study's figure (matplotlib): e_h / <e> against Re for each sigma_e / <e>
beside the Reynolds equation and Zimmerman-Bodvarsson (left), and the Forchheimer plot
-grad p / (A q) against Re with each fracture's fit (right)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .rough_fracture_states import DEFAULT_SCHEME, fracture_key


def plot_study(result: dict, path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in result["rows"] if not r.get("error")]
    fits = {fracture_key(f): f for f in result["forchheimer"]}
    sigmas = sorted({r["relative_std"] for r in rows})
    colours = dict(zip(sigmas, plt.cm.viridis(np.linspace(0.1, 0.85, max(len(sigmas), 1)))))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    keys = sorted({fracture_key(r) for r in rows})
    for key in keys:
        rs = sorted((r for r in rows if fracture_key(r) == key), key=lambda r: r["re_sph"])
        c = colours[key[0]]
        re = np.array([r["re_sph"] for r in rs])
        marker = "o" if key[2] == min(k[2] for k in keys) else "s"
        label = f"σ/<e> = {key[0]:g}, seed {key[1]}, {key[2]} across" + ("" if key[3] == DEFAULT_SCHEME else f", {key[3]}")
        ax1.plot(re, [r["e_h_sph_over_mean"] for r in rs], marker=marker, color=c, ls="-" if key[1] % 2 else "--",
                 label=label, ms=5)
        ax1.axhline(rs[0]["e_h_reynolds_over_mean"], color=c, lw=0.8, ls=":")
        ax1.plot(re[-1:] * 1.4, [rs[0]["e_h_zb_over_mean"]], marker="<", color=c, ms=6)
        fit = fits.get(key)
        if fit is not None:
            q = np.array([r["q_sph"] for r in rs])
            ax2.plot(re, np.array([r["minus_grad_p"] for r in rs]) / (fit["A"] * q), marker=marker, color=c, ls="",
                     ms=5)
            grid = np.geomspace(re.min(), re.max(), 50)
            nu = rs[0]["q_sph"] / rs[0]["re_sph"]
            ax2.plot(grid, 1.0 + fit["B"] * grid * nu / fit["A"], color=c, lw=0.8, ls="-" if key[1] % 2 else "--")
    ax1.set_xscale("log")
    ax1.set_xlabel("Re = q / ν")
    ax1.set_ylabel("e_h / <e>")
    ax1.set_title("SPH (markers), Reynolds equation (dotted), Zimmerman-Bodvarsson (◁)", fontsize=8)
    ax1.legend(fontsize=6, loc="lower left")
    ax2.set_xscale("log")
    ax2.axhline(1.0 / (1.0 - 0.1), color="k", lw=0.6, ls=":")
    ax2.set_xlabel("Re = q / ν")
    ax2.set_ylabel("-∇p / (A q)")
    ax2.set_title("Forchheimer: -∇p = A q + B q² (lines: fits; dotted: 10 % non-linear)", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
