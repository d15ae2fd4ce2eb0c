"""LMI designs reproducing the seeds, each re-checked a posteriori in numpy.

The a-posteriori checks do not reuse the LMI assembly: they rebuild the theorem's matrix
inequality in the original P-coordinates from the returned gains and Lyapunov matrix and evaluate
it at memberships of sampled states (and sampled uncertainties), i.e. the inequality the proof
needs, not the relaxed sufficient conditions.
"""
import math

import numpy as np
import pytest
import scipy.linalg as sl

from tsfuzzy.controllers.lmi import (
    InfeasibleDesign,
    analyze_quadratic,
    analyze_slack,
    delay_hinf_tracking,
    guaranteed_cost_tracking,
    hinf_stabilize,
    hinf_tracking,
    max_decay_rate,
    quadratic_cost_regulation,
    reference_energy,
    robust_stabilize,
    stabilize,
)
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed.thesis_2_5 import BUCK_K
from tsfuzzy.models.printed.thesis_3_5_1 import CASE1_A, CASE1_ALPHA, CASE1_J0, CASE2_ALPHA, CASE2_J0
from tsfuzzy.models.printed.thesis_3_5_2 import TABLE31_J0, TABLE31_K
from tsfuzzy.models.printed.thesis_4 import MIN_LEVELS
from tsfuzzy.models.ts_model import TSModel

PI = math.pi
AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)   # eq. (3.54)
X0_351, XR0_351 = [0.5, 0, -0.5, 0], [-0.5, 0, 0.5, 0]                                  # Sec. 3.5.1
E_355 = 64.0 * 30.0   # int_0^30 |[0, 8 sin t, 0, 8 cos t]|^2 dt, eq. (3.55)


def one_rule(A, B, **kw):
    rb = RuleBase((Premise("x1", 0, {"all": Triangular(None, 0.0, None)}),))
    return TSModel("linear", rb, np.asarray(A, float)[None], np.asarray(B, float)[None], **kw)


