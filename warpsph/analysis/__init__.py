"""Analytic references and post-processing for warpsph (no Warp dependency)."""

from . import analytic  # noqa: F401

__all__ = ["analytic"]
