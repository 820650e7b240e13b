"""The small periodic Poiseuille run the runner's tests share: its case file and its Run."""

from __future__ import annotations

import textwrap
from pathlib import Path

from warpsph import config, runner

ROOT = Path(__file__).resolve().parents[1]
INTERVAL = 0.02
SKIN = 2.0e-6


def case_text(end_time, checkpoint_every=0, formats='["usd"]', usda="false", n_across=8):
    return textwrap.dedent(f"""
        [case]
        builder = "poiseuille"
        n_across = {n_across}
        [run]
        end_time = {end_time}
        threads = 1
        [output]
        interval = {INTERVAL}
        format = {formats}
        usda = {usda}
        checkpoint_every = {checkpoint_every}
        [numerics]
        neighbour_skin = {SKIN}  # [m]: small, so the grid is rebuilt every few frames
        """)


def make_run(out, end_time, **kw):
    text_kw = {k: kw.pop(k) for k in ("checkpoint_every", "formats", "usda") if k in kw}
    cfg = config.loads_case(case_text(end_time, **text_kw), "test.toml")
    return runner.Run.from_config(cfg, out, progress=kw.pop("progress", "none"), **kw)
