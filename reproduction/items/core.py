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

__all__ = ["Result", "Item", "ITEMS", "item", "verdict", "cached", "column", "SharedCache"]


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
    """``ctx.cache[key]``, computed by ``fn()`` the first time (designs shared by several items).

    With ``--workers`` the cache is a :class:`SharedCache`: the first worker to ask computes the
    value under the key's lock while the others wait, then every worker reads the same pickled
    value (so each design is computed once and the numbers equal the serial run's)."""
    lock = getattr(ctx.cache, "lock", None)
    if lock is None:
        if key not in ctx.cache:
            ctx.cache[key] = fn()
        return ctx.cache[key]
    with lock(key):
        if key not in ctx.cache:
            ctx.cache[key] = fn()
        return ctx.cache[key]


class SharedCache:
    """``ctx.cache`` shared by the worker processes of one report (``report.run(..., workers=n)``):
    a folder of pickles, one per key, written atomically (temporary file, then ``os.replace``),
    and one lock file per key (``fcntl.flock``) for :func:`cached`.  A value that cannot be
    pickled stays in the process that computed it (another worker computes it again: the items
    are deterministic, so the numbers are the same).  Values read are kept in memory."""

    def __init__(self, folder):
        from pathlib import Path

        self.folder = Path(folder)
        self._mem: dict = {}

    def _path(self, key: str, ext: str):
        import hashlib

        return self.folder / (hashlib.sha1(key.encode()).hexdigest()[:20] + ext)

    def __contains__(self, key) -> bool:
        return key in self._mem or self._path(key, ".pkl").exists()

    def __getitem__(self, key):
        import pickle

        if key not in self._mem:
            try:
                with open(self._path(key, ".pkl"), "rb") as fh:
                    self._mem[key] = pickle.load(fh)
            except FileNotFoundError:
                raise KeyError(key) from None
        return self._mem[key]

    def __setitem__(self, key, value) -> None:
        import os
        import pickle

        self._mem[key] = value
        path = self._path(key, ".pkl")
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            with open(tmp, "wb") as fh:
                pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, TypeError, AttributeError):
            tmp.unlink(missing_ok=True)      # not picklable: this process keeps it
            return
        os.replace(tmp, path)

    def lock(self, key: str):
        import contextlib
        import fcntl

        @contextlib.contextmanager
        def held():
            with open(self._path(key, ".lock"), "w") as fh:
                fcntl.flock(fh, fcntl.LOCK_EX)
                try:
                    yield
                finally:
                    fcntl.flock(fh, fcntl.LOCK_UN)
        return held()


def column(v) -> list:
    """A table column (array) as a plain list of floats (the report prints 5 significant digits)."""
    return [float(x) + 0.0 for x in np.ravel(np.asarray(v, dtype=float))]   # + 0.0: no "-0"
