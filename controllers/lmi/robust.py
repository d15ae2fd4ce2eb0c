"""Robust stabilization with norm-bounded uncertainty: thesis Theorem 4.1 (eq. 4.5-4.6) and
Theorem 2.1 (eq. 2.46).

Model (4.2)/(2.43) with [dA_i dB_i] = sum_l M_il Delta_il [N_i1l N_i2l] and PDC u = sum mu_j K_j x.
In Y = P^-1, W_j = K_j Y coordinates (the congruence of Appendix A, eq. A.19-A.20):

    Phi_ij = [[He(A_i Y + B_i W_j) + sum_l eps_l M_il M_il^T, *],
              [N_i1l Y + N_i2l W_j (stacked over l),           -diag(eps_l I)]]

(the thesis writes the eps_l M_il^T part as extra Schur rows [eps_l M_il^T, -eps_l I]; their
Schur complement is exactly eps_l M_il M_il^T).  Theorem 4.1 shares eps_l over the rules;
Theorem 2.1 has one diagonal eps_i per rule (``epsilon="per_rule"``).  The conditions are
homogeneous in (Y, W, eps), so Y >= I normalizes them, and the gain bound max ||W_j|| is
minimized as in ``stabilize``.
"""
from __future__ import annotations

import numpy as np

from models.ts_model import TSModel

from .blocks import epsilon_vars, gain_limit, gains_from, uncertainty_terms, with_uncertainty
from .core import LMIProblem, assemble, he
from .relax import add_double_sum
from .result import DesignResult
from .stability import _scale

__all__ = ["robust_stabilize"]


def robust_stabilize(model: TSModel, *, epsilon: str = "shared", relaxation: str = "tuan", gain_limits=None,
                     solver: str = "CLARABEL", margin: float = 1e-6) -> DesignResult:
    """Theorem 4.1 (``epsilon="shared"``) or Theorem 2.1 (``epsilon="per_rule"``)."""
    if model.norm_bounded is None:
        raise ValueError(f"robust stabilization needs norm-bounded uncertainty; model {model.name!r} has none")
    if epsilon not in ("shared", "per_rule"):
        raise ValueError(f"epsilon must be 'shared' (Thm 4.1) or 'per_rule' (Thm 2.1), got {epsilon!r}")
    per_rule = epsilon == "per_rule"
    theorem = "Theorem 2.1 (eq. 2.46)" if per_rule else "Theorem 4.1 (eq. 4.5-4.6)"
    eq = "(2.46)" if per_rule else "(4.5)"
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    W = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    prob.lmi("Y >= I (normalization)", "Y", Y - np.eye(n), sense=">=")
    eps = epsilon_vars(prob, model, per_rule=per_rule, eq=eq)

    def phi(i, j):
        rows = [[he(model.A[i] @ Y + model.B[i] @ W[j])]]
        return assemble(with_uncertainty(rows, uncertainty_terms(model, i), eps[i] if per_rule else eps, Y, W[j]))

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii=f"{eq} phi_ii < 0",
                   eq_ij=f"{'(2.46)' if per_rule else '(4.6)'} pair condition",
                   pairs=model.rule_base.coactive_pairs())
    tk = prob.scalar("gain_bound")
    for j, Wj in enumerate(W):
        prob.lmi("||W_j|| <= t", f"j={j + 1}", [[tk * np.eye(m)], [Wj.T, tk * np.eye(n)]], sense=">=")
    if gain_limits is not None:
        gain_limit(prob, Y, W, *gain_limits)
    prob.minimize(tk)
    sol = prob.solve(solver)
    K = gains_from([sol[f"X{j + 1}"] for j in range(r)], sol["Y"])
    eps_v = (np.array([[float(e.value) for e in row] for row in eps]) if per_rule
             else np.array([float(e.value) for e in eps]))
    return DesignResult(theorem=theorem, method="robust", law="regulation", gains={"K": K},
                        lyapunov={"P": np.linalg.inv(sol["Y"]), "eps": eps_v},
                        bound={"kind": "stable", "value": float("nan"), "gain_bound": float(sol["gain_bound"])},
                        params={"epsilon": epsilon, "relaxation": relaxation, "gain_limits": gain_limits},
                        info=sol.info, report=sol.report, model=model)
