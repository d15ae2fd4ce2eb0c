"""Thesis Sec. 5.7.1 (two-link descriptor manipulator, Tables 5.1-5.4, rho^2 = 0.001, Q = 0.01 I)
and the bad inputs of the uncertain descriptor theorems.

The printed PLF point (X0, X1, X2 and the PLF gains, tests/seeds/_thesis_ch5_printed.py) checked
independently in numpy on the model of Tables 5.1-5.3 (dA only: Table 5.4's dE makes E singular,
tests/seeds/test_thesis_ch5.py), with D_r on the velocity rows (r = [0, 7 sin t, 0, 7 cos t]):

* S(nu) > 0 at the four vertices (lambda_min 27.92);
* the dissipation inequality (5.66) without multipliers (``check_descriptor_robust``: 4 x 4
  vertices + 200 random theta, rates, memberships, Delta at vertices) holds at rho^2 = 0.001
  (lambda_max -9.84e-4) and at 1e-4 (and 3e-5, scripts/thesis_ch5.py), fails at 1e-5 (+5.5e-6):
  the printed point certifies rho^2 between 1e-5 and 3e-5, below the printed 0.001;
* the multiconvexity conditions (5.79) Pi*_li = He((A*_il + B*_l K*_i) X_l) >= 0 FAIL for every
  l, i (the largest lambda_min over (l, i) is -3.8e4, the worst -5.6e6): the printed X1, X2 cannot
  be a solution of Theorem 5.8 as printed, although the inequality it is meant to certify holds on
  the sampled box.  The printed gains are not unique outputs of a feasibility problem (ours differ,
  scripts/thesis_ch5.py --manipulator), so they are placed rather than reproduced: they pass the
  fixed-LF Thm 5.6 for given gains on the full box at 0.001 (slow test; the printed fixed-LF gains
  too), i.e. Algorithm 5.1 could have stopped at c = 1 with them.  Ours (Algorithm 5.1 stops at
  c = 1 as well) are 26x larger (|K1| 2.2e4): a feasibility problem has a continuum of solutions,
  and the thesis does not say which point its solver returned.
"""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.descriptor import (
    check_descriptor_robust,
    descriptor_fastest_mode,
    descriptor_fixed_analysis,
    descriptor_hinf_tracking,
    descriptor_plf_analysis,
    descriptor_robust_fixed,
)
from tsfuzzy.controllers.lmi.descriptor.uncertain import _full_X, uncertain_descriptor_data
from tsfuzzy.controllers.stepsize import required_step
from tsfuzzy.models.descriptor import two_link_descriptor_9rule, two_link_descriptor_dE

from ._thesis_ch5_printed import FLF_K1, PLF_K1, PLF_K2, X_PRINTED, per_rule

AR = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
DR = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
Q = 0.01 * np.eye(4)

pytestmark = pytest.mark.seeds


@pytest.fixture(scope="module")
def model():
    return two_link_descriptor_9rule()


def test_printed_plf_point_certifies_the_level_on_the_box(model):
    X0, Xl = X_PRINTED[0], X_PRINTED[1:]
    K1, K2 = per_rule(PLF_K1), per_rule(PLF_K2)
    c = check_descriptor_robust(model, K1, K2, X0, Xl, AR, Q, DR, 1e-3, pairing="same", n_samples=200)
    assert c["passed"] and c["n_points"] == 216
    assert c["min_eig_S"] == pytest.approx(27.92, abs=0.01)
    assert c["max_eig"] == pytest.approx(-9.84e-4, abs=1e-5)
    assert check_descriptor_robust(model, K1, K2, X0, Xl, AR, Q, DR, 1e-4, pairing="same", n_samples=200)["passed"]
    low = check_descriptor_robust(model, K1, K2, X0, Xl, AR, Q, DR, 1e-5, pairing="same", n_samples=200)
    assert not low["passed"] and low["max_eig"] == pytest.approx(5.5e-6, rel=0.05)


def test_printed_X_slopes_violate_multiconvexity_5_79(model):
    data = uncertain_descriptor_data(model)
    mins = []
    for l in range(2):
        Xf = _full_X(X_PRINTED[l + 1])
        for i in range(9):
            Al = np.zeros((12, 12))
            Al[8:, :4] = data.Al[l, i]
            Al[8:, 4:8] = data.Al[l, i] - data.El[l, i] @ AR
            Al[8:, 8:] = -data.El[l, i]
            P = Al @ Xf                     # B is certain and common: B*_l = 0
            mins.append(np.linalg.eigvalsh(P + P.T)[0])
    assert max(mins) == pytest.approx(-3.81e4, rel=0.01) and min(mins) == pytest.approx(-5.65e6, rel=0.01)


