"""Fuzzy observer with premises on an unmeasured state (thesis Ch. 1, observer case (ii), eq. 1.24):
the membership mismatch bound and the S-procedure observer LMIs, checked against a simulation."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsfuzzy.controllers.lmi.observer import observer_gains, premise_lipschitz, premise_mismatch_bound
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.ts_model import TSModel

A = np.array([[[0.0, 1.0], [-2.0, -1.0]], [[0.0, 1.0], [-3.0, -1.0]]])
B = np.array([[[0.0], [1.0]]] * 2)
C = np.array([[0.0, 1.0]])                      # y = x2: the premise variable x1 is not measured


def _model():
    rb = RuleBase((Premise("x1", 0, {"lo": Triangular(None, -1.0, 1.0), "hi": Triangular(-1.0, 1.0, None)},
                           domain=(-1.0, 1.0)),))
    return TSModel("toy", rb, A, B)


def test_mismatch_bound_is_sound_and_in_closed_form():
    """mu_hi = (1 + x1)/2 on [-1, 1]: sum_i |dmu_i| = |dx1| (slope 1/2, two sets): c = [1, 0].  The rules
    differ in A[1, 0] only, so delta = (mu_hi(x) - mu_hi(xhat)) (A_2 - A_1) x = E d with E = [0, 1]',
    |d| = |dmu| |x1| <= |e1|: lam = 1 on the unit box (max |(A_2 - A_1) x| = 1)."""
    m = _model()
    np.testing.assert_allclose(premise_lipschitz(m), [1.0, 0.0])
    lam, E = premise_mismatch_bound(m, [[-1, 1], [-1, 1]], [[-1, 1]])
    assert lam == pytest.approx(1.0) and E.shape == (2, 1) and abs(E[1, 0]) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    for _ in range(500):
        x, xh, u = rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 1)
        mu, muh = m.memberships(x[None])[0], m.memberships(xh[None])[0]
        delta = sum((mu[i] - muh[i]) * (A[i] @ x + B[i] @ u) for i in range(2))
        assert np.linalg.norm(delta - E @ (E.T @ delta)) < 1e-12            # in the range of E
        assert np.linalg.norm(delta) <= lam * np.linalg.norm(x - xh) + 1e-12
    with pytest.raises(ValueError, match="state_box must be finite"):
        premise_mismatch_bound(m, [[-1, 1]], [[-1, 1]])


def test_case_ii_observer_certifies_the_error_decay_on_the_nonlinear_loop():
    """Observer xhat' = sum mu_i(xhat) (A_i xhat + B_i u + L_i (y - C xhat)), plant with mu(x), u = 0 (both
    local models Hurwitz, the state stays in the unit box from x(0) = [0.6, 0]): with the mismatch term the
    LMIs certify V_o = e'P_o e decaying at 2 alpha; simulated, V_o(t) <= V_o(0) e^(-2 alpha t) holds."""
    m = _model()
    lam, E = premise_mismatch_bound(m, [[-1, 1], [-1, 1]], [[-1, 1]])
    alpha = 0.2
    L, Po, sol = observer_gains(m, C, alpha=alpha, mismatch=(lam, E))
    assert sol.report.passed
    # the mismatch has a price: a d with |d| <= 3 |e| can cancel the restoring term a e1 (a in [-3, -2]) of
    # the error dynamics, and no observer gain from y = x2 certifies that
    from tsfuzzy.controllers.lmi import InfeasibleDesign
    with pytest.raises(InfeasibleDesign):
        observer_gains(m, C, alpha=alpha, mismatch=(3.0, E))

    def f(t, s):
        x, xh = s[:2], s[2:]
        mu, muh = m.memberships(x[None])[0], m.memberships(xh[None])[0]
        dx = sum(mu[i] * (A[i] @ x) for i in range(2))
        dxh = sum(muh[i] * (A[i] @ xh + L[i] @ (C @ x - C @ xh)) for i in range(2))
        return np.r_[dx, dxh]
    r = solve_ivp(f, (0, 8.0), [0.6, 0.0, -0.4, 0.5], rtol=1e-9, atol=1e-12, dense_output=True)
    t = np.linspace(0, 8.0, 400)
    S = r.sol(t)
    assert np.abs(S[:2]).max() <= 1.0 and np.abs(S[2:]).max() <= 1.0      # the box hypothesis holds
    e = S[:2] - S[2:]
    V = np.einsum("it,ij,jt->t", e, Po, e)
    assert np.all(V <= V[0] * np.exp(-2 * alpha * t) * (1 + 1e-6))
    with pytest.raises(ValueError, match="mismatch must be"):
        observer_gains(m, C, mismatch=-1.0)
