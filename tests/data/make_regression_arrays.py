"""Writes the arrays ``tests/test_regression.py`` compares against.

Run at the revision named in the file name (6631c27) to regenerate them:

    git checkout 6631c27 && python tests/data/make_regression_arrays.py

Two fp32 runs of 1000 steps, one thread: periodic start-up Poiseuille (20 across, the
default scheme) and the open (entry/exit layer) Poiseuille channel (10 across). Only the
public API of that revision is used (builders, Simulation, State fields).
"""

import sys
from pathlib import Path

import numpy as np

import warpsph
from warpsph.cases import poiseuille_open

STEPS = 1000


def run(case) -> dict:
    sim = warpsph.Simulation(case, device="cpu", threads=1)
    for _ in range(STEPS):
        sim.step()
    s = sim.state
    out = {
        "x": s.x.numpy(), "v": s.v.numpy(), "drho": s.drho.numpy(), "kind": s.kind.numpy(),
        "time": np.float64(s.time), "steps": np.int64(s.step),
    }
    sim.close()
    return out


def main(path: str) -> None:
    arrays = {}
    for prefix, case in (("poiseuille", warpsph.poiseuille(n_across=20, morris_regularisation=0.01)),
                         ("open", poiseuille_open(n_across=10, morris_regularisation=0.01))):
        for key, value in run(case).items():
            arrays[f"{prefix}_{key}"] = value
    np.savez_compressed(path, **arrays)
    print(f"wrote {path}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(Path(__file__).with_name("regression_6631c27.npz")))
