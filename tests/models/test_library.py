"""The seeds' published models as data: each checked against its source equations."""
import math

import numpy as np
import pytest

from tsfuzzy.models.library import get_model, parametric_to_norm_bounded

PI = math.pi


def test_manipulator_B_is_inverse_inertia_at_rule_centres():
    """Thesis eq. (3.52): M(q) = [[(m1+m2) l1^2, m2 l1 l2 cos(q1-q2)], [*, m2 l2^2]], B_i = [0; M^-1]."""
    m = get_model("two_link_9rule")
    centres = [-PI / 2, 0.0, PI / 2]
    for i in range(9):
        q1, q2 = centres[i // 3], centres[i % 3]
        M = np.array([[2.0, math.cos(q1 - q2)], [math.cos(q1 - q2), 1.0]])
        np.testing.assert_allclose(m.B[i][[1, 3]], np.linalg.inv(M), atol=1e-12)
    # printed A_5 (thesis p. 56)
    np.testing.assert_array_equal(m.A[4][1], [11.1336, 0, -1.8145, 0])
    np.testing.assert_array_equal(m.A[4][3], [-9.0918, 0, 9.1638, 0])


def test_cartpole_interval_bounds_become_M_N_with_sqrt_delta():
    """Eq. (2.35)-(2.40): m = n = sqrt(delta), so M F N spans [-delta, delta] entrywise (Table 2.1)."""
    m = get_model("cartpole_5rule")
    nb = m.norm_bounded
    assert nb.n_terms == 3
    dA, dB = nb.delta_matrices([1.0, 1.0, 1.0])
    from tsfuzzy.models.printed.thesis_2_models import TABLE_2_1

    np.testing.assert_allclose(dA[:, 1, 0], TABLE_2_1[:, 3], atol=1e-12)
    np.testing.assert_allclose(dA[:, 1, 1], TABLE_2_1[:, 4], atol=1e-12)
    np.testing.assert_allclose(dB[:, 1, 0], TABLE_2_1[:, 5], atol=1e-12)
    assert np.all(dA[:, 0] == 0)
    # rule 1 is "about 0", rule 5 "about +-pi/3" (|x1| premise)
    np.testing.assert_allclose(m.memberships(np.array([-PI / 3, 0.0])), [0, 0, 0, 0, 1])
    np.testing.assert_allclose(m.memberships(np.array([PI / 24, 0.0])), [0.5, 0.5, 0, 0, 0])


def test_lee4_uncertainty_matches_printed_matrices():
    """Thesis Sec. 4.3.5: A_11 = A_21 (a^2 in row 3), A_12 = A_32, A_22 = A_42 (sin b / b), B_11 = B_21."""
    m = get_model("lee4_4rule")
    a, b = 0.8, 0.6
    A1, A2 = m.parametric.A
    np.testing.assert_array_equal(A1[0], A1[1])
    np.testing.assert_array_equal(A1[2], A1[3])
    np.testing.assert_allclose(A1[0], [[0, 0, 0, 0], [0.5, 1, 0.75, 0], [0, a * a, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_allclose(A1[2], [[0, 0, 0, 0], [0.5, 1, 0.75, 0], [0, 0, 0, 0], [0, 0, 0, 0]])
    np.testing.assert_allclose(A2[0], [[0, 0, 1, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 1, 0]])
    np.testing.assert_allclose(A2[1][0, 2], math.sin(b) / b)
    np.testing.assert_allclose(m.parametric.B[0][:, 0, 0], [a * a, a * a, 0, 0])
    np.testing.assert_allclose(m.parametric.theta_box, [[-1 / math.sqrt(8), 1 / math.sqrt(8)], [-0.5, 0.5]])


def test_parametric_to_norm_bounded_reproduces_the_parametric_terms():
    m = get_model("lee4_4rule")
    An, Bn, nb = parametric_to_norm_bounded(m.A, m.B, m.parametric)
    np.testing.assert_array_equal(An, m.A)
    rho = 0.5 * np.diff(m.parametric.theta_box, axis=1)[:, 0]
    # terms are grouped by parameter (theta_1 first), one per singular value: ranks 3 and 1
    rng = np.random.default_rng(0)
    for _ in range(5):
        delta = rng.uniform(-1, 1, 2)
        deltas = []
        for l in range(2):
            stacked = np.concatenate([m.parametric.A[l], m.parametric.B[l]], axis=2)
            rank = max(np.linalg.matrix_rank(s) for s in stacked)
            deltas += [delta[l]] * rank
        dA, dB = nb.delta_matrices(deltas)
        theta = rho * delta
        want_A, want_B = m.parametric.at(m.A, m.B, theta)
        np.testing.assert_allclose(m.A + dA, want_A, atol=1e-12)
        np.testing.assert_allclose(m.B + dB, want_B, atol=1e-12)
    assert nb.n_terms == 4


def test_buck_input_matrix_from_circuit_parameters():
    """Eq. (2.50): B = (Vin + V_D - R_M x1)/L at x1_max (rule 1) and x1 = 0 (rule 2)."""
    m = get_model("buck_2rule")
    p = m.meta["params"]
    x1max = m.rule_base.premises[0].domain[1]
    assert x1max == pytest.approx(4.0, abs=0.01)
    for i, x1 in ((0, x1max), (1, 0.0)):
        assert m.B[i][0, 0] == pytest.approx((p["Vin"] + p["VD"] - p["RM"] * x1) / p["L"], rel=2e-5)
    np.testing.assert_allclose(m.A[0], [[0, -1 / p["L"]], [1 / p["C"], -1 / (p["R"] * p["C"])]], rtol=2e-3)


def test_pendulum_4_81_as_printed():
    m = get_model("pendulum_2rule")
    g, mm, M, l = 9.8, 2.0, 8.0, 0.5
    a = 1 / (mm + M)
    assert m.A[0][1, 0] == pytest.approx(g / (4 * l / 3 - a * mm * l))
    assert m.B[0][1, 0] == pytest.approx(-1000 * a / (4 * l / 3 - a * mm * l))
    np.testing.assert_allclose(m.memberships(np.array([0.4, 0.0])), [math.cos(0.4), 1 - math.cos(0.4)])


def test_unknown_model_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown model 'nope'"):
        get_model("nope")
