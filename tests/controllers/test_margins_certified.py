"""Certified margins (controllers.margins): LMI bisection against closed forms and seed 003.

Scalar loop x' = a x + (b / s) u(t - tau), u = -k x (a = b = 1, k = 20):
* mass scale (B / s): without delay the loop is stable iff a - b k / s < 0, i.e. s < b k / a = 20,
  and one-rule quadratic stability is exact for a scalar system, so the certified margin is 20;
* delay: the exact margin is tau* = arccos(a / (b k)) / sqrt((b k)^2 - a^2) = 76.13 ms; a
  Lyapunov-Krasovskii certificate is sufficient only, so the certified value must stay below it.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.controllers.margins import certified_delay_margin, certified_mass_margin, delay_stability, gains_of
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed.seed003 import K23 as SEED003_K23
from tsfuzzy.models.ts_model import TSModel

TAU_STAR = math.acos(1 / 20) / math.sqrt(399)


def _scalar(plant="two_link"):
    return TSModel.linear(np.array([[1.0]]), np.array([[1.0]]), name="scalar", meta={"plant": plant})


def test_certified_mass_margin_of_the_scalar_loop_is_exact():
    r = certified_mass_margin(_scalar(), np.array([[-20.0]]), rel_tol=1e-4)
    assert r.value == pytest.approx(20.0, rel=2e-3) and r.value <= 20.0 <= r.bracket[1]


def test_certified_delay_margin_of_the_scalar_loop_is_below_the_exact_one():
    r = certified_delay_margin(_scalar(), np.array([[-20.0]]), hi=0.03, rel_tol=1e-3,
                               d_grid=[(0.1, 0.1), (0.5, 0.05)])
    print(f"\nscalar loop: certified {r.value * 1e3:.2f} ms (d2, d3 = {r.settings['d2']}, {r.settings['d3']}), "
          f"exact {TAU_STAR * 1e3:.2f} ms")
    assert 0.6 * TAU_STAR < r.value < TAU_STAR
    assert r.bracket[1] - r.bracket[0] <= 1e-3 * r.bracket[1] + 1e-12
    # no LMI certifies the exact margin or beyond
    with pytest.raises(Exception):
        delay_stability(_scalar(), np.array([[-20.0]]), TAU_STAR * 1.01)


def test_seed003_gain_23_certified_delay_margin_is_below_the_measured_one():
    """K(23) on the 9-rule manipulator model (the model as a polytope, one common gain).
    Certified (d2, d3) = (0.1, 0.01): 11.17 ms; measured on MuJoCo (tests/envs/test_margins.py):
    holds at 21 ms, not 22 ms; the seed's Fig. 3 oscillates at 24 ms."""
    r = certified_delay_margin(get_model("two_link_9rule"), SEED003_K23, d2=0.1, d3=0.01, hi=0.01, rel_tol=1e-2)
    print(f"\nK(23): certified delay margin {r.value * 1e3:.3f} ms, bracket {[b * 1e3 for b in r.bracket]}")
    assert r.value == pytest.approx(0.01117, rel=0.02)
    assert r.value < 0.021


def test_bad_input_is_a_clear_error():
    m = get_model("two_link_9rule")
    with pytest.raises(ValueError, match="gains must be"):
        gains_of(m, np.zeros((3, 3)))
    with pytest.raises(ValueError, match="forces all scale with the masses"):
        certified_mass_margin(get_model("tora_4rule"), np.zeros((1, 4)))
    with pytest.raises(ValueError, match="tau_bar"):
        delay_stability(m, SEED003_K23, -1.0)
    r = certified_delay_margin(_scalar(), np.array([[5.0]]))        # u = +5 x: unstable at tau = 0
    assert r.value is None and "without delay" in r.message


def test_certified_margins_that_hold_up_to_the_search_limit_say_so():
    """x' = -x + u(t - tau) with u = 0: stable for every delay and every mass scale -- the searches
    stop at their limits with the bracket (value, None) and a message, not a loop."""
    m = TSModel.linear(np.array([[-1.0]]), np.array([[1.0]]), name="stable", meta={"plant": "two_link"})
    r = certified_delay_margin(m, np.array([[0.0]]), hi=0.05, max_tau=0.3)
    assert r.bracket[1] is None and r.value == pytest.approx(0.2) and "search limit" in r.message
    q = certified_mass_margin(m, np.array([[0.0]]), max_scale=10.0)
    assert q.bracket[1] is None and q.value == pytest.approx(8.0) and "search limit" in q.message



def test_delay_margin_over_norm_bounded_uncertainty_equals_the_vertex_lmis():
    """q'' = q + (1 + 0.3 Delta) u(t - tau), u = -20 q - 5 q', |Delta| <= 1: one full-block term on B,
    so the S-procedure rows of ``uncertainty=True`` are lossless (Petersen's lemma) and the LMIs
    over the uncertainty are the nominal LMIs at the vertices B (1 +- 0.3) with common variables
    -- which ``theta_box=(0.7, 1.3)`` builds by another path.  Both bisections must give the same
    margin; it is below the nominal one and below the worst vertex's alone."""
    from tsfuzzy.models.uncertainty import NormBounded

    m = TSModel.linear(np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0], [1.0]]), name="dbl", meta={})
    unc = m.with_(norm_bounded=NormBounded.from_interval_bounds(np.zeros((1, 2, 2)), np.array([[[0.0], [0.3]]])))
    K = np.array([[-20.0, -5.0]])
    kw = dict(hi=0.03, rel_tol=1e-3, d_grid=[(0.1, 0.1)])
    robust = certified_delay_margin(unc, K, uncertainty=True, **kw)
    vertices = certified_delay_margin(m, K, theta_box=(0.7, 1.3), **kw)
    nominal = certified_delay_margin(m, K, **kw)
    worst = certified_delay_margin(m, K, theta_box=(1.3, 1.3), **kw)
    print(f"\nrobust {robust.value * 1e3:.2f} ms, vertices {vertices.value * 1e3:.2f} ms, worst vertex alone "
          f"{worst.value * 1e3:.2f} ms, nominal {nominal.value * 1e3:.2f} ms")
    assert robust.value == pytest.approx(vertices.value, rel=2e-3)
    assert robust.value < 0.9 * worst.value and worst.value < 0.95 * nominal.value
    with pytest.raises(ValueError, match="norm-bounded"):
        delay_stability(m, K, 0.01, uncertainty=True)
