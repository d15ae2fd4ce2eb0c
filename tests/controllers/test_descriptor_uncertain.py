"""Thesis Ch. 5, uncertain descriptor systems: Theorems 5.3-5.6 (fixed LF) and 5.7/5.8 (parametric
X(theta)) on the test-scale model ``descriptor_1dof_uncertain`` (built on example 5.23: theta on
the inertia term E(theta) and on the input gain B(theta), |dc| <= 0.1 with dB, optional general B
and mu^e = mu).  Every design is verified by the engine at the vertices and re-checked in numpy by
``check_descriptor_robust`` (the dissipation inequality without multipliers, on random theta,
rates, memberships and Delta vertices)."""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.descriptor import (
    check_descriptor_robust,
    descriptor_ilmi,
    descriptor_plf_analysis,
    descriptor_robust_fixed,
)
from tsfuzzy.controllers.lmi.parametric import ILMIFailed
from tsfuzzy.models.descriptor import descriptor_1dof_uncertain

AR = np.array([[0.0, 1.0], [-2.0, -3.0]])
DR = np.array([[0.0], [1.0]])
Q = 0.1 * np.eye(2)


@pytest.mark.parametrize("same,general_B,theorem", [(False, True, "Theorem 5.3"), (False, False, "Theorem 5.4"),
                                                     (True, True, "Theorem 5.5"), (True, False, "Theorem 5.6")])
def test_fixed_lf_theorems_5_3_to_5_6_verified_and_rechecked(same, general_B, theorem):
    m = descriptor_1dof_uncertain(general_B=general_B, same_premises=same, dB=0.05 if general_B else 0.0)
    d = descriptor_robust_fixed(m, AR, Q, Dr=DR, rho2=0.05)
    assert d.theorem.startswith(theorem) and d.verified
    chk = d.extras["sample_check"]
    assert chk["passed"] and chk["n_points"] >= 300 and chk["min_eig_S"] > 0
    # the -rho^2 I block bounds lambda_max from below by about -rho^2: the check sees the level
    assert -0.05 < chk["max_eig"] < 0
    # ... and fails for the same gains and X at a level the design does not certify
    bad = check_descriptor_robust(m, d.K1, d.K2, d.X, None, AR, Q, DR, 1e-7, pairing=d.params["pairing"])
    assert not bad["passed"] and bad["max_eig"] > 0
    if same:       # mu^e = mu: one gain per rule, the same for every E-rule
        np.testing.assert_array_equal(d.K1[:, 0], d.K1[:, 1])


def test_general_B_refused_by_common_B_theorems_and_pairing_checked():
    m = descriptor_1dof_uncertain(general_B=True)
    with pytest.raises(ValueError, match="common_B=True"):
        descriptor_robust_fixed(m, AR, Q, Dr=DR, rho2=0.05, common_B=True)
    with pytest.raises(ValueError, match="pairing='same'"):
        descriptor_robust_fixed(m, AR, Q, Dr=DR, rho2=0.05, pairing="same")   # E premises are cos x1, not x2^2
    with pytest.raises(ValueError, match="theta_scale"):
        descriptor_robust_fixed(m, AR, Q, Dr=DR, rho2=0.05, theta_scale=0.0)


@pytest.mark.parametrize("same,general_B,theorem", [(False, True, "Theorem 5.7 (eq"), (True, False, "Theorem 5.8")])
def test_plf_theorems_5_7_5_8_with_algorithm_5_1(same, general_B, theorem):
    m = descriptor_1dof_uncertain(general_B=general_B, same_premises=same, dB=0.05 if general_B else 0.0,
                                  input_theta=False)
    out = descriptor_ilmi(m, AR, Q, Dr=DR, rho2=0.02, n_samples=200)
    an = out["analysis"]
    assert an["theorem"].startswith(theorem) and an["report"].passed
    assert [h["plf_status"] for h in out["history"]][-1] == "feasible"
    # vertices by the engine, the box by sampling: X(theta) = X0 + theta X1 with X1 != 0
    assert an["sample_check"]["passed"] and an["sample_check"]["min_eig_S"] > 0
    assert np.abs(an["Xl"][0]["X11"]).max() > 0
    # and at a level it does not certify the sampled check fails
    bad = check_descriptor_robust(m, out['design'].K1, out['design'].K2, an['X0'], an['Xl'], AR, Q, DR, 1e-7,
                                  pairing=an['pairing'], n_samples=50)
    assert not bad['passed']


def test_plf_analysis_refuses_bad_gains_and_ilmi_failure_carries_history():
    m = descriptor_1dof_uncertain(general_B=False, same_premises=True, dB=0.0, input_theta=False)
    with pytest.raises(ValueError, match="K1, K2 must have shape"):
        descriptor_plf_analysis(m, np.zeros((2, 1, 2)), np.zeros((2, 1, 2)), AR, Q, Dr=DR, rho2=0.02)
    # rho^2 = 1e-9 is below what any factor's gains certify: every iteration is recorded
    with pytest.raises(ILMIFailed) as ei:
        descriptor_ilmi(m, AR, Q, Dr=DR, rho2=1e-9, sigma=0.45, n_samples=50)
    hist = ei.value.history
    assert [h["factor"] for h in hist] == [1.0, 0.55, 0.1]
    assert all(h["fixed_status"] or h["plf_status"] for h in hist)
    assert "did not converge in 3 iterations" in str(ei.value) and "factor 0.55" in str(ei.value)
    with pytest.raises(ValueError, match="sigma must be in"):
        descriptor_ilmi(m, AR, Q, Dr=DR, rho2=0.02, sigma=1.5)
