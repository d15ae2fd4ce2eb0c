"""Certificate checks (controllers.certificate) against closed forms: J0 of a one-rule
quadratic-cost design, the decay rate, and each certificate kind's dispatch and hypotheses on
duck-typed designs."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sl

from tsfuzzy.controllers.certificate import CHECKS, check_certificate, register_check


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
    from tsfuzzy.controllers.lmi import quadratic_cost_regulation
    from tsfuzzy.models.fuzzy import RuleBase
    from tsfuzzy.models.ts_model import TSModel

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
    from tsfuzzy.controllers.lmi import max_decay_rate
    from tsfuzzy.models.fuzzy import RuleBase
    from tsfuzzy.models.ts_model import TSModel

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




# ---------------------------------------------------------------- dispatch on duck-typed designs
def _design(kind, *, law="tracking_x", n=1, params=None, lyapunov=None, C=None, domain=None, **bound):
    from types import SimpleNamespace

    model = SimpleNamespace(n_states=n, name="toy", n_rules=1, C=C, rule_base=None,
                            domain=SimpleNamespace(state=domain) if domain is not None else None)
    return SimpleNamespace(model=model, bound={"kind": kind, **bound}, params=params or {}, law=law,
                           lyapunov=lyapunov or {})


T = np.linspace(0.0, 2.0, 2001)
ONE = np.ones((len(T), 1))


def test_gamma2_of_the_delay_design_uses_c_bar_on_x_and_x_r():
    """seed 003 eq. (9): int |C_bar [x; x_r]|^2 / int (w'w + r'r).  x = 0.1, x_r = 0.3, C_bar =
    [2, -1], w = 0.5, r = 1 over 2 s: (0.2 - 0.3)^2 / (0.25 + 1) = 0.008."""
    d = _design("gamma2", value=0.01, params={"C_bar": [[2.0, -1.0]]})
    c = check_certificate(d, {"t": T, "x": 0.1 * ONE, "x_r": 0.3 * ONE, "u": 0 * ONE, "w": 0.5 * ONE,
                              "r": ONE, "D_r": None})
    assert c["kind"] == "gamma2" and c["measured"] == pytest.approx(0.008, rel=1e-12) and c["holds"]
    assert c["error_energy"] == pytest.approx(0.02, rel=1e-12) and c["reference_energy"] == pytest.approx(2.0)
    assert not c["applies"] and any("nonzero initial state" in r for r in c["reasons"])


def test_gamma2_of_thm_4_4_uses_the_output_y_equals_c_x_over_w():
    d = _design("gamma2", law="regulation", value=2.0, params={"Q": [[4.0]]}, C=np.array([[[3.0]]]))
    x = np.where(T > 0, 0.1, 0.0)[:, None]                             # x(0) = 0
    c = check_certificate(d, {"t": T, "x": x, "u": 0 * ONE, "w": 0.5 * ONE})
    # int 4 (3 x)^2 / int w^2 = 4 * 0.09 * (2 - 0.0005) / (0.25 * 2)
    assert c["measured"] == pytest.approx(4 * 0.09 * (2 - 0.0005) / 0.5, rel=1e-9)
    assert c["output_energy"] > 0 and c["holds"] is True and c["applies"], c["reasons"]


def test_gamma2_with_feed_through_uses_y_equals_c_x_plus_du_u_plus_dw_w():
    """A model with the output channel of eq. (1.1): y = 3 x + 2 u + w (the nominal output).  x = 0.1 after
    t = 0, u = -0.2, w = 0.5: y = 0.3 - 0.4 + 0.5 = 0.4 for t > 0 and y(0) = -0.4 + 0.5 = 0.1, so with Q = 4
    the trapezoid gives 4 (0.16 (2 - 0.0005) + 0.01 * 0.0005) / (0.25 * 2)."""
    from types import SimpleNamespace

    from tsfuzzy.models.ts_model import TSModel

    m = TSModel.linear([[-1.0]], [[1.0]], C=[[3.0]], D=[[1.0]], Du=[[2.0]], Dw=[[1.0]])
    d = SimpleNamespace(model=m, bound={"kind": "gamma2", "value": 3.0}, params={"Q": [[4.0]]}, law="regulation",
                        lyapunov={})
    x = np.where(T > 0, 0.1, 0.0)[:, None]
    c = check_certificate(d, {"t": T, "x": x, "u": -0.2 * ONE, "w": 0.5 * ONE})
    assert c["measured"] == pytest.approx(4 * (0.16 * (2 - 0.0005) + 0.01 * 0.0005) / 0.5, rel=1e-9)
    assert c["holds"] is True


def test_rho2_is_the_tracking_error_energy_over_w_and_r():
    d = _design("rho2", value=0.1, params={"Q": [[2.0]]})
    zero = np.zeros((len(T), 1))
    c = check_certificate(d, {"t": T, "x": zero, "x_r": zero, "u": zero, "w": ONE, "r": ONE})
    assert c["measured"] == 0.0 and c["holds"] and c["applies"]
    c = check_certificate(d, {"t": T, "x": zero, "u": zero})
    assert c["measured"] is None and any("ratio is undefined" in r for r in c["reasons"])


def test_stable_kind_compares_the_late_error_with_the_tolerance():
    d = _design("stable", value=float("nan"))
    x = np.exp(-3 * T)[:, None]
    c = check_certificate(d, {"t": T, "x": x, "u": 0 * x}, {"converge_tol": 0.01})
    assert c["bound"] == 0.01 and c["measured"] == pytest.approx(math.exp(-3 * 1.8), rel=1e-3)
    assert c["holds"] is True
    c = check_certificate(d, {"t": T, "x": x, "u": 0 * x}, {"converge_tol": 0.001})
    assert c["holds"] is False


def test_every_broken_hypothesis_is_a_reason():
    d = _design("J0", law="regulation", value=1.0, params={"tau_bar": 0.01}, lyapunov={"P": [[1.0]]},
                domain=[[-0.5, 0.5]])
    x = np.linspace(1.0, 0.0, len(T))[:, None]
    cond = {"delay": 0.02, "saturated_steps": 7, "steps": 2000, "control_dt": 0.005, "physics_dt": 0.001,
            "noise": True, "disturbance": True, "mass_issue": "masses outside the model: test"}
    c = check_certificate(d, {"t": T, "x": x, "u": 0 * x}, cond)
    want = ["input delay 20 ms exceeds the design's tau_bar 10 ms", "actuator saturation in 7 of 2000",
            "zero-order hold of 5 ms", "measurement noise", "disturbance: the theorem has none",
            "masses outside the model: test", "state left the model's domain (x1 = 1"]
    assert len(c["reasons"]) == len(want) and not c["applies"]
    for r, w in zip(c["reasons"], want):
        assert r.startswith(w), (r, w)
    assert c["bound"] == pytest.approx(1.0) and c["holds"] is True      # J = 0 <= x0' P x0 = 1


def test_unknown_kind_is_reported_and_new_kinds_can_register_a_check():
    d = _design("toy_bound", value=2.0)
    c = check_certificate(d, {"t": T, "x": ONE, "u": ONE})
    assert c["measured"] is None and c["reasons"] == ["certificate kind 'toy_bound' has no measurement in this testbed"]
    register_check("toy_bound", lambda design, run: {"bound": design.bound["value"], "measured": 1.0, "holds": True})
    try:
        c = check_certificate(d, {"t": T, "x": ONE, "u": ONE})
        assert c["holds"] and c["ratio"] == 0.5 and c["applies"]
    finally:
        CHECKS.pop("toy_bound")


def test_decaying_measure_compares_the_envelope_of_the_last_quarter_with_the_second():
    """Kind "stable" with measure "decaying" (the sampled-data certificate's and the margin
    certificates' claim): e = exp(-t) on [0, 2]: peaks exp(-1.5) (last quarter) over exp(-0.5)
    (second) = exp(-1); e = exp(t) grows: exp(1), fails; a run at the noise floor holds."""
    d = _design("stable", value=float("nan"), measure="decaying")
    c = check_certificate(d, {"t": T, "x": np.exp(-T)[:, None], "u": 0 * ONE})
    assert c["bound"] == 1.0 and c["measured"] == pytest.approx(math.exp(-1), rel=1e-3) and c["holds"] is True
    c = check_certificate(d, {"t": T, "x": np.exp(T)[:, None], "u": 0 * ONE})
    assert c["measured"] == pytest.approx(math.exp(1), rel=2e-3) and c["holds"] is False and c["verdict"] == "FAILED"
    x = np.where(T < 0.4, 1.0, 1e-13 * (1 + 0.5 * np.sin(50 * T)))[:, None]    # converged, then rounding noise
    c = check_certificate(d, {"t": T, "x": x, "u": 0 * ONE})
    assert c["measured"] == 0.0 and c["holds"] is True
