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

from tsfuzzy.models.descriptor import DescriptorModel

from ..blocks import hurwitz, psd_sqrt, weight
from ..core import LMIProblem, assemble, he

__all__ = ["descriptor_hinf_tracking", "DescriptorDesign", "descriptor_control", "check_descriptor_lmis"]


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
    if p.domain is not None and p.domain.state is not None:
        model.check_regular()        # ValueError naming the state where E(x) is singular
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
