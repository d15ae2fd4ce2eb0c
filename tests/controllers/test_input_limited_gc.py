"""Guaranteed-cost tracking with input bounds on an invariant set (controllers/lmi/cost.py,
``u_bound="invariant"``, an addition to the thesis), checked independently of the LMIs:

* the invariance inequality V' <= -lambda (V - L) with V = xi' P xi at random states of the
  ellipsoid {V <= L}, random memberships of the rule base and random reference inputs r'r <= r_peak;
* |K_j xi| <= u_max and |x_i| <= d_i on the ellipsoid (its support function), xi(0) inside;
* a closed-loop T-S simulation from x(0) with a reference input of peak r_peak stays inside.
"""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import InfeasibleDesign, guaranteed_cost_tracking
from tsfuzzy.models.library import get_model

AR = np.array([[0.0, 1.0], [-4.0, -3.0]])
X0, XR0 = [0.3, 0.0], [0.0, 0.0]


def _design(u_max=5.0, **kw):
    m = get_model("pendulum_2rule")
    kw = {"robust": False, "relaxation": "tanaka_wang", "reference_channel": "reference", "u_max": [u_max],
          "u_bound": "invariant", "r_peak": 1.0, "inv_rate": 1.0, **kw}
    return guaranteed_cost_tracking(m, np.eye(2), np.eye(1), AR, X0, XR0, 10.0, **kw)


@pytest.fixture(scope="module")
def limited():
    return _design()


def _xi_gains(d):
    K1, K2 = d.gains["K1"], d.gains["K2"]
    return np.concatenate([K1, K1 + K2], axis=2)            # u = K1 x + K2 x_r = K1 e + (K1 + K2) x_r


def test_bounds_hold_on_the_invariant_ellipsoid(limited):
    d = limited
    n = d.model.n_states
    T = np.block([[np.eye(n), -np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    Tinv = np.linalg.inv(T)
    Pxi = Tinv.T @ d.lyapunov["P"] @ Tinv                     # P is stored for x_bar = (x, x_r); xi = T x_bar
    L = d.bound["u_level"]
    xi0 = T @ np.concatenate([X0, XR0])
    assert xi0 @ Pxi @ xi0 <= L * (1 + 1e-6)
    S = np.linalg.inv(Pxi) * L                                # the ellipsoid {xi' S^-1 xi <= 1}
    Kxi = _xi_gains(d)
    for j in range(d.model.n_rules):
        for k in range(d.model.n_inputs):
            sup = float(np.sqrt(Kxi[j, k] @ S @ Kxi[j, k]))   # max of |K_jk xi| over the ellipsoid
            assert sup <= 5.0 * (1 + 1e-6)
            assert sup == pytest.approx(d.bound["u_bound"][k], rel=1e-6) or sup < d.bound["u_bound"][k]
    lo, hi = np.array(d.model.domain.state).T
    for i in range(n):
        c = np.zeros(2 * n)
        c[i] = c[n + i] = 1.0                                  # x_i = e_i + x_r,i
        assert np.sqrt(c @ S @ c) <= min(-lo[i], hi[i]) * (1 + 1e-6)
    assert d.bound["u_form"] == "invariant" and "invariant-set" in d.theorem


def test_invariance_inequality_at_random_points(limited):
    d = limited
    m = d.model
    n = m.n_states
    T = np.block([[np.eye(n), -np.eye(n)], [np.zeros((n, n)), np.eye(n)]])
    Tinv = np.linalg.inv(T)
    Pxi = Tinv.T @ d.lyapunov["P"] @ Tinv
    L, lam, rho = d.bound["u_level"], d.bound["inv_rate"], d.bound["r_peak"]
    Kxi = _xi_gains(d)
    Ax = np.zeros((m.n_rules, 2 * n, 2 * n))
    Ax[:, :n, :n], Ax[:, :n, n:], Ax[:, n:, n:] = m.A, m.A - AR, AR
    Bx = np.concatenate([m.B, np.zeros_like(m.B)], axis=1)
    Dr = np.vstack([-np.eye(n), np.eye(n)])
    rng = np.random.default_rng(0)
    C = np.linalg.cholesky(np.linalg.inv(Pxi) * L)
    worst = -np.inf
    for _ in range(4000):
        z = rng.normal(size=2 * n)
        xi = C @ (z / np.linalg.norm(z)) * rng.uniform(0.2, 1.0) ** 0.5
        x = xi[:n] + xi[n:]
        mu = m.rule_base.memberships(x[None])[0]
        A = np.einsum("i,ikl->kl", mu, Ax)
        B = np.einsum("i,ikl->kl", mu, Bx)
        K = np.einsum("j,jkl->kl", mu, Kxi)
        r = rng.normal(size=n)
        r *= np.sqrt(rho) * rng.uniform(0, 1) / np.linalg.norm(r)
        V = xi @ Pxi @ xi
        Vdot = 2 * xi @ Pxi @ ((A + B @ K) @ xi + Dr @ r)
        worst = max(worst, Vdot + lam * (V - L * (r @ r) / rho))
    assert worst <= 1e-9 * L                                   # V' <= -lambda (V - L r'r / r_peak)


def test_closed_loop_simulation_stays_inside(limited):
    from tsfuzzy.controllers.pdc import PDCPolicy

    d = limited
    m = d.model
    pol = PDCPolicy.from_design(d, state_index=[0, 1], reference_index=[2, 3])
    x, xr = np.array(X0), np.array(XR0)
    h, umax = 1e-3, 0.0
    for k in range(5000):                                     # 5 s, r(t) = [sin 3t, cos 3t] (r'r = 1 = r_peak)
        t = k * h
        u = pol(np.concatenate([x, xr]))
        umax = max(umax, float(np.abs(u).max()))
        r = np.array([np.sin(3 * t), np.cos(3 * t)])
        x, xr = x + h * m.rhs(x, u), xr + h * (AR @ xr + r)
        assert np.abs(x[0]) <= 1.309 and np.abs(x[1]) <= 6.0
    assert umax <= 5.0


def test_bad_input_and_infeasibility():
    with pytest.raises(ValueError, match="r_peak"):
        _design(r_peak=None)
    with pytest.raises(ValueError, match="inv_rate"):
        _design(inv_rate=0.0)
    with pytest.raises(ValueError, match="u_bound must be"):
        _design(u_bound="ellipse")
    with pytest.raises(ValueError, match="robust=False"):
        _design(robust=True)
    with pytest.raises(InfeasibleDesign, match="invariant set"):
        _design(u_max=1e-4, u_search=2)
