"""Uncertain T-S descriptor systems (thesis Sec. 5.4-5.5): the data of (5.25)-(5.30), the blocks of
phi*_ijk(nu) / Gamma*_ijk(nu, w) shared by the fixed-LF and the parametric-LF theorems, and the
fixed-Lyapunov-function theorems 5.3-5.6.

Model (5.26): sum_k mu^e_k (E_k(theta) + dE_k) x' = sum_i mu_i ((A_i(theta) + dA_i) x +
(B_i(theta) + dB_i) u + D_i w), A_i(theta) = A_i0 + sum_l theta_l A_il (likewise B_i, E_k),
[dA_i dB_i] = sum_l M_il Delta_il [N_i1l N_i2l], dE_k = sum_l M^e_kl Delta^e_kl N^e_kl (5.27).
Closed loop (5.29) on x* = (e, x_r, e') with K*_jk = [K1_jk, K2_jk, 0].

Conditions, X = [[X11, X21', 0], [X21, X22, 0], [X31, X32, X33]] (5.35), W*_jk = K*_jk X:

    phi*_ijk(nu) = [[He(A*_ik(nu) X + B*_i(nu) W*_jk) + sum eps M* M*', *, *, ...],
                    [D*_ik(nu)', -rho^2 I], [Q^(1/2) [I 0 0] X, 0, -I],
                    [N^a*_i1l X + N^a_i2l W*_jk, 0, 0, -eps^a_il], ...,          (dA, dB of rule i)
                    [N^e*_kl X, [0, N^e_kl D_r], 0, ..., -eps^e_kl], ...]         (dE of E-rule k)

(the printed rows [eps M*'] against -eps are written in their Schur form eps M* M*' in the
(1,1) block; N^a* = [N1, N1, 0]; the dE rows use the re-derived N^e* = [0, N^e A_r, N^e] and
the N^e D_r term on r: dE enters -E_k A_r x_r, -E_k e' and -E_k D_r r, and the printed
N^e* = [0 N^e 0] loses the first two of them).

* Theorem 5.3 (5.36)-(5.38): general B_i(theta), dB; pairing "all" (r_e E-rules with their own
  premises): for every k, phi*_iik < 0 and phi*_iik/(r-1) + (phi*_ijk + phi*_jik)/2 < 0 (i != j),
  at every vertex nu of the parameter box.
* Theorem 5.4 (5.50)-(5.51): common B(theta), dB = 0, pairing "all": phi*_ik(nu) < 0.
* Theorem 5.5 (5.52)-(5.54): general B, pairing "same" (mu^e = mu, r = r_e): phi*_ii, and the
  Tuan pairs with A_i, B_i, E_i, dA_i, dE_i and the gain W*_j.
* Theorem 5.6 (5.55)-(5.56): common B, pairing "same": phi*_i(nu) < 0.

Relaxed sums of conditions whose uncertainty rows differ (phi*_ijk has the rows of rule i,
phi*_jik those of rule j) are assembled on the union of the rows: a row block appears with the
sum of the coefficients of the conditions that have it, on the row and on its -eps diagonal.
This is what the blended sum sum mu_i mu_j phi*_ij is (the rows of rule t carry mu_t both on the
row and on the diagonal, so their Schur complement is mu_t (eps M M' + N'N / eps), the bound on
mu_t dA_t); padding a condition with -eps I rows it does not have would not be.

``check_descriptor_robust`` re-checks a design in numpy without the multipliers: the dissipation
inequality (5.42)/(5.66) with the perturbed matrices, at the box's vertices and on random theta,
rates, memberships and Delta at the vertices of their boxes (the inequality is affine in each
Delta, so its worst case is at a vertex).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tsfuzzy.models.descriptor import DescriptorModel

from ..blocks import hurwitz, psd_sqrt, weight
from ..core import LMIProblem, assemble

__all__ = ["UncertainDescriptor", "uncertain_descriptor_data", "descriptor_robust_fixed", "check_descriptor_robust",
           "descriptor_pairs"]


@dataclass(frozen=True)
class UncertainDescriptor:
    """Data of (5.25)-(5.30): A_i(theta), B_i(theta), E_k(theta) with their theta-slopes, D_i, the
    norm-bounded terms (M, N1, N2) of [dA_i dB_i] per rule and (M, N) of dE_k per E-rule."""

    A0: np.ndarray          # (r, n, n)
    Al: np.ndarray          # (L, r, n, n)
    B0: np.ndarray          # (r, n, m)
    Bl: np.ndarray          # (L, r, n, m)
    E0: np.ndarray          # (re, n, n)
    El: np.ndarray          # (L, re, n, n)
    D: np.ndarray           # (r, n, nw)
    dA: tuple               # per rule i: list of (M (n,p), N1 (p,n), N2 (p,m))
    dE: tuple               # per E-rule k: list of (M (n,p), N (p,n))
    theta_box: np.ndarray
    rate_box: np.ndarray

    @property
    def common_B(self) -> bool:
        """B_i(theta) = B(theta) for every rule and dB = 0 (Thm 5.4/5.6/5.8)."""
        return bool(np.allclose(self.B0, self.B0[0]) and np.allclose(self.Bl, self.Bl[:, :1])
                    and not any(np.any(N2) for terms in self.dA for (_, _, N2) in terms))


def uncertain_descriptor_data(model: DescriptorModel, dE=None) -> UncertainDescriptor:
    """Collect (5.25)-(5.27) from a DescriptorModel: the plant's Parametric (A_il, B_il), ``E_param``
    (E_kl), the plant's NormBounded ([dA dB]) and ``dE`` (a NormBounded over the E-rules, terms
    M (r_e, n, p), N1 (r_e, p, n); or None).  Refuses a model without parametric uncertainty and
    one whose E(x, theta) + dE is singular somewhere on the domain (``check_regular``)."""
    if not isinstance(model, DescriptorModel):
        raise ValueError("descriptor design needs a models.descriptor.DescriptorModel")
    p = model.plant
    par = p.parametric
    if par is None:
        raise ValueError(f"model {p.name!r}: uncertain descriptor design needs parametric uncertainty (eq. 5.25)")
    if p.D is None:
        raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {p.name!r} has none")
    n, r, re, L = p.n_states, p.n_rules, model.n_e_rules, par.n_params
    if L == 0:
        raise ValueError(f"model {p.name!r}: the parametric uncertainty has no parameters (the parameter box, "
                         "eq. 5.31, is empty)")
    if p.domain is not None and p.domain.state is not None:
        model.check_regular(dE=dE)      # ValueError naming where E(x, theta) + dE is singular
    El = np.zeros((L, re, n, n)) if model.E_param is None else model.E_param
    dA = []
    for i in range(r):
        terms = []
        if p.norm_bounded is not None:
            for M, N1, N2 in zip(p.norm_bounded.M, p.norm_bounded.N1, p.norm_bounded.N2):
                if np.any(M[i]) and (np.any(N1[i]) or np.any(N2[i])):
                    terms.append((np.asarray(M[i], float), np.asarray(N1[i], float), np.asarray(N2[i], float)))
        dA.append(terms)
    dEk = []
    for k in range(re):
        terms = []
        if dE is not None:
            for M, N1 in zip(dE.M, dE.N1):
                if np.asarray(M).shape[0] != re:
                    raise ValueError(f"dE must be given per E-rule ({re}), got {np.asarray(M).shape[0]}")
                if np.any(M[k]) and np.any(N1[k]):
                    terms.append((np.asarray(M[k], float), np.asarray(N1[k], float)))
        dEk.append(terms)
    return UncertainDescriptor(p.A, par.A, p.B, par.B, model.E, El, p.D, tuple(dA), tuple(dEk),
                               par.theta_box, par.rate_box)


def descriptor_pairs(model: DescriptorModel, pairing: str, common_B: bool):
    """The conditions as lists of (coefficient, (i, k, g)): plant rule i, E-rule k, gain index g.

    Gains: pairing "all" -> g = (j, k), pairing "same" -> g = j (mu^e = mu, E-rule = plant rule)."""
    r, re = model.n_rules, model.n_e_rules
    if pairing == "same":
        if r != re or not model.same_premises:
            raise ValueError(f"pairing='same' (Thm 5.5/5.6/5.8: mu^e_i = mu_i, r = r_e) needs the E rules to be the "
                             f"plant's rules; got r={r}, r_e={re}, same premises: {model.same_premises}")
        if common_B:
            return [("phi*_i", f"i={i + 1}", [(1.0, (i, i, i))], False) for i in range(r)]
        out = [("phi*_ii", f"i={i + 1}", [(1.0, (i, i, i))], False) for i in range(r)]
        out += [("phi*_ii/(r-1) + (phi*_ij + phi*_ji)/2", f"i={i + 1},j={j + 1}",
                 [(1.0 / (r - 1), (i, i, i)), (0.5, (i, i, j)), (0.5, (j, j, i))], True)
                for i in range(r) for j in range(r) if i != j]
        return out
    if pairing == "all":
        if common_B:
            return [("phi*_ik", f"i={i + 1},k={k + 1}", [(1.0, (i, k, (i, k)))], False)
                    for i in range(r) for k in range(re)]
        out = [("phi*_iik", f"i={i + 1},k={k + 1}", [(1.0, (i, k, (i, k)))], False)
               for k in range(re) for i in range(r)]
        out += [("phi*_iik/(r-1) + (phi*_ijk + phi*_jik)/2", f"i={i + 1},j={j + 1},k={k + 1}",
                 [(1.0 / (r - 1), (i, k, (i, k))), (0.5, (i, k, (j, k))), (0.5, (j, k, (i, k)))], True)
                for k in range(re) for i in range(r) for j in range(r) if i != j]
        return out
    raise ValueError(f"pairing must be 'same' or 'all', got {pairing!r}")


# ------------------------------------------------------------------ block algebra (None = 0)
def _blocks_of(M, n):
    """A numeric (a*n, b*n) matrix as an a x b block list (None for zero blocks)."""
    a, b = M.shape[0] // n, M.shape[1] // n
    return [[(M[x * n:(x + 1) * n, y * n:(y + 1) * n] if np.any(M[x * n:(x + 1) * n, y * n:(y + 1) * n]) else None)
             for y in range(b)] for x in range(a)]


def _add(a, b):
    return b if a is None else (a if b is None else a + b)


def _times_X(Mnum, X, n):
    """Mnum (p, 3n) numeric times X (3x3 block dict of expressions) -> list of 3 (p, n) blocks."""
    Xb = [[X["X11"], X["X21"].T, None], [X["X21"], X["X22"], None], [X["X31"], X["X32"], X["X33"]]]
    out = [None, None, None]
    for c in range(3):
        Mc = Mnum[:, c * n:(c + 1) * n]
        if not np.any(Mc):
            continue
        for b in range(3):
            if Xb[c][b] is not None:
                out[b] = _add(out[b], Mc @ Xb[c][b])
    return out


def _row(blocks, n, p):
    """Horizontal concatenation of three (p, n) blocks (None = 0) as one (p, 3n) expression."""
    acc = None
    for b, blk in enumerate(blocks):
        if blk is None:
            continue
        Pj = np.zeros((n, 3 * n))
        Pj[:, b * n:(b + 1) * n] = np.eye(n)
        acc = _add(acc, blk @ Pj)
    return np.zeros((p, 3 * n)) if acc is None else acc


def X_at(X0, Xl, v):
    """X(nu) = X0 + sum_l nu_l X_l (eq. 5.57), blockwise."""
    out = {}
    for k in X0:
        acc = X0[k]
        for l, vl in enumerate(v):
            if vl != 0:
                acc = acc + float(vl) * Xl[l][k]
        out[k] = acc
    return out


@dataclass
class _Parts:
    H: object               # (3n, 3n) expression: He(A*_cl X) - E*(X(w) - X0) + sum eps M* M*'
    Dt: np.ndarray          # D*' (nw + nr, 3n)
    Y: object               # Q^(1/2) [I 0 0] X  (n, 3n)
    terms: dict             # key -> (row on x* (p, 3n), row on w* (p, nw+nr) or None, eps, p)


def phi_parts(data: UncertainDescriptor, i, k, v, w, X, Xl, gain, Ar, Dr, Sq, eps_a, eps_e, fixed_gain) -> _Parts:
    """The blocks of phi*_ijk(nu) (Thm 5.3-5.6) or Gamma*_ijk(nu, w) (Thm 5.7/5.8) for plant rule i,
    E-rule k at the vertex ``v`` (rate vertex ``w`` with the slopes ``Xl`` for the PLF theorems).

    ``fixed_gain``: ``gain`` is K*_jk = [K1, K2, 0] (numeric, X = X(nu) variables); otherwise it is
    (W1, W2) with W*_jk = [W1, W2, 0] = K*_jk X (variables, X constant)."""
    n = Ar.shape[0]
    nw, nr = data.D.shape[2], Dr.shape[1]
    A = data.A0[i] + np.tensordot(v, data.Al[:, i], axes=1)
    B = data.B0[i] + np.tensordot(v, data.Bl[:, i], axes=1)
    E = data.E0[k] + np.tensordot(v, data.El[:, k], axes=1)
    Z = np.zeros((n, n))
    Astar = np.block([[Z, Z, np.eye(n)], [Z, Ar, Z], [A, A - E @ Ar, -E]])
    Bstar = np.vstack([np.zeros((2 * n, B.shape[1])), B])
    Dstar = np.block([[np.zeros((n, nw)), np.zeros((n, nr))], [np.zeros((n, nw)), Dr], [data.D[i], -E @ Dr]])
    if fixed_gain:
        P = [_times_X(blk, X, n) for blk in np.split(Astar + Bstar @ gain, 3, axis=0)]
    else:
        P = [_times_X(blk, X, n) for blk in np.split(Astar, 3, axis=0)]
        W1, W2 = gain
        P[2][0] = _add(P[2][0], B @ W1)
        P[2][1] = _add(P[2][1], B @ W2)
    Hb = [[None] * 3 for _ in range(3)]
    for a in range(3):
        for b in range(a + 1):
            Hb[a][b] = _add(P[a][b], None if P[b][a] is None else P[b][a].T)
    if Xl is not None and w is not None:     # - E* (X(w) - X0) = -diag(S(w) - S0, 0)   (5.59)
        for l, wl in enumerate(w):
            if wl != 0:
                for (a, b, key) in ((0, 0, "X11"), (1, 0, "X21"), (1, 1, "X22")):
                    Hb[a][b] = _add(Hb[a][b], -float(wl) * Xl[l][key])
    for a in range(3):
        if Hb[a][a] is None:
            Hb[a][a] = Z
    H = assemble(Hb)
    Y = _row([Sq @ X["X11"], Sq @ X["X21"].T, None], n, n)
    terms = {}
    for t, (M, N1, N2) in enumerate(data.dA[i]):
        Ms = np.vstack([np.zeros((2 * n, M.shape[1])), M])
        N1s = np.hstack([N1, N1, np.zeros((N1.shape[0], n))])
        e = eps_a[i][t]
        H = H + e * (Ms @ Ms.T)
        pdim = M.shape[1]
        if fixed_gain:
            Nx = _times_X(N1s + N2 @ gain, X, n)
        else:
            Nx = _times_X(N1s, X, n)
            if np.any(N2):
                Nx[0], Nx[1] = _add(Nx[0], N2 @ gain[0]), _add(Nx[1], N2 @ gain[1])
        terms[("a", i, t)] = (_row(Nx, n, pdim), None, e, pdim)
    for t, (M, N) in enumerate(data.dE[k]):
        Ms = np.vstack([np.zeros((2 * n, M.shape[1])), M])
        Ns = np.hstack([np.zeros((N.shape[0], n)), N @ Ar, N])
        e = eps_e[k][t]
        H = H + e * (Ms @ Ms.T)
        pdim = M.shape[1]
        Nw = np.hstack([np.zeros((N.shape[0], nw)), N @ Dr])
        terms[("e", k, t)] = (_row(_times_X(Ns, X, n), n, pdim), Nw if np.any(Nw) else None, e, pdim)
    return _Parts(H, Dstar.T, Y, terms)


def combine(parts: list, g2) -> object:
    """sum_c coef_c phi_c on the union of the uncertainty rows (module docstring)."""
    keys = []
    for _, pc in parts:
        keys += [key for key in pc.terms if key not in keys]
    csum = sum(c for c, _ in parts)
    H = sum((c * pc.H for c, pc in parts[1:]), parts[0][0] * parts[0][1].H)
    Dt = sum(c * pc.Dt for c, pc in parts)
    Y = sum((c * pc.Y for c, pc in parts[1:]), parts[0][0] * parts[0][1].Y)
    nwr = Dt.shape[0]
    n = Y.shape[0]
    rows = [[H], [Dt, -csum * g2 * np.eye(nwr)], [Y, None, -csum * np.eye(n)]]
    for key in keys:
        have = [(c, pc.terms[key]) for c, pc in parts if key in pc.terms]
        cs = sum(c for c, _ in have)
        Nx = sum((c * t[0] for c, t in have[1:]), have[0][0] * have[0][1][0])
        Nw = None
        if have[0][1][1] is not None:
            Nw = sum(c * t[1] for c, t in have)
        e, pdim = have[0][1][2], have[0][1][3]
        rows.append([Nx, Nw, None] + [None] * (len(rows) - 3) + [-cs * e * np.eye(pdim)])
    return assemble(rows)


def xvars(prob, n, tag):
    return {"X11": prob.sym(f"X11{tag}", n), "X21": prob.var(f"X21{tag}", (n, n)), "X22": prob.sym(f"X22{tag}", n),
            "X31": prob.var(f"X31{tag}", (n, n)), "X32": prob.var(f"X32{tag}", (n, n)),
            "X33": prob.var(f"X33{tag}", (n, n))}


def eps_vars(prob, data, rules, erules):
    ea = {i: [prob.scalar(f"eps_a_{i + 1}_{t + 1}") for t in range(len(data.dA[i]))] for i in rules}
    ee = {k: [prob.scalar(f"eps_e_{k + 1}_{t + 1}") for t in range(len(data.dE[k]))] for k in erules}
    for d in (ea, ee):
        for lst in d.values():
            for e in lst:
                prob.lmi("epsilon > 0", var_name(e), [[e]], sense=">")
    return ea, ee


def var_name(v) -> str:
    """The engine name of a scalar variable (an attribute or a method, depending on the version)."""
    return v.name() if callable(v.name) else v.name


def setup(model, Ar, Q, Dr, dE, pairing, common_B):
    data = uncertain_descriptor_data(model, dE)
    n = model.n_states
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    if Dr.shape[0] != n:
        raise ValueError(f"D_r must have {n} rows, got shape {Dr.shape}")
    Q = weight("Q", Q, n)
    if common_B is None:
        common_B = data.common_B
    elif common_B and not data.common_B:
        raise ValueError("common_B=True (Thm 5.4/5.6/5.8) needs B_i(theta) = B(theta) for every rule and dB = 0")
    conds = descriptor_pairs(model, pairing, common_B)
    return data, Ar, Dr, Q, psd_sqrt(Q), bool(common_B), conds


FIXED_THEOREMS = {("all", False): "Theorem 5.3 (eq. 5.36-5.38)", ("all", True): "Theorem 5.4 (eq. 5.50-5.51)",
                  ("same", False): "Theorem 5.5 (eq. 5.52-5.54)", ("same", True): "Theorem 5.6 (eq. 5.55-5.56)"}


def descriptor_robust_fixed(model: DescriptorModel, Ar, Q, *, Dr=None, dE=None, rho2: float | None = None,
                            pairing: str | None = None, common_B: bool | None = None, theta_scale: float = 1.0,
                            solver: str = "auto", margin: float = 1e-6, x_bound: float | None = 1e9,
                            n_samples: int = 300):
    """Fixed-LF robust descriptor H-infinity tracking, Theorems 5.3-5.6 (module docstring) at the
    vertices of the parameter box scaled by ``theta_scale`` (Algorithm 5.1, Step 5).

    ``pairing``: "same" (mu^e = mu; default when the E premises are the plant's) or "all";
    ``common_B``: default when B_i(theta) are equal and dB = 0.  ``rho2=None`` minimizes rho^2.
    Returns a DescriptorDesign whose ``extras["sample_check"]`` is ``check_descriptor_robust`` on
    the scaled box."""
    from ..parametric import box_vertices
    from .nominal import DescriptorDesign
    if rho2 is not None and not rho2 > 0:
        raise ValueError(f"rho2 must be positive, got {rho2!r}")
    if not 0 < theta_scale <= 1:
        raise ValueError(f"theta_scale must be in (0, 1], got {theta_scale!r}")
    pairing = pairing or ("same" if model.same_premises else "all")
    data, Ar, Dr, Qm, Sq, common_B, conds = setup(model, Ar, Q, Dr, dE, pairing, common_B)
    n, m = model.n_states, data.B0.shape[2]
    theorem = FIXED_THEOREMS[(pairing, common_B)]
    prob = LMIProblem(theorem, margin=margin)
    X = xvars(prob, n, "")
    gidx = sorted({g for _, _, cs, _ in conds for _, (_, _, g) in cs}, key=str)
    W = {g: (prob.var(f"W1_{g}", (m, n)), prob.var(f"W2_{g}", (m, n))) for g in gidx}
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    eq = theorem.split("eq. ")[1].split("-")[0]
    prob.lmi(f"({eq}) S > 0", "S", [[X["X11"]], [X["X21"], X["X22"]]], sense=">")
    if x_bound is not None:
        for key in ("X31", "X32", "X33"):
            prob.lmi("|X3.| bound (keeps the problem bounded; not in the thesis)", key,
                     [[x_bound * np.eye(n)], [X[key].T, x_bound * np.eye(n)]], sense=">=")
    ea, ee = eps_vars(prob, data, range(model.n_rules), range(model.n_e_rules))
    box = np.asarray(data.theta_box) * theta_scale
    for v in box_vertices(box):
        cache = {}
        for fam, label, comb, lazy in conds:
            parts = []
            for c, (i, k, g) in comb:
                if (i, k, g) not in cache:
                    cache[(i, k, g)] = phi_parts(data, i, k, v, None, X, None, W[g], Ar, Dr, Sq, ea, ee, False)
                parts.append((c, cache[(i, k, g)]))
            prob.lmi(f"{fam}(nu) < 0", f"{label},nu={np.round(v, 4).tolist()}", combine(parts, g2), sense="<",
                     lazy=lazy)
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    Xv = {k: sol[k] for k in X}
    S = np.block([[Xv["X11"], Xv["X21"].T], [Xv["X21"], Xv["X22"]]])
    r, re = model.n_rules, model.n_e_rules
    K1, K2 = np.zeros((r, re, m, n)), np.zeros((r, re, m, n))
    for g in gidx:
        Kg = np.linalg.solve(S.T, np.hstack([sol[f"W1_{g}"], sol[f"W2_{g}"]]).T).T
        if pairing == "same":
            K1[g, :], K2[g, :] = Kg[:, :n], Kg[:, n:]     # gain of rule g for every E-rule (mu^e = mu)
        else:
            K1[g], K2[g] = Kg[:, :n], Kg[:, n:]
    rv = float(sol["rho2"]) if rho2 is None else float(rho2)
    eps = {"a": {i: [float(sol[var_name(e)]) for e in lst] for i, lst in ea.items()},
           "e": {k: [float(sol[var_name(e)]) for e in lst] for k, lst in ee.items()}}
    check = check_descriptor_robust(model, K1, K2, Xv, None, Ar, Qm, Dr, rv, dE=dE, pairing=pairing,
                                    n_samples=n_samples, theta_box=box)
    return DescriptorDesign(theorem=theorem, K1=K1, K2=K2, X=Xv, rho2=rv, minimized=rho2 is None,
                            params={"Q": Qm, "Ar": Ar, "Dr": Dr, "pairing": pairing, "common_B": common_B,
                                    "theta_scale": theta_scale, "x_bound": x_bound, "rho2": rho2},
                            info=sol.info, report=sol.report, model=model,
                            extras={"sample_check": check, "eps": eps, "n_lmis": prob.n_lmis})


# ------------------------------------------------------------------ numpy a posteriori check
def _full_X(X):
    X = {k: np.asarray(v, float) for k, v in X.items()}
    n = X["X11"].shape[0]
    Z = np.zeros((n, n))
    return np.block([[X["X11"], X["X21"].T, Z], [X["X21"], X["X22"], Z], [X["X31"], X["X32"], X["X33"]]])


def check_descriptor_robust(model: DescriptorModel, K1, K2, X0, Xl, Ar, Q, Dr, rho2: float, *, dE=None,
                            pairing: str = "same", n_samples: int = 300, seed: int = 0, theta_box=None) -> dict:
    """Independent numpy check of a robust descriptor design, without the S-procedure multipliers.

    At every vertex of the parameter box (and the rate box) and at ``n_samples`` random points
    (theta uniform in the box, rates uniform in the rate box, memberships mu and mu^e on the
    simplex -- mu^e = mu for pairing "same" -- including its vertices, each Delta_il, Delta^e_kl at a
    random vertex of [-1, 1]) it evaluates the blended dissipation inequality (5.42)/(5.66)

        [[He((A*_cl) X(theta)) - E* (X(w) - X0) + X(theta)' Q* X(theta), D*], [D*', -rho^2 I]] < 0

    with A*_cl, D* built from the perturbed blended matrices and u = sum mu_j mu^e_k K*_jk x*, and
    S(theta) > 0.  ``Xl=None``: fixed LF.  Returns the largest eigenvalue of the inequality (and
    where), the smallest of S, and ``passed``."""
    data = uncertain_descriptor_data(model, dE)
    rng = np.random.default_rng(seed)
    n = model.n_states
    r, re = model.n_rules, model.n_e_rules
    L = data.Al.shape[0]
    Ar, Dr, Q = np.asarray(Ar, float), np.atleast_2d(np.asarray(Dr, float)), np.asarray(Q, float)
    K1, K2 = np.asarray(K1, float), np.asarray(K2, float)
    box = np.asarray(data.theta_box if theta_box is None else theta_box, float)
    rates = np.asarray(data.rate_box, float)
    Xf0 = _full_X(X0)
    Xfl = [_full_X(x) for x in Xl] if Xl is not None else [np.zeros_like(Xf0)] * L
    Es = np.diag(np.r_[np.ones(2 * n), np.zeros(n)])
    Qs = np.zeros((3 * n, 3 * n))
    Qs[:n, :n] = Q
    import itertools
    verts = [np.array(v, float) for v in itertools.product(*box.tolist())]
    rverts = [np.array(v, float) for v in itertools.product(*rates.tolist())] if Xl is not None else [np.zeros(L)]
    pts = [(v, w, None) for v in verts for w in rverts]
    for s in range(n_samples):
        mu = np.eye(r)[s % r] if s < r else rng.dirichlet(np.ones(r) * 0.5)
        pts.append((rng.uniform(box[:, 0], box[:, 1]), rng.uniform(rates[:, 0], rates[:, 1]) if Xl is not None
                    else np.zeros(L), mu))
    worst, where, min_S = -np.inf, None, np.inf
    Z = np.zeros((n, n))
    nw, nr = data.D.shape[2], Dr.shape[1]
    for idx, (th, w, mu) in enumerate(pts):
        for rep in range(2 if mu is None else 1):
            m_ = rng.dirichlet(np.ones(r) * 0.5) if mu is None else mu
            me = m_ if pairing == "same" else (rng.dirichlet(np.ones(re) * 0.5) if re > 1 else np.ones(1))
            A = np.einsum("i,ijk->jk", m_, data.A0 + np.tensordot(th, data.Al, axes=1))
            B = np.einsum("i,ijk->jk", m_, data.B0 + np.tensordot(th, data.Bl, axes=1))
            E = np.einsum("k,kij->ij", me, data.E0 + np.tensordot(th, data.El, axes=1))
            D = np.einsum("i,ijk->jk", m_, data.D)
            for i in range(r):
                for (M, N1, N2) in data.dA[i]:
                    dl = rng.choice([-1.0, 1.0], size=M.shape[1])
                    A = A + m_[i] * (M * dl) @ N1
                    B = B + m_[i] * (M * dl) @ N2
            for k in range(re):
                for (M, N) in data.dE[k]:
                    dl = rng.choice([-1.0, 1.0], size=M.shape[1])
                    E = E + me[k] * (M * dl) @ N
            Kc1 = np.einsum("j,k,jkmn->mn", m_, me, K1)
            Kc2 = np.einsum("j,k,jkmn->mn", m_, me, K2)
            Astar = np.block([[Z, Z, np.eye(n)], [Z, Ar, Z], [A, A - E @ Ar, -E]])
            Bstar = np.vstack([np.zeros((2 * n, B.shape[1])), B])
            Ks = np.hstack([Kc1, Kc2, np.zeros_like(Kc1)])
            Dstar = np.block([[np.zeros((n, nw)), np.zeros((n, nr))], [np.zeros((n, nw)), Dr], [D, -E @ Dr]])
            X = Xf0 + sum(t * x for t, x in zip(th, Xfl))
            Xd = sum(t * x for t, x in zip(w, Xfl))
            Acl = Astar + Bstar @ Ks
            F11 = Acl @ X + (Acl @ X).T - Es @ Xd + X.T @ Qs @ X
            F = np.block([[F11, Dstar], [Dstar.T, -rho2 * np.eye(nw + nr)]])
            lam = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
            if lam > worst:
                worst, where = lam, {"point": idx, "theta": th.tolist(), "rate": w.tolist(),
                                     "vertex": mu is None}
            S = X[:2 * n, :2 * n]
            min_S = min(min_S, float(np.linalg.eigvalsh(0.5 * (S + S.T))[0]))
    return {"max_eig": worst, "where": where, "min_eig_S": min_S, "n_points": len(pts),
            "passed": bool(worst < 0 and min_S > 0)}
