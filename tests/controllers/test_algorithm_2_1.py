"""Thesis Algorithm 2.1 with its Step 6 loop (controllers.algorithm_2_1) on the buck converter of
Sec. 2.5.2: the homogeneous form violates (2.31) (g(0) = -V_D/L != 0), so Step 3 fails and Step 6 moves to
the affine model, whose Theorem 2.1 design (operating point x_d) is feasible."""
import numpy as np
import pytest

from tsfuzzy.controllers.algorithm_2_1 import algorithm_2_1
from tsfuzzy.controllers.lmi import robust_stabilize
from tsfuzzy.models.library import buck_2rule
from tsfuzzy.models.plants.buck import BuckParams, identification_data
from tsfuzzy.models.printed.thesis_2_5 import BUCK_B

P = BuckParams()
C, R = P.C, P.R


def _data():
    return identification_data(P)


def test_step_6_moves_from_the_homogeneous_to_the_affine_model():
    X, U, lo, hi = _data()
    rb = buck_2rule().rule_base
    rows = {1: [1 / C, -1 / (R * C), 0.0]}
    cands = [{"rule_base": rb, "rows": rows}, {"rule_base": rb, "rows": rows, "affine": True}]
    res = algorithm_2_1(X, U, lo, hi, cands, lambda m: robust_stabilize(m, epsilon="per_rule",
                                                                         operating_point=[2.0, 12.0]))
    assert res.index == 1 and res.design.verified
    assert [h["step"] for h in res.history] == [3, 7] and "2.31" in res.history[0]["outcome"]
    # the affine model found is the thesis's: B_1, B_2 = 301.68e3, 312.64e3 (to 5 digits), and the blended model
    # is eq. (2.50) at V_in = 30 V (the a0 / x1-column split is not unique with the sector premise)
    np.testing.assert_allclose(res.model.B[:, 0, 0], BUCK_B, rtol=2e-5)
    mid = 0.5 * (lo[:, 0] + hi[:, 0])
    np.testing.assert_allclose(res.model.rhs(X, U)[:, 0], mid, atol=1e-6 * np.abs(mid).max())


def test_no_feasible_candidate_names_every_outcome():
    X, U, lo, hi = _data()
    rb = buck_2rule().rule_base
    with pytest.raises(ValueError, match=r"no candidate gives a feasible design; candidate 0 \(step 3\)"):
        algorithm_2_1(X, U, lo, hi, [{"rule_base": rb}], lambda m: robust_stabilize(m))
    with pytest.raises(ValueError, match="at least one candidate"):
        algorithm_2_1(X, U, lo, hi, [], lambda m: robust_stabilize(m))
