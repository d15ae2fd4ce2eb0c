"""Interval arithmetic for the bounds of uncertain functions (thesis Sec. 2.3.3, eq. 2.25-2.28).

The identification LP (eq. 2.17) needs, at every sample v_j, the lower and upper bounds
g_lo(v_j) <= g(v_j, gamma) <= g_hi(v_j) over the box of uncertain parameters gamma.  This module
computes them the way Sec. 2.3.3 describes:

* ``Interval``: [lo, hi] with the basic rules (2.25)-(2.28) -- addition, subtraction,
  multiplication (min/max of the four products), division for 0 not in the divisor -- plus the
  elementary functions the seed's models use (sin, cos, integer powers, abs, sqrt) with their
  exact ranges.  ``lo`` and ``hi`` may be numpy arrays: one Interval then holds a whole batch
  (every sample times every sub-box), which is what makes the bounds fast.
* Division by an interval containing zero (Sec. 2.3.3): 1/[b, 0] = [-inf, 1/b],
  1/[0, b] = [1/b, inf], and for b_lo < 0 < b_hi the *multi-interval*
  [-inf, 1/b_lo] u [1/b_hi, inf] (``MultiInterval``); arithmetic on a multi-interval acts on each
  piece, ``hull()`` gives the enclosing interval.  1/[0, 0] is an error.
* ``bounds(f, v, box, splits=k)``: the natural interval extension of ``f`` over the parameter
  box, made tighter by subdividing the box into k^p sub-boxes (the "splitting boxes" of the
  branch-and-bound technique, Sec. 2.3.3) and taking the union; the result always encloses the
  true range and shrinks towards it as k grows (overestimation O(1/k) for Lipschitz f).
* ``bounds_bb(f, v, box, tol=...)``: the adaptive branch and bound of Sec. 2.3.3 -- per sample,
  bisect only the boxes that can still hold the minimum (maximum) until the enclosure is within
  ``tol`` of a value f actually takes (box midpoints), so the overestimation is certified
  ``<= tol`` where it converges.

Functions are written once for floats and intervals with the module's ``sin``, ``cos``, ``sqr``
... (they dispatch on the argument type), e.g.::

    def g(v, p):                       # thesis eq. (2.48), p = (m, M)
        x1, x2, u = v
        m, M = p
        a = 1 / (m + M)
        return (9.8 * sin(x1) - m * a * 0.5 * x2**2 * sin(2 * x1) / 2 - a * cos(x1) * u) / (
            4 * 0.5 / 3 - m * a * 0.5 * cos(x1) ** 2)

Only the pure-numpy module is used: no maintained Python interval library covers vectorized
batches with multi-interval division, and the operations needed are few and exact to write.
Rounding is to nearest (no outward rounding): the enclosures are exact up to floating-point
rounding (~1e-16 relative), far below the identification tolerances.
"""
from __future__ import annotations

import itertools
import math
from typing import Callable, Sequence

import numpy as np

__all__ = ["Interval", "MultiInterval", "sin", "cos", "sqr", "sqrt", "iabs", "bounds", "bounds_bb",
           "sampled_range"]

_TWO_PI = 2.0 * math.pi


def _mulbounds(a_lo, a_hi, b_lo, b_hi):
    """Eq. (2.27): [min, max] of the four products, with 0 * inf = 0 (interval convention)."""
    with np.errstate(invalid="ignore"):
        prods = [np.nan_to_num(x * y, nan=0.0, posinf=np.inf, neginf=-np.inf)
                 for x in (a_lo, a_hi) for y in (b_lo, b_hi)]
    # nan_to_num above only replaces the nan of 0 * inf; infinities are kept
    lo = np.minimum(np.minimum(prods[0], prods[1]), np.minimum(prods[2], prods[3]))
    hi = np.maximum(np.maximum(prods[0], prods[1]), np.maximum(prods[2], prods[3]))
    return lo, hi