def test_fastest_modes_set_the_physics_step(model):
    plf = descriptor_fastest_mode(model, per_rule(PLF_K1))
    flf = descriptor_fastest_mode(model, per_rule(FLF_K1))
    # E_k^-1 (A_i + B K1_j) over rules and theta vertices; semi-implicit Euler rule h |lambda| <= 1.5
    assert plf["lambda_max"] == pytest.approx(1846.2, rel=1e-3) and flf["lambda_max"] == pytest.approx(45573, rel=1e-3)
    assert 5e-4 < required_step(plf["lambda_max"]) < 1e-3          # 0.81 ms: 0.5 ms resolves it
    assert 2e-5 < required_step(flf["lambda_max"]) < 5e-5          # 33 us: 20 us resolves it


@pytest.mark.slow
def test_printed_plf_gains_pass_fixed_lf_thm_5_6_on_the_full_box(model):
    an = descriptor_fixed_analysis(model, per_rule(PLF_K1), per_rule(PLF_K2), AR, Q, Dr=DR, rho2=1e-3)
    assert an["report"].passed and an["theorem"].startswith("Theorem 5.6")


# ------------------------------------------------------------------------- bad input
def test_table_5_4_dE_refused_by_the_robust_theorems(model):
    dE = two_link_descriptor_dE(model)
    with pytest.raises(ValueError, match=r"det E changes sign.*so E is singular between them"):
        descriptor_robust_fixed(model, AR, Q, Dr=DR, dE=dE, rho2=1e-3)
    with pytest.raises(ValueError, match=r"det E changes sign"):
        descriptor_plf_analysis(model, per_rule(PLF_K1), per_rule(PLF_K2), AR, Q, Dr=DR, dE=dE, rho2=1e-3)


def test_singular_E_and_empty_boxes_refused():
    from tsfuzzy.models.descriptor import DescriptorModel, descriptor_1dof, descriptor_1dof_uncertain
    from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight
    from tsfuzzy.models.uncertainty import Parametric
    p = descriptor_1dof().plant
    erb = RuleBase((Premise("c", 0, {"e1": SectorWeight(-1.0, 1.0), "e2": SectorWeight(-1.0, 1.0, complement=True)},
                            transform="cos"),), rules=({"c": "e1"}, {"c": "e2"}))
    sing = DescriptorModel(p, np.array([np.diag([1.0, 1.0]), np.diag([1.0, -1.0])]), erb)    # E = diag(1, cos x1)
    ar2, dr2 = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match=r"E\(x\) is singular on the domain"):
        descriptor_hinf_tracking(sing, ar2, 0.1, Dr=dr2, rho2=0.01)
    # E(theta) singular only at a vertex of the parameter box: E = diag(1, 1 + a (1 + theta) cos x1), a = 0.2
    with pytest.raises(ValueError, match=r"singular on the domain.*theta"):
        descriptor_robust_fixed(descriptor_1dof_uncertain(theta=5.0, input_theta=False), ar2, 0.1, Dr=dr2, rho2=0.05)
    with pytest.raises(ValueError, match="rate_box: parameter 1 has lower bound"):
        Parametric(np.zeros((1, 2, 2, 2)), np.zeros((1, 2, 2, 1)), [[-1, 1]], [[1, -1]])
    m0 = descriptor_1dof_uncertain(input_theta=False)
    empty = DescriptorModel(m0.plant.with_(parametric=Parametric(np.zeros((0, 2, 2, 2)), np.zeros((0, 2, 2, 1)),
                                                                 np.zeros((0, 2)), np.zeros((0, 2)))), m0.E,
                            m0.e_rule_base)
    K = np.zeros((2, 2, 1, 2))
    with pytest.raises(ValueError, match=r"the rate box \(eq. 5.32\) is empty"):
        descriptor_plf_analysis(empty, K, K, ar2, 0.1, Dr=dr2, rho2=0.05)
    with pytest.raises(ValueError, match=r"parameter box, eq. 5.31, is empty"):
        descriptor_robust_fixed(empty, ar2, 0.1, Dr=dr2, rho2=0.05)


# ------------------------------------------------- Figs. 5.6-5.8: two_link/thesis_5.7.1_x0 on MuJoCo
def _runner():
    """The scenario runners of scripts/thesis_ch5.py (tsfuzzy.reproduction.thesis_ch5)."""
    from tsfuzzy.reproduction import thesis_ch5

    return thesis_ch5


@pytest.fixture(scope="module")
def printed_run():
    """Printed PLF gains, 3 s at a 0.5 ms physics step (h |lambda|_max = 0.92 <= 1.5), the scenario's
    25/15 N m limits, velocity bounds of the episode's domain lifted (the thesis's own Fig. 5.6
    transient leaves [-5, 5])."""
    ch5 = _runner()
    return ch5.run_5_7_1(PLF_K1, PLF_K2, t_final=3.0, physics_dt=5e-4, transient=2.0, domain=ch5.DOMAIN_5_6)


