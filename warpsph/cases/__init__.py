"""The paper's set-ups as builders returning a :class:`~warpsph.cases.base.Case`."""

from .base import Case
from .channel import couette, poiseuille

__all__ = ["Case", "couette", "poiseuille"]