class Interval:
    """A closed interval [lo, hi] (or a batch of them: lo, hi broadcastable numpy arrays)."""

    __slots__ = ("lo", "hi")
    __array_ufunc__ = None  # numpy arrays on the left defer to our reflected operators

    def __init__(self, lo, hi=None):
        lo = np.asarray(lo, dtype=float)
        hi = lo if hi is None else np.asarray(hi, dtype=float)
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)):
            raise ValueError("interval bounds must not be NaN")
        if np.any(lo > hi):
            k = np.argwhere(np.broadcast_to(lo > hi, np.broadcast(lo, hi).shape))[0]
            raise ValueError(f"interval has lo > hi at {k.tolist()}: "
                             f"[{np.broadcast_to(lo, np.broadcast(lo, hi).shape)[tuple(k)]}, "
                             f"{np.broadcast_to(hi, np.broadcast(lo, hi).shape)[tuple(k)]}]")
        self.lo, self.hi = lo, hi

    # ------------------------------------------------------------------ basics
    @property
    def width(self):
        return self.hi - self.lo

    @property
    def mid(self):
        return 0.5 * (self.lo + self.hi)

    def contains(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        return (self.lo <= x) & (x <= self.hi)

    def hull(self) -> "Interval":
        return self

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    @staticmethod
    def _coerce(other) -> "Interval":
        if isinstance(other, Interval):
            return other
        return Interval(other, other)

    # ---------------------------------------------------------- eq. 2.25-2.28
    def __add__(self, other):
        if isinstance(other, MultiInterval):
            return other + self
        o = self._coerce(other)
        return Interval(self.lo + o.lo, self.hi + o.hi)                       # (2.25)

    __radd__ = __add__

    def __neg__(self):
        return Interval(-self.hi, -self.lo)

    def __sub__(self, other):
        if isinstance(other, MultiInterval):
            return (-other) + self
        o = self._coerce(other)
        return Interval(self.lo - o.hi, self.hi - o.lo)                       # (2.26)

    def __rsub__(self, other):
        return self._coerce(other) - self

    def __mul__(self, other):
        if isinstance(other, MultiInterval):
            return other * self
        o = self._coerce(other)
        return Interval(*_mulbounds(self.lo, self.hi, o.lo, o.hi))             # (2.27)

    __rmul__ = __mul__

    def reciprocal(self) -> "Interval | MultiInterval":
        """1/[b_lo, b_hi] (eq. 2.28) extended to divisors containing zero (Sec. 2.3.3)."""
        lo, hi = np.broadcast_arrays(self.lo, self.hi)
        if np.any((lo == 0) & (hi == 0)):
            raise ValueError("division by the interval [0, 0]")
        with np.errstate(divide="ignore"):
            inv_lo = np.where(lo == 0, np.inf, 1.0 / np.where(lo == 0, 1.0, lo))
            inv_hi = np.where(hi == 0, -np.inf, 1.0 / np.where(hi == 0, 1.0, hi))
        strict = (lo < 0) & (hi > 0)
        # 0 not in b: [1/hi, 1/lo]; [0, b]: [1/b, inf]; [b, 0]: [-inf, 1/b]
        p_lo = np.where(hi == 0, -np.inf, inv_hi)
        p_hi = np.where(lo == 0, np.inf, inv_lo)
        if not strict.any():
            return Interval(p_lo, p_hi)
        # b_lo < 0 < b_hi: [-inf, 1/b_lo] u [1/b_hi, inf]; elsewhere both pieces are the same
        neg = Interval(np.where(strict, -np.inf, p_lo), np.where(strict, inv_lo, p_hi))
        pos = Interval(np.where(strict, inv_hi, p_lo), np.where(strict, np.inf, p_hi))
        return MultiInterval((neg, pos))

    def __truediv__(self, other):
        if isinstance(other, MultiInterval):
            return MultiInterval(tuple(self / p for p in other.pieces))
        return self * self._coerce(other).reciprocal()                         # (2.28)

    def __rtruediv__(self, other):
        return self._coerce(other) / self

    def __pow__(self, k: int):
        if int(k) != k or k < 0:
            raise ValueError(f"interval power needs a non-negative integer exponent, got {k!r}")
        k = int(k)
        if k == 0:
            return Interval(np.ones_like(self.lo), np.ones_like(self.hi))
        a, b = self.lo ** k, self.hi ** k
        if k % 2:
            return Interval(a, b)
        lo = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(a, b))
        return Interval(lo, np.maximum(a, b))

    # -------------------------------------------------------- elementary ranges
    def sin(self) -> "Interval":
        """Exact range of sin over [lo, hi]: endpoints plus the peaks pi/2 + 2 pi k inside."""
        lo, hi = np.broadcast_arrays(self.lo, self.hi)
        s_lo, s_hi = np.sin(lo), np.sin(hi)
        vmin, vmax = np.minimum(s_lo, s_hi), np.maximum(s_lo, s_hi)
        has_max = np.ceil((lo - math.pi / 2) / _TWO_PI) <= np.floor((hi - math.pi / 2) / _TWO_PI)
        has_min = np.ceil((lo + math.pi / 2) / _TWO_PI) <= np.floor((hi + math.pi / 2) / _TWO_PI)
        full = (hi - lo) >= _TWO_PI
        return Interval(np.where(has_min | full, -1.0, vmin), np.where(has_max | full, 1.0, vmax))

    def cos(self) -> "Interval":
        return (self + math.pi / 2).sin()

    def abs(self) -> "Interval":
        lo = np.where((self.lo <= 0) & (self.hi >= 0), 0.0, np.minimum(np.abs(self.lo), np.abs(self.hi)))
        return Interval(lo, np.maximum(np.abs(self.lo), np.abs(self.hi)))

    def sqrt(self) -> "Interval":
        if np.any(self.lo < 0):
            raise ValueError(f"sqrt of an interval reaching below zero (lo = {np.min(self.lo)})")
        return Interval(np.sqrt(self.lo), np.sqrt(self.hi))


