"""The seeds' published LMI design numbers: reproduced at a stated tolerance, or shown by an independent
computation not to follow from the printed LMIs.  (Marker ``seeds`` from tests/conftest.py.)

Independent computations used here, none of which runs the synthesis code under test:
* the printed solution (P, K, a, alpha) evaluated in the theorem's matrix inequality in numpy;
* fixed-gain analysis LMIs (the printed gains K given, P and the multipliers free) that give the best
  bound the printed gains can certify under a reading of the model -- a different LMI from the synthesis
  one (solved with the project's LMIProblem as a plain SDP solver); the guaranteed-cost one is the
  library's ``controllers.lmi.guaranteed_cost_of_gains`` (Thm 3.1 / 3.3 analysis, P coordinates).
"""
import math

import numpy as np
import pytest
import scipy.linalg as sl

from tsfuzzy.controllers.lmi import (
    delay_hinf_tracking,
    guaranteed_cost_of_gains,
    guaranteed_cost_tracking,
    hinf_tracking,
    reference_energy,
)
from tsfuzzy.controllers.lmi.core import LMIProblem, assemble, he
from tsfuzzy.controllers.lmi.relax import add_double_sum
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed import seed003 as P003
from tsfuzzy.models.printed import thesis_3_5_1 as P351
from tsfuzzy.models.printed import thesis_3_5_2 as P352
from tsfuzzy.models.printed import thesis_4 as P4

from . import _ch4_data as D

K41_FLF = np.array(P4.K41_FLF, float)[:, None, :]        # Table 4.1 fixed-LF gains (r, 1, n)
K42_FLF = np.array(P4.K42_FLF, float)[:, None, :]        # Table 4.2 fixed-LF gains [K1i | K2i]

pytestmark = pytest.mark.seeds

AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
AR_359 = np.array([[0.0, 1.0], [-4.0, -3.0]])
X0_351, XR0_351 = np.array([0.5, 0, -0.5, 0]), np.array([-0.5, 0, 0.5, 0])
E_355 = 64.0 * 30.0        # int_0^30 |[0, 8 sin t, 0, 8 cos t]|^2 dt, eq. (3.55)


# --------------------------------------------------------------- independent analysis LMIs
def hinf_fixed_gain_min_gamma2(model, K):
    """Smallest gamma^2 of Thm 4.4 (eq. 4.34-4.35) that the given gains certify (P coordinates, K fixed):
    [[He(P Acl_ij) + C'C + sum_l eps_l N_l'N_l, *, *], [D'P, -gamma^2 I, *], [M_l'P, 0, -eps_l I]] < 0."""
    nb, r = model.norm_bounded, model.n_rules
    prob = LMIProblem("fixed-gain H-inf analysis", margin=1e-9)
    P = prob.sym("P", model.n_states)
    prob.lmi("P > 0", "P", P, sense=">")
    eps = [prob.scalar(f"e{l}") for l in range(nb.n_terms)]
    for l, e in enumerate(eps):
        prob.lmi("eps > 0", str(l), [[e]], sense=">")
    g2 = prob.scalar("g2")

    def phi(i, j):
        C, D = model.C[i], model.D[i]
        F = he(P @ (model.A[i] + model.B[i] @ K[j])) + C.T @ C
        for l, e in enumerate(eps):
            Nl = nb.N1[l][i] + nb.N2[l][i] @ K[j]
            F = F + e * (Nl.T @ Nl)
        rows = [[F], [D.T @ P, -g2 * np.eye(D.shape[1])]]
        for l, e in enumerate(eps):
            rows.append([nb.M[l][i].T @ P] + [None] * (len(rows) - 1) + [-e * np.eye(nb.M[l].shape[2])])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation="tuan")
    prob.minimize(g2)
    sol = prob.solve(raise_on_fail=False)
    return (math.inf if sol["g2"] is None else float(sol["g2"])), sol.info.status


