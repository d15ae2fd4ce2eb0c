"""Metrics and certificate checks against closed forms (pure numpy paths), and the LQR baseline's
linearization against the plants' analytic Jacobians."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sl

from controllers.baselines import lqr_gain
from controllers.evaluation import mass_issue
from envs.config import make_env

from controllers.certificate import check_certificate
from envs.metrics import trajectory_metrics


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


def _linear_closed_loop(A, B, K, x0, T=30.0, h=1e-3):
    """Exact samples of x' = (A + B K) x, u = K x."""
    Phi = sl.expm((A + B @ K) * h)
    n = int(round(T / h))
    X = np.empty((n + 1, len(x0)))
    X[0] = x0
    for k in range(n):
        X[k + 1] = Phi @ X[k]
    return np.arange(n + 1) * h, X


def test_j0_certificate_of_the_quadratic_cost_design_is_tight_for_one_rule():
    """One rule: the LMI design is the LQR (Riccati) solution and J(inf) = x0' P x0 exactly for
    the continuous loop.  Sampled with a zero-order hold of h (u = K x(t_k-1) on (t_k-1, t_k],
    exact samples of the plant), the measured J exceeds the tight bound by O(h): 7.1e-4 at
    h = 1 ms, 6.9e-5 at 0.1 ms -- the verdict "fails" there is the sampled-data loop's, which is
    why the testbed flags holds longer than the physics step as a broken hypothesis."""
    from controllers.lmi import quadratic_cost_regulation
    from models.fuzzy import RuleBase
    from models.ts_model import TSModel

    A = np.array([[0.0, 1.0], [2.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    rb = RuleBase(premises=(), rules=({},))
    d = quadratic_cost_regulation(TSModel("one", rb, A[None], B[None]), np.diag([3.0, 1.0]), [[0.2]],
                                  [1.0, -0.5])
    K = d.gains["K"][0]
    x0 = np.array([1.0, -0.5])
    excess = []
    for h in (1e-3, 1e-4):
        t, X = _linear_closed_loop(A, B, K, x0, h=h)
        U = np.vstack([np.zeros((1, 1)), X[:-1] @ K.T])
        c = check_certificate(d, {"t": t, "x": X, "x_r": None, "u": U})
        assert c["kind"] == "J0" and c["applies"]
        assert c["bound"] == pytest.approx(float(x0 @ d.lyapunov["P"] @ x0), rel=1e-12)
        excess.append(c["ratio"] - 1)
    assert 1e-4 < excess[0] < 2e-3 and 0 < excess[1] < 0.15 * excess[0]
    # a trajectory with twice the input violates it by far
    c2 = check_certificate(d, {"t": t, "x": X, "x_r": None, "u": 2 * U})
    assert c2["holds"] is False and c2["ratio"] > 1.5


def test_decay_rate_certificate_measures_the_lyapunov_rate():
    """V = x'Px along x' = -a x (scalar model): measured rate a for any P; holds iff a >= alpha."""
    from controllers.lmi import max_decay_rate
    from models.fuzzy import RuleBase
    from models.ts_model import TSModel

    rb = RuleBase(premises=(), rules=({},))
    d = max_decay_rate(TSModel("one", rb, np.array([[[1.0]]]), np.array([[[1.0]]])), mu=5.0, phi=1.0)
    alpha = d.bound["value"]
    K = float(d.gains["K"][0, 0, 0])
    a_cl = -(1.0 + K)                                     # closed-loop decay rate
    assert a_cl >= alpha * (1 - 1e-3)
    t = np.linspace(0, 3, 3001)
    x = np.exp(-a_cl * t)[:, None]
    c = check_certificate(d, {"t": t, "x": x, "u": K * x})
    assert c["measured"] == pytest.approx(a_cl, rel=1e-9) and c["holds"] and c["applies"]
    slow = np.exp(-0.5 * alpha * t)[:, None]
    assert check_certificate(d, {"t": t, "x": slow, "u": K * slow})["holds"] is False


def test_lqr_baseline_linearizes_the_analytic_plants():
    """Two-link at upright: A = [[0,1,0,0],[2g,0,-g,0],[0,0,0,1],[-2g,0,2g,0]], B = [0; M(0)^-1]
    (M(0) = [[2, 1], [1, 1]]).  B equals the 9-rule model's B5; A differs from its A5
    (a21 = 11.13 vs 2g = 19.62): the Tseng et al. local models are not Jacobians."""
    from models.library import get_model
    from models.plants.cartpole import CartPole
    from models.plants.two_link import TwoLink

    g = 9.81
    K, lin = lqr_gain(TwoLink(), np.eye(4), np.eye(2))
    A = np.array([[0, 1, 0, 0], [2 * g, 0, -g, 0], [0, 0, 0, 1], [-2 * g, 0, 2 * g, 0]])
    np.testing.assert_allclose(lin["A"], A, atol=1e-6)
    np.testing.assert_allclose(lin["B"], get_model("two_link_9rule").B[4], atol=1e-9)
    assert np.all(np.linalg.eigvals(lin["A"] + lin["B"] @ K).real < 0)
    # cart-pole: x2' = (g x1 - a u) / (4l/3 - a m l) at the origin, a = 1/(m + M)
    K, lin = lqr_gain(CartPole(), np.eye(2), np.eye(1))
    a, m, l = 1 / 11.5, 2.5, 0.5
    den = 4 * l / 3 - a * m * l
    np.testing.assert_allclose(lin["A"], [[0, 1], [9.8 / den, 0]], rtol=1e-7)
    np.testing.assert_allclose(lin["B"], [[0], [-a / den]], rtol=1e-7)


def test_mass_issue_uses_the_model_ranges_for_robust_designs(cartpole_design):
    env = make_env("TSFuzzy/CartPole-v0", {})
    d = cartpole_design
    names = ("cart", "pole")
    u = env.unwrapped
    assert mass_issue(u.plant, u.nominal_values(), d, np.array([[8.0, 2.0], [10.0, 3.0]]), names) == ""
    msg = mass_issue(u.plant, u.nominal_values(), d, np.array([[9.0, 2.5], [9.0, 3.5]]), names)
    assert "pole mass gives m = 3.5, outside the model's range [2, 3]" in msg
    env.close()