class MultiInterval:
    """A union of intervals (from division by an interval containing zero, Sec. 2.3.3).

    Arithmetic acts piecewise (all pairs for two multi-intervals); ``hull()`` is the smallest
    interval containing the union.
    """

    __slots__ = ("pieces",)
    __array_ufunc__ = None

    def __init__(self, pieces: Sequence[Interval]):
        if not pieces:
            raise ValueError("a multi-interval needs at least one piece")
        self.pieces = tuple(pieces)

    def hull(self) -> Interval:
        lo = self.pieces[0].lo
        hi = self.pieces[0].hi
        for p in self.pieces[1:]:
            lo, hi = np.minimum(lo, p.lo), np.maximum(hi, p.hi)
        return Interval(lo, hi)

    def contains(self, x) -> np.ndarray:
        out = self.pieces[0].contains(x)
        for p in self.pieces[1:]:
            out = out | p.contains(x)
        return out

    def _map(self, fn) -> "MultiInterval":
        out = []
        for p in self.pieces:
            q = fn(p)
            out.extend(q.pieces if isinstance(q, MultiInterval) else (q,))
        return MultiInterval(tuple(out))

    def __add__(self, o):
        return self._map(lambda p: p + o)

    __radd__ = __add__

    def __neg__(self):
        return self._map(lambda p: -p)

    def __sub__(self, o):
        return self._map(lambda p: p - o)

    def __rsub__(self, o):
        return self._map(lambda p: o - p)

    def __mul__(self, o):
        return self._map(lambda p: p * o)

    __rmul__ = __mul__

    def __truediv__(self, o):
        return self._map(lambda p: p / o)

    def __rtruediv__(self, o):
        return self._map(lambda p: Interval._coerce(o) / p)

    def __pow__(self, k):
        return self._map(lambda p: p ** k)

    def sin(self):
        return self._map(Interval.sin)

    def cos(self):
        return self._map(Interval.cos)

    def abs(self):
        return self._map(Interval.abs)

    def __repr__(self) -> str:
        return f"MultiInterval({list(self.pieces)!r})"


def _dispatch(name: str, npfn):
    def fn(x):
        if isinstance(x, (Interval, MultiInterval)):
            return getattr(x, name)()
        return npfn(x)
    fn.__name__ = name
    fn.__doc__ = f"{name} of a float/array or the exact range of {name} over an interval."
    return fn


