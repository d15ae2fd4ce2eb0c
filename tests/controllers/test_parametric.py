"""Parametric-Lyapunov layer (controllers/lmi/parametric.py): boxes, the fixed-gain PLF LMIs of
Thm 4.3 on systems with known answers, the sampled numpy check, and bad input."""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi import InfeasibleDesign
from tsfuzzy.controllers.lmi.parametric import (
    ILMIFailed,
    PLFSystem,
    box_vertices,
    check_plf,
    plf_analysis,
    plf_stabilize,
    plf_system,
    shrink_box,
    shrunk_model,
)
from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import Parametric


def _scalar_system(lo, hi, rate=0.5):
    """x' = (-1 + theta) x, one rule, K = 0: stable for every frozen theta < 1."""
    return PLFSystem(A0=np.array([[[-1.0]]]), Al=np.array([[[[1.0]]]]), B0=np.zeros((1, 1, 1)),
                     Bl=np.zeros((1, 1, 1, 1)), D=None, Qbar=None, theta_box=np.array([[lo, hi]]),
                     rate_box=np.array([[-rate, rate]]), kind="stability")


def _one_rule_model(a0=1.0, b=0.0, rate=((-0.1, 0.1),)):
    rb = RuleBase((Premise("x", 0, {"all": SectorWeight(-10.0, 10.0)}),))
    par = Parametric(np.array([[[[0.5]]]]), np.zeros((1, 1, 1, 1)), np.array([[-1.0, 1.0]]),
                     np.array(rate, float).reshape(-1, 2))
    return TSModel(name="scalar", rule_base=rb, A=np.array([[[a0]]]), B=np.array([[[b]]]), parametric=par)


def test_box_vertices_enumerate_the_2_to_L_corners():
    V = box_vertices([[-1, 2], [0, 3], [5, 5]])
    assert V.shape == (4, 3)     # a degenerate interval contributes one value
    assert {tuple(v) for v in V} == {(-1, 0, 5), (-1, 3, 5), (2, 0, 5), (2, 3, 5)}
    np.testing.assert_allclose(shrink_box([[-2.0, 4.0]], 0.25), [[-0.5, 1.0]])
    with pytest.raises(ValueError, match="row 1 has lower bound 3.0 above upper bound 1.0"):
        box_vertices([[3, 1]])
    with pytest.raises(ValueError, match="shape"):
        box_vertices(np.zeros((0, 2)))
    with pytest.raises(ValueError, match="shrink factor"):
        shrink_box([[0, 1]], 0.0)


def test_plf_scalar_feasible_inside_and_infeasible_past_the_stability_boundary():
    an = plf_analysis(_scalar_system(-0.5, 0.5), np.zeros((1, 1, 1)))
    # x' = (-1 + theta) x with P(theta) = P0 + theta P1: at every vertex of V x W the LMI holds
    check = check_plf(_scalar_system(-0.5, 0.5), np.zeros((1, 1, 1)), an.P0, an.Pl, n_samples=200)
    assert an.report.passed and check["passed"] and check["max_eig_condition"] < 0
    with pytest.raises(InfeasibleDesign, match=r"Theorem 4.3.*\(4.22\)"):
        plf_analysis(_scalar_system(-0.5, 1.2), np.zeros((1, 1, 1)))   # theta = 1.2 makes the frozen system unstable


def test_check_plf_detects_a_wrong_certificate():
    sysd = _scalar_system(-0.5, 0.5)
    bad = check_plf(sysd, np.zeros((1, 1, 1)), np.array([[1.0]]), np.array([[[3.0]]]), n_samples=50)
    assert not bad["passed"] and bad["min_eig_P"] < 0      # P(-0.5) = 1 - 1.5 < 0


def test_bad_input_clear_errors():
    with pytest.raises(ValueError, match="parametric uncertainty"):
        plf_system(get_model("two_link_9rule"))
    with pytest.raises(ValueError, match="rate_box must have shape"):
        _one_rule_model(rate=np.zeros((0, 2)))
    with pytest.raises(ValueError, match="gains must be"):
        plf_analysis(_scalar_system(-0.5, 0.5), np.zeros((2, 1, 1)))
    with pytest.raises(ValueError, match="kind must be"):
        plf_system(get_model("lee4_4rule"), "foo")
    with pytest.raises(ValueError, match="Tuan"):
        plf_stabilize(get_model("lee4_4rule"), relaxation="tanaka_wang")


def test_ilmi_that_does_not_converge_reports_its_history():
    # x' = (1 + 0.5 theta) x + 0 u: unstable and uncontrollable, no factor can work
    m = _one_rule_model(a0=1.0, b=0.0).with_(norm_bounded=None)
    with pytest.raises(ILMIFailed) as err:
        plf_stabilize(m, sigma=0.3)
    h = err.value.history
    assert [round(x["factor"], 2) for x in h] == [1.0, 0.7, 0.4, 0.1]
    assert all(x["fixed_status"] == "InfeasibleDesign" for x in h)
    assert "factor 0.70: fixed-LF InfeasibleDesign" in str(err.value)


def test_shrunk_model_scales_box_and_norm_bounded_form():
    m = get_model("lee4_4rule")
    s = shrunk_model(m, 0.5)
    np.testing.assert_allclose(s.parametric.theta_box, 0.5 * m.parametric.theta_box)
    np.testing.assert_allclose(s.parametric.rate_box, m.parametric.rate_box)
    # the norm-bounded factor spans exactly rho_l [A_il B_il]: M N scales by the factor
    M, N1 = m.norm_bounded.M[0], m.norm_bounded.N1[0]
    Ms, N1s = s.norm_bounded.M[0], s.norm_bounded.N1[0]
    np.testing.assert_allclose(Ms[0] @ N1s[0], 0.5 * M[0] @ N1[0], atol=1e-12)


def test_plf_stabilize_scalar_design_verified_off_vertices():
    # x' = (1 + 0.5 theta) x + u: Thm 4.1 gives a gain, Thm 4.3 certifies it on the full box
    m = _one_rule_model(a0=1.0, b=1.0)
    from tsfuzzy.models.library import parametric_to_norm_bounded
    m = m.with_(norm_bounded=parametric_to_norm_bounded(m.A, m.B, m.parametric)[2])
    d = plf_stabilize(m)
    assert d.verified and d.extras["sample_check"]["passed"]
    assert d.extras["ilmi"][0]["factor"] == 1.0 and d.extras["ilmi"][0]["plf_status"] == "feasible"
    assert d.bound["kind"] == "stable" and d.bound["minimized"] is False     # a stability design has no level
    K = d.gains["K"][0, 0, 0]
    assert 1 + 0.5 + K < 0      # closed loop stable at the worst frozen theta


# Thm 4.7 + Alg. 4.2 on the pendulum at rho^2 = 0.05, saved and loaded: tests/scripts/test_cli_plf_tracking.py
