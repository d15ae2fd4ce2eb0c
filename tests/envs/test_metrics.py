"""Trajectory metrics (envs.metrics) against closed forms: ISE/IAE/energy/J of exponential
errors, the integrals' quadrature rules, settling, saturation and divergence reasons."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.envs.metrics import integrate_abs, integrate_hold, integrate_quadratic, trajectory_metrics


def test_metrics_of_exponential_error_match_closed_forms():
    t = np.linspace(0.0, 5.0, 50001)
    x = np.stack([np.exp(-t), -2 * np.exp(-2 * t)], axis=1)
    u = np.zeros((len(t), 1))
    u[1:, 0] = 3.0
    sat = np.zeros(len(t), bool)
    sat[1:101] = True
    m = trajectory_metrics(t, x, None, u, Q=np.diag([2.0, 1.0]), R=[[0.5]], transient=1.0, saturated=sat)
    ise0, ise1 = (1 - math.exp(-10)) / 2, 4 * (1 - math.exp(-20)) / 4
    assert m["ise"] == pytest.approx(ise0 + ise1, rel=1e-7)
    assert m["ise_per_state"] == pytest.approx([ise0, ise1], rel=1e-7)
    assert m["iae"] == pytest.approx((1 - math.exp(-5)) + (1 - math.exp(-10)), rel=1e-7)
    assert m["control_energy"] == pytest.approx(9.0 * 5.0, rel=1e-12)
    assert m["cost_J"] == pytest.approx(2 * ise0 + ise1 + 0.5 * 45.0, rel=1e-7)
    assert m["max_abs_u"] == 3.0 and m["max_abs_u_per_input"] == [3.0]
    assert m["error_after_transient"] == pytest.approx(math.exp(-1), rel=1e-9)      # max(e^-1, 2 e^-2)
    assert m["error_after_transient_per_state"] == pytest.approx([math.exp(-1), 2 * math.exp(-2)], rel=1e-9)
    # converged: within 10% of max|e(0)| = 2; settling when max(e^-t, 2 e^-2t) <= 0.2 -> t = ln 5
    assert m["converged"] and not m["diverged"]
    assert m["settling_time"] == pytest.approx(math.log(5.0), abs=2e-4)
    assert m["saturated_steps"] == 100 and m["saturated_fraction"] == pytest.approx(100 / 50000)
    assert m["final_error"] == pytest.approx(math.hypot(math.exp(-5), 2 * math.exp(-10)), rel=1e-12)


def test_metrics_divergence_reasons():
    t = np.linspace(0, 1, 101)
    grow = np.exp(5 * t)[:, None]
    m = trajectory_metrics(t, grow)
    assert m["diverged"] and m["divergence_reason"].startswith("error grew") and not m["converged"]
    m = trajectory_metrics(t, np.zeros((101, 1)) + 0.5, termination="domain: x1=2 outside [-1, 1]")
    assert m["diverged"] and m["divergence_reason"].startswith("domain") and not m["completed"]
    bounded = np.cos(20 * t)[:, None]           # starts at 1, stays within 1
    m = trajectory_metrics(t, bounded)
    assert not m["diverged"] and not m["converged"] and m["settling_time"] is None


def test_integrals_trapezoid_for_states_and_hold_for_inputs():
    """int_0^1 (2t)^2 dt = 4/3 (trapezoid: exact to O(h^2)); u held on (t[k-1], t[k]] is integrated
    from row k: rows [_, 1, 2, 3] on unit steps give 1 + 4 + 9 with weight W = 2."""
    t = np.linspace(0.0, 1.0, 2001)
    assert integrate_quadratic(t, 2 * t) == pytest.approx(4 / 3, rel=1e-6)
    assert integrate_quadratic(t, np.stack([t, t], 1), np.diag([1.0, 3.0])) == pytest.approx(4 / 3, rel=1e-6)
    assert integrate_abs(t, np.sin(2 * np.pi * t)) == pytest.approx(2 / np.pi, rel=1e-6)
    tt = np.array([0.0, 1.0, 2.0, 3.0])
    u = np.array([[99.0], [1.0], [2.0], [3.0]])                      # row 0 is ignored
    assert integrate_hold(tt, u, np.array([[2.0]])) == pytest.approx(2 * (1 + 4 + 9))
    assert integrate_hold(tt[:1], u[:1]) == 0.0
