"""Output writers for warpsph runs.

Writers take plain numpy "frames" (see :mod:`warpsph.io.usd`) and never see Warp.
Submodules are imported on demand so optional dependencies (pxr, meshio,
matplotlib) are only needed by the writer you use::

    from warpsph.io.usd import UsdPointCacheWriter
    from warpsph.io.paraview import XdmfSeriesWriter
    from warpsph.io.checkpoint import save_checkpoint, load_checkpoint
    from warpsph.io import plots
"""

__all__ = ["usd", "paraview", "checkpoint", "plots"]
