"""Thesis Ch. 4: which procedure gives the printed minimum levels (Sec. 4.5.1, 4.5.2), checked
against independent numpy computations (tests/seeds/_ch4_data.py).

Two readings of "the minimum gamma^2 (rho^2) for which the H-infinity controller exists" with the
parametric Lyapunov function (PLF):

(A) Algorithm 4.2 as printed, run at a *given* level (``controllers.lmi.parametric.level``): Step 3
    designs fixed-LF gains at that level on the box shrunk by 1 - c sigma (the first factor at
    which it is feasible), Step 4 checks them with the PLF theorem at the same level; the minimum
    is the smallest level that passes.  Below the fixed-LF minimum on the smallest box (factor
    0.05) Step 3 fails at every factor, so that minimum is a lower bound.
(B) Step 4 *minimizing* the level for the gains of the fixed-LF minimum-level design
    (``plf_hinf(gamma2=None)`` with one factor; what the project first computed).

Pendulum (4.81): (A) gives rho^2 in [0.01078, 0.0110], i.e. 0.01 at the thesis's one printed
digit -- reproduced.  (B) gives 2.3e-4: those gains sit on the gain limit (|K| = 879) and their
frozen-parameter H-infinity norm^2 alone is already 2.29e-4 (numpy, frequency grid), so (B) is a
real property of those gains and cannot be what the thesis computed.  The Thm 4.7 formulation is
not missing a term: the D_r = [0; 1], Q~ = diag(100 I, 0), the rate term and the curvature
conditions are in, and (A) lands on the printed number.

Example (4.30) with the exact factorization of the uncertainty: (A) gives gamma^2 in
(0.0853, 0.0866], strictly below our fixed-LF 0.1555 -- the ordering PLF < fixed holds, the value
is 14 % above the printed 0.076 (not reproduced; our fixed-LF value is 79 % above the printed
0.087 under this factorization).  With the thesis's printed rank-one factor of the d1-term
(``d1_factor="thesis"``) the fixed-LF minimum is 0.0896 (0.087 to 3 %), but (A) cannot pass at
0.09: Step 3 is feasible on the full box and its gains fail Step 4 -- the rank-one factor's
uncertainty set does not contain the model's own d1-term (row 3 of every member is a^2 times
its row 2, the model's is not), so its 0.0896 certifies a different model.  Under that reading
the printed ordering PLF < fixed cannot be obtained.
"""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi import hinf_stabilize, hinf_tracking
from tsfuzzy.controllers.lmi.parametric import PLFLevelCheck, plf_system, shrunk_model
from tsfuzzy.controllers.lmi.parametric.level import ilmi_level_probe, step3_lower_bound
from tsfuzzy.models.printed.thesis_4 import MIN_LEVELS

from . import _ch4_data as D


def _pend_fixed(level=None):
    return lambda m, *lv: hinf_tracking(m, D.AR_482, D.Q_452, Dr=D.DR_482, rho2=(lv[0] if lv else level),
                                        robust=True, gain_limits=(0.001, 10.0))


def _lee4_fixed(m, level=None):
    return hinf_stabilize(m, 1.0, gamma2=level, robust=True, gain_limits=(0.001, 100.0))


@pytest.fixture(scope="module")
def pend_sys():
    return plf_system(D.pendulum(), "tracking", Q=D.Q_452, Ar=D.AR_482, Dr=D.DR_482)


def test_pendulum_min_rho2_reading_A_reproduces_0_01(pend_sys):
    m = D.pendulum()
    lb = step3_lower_bound(_pend_fixed(), m)          # fixed-LF min on the factor-0.05 box
    assert lb == pytest.approx(0.01078, rel=0.02)
    # Step 3 gets harder as the box grows: factor 0.1 needs more (so lb bounds every factor)
    at_01 = _pend_fixed()(shrunk_model(m, 0.1)).bound["value"]
    assert at_01 == pytest.approx(0.01126, rel=0.02) and at_01 > lb
    p = ilmi_level_probe(_pend_fixed(), pend_sys, m, 0.0110,
                         gain_of=D.tracking_gains)
    assert p.passed and p.factor == pytest.approx(0.05)
    assert [s for _, s in p.steps[:-1]] == ["InfeasibleDesign"] * 19
    # the Step-4 certificate checked here by the numpy vertex evaluator (4.69)-(4.70)
    worst, _ = D.pendulum_vertex_worst(p.K[:, 0], p.analysis.P0, p.analysis.Pl, 0.0110)
    assert worst < 0
    # so min rho^2 lies in [0.01078, 0.0110]: the thesis's 0.01 at its printed precision
    assert round(lb, 2) == round(0.0110, 2) == 0.01


def test_pendulum_reading_B_is_far_below_the_thesis_and_real(pend_sys):
    fixed = D.pendulum_fixed_min()
    K = D.tracking_gains(fixed)
    assert fixed.bound["value"] == pytest.approx(0.0286, rel=0.02) and np.abs(K).max() == pytest.approx(879, rel=0.03)
    assert PLFLevelCheck(pend_sys, K).passes(2.40e-4)
    # independent lower bound: no Lyapunov function certifies less than the frozen systems' norm
    low = D.pendulum_frozen_hinf2(K[:, 0])
    assert low == pytest.approx(2.29e-4, rel=0.03)
    assert low < 2.40e-4 < 0.01 / 40


def test_lee4_reading_A_exact_factors_plf_below_fixed():
    m = D.lee4()
    sysd = plf_system(m, "hinf", Q=1.0)
    fixed = D.lee4_fixed_min()
    assert fixed.bound["value"] == pytest.approx(0.1555, rel=0.01)
    p = ilmi_level_probe(_lee4_fixed, sysd, m, 0.0866)
    assert p.passed and p.factor == pytest.approx(0.85)
    assert step3_lower_bound(lambda mm: _lee4_fixed(mm), m) == pytest.approx(0.01432, rel=0.02)
    assert p.level < fixed.bound["value"]          # strict PLF < fixed under (A)


