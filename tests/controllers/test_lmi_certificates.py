"""Issue 21, items 2 and 3: the LMI engine's verdicts.

* an infeasibility verdict carries a Farkas certificate checked in numpy (``certificate.py``),
  which the tests here check again independently of the engine: the certified combination
  sum_b <F_b(x) - theta_b I, Z_b> is the same positive number for every x;
* badly scaled but feasible problems give verified designs (input scaling), checked against an
  independent pole placement + Lyapunov solve (scipy), never "infeasible";
* the verdict does not depend on the units of the data (nor on the solver's tolerances:
  ``test_lmi_engine.py``, the singular H-infinity problem below its infimum).
"""
import numpy as np
import pytest
import scipy.linalg as sl
import scipy.signal as ss

from tsfuzzy.controllers.lmi import InfeasibleDesign, stabilize
from tsfuzzy.controllers.lmi.certificate import RESIDUAL_REL, certify
from tsfuzzy.controllers.lmi.core import LMIProblem
from tsfuzzy.controllers.lmi.stability import default_decay_rate
from tsfuzzy.models.ts_model import TSModel


def farkas_value(terms, n, duals, rng, n_points=4, size=1e3):
    """Independent check of a certificate: ``terms(x)`` gives the LMI matrices G_b(x) (each in the
    form G_b(x) <= 0 for a passing point, thresholds already subtracted) at a random vector x of
    the decision variables; returns sum_b <G_b(x), Z_b> at x = 0 and at random points (it must be
    the same positive number: the linear terms cancel, so no x makes every G_b <= 0)."""
    vals = []
    for k in range(n_points + 1):
        x = None if k == 0 else size * rng.normal(size=n)
        vals.append(sum(float(np.sum(G * Z)) for G, Z in zip(terms(x), duals)))
    return np.array(vals)


# --------------------------------------------------------------- a 2-block toy certificate
class UnstableLyapunov:
    """Y > 0 and A Y + Y A' < 0 with A = diag(1, -1): infeasible (the (1,1) entry is 2 Y11).
    ``s`` rescales the variable (Y = s Yh) and ``w`` the second LMI (w (A Y + Y A') < 0):
    the same problem in other units."""

    n = 3

    def __init__(self, s=1.0, w=1.0):
        self.s, self.w = s, w
        self.A = np.array([[1.0, 0.0], [0.0, -1.0]])

    def problem(self):
        prob = LMIProblem("unstable Lyapunov")
        Yh = prob.sym("Y", 2)
        Y = self.s * Yh
        prob.lmi("Y > 0", "Y", Y, sense=">")
        prob.lmi("A Y + Y A' < 0", "A", self.w * (self.A @ Y + Y @ self.A.T), sense="<")
        return prob

    def __call__(self, x, theta):
        Yh = np.zeros((2, 2)) if x is None else np.array([[x[0], x[1]], [x[1], x[2]]])
        Y = self.s * Yh
        return [-Y - theta[0] * np.eye(2), self.w * (self.A @ Y + Y @ self.A.T) - theta[1] * np.eye(2)]


@pytest.mark.parametrize("s,w", [(1.0, 1.0), (1e6, 1e-6), (1e-5, 1e4)])
def test_infeasibility_certificate_is_checked_and_the_verdict_is_scale_invariant(s, w):
    toy = UnstableLyapunov(s, w)
    prob = toy.problem()
    with pytest.raises(InfeasibleDesign) as exc:
        prob.solve()
    cert = exc.value.certificate
    assert cert is not None and cert.passed and cert.backward_error <= min(RESIDUAL_REL, 1e-12)
    assert cert.value_relative > 1e-3            # a plain infeasibility, not a marginal one
    delta = prob.margin * prob.scale
    theta = [-0.5 * delta, -0.5 * delta]
    Z = [z for z in cert.duals]
    assert all(np.linalg.eigvalsh(z)[0] >= -1e-14 for z in Z)
    size = 1e3
    vals = farkas_value(lambda x: toy(x, theta), toy.n, Z, np.random.default_rng(0), size=size)
    assert vals[0] > 0 and vals[0] == pytest.approx(cert.value, rel=1e-9)
    # the linear terms cancel to rounding: relative to the size of the terms summed
    terms = size * max(s, s * w) * sum(np.abs(z).sum() for z in Z)
    assert np.abs(vals - vals[0]).max() <= 1e-11 * terms
    assert "certificate verified" in str(exc.value)


def test_a_solver_claim_without_a_valid_certificate_is_not_infeasible():
    """A hand-made 'certificate' of a feasible problem fails the numpy check."""
    prob = LMIProblem("stable Lyapunov")
    Y = prob.sym("Y", 2)
    A = np.array([[-1.0, 0.0], [0.0, -1.0]])
    prob.lmi("Y > 0", "Y", Y, sense=">")
    prob.lmi("A Y + Y A' < 0", "A", A @ Y + Y @ A.T, sense="<")
    blocks = prob._blocks()
    fake = [np.eye(2), np.diag([1.0, 0.0])]            # linear terms do not cancel
    cert = certify(blocks, fake, prob._thresholds(blocks), prob._nvar)
    assert not cert.passed
    assert prob.solve().report.passed                  # and the engine finds the feasible point


