"""The uncertain models of thesis Ch. 4 (pendulum eq. 4.81, Lee's 4-state system eq. 4.30) and the
parametric -> norm-bounded conversion (eq. 4.7 -> eq. 4.3) they use."""
from __future__ import annotations

import math

import numpy as np

from ..fuzzy import Premise, RuleBase, SectorWeight
from ..ts_model import Domain, TSModel
from ..uncertainty import NormBounded, Parametric

PI = math.pi


def pendulum_2rule(beta_deg: float = 75.0) -> TSModel:
    """Two-rule inverted pendulum of thesis eq. (4.81) (Sec. 4.5.2, from [93]).

    m = 2 kg, M = 8 kg, a = 1/(m + M), l = 0.5 m, g = 9.8, eta = 1000 (u in kN).
    A01 = [[0, 1], [g/(4l/3 - aml), 0]],  A02 = [[0, 1], [2g/(pi (4l/3 - aml beta^2)), 0]],
    B01 = [0, -eta a/(4l/3 - aml)],       B02 = [0, -eta a beta/(4l/3 - aml beta^2)],
    memberships N1 = cos(x1), N2 = 1 - cos(x1) as printed.  The thesis does not define beta;
    the factor 2/pi is sin(x)/x at 88 deg, the value of the source [93], so beta = cos(88 deg)
    by default.  Parametric terms as printed: A_1i = [[0,0],[4.6757,0]], A_2i = [[0,0],[0,0.813]],
    B_3i = [0, 8.9697], theta_l in [-1, 1] (the |Delta_il| < 1 of the fixed-Lyapunov form) with
    rates in [-4, 4]; D_i = [0, 1], C_i = [1, 0].  Operating domain x1 in +-75 deg, x2 in
    [-6, 6], u in [-1000, 1000].
    """
    g, m, Mc, l, eta = 9.8, 2.0, 8.0, 0.5, 1000.0
    a = 1.0 / (m + Mc)
    beta = math.cos(math.radians(beta_deg))
    d1 = 4 * l / 3 - a * m * l
    d2 = 4 * l / 3 - a * m * l * beta ** 2
    A = np.array([[[0, 1], [g / d1, 0]], [[0, 1], [2 * g / (PI * d2), 0]]])
    B = np.array([[[0], [-eta * a / d1]], [[0], [-eta * a * beta / d2]]])
    Al = np.zeros((3, 2, 2, 2))
    Al[0, :, 1, 0] = 4.6757
    Al[1, :, 1, 1] = 0.813
    Bl = np.zeros((3, 2, 2, 1))
    Bl[2, :, 1, 0] = 8.9697
    par = Parametric(Al, Bl, theta_box=np.tile([-1.0, 1.0], (3, 1)), rate_box=np.tile([-4.0, 4.0], (3, 1)))
    sets = {"N1": SectorWeight(0.0, 1.0), "N2": SectorWeight(0.0, 1.0, complement=True)}
    rb = RuleBase((Premise("cosx1", 0, sets, transform="cos"),))
    x1max = math.radians(75.0)
    return TSModel(
        name="pendulum_2rule", rule_base=rb, A=A, B=B, D=np.tile([[[0.0], [1.0]]], (2, 1, 1)),
        C=np.tile([[[1.0, 0.0]]], (2, 1, 1)), parametric=par,
        norm_bounded=parametric_to_norm_bounded(A, B, par)[2],
        domain=Domain(state=((-x1max, x1max), (-6.0, 6.0)), input=((-1000.0, 1000.0),)),
        state_names=("theta [rad]", "thetadot [rad/s]"), input_names=("F [kN]",),
        source="thesis eq. (4.81), Sec. 4.5.2 (two-rule model of [93])",
        meta={"plant": "cartpole", "params": {"m": m, "M": Mc, "l": l, "g": g, "eta": eta,
                                               "beta_deg": beta_deg}})


