"""Fuzzy (membership-dependent) Lyapunov function, thesis Ch. 1 eq. (1.17) (controllers.lmi.fuzzy_lyapunov):
a two-rule system with no common quadratic Lyapunov function that a fuzzy one certifies for slowly
varying memberships, checked a posteriori in numpy."""
import itertools

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import InfeasibleDesign, analyze_quadratic
from tsfuzzy.controllers.lmi.fuzzy_lyapunov import fuzzy_lyapunov_stability
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.ts_model import TSModel

# both Hurwitz (eigenvalues -0.1 +- 3.16 j), every convex combination too, but no common P
A = np.array([[[-0.1, 1.0], [-10.0, -0.1]], [[-0.1, 10.0], [-1.0, -0.1]]])


def _model():
    rb = RuleBase((Premise("x1", 0, {"a": Triangular(None, -1.0, 1.0), "b": Triangular(-1.0, 1.0, None)}),))
    return TSModel("no_cqlf", rb, A, np.zeros((2, 2, 1)))


def test_no_common_P_but_a_fuzzy_lyapunov_function_for_slow_memberships():
    m = _model()
    with pytest.raises(InfeasibleDesign):
        analyze_quadratic(m, np.zeros((2, 1, 2)))             # Tanaka-Wang common-P analysis
    sol = fuzzy_lyapunov_stability(m, 0.01)
    P = [0.5 * (sol[f"P{k}"] + sol[f"P{k}"].T) for k in (1, 2)]
    # a posteriori: V' < 0 for every h in [0, 1] and every rate |h'| <= 0.01 (grid), not only the LMI vertices
    for h, hd in itertools.product(np.linspace(0, 1, 41), np.linspace(-0.01, 0.01, 11)):
        mu, mud = np.array([1 - h, h]), np.array([-hd, hd])
        Pm = mu[0] * P[0] + mu[1] * P[1]
        Am = mu[0] * A[0] + mu[1] * A[1]
        Vd = mud[0] * P[0] + mud[1] * P[1] + Am.T @ Pm + Pm @ Am
        assert np.linalg.eigvalsh(Vd)[-1] < 0
        assert np.linalg.eigvalsh(Pm)[0] > 0
    # fast memberships: the same system switches destabilizingly, and the condition fails
    with pytest.raises(InfeasibleDesign):
        fuzzy_lyapunov_stability(m, 50.0)
    with pytest.raises(ValueError, match="phi must be"):
        fuzzy_lyapunov_stability(m, -1.0)


def test_pdc_form_with_gains():
    """Theorem 2 form (G_ij = A_i + B_i K_j): local models made unstable (A_i + 0.5 I, eigenvalues 0.4 +- 3.16 j)
    fail the open-loop test; the PDC u = sum mu_j K_j x with K_j = -5 I (B = I) gives G_ij = A_i - 4.5 I,
    which P_k = I already certifies (lambda_max He(A_i) = 8.8 < 9), so the triple-sum conditions hold."""
    Au = A + 0.5 * np.eye(2)
    B = np.tile(np.eye(2), (2, 1, 1))
    m = TSModel("pdc", _model().rule_base, Au, B)
    with pytest.raises(InfeasibleDesign):
        fuzzy_lyapunov_stability(m, 0.01)
    K = np.tile(-5.0 * np.eye(2), (2, 1, 1))
    sol = fuzzy_lyapunov_stability(m, 0.01, K=K)
    assert sol.report.passed
    with pytest.raises(ValueError, match="K must be finite"):
        fuzzy_lyapunov_stability(m, 0.01, K=K[0])