def hinf_tracking_fixed_gain_min_rho2(model, K1, K2, Ar, Dr, Q):
    """Smallest rho^2 of Thm 4.6 (eq. 4.55-4.56) that the given gains u = K1 e + K2 x_r certify, in
    x_tilde = (e, x_r): A_tilde = [[A, A - A_r], [0, A_r]], D_tilde = [[D, -D_r], [0, D_r]],
    dA_tilde = [[dA, dA], [0, 0]] (eq. 4.54), eps per rule and term."""
    nb, r, n = model.norm_bounded, model.n_rules, model.n_states
    N = 2 * n
    prob = LMIProblem("fixed-gain H-inf tracking analysis", margin=1e-9)
    P = prob.sym("P", N)
    prob.lmi("P > 0", "P", P, sense=">")
    eps = [[prob.scalar(f"e{i}_{l}") for l in range(nb.n_terms)] for i in range(r)]
    for i in range(r):
        for l in range(nb.n_terms):
            prob.lmi("eps > 0", f"{i},{l}", [[eps[i][l]]], sense=">")
    p2 = prob.scalar("p2")
    Ce = np.hstack([np.eye(n), np.zeros((n, n))])

    def phi(i, j):
        A, B, D = model.A[i], model.B[i], model.D[i]
        At = np.block([[A, A - Ar], [np.zeros((n, n)), Ar]])
        Bt = np.vstack([B, np.zeros((n, B.shape[1]))])
        Dt = np.block([[D, -Dr], [np.zeros((n, D.shape[1])), Dr]])
        Kt = np.hstack([K1[j], K2[j]])
        F = he(P @ (At + Bt @ Kt)) + Ce.T @ Q @ Ce
        Ms = []
        for l in range(nb.n_terms):
            N1, N2 = nb.N1[l][i], nb.N2[l][i]
            Nl = np.hstack([N1, N1]) + N2 @ Kt
            F = F + eps[i][l] * (Nl.T @ Nl)
            Ms.append(np.vstack([nb.M[l][i], np.zeros((n, nb.M[l].shape[2]))]))
        rows = [[F], [Dt.T @ P, -p2 * np.eye(Dt.shape[1])]]
        for l, Mb in enumerate(Ms):
            rows.append([Mb.T @ P] + [None] * (len(rows) - 1) + [-eps[i][l] * np.eye(Mb.shape[1])])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation="tuan")
    prob.minimize(p2)
    sol = prob.solve(raise_on_fail=False)
    return (math.inf if sol["p2"] is None else float(sol["p2"])), sol.info.status


# --------------------------------------------------------------------------- designs (cached)
@pytest.fixture(scope="module")
def manipulator():
    return get_model("two_link_9rule")


@pytest.fixture(scope="module")
def gc351(manipulator):
    """Theorem 3.2, Sec. 3.5.1 case 1 (Tanaka-Wang relaxation: the same J0 as Lemma A.1 to 6 digits, ~2 s)."""
    return guaranteed_cost_tracking(manipulator, 25e3 * np.eye(4), np.diag([0.5, 0.5]), AR_354, X0_351, XR0_351,
                                    E_355, relaxation="tanaka_wang")