def lee4_4rule(a: float = 0.8, b: float = 0.6, ad1: float = 1.0, ad2: float = 1.0,
               d1_factor: str = "exact") -> TSModel:
    """Four-state example of thesis eq. (4.30) (Sec. 4.3.5/4.5.1, from [2, 40]).

    The nominal system (d1 = d2 = 0) is
        x1' = x2 + sin x3 + (x1^2 + 1) u,  x2' = x1 + 2 x2,  x3' = x1^2 x2 + x1,  x4' = sin x3.
    Sector nonlinearity on z1 = x1^2 in [0, a^2] and z2 = sin(x3)/x3 in [sin(b)/b, 1]
    (x1 in [-a, a], x3 in [-b, b]; the thesis writes "x2 in [-b, b]", but only x3 enters a
    nonlinearity that b can bound) gives the weights M1 = z1/a^2, M2 = 1 - M1,
    S1 = (z2 - sin b/b)/(1 - sin b/b), S2 = 1 - S1 and four rules
        1: (z1 = a^2, z2 = 1), 2: (a^2, sin b/b), 3: (0, 1), 4: (0, sin b/b),
    A_i0 = [[0, 1, z2, 0], [1, 2, 0, 0], [1, z1, 0, 0], [0, 0, z2, 0]], B_i0 = [1 + z1, 0, 0, 0].
    The uncertainty of (4.30) is affine in theta_1 = d1 = ad1 sin(t/2)/sqrt(8) and
    theta_2 = d2 = ad2 cos(t/2)/2:  A_i1 = [[0,0,0,0],[0.5,1,0.75,0],[0,z1,0,0],[0,0,0,0]],
    B_i1 = [z1, 0, 0, 0], A_i2 = [[0,0,z2,0],[0,0,0,0],[0,0,0,0],[0,0,z2,0]], B_i2 = 0 -- exactly
    the printed A_11 = A_21, A_31 = A_41, A_12 = A_32, A_22 = A_42 and B_11 = B_21.  Boxes:
    theta_1 in ad1 [-1, 1]/sqrt(8), rate ad1 [-1, 1]/(2 sqrt(8)); theta_2 in ad2 [-1, 1]/2, rate
    ad2 [-1, 1]/4.  D_i = [[0,0],[0.1,0],[0,0],[0,0.1]] (Sec. 4.5.1), C = [0, 0.1, 0, 0.1].
    The norm-bounded form used by the fixed-Lyapunov theorems is, with ``d1_factor="exact"``, the exact
    rank factorization of each theta_l-term (``parametric_to_norm_bounded``).  ``d1_factor="thesis"``
    uses the factors printed on p. 75 instead: for the rules with z1 = a^2,
    dA = [0, 1/a, a, 0]' d1 [a/2, a, 3a/4, 0] (rank one; its row 3 is not the model's [0, a^2, 0, 0]) and
    dB = [a, 0, 0, 0]' d1 [a] as a term of its own; for z1 = 0 the exact [0, 1, 0, 0]' d1 [0.5, 1, 0.75, 0];
    the d2-term [1, 0, 0, 1]' d2 [0, 0, z2, 0]; every factor scaled by sqrt of the box half-width
    (|Delta| <= 1).  With it Thm 4.4 gives the thesis's min gamma^2 = 0.087 to 3 %.  (Over 80 lines:
    this derivation and the printed matrices as data.)
    """
    if d1_factor not in ("exact", "thesis"):
        raise ValueError(f"d1_factor must be 'exact' or 'thesis', got {d1_factor!r}")
    for name, v in (("a", a), ("b", b)):
        if not v > 0:
            raise ValueError(f"{name} must be positive, got {v!r}")
    for name, v in (("ad1", ad1), ("ad2", ad2)):
        if v < 0:
            raise ValueError(f"{name} must be non-negative, got {v!r}")
    s_b = math.sin(b) / b
    z1 = {1: a * a, 2: a * a, 3: 0.0, 4: 0.0}
    z2 = {1: 1.0, 2: s_b, 3: 1.0, 4: s_b}
    A, B, A1, B1, A2 = [], [], [], [], []
    for i in range(1, 5):
        A.append([[0, 1, z2[i], 0], [1, 2, 0, 0], [1, z1[i], 0, 0], [0, 0, z2[i], 0]])
        B.append([[1 + z1[i]], [0], [0], [0]])
        A1.append([[0, 0, 0, 0], [0.5, 1, 0.75, 0], [0, z1[i], 0, 0], [0, 0, 0, 0]])
        B1.append([[z1[i]], [0], [0], [0]])
        A2.append([[0, 0, z2[i], 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, z2[i], 0]])
    A, B = np.array(A, float), np.array(B, float)
    par = Parametric(
        A=np.array([A1, A2], float), B=np.array([B1, np.zeros((4, 4, 1))], float),
        theta_box=np.array([[-ad1, ad1], [-ad2 / 2, ad2 / 2]]) * np.array([[1 / math.sqrt(8)], [1.0]]),
        rate_box=np.array([[-ad1, ad1], [-ad2, ad2]]) * np.array([[1 / (2 * math.sqrt(8))], [0.25]]))
    x1_sets = {"big": SectorWeight(0.0, a * a), "small": SectorWeight(0.0, a * a, complement=True)}
    x3_sets = {"one": SectorWeight(s_b, 1.0), "low": SectorWeight(s_b, 1.0, complement=True)}
    rb = RuleBase((Premise("x1sq", 0, x1_sets, transform="square", domain=(0.0, a * a)),
                   Premise("sinc3", 2, x3_sets, transform="sinc", domain=(s_b, 1.0))),
                  rules=({"x1sq": "big", "sinc3": "one"}, {"x1sq": "big", "sinc3": "low"},
                         {"x1sq": "small", "sinc3": "one"}, {"x1sq": "small", "sinc3": "low"}))
    D = np.tile([[[0.0, 0.0], [0.1, 0.0], [0.0, 0.0], [0.0, 0.1]]], (4, 1, 1))
    inf = math.inf
    if d1_factor == "exact":
        nb = parametric_to_norm_bounded(A, B, par)[2]
    else:
        s1 = math.sqrt(ad1 / math.sqrt(8))
        s2 = math.sqrt(ad2 / 2)
        M1, N11 = np.zeros((4, 4, 1)), np.zeros((4, 1, 4))
        Mb, N2b = np.zeros((4, 4, 1)), np.zeros((4, 1, 1))
        M2, N12 = np.zeros((4, 4, 1)), np.zeros((4, 1, 4))
        for i in range(4):
            if z1[i + 1] > 0:
                M1[i, :, 0], N11[i, 0] = [0, 1 / a, a, 0], [a / 2, a, 3 * a / 4, 0]
                Mb[i, :, 0], N2b[i, 0, 0] = [a, 0, 0, 0], a
            else:
                M1[i, :, 0], N11[i, 0] = [0, 1, 0, 0], [0.5, 1, 0.75, 0]
            M2[i, :, 0], N12[i, 0] = [1, 0, 0, 1], [0, 0, z2[i + 1], 0]
        nb = NormBounded((s1 * M1, s1 * Mb, s2 * M2), (s1 * N11, np.zeros((4, 1, 4)), s2 * N12),
                         (np.zeros((4, 1, 1)), s1 * N2b, np.zeros((4, 1, 1))))
    return TSModel(
        name="lee4_4rule" if d1_factor == "exact" else "lee4_4rule_thesis_factor", rule_base=rb, A=A, B=B, D=D,
        C=np.tile([[[0.0, 0.1, 0.0, 0.1]]], (4, 1, 1)),
        parametric=par, norm_bounded=nb,
        domain=Domain(state=((-a, a), (-inf, inf), (-b, b), (-inf, inf))),
        state_names=("x1", "x2", "x3", "x4"), input_names=("u",),
        source="thesis eq. (4.30), Sec. 4.3.5 and 4.5.1 (rules by sector nonlinearity)",
        meta={"plant": "lee4", "params": {"a": a, "b": b, "ad1": ad1, "ad2": ad2}})