sin = _dispatch("sin", np.sin)
cos = _dispatch("cos", np.cos)
iabs = _dispatch("abs", np.abs)
sqrt = _dispatch("sqrt", np.sqrt)


def sqr(x):
    """x**2 (the tight square for intervals: [0, ...] when 0 is inside)."""
    return x ** 2


def _sub_boxes(box: Sequence[tuple[float, float]], splits) -> list[Interval]:
    """The k_1 x ... x k_p grid of sub-boxes of ``box``: one Interval per parameter, each with a
    trailing axis of length prod(k) (the sub-box index)."""
    box = [(float(lo), float(hi)) for lo, hi in box]
    for k, (lo, hi) in enumerate(box):
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ValueError(f"parameter box entry {k} must be finite with lo <= hi, got [{lo}, {hi}]")
    ks = [int(splits)] * len(box) if np.ndim(splits) == 0 else [int(s) for s in splits]
    if len(ks) != len(box) or min(ks, default=1) < 1:
        raise ValueError(f"splits must be a positive integer or one per parameter, got {splits!r}")
    edges = [np.linspace(lo, hi, k + 1) for (lo, hi), k in zip(box, ks)]
    cells = list(itertools.product(*(range(k) for k in ks)))
    return [Interval(np.array([e[c[d]] for c in cells]), np.array([e[c[d] + 1] for c in cells]))
            for d, e in enumerate(edges)]


def bounds(f: Callable, v: Sequence, box: Sequence[tuple[float, float]], splits=1
           ) -> tuple[np.ndarray, np.ndarray]:
    """Enclosure [g_lo(v_j), g_hi(v_j)] of f(v_j, p) over p in ``box`` (thesis Sec. 2.3.3).

    ``v`` is a sequence of the function's input arrays (each of shape (N,)); ``f(v, p)`` is
    evaluated once with each v-component of shape (N, 1) and each parameter an Interval batch of
    shape (S,) over the S = prod(splits) sub-boxes; the union over the sub-boxes gives the bound.
    Multi-interval results are hulled.  Raises ValueError if the enclosure is unbounded (a
    divisor interval contained zero on some sub-box) naming the first such sample.
    """
    parts = _sub_boxes(box, splits)
    cols = [np.asarray(c, dtype=float).reshape(-1, 1) for c in v]
    out = f(cols, parts)
    if not isinstance(out, (Interval, MultiInterval)):
        raise ValueError("f does not depend on the uncertain parameters (its value is not an interval)")
    h = out.hull()
    N = max(c.shape[0] for c in cols) if cols else 1
    lo = np.broadcast_to(h.lo, (N, parts[0].lo.size) if parts else (N, 1)).min(axis=1)
    hi = np.broadcast_to(h.hi, (N, parts[0].lo.size) if parts else (N, 1)).max(axis=1)
    bad = ~(np.isfinite(lo) & np.isfinite(hi))
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise ValueError(f"the interval bound is unbounded at sample {j} (v = {[float(c[j, 0]) for c in cols]}): "
                         "a divisor's interval contains zero there; split the parameter box finer")
    return lo, hi


