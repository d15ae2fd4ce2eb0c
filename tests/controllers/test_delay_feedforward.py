"""Seed 003's input-delay H-infinity tracking with the model-matching feed-forward (an addition):
the shared block layout of Xi_ij (refactor), the two-DOF design on the error system, a delayed
simulation of the T-S model against the certified energy inequality, and the refusals."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsfuzzy.controllers.lmi import delay_hinf_tracking
from tsfuzzy.controllers.lmi.delay import feedforward_lag_bound
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model

BASELINE = Path(__file__).parent / "data" / "delay_refactor_baseline.npz"
AR = np.array([[0.0, 1.0], [-4.0, -3.0]])       # x_r1' = x_r2 as the pendulum's x1' = x2: matched


def reference(t):
    return np.array([0.0, 2.0 * np.sin(t)])


@pytest.fixture(scope="module")
def ff_design():
    """pendulum_2rule, tau_bar = 30 ms (seed 003's), one common gain, C = I on e."""
    return delay_hinf_tracking(get_model("pendulum_2rule"), AR, np.eye(2), 0.03, 0.1, 0.1, 0.1, robust=False,
                               gains="common", feedforward=True, reference=reference, t_final=10.0)


@pytest.mark.parametrize("tag, kw", [("pdc", {}), ("common", {"gains": "common"}),
                                     ("allpairs_g2", {"relaxation": "all_pairs", "gamma2": 5.0})])
def test_augmented_form_unchanged_by_the_refactor(tag, kw):
    """The augmented (2n) form calls the shared assembler of Xi_ij: its gains, Q and gamma^2 equal
    those recorded from main before the refactor (PYTHONPATH=/work/main; bit-identical on the
    recording machine, compared to 1e-7 here so that another BLAS passes).  Solved on the route
    that recorded them, CVXOPT (the default route's IPM reaches other minimizers of these problems)."""
    from tsfuzzy.controllers.lmi.core import solve_options
    b = np.load(BASELINE)
    with solve_options(solver="CVXOPT"):
        d = delay_hinf_tracking(get_model("pendulum_2rule"), -np.eye(2), np.hstack([np.eye(2), -np.eye(2)]), 0.01,
                                0.1, 0.1, 0.1, robust=False, **kw)
    assert d.verified and d.law == "tracking_x"
    for key, val in (("K1", d.gains["K1"]), ("K2", d.gains["K2"]), ("Q", d.lyapunov["Q"])):
        np.testing.assert_allclose(val, b[f"{tag}_{key}"], rtol=1e-7, atol=1e-9, err_msg=key)
    assert d.bound["value"] == pytest.approx(float(b[f"{tag}_g2"]), rel=1e-7)


def test_feedforward_design_on_the_error_system(ff_design):
    """The two-DOF design verifies on the n = 2 error system (LKF matrices 2 x 2, gains on e), and
    its LMIs hold a posteriori: the LKF blocks are positive definite and the closed loop without
    delay, A_i + B_i K, is Hurwitz at every vertex (Xi_ii < 0 implies it for tau -> 0)."""
    d, m = ff_design, get_model("pendulum_2rule")
    assert d.verified and d.law == "two_dof" and d.method == "delay-hinf-tracking"
    assert d.gains["K"].shape == (2, 1, 2) and d.lyapunov["Q"].shape == (2, 2)
    for name in ("P_bar", "S11", "S22"):
        assert np.linalg.eigvalsh(0.5 * (d.lyapunov[name] + d.lyapunov[name].T)).min() > 0
    for Ai, Bi, K in zip(m.A, m.B, d.gains["K"]):
        assert np.linalg.eigvals(Ai + Bi @ K).real.max() < 0
    assert d.bound["kind"] == "gamma2" and d.bound["feedforward"] and 0 < d.bound["value"] < 5
    # the lag bound, independently: u_ff along the reference (memberships at x_r), its lag by the
    # full 30 ms on a 1 ms grid is within ff_lag_max, its energy within ff_lag_energy
    sol = solve_ivp(lambda t, xr: AR @ xr + reference(t), (0, 10), np.zeros(2), method="DOP853",
                    t_eval=np.linspace(0, 10, 10001), rtol=1e-10, atol=1e-12)
    xr = sol.y.T
    xrd = xr @ AR.T + np.array([reference(t) for t in sol.t])
    uff = np.array([m.matching_input(a, b, m.rule_base.memberships(a)) for a, b in zip(xr, xrd)])[:, 0]
    lag = uff[30:] - uff[:-30]
    assert np.abs(lag).max() <= d.bound["ff_lag_max"][0] * (1 + 1e-3)
    assert np.abs(lag).max() >= 0.9 * d.bound["ff_lag_max"][0]        # and the bound is not loose
    assert np.sum(lag ** 2) * 1e-3 <= d.bound["ff_lag_energy"]
    assert d.bound["ff_lag_max"][0] == pytest.approx(0.03 * d.bound["ff_rate_max"][0])
    assert d.bound["lag_gain"] == pytest.approx(float(np.abs(m.B).max()))      # ||B_i||, E = I
    assert d.bound["u_ff_max"][0] >= np.abs(uff).max() * (1 - 1e-6)
    assert feedforward_lag_bound(m, AR, reference, np.zeros(2), 10.0, 0.03)["ff_lag_max"] == d.bound["ff_lag_max"]


def _simulate(d, tau, t_final):
    """The T-S model x' = sum h_i (A_i x + B_i u(t - tau)), x(0) = x_r(0) = 0, under the design's
    PDCPolicy (u = sum h_j K_j e + u_ff), by the method of steps (DOP853 on each [k tau, (k+1) tau]
    with the previous segment's dense output as the delayed input; u held at u_ff(0) = u(0) before
    t = 0).  Quadrature states: int e'C'Ce, int v'v with v = E^-1 B_h delta, int delta'delta, where
    delta(t) = u_ff(t - tau) - u_ff(t) is the measured lag.  Returns (t, x, x_r, J_e, J_v, J_delta)."""
    m = get_model("pendulum_2rule")
    policy = PDCPolicy.from_design(d)
    C = d.params["C_bar"]

    def parts(t, x, xr):
        xrd = AR @ xr + reference(t)
        u = policy(np.concatenate([x, xr, xrd]))
        uff = m.matching_input(xr, xrd, m.rule_base.memberships(x))
        return u, uff

    def rhs(t, z, past):
        x, xr = z[:2], z[2:4]
        h = m.rule_base.memberships(x)
        A, B = np.tensordot(h, m.A, 1), np.tensordot(h, m.B, 1)
        _, uff = parts(t, x, xr)
        if past is None:                      # t < tau: the history u(s) = u_ff(0), e(s) = 0
            ud, uffd = u0, u0
        else:
            zp = past(t - tau)
            ud, uffd = parts(t - tau, zp[:2], zp[2:4])
        delta = uffd - uff
        v = B @ delta                          # E = I
        e = x - xr
        return np.concatenate([A @ x + B @ ud, AR @ xr + reference(t), [e @ C.T @ C @ e, v @ v, delta @ delta]])

    z = np.zeros(7)
    u0, _ = parts(0.0, z[:2], z[2:4])
    ts, zs, past = [0.0], [z], None
    for k in range(int(round(t_final / tau))):
        seg = solve_ivp(rhs, (k * tau, (k + 1) * tau), z, method="DOP853", args=(past,), dense_output=True,
                        rtol=1e-9, atol=1e-12)
        assert seg.success
        z, past = seg.y[:, -1], seg.sol
        ts.append(seg.t[-1])
        zs.append(z)
    Z = np.array(zs)
    return np.array(ts), Z[:, :2], Z[:, 2:4], Z[:, 4], Z[:, 5], Z[:, 6]


def test_delayed_simulation_tracks_within_the_certified_energy(ff_design):
    """tau = tau_bar = 30 ms on the T-S model: the error stays small while the reference swings
    (x_r1 up to ~0.47 rad), and int e'C'Ce <= gamma^2 int v'v with the measured lag (the certified
    H-infinity inequality from e = 0); the measured lag respects the bounds computed along the
    reference up to the change of memberships between x and x_r (10 %)."""
    d = ff_design
    t, x, xr, Je, Jv, Jd = _simulate(d, 0.03, 6.0)
    e = x - xr
    assert np.abs(xr[:, 0]).max() > 0.4
    assert np.abs(e[t > 2.0]).max() < 0.05 * np.abs(xr[:, 0]).max()
    assert Jv[-1] > 0 and Je[-1] > 0
    ratio = Je[-1] / (d.bound["value"] * Jv[-1])
    assert ratio < 1.0, ratio
    assert Jd[-1] <= 1.1 * d.bound["ff_lag_energy"]


def test_no_delay_means_exact_tracking(ff_design):
    """Closed form at tau = 0: the lag is zero and the feed-forward matches the T-S model, so from
    e(0) = 0 the policy's two-DOF law keeps e = 0 while x_r moves (e' = A_h e + B_h K_h e)."""
    m, policy = get_model("pendulum_2rule"), PDCPolicy.from_design(ff_design)

    def rhs(t, z):
        x, xr = z[:2], z[2:]
        xrd = AR @ xr + reference(t)
        h = m.rule_base.memberships(x)
        u = policy(np.concatenate([x, xr, xrd]))
        return np.concatenate([np.tensordot(h, m.A, 1) @ x + np.tensordot(h, m.B, 1) @ u, xrd])

    sol = solve_ivp(rhs, (0, 3), np.zeros(4), method="DOP853", rtol=1e-10, atol=1e-12, t_eval=np.linspace(0, 3, 301))
    assert np.abs(sol.y[2]).max() > 0.2
    assert np.abs(sol.y[:2] - sol.y[2:]).max() < 1e-7


def test_refusals():
    """ValueErrors: a rule whose B is not of full rank on the actuated rows, a reference that moves
    an unactuated state differently from the model, a missing reference or horizon, a C_bar
    neither on e nor [C, -C], a singular E."""
    m = get_model("pendulum_2rule")
    kw = dict(robust=False, gains="common", feedforward=True, reference=reference, t_final=5.0)
    with pytest.raises(ValueError, match="reference="):
        delay_hinf_tracking(m, AR, np.eye(2), 0.03, 0.1, 0.1, 0.1, **{**kw, "reference": None})
    with pytest.raises(ValueError, match="t_final="):
        delay_hinf_tracking(m, AR, np.eye(2), 0.03, 0.1, 0.1, 0.1, **{**kw, "t_final": None})
    with pytest.raises(ValueError, match="moves state"):
        delay_hinf_tracking(m, -np.eye(2), np.eye(2), 0.03, 0.1, 0.1, 0.1, **kw)
    with pytest.raises(ValueError, match="C_bar of the feed-forward form"):
        delay_hinf_tracking(m, AR, np.ones((1, 4)), 0.03, 0.1, 0.1, 0.1, **kw)
    with pytest.raises(ValueError, match="must be invertible"):
        delay_hinf_tracking(m, AR, np.eye(2), 0.03, 0.1, 0.1, 0.1, E=np.diag([0.0, 1.0]), **kw)
    import dataclasses
    B = m.B.copy()
    B[1] = 0.0                                     # rule 2 without input: B_2 has rank 0 on the actuated row
    with pytest.raises(ValueError, match="rule 2's B has rank < 1"):
        delay_hinf_tracking(dataclasses.replace(m, B=B), AR, np.eye(2), 0.03, 0.1, 0.1, 0.1, **kw)
