"""Robust descriptor H-infinity tracking with a parametric Lyapunov function: thesis Sec. 5.6,
Theorems 5.7 and 5.8, for given gains K*_jk (the inequalities are LMIs in X0, X_l once the gains
are fixed; Algorithm 5.1 supplies them, ``ilmi.py``).

V = x*' E*' X(theta)^-1 x* (5.57), X(theta) = X0 + sum_l theta_l X_l, each X of the block form
(5.35).  Conditions, at every vertex nu of the parameter box V (5.33) and w of the rate box W
(5.34):

* (5.58)/(5.77) S(nu) > 0;
* (5.59)-(5.60) Gamma*_ijk(nu, w) < 0 and the Tuan pairs (general B_i(theta), dB: Theorem 5.7),
  or (5.78) Gamma*_i(nu, w) < 0 (common B, mu^e = mu: Theorem 5.8), where Gamma* is phi* of
  ``uncertain.py`` with X -> X(nu), W* -> K* X(nu) and the rate term -E*(X(w) - X0) in Lambda*
  (the derivative of E*'X^-1(theta), eq. 5.69-5.72);
* (5.61)-(5.62)/(5.79) Pi*_lijk = He((A*_il + B*_il K*_jk) X_l) >= 0 (relaxed like Gamma*): the
  coefficient of theta_l^2 in Gamma* (Lambda* is quadratic in theta through A*(theta) X(theta)),
  so Gamma* is multiconvex in theta and negative on the box when negative at its vertices.
  A*_il = [[0, 0, 0], [0, 0, 0], [A_il, A_il - E_kl A_r, -E_kl]], B*_il = [0; 0; B_il].  Slopes
  with A*_il + B*_il K*_jk = 0 give Pi = 0 and no condition.

The other pairings ("all" with common B, "same" with general B) are the special cases the
thesis says "can be derived in a similar way"; they are the same code with the other condition
list (``uncertain.descriptor_pairs``).  Every analysis is re-checked by
``uncertain.check_descriptor_robust`` on random theta, rates, memberships and Delta.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.descriptor import DescriptorModel

from ..core import LMIProblem, assemble
from .uncertain import X_at, _add, _times_X, check_descriptor_robust, combine, eps_vars, phi_parts, setup, xvars

__all__ = ["descriptor_plf_analysis", "descriptor_fixed_analysis", "PLF_THEOREMS", "descriptor_fastest_mode"]

PLF_THEOREMS = {("all", False): "Theorem 5.7 (eq. 5.58-5.62)",
                ("all", True): "Theorem 5.7 with common B (eq. 5.58-5.62, single sum)",
                ("same", False): "Theorem 5.7 with mu^e = mu (eq. 5.58-5.62 on the rule pairs)",
                ("same", True): "Theorem 5.8 (eq. 5.77-5.79)"}


def _Kstar(K1, K2, g, m, n):
    return np.hstack([K1[g], K2[g], np.zeros((m, n))])


def _pi(data, i, k, l, Kst, Xl, Ar, n):
    """Pi*_l for plant rule i, E-rule k and gain K* (None when A*_il + B*_il K* = 0)."""
    Al = np.zeros((3 * n, 3 * n))
    Al[2 * n:, :n] = data.Al[l, i]
    Al[2 * n:, n:2 * n] = data.Al[l, i] - data.El[l, k] @ Ar
    Al[2 * n:, 2 * n:] = -data.El[l, k]
    Al[2 * n:] += data.Bl[l, i] @ Kst
    if not np.any(Al):
        return None
    P = [_times_X(blk, Xl, n) for blk in np.split(Al, 3, axis=0)]
    H = [[None] * 3 for _ in range(3)]
    for a in range(3):
        for b in range(a + 1):
            H[a][b] = _add(P[a][b], None if P[b][a] is None else P[b][a].T)
        if H[a][a] is None:
            H[a][a] = np.zeros((n, n))
    return assemble(H)


def descriptor_plf_analysis(model: DescriptorModel, K1, K2, Ar, Q, *, Dr=None, dE=None, rho2: float | None = None,
                            pairing: str | None = None, common_B: bool | None = None, solver: str = "auto",
                            margin: float = 1e-6, x_bound: float | None = 1e9, n_samples: int = 300) -> dict:
    """Theorem 5.7 / 5.8 for fixed gains K1, K2 of shape (r, r_e, m, n) (as in DescriptorDesign;
    for pairing "same" the entries [j, j] are used): find X0, X_l.  ``rho2=None`` minimizes rho^2.

    Returns {"theorem", "rho2", "X0", "Xl", "info", "report", "n_lmis", "sample_check"}; the
    sample check (``check_descriptor_robust`` with X(theta)) is part of the result, not of
    ``report`` (the solver's numpy verification of every LMI)."""
    from ..parametric import box_vertices
    if rho2 is not None and not rho2 > 0:
        raise ValueError(f"rho2 must be positive, got {rho2!r}")
    par = getattr(getattr(model, "plant", None), "parametric", None)
    if par is not None and par.rate_box.size == 0:
        raise ValueError(f"model {model.name!r}: the rate box (eq. 5.32) is empty; the parametric Lyapunov "
                         "function needs bounds on d(theta)/dt")
    pairing = pairing or ("same" if model.same_premises else "all")
    data, Ar, Dr, Qm, Sq, common_B, conds = setup(model, Ar, Q, Dr, dE, pairing, common_B)
    n, m, L = model.n_states, data.B0.shape[2], data.Al.shape[0]
    r, re = model.n_rules, model.n_e_rules
    K1, K2 = np.asarray(K1, float), np.asarray(K2, float)
    if K1.shape != (r, re, m, n) or K2.shape != (r, re, m, n):
        raise ValueError(f"K1, K2 must have shape (r={r}, r_e={re}, m={m}, n={n}), got {K1.shape}, {K2.shape}")
    rates = np.asarray(data.rate_box, float)
    theorem = PLF_THEOREMS[(pairing, common_B)]
    prob = LMIProblem(theorem, margin=margin)
    X0 = xvars(prob, n, "_0")
    Xl = [xvars(prob, n, f"_{l + 1}") for l in range(L)]
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    if x_bound is not None:
        for tag, Xd in [("0", X0)] + [(str(l + 1), x) for l, x in enumerate(Xl)]:
            for key in ("X31", "X32", "X33"):
                prob.lmi("|X3.| bound (keeps the problem bounded; not in the thesis)", f"{key}_{tag}",
                         [[x_bound * np.eye(n)], [Xd[key].T, x_bound * np.eye(n)]], sense=">=")
    ea, ee = eps_vars(prob, data, range(r), range(re))

    def gain(g):
        return _Kstar(K1, K2, (g, g) if pairing == "same" else g, m, n)
    eqS = "(5.77)" if theorem.startswith("Theorem 5.8") else "(5.58)"
    eqG = "(5.78) Gamma*" if theorem.startswith("Theorem 5.8") else "(5.59)-(5.60) Gamma*"
    for v in box_vertices(data.theta_box):
        Xv = X_at(X0, Xl, v)
        prob.lmi(f"{eqS} S(nu) > 0", f"nu={np.round(v, 4).tolist()}", [[Xv["X11"]], [Xv["X21"], Xv["X22"]]], sense=">")
        for w in box_vertices(rates):
            cache = {}
            for fam, label, comb, lazy in conds:
                parts = []
                for c, (i, k, g) in comb:
                    if (i, k, g) not in cache:
                        cache[(i, k, g)] = phi_parts(data, i, k, v, w, Xv, Xl, gain(g), Ar, Dr, Sq, ea, ee, True)
                    parts.append((c, cache[(i, k, g)]))
                prob.lmi(f"{eqG} {fam.replace('phi*', 'Gamma*')} < 0",
                         f"{label},nu={np.round(v, 4).tolist()},w={np.round(w, 4).tolist()}",
                         combine(parts, g2), sense="<", lazy=lazy)
    eqP = "(5.79) Pi*_li >= 0" if theorem.startswith("Theorem 5.8") else "(5.61)-(5.62) Pi*_l >= 0"
    for l in range(L):
        for fam, label, comb, lazy in conds:
            terms = [(c, _pi(data, i, k, l, gain(g), Xl[l], Ar, n)) for c, (i, k, g) in comb]
            terms = [(c, t) for c, t in terms if t is not None]
            if not terms:
                continue
            M = sum((c * t for c, t in terms[1:]), terms[0][0] * terms[0][1])
            prob.lmi(f"{eqP} ({fam.replace('phi*', 'Pi*')})", f"l={l + 1},{label}", M, sense=">=")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    rv = float(sol["rho2"]) if rho2 is None else float(rho2)
    X0v = {k: sol[f"{k}_0"] for k in X0}
    Xlv = [{k: sol[f"{k}_{l + 1}"] for k in X0} for l in range(L)]
    check = check_descriptor_robust(model, K1, K2, X0v, Xlv, Ar, Qm, Dr, rv, dE=dE, pairing=pairing,
                                    n_samples=n_samples)
    return {"theorem": theorem, "rho2": rv, "X0": X0v, "Xl": Xlv, "info": sol.info, "report": sol.report,
            "n_lmis": prob.n_lmis, "sample_check": check, "pairing": pairing, "common_B": common_B}


def descriptor_fixed_analysis(model: DescriptorModel, K1, K2, Ar, Q, *, Dr=None, dE=None, rho2: float | None = None,
                              pairing: str | None = None, common_B: bool | None = None, theta_scale: float = 1.0,
                              solver: str = "auto", margin: float = 1e-6, x_bound: float | None = 1e9) -> dict:
    """The fixed-LF Theorems 5.3-5.6 for *given* gains (W*_jk = K*_jk X is then linear in X): is
    there a constant X (5.35) for these gains on the parameter box scaled by ``theta_scale``?
    ``rho2=None`` minimizes rho^2.  Used to place printed gains (which box, which level)."""
    from ..parametric import box_vertices
    from .uncertain import FIXED_THEOREMS
    pairing = pairing or ("same" if model.same_premises else "all")
    data, Ar, Dr, Qm, Sq, common_B, conds = setup(model, Ar, Q, Dr, dE, pairing, common_B)
    n, m = model.n_states, data.B0.shape[2]
    r, re = model.n_rules, model.n_e_rules
    K1, K2 = np.asarray(K1, float), np.asarray(K2, float)
    if K1.shape != (r, re, m, n) or K2.shape != (r, re, m, n):
        raise ValueError(f"K1, K2 must have shape (r={r}, r_e={re}, m={m}, n={n}), got {K1.shape}, {K2.shape}")
    theorem = FIXED_THEOREMS[(pairing, common_B)] + " for given gains"
    prob = LMIProblem(theorem, margin=margin)
    X = xvars(prob, n, "")
    g2 = prob.scalar("rho2") if rho2 is None else float(rho2)
    prob.lmi("S > 0", "S", [[X["X11"]], [X["X21"], X["X22"]]], sense=">")
    if x_bound is not None:
        for key in ("X31", "X32", "X33"):
            prob.lmi("|X3.| bound (keeps the problem bounded; not in the thesis)", key,
                     [[x_bound * np.eye(n)], [X[key].T, x_bound * np.eye(n)]], sense=">=")
    ea, ee = eps_vars(prob, data, range(r), range(re))
    for v in box_vertices(np.asarray(data.theta_box) * theta_scale):
        cache = {}
        for fam, label, comb, lazy in conds:
            parts = []
            for c, (i, k, g) in comb:
                if (i, k, g) not in cache:
                    gs = (g, g) if pairing == "same" else g
                    cache[(i, k, g)] = phi_parts(data, i, k, v, None, X, None, _Kstar(K1, K2, gs, m, n), Ar, Dr, Sq,
                                                 ea, ee, True)
                parts.append((c, cache[(i, k, g)]))
            prob.lmi(f"{fam}(nu) < 0", f"{label},nu={np.round(v, 4).tolist()}", combine(parts, g2), sense="<",
                     lazy=lazy)
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    return {"theorem": theorem, "rho2": float(sol["rho2"]) if rho2 is None else float(rho2),
            "X": {k: sol[k] for k in X}, "info": sol.info, "report": sol.report, "theta_scale": theta_scale}


def descriptor_fastest_mode(model: DescriptorModel, K1) -> dict:
    """max |lambda| of the descriptor closed loops E_k(nu)^-1 (A_i(nu) + B_i(nu) K1_jk) (error
    dynamics, every rule/E-rule/gain index and theta vertex): the mode the integration step must
    resolve (``controllers.stepsize.required_step``).  K1: (r, r_e, m, n)."""
    import itertools
    p = model.plant
    par = p.parametric
    K1 = np.asarray(K1, float)
    thetas = [None] if par is None else [np.array(v) for v in itertools.product(*par.theta_box.tolist())]
    best, where = 0.0, None
    for th in thetas:
        A, B = (p.A, p.B) if th is None else par.at(p.A, p.B, th)
        E = model.E if th is None or model.E_param is None else model.E + np.tensordot(th, model.E_param, axes=1)
        for i in range(p.n_rules):
            for k in range(model.n_e_rules):
                for j in range(p.n_rules):
                    lam = np.abs(np.linalg.eigvals(np.linalg.solve(E[k], A[i] + B[i] @ K1[j, k]))).max()
                    if lam > best:
                        best, where = float(lam), {"i": i + 1, "k": k + 1, "j": j + 1,
                                                   "theta": None if th is None else th.tolist()}
    return {"lambda_max": best, **(where or {})}