def sampled_range(f: Callable, v: Sequence, box: Sequence[tuple[float, float]], points: int = 5
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Inner estimate of the range: min/max of f over a points^p grid of parameter values
    (including the corners).  Always inside ``bounds``; used to measure overestimation."""
    grids = [np.linspace(lo, hi, points) for lo, hi in box]
    combos = np.array(list(itertools.product(*grids)))  # (P, p)
    cols = [np.asarray(c, dtype=float).reshape(-1, 1) for c in v]
    vals = np.asarray(f(cols, [combos[:, d] for d in range(combos.shape[1])]), dtype=float)
    vals = np.broadcast_to(vals, (max(c.shape[0] for c in cols), combos.shape[0]))
    return vals.min(axis=1), vals.max(axis=1)


def _bb_side(f, cols, lo0, hi0, sign: float, tol: float, max_iter: int, max_boxes: int):
    """One side of the branch and bound, on h = sign * f: per sample a certified lower bound of
    min h over the box, and the least value of h found (at box midpoints)."""
    N, p = cols[0].shape[0], lo0.size
    width0 = np.where(hi0 > lo0, hi0 - lo0, 1.0)
    idx = np.arange(N)
    blo = np.tile(lo0, (N, 1))
    bhi = np.tile(hi0, (N, 1))
    best = np.full(N, np.inf)        # least h found: min h <= best
    settled = np.full(N, np.inf)     # least interval bound of the boxes set aside as tight enough
    low = np.zeros(0)
    for it in range(max_iter):
        args = [c[idx] for c in cols]
        out = f(args, [Interval(blo[:, d], bhi[:, d]) for d in range(p)])
        h = out.hull() if isinstance(out, (Interval, MultiInterval)) else Interval(out, out)
        low = np.broadcast_to(h.lo if sign > 0 else -h.hi, idx.shape).copy()
        mid = np.asarray(f(args, [0.5 * (blo[:, d] + bhi[:, d]) for d in range(p)]), dtype=float)
        np.minimum.at(best, idx, np.broadcast_to(sign * mid, idx.shape))
        b = best[idx]
        # low > best: the box cannot hold the minimum (dropped); low >= best - tol: tight enough
        tight = (low >= b - tol) & (low <= b)
        np.minimum.at(settled, idx[tight], low[tight])
        split = low < b - tol
        if not split.any() or it == max_iter - 1 or 2 * int(split.sum()) > max_boxes:
            idx, low = idx[split], low[split]
            break
        k_lo, k_hi = blo[split], bhi[split]
        d = np.argmax((k_hi - k_lo) / width0, axis=1)
        r = np.arange(d.size)
        m = 0.5 * (k_lo[r, d] + k_hi[r, d])
        a_hi, b_lo = k_hi.copy(), k_lo.copy()
        a_hi[r, d] = m
        b_lo[r, d] = m
        idx = np.concatenate([idx[split], idx[split]])
        blo = np.vstack([k_lo, b_lo])
        bhi = np.vstack([a_hi, k_hi])
    bound = settled.copy()
    np.minimum.at(bound, idx, low)       # boxes still open when the budget ran out
    return bound, best


def bounds_bb(f: Callable, v: Sequence, box: Sequence[tuple[float, float]], *, tol: float = 1e-6,
              max_iter: int = 60, max_boxes: int = 2_000_000) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Branch-and-bound enclosure of f(v_j, p) over the parameter box (thesis Sec. 2.3.3).

    ``f`` is called with v-components of shape (K,) and parameters as Interval batches (or
    floats, for the midpoint values) of shape (K,), elementwise.  Returns (g_lo, g_hi, gap): the
    enclosure and, per sample, its certified overestimation bound (g_lo is within gap_lo of a
    value f takes, likewise g_hi; gap = max of the two).  Where the iteration or box budget ran
    out the gap exceeds ``tol`` but the enclosure is still valid.
    """
    lo0 = np.array([float(a) for a, _ in box])
    hi0 = np.array([float(b) for _, b in box])
    if not (np.all(np.isfinite(lo0)) and np.all(np.isfinite(hi0)) and np.all(lo0 <= hi0)):
        raise ValueError(f"parameter box must be finite with lo <= hi, got {list(box)}")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol!r}")
    cols = [np.asarray(c, dtype=float).reshape(-1) for c in v]
    lb, best_lo = _bb_side(f, cols, lo0, hi0, 1.0, tol, max_iter, max_boxes)
    ub_neg, best_hi = _bb_side(f, cols, lo0, hi0, -1.0, tol, max_iter, max_boxes)
    g_lo, g_hi = lb, -ub_neg
    if not (np.all(np.isfinite(g_lo)) and np.all(np.isfinite(g_hi))):
        j = int(np.flatnonzero(~(np.isfinite(g_lo) & np.isfinite(g_hi)))[0])
        raise ValueError(f"the interval bound is unbounded at sample {j}: a divisor's interval contains zero")
    gap = np.maximum(best_lo - g_lo, g_hi + best_hi)   # found min - g_lo, g_hi - found max
    return g_lo, g_hi, gap
