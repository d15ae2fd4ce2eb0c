"""models.interval: the rules (2.25)-(2.28), multi-interval division (Sec. 2.3.3), exact ranges
of the elementary functions, and enclosure/convergence of the subdivided bounds."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.models.interval import Interval, MultiInterval, bounds, cos, sampled_range, sin, sqr


def iv(lo, hi):
    return Interval(lo, hi)


def same(a, lo, hi):
    return float(a.lo) == pytest.approx(lo, abs=1e-15) and float(a.hi) == pytest.approx(hi, abs=1e-15)


def test_basic_rules_2_25_to_2_28():
    a, b = iv(1, 2), iv(-3, 4)
    assert same(a + b, -2, 6)                 # (2.25)
    assert same(a - b, -3, 5)                 # (2.26)
    assert same(a * b, -6, 8)                 # (2.27): min/max of the four products
    assert same(iv(-2, -1) * iv(-3, 4), -8, 6)
    assert same(iv(2, 4) / iv(1, 2), 1, 4)    # (2.28)
    assert same(iv(2, 4) / iv(-2, -1), -4, -1)
    assert same(3 - a, 1, 2) and same(2 * a, 2, 4) and same(-a, -2, -1) and same(a / 2, 0.5, 1)
    assert same(np.float64(1.0) + a, 2, 3)    # numpy scalars on the left defer to Interval


def test_division_by_intervals_containing_zero():
    # Sec. 2.3.3: 1/[b, 0] = [-inf, 1/b], 1/[0, b] = [1/b, inf]
    assert same(1 / iv(-2, 0), -math.inf, -0.5)
    assert same(1 / iv(0, 4), 0.25, math.inf)
    # b_lo < 0 < b_hi: the multi-interval [-inf, 1/b_lo] u [1/b_hi, inf]
    q = iv(1, 1) / iv(-2, 4)
    assert isinstance(q, MultiInterval) and len(q.pieces) == 2
    assert same(q.pieces[0], -math.inf, -0.5) and same(q.pieces[1], 0.25, math.inf)
    assert q.contains(-1.0) and q.contains(1.0) and not q.contains(0.0) and not q.contains(0.1)
    # arithmetic on the pieces: 2 + 1/[-2, 4] excludes (1.5, 2.25)
    r = 2 + q
    assert r.contains(1.5) and r.contains(2.25) and not r.contains(2.0)
    assert same(r.hull(), -math.inf, math.inf)
    with pytest.raises(ValueError, match=r"\[0, 0\]"):
        iv(1, 2) / iv(0, 0)


def test_elementary_ranges_are_exact():
    assert same(sin(iv(0, 3)), 0.0, 1.0)
    assert same(sin(iv(-0.1, 0.2)), math.sin(-0.1), math.sin(0.2))
    assert same(sin(iv(4, 5)), -1.0, max(math.sin(4), math.sin(5)))
    assert same(cos(iv(-0.1, 0.2)), math.cos(0.2), 1.0)
    assert same(sin(iv(0, 7)), -1, 1)
    assert same(sqr(iv(-2, 1)), 0, 4) and same(iv(-2, 1) ** 3, -8, 1)
    assert same(iv(-3, 2).abs(), 0, 3)
    # batch: one Interval holding many intervals
    x = np.linspace(-6, 6, 101)
    s = sin(Interval(x, x + 0.5))
    grid = np.linspace(0, 0.5, 2001)
    vals = np.sin(x[:, None] + grid[None])
    assert np.allclose(s.lo, vals.min(axis=1), atol=1e-6) and np.allclose(s.hi, vals.max(axis=1), atol=1e-6)
    assert np.all(s.lo <= vals.min(axis=1) + 1e-15) and np.all(s.hi >= vals.max(axis=1) - 1e-15)


def _g(v, p):
    (x,), (m, k) = v, p
    return (sin(x) * m - k * x ** 2) / (1 + m * cos(x) ** 2)


def test_bounds_enclose_and_converge_with_splitting():
    x = np.linspace(-1.5, 1.5, 31)
    box = [(0.5, 2.0), (0.1, 0.4)]
    s_lo, s_hi = sampled_range(_g, [x], box, points=41)
    widths = []
    for k in (1, 4, 16):
        lo, hi = bounds(_g, [x], box, splits=k)
        assert np.all(lo <= s_lo + 1e-12) and np.all(hi >= s_hi - 1e-12)     # always an enclosure
        widths.append(np.max((s_lo - lo) + (hi - s_hi)))
    assert widths[0] > widths[1] > widths[2]
    assert widths[2] < widths[0] / 10            # overestimation ~ 1/k
    assert widths[2] < 0.05                      # 16 x 16 boxes (measured 0.034)


def test_bounds_errors():
    with pytest.raises(ValueError, match="lo <= hi"):
        bounds(_g, [np.zeros(3)], [(2.0, 1.0), (0.1, 0.2)])
    with pytest.raises(ValueError, match="splits"):
        bounds(_g, [np.zeros(3)], [(1.0, 2.0), (0.1, 0.2)], splits=0)

    def h(v, p):
        (x,), (b,) = v, p
        return x / b

    with pytest.raises(ValueError, match="unbounded at sample 0"):
        bounds(h, [np.ones(2)], [(-1.0, 1.0)])
    with pytest.raises(ValueError, match="lo > hi"):
        Interval(2.0, 1.0)


def test_branch_and_bound_is_certified_and_tight():
    """Sec. 2.3.3's branch and bound: the enclosure holds, and it lies within its reported gap of
    values f takes -- checked against a dense parameter grid computed independently."""
    from tsfuzzy.models.interval import bounds_bb
    x = np.linspace(-1.5, 1.5, 31)
    box = [(0.5, 2.0), (0.1, 0.4)]
    lo, hi, gap = bounds_bb(_g, [x], box, tol=1e-7)
    assert gap.max() <= 1e-7
    m, k = np.meshgrid(np.linspace(0.5, 2.0, 401), np.linspace(0.1, 0.4, 401))
    vals = (np.sin(x)[:, None, None] * m - k * x[:, None, None] ** 2) / (1 + m * np.cos(x)[:, None, None] ** 2)
    d_lo, d_hi = vals.min(axis=(1, 2)), vals.max(axis=(1, 2))
    assert np.all(lo <= d_lo + 1e-12) and np.all(hi >= d_hi - 1e-12)
    assert np.all(d_lo - lo <= 1e-6) and np.all(hi - d_hi <= 1e-6)     # the grid's own resolution ~1e-6
    # uniform splitting at 16 x 16 is looser than the certified bound
    u_lo, u_hi = bounds(_g, [x], box, splits=16)
    assert np.all(u_lo <= lo + 1e-12) and np.max(lo - u_lo) > 1e-3
    with pytest.raises(ValueError, match="tol"):
        bounds_bb(_g, [x], box, tol=0)
