"""H-infinity tracking for T-S fuzzy descriptor systems: thesis Ch. 5, Theorems 5.1-5.2.

Descriptor model (5.2) (``models.descriptor.DescriptorModel``), reference (5.3)
x_r' = A_r x_r + D_r r, PDC law (5.6) u = sum_i sum_k mu_i mu^e_k (K1_ik e + K2_ik x_r).  On
x* = (e, x_r, e') the closed loop is the augmented descriptor system (5.7)
E* x*' = sum mu_i mu^e_k (A*_ik x* + B*_i u + D*_i w*), E* = diag(I, I, 0),
A*_ik = [[0, 0, I], [0, A_r, 0], [A_i, A_i - E_k A_r, -E_k]], B*_i = [0; 0; B_i],
D*_i = [[0, 0], [0, D_r], [D_i, -E_k D_r]].  With X = [[X11, X21', 0], [X21, X22, 0],
[X31, X32, X33]], S = [[X11, X21'], [X21, X22]] and [W1_jk W2_jk] = [K1_jk K2_jk] S:

    phi_ijk = [[H11, *, *, *, *, *], [H21, H22, *, ...], [H31_ijk, H32_ijk, H33_k, ...],
               [0, 0, D_i', -rho^2 I], [0, D_r', -D_r' E_k', 0, -rho^2 I],
               [X11, X21', 0, 0, 0, -Q^-1]]
    H11 = He(X31), H21 = X32' + A_r X21, H22 = He(A_r X22),
    H31 = X33' + A_i X11 + (A_i - E_k A_r) X21 - E_k X31 + B_i W1_jk,
    H32 = A_i X21' + (A_i - E_k A_r) X22 - E_k X32 + B_i W2_jk,  H33 = -He(E_k X33)

(each block re-derived from X' ((A* + B* K*)' X^-1 + (*)) X, eq. 5.13; the -Q^-1 block is written
as the row Q^(1/2) [X11, X21', 0] against -I).  Certifies int e'Qe <= rho^2 int w*'w* from zero
initial state (5.5), (5.15)-(5.21).

* Theorem 5.1 (5.8)-(5.10): S > 0, phi_iik < 0 and phi_iik/(r-1) + (phi_ijk + phi_jik)/2 < 0 for
  i != j and every k (Lemma A.1; the printed (5.10) has "phi_ijk/(r-1)", read as the Lemma's
  phi_iik/(r-1)).
* Theorem 5.2 (common B, 5.22): M_ik = phi with W_ik < 0 for every (i, k) -- a single sum.

``descriptor_hinf_tracking`` minimizes rho^2 unless given; ``DescriptorDesign`` carries the
gains (r, r_e, m, n), X blocks and the numpy verification report; ``descriptor_control`` turns
it into u(t, x, x_r).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from models.descriptor import DescriptorModel

from .blocks import hurwitz, psd_sqrt, weight
from .core import LMIProblem, he

__all__ = ["descriptor_hinf_tracking", "DescriptorDesign", "descriptor_control", "check_descriptor_lmis",
           "descriptor_robust_fixed", "descriptor_plf_analysis", "uncertain_descriptor_data", "descriptor_ilmi"]


@dataclass
class DescriptorDesign:
    theorem: str
    K1: np.ndarray           # (r, r_e, m, n)
    K2: np.ndarray
    X: dict                  # X11, X21, X22, X31, X32, X33
    rho2: float
    minimized: bool
    params: dict
    info: object
    report: object
    model: DescriptorModel
    extras: dict = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        return self.report.passed


def _phi(A, B, D, Ek, Ar, Dr, Sq, X, W1, W2, g2):
    """phi of Thm 5.1/5.2 for one (A_i, B_i, D_i, E_k) and gains (W1, W2); numpy or variables."""
    X11, X21, X22, X31, X32, X33 = X
    n = Ar.shape[0]
    nw, nr = D.shape[1], Dr.shape[1]
    H11 = he(X31)
    H21 = X32.T + Ar @ X21
    H22 = he(Ar @ X22)
    H31 = X33.T + A @ X11 + (A - Ek @ Ar) @ X21 - Ek @ X31 + B @ W1
    H32 = A @ X21.T + (A - Ek @ Ar) @ X22 - Ek @ X32 + B @ W2
    H33 = -1.0 * he(Ek @ X33)
    return [[H11], [H21, H22], [H31, H32, H33],
            [np.zeros((nw, n)), np.zeros((nw, n)), D.T, -g2 * np.eye(nw)],
            [np.zeros((nr, n)), Dr.T, -1.0 * (Dr.T @ Ek.T), np.zeros((nr, nw)), -g2 * np.eye(nr)],
            [Sq @ X11, Sq @ X21.T, np.zeros((n, n)), np.zeros((n, nw)), np.zeros((n, nr)), -np.eye(n)]]


def descriptor_hinf_tracking(model: DescriptorModel, Ar, Q, *, Dr=None, rho2: float | None = None,
                             common_B: bool | None = None, solver: str = "auto", margin: float = 1e-6,
                             x_bound: float | None = 1e9) -> DescriptorDesign:
    """Theorem 5.1 (general B_i) or 5.2 (``common_B``; default: when all B_i are equal).

    ``x_bound`` bounds the X blocks' entries (|X_ab| <= x_bound via [[x_bound I, X], [X', x_bound I]]
    >= 0 on X31, X32, X33) so that a feasibility problem stays bounded; None removes it.
    """
    if not isinstance(model, DescriptorModel):
        raise ValueError("descriptor design needs a models.descriptor.DescriptorModel")
    p = model.plant
    if p.D is None:
        raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {p.name!r} has none")
    if rho2 is not None and not rho2 > 0:
        raise ValueError(f"rho2 must be positive, got {rho2!r}")
    n, m, r, re = p.n_states, p.n_inputs, p.n_rules, model.n_e_rules
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    if Dr.shape[0] != n:
        raise ValueError(f"D_r must have {n} rows, got shape {Dr.shape}")
    Q = weight("Q", Q, n)
    Sq = psd_sqrt(Q)
    same_B = bool(np.allclose(p.B, p.B[0]))
    common_B = same_B if common_B is None else common_B
    if common_B and not same_B:
        raise ValueError("common_B=True (Theorem 5.2) needs B_1 = ... = B_r")
    theorem = "Theorem 5.2 (eq. 5.22)" if common_B else "Theorem 5.1 (eq. 5.8-5.10)"
    prob = LMIProblem(theorem, margin=margin)
    X11, X22 = prob.sym("X11", n), prob.sym("X22", n)
    X21, X31, X32, X33 = (prob.var(k, (n, n)) for k in ("X21", "X31", "X32", "X33"))
    X = (X11, X21, X22, X31, X32, X33)
    W1 = {(j, k): prob.var(f"W1_{j + 1}{k + 1}", (m, n)) for j in range(r) for k in range(re)}
    W2 = {(j, k): prob.var(f"W2_{j + 1}{k + 1}", (m, n)) for j in range(r) for k in range(re)}
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    eq_S = "(5.22) S > 0" if common_B else "(5.8) S > 0"
    prob.lmi(eq_S, "S", [[X11], [X21, X22]], sense=">")
    if x_bound is not None:
        for name, V in (("X31", X31), ("X32", X32), ("X33", X33)):
            prob.lmi("|X3.| bound (keeps the feasibility problem bounded; not in the thesis)", name,
                     [[x_bound * np.eye(n)], [V.T, x_bound * np.eye(n)]], sense=">=")
    for k in range(re):
        Ek = model.E[k]
        for i in range(r):
            if common_B:
                F = _phi(p.A[i], p.B[i], p.D[i], Ek, Ar, Dr, Sq, X, W1[(i, k)], W2[(i, k)], g2)
                prob.lmi("(5.22) M_ik < 0", f"i={i + 1},k={k + 1}", F, sense="<")
        if common_B:
            continue
        from .core import assemble
        phi = {(i, j): assemble(_phi(p.A[i], p.B[i], p.D[i], Ek, Ar, Dr, Sq, X, W1[(j, k)], W2[(j, k)], g2))
               for i in range(r) for j in range(r)}
        for i in range(r):
            prob.lmi("(5.9) phi_iik < 0", f"i={i + 1},k={k + 1}", phi[(i, i)], sense="<")
            for j in range(r):
                if i != j:
                    prob.lmi("(5.10) phi_iik/(r-1) + (phi_ijk + phi_jik)/2 < 0", f"i={i + 1},j={j + 1},k={k + 1}",
                             phi[(i, i)] * (1.0 / (r - 1)) + 0.5 * (phi[(i, j)] + phi[(j, i)]), sense="<")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    Xv = {k: sol[k] for k in ("X11", "X21", "X22", "X31", "X32", "X33")}
    S = np.block([[Xv["X11"], Xv["X21"].T], [Xv["X21"], Xv["X22"]]])
    K1 = np.zeros((r, re, m, n))
    K2 = np.zeros((r, re, m, n))
    for (j, k) in W1:
        Wjk = np.hstack([sol[f"W1_{j + 1}{k + 1}"], sol[f"W2_{j + 1}{k + 1}"]])
        Kjk = np.linalg.solve(S.T, Wjk.T).T
        K1[j, k], K2[j, k] = Kjk[:, :n], Kjk[:, n:]
    rv = float(sol["rho2"]) if rho2 is None else float(rho2)
    return DescriptorDesign(theorem=theorem, K1=K1, K2=K2, X=Xv, rho2=rv, minimized=rho2 is None,
                            params={"Q": Q, "Ar": Ar, "Dr": Dr, "rho2": rho2, "common_B": common_B,
                                    "x_bound": x_bound},
                            info=sol.info, report=sol.report, model=model)


def check_descriptor_lmis(model: DescriptorModel, Ar, Q, Dr, rho2: float, X: dict, K1, K2,
                          common_B: bool = True) -> dict:
    """Numpy check of Thm 5.1/5.2 for given X blocks and gains (e.g. the thesis's printed ones):
    W = K S; returns the largest eigenvalue of every condition and of -S."""
    p = model.plant
    n, r, re = p.n_states, p.n_rules, model.n_e_rules
    Q = weight("Q", Q, n)
    Sq = psd_sqrt(Q)
    Dr = np.atleast_2d(np.asarray(Dr, dtype=float))
    Xt = tuple(np.asarray(X[k], dtype=float) for k in ("X11", "X21", "X22", "X31", "X32", "X33"))
    S = np.block([[Xt[0], Xt[1].T], [Xt[1], Xt[2]]])
    from .core import assemble   # numpy blocks -> dense matrix

    def dense(blocks):
        sizes = [blocks[i][i].shape[0] if np.ndim(blocks[i][i]) else 1 for i in range(len(blocks))]
        M = np.zeros((sum(sizes), sum(sizes)))
        off = np.cumsum([0] + sizes)
        for i in range(len(blocks)):
            for j in range(i + 1):
                b = np.atleast_2d(np.asarray(blocks[i][j], dtype=float))
                M[off[i]:off[i + 1], off[j]:off[j + 1]] = b
                if i != j:
                    M[off[j]:off[j + 1], off[i]:off[i + 1]] = b.T
        return M

    worst = {}
    W = {}
    for j in range(r):
        for k in range(re):
            Wjk = np.hstack([K1[j, k], K2[j, k]]) @ S
            W[(j, k)] = (Wjk[:, :n], Wjk[:, n:])
    vals = []
    for k in range(re):
        for i in range(r):
            jj = [i] if common_B else range(r)
            for j in jj:
                F = dense(_phi(p.A[i], p.B[i], p.D[i], model.E[k], np.asarray(Ar, float), Dr, Sq, Xt, *W[(j, k)], rho2))
                vals.append(((i + 1, j + 1, k + 1), float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])))
    worst["conditions"] = vals
    worst["max_condition"] = max(v for _, v in vals)
    worst["min_eig_S"] = float(np.linalg.eigvalsh(0.5 * (S + S.T))[0])
    return worst


def descriptor_control(design: DescriptorDesign):
    """u(t, x, x_r) = sum_i sum_k mu_i(x) mu^e_k(x) (K1_ik (x - x_r) + K2_ik x_r), eq. (5.6)."""
    model = design.model

    def control(t, x, xr):
        mu = model.plant.memberships(x)
        mue = model.e_memberships(x)
        xr = np.zeros_like(x) if xr is None else xr
        K1 = np.einsum("i,k,ikmn->mn", mu, mue, design.K1)
        K2 = np.einsum("i,k,ikmn->mn", mu, mue, design.K2)
        return K1 @ (x - xr) + K2 @ xr
    return control


# =====================================================================================
# Uncertain descriptor systems: Thm 5.4 (fixed LF, common B) and Thm 5.8 (parametric X(theta))
# =====================================================================================
def _zero_blocks(p, q):
    return [[None] * q for _ in range(p)]


def _split(M, sizes_r, sizes_c):
    ro, co = np.cumsum([0] + list(sizes_r)), np.cumsum([0] + list(sizes_c))
    return [[(M[ro[a]:ro[a + 1], co[b]:co[b + 1]] if np.any(M[ro[a]:ro[a + 1], co[b]:co[b + 1]]) else None)
             for b in range(len(sizes_c))] for a in range(len(sizes_r))]


def _mm(Mb, Xb):
    """Block product of a numeric block matrix and a block matrix of variables (None = 0)."""
    out = _zero_blocks(len(Mb), len(Xb[0]))
    for a in range(len(Mb)):
        for b in range(len(Xb[0])):
            acc = None
            for c in range(len(Xb)):
                if Mb[a][c] is None or Xb[c][b] is None:
                    continue
                t = Mb[a][c] @ Xb[c][b]
                acc = t if acc is None else acc + t
            out[a][b] = acc
    return out


def _Xblocks(X):
    """X of (5.35)/(5.57) as a 3x3 block list: [[X11, X21', 0], [X21, X22, 0], [X31, X32, X33]]."""
    return [[X["X11"], X["X21"].T, None], [X["X21"], X["X22"], None], [X["X31"], X["X32"], X["X33"]]]


def _Xat(X0, Xl, v):
    out = {}
    for k in X0:
        acc = X0[k]
        for l, vl in enumerate(v):
            if vl != 0:
                acc = acc + float(vl) * Xl[l][k]
        out[k] = acc
    return out


@dataclass(frozen=True)
class UncertainDescriptor:
    """Data of (5.25)-(5.30) for one rule pairing: A_i(theta), E_k(theta) with their theta-slopes,
    common B, D_i, and the norm-bounded terms (M, N1, N2) of [dA dB] and (M, N) of dE."""

    A0: np.ndarray          # (r, n, n)
    Al: np.ndarray          # (L, r, n, n)
    E0: np.ndarray          # (re, n, n)
    El: np.ndarray          # (L, re, n, n)
    B: np.ndarray           # (n, m)
    D: np.ndarray           # (r, n, nw)
    dA: tuple               # per rule i: list of (M (n,p), N1 (p,n), N2 (p,m))
    dE: tuple               # per E-rule k: list of (M (n,p), N (p,n))
    theta_box: np.ndarray
    rate_box: np.ndarray


def uncertain_descriptor_data(model: DescriptorModel, dE=None) -> UncertainDescriptor:
    """Collect (5.25)-(5.27) from a DescriptorModel: the plant's Parametric (A_il; B_il must be 0
    for the common-B theorems), ``E_param`` (E_kl), the plant's NormBounded (dA, dB) and ``dE``
    (a NormBounded-like triple (M, N1, N2) per term over the E-rules, or None)."""
    p = model.plant
    par = p.parametric
    if par is None:
        raise ValueError(f"model {p.name!r}: uncertain descriptor design needs parametric uncertainty (eq. 5.25)")
    if par.rate_box.size == 0:
        raise ValueError(f"model {p.name!r}: the rate box (eq. 5.32) is empty")
    if not np.allclose(p.B, p.B[0]) or np.any(par.B):
        raise ValueError("Theorems 5.4/5.8 need a common, certain input matrix: B_i(theta) = B, Delta B = 0")
    n, r, re, L = p.n_states, p.n_rules, model.n_e_rules, par.n_params
    El = np.zeros((L, re, n, n)) if model.E_param is None else model.E_param
    dA = []
    for i in range(r):
        terms = []
        if p.norm_bounded is not None:
            for M, N1, N2 in zip(p.norm_bounded.M, p.norm_bounded.N1, p.norm_bounded.N2):
                if np.any(M[i]) and (np.any(N1[i]) or np.any(N2[i])):
                    terms.append((M[i], N1[i], N2[i]))
        dA.append(terms)
    dEk = []
    for k in range(re):
        terms = []
        if dE is not None:
            for M, N1, _ in zip(dE.M, dE.N1, dE.N2):
                if np.any(M[k]) and np.any(N1[k]):
                    terms.append((M[k], N1[k]))
        dEk.append(terms)
    return UncertainDescriptor(p.A, par.A, model.E, El, p.B[0], p.D, tuple(dA), tuple(dEk), par.theta_box, par.rate_box)


def _gamma_desc(prob, data, i, k, v, w, X, Xl, KW, Ar, Dr, Sq, g2, eps_a, eps_e, fixed_gain):
    """Gamma*_i(nu, w) of Thm 5.8 (eq. 5.78) / phi*_ik(nu) of Thm 5.4 for one (i, k).

    ``fixed_gain``: KW is K* = [K1, K2, 0] (numeric) and X = X(nu) (variables); otherwise KW is
    (W1, W2) and X is constant.  Uncertainty rows as in Thm 5.3: [N*_1 X + N_2 W*, -eps] with
    eps M* M*' in block (1,1) (Schur form of the printed eps M*' / -eps rows); the dE rows use the
    re-derived N^e* = [0, N^e A_r, N^e] on x* and N^e D_r on r (dE enters -E_k A_r x_r, -E_k e' and
    -E_k D_r r; the printed N^e* = [0 N^e 0] lost the A_r and the D_r term).
    """
    n = Ar.shape[0]
    nw, nr = data.D.shape[2], Dr.shape[1]
    m = data.B.shape[1]
    A = data.A0[i] + np.tensordot(v, data.Al[:, i], axes=1)
    E = data.E0[k] + np.tensordot(v, data.El[:, k], axes=1)
    Z = np.zeros((n, n))
    Astar = np.block([[Z, Z, np.eye(n)], [Z, Ar, Z], [A, A - E @ Ar, -E]])
    Bstar = np.vstack([np.zeros((2 * n, m)), data.B])
    Dstar = np.block([[np.zeros((n, nw)), np.zeros((n, nr))], [np.zeros((n, nw)), Dr], [data.D[i], -E @ Dr]])
    Xb = _Xblocks(X)
    sz = [n, n, n]
    if fixed_gain:
        Acl = Astar + Bstar @ KW
        P = _mm(_split(Acl, sz, sz), Xb)
    else:
        P = _mm(_split(Astar, sz, sz), Xb)
        W1, W2 = KW
        BW = [data.B @ W1, data.B @ W2]
        for b in range(2):
            P[2][b] = BW[b] if P[2][b] is None else P[2][b] + BW[b]
    H = _zero_blocks(3, 3)
    for a in range(3):
        for b in range(a + 1):
            t1, t2 = P[a][b], (P[b][a].T if P[b][a] is not None else None)
            H[a][b] = t1 if t2 is None else (t2 if t1 is None else t1 + t2)
    if Xl is not None and w is not None:     # - E*(X(w) - X0) = -diag(S(w) - S0, 0)
        for l, wl in enumerate(w):
            if wl == 0:
                continue
            for (a, b, key) in ((0, 0, "X11"), (1, 0, "X21"), (1, 1, "X22")):
                t = -float(wl) * Xl[l][key]
                H[a][b] = t if H[a][b] is None else H[a][b] + t
    for a in range(3):
        if H[a][a] is None:
            H[a][a] = np.zeros((n, n))
    # (1,1) block as one 3n x 3n expression
    rows = [[_assemble3(H)]]
    rows.append([Dstar.T, -g2 * np.eye(nw + nr)])
    Yrow = [Sq @ X["X11"], Sq @ X["X21"].T, np.zeros((n, n))]
    rows.append([_hcat(Yrow), None, -np.eye(n)])
    # norm-bounded dA (rule i) and dE (E-rule k) terms
    for t, (M, N1, N2) in enumerate(data.dA[i]):
        Mstar = np.vstack([np.zeros((2 * n, M.shape[1])), M])
        N1star = np.hstack([N1, N1, np.zeros((N1.shape[0], n))])
        e = eps_a[i][t]
        rows[0][0] = rows[0][0] + e * (Mstar @ Mstar.T)
        if fixed_gain:
            Nx = _mm(_split(N1star + N2 @ KW, [N1.shape[0]], sz), Xb)[0]
        else:
            Nx = _mm(_split(N1star, [N1.shape[0]], sz), Xb)[0]
            W1, W2 = KW
            Nx[0] = N2 @ W1 if Nx[0] is None else Nx[0] + N2 @ W1
            Nx[1] = N2 @ W2 if Nx[1] is None else Nx[1] + N2 @ W2
        rows.append([_hcat(Nx, n)] + [None] * (len(rows) - 1) + [-e * np.eye(M.shape[1])])
    for t, (M, N) in enumerate(data.dE[k]):
        Mstar = np.vstack([np.zeros((2 * n, M.shape[1])), M])
        Nstar = np.hstack([np.zeros((N.shape[0], n)), N @ Ar, N])
        e = eps_e[k][t]
        rows[0][0] = rows[0][0] + e * (Mstar @ Mstar.T)
        Nx = _mm(_split(Nstar, [N.shape[0]], sz), Xb)[0]
        Nw = np.hstack([np.zeros((N.shape[0], nw)), N @ Dr])
        rows.append([_hcat(Nx, n), Nw] + [None] * (len(rows) - 2) + [-e * np.eye(M.shape[1])])
    return rows


def _hcat(blocks, n=None):
    from .core import assemble
    # horizontal concatenation through a symmetric embedding: [[I], [row, 0]] -> take the row
    # (the LMI API has no hstack); build it as sum of block-placed products instead
    parts = []
    widths = []
    for b in blocks:
        widths.append(b.shape[1] if b is not None else n)
    total = sum(widths)
    if all(b is None for b in blocks):
        return np.zeros((1 if n is None else 1, total))
    acc = None
    off = 0
    for b, wdt in zip(blocks, widths):
        if b is not None:
            Pj = np.zeros((wdt, total))
            Pj[:, off:off + wdt] = np.eye(wdt)
            t = b @ Pj
            acc = t if acc is None else acc + t
        off += wdt
    return acc


def _assemble3(H):
    from .core import assemble
    return assemble(H)


def _xvars(prob, n, tag):
    return {"X11": prob.sym(f"X11{tag}", n), "X21": prob.var(f"X21{tag}", (n, n)), "X22": prob.sym(f"X22{tag}", n),
            "X31": prob.var(f"X31{tag}", (n, n)), "X32": prob.var(f"X32{tag}", (n, n)), "X33": prob.var(f"X33{tag}", (n, n))}


def _pairs(model: DescriptorModel, pairing: str):
    r, re = model.n_rules, model.n_e_rules
    if pairing == "same":
        if r != re:
            raise ValueError(f"pairing='same' (Thm 5.6/5.8: mu_i = mu^e_i) needs r = r_e, got r={r}, r_e={re}")
        return [(i, i, i) for i in range(r)]
    if pairing == "all":
        return [(i, k, (i, k)) for i in range(r) for k in range(re)]
    raise ValueError(f"pairing must be 'same' or 'all', got {pairing!r}")


def _eps(prob, data, pairs):
    ea = {i: [prob.scalar(f"eps_a_{i + 1}_{t + 1}") for t in range(len(data.dA[i]))] for i in {p[0] for p in pairs}}
    ee = {k: [prob.scalar(f"eps_e_{k + 1}_{t + 1}") for t in range(len(data.dE[k]))] for k in {p[1] for p in pairs}}
    for d in (ea, ee):
        for lst in d.values():
            for e in lst:
                prob.lmi("epsilon > 0", e.name, [[e]], sense=">")
    return ea, ee


def descriptor_robust_fixed(model: DescriptorModel, Ar, Q, *, Dr=None, dE=None, rho2: float | None = None,
                            pairing: str = "same", theta_scale: float = 1.0, solver: str = "auto",
                            margin: float = 1e-6, x_bound: float | None = 1e9) -> DescriptorDesign:
    """Fixed-LF robust descriptor H-infinity tracking with common B: the vertex conditions
    phi*_ik(nu) < 0 of Thm 5.3/5.4 (pairing "all": one condition and gain per (i, k)) or Thm 5.6
    (pairing "same": mu_i = mu^e_i, r = r_e, gain per rule), S > 0 (5.36/5.50), on the parameter box
    scaled by ``theta_scale`` (Algorithm 5.1, Step 5)."""
    data = uncertain_descriptor_data(model, dE)
    n, m = model.n_states, data.B.shape[1]
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    Sq = psd_sqrt(weight("Q", Q, n))
    pairs = _pairs(model, pairing)
    theorem = "Theorem 5.6 (fixed LF, mu = mu^e, common B)" if pairing == "same" else "Theorem 5.4 (fixed LF, common B)"
    prob = LMIProblem(theorem, margin=margin)
    X = _xvars(prob, n, "")
    gk = sorted({p[2] for p in pairs}, key=str)
    W = {g: (prob.var(f"W1_{g}", (m, n)), prob.var(f"W2_{g}", (m, n))) for g in gk}
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    prob.lmi("(5.36) S > 0", "S", [[X["X11"]], [X["X21"], X["X22"]]], sense=">")
    if x_bound is not None:
        for key in ("X31", "X32", "X33"):
            prob.lmi("|X3.| bound (keeps the problem bounded; not in the thesis)", key,
                     [[x_bound * np.eye(n)], [X[key].T, x_bound * np.eye(n)]], sense=">=")
    ea, ee = _eps(prob, data, pairs)
    from .core import assemble
    from .parametric import box_vertices
    for v in box_vertices(np.asarray(data.theta_box) * theta_scale):
        for (i, k, g) in pairs:
            rows = _gamma_desc(prob, data, i, k, v, None, X, None, W[g], Ar, Dr, Sq, g2, ea, ee, False)
            prob.lmi("(5.37)/(5.51) phi*_ik(nu) < 0", f"i={i + 1},k={k + 1},nu={np.round(v, 4).tolist()}",
                     assemble(rows), sense="<")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    Xv = {k: sol[k] for k in X}
    S = np.block([[Xv["X11"], Xv["X21"].T], [Xv["X21"], Xv["X22"]]])
    r, re = model.n_rules, model.n_e_rules
    K1, K2 = np.zeros((r, re, m, n)), np.zeros((r, re, m, n))
    for (i, k, g) in pairs:
        Wg = np.hstack([sol[f"W1_{g}"], sol[f"W2_{g}"]])
        Kg = np.linalg.solve(S.T, Wg.T).T
        if pairing == "same":
            K1[i, :], K2[i, :] = Kg[:, :n], Kg[:, n:]     # gain of rule i for every E-rule (mu^e = mu)
        else:
            K1[i, k], K2[i, k] = Kg[:, :n], Kg[:, n:]
    return DescriptorDesign(theorem=theorem, K1=K1, K2=K2, X=Xv, rho2=float(sol["rho2"]) if rho2 is None else float(rho2),
                            minimized=rho2 is None, params={"Q": weight("Q", Q, n), "Ar": Ar, "Dr": Dr, "pairing": pairing,
                                                            "theta_scale": theta_scale},
                            info=sol.info, report=sol.report, model=model)


def descriptor_plf_analysis(model: DescriptorModel, K1, K2, Ar, Q, *, Dr=None, dE=None, rho2: float | None = None,
                            pairing: str = "same", solver: str = "auto", margin: float = 1e-6) -> dict:
    """Theorem 5.8 (pairing "same") for fixed gains: find X0, X_l (eq. 5.57) with S(nu) > 0 (5.77),
    Gamma*_i(nu, w) < 0 on V x W (5.78) and Pi*_li = He((A*_il + B* K*_i) X_l) >= 0 (5.79); with
    pairing "all" the same per (i, k) (the common-B form of Thm 5.7).  ``rho2=None`` minimizes rho^2.
    K1, K2: (r, r_e, m, n) as in DescriptorDesign (for "same" the [i, i] entries are used)."""
    data = uncertain_descriptor_data(model, dE)
    n, m = model.n_states, data.B.shape[1]
    L = data.Al.shape[0]
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    Sq = psd_sqrt(weight("Q", Q, n))
    pairs = _pairs(model, pairing)
    theorem = "Theorem 5.8 (eq. 5.77-5.79)" if pairing == "same" else "Theorem 5.7 with common B (eq. 5.58-5.62)"
    prob = LMIProblem(theorem, margin=margin)
    X0 = _xvars(prob, n, "_0")
    Xl = [_xvars(prob, n, f"_{l + 1}") for l in range(L)]
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    ea, ee = _eps(prob, data, pairs)
    from .core import assemble
    from .parametric import box_vertices
    V, Wv = box_vertices(data.theta_box), box_vertices(data.rate_box)
    Z = np.zeros((n, m))
    Kstar = {(i, k): np.hstack([K1[i, k], K2[i, k], np.zeros((m, n))]) for (i, k, _) in pairs}
    for v in V:
        Xv = _Xat(X0, Xl, v)
        prob.lmi("(5.77) S(nu) > 0", f"nu={np.round(v, 4).tolist()}", [[Xv["X11"]], [Xv["X21"], Xv["X22"]]], sense=">")
        for w in Wv:
            for (i, k, g) in pairs:
                rows = _gamma_desc(prob, data, i, k, v, w, Xv, Xl, Kstar[(i, k)], Ar, Dr, Sq, g2, ea, ee, True)
                prob.lmi("(5.78) Gamma*_i(nu,w) < 0", f"i={i + 1},k={k + 1},nu={np.round(v, 4).tolist()},"
                         f"w={np.round(w, 4).tolist()}", assemble(rows), sense="<")
    sz = [n, n, n]
    for l in range(L):
        for (i, k, g) in pairs:
            Al = np.block([[np.zeros((2 * n, 3 * n))],
                           [data.Al[l, i], data.Al[l, i] - data.El[l, k] @ Ar, -data.El[l, k]]])
            if not np.any(Al):
                continue
            P = _mm(_split(Al, sz, sz), _Xblocks(Xl[l]))
            H = _zero_blocks(3, 3)
            for a in range(3):
                for b in range(a + 1):
                    t1, t2 = P[a][b], (P[b][a].T if P[b][a] is not None else None)
                    H[a][b] = t1 if t2 is None else (t2 if t1 is None else t1 + t2)
                if H[a][a] is None:
                    H[a][a] = np.zeros((n, n))
            prob.lmi("(5.79) Pi*_li >= 0", f"l={l + 1},i={i + 1},k={k + 1}", assemble(H), sense=">=")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    return {"theorem": theorem, "rho2": float(sol["rho2"]) if rho2 is None else float(rho2),
            "X0": {k: sol[k + "_0"] if False else sol[f"{k}_0"] for k in X0},
            "Xl": [{k: sol[f"{k}_{l + 1}"] for k in X0} for l in range(L)],
            "info": sol.info, "report": sol.report, "n_lmis": prob.n_lmis}


def descriptor_ilmi(model: DescriptorModel, Ar, Q, *, Dr=None, dE=None, rho2: float = 0.001, sigma: float = 0.05,
                    pairing: str = "same", solver: str = "auto") -> dict:
    """Algorithm 5.1: for factor = 1, 1 - sigma, ... (> 0): fixed-LF gains on the parameter box
    scaled by the factor (``descriptor_robust_fixed``), then Thm 5.8 on the full box with those
    gains (``descriptor_plf_analysis``); stops at the first factor that passes.  Raises
    ILMIFailed (from controllers.lmi.parametric) with the history when none does."""
    import time

    from .core import InfeasibleDesign, NotVerified, SolverFailure
    from .parametric import ILMIFailed
    if not 0 < sigma < 1:
        raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
    history = []
    c = 0
    while 1.0 - c * sigma > 1e-12:
        f = 1.0 - c * sigma
        h = {"c": c, "factor": round(f, 12), "fixed_status": "", "plf_status": ""}
        t0 = time.perf_counter()
        try:
            fixed = descriptor_robust_fixed(model, Ar, Q, Dr=Dr, dE=dE, rho2=rho2, pairing=pairing, theta_scale=f,
                                            solver=solver)
            h["fixed_status"] = "feasible"
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            h["fixed_status"] = type(exc).__name__
            h["fixed_time"] = time.perf_counter() - t0
            history.append(h)
            c += 1
            continue
        h["fixed_time"] = time.perf_counter() - t0
        h["K_max"] = float(np.abs(fixed.K1).max())
        t1 = time.perf_counter()
        try:
            an = descriptor_plf_analysis(model, fixed.K1, fixed.K2, Ar, Q, Dr=Dr, dE=dE, rho2=rho2, pairing=pairing,
                                         solver=solver)
            h["plf_status"] = "feasible"
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            an = None
            h["plf_status"] = type(exc).__name__
        h["plf_time"] = time.perf_counter() - t1
        history.append(h)
        if an is not None:
            return {"design": fixed, "analysis": an, "history": history}
        c += 1
    raise ILMIFailed("Algorithm 5.1 (Thm 5.6 -> Thm 5.8)", history)
