"""Thesis Chapter 5, example (5.23)/(5.24) (Sec. 5.3.3): the printed X and K of Theorem 5.2 at
Q = 0.1 I, rho^2 = 0.01, and Fig. 5.1 (x0 = [0.5, 0], x_r0 = 0, w = sin 5t, r = 2 sin(t/2)).

Printed matrices (independent check, ``check_descriptor_lmis``): with the model as printed
(phi = 4, A_1 = [[0, 1], [c, -b phi^2]] = [[0, 1], [-1, -16]]) the i = 2 conditions M_2k < 0 hold
(lambda_max -0.0026 and -0.0066) but the i = 1 conditions fail (lambda_max +10.4 and +13.5); the
failure does not come from the 3-digit rounding of X31/X33 = -/+4.92e8 (moving those entries
over their rounding interval leaves lambda_max at 13.46).  Scanning phi, the printed point
satisfies every condition of Thm 5.2 exactly for phi in [3.1717, 3.7741] (b phi^2 in [10.1, 14.2]):
the printed X and K were computed for a smaller cubic-term sector than the printed phi = 4.
The mu_1 = "x2^2/2" of the extraction is x2^2/phi^2 (phi's symbol lost), see
models.descriptor.descriptor_1dof.
"""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.descriptor import DescriptorDesign, check_descriptor_lmis, descriptor_control
from tsfuzzy.models.descriptor import descriptor_1dof, simulate
from tsfuzzy.models.printed.thesis_5_3_3 import AR, DR, X_PRINTED, printed_gains


def test_printed_X_and_K_satisfy_thm_5_2_only_for_a_smaller_sector():
    K1, K2 = printed_gains()
    c = check_descriptor_lmis(descriptor_1dof(), AR, 0.1, DR, 0.01, X_PRINTED, K1, K2)
    vals = dict(c["conditions"])
    print(f"\nprinted (5.23) point at phi = 4, lambda_max per (i, j, k): {vals}")
    assert c["min_eig_S"] > 0
    assert vals[(2, 2, 1)] == pytest.approx(-0.0026, abs=2e-4) and vals[(2, 2, 2)] == pytest.approx(-0.0066, abs=2e-4)
    assert vals[(1, 1, 1)] == pytest.approx(10.41, abs=0.05) and vals[(1, 1, 2)] == pytest.approx(13.46, abs=0.05)
    # the feasible sector of the printed point, bisected: phi in [3.1717, 3.7741] (the ends to 5e-4)
    def worst(phi):
        return check_descriptor_lmis(descriptor_1dof(phi=phi), AR, 0.1, DR, 0.01, X_PRINTED, K1, K2)["max_condition"]
    assert all(worst(phi) < 0 for phi in (3.1722, 3.2, 3.5, 3.75, 3.7736))
    assert all(worst(phi) > 0 for phi in (3.1712, 3.7746))


def test_fig_5_1_printed_gains_track_short_horizon():
    m = descriptor_1dof()
    K1, K2 = printed_gains()
    d = DescriptorDesign("printed (5.23)", K1, K2, X_PRINTED, 0.01, False, {}, None, None, m)
    res = simulate(m, descriptor_control(d), [0.5, 0.0], 12.0, 4e-3, w=lambda t: [np.sin(5 * t)],
                   reference=(AR, DR, lambda t: [2 * np.sin(t / 2)], [0.0, 0.0]))
    e = res["x"] - res["x_r"]
    late = res["t"] > 8.0
    # measured over 10-50 s at 2 ms: max |e1| 0.019, |e2| 0.013, max |u| 3.5 (scripts/thesis_ch5.py)
    assert np.abs(e[late, 0]).max() < 0.03 and np.abs(e[late, 1]).max() < 0.03
    assert np.abs(e[0]).max() == pytest.approx(0.5)
    assert np.abs(res["u"]).max() < 6.0


# ---------------------------------------------------- Sec. 5.7.1, the two-link descriptor model
# the printed Sec. 5.7.1 gains and X matrices: tests/seeds/_thesis_ch5_printed.py


def test_two_link_descriptor_model_tables_5_1_to_5_4():
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    assert m.n_rules == m.n_e_rules == 9
    # Table 5.2 is symmetric in i <-> 10 - i, rule 5 is the centre (x1 = x3 = 0)
    np.testing.assert_allclose(m.plant.A, m.plant.A[::-1])
    np.testing.assert_allclose(m.plant.memberships([0.0, 0.0, 0.0, 0.0]), np.eye(9)[4])
    np.testing.assert_allclose(m.plant.memberships([-np.pi / 3, 0.0, np.pi / 3, 0.0]), np.eye(9)[2])
    # E_i(theta) = E_i0 + theta_1 E_i1 + theta_2 E_i2: the mass matrix layout of (5.80) for m1, m2
    assert m.E[4][1, 1] == 2.0 and m.E[4][1, 3] == m.E[4][3, 1] == 1.206
    assert m.E_param[0][4][1, 1] == 1.0 and m.E_param[1][4][1, 3] == 1.149
    assert m.check_regular(n_grid=5) > 0.05


def test_table_5_4_delta_E_makes_E_singular():
    """Independent computation: with Table 5.4's |dE_24| = |dE_42| <= 0.386 the velocity block of
    E_5 = [[2, 1.206], [1.206, 1]] (theta = 0) can become [[2, 1.592], [1.592, 1]], whose determinant
    2 - 1.592^2 = -0.53 < 0: E + dE passes through a singular matrix inside the uncertainty set, so
    no robust certificate with the exact dE term exists: every robust descriptor theorem refuses it
    (ValueError, test_thesis_ch5_uncertain.py); the designs and checks here use dA only)."""
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    Ev = m.E[4][np.ix_([1, 3], [1, 3])]
    dE = m.plant.meta["dE_bounds"][4]
    assert np.linalg.det(Ev) > 0 and np.linalg.det(Ev + dE * np.array([[0, 1], [1, 0]])) < 0


# Figs. 5.6-5.8 on MuJoCo (printed PLF gains beside ours, explicit physics step): test_thesis_ch5_uncertain.py