def sample_states(model, k=400, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.array([b[0] if np.isfinite(b[0]) else -2.0 for b in model.domain.state])
    hi = np.array([b[1] if np.isfinite(b[1]) else 2.0 for b in model.domain.state])
    return rng.uniform(lo, hi, size=(k, model.n_states))


def gc_condition_max_eig(model, res, Q, R, deltas=None):
    """max over sampled states of lambda_max of eq. (3.13)/(3.33) in x_bar coordinates:
    Acl' P + P Acl + Q_bar + K' R K + P P / a^2  (thesis I/a^2 channel), Acl = A_bar + B_bar K."""
    n = model.n_states
    P, a2 = res.lyapunov["P"], res.bound["a2"]
    Qb = np.block([[Q, -Q], [-Q, Q]])
    worst = -np.inf
    X = sample_states(model)
    mus = model.memberships(X)
    rng = np.random.default_rng(5)
    for mu in mus:
        A = np.einsum("r,rij->ij", mu, model.A)
        B = np.einsum("r,rij->ij", mu, model.B)
        if deltas is not None:
            F = rng.choice([-1.0, 1.0], size=deltas)
            dA, dB = model.norm_bounded.delta_matrices(F)
            A = A + np.einsum("r,rij->ij", mu, dA)
            B = B + np.einsum("r,rij->ij", mu, dB)
        K = np.hstack([np.einsum("r,rij->ij", mu, res.gains["K1"]), np.einsum("r,rij->ij", mu, res.gains["K2"])])
        Ab = sl.block_diag(A, res.params["Ar"])
        Bb = np.vstack([B, np.zeros((n, model.n_inputs))])
        Acl = Ab + Bb @ K
        M = Acl.T @ P + P @ Acl + Qb + K.T @ R @ K + P @ P / a2
        worst = max(worst, np.linalg.eigvalsh(0.5 * (M + M.T))[-1] / np.linalg.norm(M, 2))
    return worst


# ----------------------------------------------------------------- cross-checks
def test_single_rule_quadratic_cost_equals_lqr():
    """Independent check: one rule, LMI minimum trace(P) design == Riccati/LQR (scipy), 1e-4 rel."""
    A = np.array([[0.0, 1.0, 0.0], [2.0, -1.0, 0.5], [0.0, 0.0, -3.0]])
    B = np.array([[0.0], [1.0], [0.5]])
    Q, R = np.diag([10.0, 1.0, 2.0]), np.array([[0.1]])
    res = quadratic_cost_regulation(one_rule(A, B), Q, R)
    P_are = sl.solve_continuous_are(A, B, Q, R)
    K_lqr = -np.linalg.solve(R, B.T @ P_are)
    assert res.verified
    np.testing.assert_allclose(res.gains["K"][0], K_lqr, rtol=1e-4)
    np.testing.assert_allclose(res.lyapunov["P"], P_are, rtol=1e-4, atol=1e-4 * np.abs(P_are).max())
    sc = quadratic_cost_regulation(one_rule(A, B), Q, R, solver="SCS")   # SCS as cross-check
    np.testing.assert_allclose(sc.gains["K"][0], K_lqr, rtol=2e-3)


# ------------------------------------------------- Theorem 3.2, thesis Sec. 3.5.1
@pytest.fixture(scope="module")
def gc_q1():
    m = get_model("two_link_9rule")
    return m, guaranteed_cost_tracking(m, 25e3 * np.eye(4), np.diag([0.5, 0.5]), AR_354, X0_351, XR0_351, E_355)


def test_guaranteed_cost_manipulator_thesis_weights(gc_q1):
    m, res = gc_q1
    b = res.bound
    print(f"\nThm 3.2, Q = 25e3 I, R = diag(0.5, 0.5): alpha = {b['alpha']:.4g} (thesis {CASE1_ALPHA:g}), "
          f"a = {b['a']:.4g} (thesis {CASE1_A:g}), J0 = {b['value']:.4g} (thesis {CASE1_J0:g})")
    assert res.info.solver == "IPM" and res.info.status == "optimal"     # the default route
    assert res.verified
    # the published numbers are checked in tests/seeds/test_lmi_seed_numbers.py
    assert b["J0_tight"] <= b["value"]         # x0'Px0 + a^2 int r'r <= alpha + a^2 int r'r (3.30)
    K1, K2 = res.gains["K1"], res.gains["K2"]
    # "K1_j is closer to -K2_j" (thesis p. 61): u ~ K (x - x_r)
    assert np.linalg.norm(K1 + K2) <= 0.05 * np.linalg.norm(K1)
    # a posteriori: eq. (3.13) holds at the memberships of 400 states of the domain
    assert gc_condition_max_eig(m, res, 25e3 * np.eye(4), np.diag([0.5, 0.5])) < 0


def test_guaranteed_cost_manipulator_second_weights_give_smaller_gains(gc_q1):
    m, res1 = gc_q1
    res2 = guaranteed_cost_tracking(m, 10e3 * np.eye(4), np.diag([2.0, 2.0]), AR_354, X0_351, XR0_351, E_355)
    print(f"\nThm 3.2, Q = 10e3 I, R = diag(2, 2): alpha = {res2.bound['alpha']:.4g} (thesis {CASE2_ALPHA:g}), "
          f"J0 = {res2.bound['value']:.4g} (thesis {CASE2_J0:g})")
    assert res2.verified and res2.info.status == "optimal"
    # thesis: a larger weight on u lowers the gains
    for k in ("K1", "K2"):
        assert np.linalg.norm(res2.gains[k]) < np.linalg.norm(res1.gains[k])
    assert res2.bound["value"] < res1.bound["value"]


# ---------------------------------------------- Theorem 3.4, thesis Sec. 3.5.2
@pytest.mark.parametrize("q, r_w", list(TABLE31_J0))
def test_robust_guaranteed_cost_cartpole_table_3_1(q, r_w):
    j0_thesis, k11_thesis = TABLE31_J0[q, r_w], TABLE31_K[q, r_w][0]        # Table 3.1 as printed
    m = get_model("cartpole_5rule")
    Ar = np.array([[0.0, 1.0], [-4.0, -3.0]])                        # eq. (3.59)
    E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
    res = guaranteed_cost_tracking(m, q * np.eye(2), r_w, Ar, [PI / 3, 0.0], [0.0, 0.0], E)
    K1, K2 = res.gains["K1"][:, 0], res.gains["K2"][:, 0]
    print(f"\nThm 3.4, Q = {q:g} I, R = {r_w:g}: J0 = {res.bound['value']:.3g} (Table 3.1 text: {j0_thesis:.3g}); "
          f"K11 = {np.round(K1[:, 0], 1).tolist()} (thesis {k11_thesis})")
    assert res.theorem.startswith("Theorem 3.4") and res.verified
    # Table 3.1 sign pattern: K1 > 0, K2 < 0 entrywise (the numbers: tests/seeds/test_lmi_seed_numbers.py)
    assert np.all(K1 > 0) and np.all(K2 < 0)
    # a posteriori with sampled vertices of the uncertainty (F = +-1 per term)
    assert gc_condition_max_eig(m, res, q * np.eye(2), np.array([[r_w]]), deltas=m.norm_bounded.n_terms) < 0


# ---------------------------------------------- Theorem 4.4, thesis Sec. 4.5.1
def test_robust_hinf_example_4_30_with_gain_limits():
    m = get_model("lee4_4rule")
    res = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0))
    free = hinf_stabilize(m, 1.0)
    g2 = res.bound["value"]
    print(f"\nThm 4.4 on (4.30), a1 = 0.001, a2 = 100: min gamma^2 = {g2:.4f} "
          f"(thesis fixed Lyapunov {MIN_LEVELS['fixed_gamma2']:g}); "
          f"without gain limits {free.bound['value']:.4f}")
    assert res.verified and free.verified
    assert free.bound["value"] <= g2 + 1e-6                # extra constraints cannot lower the minimum
    K = res.gains["K"]
    assert np.linalg.norm(K, axis=(1, 2)).max() <= math.sqrt(100.0) / 0.001   # Remark 4.1 bound
    # a posteriori bounded-real condition with sampled memberships and parameter vertices
    P, D, C = res.lyapunov["P"], m.D[0], m.C[0]
    rng = np.random.default_rng(0)
    worst = -np.inf
    for mu in m.memberships(sample_states(m, 300)):
        theta = rng.choice([-1, 1], 2) * m.parametric.theta_box[:, 1]
        Ath, Bth = m.parametric.at(m.A, m.B, theta)
        A = np.einsum("r,rij->ij", mu, Ath)
        B = np.einsum("r,rij->ij", mu, Bth)
        Kmu = np.einsum("r,rij->ij", mu, K)
        Acl = A + B @ Kmu
        M = Acl.T @ P + P @ Acl + C.T @ C + P @ D @ D.T @ P / g2
        worst = max(worst, np.linalg.eigvalsh(M)[-1])
    assert worst < 0


