"""Uncertainty descriptions (thesis eq. 2.35-2.40 and 4.3, 4.7, 4.17-4.18): the interval bounds
are spanned exactly, delta matrices and parametric models evaluate to their definitions, and
malformed input raises ValueError naming what is wrong."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from tsfuzzy.models.uncertainty import NormBounded, Parametric


def test_interval_bounds_are_spanned_exactly_by_one_scalar_term_per_entry():
    """Eq. (2.35)-(2.40): m = n = sqrt(delta), so m f n ranges over [-delta, delta] for |f| <= 1."""
    dA = np.zeros((2, 2, 2))
    dA[0, 1, 0], dA[1, 1, 0], dA[1, 0, 1] = 0.3, 0.5, 0.2
    dB = np.zeros((2, 2, 1))
    dB[0, 1, 0] = 0.4
    nb = NormBounded.from_interval_bounds(dA, dB)
    assert nb.n_terms == 3 and nb.n_rules == 2            # [A B] entries (0,1), (1,0) of A, then (1,0) of B
    for signs in itertools.product((-1.0, 1.0), repeat=3):
        A, B = nb.delta_matrices(signs)
        np.testing.assert_allclose(np.abs(A), dA, rtol=1e-15)
        np.testing.assert_allclose(np.abs(B), dB, rtol=1e-15)
    A, B = nb.delta_matrices([0.5, -0.25, 0.0])
    # term 1 is A[0, 1] (delta 0.2 in rule 2), term 2 is A[1, 0] (0.3, 0.5): f * delta
    assert A[1, 0, 1] == pytest.approx(0.5 * 0.2) and A[1, 1, 0] == pytest.approx(-0.25 * 0.5)
    assert A[0, 1, 0] == pytest.approx(-0.25 * 0.3) and not B.any()


def test_delta_matrices_are_the_sum_of_M_Delta_N():
    rng = np.random.default_rng(0)
    M = (rng.normal(size=(3, 2, 2)), rng.normal(size=(3, 2, 1)))
    N1 = (rng.normal(size=(3, 2, 2)), rng.normal(size=(3, 1, 2)))
    N2 = (rng.normal(size=(3, 2, 1)), rng.normal(size=(3, 1, 1)))
    nb = NormBounded(M, N1, N2)
    D1, D2 = np.array([[0.3, -0.1], [0.2, 0.5]]), 0.7
    A, B = nb.delta_matrices([D1, D2])
    np.testing.assert_allclose(A, M[0] @ D1 @ N1[0] + M[1] * D2 @ N1[1], rtol=1e-13)
    np.testing.assert_allclose(B, M[0] @ D1 @ N2[0] + M[1] * D2 @ N2[1], rtol=1e-13)
    back = NormBounded.from_dict(nb.to_dict())
    np.testing.assert_array_equal(back.delta_matrices([D1, D2])[0], A)


def test_parametric_model_is_affine_in_theta():
    A = np.zeros((2, 1, 2, 2))
    A[0, 0, 0, 1], A[1, 0, 1, 0] = 1.0, -2.0
    B = np.zeros((2, 1, 2, 1))
    B[1, 0, 1, 0] = 3.0
    p = Parametric(A, B, [[-1, 1], [0, 2]], [[-0.5, 0.5], [-1, 1]])
    A0, B0 = np.eye(2)[None], np.ones((1, 2, 1))
    Ath, Bth = p.at(A0, B0, [0.5, 2.0])
    np.testing.assert_array_equal(Ath[0], [[1.0, 0.5], [-4.0, 1.0]])
    np.testing.assert_array_equal(Bth[0], [[1.0], [7.0]])
    assert p.n_params == 2
    with pytest.raises(ValueError, match="2 entries"):
        p.at(A0, B0, [1.0])


@pytest.mark.parametrize("make, match", [
    (lambda: NormBounded((), (), ()), "same positive number"),
    (lambda: NormBounded((np.zeros((1, 2, 1)),), (np.zeros((1, 2, 2)),), (np.zeros((1, 1, 1)),)), "N1 has shape"),
    (lambda: NormBounded((np.full((1, 2, 1), np.nan),), (np.zeros((1, 1, 2)),), (np.zeros((1, 1, 1)),)),
     "non-finite"),
    (lambda: NormBounded.from_interval_bounds(-np.ones((1, 2, 2)), np.zeros((1, 2, 1))), "non-negative"),
    (lambda: NormBounded.from_interval_bounds(np.zeros((1, 2, 2)), np.zeros((1, 2, 1))), "all interval bounds"),
    (lambda: Parametric(np.zeros((1, 1, 2, 2)), np.zeros((1, 1, 2, 1)), [[1, 0]], [[0, 1]]), "lower bound 1"),
    (lambda: Parametric(np.zeros((1, 1, 2, 2)), np.zeros((1, 1, 2, 1)), [[0, 1], [0, 1]], [[0, 1]]),
     r"theta_box must have shape \(1, 2\)"),
])
def test_malformed_uncertainty_raises_value_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()