# ------------------------------------------------- Theorem 3.2, thesis Sec. 3.5.1
def test_sec351_printed_solution_satisfies_thm_3_2_but_its_J0_is_not_alpha_plus_a2_int_rr(manipulator, gc351):
    """The printed P, K1_j, K2_j, a, alpha (pp. 58-61) satisfy the conditions of Thm 3.2 to print precision:
    x_bar0' P x_bar0 = 50968 vs alpha = 5.1e4, and eq. (3.13) at every rule vertex,
    Acl' P + P Acl + Qbar + K'RK + P P / a^2 <= 0, to 4e-9 of its terms' size.  Their bound
    J0 = alpha + a^2 int r'r (eq. 3.30) is then 5.1e4 + 1838.4^2 * 1920 = 6.489e9, not the printed 3.108e8
    (that would need int_0^30 r'r = 91.9 instead of the 1920 of eq. 3.55).  Our optimum over the same LMIs
    is below the printed solution's own bound, as it must be."""
    xb = np.concatenate([X0_351, XR0_351])
    P, a = P351.CASE1_P, P351.CASE1_A
    assert xb @ P @ xb == pytest.approx(P351.CASE1_ALPHA, rel=1e-3)
    Q, R = 25e3 * np.eye(4), np.diag([0.5, 0.5])
    Qb = np.block([[Q, -Q], [-Q, Q]])
    worst = -np.inf
    for i in range(9):
        Ab = sl.block_diag(manipulator.A[i], AR_354)
        Bb = np.vstack([manipulator.B[i], np.zeros((4, 2))])
        K = np.hstack([P351.CASE1_K1[i], P351.CASE1_K2[i]])
        Acl = Ab + Bb @ K
        M = Acl.T @ P + P @ Acl + Qb + K.T @ R @ K + P @ P / a ** 2
        worst = max(worst, np.linalg.eigvalsh(M)[-1] / np.linalg.norm(Acl.T @ P, 2))
    assert worst < 1e-8                                     # feasible up to the printed digits
    j0_printed_solution = P351.CASE1_ALPHA + a ** 2 * E_355
    assert j0_printed_solution == pytest.approx(6.489e9, rel=1e-3)
    assert j0_printed_solution / P351.CASE1_J0 > 20           # the printed J0 is not its own bound
    assert (P351.CASE1_J0 - P351.CASE1_ALPHA) / a ** 2 == pytest.approx(91.9, rel=1e-3)
    b = gc351.bound
    print(f"\nSec. 3.5.1: printed a = {a}, alpha = {P351.CASE1_ALPHA:.4g}, J0 = {P351.CASE1_J0:.4g}; "
          f"printed solution's "
          f"alpha + a^2 int r'r = {j0_printed_solution:.4g}; ours: a = {b['a']:.4g}, alpha = {b['alpha']:.4g}, "
          f"J0 = {b['value']:.4g}")
    assert gc351.verified and b["value"] < j0_printed_solution
    assert b["value"] == pytest.approx(9.736e7, rel=0.01)   # our optimum (regression, not a seed number)


@pytest.mark.slow
def test_sec351_printed_gains_certify_no_lower_bound_than_our_optimum(manipulator, gc351):
    """Fixed-gain analysis (Tanaka-Wang pairs, as our design): the best J0 the printed gains can certify
    (P, a free) is 1.96e8, between our optimum 9.74e7 and the printed solution's own bound 6.489e9 -- the
    printed point is feasible but not the optimum, and the printed J0 = 3.108e8 is not its bound either."""
    b = guaranteed_cost_of_gains(manipulator, P351.CASE1_K1, P351.CASE1_K2, 25e3 * np.eye(4), np.diag([0.5, 0.5]),
                                 AR_354, X0_351, XR0_351, E_355, robust=False, relaxation="tanaka_wang")
    j0, status = b.J0, b.status
    assert j0 == pytest.approx(1.956e8, rel=0.01)
    print(f"\nSec. 3.5.1 printed gains: best certified J0 = {j0:.4g} ({status}); ours {gc351.bound['value']:.4g}")
    assert gc351.bound["value"] <= j0 * (1 + 1e-3)
    assert j0 <= (P351.CASE1_ALPHA + P351.CASE1_A ** 2 * E_355) * (1 + 1e-3)