@pytest.mark.slow
def test_lee4_reading_A_exact_factors_fails_just_below():
    m = D.lee4()
    p = ilmi_level_probe(_lee4_fixed, plf_system(m, "hinf", Q=1.0), m, 0.0853)
    assert not p.passed and p.factor == pytest.approx(0.8) and p.plf_status == "InfeasibleDesign"


@pytest.mark.slow
def test_lee4_thesis_factor_reading_cannot_give_plf_below_fixed():
    mt = D.lee4("thesis")
    fixed = D.lee4_fixed_min("thesis")
    assert fixed.bound["value"] == pytest.approx(MIN_LEVELS["fixed_gamma2"], rel=0.035)
    # (A) at 0.09 > 0.0896: Step 3 feasible on the full box, its gains fail Thm 4.5 on (4.30)
    p = ilmi_level_probe(_lee4_fixed, plf_system(D.lee4(), "hinf", Q=1.0), mt, 0.090)
    assert p.factor == 1.0 and not p.passed and p.plf_status == "InfeasibleDesign"


def test_lee4_thesis_factor_does_not_cover_the_d1_term():
    """Every member M delta N of the printed rank-one d1-factor has row 3 = a^2 row 2 (rules
    with z1 = a^2); the model's d1-term A_11 = [[0,0,0,0],[0.5,1,0.75,0],[0,a^2,0,0],[0,0,0,0]]
    has row 2 [0.5, 1, 0.75, 0] and row 3 [0, a^2, 0, 0] -- not proportional, so no delta gives it."""
    a = 0.8
    mt = D.lee4("thesis")
    for i in (0, 1):
        M = mt.norm_bounded.M[0][i][:, 0]
        assert M[2] / M[1] == pytest.approx(a * a)
    A11 = D.lee4().parametric.A[0][0]
    np.testing.assert_allclose(A11[1], [0.5, 1, 0.75, 0])
    np.testing.assert_allclose(A11[2], [0, a * a, 0, 0])
    assert not np.allclose(A11[2], a * a * A11[1])


def test_fig_4_1_a_point_where_only_the_plf_stabilizes():
    """Fig. 4.1 at (a_d1, a_d2) = (1.6, 1.2): Thm 4.1 (constant LF, the project's default decay
    rate) is infeasible, Algorithm 4.1 with Thm 4.3 passes (Step 3 first feasible at factor 0.9:
    an infeasibility verdict now needs a Farkas certificate checked in numpy, and at 0.9 the
    earlier engine's "infeasible" was false -- a phase-1 iterate there passes the numpy check; it
    reported 0.85).  The full 11 x 11 map (scripts/thesis_ch4.py --parts map --full-map), measured
    with that earlier engine: PLF 25/121 points, constant LF 9/121, every constant-LF point also
    PLF-feasible (16 PLF-only, 0 fixed-only); the counts may differ with the certified verdicts (rerun)."""
    from tsfuzzy.controllers.lmi import InfeasibleDesign, robust_stabilize
    from tsfuzzy.controllers.lmi.parametric import plf_stabilize
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule", ad1=1.6, ad2=1.2)
    with pytest.raises(InfeasibleDesign, match="Theorem 4.1"):
        robust_stabilize(m)
    d = plf_stabilize(m, mode="first", n_samples=100)
    assert d.verified and d.extras["sample_check"]["passed"]
    assert [h["factor"] for h in d.extras["ilmi"]] == [1.0, 0.95, 0.9]
    assert d.extras["ilmi"][-1]["plf_status"] == "feasible"


@pytest.mark.slow
@pytest.mark.parametrize("factor, c_sigma, history", [
    ("exact", 0.25, [("InfeasibleDesign", "")] * 3 + [("feasible", "feasible")] * 3
     + [("feasible", "InfeasibleDesign")]),
    ("thesis", 0.0, [("feasible", "feasible"), ("feasible", "InfeasibleDesign")])])
def test_lee4_algorithm_4_2_as_printed_at_0_1_gives_c_sigma(factor, c_sigma, history):
    """Sec. 4.5.1: 'a feasible solution is obtained with c sigma = 0.9' at gamma^2 = 0.1.  Steps 3-6 as printed
    (``mode="thesis"``: a passing Step 4 goes on to Step 5; the first Step-4 failure returns the latest pass):
    exact factors end at factor 0.75 (c sigma 0.25), the thesis's rank-one factor at 1.0 (c sigma 0: its
    full-box fixed-LF minimum 0.0896 is below 0.1, as the printed 0.087 is).  Neither gives 0.9.
    On the CVXOPT route: Step 3 at a fixed gamma^2 has many solutions, and Step 4's verdict depends on
    which gains it returns (with the IPM's, Step 4 fails at factor 1.0: tests/conftest.py)."""
    from tsfuzzy.controllers.lmi.core import solve_options
    from tsfuzzy.controllers.lmi.parametric import plf_hinf
    with solve_options(solver="CVXOPT"):
        d = plf_hinf(D.lee4(factor), 1.0, gamma2=0.1, gain_limits=(0.001, 100.0), mode="thesis", n_samples=50)
    h = d.extras["ilmi"]
    assert [(x["fixed_status"], x["plf_status"]) for x in h] == history
    assert 1.0 - [x["factor"] for x in h if x["plf_status"] == "feasible"][-1] == pytest.approx(c_sigma)
    assert d.extras["sample_check"]["passed"]