def parametric_to_norm_bounded(A0: np.ndarray, B0: np.ndarray, par: Parametric, tol: float = 1e-12):
    """Turn A_i0 + sum_l theta_l A_il (theta in a box) into nominal + norm-bounded form (eq. 4.3).

    With c_l the box centre and rho_l its half-width, theta_l = c_l + rho_l delta_l, |delta_l| <= 1:
    the nominal becomes A_i0 + sum_l c_l A_il and each rho_l [A_il B_il] is split by its SVD into
    rank-one terms M_k delta_l N_k (one term per singular value, padded with zeros across rules).
    Returns (A_nominal, B_nominal, NormBounded).
    """
    c = par.theta_box.mean(axis=1)
    rho = 0.5 * (par.theta_box[:, 1] - par.theta_box[:, 0])
    An, Bn = par.at(A0, B0, c)
    r, n, _ = A0.shape
    Ms, N1s, N2s = [], [], []
    for l in range(par.n_params):
        stacked = rho[l] * np.concatenate([par.A[l], par.B[l]], axis=2)  # (r, n, n + m)
        svds = [np.linalg.svd(s) for s in stacked]
        scale = max((s[1].max() for s in svds), default=0.0)
        rank = max((int(np.sum(s[1] > tol * max(scale, 1.0))) for s in svds), default=0)
        for k in range(rank):
            M = np.zeros((r, n, 1))
            N = np.zeros((r, 1, stacked.shape[2]))
            for i, (U, S, Vt) in enumerate(svds):
                if k < S.size and S[k] > tol * max(scale, 1.0):
                    M[i, :, 0] = U[:, k] * math.sqrt(S[k])
                    N[i, 0, :] = Vt[k] * math.sqrt(S[k])
            Ms.append(M)
            N1s.append(N[:, :, :n])
            N2s.append(N[:, :, n:])
    if not Ms:
        raise ValueError("the parametric uncertainty is identically zero")
    return An, Bn, NormBounded(tuple(Ms), tuple(N1s), tuple(N2s))