def test_sec351_case2_printed_alpha_and_J0_cannot_hold_with_the_printed_gains(manipulator):
    """Case 2 (Q = 10e3 I, R = diag(2, 2)) prints alpha = 2.1e4, J0 = 1.2716e8 and the gains of rules 1, 5,
    9 only.  At mu = e_i the double sum is Phi_ii, so the vertex conditions of those three rules bound from
    below what *any* completion of the gains certifies (``guaranteed_cost_of_gains(rules=...)``).  With
    int r'r = 1920 (eq. 3.55) the lowest J0 is 7.92e7 (below the printed 1.2716e8: no contradiction), but
    with the printed alpha = x_bar0' P x_bar0 <= 2.1e4 the vertices need a^2 >= 3.12e5, so J0 >= 5.98e8
    = 4.7x the printed value: the printed (alpha, J0) pair cannot come from these gains.  Read with
    int r'r = 91.9 (what case 1's printed numbers imply, test above) it can: J0 >= 2.87e7."""
    from tsfuzzy.models.printed import thesis_3_5_1 as T
    args = (manipulator, T.CASE2_K1, T.CASE2_K2, T.CASE2_Q * np.eye(4), T.CASE2_R * np.eye(2), AR_354,
            X0_351, XR0_351)
    free = guaranteed_cost_of_gains(*args, E_355, rules=T.CASE2_RULES)
    fixed = guaranteed_cost_of_gains(*args, E_355, rules=T.CASE2_RULES, alpha=T.CASE2_ALPHA)
    assert free.feasible and fixed.feasible and free.conditions == "vertices 1, 5, 9"
    assert free.J0 == pytest.approx(7.92e7, rel=0.02) and free.J0 < T.CASE2_J0
    assert fixed.a2 == pytest.approx(3.116e5, rel=0.02)
    assert fixed.J0 == pytest.approx(5.98e8, rel=0.02) and fixed.J0 > 4.5 * T.CASE2_J0
    # the a^2 the printed pair implies, (J0 - alpha) / int r'r = 6.62e4, is below what the vertices need
    assert (T.CASE2_J0 - T.CASE2_ALPHA) / E_355 < fixed.a2 / 4
    # a posteriori (numpy): the returned P satisfies x_bar0' P x_bar0 <= alpha and Phi_ii <= 0 at the vertices
    xb = np.concatenate([X0_351, XR0_351])
    assert xb @ fixed.P @ xb <= T.CASE2_ALPHA * (1 + 1e-6)
    Qb = np.kron(np.array([[1, -1], [-1, 1]]), T.CASE2_Q * np.eye(4))
    for k, i in enumerate(T.CASE2_RULES):
        Kb = np.hstack([T.CASE2_K1[k], T.CASE2_K2[k]])
        Acl = sl.block_diag(manipulator.A[i], AR_354) + np.vstack([manipulator.B[i], np.zeros((4, 2))]) @ Kb
        M = Acl.T @ fixed.P + fixed.P @ Acl + Qb + Kb.T @ (T.CASE2_R * np.eye(2)) @ Kb + fixed.P @ fixed.P / fixed.a2
        assert np.linalg.eigvalsh(M)[-1] <= 1e-6 * np.abs(M).max()
    low = guaranteed_cost_of_gains(*args, 91.9, rules=T.CASE2_RULES, alpha=T.CASE2_ALPHA)
    assert low.J0 == pytest.approx(2.87e7, rel=0.02) and low.J0 < T.CASE2_J0


# ------------------------------------------------- Theorem 3.4, Table 3.1
@pytest.mark.parametrize("q, r_w", [(1e5, 1.0), (5e4, 2.0)])
def test_table_3_1_gains_against_their_own_best_bound(q, r_w):
    """Table 3.1 prints gains and J0 but not P or a.  Independent: the best J0 that the printed gains
    certify under Thm 3.4 (K fixed, P, a, eps free) compared with the printed J0, and with our optimum."""
    m = get_model("cartpole_5rule")
    Kt, j0_printed = np.array(P352.TABLE31_K[(q, r_w)], float), P352.TABLE31_J0[(q, r_w)]
    K1 = np.stack([Kt[0:2, i][None] for i in range(5)])
    K2 = np.stack([Kt[2:4, i][None] for i in range(5)])
    E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
    x0, xr0 = np.array([math.pi / 3, 0.0]), np.zeros(2)
    b = guaranteed_cost_of_gains(m, K1, K2, q * np.eye(2), np.array([[r_w]]), AR_359, x0, xr0, E, robust=True)
    j0_fixed, status = b.J0, b.status
    ours = guaranteed_cost_tracking(m, q * np.eye(2), r_w, AR_359, x0, xr0, E)
    print(f"\nTable 3.1, Q = {q:g} I, R = {r_w:g}: printed J0 = {j0_printed:.4g}; best J0 of the printed gains = "
          f"{j0_fixed:.4g} ({status}); our optimum {ours.bound['value']:.4g}, K11 ours "
          f"{np.round(ours.gains['K1'][:, 0, 0], 1).tolist()} vs printed {Kt[0].tolist()}")
    assert ours.verified
    # the printed gains are near-optimal for Thm 3.4: their best bound is within 5 % of our optimum
    # (measured 5.32e7 vs 5.26e7 and 2.77e7 vs 2.75e7) ...
    assert ours.bound["value"] <= j0_fixed * (1 + 1e-3) and j0_fixed <= 1.05 * ours.bound["value"]
    # ... but the printed J0 is 24x the best bound its own gains admit: it does not follow from (3.44)-(3.47)
    assert j0_printed / j0_fixed > 20
    # the optimum is flat in K: our gains differ from the printed ones (K11 x0.17-0.60) at the same J0
    assert not np.allclose(ours.gains["K1"][:, 0, 0], Kt[0], rtol=0.1)


