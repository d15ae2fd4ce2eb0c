"""Theorem 4.4 with the output channel of thesis eq. (1.1)/(2.4) (``hinf_stabilize`` on a model with Du, Dw and
output uncertainty [dC dDu dDw] = M_y F_y N_y; derived in controllers/lmi/hinf.py, the thesis prints no theorem
with these terms), against answers computed here:

* zero output channel: exactly Thm 4.4's gamma;
* scalar closed forms of the L2 gain under output uncertainty;
* the feed-through Du alone: the state-feedback H-infinity Riccati equation (scipy);
* a 2-rule model with state and output uncertainty: the closed-loop H-infinity norm (Hamiltonian bisection,
  with feed-through) of frozen systems with sampled admissible Delta (||F|| <= 1, sign vertices, rank-one and
  orthogonal matrix F) stays below the certified gamma, which grows with the uncertainty; a design that ignores
  the output uncertainty is exceeded.
"""
import itertools

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.optimize import minimize_scalar

from tsfuzzy.controllers.lmi import InfeasibleDesign, hinf_stabilize
from tsfuzzy.controllers.lmi.observer import observer_gains
from tsfuzzy.controllers.lmi.parametric.conditions import plf_system
from tsfuzzy.models.fuzzy import RuleBase
from tsfuzzy.models.identify import uniform_premise
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import ChannelNormBounded, NormBounded, Parametric

#: the engine's optimum is a strict-LMI point: the strictness margin (1e-6 of the problem scale) and CVXOPT's
#: gap put it above the infimum by a few 1e-6 for these gamma ~ 1 (observed <= 3e-6; the margin is absolute, so
#: a gamma^2 of 0.016 was 1e-4 high)
REL = 1e-4


def sigma_max(A, B, C, D, ws):
    """Largest singular value of G(jw) = C (jwI - A)^-1 B + D at the frequencies ws (vectorized)."""
    n = A.shape[0]
    ws = np.asarray(ws, dtype=float)
    G = C @ np.linalg.solve(1j * ws[:, None, None] * np.eye(n) - A, np.broadcast_to(B, (len(ws),) + B.shape))
    return np.linalg.svd(G + D, compute_uv=False)[:, 0]