def test_fig_5_6_printed_plf_gains_track_on_mujoco(model, printed_run):
    r = printed_run
    assert r["completed"] and r["t_end"] == pytest.approx(3.0)
    np.testing.assert_allclose(r["e0"][[0, 2]], [1.0, -1.0], atol=1e-4)     # e(0) = x0 - x_r0 = [1, 0, -1, 0]
    # the command at t = 0 is the PDC law at x0, x_r0 (independent numpy evaluation), saturated to 25/15
    x0, xr0 = np.array([0.5, 0, -0.5, 0]), np.array([-0.5, 0, 0.5, 0])
    mu = model.plant.memberships(x0)
    u0 = np.einsum("i,imn->mn", mu, PLF_K1) @ (x0 - xr0) + np.einsum("i,imn->mn", mu, PLF_K2) @ xr0
    np.testing.assert_allclose(r["max_abs_u_cmd"], np.abs(u0), rtol=1e-9)
    np.testing.assert_allclose(r["max_abs_u_applied"], [25.0, 15.0])
    # bounds = 1.2 x the values of this run measured on the development machine (MuJoCo 3, 0.5 ms):
    # max |e| over 2-3 s [0.0111, 0.0155, 0.0105, 0.0253], int u'u dt = 658.5 (N m)^2 s
    assert np.all(r["max_abs_e_after_transient"] <= 1.2 * np.array([0.0111, 0.0155, 0.0105, 0.0253]))
    assert r["control_energy"] <= 1.2 * 658.5


def _ours():
    import json
    from pathlib import Path
    return json.loads((Path(__file__).parent / "_thesis_ch5_ours.json").read_text())


def test_our_gains_certificate_rechecked(model):
    """Our Algorithm 5.1 gains (stored in _thesis_ch5_ours.json with the fixed-LF X of Thm 5.6 at
    c = 0, rho^2 = 0.001; step 4, Thm 5.8 with them, passed: scripts/thesis_ch5.py --manipulator,
    1153 s on the loaded 2-core machine) re-checked here without the solver: the dissipation
    inequality on the box at 0.001 with the stored X (and not at 1e-6)."""
    o = _ours()
    K1, K2 = per_rule(o["K1"]), per_rule(o["K2"])
    X = {k: np.array(v) for k, v in o["X"].items()}
    c = check_descriptor_robust(model, K1, K2, X, None, AR, Q, DR, 1e-3, pairing="same", n_samples=200)
    assert c["passed"] and c["max_eig"] < -9e-4
    assert not check_descriptor_robust(model, K1, K2, X, None, AR, Q, DR, 1e-6, pairing="same", n_samples=50)["passed"]
    # ours are high-gain (|K1| up to 2.2e4, like the printed fixed-LF gains), the printed PLF gains are not
    assert np.abs(o["K1"]).max() == pytest.approx(21943, rel=1e-3) and np.abs(PLF_K1).max() == 820.7
    lam = descriptor_fastest_mode(model, K1)["lambda_max"]
    assert lam == pytest.approx(23899, rel=1e-3) and 5e-5 <= required_step(lam) < 1e-4      # 62.8 us


def test_fig_5_6_ours_beside_the_printed_plf_gains(model, printed_run):
    """Same scenario, 3 s, at 50 us (h |lambda|_max = 1.19 <= 1.5 for our gains), 25/15 N m limits.
    Measured (development machine): ours max |e| over 2-3 s [2.3e-4, 6.0e-4, 1.17e-3, 1.33e-3],
    int u'u dt = 743.3, vs printed [0.0111, 0.0155, 0.0105, 0.0253], 658.5; bounds 1.2 x measured."""
    ch5 = _runner()
    o = _ours()
    r = ch5.run_5_7_1(np.array(o["K1"]), np.array(o["K2"]), t_final=3.0, physics_dt=5e-5, transient=2.0,
                      domain=ch5.DOMAIN_5_6)
    assert r["completed"]
    ours_e = r["max_abs_e_after_transient"]
    assert np.all(ours_e <= 1.2 * np.array([2.3e-4, 6.0e-4, 1.17e-3, 1.33e-3]))
    assert r["control_energy"] <= 1.2 * 743.3
    # the comparison: ours tracks at least 8x closer after the transient, for at most 1.3x the effort
    assert np.all(ours_e * 8 < printed_run["max_abs_e_after_transient"])
    assert r["control_energy"] < 1.3 * printed_run["control_energy"]
