"""Closed-loop analysis of given gains u = sum_j mu_j K_j x (G_ij = A_i + B_i K_j).

* ``analyze_quadratic`` -- common P > 0 with G_ij^T P + P G_ij < 0 (relaxed); optional decay
  rate alpha (adds 2 alpha P), and ``max_decay_rate_analysis`` bisects it.
* ``analyze_slack`` -- thesis Theorem A.1 (eq. A.9-A.11): P > 0, symmetric Q_ij with
  Lambda_ii^T P + P Lambda_ii + Q_ii + D P D < 0, Lambda_ij^T P + P Lambda_ij + Q_ij <= 0 (i < j),
  [Q_ij] > 0, Lambda_ii = G_ii, Lambda_ij = (G_ij + G_ji)/2.  The thesis writes
  tau = -sum mu_i K_i x, G_ij = A_i - B_i K_j; with this package's sign u = +K x it is
  A_i + B_i K_j.  D is a given matrix (default none).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import UncertainPhi, epsilon_names, epsilon_vars, model_terms, rule_independent_terms, uncertainty_terms
from .blocks import operating_point as _operating_point
from .core import LMIProblem, Parameter, he
from .decay import _bisect
from .relax import add_double_sum
from .result import DesignResult, finish
from .stability import _op_extras, _scale

__all__ = ["analyze_quadratic", "max_decay_rate_analysis", "analyze_slack"]


def _closed_loop(model: TSModel, K) -> np.ndarray:
    K = np.asarray(K, dtype=float)
    if K.shape != (model.n_rules, model.n_inputs, model.n_states):
        raise ValueError(f"gains must have shape {(model.n_rules, model.n_inputs, model.n_states)}, got {K.shape}")
    return model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, K)   # G[i, j] = A_i + B_i K_j


def _analysis_problem(model, K, relaxation, theorem, alpha=None, margin=1e-6, robust=False):
    G = _closed_loop(model, K)
    K = np.asarray(K, dtype=float)
    n, r = model.n_states, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    P = prob.sym("P", n)
    prob.lmi("P >= I (normalization)", "P", P - np.eye(n), sense=">=")
    eps = epsilon_vars(prob, model, per_rule=False, eq="(A.13)") if robust else None

    def phi(i, j):
        F = he(G[i, j].T @ P)
        if alpha is not None:
            F = F + 2 * alpha * P
        if not robust:
            return F
        # He(P M Delta N) <= eps N'N + P M M' P / eps (Appendix A, eq. A.13-A.14), by a Schur complement
        terms = uncertainty_terms(model, i)
        for (M, N1, N2), e in zip(terms, eps):
            Nij = N1 + N2 @ K[j]
            F = F + e * (Nij.T @ Nij)
        # rows M_il^T P kept per (i, j) in the pair conditions (relax.add_double_sum); summed only for
        # an M_l common to the rules (then the summed row is exact)
        common = rule_independent_terms(model, "M")
        return UncertainPhi([[F]], [(("M", l) if common[l] else None, M.T @ P, e, M.shape[1])
                                    for l, ((M, _, _), e) in enumerate(zip(terms, eps))])

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="G_ii' P + P G_ii < 0",
                   eq_ij="G_ij' P + P G_ij pair condition", pairs=model.rule_base.coactive_pairs())
    return prob


def _analysis_terms(model, theorem, robust, operating_point, can_robust=True):
    robust = model_terms(model, theorem, robust=robust, can_robust=can_robust, affine=True,
                         operating_point=operating_point)
    op = None if operating_point is None else _operating_point(model, operating_point)
    law, extras = _op_extras(model, op)
    return robust, op, law, extras


def analyze_quadratic(model: TSModel, K, *, alpha: float | None = None, robust: bool | None = None,
                      operating_point=None, relaxation: str = "tanaka_wang", solver: str = "auto") -> DesignResult:
    """Is there a common P proving stability (decay rate ``alpha`` if given) of given gains?

    Norm-bounded uncertainty is included (S-procedure, eq. A.13-A.14) unless ``robust=False``; an
    ``operating_point`` x_d (required for affine models) analyses the error e = x - x_d of
    Appendix A (eq. A.8)."""
    theorem = "Quadratic stability analysis (common P)" + ("" if alpha is None else f", decay rate {alpha}")
    robust, op, law, extras = _analysis_terms(model, theorem, robust, operating_point)
    sol = _analysis_problem(model, K, relaxation, theorem, alpha=alpha, robust=robust).solve(solver)
    return finish(sol, model, theorem=theorem + (", robust" if robust else ""), method="analysis", law=law,
                  gains={"K": np.asarray(K, float)}, Y=None, lyapunov={"P": sol["P"]},
                  bound={"kind": "decay_rate" if alpha else "stable", "value": float(alpha or 0.0)},
                  params={"relaxation": relaxation, "alpha": alpha, "robust": robust},
                  eps=epsilon_names(model, False) if robust else None, extras=extras)


def max_decay_rate_analysis(model: TSModel, K, *, robust: bool | None = None, operating_point=None,
                            relaxation: str = "tanaka_wang", rel_tol: float = 1e-3, solver: str = "auto",
                            max_rate: float = 1e6) -> DesignResult:
    """Largest decay rate a common P certifies for given gains (bisection)."""
    theorem = "Decay-rate analysis of given gains (common P, bisection)"
    robust, op, law, extras = _analysis_terms(model, theorem, robust, operating_point)

    def build():
        a = Parameter("alpha")
        return _analysis_problem(model, K, relaxation, theorem, alpha=a, robust=robust), a

    (alpha, sol), hi, _, _, search = _bisect(build, 0.0, 1.0, rel_tol, solver, max_rate)
    return finish(sol, model, theorem=theorem, method="analysis-decay", law=law, gains={"K": np.asarray(K, float)},
                  Y=None, lyapunov={"P": sol["P"]},
                  bound={"kind": "decay_rate", "value": float(alpha), "infeasible_above": float(hi)},
                  params={"relaxation": relaxation, "rel_tol": rel_tol, "robust": robust},
                  eps=epsilon_names(model, False) if robust else None, extras=extras)


def analyze_slack(model: TSModel, K, *, D=None, robust: bool | None = None, operating_point=None,
                  solver: str = "auto") -> DesignResult:
    """Thesis Theorem A.1 (eq. A.9-A.11) for given gains (slack matrices Q_ij).

    Theorem A.1 is stated for the nominal error system (A.8): an uncertain model needs
    ``robust=False`` (analysis of the nominal model, recorded in the result); affine models need the
    ``operating_point`` x_d of eq. (A.7)."""
    theorem = "Theorem A.1 (eq. A.9-A.11)"
    robust, op, law, extras = _analysis_terms(model, theorem, robust, operating_point, can_robust=False)
    G = _closed_loop(model, K)
    n, r = model.n_states, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model))
    P = prob.sym("P", n)
    prob.lmi("P >= I (normalization)", "P", P - np.eye(n), sense=">=")
    Qs = {(i, j): prob.sym(f"Q{i + 1}{j + 1}", n) for i in range(r) for j in range(i, r)}
    Dm = None if D is None else np.asarray(D, dtype=float)
    for i in range(r):
        F = he(G[i, i].T @ P) + Qs[(i, i)]
        if Dm is not None:
            F = F + Dm @ P @ Dm
        prob.lmi("(A.9) Lambda_ii' P + P Lambda_ii + Q_ii + DPD < 0", f"i={i + 1}", F, sense="<")
        for j in range(i + 1, r):
            Lam = 0.5 * (G[i, j] + G[j, i])
            prob.lmi("(A.10) Lambda_ij' P + P Lambda_ij + Q_ij <= 0", f"i={i + 1},j={j + 1}",
                     he(Lam.T @ P) + Qs[(i, j)], sense="<=")
    big = [[Qs[(min(i, j), max(i, j))] for j in range(i + 1)] for i in range(r)]
    prob.lmi("(A.11) [Q_ij] > 0", "all", big, sense=">")
    sol = prob.solve(solver)
    return finish(sol, model, theorem=theorem + ("" if model.norm_bounded is None and model.parametric is None
                                                 else " (nominal model)"),
                  method="analysis-slack", law=law, gains={"K": np.asarray(K, float)}, Y=None,
                  lyapunov={"P": sol["P"]}, bound={"kind": "stable", "value": float("nan")},
                  params={"D": Dm, "robust": False}, extras=extras)