def test_verification_tolerance_never_exceeds_the_lmis_own_size():
    """With ||A|| = 1e8 the old non-strict tolerance tol * scale = 10 let Y >= I pass with an
    indefinite Y (a false certificate: P = Y^-1 indefinite)."""
    prob = LMIProblem("normalization", scale=1e8)
    Y = prob.sym("Y", 2)
    prob.lmi("Y >= I", "Y", Y - np.eye(2), sense=">=")
    Y.value = np.diag([2.0, -0.5])
    rep = prob.verify()
    assert not rep.passed and rep.worst.threshold <= 1e-7 * 5.0     # tol * (||I|| + |Y|), not tol * 1e8
    Y.value = np.diag([2.0, 1.0 - 1e-8])               # within tol of its own terms: passes
    assert prob.verify().passed


# ------------------------------------------------------------ item 2: badly scaled problems
BADLY_SCALED = {
    "A x 1e8": (1e8 * np.array([[0.0, 1.0], [2.0, 0.0]]), np.array([[0.0], [1.0]])),
    "B x 1e-8": (np.array([[0.0, 1.0], [2.0, 0.0]]), 1e-8 * np.array([[0.0], [1.0]])),
    "A = [[1e8, 1], [0, 1e-8]]": (np.array([[1e8, 1.0], [0.0, 1e-8]]), np.array([[1.0], [1.0]])),
}


def independent_design(A, B, alpha):
    """Pole placement at -2 alpha, -3 alpha (scipy) and the Lyapunov matrix of the decay-alpha
    closed loop: (A + B K + alpha I)' P + P (A + B K + alpha I) = -I.  Returns K, P and the LMI
    point of ``stabilize`` it gives (Y = P^-1 scaled to Y >= I, X = K Y, t = ||X||)."""
    K = -ss.place_poles(A, B, [-2 * alpha, -3 * alpha]).gain_matrix
    Acl = A + B @ K + alpha * np.eye(2)
    P = sl.solve_continuous_lyapunov(Acl.T, -np.eye(2))
    Y = np.linalg.inv(P)
    Y = Y / np.linalg.eigvalsh(Y)[0]
    return K, P, Y, K @ Y, float(np.linalg.norm(K @ Y, 2))


@pytest.mark.parametrize("name", list(BADLY_SCALED))
def test_badly_scaled_feasible_problems_give_verified_designs(name):
    A, B = BADLY_SCALED[name]
    model = TSModel.linear(A, B)
    alpha = default_decay_rate(model)
    K0, P0, Y0, X0, t0 = independent_design(A, B, alpha)
    cl0 = A + B @ K0
    assert np.linalg.eigvalsh(cl0.T @ P0 + P0 @ cl0 + 2 * alpha * P0)[-1] < 0     # the independent certificate
    print(f"\n{name}: independent cond P = {np.linalg.cond(P0):.3g}, t0 = {t0:.4g}")
    d = stabilize(model)
    assert d.verified and d.params["input_scaling"] != [1.0]
    K, P = d.gains["K"][0], d.lyapunov["P"]
    assert np.linalg.eigvalsh(P)[0] > 0
    Acl = A + B @ K
    assert np.linalg.eigvals(Acl).real.max() <= -alpha * (1 - 1e-6)
    M = Acl.T @ P + P @ Acl + 2 * alpha * P                      # V' <= -2 alpha V, in numpy
    assert np.linalg.eigvalsh(M)[-1] < 0
    # the minimum-gain bound is at most that of the independent (feasible) point
    assert d.bound["gain_bound"] <= t0 * (1 + 1e-6)
    assert d.bound["gain_bound"] >= np.linalg.norm(K, 2) * (1 - 1e-6)           # ||K|| <= ||X|| ||Y^-1|| <= t


def test_input_scaling_leaves_well_scaled_models_alone():
    from tsfuzzy.controllers.lmi.blocks import input_scaling
    from tsfuzzy.models.library import get_model

    for name in ("two_link_9rule", "cartpole_5rule", "buck_2rule", "pendulum_2rule"):
        assert np.all(input_scaling(get_model(name)) == 1.0)
    d = stabilize(get_model("lee4_4rule"))
    assert "input_scaling" not in d.params


def test_a_problem_within_rounding_of_infeasible_is_reported_with_its_radius():
    """x' = diag(1, 2) x + [1; 1e-6] u is stabilizable, but only with gains ~4e6 on x2 and a
    Lyapunov matrix of condition number ~6e15 (independent pole placement + Lyapunov): within
    rounding of an uncontrollable pair.  The engine's verdict is the backward one -- infeasible
    for data moved by <= 1e-9 -- and its radius says how large a solution of the given data
    would have to be; it never returns a design that fails the check."""
    A, B = np.diag([1.0, 2.0]), np.array([[1.0], [1e-6]])
    model = TSModel.linear(A, B)
    alpha = default_decay_rate(model)
    K0 = -ss.place_poles(A, B, [-2 * alpha, -3 * alpha]).gain_matrix
    P0 = sl.solve_continuous_lyapunov((A + B @ K0 + alpha * np.eye(2)).T, -np.eye(2))
    assert np.linalg.cond(P0) > 1e15
    with pytest.raises(InfeasibleDesign) as exc:
        stabilize(model)
    cert = exc.value.certificate
    assert cert.passed and cert.radius > 1e12 and "radius" in str(exc.value)
