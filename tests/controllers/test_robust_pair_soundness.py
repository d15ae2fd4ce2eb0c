"""Soundness of the pair conditions with norm-bounded uncertainty (thesis Thm 4.1 eq. 4.5-4.6,
Thm 2.1 eq. 2.46, and the theorems that reuse their S-procedure rows).

Model (4.2): [dA_i dB_i] = sum_l M_il Delta_il(t) [N_i1l N_i2l], |Delta_il| <= 1, PDC
u = sum_j mu_j K_j x.  In Y = P^-1, W_j = K_j Y coordinates the closed loop's Lyapunov derivative is
sum_ij mu_i mu_j [He(A_i Y + B_i W_j) + He(M_i Delta_i N_ij)], N_ij = N_i1 Y + N_i2 W_j, and each
term needs its own bound eps M_i M_i^T + N_ij^T N_ij / eps.  The printed pair condition sums
Phi_ij + Phi_ji entry-wise, so rows N_ij and N_ji share one block row (Schur complement
(N_ij + N_ji)^T (N_ij + N_ji) / (2 eps)); for rule-dependent uncertainty this is not sufficient.

Counter-example (found by a random search over 2-rule, 2-state models with N_2 = -N_1, rounded):
A_1 = A_2 = A, B_1 = b = -B_2, M_1 = M_2 = m, N_11 = n = -N_21, N_i2 = 0.  At mu = (1/2, 1/2)
B_mu = 0, so for *every* PDC law the frozen closed loop is A + (Delta_1 - Delta_2)/2 m n; with
Delta = (-1, +1) it is A - m n, eigenvalues 0.0659 +- 0.5128j: no PDC law stabilizes this model
for all admissible Delta, and no Lyapunov function can certify it.  Yet the printed form is feasible
(fixed gains K = (k, -k), and as a design: ``robust_stabilize(..., uncertainty_pairs="thesis")``
returns gains), because N_12 + N_21 = n Y - n Y = 0 removes the uncertainty from the pair
condition.  The sound form (rows stacked, the default) is infeasible, as it must be.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from tsfuzzy.controllers.lmi.core import InfeasibleDesign
from tsfuzzy.controllers.lmi.robust import robust_stability_of_gains, robust_stabilize
from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight
from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import NormBounded

RB = RuleBase((Premise("x1", 0, {"a": SectorWeight(-1.0, 1.0), "b": SectorWeight(-1.0, 1.0, complement=True)}),))

A_CEX = np.array([[-0.69, 0.68], [-0.32, -1.23]])
B_CEX = np.array([[-0.38], [0.73]])
K_CEX = np.array([[-0.13, -0.48]])
M_CEX = np.array([[1.39], [-2.54]])
N_CEX = np.array([[-0.80, 0.37]])


def _counter_model() -> TSModel:
    nb = NormBounded((np.stack([M_CEX, M_CEX]),), (np.stack([N_CEX, -N_CEX]),), (np.zeros((2, 1, 1)),))
    return TSModel(name="pair_cex", rule_base=RB, A=np.stack([A_CEX, A_CEX]), B=np.stack([B_CEX, -B_CEX]),
                   norm_bounded=nb)


def _rule_dependent_model() -> TSModel:
    """Open-loop unstable rule 1, rule-dependent M, N1, N2 (dA and dB): the sound form is feasible."""
    A = np.array([[[0.0, 1.0], [2.0, -1.0]], [[0.0, 1.0], [-1.0, 0.5]]])
    B = np.array([[[0.0], [1.0]], [[0.5], [1.0]]])
    M = np.array([[[0.0], [0.6]], [[0.4], [0.3]]])
    N1 = np.array([[[0.8, 0.0]], [[0.0, -0.9]]])
    N2 = np.array([[[0.3]], [[-0.5]]])
    return TSModel(name="pair_rd", rule_base=RB, A=A, B=B, norm_bounded=NormBounded((M,), (N1,), (N2,)))


def closed_loop(model: TSModel, K, mu, delta) -> np.ndarray:
    """Frozen closed loop sum_i mu_i (A_i + dA_i + (B_i + dB_i) K_mu), scalar Delta_il = delta[i, l]."""
    nb = model.norm_bounded
    Kmu = np.einsum("j,jmn->mn", mu, K)
    out = np.zeros((model.n_states, model.n_states))
    for i in range(model.n_rules):
        Ai, Bi = model.A[i].copy(), model.B[i].copy()
        for l in range(nb.n_terms):
            Ai = Ai + delta[i, l] * nb.M[l][i] @ nb.N1[l][i]
            Bi = Bi + delta[i, l] * nb.M[l][i] @ nb.N2[l][i]
        out += mu[i] * (Ai + Bi @ Kmu)
    return out


def worst_derivative(model: TSModel, K, P, alpha: float = 0.0, seed: int = 0):
    """max over mu in the simplex (r = 2) and Delta_il in [-1, 1] of lambda_max(He(P A_cl) + 2 alpha P)
    / lambda_max(P): grid of mu x Delta vertices, random points, then Nelder-Mead from the 5 best
    (mu_1 = (1 + tanh s)/2, Delta = tanh d).  Returns (value, mu, delta)."""
    r, L = model.n_rules, model.norm_bounded.n_terms
    assert r == 2
    scale = np.linalg.eigvalsh(P)[-1]

    def f(mu, d):
        A = closed_loop(model, K, mu, d)
        return np.linalg.eigvalsh(P @ A + A.T @ P + 2 * alpha * P)[-1] / scale

    def g(z):
        t = 0.5 * (1 + np.tanh(z[0]))
        return -f(np.array([t, 1 - t]), np.tanh(z[1:]).reshape(r, L))

    rng = np.random.default_rng(seed)
    starts = []
    for t in np.linspace(0, 1, 21):
        for v in np.array(np.meshgrid(*[[-1.0, 1.0]] * (r * L))).reshape(r * L, -1).T:
            starts.append((f(np.array([t, 1 - t]), v.reshape(r, L)), t, v))
    for _ in range(200):
        t, v = rng.uniform(), rng.uniform(-1, 1, r * L)
        starts.append((f(np.array([t, 1 - t]), v.reshape(r, L)), t, v))
    starts.sort(key=lambda s: -s[0])
    best = starts[0]
    for val, t, v in starts[:5]:
        z0 = np.concatenate([[np.arctanh(np.clip(2 * t - 1, -0.999, 0.999))], np.arctanh(np.clip(v, -0.999, 0.999))])
        res = minimize(g, z0, method="Nelder-Mead", options={"xatol": 1e-6, "fatol": 1e-10, "maxiter": 2000})
        if -res.fun > best[0]:
            tt = 0.5 * (1 + np.tanh(res.x[0]))
            best = (-res.fun, tt, np.tanh(res.x[1:]))
    val, t, v = best
    return val, np.array([t, 1 - t]), np.asarray(v).reshape(r, L)


def test_counter_example_frozen_loop_is_unstable_for_every_pdc_law():
    model = _counter_model()
    rng = np.random.default_rng(1)
    for K in [np.stack([K_CEX, -K_CEX]), rng.normal(size=(2, 1, 2)) * 10]:
        Acl = closed_loop(model, K, np.array([0.5, 0.5]), np.array([[-1.0], [1.0]]))
        np.testing.assert_allclose(Acl, A_CEX - M_CEX @ N_CEX, atol=1e-12)   # B_mu = 0 at mu = (1/2, 1/2)
    ev = np.linalg.eigvals(A_CEX - M_CEX @ N_CEX)
    assert ev.real.max() == pytest.approx(0.0659, abs=5e-5)
    assert abs(ev.imag).max() == pytest.approx(0.51276, abs=5e-5)
    # every rule alone is robustly stable (its own Delta at the vertices): only the mixture fails
    for i, s in ((0, 1.0), (1, -1.0)):
        for d in np.linspace(-1.0, 1.0, 41):
            Ai = A_CEX + s * B_CEX @ (s * K_CEX) + s * d * M_CEX @ N_CEX
            assert np.linalg.eigvals(Ai).real.max() < -0.08


def _summed_pair_matrix(model, K, Y, e, i, j):
    """Printed (4.6) Tanaka-Wang pair Phi_ij + Phi_ji in numpy (one shared row)."""
    nb = model.norm_bounded
    H = np.zeros((2, 2))
    row = np.zeros((1, 2))
    for a, b in ((i, j), (j, i)):
        G = (model.A[a] + model.B[a] @ K[b]) @ Y
        H += G + G.T + e * nb.M[0][a] @ nb.M[0][a].T
        row += (nb.N1[0][a] + nb.N2[0][a] @ K[b]) @ Y
    return np.block([[H, row.T], [row, -2 * e * np.eye(1)]])


def test_printed_pair_form_certifies_the_counter_example_and_the_sound_form_refuses_it():
    model = _counter_model()
    K = np.stack([K_CEX, -K_CEX])
    sol = robust_stability_of_gains(model, K, uncertainty_pairs="thesis")
    Y, e = sol["Y"], float(sol["eps_1"])
    # the printed LMIs really hold at the returned point (numpy, independent of the engine's report)
    assert np.linalg.eigvalsh(_summed_pair_matrix(model, K, Y, e, 0, 1))[-1] < 0
    for i in range(2):
        G = (model.A[i] + model.B[i] @ K[i]) @ Y
        Nii = (model.norm_bounded.N1[0][i]) @ Y
        Phi = np.block([[G + G.T + e * M_CEX @ M_CEX.T, Nii.T], [Nii, -e * np.eye(1)]])
        assert np.linalg.eigvalsh(Phi)[-1] < 0
    # ... but its Lyapunov function increases at a frozen point: the Delta search finds it
    P = np.linalg.inv(Y)
    worst, mu, delta = worst_derivative(model, K, P)
    assert worst > 0.05
    assert mu[0] == pytest.approx(0.5, abs=0.1)
    Acl = closed_loop(model, K, np.array([0.5, 0.5]), np.array([[-1.0], [1.0]]))
    lam, V = np.linalg.eigh(P @ Acl + Acl.T @ P)
    x = V[:, -1]
    assert x @ (P @ Acl + Acl.T @ P) @ x > 0           # d/dt x'Px > 0 at this x
    with pytest.raises(InfeasibleDesign, match="pair condition"):
        robust_stability_of_gains(model, K)               # sound (default)


@pytest.mark.parametrize("epsilon", ["shared", "per_rule"])
def test_printed_form_designs_gains_for_the_unstabilizable_model_sound_form_is_infeasible(epsilon):
    model = _counter_model()
    d = robust_stabilize(model, epsilon=epsilon, uncertainty_pairs="thesis")
    assert d.params["uncertainty_pairs"] == "thesis" and "printed pair form" in d.theorem
    K, P = d.gains["K"], d.lyapunov["P"]
    worst, mu, _ = worst_derivative(model, K, P)
    assert worst > 0.0   # the "certified" P fails; and the loop itself is unstable at mu = (1/2, 1/2)
    Acl = closed_loop(model, K, np.array([0.5, 0.5]), np.array([[-1.0], [1.0]]))
    assert np.linalg.eigvals(Acl).real.max() == pytest.approx(0.0659, abs=5e-5)
    with pytest.raises(InfeasibleDesign):
        robust_stabilize(model, epsilon=epsilon)


@pytest.mark.parametrize("relaxation", ["tuan", "tanaka_wang", "liu_zhang"])
def test_sound_design_survives_the_delta_search(relaxation):
    model = _rule_dependent_model()
    d = robust_stabilize(model, relaxation=relaxation)
    assert d.params["uncertainty_pairs"] == "sound"
    K, P = d.gains["K"], d.lyapunov["P"]
    alpha = d.bound["value"]
    worst, mu, delta = worst_derivative(model, K, P, alpha=alpha)
    assert worst < 0, (worst, mu, delta)
    # the sound form is at least as conservative as the printed one (its pair rows bound more)
    thesis = robust_stabilize(model, relaxation=relaxation, uncertainty_pairs="thesis")
    assert d.bound["gain_bound"] >= thesis.bound["gain_bound"] - 1e-6


def test_rule_independent_uncertainty_keeps_the_printed_form():
    """M, N1, N2 equal in every rule: sum_i mu_i M Delta_i N(mu) = M Delta_bar N(mu) with ||Delta_bar|| <= 1,
    so the summed rows are exact and both forms are the same LMIs (same optimum)."""
    base = _rule_dependent_model()
    nb = base.norm_bounded
    same = NormBounded((np.stack([nb.M[0][0]] * 2),), (np.stack([nb.N1[0][0]] * 2),), (np.stack([nb.N2[0][0]] * 2),))
    model = TSModel(name="pair_common", rule_base=RB, A=base.A, B=base.B, norm_bounded=same)
    a = robust_stabilize(model)
    b = robust_stabilize(model, uncertainty_pairs="thesis")
    assert a.bound["gain_bound"] == pytest.approx(b.bound["gain_bound"], rel=1e-7)


def test_uncertainty_pairs_bad_value():
    with pytest.raises(ValueError, match="uncertainty_pairs"):
        robust_stabilize(_counter_model(), uncertainty_pairs="printed")
    with pytest.raises(ValueError, match="uncertainty_pairs"):
        robust_stability_of_gains(_counter_model(), np.stack([K_CEX, -K_CEX]), uncertainty_pairs="x")


def _transposed_model():
    """The counter-example transposed (A^T, B'_i = +-k^T, gains +-b^T, M'_i = N_i^T, N'_i = M_i^T): the
    closed loops are the transposes (same eigenvalues), the sign is now in M'_2 = -n^T, and the
    P-coordinate analysis rows M_i'^T P (eq. A.13-A.14) of (1, 2) and (2, 1) cancel when summed; its
    printed P-form is the printed Y-form of the original with P = Y."""
    nb = NormBounded((np.stack([N_CEX.T, -N_CEX.T]),), (np.stack([M_CEX.T, M_CEX.T]),), (np.zeros((2, 1, 1)),))
    model = TSModel(name="pair_cex_t", rule_base=RB, A=np.stack([A_CEX.T, A_CEX.T]), B=np.stack([K_CEX.T, -K_CEX.T]),
                    norm_bounded=nb)
    return model, np.stack([B_CEX.T, -B_CEX.T])


def test_fixed_gain_analysis_in_p_coordinates_is_sound_too():
    from tsfuzzy.controllers.lmi.analysis import analyze_quadratic
    from tsfuzzy.controllers.lmi.blocks import UncertainPhi
    from tsfuzzy.controllers.lmi.core import LMIProblem, he
    from tsfuzzy.controllers.lmi.relax import add_double_sum

    model, K = _transposed_model()
    Acl = closed_loop(model, K, np.array([0.5, 0.5]), np.array([[-1.0], [1.0]]))
    assert np.linalg.eigvals(Acl).real.max() == pytest.approx(0.0659, abs=5e-5)   # same loop as before

    def printed(uncertainty_pairs):
        prob = LMIProblem("P-form analysis", scale=2.0, margin=1e-7)
        P = prob.sym("P", 2)
        prob.lmi("P >= I", "P", P - np.eye(2), sense=">=")
        e = prob.scalar("eps")
        prob.lmi("eps > 0", "eps", [[e]], sense=">")
        nb = model.norm_bounded

        def phi(i, j):
            Nij = nb.N1[0][i] + nb.N2[0][i] @ K[j]
            F = he((model.A[i] + model.B[i] @ K[j]).T @ P) + e * (Nij.T @ Nij)
            return UncertainPhi([[F]], [(None, nb.M[0][i].T @ P, e, 1)])

        add_double_sum(prob, 2, phi, relaxation="tanaka_wang", uncertainty_pairs=uncertainty_pairs)
        return prob.solve("auto")

    sol = printed("thesis")                      # rows (M_1 + M_2)^T P = 0: certified
    worst, _, _ = worst_derivative(model, K, sol["P"])
    assert worst > 0.05
    with pytest.raises(InfeasibleDesign):
        printed("sound")
    with pytest.raises(InfeasibleDesign):
        analyze_quadratic(model, K)              # the library's analysis (robust by default)


def test_library_model_sound_form_costs_little():
    """lee4_4rule (rule-dependent uncertainty, 4 rules, Thm 4.1 with the default decay rate): the sound
    pair rows raise the minimum gain bound by 0.025 % (measured 1197.03 sound vs 1196.73 printed)."""
    from tsfuzzy.models.library import get_model

    m = get_model("lee4_4rule")
    sound = robust_stabilize(m)
    printed = robust_stabilize(m, uncertainty_pairs="thesis")
    assert printed.bound["gain_bound"] == pytest.approx(1196.73, rel=2e-4)
    assert sound.bound["gain_bound"] == pytest.approx(1197.03, rel=2e-4)
    assert sound.bound["gain_bound"] > printed.bound["gain_bound"]


def test_hinf_and_guaranteed_cost_take_the_pair_form_as_a_keyword():
    """Thm 4.4 on eq. (4.30) (gain limits 0.001/100): the printed pair form can only certify a level
    at or below the sound form's (it is the weaker condition); both verify, the choice is recorded
    in params and in the theorem's name, and a bad value is a ValueError."""
    from tsfuzzy.controllers.lmi import hinf_stabilize
    from tsfuzzy.models.library import get_model

    m = get_model("lee4_4rule")
    sound = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0))
    printed = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0), uncertainty_pairs="thesis")
    assert sound.verified and printed.verified
    assert sound.params["uncertainty_pairs"] == "sound" and printed.params["uncertainty_pairs"] == "thesis"
    assert "printed pair form" in printed.theorem and "printed pair form" not in sound.theorem
    assert printed.bound["value"] <= sound.bound["value"] * (1 + 1e-4)
    assert sound.bound["value"] == pytest.approx(0.1555, rel=2e-3)
    with pytest.raises(ValueError, match="uncertainty_pairs"):
        hinf_stabilize(m, 1.0, uncertainty_pairs="summed")