def hinf_norm(A, B, C, D, rtol=1e-8):
    """||C (sI - A)^-1 B + D||_inf (A Hurwitz) by bisection on gamma: gamma is a singular value of G(jw) iff jw
    is an eigenvalue of the Hamiltonian [[A - B R^-1 D'C, -g B R^-1 B'], [g C' S^-1 C, -A' + C'D R^-1 B']],
    R = D'D - g^2 I, S = DD' - g^2 I (Boyd, Balakrishnan & Kabamba 1989); the start is a frequency sweep."""
    assert np.all(np.linalg.eigvals(A).real < 0)
    ws = np.concatenate([[0.0], np.logspace(-2, 2, 25)])
    lo = max(np.linalg.norm(D, 2), float(np.max(sigma_max(A, B, C, D, ws))))

    def crosses(g):
        R = D.T @ D - g * g * np.eye(D.shape[1])
        S = D @ D.T - g * g * np.eye(D.shape[0])
        BR = B @ np.linalg.inv(R)
        H = np.block([[A - BR @ D.T @ C, -g * BR @ B.T], [g * C.T @ np.linalg.solve(S, C), -A.T + C.T @ D @ BR.T]])
        ev = np.linalg.eigvals(H)
        return bool(np.any(np.abs(ev.real) < 1e-8 * (1.0 + np.abs(ev))))

    hi = lo * (1 + 1e-7) + 1e-12
    while crosses(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if crosses(mid) else (lo, mid)
    return hi


def scalar_channel(M, N3) -> ChannelNormBounded:
    """One scalar term on a 1-state, 1-input, 1-disturbance, 1-output model: M_y = [m], N_y = N3 (1, 3)."""
    return ChannelNormBounded((np.full((1, 1, 1), M),), (np.asarray(N3, dtype=float).reshape(1, 1, 3),), (1, 1, 1))


# ----------------------------------------------------------------------------- (a) zero output channel
def test_zero_output_channel_gives_theorem_4_4():
    """lee4 (the README's gain-limited Thm 4.4 case, gamma^2 0.15555): Du = Dw = 0 builds the same LMIs (same
    gamma^2 to 1e-9); an output uncertainty with M_y = N_y = 0 adds a free eps_y and the same optimum to 1e-6."""
    m = get_model("lee4_4rule")
    r, q, n, mu, nw = m.n_rules, m.C.shape[1], m.n_states, m.n_inputs, m.n_disturbances
    gl = (0.001, 100)
    g0 = hinf_stabilize(m, gain_limits=gl)
    zeros = m.with_(Du=np.zeros((r, q, mu)), Dw=np.zeros((r, q, nw)))
    g1 = hinf_stabilize(zeros, gain_limits=gl)
    nothing = ChannelNormBounded((np.zeros((r, q, 1)),), (np.zeros((r, 1, n + mu + nw)),), (n, mu, nw))
    g2 = hinf_stabilize(zeros.with_(output_uncertainty=nothing), gain_limits=gl)
    assert g0.theorem == "Theorem 4.4 (eq. 4.34-4.35)"
    assert g1.theorem == g2.theorem == "Theorem 4.4 (eq. 4.34-4.35) with the output channel of eq. 1.1/2.4"
    assert g1.bound["value"] == pytest.approx(g0.bound["value"], rel=1e-9)
    assert g2.bound["value"] == pytest.approx(g0.bound["value"], rel=1e-6)
    assert g2.verified and g2.lyapunov["eps_y"].shape == (1,)
    assert g0.bound["value"] == pytest.approx(0.15555, rel=1e-4)


# ----------------------------------------------------------------------------- (c) scalar closed forms
@pytest.mark.parametrize("a, d, c, delta", [(-1.0, 1.0, 1.0, 0.5), (-1.0, 1.5, -0.3, 0.2), (-0.5, 2.0, 0.0, 1.0)])
def test_uncertain_output_matrix_closed_form(a, d, c, delta):
    """x' = a x + d w (a < 0, no input acting: b = 0), y = (c + delta f) x, |f| <= 1: the L2 gain is
    max |c + delta f| |d| / |a| = (|c| + delta) |d| / |a| (a constant f = sign(c) reaches it; a time-varying
    f cannot exceed it).  The LMI reaches it exactly: after the Schur complements it reads
    2a + Y (c^2/(1 - t) + delta^2/t) + d^2/(gamma^2 Y) < 0, t = eps m^2, minimal at t = delta/(|c| + delta)."""
    s = np.sqrt(delta)
    m = TSModel.linear([[a]], [[0.0]], C=[[c]], D=[[d]], output_uncertainty=scalar_channel(s, [s, 0.0, 0.0]))
    res = hinf_stabilize(m)
    assert res.verified
    assert res.bound["value"] ** 0.5 == pytest.approx((abs(c) + delta) * abs(d) / abs(a), rel=REL)


@pytest.mark.parametrize("dw, delta", [(0.3, 0.2), (1.0, 0.5), (-0.4, 0.1)])
def test_uncertain_disturbance_feedthrough_closed_form(dw, delta):
    """y = (Dw + delta f) w (C = 0): the L2 gain is |Dw| + delta.  With eps m^2 = t the LMI needs
    gamma^2 > delta^2/t + Dw^2/(1 - t), whose minimum over t is (|Dw| + delta)^2."""
    s = np.sqrt(delta)
    m = TSModel.linear([[-1.0]], [[0.0]], C=[[0.0]], D=[[0.0]], Dw=[[dw]],
                       output_uncertainty=scalar_channel(s, [0.0, 0.0, s]))
    assert hinf_stabilize(m).bound["value"] ** 0.5 == pytest.approx(abs(dw) + delta, rel=REL)


def riccati_gamma2(A, B, Bw, C1, rho, rtol=1e-7):
    """Least gamma^2 with a stabilizing X >= 0 of A'X + XA + X (Bw Bw'/g - B B'/rho^2) X + C1'C1 = 0: the
    state-feedback H-infinity level of z = [C1 x; rho u] (Doyle, Glover, Khargonekar & Francis 1989)."""
    n = A.shape[0]

    def ok(g):
        H = np.block([[A, Bw @ Bw.T / g - B @ B.T / rho ** 2], [-C1.T @ C1, -A.T]])
        ev = np.linalg.eigvals(H)
        if np.any(np.abs(ev.real) < 1e-10 * np.abs(ev).max()):
            return False
        _, Z, sdim = sl.schur(H, sort="lhp")
        X = np.linalg.solve(Z[:n, :n].T, Z[n:, :n].T).T
        return sdim == n and np.linalg.eigvalsh(0.5 * (X + X.T))[0] > -1e-9

    lo, hi = 1e-6, 1.0
    while not ok(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


def test_input_feedthrough_matches_the_riccati_level():
    """Du alone (nominal): z = [C1 x; rho u] penalizes the input, so the levels Thm 4.4 with the feed-through
    certifies are those above the state-feedback H-infinity Riccati level (1.71543 here): 2 % above it is
    feasible, 2 % below it is proved infeasible.  (The minimum itself is approached with unbounded gains --
    ||K|| ~ 7e5 at the optimum -- so its last digits are the solver's; the levels are not.)"""
    A = np.array([[0.0, 1.0], [2.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    Bw = np.array([[1.0], [0.5]])
    C1 = np.array([[1.0, 0.0]])
    rho = 0.5
    m = TSModel.linear(A, B, C=np.vstack([C1, [[0.0, 0.0]]]), D=Bw, Du=[[0.0], [rho]])
    g2 = riccati_gamma2(A, B, Bw, C1, rho)
    assert g2 == pytest.approx(1.71543, rel=1e-5)
    assert hinf_stabilize(m, gamma2=1.02 * g2).verified
    with pytest.raises(InfeasibleDesign):
        hinf_stabilize(m, gamma2=0.98 * g2)
    assert hinf_stabilize(m).bound["value"] == pytest.approx(g2, rel=1e-3)


# ----------------------------------------------------------------------------- (b) sampled uncertainty
RB = RuleBase((uniform_premise("x1", 0, -1.0, 1.0, 2),))
A2 = np.array([[[0.0, 1.0], [1.0, -0.5]], [[0.0, 1.0], [-0.5, -0.5]]])
B2 = np.array([[[0.0], [1.0]], [[0.0], [0.8]]])
D2 = np.array([[[1.0], [0.0]]] * 2)
C2 = np.array([[[1.0, 0.0], [0.0, 0.5]]] * 2)
DU2 = np.array([[[0.0], [0.3]]] * 2)
DW2 = np.array([[[0.2], [0.0]]] * 2)
GAIN_LIMITS = (0.1, 1.0)     # Remark 4.1: ||K_j|| < 10 (the minimum of this problem needs unbounded gains:
                             # ||K|| 2.5e6 without the limits)


def sampled_model(size: float) -> TSModel:
    """2 rules, state uncertainty |da21| <= 0.2 / 0.1 (rule-dependent), and output uncertainty of ``size``:
    a scalar rule-dependent dC11 (0.3 / 0.2 size) and a 2 x 2 full block
    [dC dDu dDw] = 0.3 size F [[0, 1, 0, 0], [0, 0, 1, 1]] (||F|| <= 1, the same M_y, N_y in both rules)."""
    nb = NormBounded.from_interval_bounds(np.array([[[0, 0], [0.2, 0]], [[0, 0], [0.1, 0]]]), np.zeros((2, 2, 1)))
    if size == 0:
        return TSModel(name="sampled", rule_base=RB, A=A2, B=B2, D=D2, C=C2, Du=DU2, Dw=DW2, norm_bounded=nb)
    s = np.sqrt(size)
    M1 = np.zeros((2, 2, 1))
    M1[:, 0, 0] = s * np.sqrt([0.3, 0.2])
    N1 = np.zeros((2, 1, 4))
    N1[:, 0, 0] = s * np.sqrt([0.3, 0.2])
    M2 = np.repeat((s * np.sqrt(0.3) * np.eye(2))[None], 2, axis=0)
    N2 = np.repeat((s * np.sqrt(0.3) * np.array([[0, 1, 0, 0], [0, 0, 1, 1.0]]))[None], 2, axis=0)
    ou = ChannelNormBounded((M1, M2), (N1, N2), (2, 1, 1))
    return TSModel(name="sampled", rule_base=RB, A=A2, B=B2, D=D2, C=C2, Du=DU2, Dw=DW2, norm_bounded=nb,
                   output_uncertainty=ou)


def admissible_deltas(rng, k_random: int):
    """Per rule (F_x scalar, F_y1 scalar, F_y2 2 x 2), all with norm <= 1: every sign vertex of the scalars with
    F_y2 = +-I, the two rank-one F_y2 = +-u v' along the N_y2 directions, and random rank-one and orthogonal F_y2."""
    mats = [np.eye(2), -np.eye(2), np.array([[1.0, 0.0], [0.0, -1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]])]
    u1 = np.array([1.0, 0.0])
    mats += [np.outer(u1, v) for v in (np.array([0.0, 1.0]), np.array([0.0, -1.0]))]
    out = []
    for sx in itertools.product([-1.0, 1.0], repeat=4):
        for F in mats[:2]:
            out.append([(sx[0], sx[1], F), (sx[2], sx[3], F)])
    for _ in range(k_random):
        rules = []
        for _ in range(2):
            a, b = rng.normal(size=2), rng.normal(size=2)
            F = np.outer(a / np.linalg.norm(a), b / np.linalg.norm(b)) if rng.random() < 0.5 else \
                np.linalg.qr(rng.normal(size=(2, 2)))[0]
            f1 = rng.uniform(-1, 1) if rng.random() < 0.3 else rng.choice([-1.0, 1.0])
            rules.append((rng.choice([-1.0, 1.0]), f1, F))
        out.append(rules)
    for F in mats[2:]:
        out.append([(1.0, 1.0, F), (1.0, 1.0, F)])
    return out


def frozen_norm(m: TSModel, K, mu, delta) -> float:
    """H-infinity norm w -> y of the frozen closed loop at memberships mu with constant Delta per rule."""
    dA = [m.norm_bounded.delta_matrices([fx])[0][i] for i, (fx, _, _) in enumerate(delta)]
    dC, dDu, dDw = [], [], []
    for i, (_, f1, F2) in enumerate(delta):
        if m.output_uncertainty is None:
            dC.append(0.0), dDu.append(0.0), dDw.append(0.0)
            continue
        c, du, dw = m.output_uncertainty.delta_matrices([f1, F2])
        dC.append(c[i]), dDu.append(du[i]), dDw.append(dw[i])
    Acl = sum(mu[i] * mu[j] * (m.A[i] + dA[i] + m.B[i] @ K[j]) for i in range(2) for j in range(2))
    Ccl = sum(mu[i] * mu[j] * (m.C[i] + dC[i] + (m.Du[i] + dDu[i]) @ K[j]) for i in range(2) for j in range(2))
    Bcl = sum(mu[i] * m.D[i] for i in range(2))
    Dcl = sum(mu[i] * (m.Dw[i] + dDw[i]) for i in range(2))
    return hinf_norm(Acl, Bcl, Ccl, Dcl)


def worst_sampled(m: TSModel, K, deltas) -> float:
    return max(frozen_norm(m, K, np.array([t, 1 - t]), d) for t in (0.0, 0.5, 1.0) for d in deltas)


def test_sampled_uncertain_systems_stay_below_the_certified_gamma():
    rng = np.random.default_rng(7)
    deltas = admissible_deltas(rng, 12)
    gammas, worst = [], []
    for size in (0.0, 0.5, 1.0):
        m = sampled_model(size)
        d = hinf_stabilize(m, gain_limits=GAIN_LIMITS)
        g = d.bound["value"] ** 0.5
        w = worst_sampled(m, d.gains["K"], deltas)
        assert d.verified and w <= g * (1 + 1e-6), (size, w, g)
        gammas.append(g)
        worst.append(w)
        if size == 1.0:   # the design that ignores dC, dDu, dDw certifies less than the uncertain loop reaches
            d0 = hinf_stabilize(m.with_(output_uncertainty=None), gain_limits=GAIN_LIMITS)
            g0 = d0.bound["value"] ** 0.5
            assert worst_sampled(m, d0.gains["K"], deltas) > g0 * 1.15
    assert gammas[0] < gammas[1] < gammas[2] and worst[0] < worst[1] < worst[2]
    assert gammas[2] > 1.4 * gammas[0]
    # the samples come near the certificate (not a vacuous check): within 20 % (measured 0.96, 0.90, 0.87 -- the
    # rest is the conservatism of one common P and of the S-procedure against constant Delta)
    assert min(w / g for w, g in zip(worst, gammas)) > 0.8


def test_printed_pair_form_is_weaker_than_the_sound_one():
    """``uncertainty_pairs="thesis"`` sums the S-procedure rows of (i, j) and (j, i), output rows included
    (rows wider than the first block column): a relaxation of the sound form, so its gamma is not larger."""
    m = sampled_model(1.0)
    sound = hinf_stabilize(m, gain_limits=GAIN_LIMITS)
    printed = hinf_stabilize(m, gain_limits=GAIN_LIMITS, uncertainty_pairs="thesis")
    assert printed.theorem.endswith("printed pair form") and printed.verified
    assert printed.bound["value"] <= sound.bound["value"] * (1 + 1e-6)


def test_robust_flag_and_refusals():
    """robust=False keeps the feed-through and drops both uncertainties (the nominal design); robust=True with
    output uncertainty only is the robust form; a theorem that reads y = C x refuses the output channel."""
    m = sampled_model(1.0)
    nominal = hinf_stabilize(m, gain_limits=GAIN_LIMITS, robust=False)
    plain = hinf_stabilize(m.with_(norm_bounded=None, output_uncertainty=None), gain_limits=GAIN_LIMITS)
    assert nominal.bound["value"] == pytest.approx(plain.bound["value"], rel=1e-9)
    only_y = m.with_(norm_bounded=None)
    d = hinf_stabilize(only_y, gain_limits=GAIN_LIMITS, robust=True)
    assert d.lyapunov["eps"].size == 0 and d.lyapunov["eps_y"].shape == (2,)
    assert d.bound["value"] > nominal.bound["value"]
    with pytest.raises(ValueError, match="no uncertainty"):
        hinf_stabilize(only_y.with_(output_uncertainty=None), robust=True)
    with pytest.raises(ValueError, match=r"output channel beyond y = C_i x \(Du, Dw, output_uncertainty\)"):
        observer_gains(m, None)
    par = Parametric(np.zeros((1, 2, 2, 2)), np.zeros((1, 2, 2, 1)), [[-1.0, 1.0]], [[-1.0, 1.0]])
    with pytest.raises(ValueError, match=r"Theorem 4.5 \(PLF H-infinity\): .* beyond y = C_i x \(Du, Dw"):
        plf_system(m.with_(parametric=par), "hinf")
    plf_system(m.with_(parametric=par, Du=None, Dw=None, output_uncertainty=None), "hinf")   # y = C x: accepted


def test_the_norm_helper_against_a_dense_sweep_and_a_closed_form():
    """The independent H-infinity norm (with feed-through) above: the peak of a 20001-point sweep refined by a
    bounded scalar search, to 1e-7, on a lightly damped system; x' = -2x + 0.5w, y = 0.5x + 0.3w: 0.5 * 0.5/2 + 0.3."""
    A = np.array([[0.0, 1.0], [-4.0, -0.2]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0], [0.3, 0.1]])
    D = np.array([[0.1], [0.0]])
    ws = np.linspace(0, 10, 20001)
    k = int(np.argmax(sigma_max(A, B, C, D, ws)))
    peak = -minimize_scalar(lambda w: -sigma_max(A, B, C, D, [w])[0], bounds=(ws[k - 1], ws[k + 1]),
                            method="bounded", options={"xatol": 1e-10}).fun
    h = hinf_norm(A, B, C, D)
    assert peak * (1 - 1e-9) <= h <= peak * (1 + 1e-7)
    assert hinf_norm(np.array([[-2.0]]), np.array([[0.5]]), np.array([[0.5]]), np.array([[0.3]])) == \
        pytest.approx(0.425, rel=1e-7)


# ----------------------------------------------------------------------------- (d) dB_w: the state channel
def scalar_state_channel(M, N3) -> ChannelNormBounded:
    """One scalar term [dA dB dB_w] = m f N on a 1-state, 1-input, 1-disturbance model."""
    return ChannelNormBounded((np.full((1, 1, 1), M),), (np.asarray(N3, dtype=float).reshape(1, 1, 3),), (1, 1, 1))


@pytest.mark.parametrize("a, d, c, delta", [(-1.0, 1.0, 1.0, 0.5), (-2.0, 0.5, 1.5, 0.3)])
def test_uncertain_disturbance_matrix_closed_form(a, d, c, delta):
    """x' = a x + (d + delta f) w, y = c x, |f| <= 1 (b = 0): the L2 gain is |c| (|d| + delta) / |a| (1.5 and 0.6),
    which the eps_s row of dB_w reaches; with dA = delta f instead it is |c| |d| / (|a| - delta) (2.0, 0.44118);
    with dB_w and dC = 0.2 f_y together (|c| + 0.2) (|d| + delta) / |a| (1.8, 0.68)."""
    s, s2 = np.sqrt(delta), np.sqrt(0.2)
    m = TSModel.linear([[a]], [[0.0]], C=[[c]], D=[[d]], state_channel_uncertainty=scalar_state_channel(s, [0, 0, s]))
    res = hinf_stabilize(m)
    assert res.verified and res.theorem == "Theorem 4.4 (eq. 4.34-4.35) with the dB_w channel of eq. 1.1/2.4"
    assert res.lyapunov["eps_s"].shape == (1,) and res.lyapunov["eps"].size == 0
    assert res.bound["value"] ** 0.5 == pytest.approx(abs(c) * (abs(d) + delta) / abs(a), rel=REL)
    dA = m.with_(state_channel_uncertainty=scalar_state_channel(s, [s, 0, 0]))
    assert hinf_stabilize(dA).bound["value"] ** 0.5 == pytest.approx(abs(c) * abs(d) / (abs(a) - delta), rel=REL)
    both = m.with_(output_uncertainty=scalar_channel(s2, [s2, 0, 0]))
    res = hinf_stabilize(both)
    assert res.theorem.endswith("with the output channel of eq. 1.1/2.4 and the dB_w channel of eq. 1.1/2.4")
    assert res.bound["value"] ** 0.5 == pytest.approx((abs(c) + 0.2) * (abs(d) + delta) / abs(a), rel=REL)


def state_channel_model(size: float) -> TSModel:
    """``sampled_model(1.0)`` plus [dA dB dB_w] = M_s F_s N_s: a rule-dependent scalar dB_w[0] (0.4 / 0.2 size)
    and a rule-independent 1 x 2 row dB[1] + dB_w[1] = 0.3 size f [0, 0, 1, 1] (input and disturbance gain)."""
    m = sampled_model(1.0)
    M1 = np.zeros((2, 2, 1))
    M1[:, 0, 0] = np.sqrt(size * np.array([0.4, 0.2]))
    N1 = np.zeros((2, 1, 4))
    N1[:, 0, 3] = M1[:, 0, 0]
    M2 = np.zeros((2, 2, 1))
    M2[:, 1, 0] = np.sqrt(0.3 * size)
    N2 = np.zeros((2, 1, 4))
    N2[:, 0, 2:] = np.sqrt(0.3 * size)
    return m.with_(state_channel_uncertainty=ChannelNormBounded((M1, M2), (N1, N2), (2, 1, 1)))


def test_sampled_disturbance_channel_stays_below_the_certified_gamma():
    """The 2-rule model with dA, dC, dDu, dDw and the state channel's dB, dB_w: frozen closed loops with sign
    vertices of the state-channel F_s (and the output-uncertainty samples of (b)) stay below the certified gamma;
    the design without the state channel certifies less than they reach (certified 4.592 with it, 1.996
    without; sampled worst 2.615 and 2.559: the rest is the conservatism of one common P, the gain limits and
    the S-procedure against constant Delta)."""
    rng = np.random.default_rng(3)
    base = admissible_deltas(rng, 4)
    m = state_channel_model(1.0)
    sc = m.state_channel_uncertainty

    def worst(K):
        w = 0.0
        for fs in itertools.product([-1.0, 1.0], repeat=4):
            sA, sB, sW = sc.delta_matrices([fs[0], fs[1]])
            sA2, sB2, sW2 = sc.delta_matrices([fs[2], fs[3]])
            dA_s, dB_s, dW_s = [sA[0], sA2[1]], [sB[0], sB2[1]], [sW[0], sW2[1]]
            for t in (0.0, 0.5, 1.0):
                mu = np.array([t, 1 - t])
                for delta in base[::6]:
                    frozen = m.with_(A=m.A + np.stack(dA_s), B=m.B + np.stack(dB_s), D=m.D + np.stack(dW_s))
                    w = max(w, frozen_norm(frozen, K, mu, delta))
        return w

    d = hinf_stabilize(m, gain_limits=GAIN_LIMITS)
    g = d.bound["value"] ** 0.5
    assert d.verified and d.lyapunov["eps_s"].shape == (2,) and d.lyapunov["eps_y"].shape == (2,)
    w = worst(d.gains["K"])
    assert w <= g * (1 + 1e-6), (w, g)
    assert g == pytest.approx(4.5919, rel=1e-3) and w > 0.5 * g      # measured 2.6148 (0.57 of it)
    d0 = hinf_stabilize(m.with_(state_channel_uncertainty=None), gain_limits=GAIN_LIMITS)
    g0 = d0.bound["value"] ** 0.5
    assert g0 == pytest.approx(1.9959, rel=1e-3)                      # sampled_model(1.0)'s gamma
    assert worst(d0.gains["K"]) > g0 * 1.2                            # measured 2.5593 (1.28 g0)


def test_state_channel_is_refused_where_it_would_be_dropped():
    """Every theorem but hinf_stabilize refuses [dA dB dB_w] (it would drop dB_w) unless robust=False says
    'nominal design'; the PLF theorems, the observer and descriptor models refuse it outright."""
    from tsfuzzy.controllers.lmi import hinf_tracking, stabilize
    from tsfuzzy.models.descriptor import DescriptorModel

    m = state_channel_model(1.0).with_(norm_bounded=None, Du=None, Dw=None, output_uncertainty=None)
    with pytest.raises(ValueError, match=r"Theorem 4.6 .* state-channel uncertainty \[dA dB dB_w\]"):
        hinf_tracking(m, -np.eye(2), np.eye(2))
    with pytest.raises(ValueError, match="state_channel_uncertainty"):
        stabilize(m)
    assert stabilize(m, robust=False).verified
    with pytest.raises(ValueError, match=r"the fuzzy observer: .* state-channel uncertainty"):
        observer_gains(m, None)
    par = Parametric(np.zeros((1, 2, 2, 2)), np.zeros((1, 2, 2, 1)), [[-1.0, 1.0]], [[-1.0, 1.0]])
    with pytest.raises(ValueError, match=r"PLF\): .* state-channel uncertainty"):
        plf_system(m.with_(parametric=par), "hinf")
    with pytest.raises(ValueError, match="descriptor theorems .* state-channel uncertainty"):
        DescriptorModel(plant=m, e_rule_base=RB, E=np.repeat(np.eye(2)[None], 2, axis=0))
    d = hinf_stabilize(m, gain_limits=GAIN_LIMITS, robust=False)     # nominal: the eps_s rows dropped, recorded
    assert d.params["robust"] is False and "eps_s" not in d.lyapunov
