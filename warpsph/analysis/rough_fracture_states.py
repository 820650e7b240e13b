"""Each fracture's last steady state of the rough-fracture study (``rough_fracture_study``), kept
under ``OUT/states/`` so that a resumed study continues a fracture as the uninterrupted run would."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..io.files import atomic_path


#: particles across the mean aperture of a point that does not say (the study's sweep)
DEFAULT_ACROSS = 10
#: the scheme of a point that does not say (rows written before the study took a scheme)
DEFAULT_SCHEME = "default"


def scheme_of(p: dict) -> str:
    """The scheme of a point, row, fit or resolution pair (DEFAULT_SCHEME where it does not say)."""
    return p.get("scheme") or DEFAULT_SCHEME


def fracture_key(p: dict) -> tuple:
    """(sigma_e / <e>, seed, particles across, scheme): one fracture at one resolution, run with
    one scheme. A state or a fit is never shared between schemes."""
    return (p["relative_std"], p["seed"], p.get("n_across", DEFAULT_ACROSS), scheme_of(p))


#: the folder (under the study's) of each fracture's last steady state
STATE_DIR = "states"


def state_path(out_dir, key: tuple) -> Path:
    sigma, seed, across, scheme = key
    suffix = "" if scheme == DEFAULT_SCHEME else f"_{scheme}"   # the default's names as before
    return Path(out_dir) / STATE_DIR / f"sigma{sigma:g}_seed{seed}_across{across}{suffix}.npz"


def save_state(out_dir, state: dict) -> None:
    """A point's final state (``rough_fracture_study.study_point``), for the next point of its fracture."""
    path = state_path(out_dir, fracture_key(state["point"]))
    path.parent.mkdir(parents=True, exist_ok=True)
    meta = {k: v for k, v in state.items() if k not in ("x", "v", "drho")}
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, x=state["x"], v=state["v"], drho=state["drho"], meta=json.dumps(meta))


def load_state(out_dir, key: tuple) -> dict | None:
    path = state_path(out_dir, key)
    if not path.exists():
        return None
    with np.load(path) as data:
        state = json.loads(str(data["meta"]))
        state.update(x=data["x"], v=data["v"], drho=data["drho"])
    return state if fracture_key(state["point"]) == key else None
