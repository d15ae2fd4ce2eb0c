"""The registry of the reproduction report (tsfuzzy.reproduction.report, scripts/reproduce.py): one
small function per reproduced table entry, number or
figure of the seeds, grouped by chapter / seed (ch2 .. ch5, seed001 .. seed003; the report lists
them in this order).  ``core`` holds ``Result``, ``item`` and the verdict rule (read its docstring
before adding an item)."""
from __future__ import annotations

from . import ch2, ch2_closed_loop, ch3, ch4, ch5, seed001, seed002, seed003  # noqa: F401  (registration order: the report lists them so)
from .core import ITEMS, Item, Result, SharedCache, cached, column, item, verdict

__all__ = ["Result", "Item", "ITEMS", "item", "verdict", "cached", "column", "SharedCache"]
