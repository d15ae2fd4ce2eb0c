"""Seed 002 (Chang & Chen 2010): a gain-independent lower bound on the attenuation level rho of
Theorems 3-5, and the frozen-membership H-infinity norm it bounds.

Why a bound and not Theorem 5.  Theorem 5's LMI (36) is a sufficient condition for Theorem 4's
(31), which is Theorem 3's (27) for every pair of node-wise memberships (mu, muhat) (Lemma 3,
eq. (32)).  So whatever the relaxation of (36) -- the lifted matrices of Appendix B, the relaxed
matrices Xi, the bounding of Lemma 5 -- the rho0 of (37) can be no smaller than the smallest rho for
which (27) holds at ONE membership pair with SOME gains K_i, G_i.  This module computes a lower
bound on that, valid for every controller and observer gain:

At mu = muhat = the same constant membership at every node (e.g. a vertex: all nodes in rule i)
Psi_32 = 0 in eq. (22), and (27), after a Schur complement on its -rho^2 I block and dropping the
positive terms xi Sigma, P P / xi and Q, gives the bounded-real inequality

    A' P + P A + R' R + rho^-2 P [I, B_v] [I, B_v]' P < 0,   P > 0,

for the augmented matrix A = A(mu, mu) of (22): the identity columns are the truncation error
O(dx^2) of (22), which (A2) and (23) treat as an input of the performance ratio.  Hence A is
Hurwitz and ||R (jw - A)^-1 [I, B_v]|| < rho at every frequency w.  Two sub-channels of this map
do not depend on the gains:

* reference channel (inputs r and the y_R rows of O): y_R(jw) = (jw - A_R)^-1 (B_R r + O_R) is
  untouched by the loop, while y(jw) = (jw - A(mu) - T)^-1 B u(jw) for whatever u(jw) the observer
  and controller (18)-(20) produce (the y rows of (22) are (A(mu) + T) y + B u).  So the tracking
  output R_1 (y_R - y) is at least R_1 times the part of y_R orthogonal to range((jw - A(mu) - T)^-1 B):

      rho > w_1 || Pi_perp(w) (jw - A_R)^-1 [B_R, I] ||;

* estimation channel (the e rows of O): e(jw) = (jw - A(mu) - T - G C)^-1 O_e, and for v in ker C
  (jw - A(mu) - T - G C) v = (jw - A(mu) - T) v, so for every G

      rho > w_2 / min_{v in ker C, |v| = 1} |(jw - A(mu) - T) v|.

w_1, w_2: the weights of (23), R_1 = diag(dx R_1, ...) as printed (``weight="dx"``) or the 1-D
Riemann weight sqrt(dx) R_1 of ``controllers.lmi.observer._weights`` (``weight="sqrt_dx"``).

``frozen_hinf_gain`` evaluates ||R (jw - A)^-1 [I, B_v]|| for given gains (the quantity bounded),
so the bound can be checked against any concrete design.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sl

__all__ = ["tracking_lower_bound", "frozen_closed_loop", "frozen_hinf_gain", "riemann_weight", "theorem5_lmi"]


def riemann_weight(dx: float, weight: str) -> float:
    """The per-node factor of R_1, R_2 in eq. (23): ``"dx"`` as printed, ``"sqrt_dx"`` (1-D Riemann sum)."""
    if weight == "dx":
        return float(dx)
    if weight == "sqrt_dx":
        return float(np.sqrt(dx))
    raise ValueError(f"weight must be 'dx' (eq. 23 as printed) or 'sqrt_dx', got {weight!r}")


def _default_omegas():
    return np.concatenate([[0.0], np.logspace(-3, 3, 241)])


def _check(sm, R1, R2, memberships):
    for name, v in (("R1", R1), ("R2", R2)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    M = len(sm.A_local)
    if memberships is None:
        return np.eye(M)
    mus = np.atleast_2d(np.asarray(memberships, dtype=float))
    if mus.shape[1] != M or np.any(mus < 0) or not np.allclose(mus.sum(axis=1), 1.0):
        raise ValueError(f"memberships must be rows of {M} non-negative numbers summing to 1, got {memberships!r}")
    return mus


def tracking_lower_bound(sm, *, R1: float = 1.0, R2: float = 1.0, weight: str = "dx", omegas=None,
                         memberships=None) -> dict:
    """Gain-independent lower bound on rho of eq. (27) (hence on rho0 of (37)) for the fuzzy-spatial
    model ``sm`` (``models.plants.nerve_hh.SpatialModel``); see the module docstring.

    ``memberships``: rows (mu_1, ..., mu_M), each used at every node with muhat = mu (default: the
    vertices).  Returns {"bound", "reference", "estimation"} with, for each channel, the value, the
    membership row and the frequency [rad/ms] where it is attained."""
    mus = _check(sm, R1, R2, memberships)
    w = riemann_weight(sm.dx, weight)
    om = _default_omegas() if omegas is None else np.asarray(omegas, dtype=float)
    if om.ndim != 1 or om.size == 0 or np.any(~np.isfinite(om)) or np.any(om < 0):
        raise ValueError(f"omegas must be a non-empty 1-D array of finite frequencies >= 0, got {omegas!r}")
    N = sm.N
    I = np.eye(N)
    ker_C = sl.null_space(sm.C)
    inputs_R = np.hstack([sm.B_R, I])                 # r and the y_R rows of O(dx^2)
    best = {"reference": (0.0, None, None), "estimation": (0.0, None, None)}
    for mu in mus:
        Amu = float(mu @ np.asarray(sm.A_local, dtype=float)) * I + sm.T
        for wk in om:
            s = 1j * wk
            Z = np.linalg.solve(s * I - Amu, sm.B)
            Q, _ = np.linalg.qr(Z)
            YR = np.linalg.solve(s * I - sm.A_R, inputs_R)
            ref = R1 * w * np.linalg.norm(YR - Q @ (Q.conj().T @ YR), 2)
            if ref > best["reference"][0]:
                best["reference"] = (float(ref), mu.tolist(), float(wk))
            if ker_C.shape[1]:
                smin = np.linalg.svd((s * I - Amu) @ ker_C, compute_uv=False)[-1]
                est = R2 * w / smin
                if est > best["estimation"][0]:
                    best["estimation"] = (float(est), mu.tolist(), float(wk))
    out = {k: {"value": v[0], "membership": v[1], "omega": v[2]} for k, v in best.items()}
    out["bound"] = max(out["reference"]["value"], out["estimation"]["value"])
    out["weight"] = weight
    out["R1"], out["R2"] = float(R1), float(R2)
    return out


def frozen_closed_loop(sm, K, G, mu):
    """A(mu, mu) and B_v(mu) of eq. (22) with the same membership row ``mu`` at every node
    (Psi_32 = 0), gains K (M, p, N), G (M, N, q)."""
    N = sm.N
    mu = np.asarray(mu, dtype=float)
    Z = np.zeros((N, N))
    Amu = float(mu @ np.asarray(sm.A_local, dtype=float)) * np.eye(N) + sm.T
    Kmu = sum(mu[i] * np.asarray(K[i]) for i in range(len(mu)))
    Gmu = sum(mu[i] * np.asarray(G[i]) for i in range(len(mu)))
    BK = sm.B @ Kmu
    A = np.block([[sm.A_R, Z, Z], [-BK, Amu + BK, -BK], [Z, Z, Amu + Gmu @ sm.C]])
    nr, nd, nn = sm.B_R.shape[1], sm.Bd.shape[1], sm.Dn.shape[1]
    Bv = np.block([[sm.B_R, np.zeros((N, nd + nn))],
                   [np.zeros((N, nr)), sm.Bd, np.zeros((N, nn))],
                   [np.zeros((N, nr)), sm.Bd, Gmu @ sm.Dn]])
    return A, Bv


def frozen_hinf_gain(sm, K, G, mu, *, R1: float = 1.0, R2: float = 1.0, weight: str = "dx", omegas=None) -> dict:
    """max_w ||R (jw - A)^-1 [I, B_v]|| for the frozen loop of ``frozen_closed_loop`` (R of (24)
    with the weights of ``riemann_weight``); raises ValueError if A is not Hurwitz (no finite gain)."""
    A, Bv = frozen_closed_loop(sm, K, G, mu)
    ev = np.linalg.eigvals(A).real.max()
    if ev >= 0:
        raise ValueError(f"frozen closed loop at mu={list(mu)} is not Hurwitz (max Re eig {ev:.4g}): no finite gain")
    N = sm.N
    w = riemann_weight(sm.dx, weight)
    R = np.zeros((2 * N, 3 * N))
    R[:N, :N] = R1 * w * np.eye(N)
    R[:N, N:2 * N] = -R1 * w * np.eye(N)
    R[N:, 2 * N:] = R2 * w * np.eye(N)
    Bfull = np.hstack([np.eye(3 * N), Bv])
    om = _default_omegas() if omegas is None else np.asarray(omegas, dtype=float)
    vals = [np.linalg.norm(R @ np.linalg.solve(1j * wk * np.eye(3 * N) - A, Bfull), 2) for wk in om]
    k = int(np.argmax(vals))
    return {"value": float(vals[k]), "omega": float(om[k]), "per_omega": np.asarray(vals)}


# =============================================================================================
# Theorem 5, LMI (36)-(37): the seed's own linearization of (31)
# =============================================================================================
def _place(E, i, j, rs, cs):
    """E as block (i, j) of a matrix with row-block sizes rs and column-block sizes cs."""
    R = np.zeros((sum(rs), rs[i]))
    R[sum(rs[:i]):sum(rs[:i + 1]), :] = np.eye(rs[i])
    C = np.zeros((cs[j], sum(cs)))
    C[:, sum(cs[:j]):sum(cs[:j + 1])] = np.eye(cs[j])
    return R @ E @ C


def _bmat(entries, rs, cs):
    """Block matrix from {(i, j): E} (numpy or affine), zero elsewhere."""
    out = np.zeros((sum(rs), sum(cs)))
    for (i, j), E in entries.items():
        out = out + _place(E, i, j, rs, cs)
    return out


def _diag(prob, name, n):
    E = np.eye(n)
    return sum(prob.scalar(f"{name}_{k + 1}") * np.outer(E[k], E[k]) for k in range(n))


def _null_relaxation(prob, name, L, block, w3_diagonal_only: bool = False):
    """Xi of Appendix B (proof of Lemma 3): L x L blocks with M^T Xi M = 0 for every membership
    (M = [I; M_11; ...; M_MM], sum M_i = I):  (0,0) = -U - V + W3, (0,j) = U - W1_j,
    (i,0) = V - W2_i, (i,j) = W1_j + W2_i - W3 (the seed's V = U', W2_i = Xi_2,i' -- here free,
    a superset).  ``block(name)`` makes one parameter matrix.  ``w3_diagonal_only``: -W3 only in
    the diagonal blocks (i, i), as Appendix B's matrix is printed; then M' Xi M = W3 - sum_k M_k W3 M_k
    (not 0).  Returns (blocks, W3)."""
    U, V, W3 = block(f"{name}_U"), block(f"{name}_V"), block(f"{name}_W3")
    W1 = [None] + [block(f"{name}_W1_{j}") for j in range(1, L)]
    W2 = [None] + [block(f"{name}_W2_{i}") for i in range(1, L)]
    ent = {(0, 0): -1.0 * U - V + W3}
    for j in range(1, L):
        ent[(0, j)] = U - W1[j]
        ent[(j, 0)] = V - W2[j]
        for i in range(1, L):
            ent[(i, j)] = W1[j] + W2[i] - (W3 if (i == j or not w3_diagonal_only) else 0.0)
    return ent, W3


def theorem5_lmi(sm, *, varsigma: float = 1.0, R1: float = 1.0, R2: float = 1.0, weight: str = "dx",
                 relax: bool = True, lemma3: str = "printed", solver: str = "CLARABEL",
                 margin: float = 1e-7):
    """Seed 002 Theorem 5, LMI (36), minimizing rho^2 (the EVP (37)), for the two-rule
    fuzzy-spatial model ``sm`` without state delay (the nerve example: A_tau,i = 0, sigma_tau = 0).

    Lifting (Lemma 3, Appendix B): M = [I; M_11; M_12; M_21; M_22] (1 + M^2 = 5 blocks),
    M_(i1 i2) = mu_i1(y) mu_i2(yhat) node-wise; the (11) part acts on [y_R; y] (2N per block), the
    (22) part on e (N per block).  First block column of A^(11): diag(A_R, 0), diag(0, A_i1 + T);
    of A^(21): [0, (A_i1 - A_i2) I]; of A^(22): 0, A_i2 I + T; first block row of K^(11):
    [-K_i2, K_i2], of K^(12): -K_i2; first block column of G^(22): G_i2.  Variables (Theorem 5):
    X^(11) = [[X11, X12], [X12, X11]] = P^(11)^-1 (diagonal X11, X12 by (28)), X^(22) = X11 - X12,
    P_33 (diagonal), Y_i = K_i (X11 - X12), Z_i = P_33 G_i, the relaxed matrices Xi^(11) X, P Xi^(22)
    (``_null_relaxation``, 2 x 2 diagonal sub-blocks; ``relax=False``: Xi = 0), xi, xi_2, rho^2;
    varsigma (the Lemma 5 scalar) is fixed -- the LMI is bilinear in it.

    Rows of (36): [ybar^(11) (5 x 2N), e in X^(22) coordinates (5N), Lemma 5 row of (11) (5 x 2N),
    Lemma 5 row of e (5N, P coordinates), Sigma^1/2 row (2N, -2 + xi), then Omega_44,1 (R^(11),
    X^(11)/xi_2, H/rho^2, H/xi, B_v^(11)/(rho^2/2)) and Omega_44,2 (R^(22), P H/rho^2, P H/xi,
    P B_v^(21)/(rho^2/2), Z_v D_n/rho^2)].  The Lyapunov-Krasovskii S^(11), Q^(22) enter only with
    A_tau = 0 and are dropped (they can only tighten (36) there).

    ``lemma3``: "identity" -- Xi with -Xi_3 in every block (i, j), i, j >= 1, as the fifth equality
    of the proof of Lemma 3 needs for M' Xi M = 0.  Then every term of (31) and of (36) vanishes or is
    positive on the subspace {u_0 = 0, sum_k u_k = 0} of the lifted vector (the A, K, G blocks sit in
    the first block row/column, Xi's form is zero there), so (36) is infeasible for M >= 2 whatever
    the data (tests/seeds/test_seed002.py checks the vanishing in numpy).
    "printed" -- -Xi_3 only in the diagonal blocks,
    as Appendix B prints the matrix; M' Xi M = He(Xi_3) - sum_k M_k He(Xi_3) M_k is then >= 0 when
    He(Xi_3) >= 0 commutes with the memberships (2 x 2 diagonal sub-blocks: imposed), so (36) still
    implies (27) (an inequality instead of Lemma 3's equality) and can be feasible.

    Returns a dict: K (M, p, N), G (M, N, q), P (3N, the (28) form), xi, xi2, rho, rho2, solution.

    Longer than 80 lines on purpose: one LMI (36) assembled row by row in the order of the rows above,
    which keeps it comparable with the printed matrix; splitting it would scatter one condition."""
    from .core import LMIProblem, he
    if len(sm.A_local) != 2:
        raise ValueError(f"theorem5_lmi handles the two-rule model of seed 002, got {len(sm.A_local)} rules")
    if np.any(np.asarray(sm.A_delay) != 0) or sm.sigma_tau != 0:
        raise ValueError("theorem5_lmi implements (36) without state delay (A_tau,i = 0, sigma_tau = 0); "
                         f"got A_tau = {list(np.asarray(sm.A_delay))}, sigma_tau = {sm.sigma_tau}")
    if not (np.isfinite(varsigma) and varsigma > 0):
        raise ValueError(f"varsigma must be a positive number, got {varsigma!r}")
    _check(sm, R1, R2, None)
    if lemma3 not in ("identity", "printed"):
        raise ValueError(f"lemma3 must be 'identity' or 'printed', got {lemma3!r}")
    w3d = lemma3 == "printed"
    w = riemann_weight(sm.dx, weight)
    N = sm.N
    p, q = sm.B.shape[1], sm.C.shape[0]
    a = np.asarray(sm.A_local, dtype=float)
    pairs = [(i1, i2) for i1 in range(2) for i2 in range(2)]
    L = 1 + len(pairs)
    I, Z = np.eye(N), np.zeros((N, N))
    n1 = 2 * N
    scale = float(max(1.0, np.linalg.norm(sm.T, 2), np.abs(a).max()))
    prob = LMIProblem("Seed 002 Thm 5 (LMI 36, EVP 37)", scale=scale, margin=margin)
    X11, X12 = _diag(prob, "X11", N), _diag(prob, "X12", N)
    P33 = _diag(prob, "P33", N)
    Y = [prob.var(f"Y{i + 1}", (p, N)) for i in range(2)]
    Zg = [prob.var(f"Z{i + 1}", (N, q)) for i in range(2)]
    xi, xi2, rho2 = prob.scalar("xi"), prob.scalar("xi2"), prob.scalar("rho2")
    Xa = _bmat({(0, 0): X11, (0, 1): X12, (1, 0): X12, (1, 1): X11}, [N, N], [N, N])     # X^(11)
    Xe = X11 - X12                                                                        # X^(22)
    prob.lmi("X^(11) > 0", "X", Xa, sense=">")
    prob.lmi("P_33 > 0", "P33", P33, sense=">")
    prob.lmi("xi > 0", "xi", [[xi]], sense=">")
    prob.lmi("xi_2 > 0", "xi2", [[xi2]], sense=">")
    r1 = [n1] * L
    r2 = [N] * L
    Xbar = _bmat({(k, k): Xa for k in range(L)}, r1, r1)
    Xebar = _bmat({(k, k): Xe for k in range(L)}, r2, r2)
    Btil = np.vstack([np.zeros((N, p)), sm.B])
    # (11): A^(11) X + B Y^(11) + Xi~^(11)
    ent = {(0, 0): np.block([[sm.A_R, Z], [Z, Z]]) @ Xa}
    for k, (i1, i2) in enumerate(pairs, start=1):
        ent[(k, 0)] = np.block([[Z, Z], [Z, a[i1] * I + sm.T]]) @ Xa
        ent[(0, k)] = Btil @ _bmat({(0, 0): -1.0 * Y[i2], (0, 1): Y[i2]}, [p], [N, N])
    if relax:
        def blk11(nm):
            return _bmat({(r, c): _diag(prob, f"{nm}{r}{c}", N) for r in range(2) for c in range(2)}, [N, N], [N, N])
        xi11, W3 = _null_relaxation(prob, "Xi11", L, blk11, w3d)
        for key, E in xi11.items():
            ent[key] = ent.get(key, 0) + E
        if w3d:
            prob.lmi("He(Xi_3^(11)) >= 0 (printed Appendix B form)", "Xi3_11", he(W3), sense=">=")
    Th11 = he(_bmat(ent, r1, r1)) - 2.0 * varsigma * Xbar
    # (12): B Y^(12), Y^(12) first block row -Y_i2
    BY12 = _bmat({(0, k): Btil @ (-1.0 * Y[i2]) for k, (i1, i2) in enumerate(pairs, start=1)}, r1, r2)
    # (22): P A^(22) + Z^(22) C + Xi~^(22)
    ent = {}
    for k, (i1, i2) in enumerate(pairs, start=1):
        ent[(k, 0)] = P33 @ (a[i2] * I + sm.T) + Zg[i2] @ sm.C
    if relax:
        xi22, W3e = _null_relaxation(prob, "Xi22", L, lambda nm: _diag(prob, nm, N), w3d)
        for key, E in xi22.items():
            ent[key] = ent.get(key, 0) + E
        if w3d:
            prob.lmi("He(Xi_3^(22)) >= 0 (printed Appendix B form)", "Xi3_22", he(W3e), sense=">=")
    Th22 = he(_bmat(ent, r2, r2))
    PA21 = _bmat({(k, 0): _bmat({(0, 1): (a[i1] - a[i2]) * P33}, [N], [N, N])
                  for k, (i1, i2) in enumerate(pairs, start=1) if i1 != i2}, r2, r1)       # P^(22) A^(21)
    H1 = _place(np.eye(n1), 0, 0, [n1], r1)                                               # H^(11)
    H2 = _place(I, 0, 0, [N], r2)                                                         # H^(22)
    Sig_half = np.block([[Z, Z], [Z, np.sqrt(2.0) * sm.sigma * I]])
    R11 = w * np.hstack([R1 * I, -R1 * I])
    Bv11 = np.block([[sm.B_R, np.zeros((N, sm.Bd.shape[1]))], [np.zeros((N, sm.B_R.shape[1])), sm.Bd]])
    Bv21 = np.hstack([np.zeros((N, sm.B_R.shape[1])), sm.Bd])
    nv = Bv11.shape[1]
    ZvDn = _bmat({(k, 0): Zg[i2] @ sm.Dn for k, (i1, i2) in enumerate(pairs, start=1)}, r2, [sm.Dn.shape[1]])
    HXbar = H1 @ Xbar
    blocks = [
        [Th11],
        [BY12.T, -2.0 * varsigma * Xebar],
        [varsigma * np.eye(L * n1), None, (xi2 - 2.0) * np.eye(L * n1)],
        [None, varsigma * np.eye(L * N), PA21, Th22],
        [Sig_half @ HXbar, None, None, None, (xi - 2.0) * np.eye(n1)],
        [R11 @ HXbar, None, None, None, None, -np.eye(N)],
        [Xbar, None, None, None, None, None, -xi2 * np.eye(L * n1)],
        [H1, None, None, None, None, None, None, -rho2 * np.eye(n1)],
        [H1, None, None, None, None, None, None, None, -xi * np.eye(n1)],
        [Bv11.T @ H1, None, None, None, None, None, None, None, None, -0.5 * rho2 * np.eye(nv)],
        [None, None, None, R2 * w * H2] + [None] * 6 + [-np.eye(N)],
        [None, None, None, P33 @ H2] + [None] * 7 + [-rho2 * np.eye(N)],
        [None, None, None, P33 @ H2] + [None] * 8 + [-xi * np.eye(N)],
        [None, None, None, Bv21.T @ P33 @ H2] + [None] * 9 + [-0.5 * rho2 * np.eye(nv)],
        [None, None, None, ZvDn.T] + [None] * 10 + [-rho2 * np.eye(sm.Dn.shape[1])],
    ]
    prob.lmi("(36)", f"varsigma={varsigma:g}", blocks, sense="<")
    prob.minimize(rho2)
    sol = prob.solve(solver)
    Xv = np.asarray(Xa.value, dtype=float)
    Xe_v = Xv[:N, :N] - Xv[:N, N:]
    P33v = np.diag([float(sol[f"P33_{k + 1}"]) for k in range(N)])
    K = np.stack([np.linalg.solve(Xe_v.T, sol[f"Y{i + 1}"].T).T for i in range(2)])
    G = np.stack([np.linalg.solve(P33v, sol[f"Z{i + 1}"]) for i in range(2)])
    Pa = np.linalg.inv(Xv)
    P = np.block([[Pa, np.zeros((n1, N))], [np.zeros((N, n1)), P33v]])
    rho2v = float(sol["rho2"])
    return {"K": K, "G": G, "P": P, "xi": float(sol["xi"]), "xi2": float(sol["xi2"]), "rho2": rho2v,
            "rho": float(np.sqrt(rho2v)), "varsigma": float(varsigma), "weight": weight, "lemma3": lemma3,
            "solution": sol}

