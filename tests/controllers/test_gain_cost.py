"""controllers.lmi.guaranteed_cost_of_gains: the fixed-gain analysis of Theorem 3.1 / 3.3 (the best
J0 = alpha + a^2 int r'r that given gains certify), against closed forms and the synthesis."""
import numpy as np
import pytest
import scipy.linalg as sl

from tsfuzzy.controllers.lmi import guaranteed_cost_of_gains, guaranteed_cost_tracking
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.ts_model import TSModel


def _one_rule(a, b):
    rb = RuleBase((Premise("x1", 0, {"all": Triangular(None, 0.0, None)}),))
    return TSModel("scalar", rb, np.array([[[a]]]), np.array([[[b]]]))


def test_known_answer_the_cost_of_the_autonomous_loop():
    """x' = x + u, u = -3 (x - x_r), x_r' = -2 x_r, x(0) = 1, x_r(0) = 0, Q = 1, R = 0.1: with r = 0 the loop
    is x = e^-2t, J = (1 + 0.9) / 4 = 0.475 = x_bar0' P_L x_bar0 (Lyapunov equation).  With int r'r -> 0 the
    best certified J0 tends to it from above (P >= P_L because of the P P / a^2 term)."""
    m = _one_rule(1.0, 1.0)
    K1, K2 = np.array([[[-3.0]]]), np.array([[[3.0]]])
    Acl = np.array([[-2.0, 3.0], [0.0, -2.0]])
    Kb = np.array([[-3.0, 3.0]])
    PL = sl.solve_continuous_lyapunov(Acl.T, -(np.array([[1, -1], [-1, 1.0]]) + 0.1 * Kb.T @ Kb))
    assert PL[0, 0] == pytest.approx(0.475)
    b = guaranteed_cost_of_gains(m, K1, K2, 1.0, 0.1, [[-2.0]], [1.0], [0.0], 1e-8)
    assert b.feasible and b.conditions == "relaxation tuan"
    assert 0.475 * (1 - 1e-6) <= b.J0 <= 0.475 * 1.002
    assert np.all(np.linalg.eigvalsh(b.P - PL) >= -1e-6)        # P >= P_L, as the proof says
    # an unstable loop certifies nothing
    bad = guaranteed_cost_of_gains(m, np.array([[[-0.5]]]), np.array([[[0.5]]]), 1.0, 0.1, [[-2.0]], [1.0], [0.0], 1.0)
    assert not bad.feasible and bad.J0 == np.inf


def test_synthesis_optimum_is_at_most_the_bound_of_its_own_gains_and_vertices_bound_below():
    """Any design of guaranteed_cost_tracking has J0 >= the fixed-gain bound of its own gains (same LMIs,
    K fixed; a different parametrization), and the vertex conditions of a subset of rules bound every
    relaxation from below -- to the engine's accuracy (a minimum found by its level bisection is within
    1e-3 of the best certifiable level, LMIProblem.solve)."""
    from tsfuzzy.models.library import get_model
    m = get_model("cartpole_5rule")
    Ar = np.array([[0.0, 1.0], [-4.0, -3.0]])
    args = (1e3 * np.eye(2), 1.0, Ar, [0.5, 0.0], [0.0, 0.0], 250.0)
    d = guaranteed_cost_tracking(m, *args, robust=False)
    b = guaranteed_cost_of_gains(m, d.gains["K1"], d.gains["K2"], *args, robust=False)
    assert b.feasible and b.J0 <= d.bound["value"] * (1 + 2e-3) and b.J0 >= 0.5 * d.bound["value"]
    v = guaranteed_cost_of_gains(m, d.gains["K1"][[0, 4]], d.gains["K2"][[0, 4]], *args, robust=False,
                                 rules=[0, 4])
    assert v.feasible and v.conditions == "vertices 1, 5" and v.J0 <= b.J0 * (1 + 2e-3)
    # alpha fixed: at twice the free optimum's alpha J0 can only grow; at half of it (below x_bar0' P_L x_bar0
    # of the autonomous loop) nothing is certified
    f = guaranteed_cost_of_gains(m, d.gains["K1"], d.gains["K2"], *args, robust=False, alpha=2.0 * b.alpha)
    assert f.feasible and f.alpha == 2.0 * b.alpha and f.J0 >= b.J0 * (1 - 2e-3)
    assert not guaranteed_cost_of_gains(m, d.gains["K1"], d.gains["K2"], *args, robust=False,
                                        alpha=0.5 * b.alpha).feasible


def test_bad_input_names_the_value():
    m = _one_rule(1.0, 1.0)
    K = np.array([[[-3.0]]])
    with pytest.raises(ValueError, match="K1 must be finite of shape"):
        guaranteed_cost_of_gains(m, K[0], -K, 1.0, 0.1, [[-2.0]], [1.0], [0.0], 1.0)
    with pytest.raises(ValueError, match="rules must be distinct"):
        guaranteed_cost_of_gains(m, K, -K, 1.0, 0.1, [[-2.0]], [1.0], [0.0], 1.0, rules=[3])
    with pytest.raises(ValueError, match="alpha must be a positive number"):
        guaranteed_cost_of_gains(m, K, -K, 1.0, 0.1, [[-2.0]], [1.0], [0.0], 1.0, alpha=-1.0)
    with pytest.raises(ValueError, match="A_r must be asymptotically stable"):
        guaranteed_cost_of_gains(m, K, -K, 1.0, 0.1, [[2.0]], [1.0], [0.0], 1.0)
