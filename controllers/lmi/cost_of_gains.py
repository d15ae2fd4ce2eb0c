"""Fixed-gain analysis of Theorems 3.1 / 3.3 (:func:`guaranteed_cost_of_gains`): the guaranteed
cost J0 that given PDC gains K1, K2 certify, the same LMIs with the gains as data
(:class:`GainCostBound`)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import (
    UncertainPhi,
    hurwitz,
    model_terms,
    uncertainty_terms,
    weight,
)
from .core import LMIProblem, assemble, he
from .relax import UNCERTAINTY_PAIRS, add_double_sum


@dataclass
class GainCostBound:
    """What :func:`guaranteed_cost_of_gains` certifies for given gains (original units of J).

    ``J0 = alpha + a2 * r_energy`` (eq. 3.30) with ``alpha >= x_bar0' P x_bar0``; ``P`` in
    x_bar = (x, x_r) coordinates; ``feasible`` False (and J0 = inf) when no P, a^2 exist;
    ``conditions`` names what was imposed ("relaxation tuan", or "vertices 1, 5, 9" -- a necessary
    condition, so a lower bound of what any completion of the gains certifies)."""
    J0: float
    alpha: float
    a2: float
    P: np.ndarray | None
    feasible: bool
    status: str
    conditions: str
    details: dict = field(default_factory=dict)


def guaranteed_cost_of_gains(model: TSModel, K1, K2, Q, R, Ar, x0, xr0, r_energy: float, *,
                             robust: bool | None = None, relaxation: str = "tuan", rules=None,
                             alpha: float | None = None, uncertainty_pairs: str = "sound",
                             solver: str = "auto", margin: float = 1e-9) -> GainCostBound:
    """Fixed-gain analysis of Theorem 3.1 (nominal) / 3.3 (robust): the smallest guaranteed-cost bound
    J0 = alpha + a^2 int r'r (eq. 3.30) that the *given* gains u = sum_j mu_j (K1_j x + K2_j x_r) (3.10)
    certify, P, a^2 (and eps) free.

    With K fixed, eq. (3.13) (resp. its robust form (3.33)) is linear in P, a^2 and eps in the
    coordinates x_bar = (x, x_r) of eq. (3.12):

        Phi_ij = [[He(P (A_bar_i + B_bar_i K_j)) + Q_bar + K_j' R K_j (+ sum_l eps_il N_ijl' N_ijl), *],
                  [P, -a^2 I]  (+ one S-procedure row M_bar_il' P over -eps_il I per term)] <= 0,
        Q_bar = [[Q, -Q], [-Q, Q]], K_j = [K1_j, K2_j], N_ijl = [N1_il + N2_il K1_j, N2_il K2_j],

    relaxed over the rules by ``relaxation`` (Lemma A.1, "tuan", as the thesis), and
    alpha >= x_bar0' P x_bar0 (3.26); minimized: alpha + a^2 r_energy (or a^2 alone when ``alpha`` is
    given, e.g. a printed value: the smallest J0 with that alpha).  The I/a^2 channel on all 2n
    augmented states is eq. (3.13)'s (``reference_channel="thesis"`` of
    :func:`guaranteed_cost_tracking`).  Any design of that function has J0 >= this bound for its own gains.

    Parameters
    ----------
    K1, K2 : (r, m, n) gains on x and x_r (K2_j = -K1_j for the law u = K_j (x - x_r) of [92]).
    rules : optional rule indices (0-based).  Then only the vertex conditions Phi_ii <= 0 of those
        rules are imposed and K1, K2 hold their gains only, ``(len(rules), m, n)``: at mu = e_i the
        double sum is Phi_ii, so every relaxation implies them -- the result is a *lower bound* of what
        any completion of the gains (e.g. the rules a text does not print) can certify.
    alpha : optional fixed alpha (> 0): minimize a^2 subject to x_bar0' P x_bar0 <= alpha.
    uncertainty_pairs : "sound" (each pair term keeps its S-procedure row) or the printed "thesis" form.

    Returns
    -------
    GainCostBound: a certified bound (its P passed the engine's numpy check of every LMI), the minimum to
    the engine's accuracy (within 1e-3 when it falls back to level bisection); J0 = inf and ``feasible``
    False when the LMIs are infeasible or no point passes the check.
    """
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    robust = model_terms(model, "Theorem 3.1/3.3 fixed-gain analysis", robust=robust)
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Q, R, Ar = weight("Q", Q, n), weight("R", R, m), hurwitz("A_r", Ar, n)
    idx = list(range(r)) if rules is None else [int(i) for i in rules]
    if rules is not None and (len(idx) == 0 or len(set(idx)) != len(idx) or min(idx) < 0 or max(idx) >= r):
        raise ValueError(f"rules must be distinct indices in 0..{r - 1}, got {rules!r}")
    K1, K2 = (np.asarray(K, dtype=float) for K in (K1, K2))
    for name, K in (("K1", K1), ("K2", K2)):
        if K.shape != (len(idx), m, n) or not np.all(np.isfinite(K)):
            raise ValueError(f"{name} must be finite of shape {(len(idx), m, n)}, got {K.shape}")
    x0, xr0 = (np.asarray(v, dtype=float).reshape(-1) for v in (x0, xr0))
    if x0.size != n or xr0.size != n:
        raise ValueError(f"x0 and xr0 must have {n} entries, got {x0.size} and {xr0.size}")
    if not (np.isfinite(r_energy) and r_energy >= 0):
        raise ValueError(f"r_energy must be a non-negative number, got {r_energy!r}")
    if alpha is not None and not (np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha must be a positive number, got {alpha!r}")
    N = 2 * n
    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))   # P, a^2, J0 scale by s
    Qs, Rs = Q / s, R / s
    theorem = f"{'Theorem 3.3' if robust else 'Theorem 3.1'} fixed-gain guaranteed-cost analysis"
    prob = LMIProblem(theorem, margin=margin)
    P = prob.sym("P", N)
    a2 = prob.scalar("a2")
    prob.lmi("P > 0", "P", P, sense=">")
    xb = np.concatenate([x0, xr0]).reshape(-1, 1)
    al = prob.scalar("alpha") if alpha is None else alpha / s
    prob.lmi("(3.26) alpha >= x_bar0' P x_bar0", "x0", [[al - xb.T @ P @ xb]], sense=">=")
    Qb = np.block([[Qs, -Qs], [-Qs, Qs]])
    L = model.norm_bounded.n_terms if robust else 0
    eps = [[prob.scalar(f"eps_{i + 1}_{l + 1}") for l in range(L)] for i in range(r)]
    for i in idx:
        for l in range(L):
            prob.lmi("eps > 0", f"{i + 1},{l + 1}", [[eps[i][l]]], sense=">")
    pos = {i: k for k, i in enumerate(idx)}

    def phi(i, j):
        Kb = np.hstack([K1[pos[j]], K2[pos[j]]])
        Ab = np.block([[model.A[i], np.zeros((n, n))], [np.zeros((n, n)), Ar]])
        Bb = np.vstack([model.B[i], np.zeros((n, m))])
        F = he(P @ (Ab + Bb @ Kb)) + Qb + Kb.T @ Rs @ Kb
        rows = []
        for l, (M, N1, N2) in enumerate(uncertainty_terms(model, i) if robust else []):
            Nl = np.hstack([N1 + N2 @ K1[pos[j]], N2 @ K2[pos[j]]])
            F = F + eps[i][l] * (Nl.T @ Nl)
            rows.append((None, np.vstack([M, np.zeros((n, M.shape[1]))]).T @ P, eps[i][l], M.shape[1]))
        head = [[F], [P, -a2 * np.eye(N)]]
        return UncertainPhi(head, rows) if robust else assemble(head)

    if rules is None:
        add_double_sum(prob, r, phi, relaxation=relaxation, pairs=model.rule_base.coactive_pairs(),
                       uncertainty_pairs=uncertainty_pairs)
        conditions = f"relaxation {relaxation}"
    else:
        for i in idx:
            c = phi(i, i)
            prob.lmi("Phi_ii <= 0 (vertex)", f"i={i + 1}", c.matrix() if robust else c, sense="<=")
        conditions = "vertices " + ", ".join(str(i + 1) for i in idx)
    prob.minimize(al + a2 * r_energy if alpha is None else a2)
    sol = prob.solve(solver, raise_on_fail=False)
    if sol["a2"] is None or not sol.report.passed:      # infeasible, or no point passing the numpy check
        return GainCostBound(np.inf, np.nan, np.nan, None, False, sol.info.status, conditions)
    alpha_v = s * (float(sol["alpha"]) if alpha is None else alpha / s)
    a2_v = s * float(sol["a2"])
    Pv = s * np.asarray(sol["P"])
    return GainCostBound(alpha_v + a2_v * r_energy, alpha_v, a2_v, Pv, True, sol.info.status, conditions,
                         {"x0_P_x0": float((xb.T @ Pv @ xb).item()), "cost_scale": s})


# ------------------------------------------------------------------ design record (lmi.registry)
