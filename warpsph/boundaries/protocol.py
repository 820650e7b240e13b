"""The boundary protocol: how a boundary condition takes part in the solver's step.

A boundary is built on the solver's context (``warpsph.solver.SolverContext``: the kernels'
structs, the launcher, ``request_rebuild()``) and added with ``Solver.add_boundary``. It then
contributes

* :meth:`Boundary.stage_launches`: recorded launches that run before the rate passes of every
  evaluation. They must be device-only work (no host synchronisation, no allocation), since
  the solver captures them in the step's CUDA graphs;
* :meth:`Boundary.after_step`: host-side work after the corrector (readbacks, errors,
  ``request_rebuild()``), outside the graphs;
* :meth:`Boundary.checkpoint_state` / :meth:`Boundary.restore_state`: what it needs to
  continue bit for bit, as plain numpy arrays and JSON types;
* :meth:`Boundary.permute_slots`: where it holds slot indices, their new values after a
  re-sort of the slots (``warpsph.slot_order``); its per-slot arrays, if any, go in
  ``SolverContext.slot_arrays``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod


class Boundary(ABC):
    #: unique among the boundaries of one solver; keys its checkpoint entries
    name: str = ""

    @abstractmethod
    def stage_launches(self) -> list:
        """Recorded, device-only launches (callables with a ``name``), run in this order
        before the rate passes of every evaluation."""

    @abstractmethod
    def after_step(self, dt: float) -> None:
        """Host-side work after the corrector of a step of ``dt`` [s]."""

    @abstractmethod
    def checkpoint_state(self) -> tuple[dict, dict]:
        """(arrays, meta): numpy arrays and plain JSON values."""

    @abstractmethod
    def restore_state(self, arrays: dict, meta: dict) -> None:
        """Put :meth:`checkpoint_state` output back (on a boundary built from the same set-up)."""

    def permute_slots(self, new_slot) -> None:
        """The slots were re-sorted: the particle in slot s is now in ``new_slot[s]`` (numpy).
        A boundary that stores slot indices maps them; the default stores none."""
