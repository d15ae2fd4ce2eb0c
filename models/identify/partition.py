"""Premise partitions for identification: uniform triangular sets (thesis Remark 2.2).

Remark 2.2 assumes the antecedent parameters are given or the input space is "uniformly
partitioned"; Fig. 2.1 shows such partitions of [-1, 1] into 8 (set I) and 7 (set II)
equidistant triangles.  The outermost sets are shoulders here (holding 1 beyond the end
centres), so the memberships sum to one on the whole real line; inside [lo, hi] they are the
half-triangles of Fig. 2.1.
"""
from __future__ import annotations

import numpy as np

from ..fuzzy import Premise, Triangular

__all__ = ["uniform_triangular", "uniform_premise"]


def uniform_triangular(lo: float, hi: float, n: int, *, prefix: str = "N") -> dict[str, Triangular]:
    """n >= 2 equidistant triangular sets with centres lo, lo + h, ..., hi (h = (hi - lo)/(n - 1)),
    named N1..Nn (Fig. 2.1)."""
    lo, hi = float(lo), float(hi)
    if int(n) != n or n < 2:
        raise ValueError(f"a uniform partition needs an integer number of sets >= 2, got {n!r}")
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"a uniform partition needs finite lo < hi, got [{lo}, {hi}]")
    c = np.linspace(lo, hi, int(n))
    sets = {}
    for k in range(int(n)):
        left = None if k == 0 else float(c[k - 1])
        right = None if k == n - 1 else float(c[k + 1])
        sets[f"{prefix}{k + 1}"] = Triangular(left, float(c[k]), right)
    return sets


def uniform_premise(name: str, state: int, lo: float, hi: float, n: int, *, transform: str = "identity",
                    centers=None) -> Premise:
    """A premise on state ``state`` (after ``transform``) with n uniform triangles on [lo, hi],
    or with the given ``centers`` (strictly increasing) when the partition is not uniform."""
    if centers is None:
        sets = uniform_triangular(lo, hi, n)
    else:
        c = [float(v) for v in centers]
        if len(c) < 2 or any(b <= a for a, b in zip(c, c[1:])):
            raise ValueError(f"premise {name!r}: centres must be >= 2 strictly increasing values, got {c}")
        sets = {f"N{k + 1}": Triangular(None if k == 0 else c[k - 1], c[k], None if k == len(c) - 1 else c[k + 1])
                for k in range(len(c))}
        lo, hi = c[0], c[-1]
    return Premise(name, int(state), sets, transform=transform, domain=(float(lo), float(hi)))
