"""The item registry of scripts/reproduce.py: ``Result``, ``Item``, ``@item`` and the verdict rule.

An item is ``@item(id, section, title, quick=...)`` on a function ``fn(ctx) -> Result``: it
computes *ours* (never a stored number), states the published value (from the seed text or
/work/shared/seeds/TARGETS.md), the tolerance and how they compare, and an explanation for a
difference the project has traced (the tests that show it are named).  ``ctx`` has ``out`` (the
report folder, for figures) and ``cache`` (designs shared by items; see :func:`cached`).  The
verdict is computed here from ``compare``:

* ``("rel", tol)`` / ``("abs", tol)``: |ours - published| within tol (relative / absolute); for
  sequences (table columns) every entry must be within tol;
* ``("equal", None)``: equal (counts, iteration numbers, outcomes);
* ``("below", bound)`` / ``("above", bound)``: ours < bound / ours > bound (a published claim
  such as "does not converge" stated as a bound on a measured quantity);
* ``("na", None)``: not applicable (the seed prints no comparable number; ours is reported).

A comparison that fails is "differs", or "explained" when ``shown_by`` names the test
(``tests/...py::test_name``) whose independent computation -- not the synthesis under test --
shows why the published value cannot follow from the seed's printed equations and data (a
bound any solution must meet, the printed point evaluated in numpy, a closed form); the
explanation then states that computation's numbers.  "differs" is left for differences the
project has not traced to such a computation.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["Result", "Item", "ITEMS", "item", "verdict", "cached", "column"]


@dataclass
class Result:
    published: Any
    ours: Any
    compare: tuple
    explanation: str = ""          # why it differs (or how the comparison is read)
    figures: list = field(default_factory=list)
    details: dict = field(default_factory=dict)
    shown_by: str = ""             # the test whose independent computation shows why it cannot follow


@dataclass
class Item:
    id: str
    section: str
    title: str
    fn: Callable
    quick: bool = False


ITEMS: list[Item] = []


def item(id: str, section: str, title: str, *, quick: bool = False):
    if any(it.id == id for it in ITEMS):
        raise ValueError(f"duplicate reproduce item id {id!r}")

    def deco(fn):
        ITEMS.append(Item(id, section, title, fn, quick))
        return fn
    return deco


def _arr(v) -> np.ndarray:
    return np.atleast_1d(np.asarray(v, dtype=float))


def verdict(res: Result) -> str:
    """"reproduced", "explained", "differs" or "not applicable" from ``res.compare`` and ``res.shown_by``
    (module docstring)."""
    kind, tol = res.compare
    p, o = res.published, res.ours
    if kind == "na":
        return "not applicable"
    if kind == "equal":
        ok = p == o
    elif kind in ("rel", "abs"):
        P, O = _arr(p), _arr(o)
        if P.shape != O.shape:
            raise ValueError(f"published {P.shape} and ours {O.shape} have different shapes")
        ok = bool(np.all(np.abs(O - P) <= (tol * np.abs(P) if kind == "rel" else tol)))
    elif kind == "below":
        ok = bool(np.all(_arr(o) < float(tol)))
    elif kind == "above":
        ok = bool(np.all(_arr(o) > float(tol)))
    else:
        raise ValueError(f"unknown comparison {kind!r}")
    if ok:
        return "reproduced"
    return "explained" if res.shown_by else "differs"


def cached(ctx, key: str, fn: Callable):
    """``ctx.cache[key]``, computed by ``fn()`` the first time (designs shared by several items)."""
    if key not in ctx.cache:
        ctx.cache[key] = fn()
    return ctx.cache[key]


def column(v) -> list:
    """A table column (array) as a plain list of floats (the report prints 5 significant digits)."""
    return [float(x) + 0.0 for x in np.ravel(np.asarray(v, dtype=float))]   # + 0.0: no "-0"