# ---------------------------------------------- Theorem 4.6, thesis Sec. 4.5.2
def test_robust_hinf_tracking_pendulum_4_81():
    m = get_model("pendulum_2rule")
    res = hinf_tracking(m, np.array([[0.0, 1.0], [-4.0, -3.0]]), 100 * np.eye(2), Dr=np.array([[0.0], [1.0]]),
                        gain_limits=(0.001, 10.0))
    print(f"\nThm 4.6 on (4.81), Q = 100 I, a1 = 0.001, a2 = 10: min rho^2 = {res.bound['value']:.4f} "
          f"(thesis fixed Lyapunov {MIN_LEVELS['fixed_rho2']:g})")
    assert res.verified and res.law == "tracking_e"
    # a posteriori: the bounded-real condition of (4.50) in x_tilde = (e, x_r) at sampled memberships
    # and uncertainty vertices (eq. 4.54); the rho^2 value itself: tests/seeds/test_lmi_seed_numbers.py
    n, p2, P = 2, res.bound["value"], res.lyapunov["P"]
    Ar, Dr = res.params["Ar"], res.params["Dr"]
    rng = np.random.default_rng(2)
    worst = -np.inf
    for mu in m.memberships(sample_states(m, 200)):
        dA, dB = m.norm_bounded.delta_matrices(rng.choice([-1.0, 1.0], m.norm_bounded.n_terms))
        A = np.einsum("r,rij->ij", mu, m.A + dA)
        B = np.einsum("r,rij->ij", mu, m.B + dB)
        D = np.einsum("r,rij->ij", mu, m.D)
        Kt = np.hstack([np.einsum("r,rij->ij", mu, res.gains["K1"]), np.einsum("r,rij->ij", mu, res.gains["K2"])])
        At = np.block([[A, A - Ar], [np.zeros((n, n)), Ar]]) + np.vstack([B, np.zeros((n, 1))]) @ Kt
        Dt = np.block([[D, -Dr], [np.zeros((n, 1)), Dr]])
        Ce = np.hstack([np.eye(n), np.zeros((n, n))])
        M = At.T @ P + P @ At + 100 * Ce.T @ Ce + P @ Dt @ Dt.T @ P / p2
        worst = max(worst, np.linalg.eigvalsh(M)[-1] / np.linalg.norm(M, 2))
    assert worst < 0