# ------------------------------------------------- Theorem 4.4, example (4.30), Table 4.1
def test_thm_4_4_min_gamma2_is_reproduced_with_the_thesis_rank_one_factor():
    """Sec. 4.5.1 (a1 = 0.001, a2 = 100, Q = 1): min gamma^2 = 0.087 printed.  With the thesis's printed
    norm-bounded factors of p. 75 (``d1_factor="thesis"``) Thm 4.4 gives 0.0896 (3 %); with the exact rank
    factorization of the d1-term 0.155.  The reading of the gain limit (4.78) is the printed LMI
    ||X_j||^2 < a2 (||X_j|| < a2, i.e. a2^2 in the LMI, gives 0.023 / 0.049)."""
    thesis, exact = D.lee4_fixed_min("thesis"), D.lee4_fixed_min()     # shared with the Ch. 4 files (cached)
    print(f"\nThm 4.4 min gamma^2: thesis factor {thesis.bound['value']:.4f}, exact factor {exact.bound['value']:.4f} "
          "(printed 0.087)")
    assert thesis.verified and exact.verified
    assert thesis.bound["value"] == pytest.approx(P4.MIN_LEVELS["fixed_gamma2"], rel=0.05)
    assert exact.bound["value"] == pytest.approx(0.1554, rel=0.01)


def test_table_4_1_fixed_lyapunov_gains_certify_0_1_only_with_the_thesis_factor():
    """Table 4.1's fixed-Lyapunov gains (designed at gamma^2 = 0.1): the best gamma^2 they certify under
    Thm 4.4 is 0.076 <= 0.1 with the thesis's factors, but 0.375 > 0.1 with the exact factorization --
    a second, independent sign that the thesis used its printed rank-one factor."""
    g_thesis, st1 = hinf_fixed_gain_min_gamma2(get_model("lee4_4rule", d1_factor="thesis"), K41_FLF)
    g_exact, st2 = hinf_fixed_gain_min_gamma2(get_model("lee4_4rule"), K41_FLF)
    print(f"\nTable 4.1 FLF gains: best gamma^2 {g_thesis:.4f} ({st1}) with the thesis factor, {g_exact:.4f} ({st2}) "
          "exact")
    assert g_thesis <= 0.1 and g_thesis == pytest.approx(0.0758, rel=0.02)
    assert g_exact > 0.3


# ------------------------------------------------- Theorem 4.6, pendulum (4.81), Table 4.2
AR_482, DR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]]), np.array([[0.0], [1.0]])


def test_thm_4_6_min_rho2_pendulum_4_81_not_reproduced_but_within_the_beta_sensitivity():
    """Sec. 4.5.2 (Q = 100 I, a1 = 0.001, a2 = 10): printed min rho^2 = 0.0326; ours 0.0286 (12 % lower).
    Readings tried without closing the gap: the relaxation (Tanaka-Wang 0.0295), D_r = I (101), the gain
    limit as ||X|| < a2 (0.0091), Q on e1 only (0.0273), beta = cos 88 deg (infeasible: the printed input
    uncertainty 8.9697 exceeds B_02).  The thesis does not define beta; min rho^2 moves from 0.019 to
    0.058 between beta = cos 70 and cos 80 deg, which brackets the printed value -- the gap is attributed
    to the undefined beta, not asserted away."""
    ours = D.pendulum_fixed_min()     # hinf_tracking(pendulum_2rule, AR_482, 100 I, Dr=DR_482, (0.001, 10)), cached
    lo = hinf_tracking(get_model("pendulum_2rule", beta_deg=70.0), AR_482, 100 * np.eye(2), Dr=DR_482,
                       gain_limits=(0.001, 10.0))
    hi = hinf_tracking(get_model("pendulum_2rule", beta_deg=80.0), AR_482, 100 * np.eye(2), Dr=DR_482,
                       gain_limits=(0.001, 10.0))
    print(f"\nThm 4.6 min rho^2: ours {ours.bound['value']:.4f} (printed 0.0326); beta 70 deg "
          f"{lo.bound['value']:.4f}, 80 deg {hi.bound['value']:.4f}")
    assert ours.verified and ours.bound["value"] == pytest.approx(0.0286, rel=0.02)
    assert lo.bound["value"] < P4.MIN_LEVELS["fixed_rho2"] < hi.bound["value"]


