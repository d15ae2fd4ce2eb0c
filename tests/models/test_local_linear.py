"""Local linear models at non-equilibrium operating points, thesis eq. (1.6)-(1.12) (Teixeira-Zak):
exactness at the operating point, the closed-form optimum, and the cart-pole of eq. (2.47)."""
import math

import numpy as np
import pytest

from tsfuzzy.models.identify.local_linear import local_linear_model
from tsfuzzy.models.plants.cartpole import CartPoleParams, dynamics


def _cartpole(x, u):
    return dynamics(x, u[0], CartPoleParams())


@pytest.mark.parametrize("fix_input", [False, True])
def test_exact_at_the_operating_point_and_the_nearest_to_the_gradient(fix_input):
    x_d, u_d = np.array([88 * math.pi / 180, 0.0]), np.array([0.0])     # the classic 88 deg rule
    A, B = local_linear_model(_cartpole, x_d, u_d, fix_input=fix_input)
    np.testing.assert_allclose(A @ x_d + B @ u_d, _cartpole(x_d, u_d), atol=1e-12)       # (1.9)
    # row 2 at x2 = 0, u = 0: f2 = g sin x1 / d(x1); the constraint forces a21 = f2 / x1 (the secant), a22 = 0
    d = 4 * 0.5 / 3 - 0.5 * 2.5 / 11.5 * math.cos(x_d[0]) ** 2
    assert A[1, 0] == pytest.approx(9.8 * math.sin(x_d[0]) / d / x_d[0], rel=1e-6)
    assert A[0].tolist() == pytest.approx([0.0, 1.0], abs=1e-9) and A[1, 1] == pytest.approx(0.0, abs=1e-6)
    # b21 stays the input gradient -a cos(x1) / d (u_d = 0 adds nothing to the constraint)
    assert B[1, 0] == pytest.approx(-math.cos(x_d[0]) / 11.5 / d, rel=1e-6)


def test_closed_form_is_the_constrained_optimum_and_linear_f_is_exact():
    """Against random feasible rows: no theta with theta' v_d = f_i(v_d) is nearer to the gradient; and a linear
    f returns its own matrices (its gradient already satisfies the constraint)."""
    rng = np.random.default_rng(2)
    f = lambda x, u: np.array([np.sin(x[0]) * x[1] + u[0] ** 2, np.exp(0.3 * x[0]) - 1 + x[1] * u[0]])  # noqa: E731
    x_d, u_d = np.array([0.7, -0.4]), np.array([0.5])
    A, B = local_linear_model(f, x_d, u_d)
    v = np.r_[x_d, u_d]
    h = 1e-6
    J = np.array([(f(*np.split(v + h * e, [2])) - f(*np.split(v - h * e, [2]))) / (2 * h) for e in np.eye(3)]).T
    T = np.hstack([A, B])
    for i in range(2):
        for _ in range(200):
            z = rng.normal(size=3)
            z -= (z @ v - f(x_d, u_d)[i]) / (v @ v) * v                     # a random feasible row
            assert np.linalg.norm(T[i] - J[i]) <= np.linalg.norm(z - J[i]) + 1e-9
    Al, Bl = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
    A2, B2 = local_linear_model(lambda x, u: Al @ x + Bl @ u, [0.3, -1.0], [2.0])
    np.testing.assert_allclose(A2, Al, atol=1e-8)
    np.testing.assert_allclose(B2, Bl, atol=1e-8)
    with pytest.raises(ValueError, match="must be a finite vector"):
        local_linear_model(lambda x, u: np.array([np.nan, 0.0]), [1.0, 0.0], [0.0])