# ---------------------------------------------------- seed 003, eq. (17)-(24)
def seed003_cbar():
    C = np.zeros((2, 8))
    C[0, 0], C[0, 4], C[1, 2], C[1, 6] = 10, -10, 10, -10
    return C


# ------------------------------------------------ stabilization and analysis
@pytest.mark.parametrize("relaxation", ["tanaka_wang", "tuan", "liu_zhang"])
def test_stabilization_relaxations_give_verified_stable_loops(relaxation):
    m = get_model("tora_4rule")
    res = stabilize(m, relaxation=relaxation)          # robust (Thm 4.1 rows): TORA has norm-bounded terms
    assert res.verified and res.params["robust"]
    alpha = res.bound["value"]
    # independent: the closed loop of the designed gains admits a common P with the decay rate (analysis LMI,
    # uncertainty included)
    assert analyze_quadratic(m, res.gains["K"], alpha=0.99 * alpha).verified
    # and every local closed loop decays at least at alpha
    for i in range(m.n_rules):
        assert np.linalg.eigvals(m.A[i] + m.B[i] @ res.gains["K"][i]).real.max() <= -alpha * (1 - 1e-6)


def test_robust_stabilization_theorems_4_1_and_2_1():
    m = get_model("cartpole_5rule")
    for eps in ("shared", "per_rule"):
        res = robust_stabilize(m, epsilon=eps)
        assert res.verified
        P, K = res.lyapunov["P"], res.gains["K"]
        rng = np.random.default_rng(1)
        for mu in m.memberships(sample_states(m, 200)):
            dA, dB = m.norm_bounded.delta_matrices(rng.uniform(-1, 1, m.norm_bounded.n_terms))
            A = np.einsum("r,rij->ij", mu, m.A + dA)
            B = np.einsum("r,rij->ij", mu, m.B + dB)
            Acl = A + B @ np.einsum("r,rij->ij", mu, K)
            assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl)[-1] < 0