def test_table_4_2_fixed_lyapunov_gains_certify_0_05():
    """Table 4.2's fixed-Lyapunov gains (designed at rho^2 = 0.05) certify rho^2 <= 0.05 under Thm 4.6 with
    our model of (4.81) (fixed-gain analysis, no gain limits): the printed gains are consistent."""
    r2, status = hinf_tracking_fixed_gain_min_rho2(get_model("pendulum_2rule"), K42_FLF[:, :, :2], K42_FLF[:, :, 2:],
                                                   AR_482, DR_482, 100 * np.eye(2))
    print(f"\nTable 4.2 FLF gains: best rho^2 = {r2:.4g} ({status})")
    assert r2 <= 0.05


# ------------------------------------------------- seed 003
C_BAR = np.zeros((2, 8))
C_BAR[0, 0], C_BAR[0, 4], C_BAR[1, 2], C_BAR[1, 6] = 10, -10, 10, -10


def _rel(K, Ks):
    return float(np.linalg.norm(K - Ks) / np.linalg.norm(Ks))


def test_seed003_common_gain_24_within_9_percent(delay_design):
    """Seed 003 eq. (24) (one common gain, tau_bar = 30 ms, d2 = d3 = d4 = 0.1): the seed prints neither a
    gamma nor an objective ("the LMIs (19-21) are feasible to find a solution"), so its gain is one point of
    a feasible set; our min-gamma^2 design (gamma^2 = 45.769) is 8.7 % (Frobenius) from it."""
    K = np.concatenate([delay_design.gains["K1"], delay_design.gains["K2"]], axis=2)
    err = _rel(K[0], P003.K24)
    print(f"\nseed 003 K(24): ours gamma^2 = {delay_design.bound['value']:.4g}, relative distance {err:.3f}")
    assert delay_design.verified and np.allclose(K, K[0])
    assert err < 0.09


def test_seed003_pdc_gains_K1_to_K9(manipulator):
    """Seed 003 K_1..K_9 (9-rule PDC design, same parameters; back in the default run since the CVXOPT
    route ends at its singular-KKT iterate: 36 s on a loaded machine, was about 5 min): the min-gamma^2
    design is gamma^2 = 10.4584 (the optimum, asserted to 1e-4 as every fast path is).  The seed prints no
    gamma and no objective, so its gains are one feasible point, and the minimizing gains are not unique:
    two solver paths to the same gamma^2 (to 2e-6) stand 2.4-6.5 % (the path of commit 90cf35d) and
    2.4-9.3 % (today's: 0.024, 0.093, 0.048, 0.091, 0.032, 0.093, 0.048, 0.093, 0.034) from the printed
    K_j (Frobenius); asserted as the report's item 003-K1-K9 states it, within its tolerance 0.15."""
    from tsfuzzy.reproduction.items.seed003 import GAIN_TOL

    res = delay_hinf_tracking(manipulator, AR_354, C_BAR, 0.030, 0.1, 0.1, 0.1, gains="pdc")
    K = np.concatenate([res.gains["K1"], res.gains["K2"]], axis=2)
    err = np.array([_rel(K[j], P003.K_PDC[j]) for j in range(9)])
    print(f"\nseed 003 K_1..K_9: gamma^2 = {res.bound['value']:.6g}, relative distances {np.round(err, 3).tolist()}")
    assert res.verified and res.bound["value"] == pytest.approx(10.4584, rel=1e-4)
    assert GAIN_TOL == 0.15 and np.all(err < GAIN_TOL) and err[0] == pytest.approx(0.0244, abs=1e-3)