def test_max_decay_rate_with_input_constraint():
    A = np.array([[0.0, 1.0], [3.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    mu_u, phi = 20.0, 1.0
    res = max_decay_rate(one_rule(A, B), mu=mu_u, phi=phi)
    alpha = res.bound["value"]
    K, P = res.gains["K"][0], res.lyapunov["P"]
    assert res.verified and 0 < alpha < res.bound["infeasible_above"] <= alpha * 1.0011
    assert np.linalg.eigvals(A + B @ K).real.max() <= -alpha + 1e-6
    # ||u|| = ||K x|| <= mu on the invariant ellipsoid x'Px <= 1, which contains ||x|| <= phi
    L = np.linalg.cholesky(np.linalg.inv(P))
    assert np.linalg.norm(K @ L, 2) <= mu_u * (1 + 1e-6)
    assert np.linalg.eigvalsh(P)[-1] * phi ** 2 <= 1 + 1e-6
    with pytest.raises(ValueError, match="needs an input constraint"):
        max_decay_rate(one_rule(A, B), mu=None, phi=None)


def test_theorem_a1_accepts_the_thesis_buck_gains():
    """Thesis Sec. 2.5.2 / eq. (2.51): K1 = [0.0541 -0.0298], K2 = [0.0878 -0.0339] from Thm A.1
    (sign convention tau = -sum mu_i K_i x of eq. A.7, hence K = -K_thesis here)."""
    m = get_model("buck_2rule")
    K = -BUCK_K
    xd = [2.0, 12.0]           # the virtual desired state of eq. (A.7)/(2.51); Thm A.1 is for the nominal model
    assert analyze_slack(m, K, robust=False, operating_point=xd).verified
    with pytest.raises(InfeasibleDesign):
        analyze_slack(m, -K, robust=False, operating_point=xd)   # the wrong sign destabilizes both local loops


# ----------------------------------------------------------------- bad input
def test_infeasible_design_names_the_condition():
    m = one_rule([[1.0, 0.0], [0.0, -1.0]], [[0.0], [1.0]])   # unstable mode not controllable
    with pytest.raises(InfeasibleDesign) as exc:
        stabilize(m)
    msg = str(exc.value)
    assert "infeasible" in msg and "He(A_i Y + B_i X_i) + 2 alpha Y < 0" in msg
    assert exc.value.status.startswith("infeasible")


def test_design_inputs_are_validated():
    m = get_model("two_link_9rule")
    with pytest.raises(ValueError, match="Q must be positive definite"):
        guaranteed_cost_tracking(m, -np.eye(4), np.eye(2), AR_354, X0_351, XR0_351, E_355)
    with pytest.raises(ValueError, match="A_r must be asymptotically stable"):
        guaranteed_cost_tracking(m, np.eye(4), np.eye(2), np.eye(4), X0_351, XR0_351, E_355)
    with pytest.raises(ValueError, match="x0 and xr0 must have 4 entries"):
        guaranteed_cost_tracking(m, np.eye(4), np.eye(2), AR_354, [0, 0], XR0_351, E_355)
    with pytest.raises(ValueError, match="needs norm-bounded uncertainty"):
        guaranteed_cost_tracking(m, np.eye(4), np.eye(2), AR_354, X0_351, XR0_351, E_355, robust=True)
    with pytest.raises(ValueError, match="unknown relaxation"):
        stabilize(m, relaxation="magic")
    with pytest.raises(ValueError, match="disturbance matrices"):
        hinf_stabilize(m, 1.0)
    with pytest.raises(ValueError, match="gain limits need a1 > 0"):
        stabilize(m, gain_limits=(0.0, 1.0))
    with pytest.raises(ValueError, match="tau_bar must be positive"):
        delay_hinf_tracking(m, AR_354, seed003_cbar(), -0.01, 0.1, 0.1, 0.1)


def test_one_weight_validator_for_envs_and_theorems():
    """Q = [1, 10, 1, 1] is a diagonal for the envs and for every theorem (models.validate.weight_matrix);
    a negative definite or asymmetric weight is refused by both with the name of the weight."""
    import gymnasium as gym

    from tsfuzzy import envs  # noqa: F401
    from tsfuzzy.controllers.lmi import quadratic_cost_regulation
    from tsfuzzy.controllers.lmi.blocks import weight

    np.testing.assert_array_equal(weight("Q", [1, 10, 1, 1], 4), np.diag([1.0, 10.0, 1.0, 1.0]))
    env = gym.make("TSFuzzy/CartPole-v0", Q=[1, 10])
    np.testing.assert_array_equal(env.unwrapped.Q, np.diag([1.0, 10.0]))
    d = quadratic_cost_regulation(get_model("cartpole_5rule"), [1, 10], 0.1, robust=False)
    np.testing.assert_array_equal(d.params["Q"], np.diag([1.0, 10.0]))
    for bad, msg in (([[1, 2], [0, 1]], "symmetric"), ([-1, 1], "semidefinite")):
        with pytest.raises(ValueError, match=msg):
            gym.make("TSFuzzy/CartPole-v0", Q=bad)
    with pytest.raises(ValueError, match="Q must be positive definite"):
        quadratic_cost_regulation(get_model("cartpole_5rule"), [0, 1], 0.1, robust=False)
