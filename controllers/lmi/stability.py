"""Common-Lyapunov stabilization, decay rate, and closed-loop analysis of given gains.

Synthesis (Y = P^-1, X_j = K_j Y):
* ``stabilize`` -- PDC stabilization (Tanaka & Wang 2001, Thm 2.2 in LMI form):
  Y > 0, Phi_ij = He(A_i Y + B_i X_j) < 0 (relaxed).  The LMIs are homogeneous, so Y >= I
  is a normalization, and the solver minimizes t with ||X_j|| <= t: since ||Y^-1|| <= 1 this
  minimizes a bound on max_j ||K_j|| instead of returning an arbitrary (often huge) feasible
  point.
* ``max_decay_rate`` -- the largest alpha with He(A_i Y + B_i X_j) + 2 alpha Y < 0 (so
  ||x(t)|| <= c e^(-alpha t) ||x(0)||), a generalized-eigenvalue problem solved by bisection on a
  compiled problem (alpha a cvxpy Parameter), together with the input constraint of Tanaka &
  Wang (2001, Thm 3.? "constraint on the control input"): Y >= phi^2 I and
  [[Y, X_i^T], [X_i, mu^2 I]] >= 0 give ||u(t)|| <= mu for every ||x(0)|| <= phi; without it the
  rate is unbounded for controllable local models.

Analysis of given gains u = sum_j mu_j K_j x (G_ij = A_i + B_i K_j):
* ``analyze_quadratic`` -- common P > 0 with G_ij^T P + P G_ij < 0 (relaxed); optional decay
  rate alpha (adds 2 alpha P), and ``max_decay_rate_analysis`` bisects it.
* ``analyze_slack`` -- thesis Theorem A.1 (eq. A.9-A.11): P > 0, symmetric Q_ij with
  Lambda_ii^T P + P Lambda_ii + Q_ii + D P D < 0, Lambda_ij^T P + P Lambda_ij + Q_ij <= 0 (i < j),
  [Q_ij] > 0, Lambda_ii = G_ii, Lambda_ij = (G_ij + G_ji)/2.  The thesis writes
  tau = -sum mu_i K_i x, G_ij = A_i - B_i K_j; with this package's sign u = +K x it is
  A_i + B_i K_j.  D is a given matrix (default none).
"""
from __future__ import annotations

import cvxpy as cp
import numpy as np

from models.ts_model import TSModel

from .blocks import gain_limit, gains_from, psd_sqrt, weight
from .core import InfeasibleDesign, LMIProblem, SolverFailure, assemble, he
from .relax import add_double_sum
from .result import DesignResult

__all__ = ["stabilize", "max_decay_rate", "quadratic_cost_regulation", "analyze_quadratic",
           "max_decay_rate_analysis", "analyze_slack"]


def _scale(model: TSModel) -> float:
    return float(max(1.0, max(np.linalg.norm(a, 2) for a in model.A)))


def _stab_problem(model: TSModel, relaxation: str, theorem: str, alpha=None, input_bound=None,
                  gain_limits=None, margin=1e-6):
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    X = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    if input_bound is None:
        prob.lmi("Y >= I (normalization)", "Y", Y - np.eye(n), sense=">=")
    else:
        mu, phi0 = input_bound
        prob.lmi("Y >= phi^2 I (||x(0)|| <= phi)", "Y", Y - phi0 ** 2 * np.eye(n), sense=">=")
        for j in range(r):
            prob.lmi("[[Y, X_j'], [X_j, mu^2 I]] >= 0 (||u|| <= mu)", f"j={j + 1}",
                     [[Y], [X[j], mu ** 2 * np.eye(m)]], sense=">=")

    def phi(i, j):
        F = he(model.A[i] @ Y + model.B[i] @ X[j])
        return F if alpha is None else F + 2 * alpha * Y

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="He(A_i Y + B_i X_i) < 0",
                   eq_ij="He(A_i Y + B_i X_j) pair condition", pairs=model.rule_base.coactive_pairs())
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits)
    return prob, Y, X


def stabilize(model: TSModel, *, relaxation: str = "tanaka_wang", gain_limits=None,
              solver: str = "CLARABEL", margin: float = 1e-6) -> DesignResult:
    """PDC stabilization with a common quadratic Lyapunov function (minimum gain bound)."""
    theorem = "PDC stabilization (Tanaka-Wang Thm 2.2, LMI form)"
    prob, Y, X = _stab_problem(model, relaxation, theorem, gain_limits=gain_limits, margin=margin)
    n, m = model.n_states, model.n_inputs
    tk = prob.scalar("gain_bound")
    for j, Xj in enumerate(X):
        prob.lmi("||X_j|| <= t", f"j={j + 1}", [[tk * np.eye(m)], [Xj.T, tk * np.eye(n)]], sense=">=")
    prob.minimize(tk)
    sol = prob.solve(solver)
    K = gains_from([sol[f"X{j + 1}"] for j in range(model.n_rules)], sol["Y"])
    P = np.linalg.inv(sol["Y"])
    return DesignResult(theorem=theorem, method="stabilize", law="regulation", gains={"K": K},
                        lyapunov={"P": P}, bound={"kind": "stable", "value": float("nan"),
                                                  "gain_bound": float(sol["gain_bound"])},
                        params={"relaxation": relaxation, "gain_limits": gain_limits, "margin": margin},
                        info=sol.info, report=sol.report, model=model)


def quadratic_cost_regulation(model: TSModel, Q, R, x0=None, *, relaxation: str = "tanaka_wang",
                              gain_limits=None, solver: str = "CLARABEL", margin: float = 1e-6) -> DesignResult:
    """Guaranteed quadratic cost for regulation (Theorem 3.2 with x_r = 0, r = 0):
    J = int_0^inf x'Qx + u'Ru dt <= x(0)' P x(0) for u = sum mu_j K_j x, from

        [[He(A_i Y + B_i X_j), *, *], [Q^(1/2) Y, -I, *], [R^(1/2) X_j, 0, -I]] < 0  (relaxed)

    minimizing sum_k x0_k' Y^-1 x0_k through [[alpha_k, x0_k'], [x0_k, Y]] >= 0.  ``x0`` is one
    initial state (n,) or several (n, K); the default, the identity, minimizes trace(P), whose
    minimizer for one rule is the Riccati solution (the LQR cross-check of the tests).
    """
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Q = weight("Q", Q, n)
    R = weight("R", R, m)
    X0 = np.eye(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n, -1)
    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))
    Sq, Sr = psd_sqrt(Q / s), psd_sqrt(R / s)
    theorem = "Quadratic-cost PDC regulation (Thm 3.2 with x_r = 0)"
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    X = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    alphas = [prob.scalar(f"alpha{k + 1}") for k in range(X0.shape[1])]
    for k, a in enumerate(alphas):
        prob.lmi("[[alpha_k, x0_k'], [x0_k, Y]] >= 0", f"k={k + 1}", [[a * np.ones((1, 1))], [X0[:, k:k + 1], Y]],
                 sense=">=")

    def phi(i, j):
        return assemble([[he(model.A[i] @ Y + model.B[i] @ X[j])], [Sq @ Y, -np.eye(n)],
                         [Sr @ X[j], None, -np.eye(m)]])

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="cost phi_ii < 0", eq_ij="cost pair condition",
                   pairs=model.rule_base.coactive_pairs())
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits)
    prob.minimize(sum(alphas))
    sol = prob.solve(solver)
    K = gains_from([sol[f"X{j + 1}"] for j in range(r)], sol["Y"])
    P = s * np.linalg.inv(sol["Y"])
    costs = [float(X0[:, k] @ P @ X0[:, k]) for k in range(X0.shape[1])]
    bound = {"kind": "J0" if X0.shape[1] == 1 else "sum_J0", "value": float(sum(costs)), "per_x0": costs}
    return DesignResult(theorem=theorem, method="quadratic-cost", law="regulation", gains={"K": K},
                        lyapunov={"P": P}, bound=bound,
                        params={"Q": Q, "R": R, "x0": X0, "relaxation": relaxation, "gain_limits": gain_limits},
                        info=sol.info, report=sol.report, model=model)


def _bisect(build, lo: float, hi: float, rel_tol: float, solver: str, max_hi: float):
    """Largest alpha in [lo, hi] for which build(alpha) is feasible; grows hi while feasible."""
    prob, par = build()

    def feasible(a):
        par.value = a
        sol = prob.solve(solver, raise_on_fail=False)
        return sol.info.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and sol.report.passed, sol

    ok, sol = feasible(lo)
    if not ok:
        raise InfeasibleDesign(prob.theorem, sol.info.status, [("conditions at the lower bracket "
                                                                  f"alpha = {lo}", 1.0)])
    best = (lo, sol)
    while True:
        ok, s2 = feasible(hi)
        if not ok:
            break
        best = (hi, s2)
        lo, hi = hi, 2 * hi
        if hi > max_hi:
            raise SolverFailure(prob.theorem, "unbounded", f"decay rate feasible beyond {lo:.3g}; "
                                "add an input constraint (mu, phi)")
    while hi - lo > rel_tol * max(hi, 1e-12):
        mid = 0.5 * (lo + hi)
        ok, s2 = feasible(mid)
        if ok:
            lo, best = mid, (mid, s2)
        else:
            hi = mid
    return best, hi, prob, par


def max_decay_rate(model: TSModel, mu: float | None, phi: float | None, *, relaxation: str = "tanaka_wang",
                   rel_tol: float = 1e-3, gain_limits=None, solver: str = "CLARABEL", max_rate: float = 1e6,
                   margin: float = 1e-6) -> DesignResult:
    """Maximum decay rate alpha with ||u|| <= mu for ||x(0)|| <= phi (bisection on alpha)."""
    if mu is None or phi is None:
        raise ValueError("the maximum decay rate needs an input constraint: give mu (input bound) "
                         "and phi (initial-state radius)")
    if not (mu > 0 and phi > 0):
        raise ValueError(f"mu and phi must be positive, got mu={mu!r}, phi={phi!r}")
    theorem = "Maximum decay rate with input constraint (Tanaka-Wang, GEVP by bisection)"

    def build():
        a = cp.Parameter(nonneg=True, name="alpha")
        prob, Y, X = _stab_problem(model, relaxation, theorem, alpha=a, input_bound=(mu, phi),
                                   gain_limits=gain_limits, margin=margin)
        return prob, a

    (alpha, sol), hi, prob, _ = _bisect(build, 0.0, 1.0, rel_tol, solver, max_rate)
    K = gains_from([sol[f"X{j + 1}"] for j in range(model.n_rules)], sol["Y"])
    return DesignResult(theorem=theorem, method="decay", law="regulation", gains={"K": K},
                        lyapunov={"P": np.linalg.inv(sol["Y"])},
                        bound={"kind": "decay_rate", "value": float(alpha), "infeasible_above": float(hi),
                               "mu": float(mu), "phi": float(phi)},
                        params={"relaxation": relaxation, "mu": mu, "phi": phi, "rel_tol": rel_tol,
                                "gain_limits": gain_limits},
                        info=sol.info, report=sol.report, model=model)


def _closed_loop(model: TSModel, K) -> np.ndarray:
    K = np.asarray(K, dtype=float)
    if K.shape != (model.n_rules, model.n_inputs, model.n_states):
        raise ValueError(f"gains must have shape {(model.n_rules, model.n_inputs, model.n_states)}, got {K.shape}")
    return model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, K)   # G[i, j] = A_i + B_i K_j


def _analysis_problem(model, K, relaxation, theorem, alpha=None, margin=1e-6):
    G = _closed_loop(model, K)
    n, r = model.n_states, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    P = prob.sym("P", n)
    prob.lmi("P >= I (normalization)", "P", P - np.eye(n), sense=">=")

    def phi(i, j):
        F = he(G[i, j].T @ P)
        return F if alpha is None else F + 2 * alpha * P

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="G_ii' P + P G_ii < 0",
                   eq_ij="G_ij' P + P G_ij pair condition", pairs=model.rule_base.coactive_pairs())
    return prob


def analyze_quadratic(model: TSModel, K, *, alpha: float | None = None, relaxation: str = "tanaka_wang",
                      solver: str = "CLARABEL") -> DesignResult:
    """Is there a common P proving stability (decay rate ``alpha`` if given) of given gains?"""
    theorem = "Quadratic stability analysis (common P)" + ("" if alpha is None else f", decay rate {alpha}")
    sol = _analysis_problem(model, K, relaxation, theorem, alpha=alpha).solve(solver)
    return DesignResult(theorem=theorem, method="analysis", law="regulation", gains={"K": np.asarray(K, float)},
                        lyapunov={"P": sol["P"]},
                        bound={"kind": "decay_rate" if alpha else "stable", "value": float(alpha or 0.0)},
                        params={"relaxation": relaxation, "alpha": alpha}, info=sol.info, report=sol.report,
                        model=model)


def max_decay_rate_analysis(model: TSModel, K, *, relaxation: str = "tanaka_wang", rel_tol: float = 1e-3,
                            solver: str = "CLARABEL", max_rate: float = 1e6) -> DesignResult:
    """Largest decay rate a common P certifies for given gains (bisection)."""
    theorem = "Decay-rate analysis of given gains (common P, bisection)"

    def build():
        a = cp.Parameter(nonneg=True, name="alpha")
        return _analysis_problem(model, K, relaxation, theorem, alpha=a), a

    (alpha, sol), hi, _, _ = _bisect(build, 0.0, 1.0, rel_tol, solver, max_rate)
    return DesignResult(theorem=theorem, method="analysis-decay", law="regulation", gains={"K": np.asarray(K, float)},
                        lyapunov={"P": sol["P"]}, bound={"kind": "decay_rate", "value": float(alpha),
                                                        "infeasible_above": float(hi)},
                        params={"relaxation": relaxation, "rel_tol": rel_tol}, info=sol.info,
                        report=sol.report, model=model)


def analyze_slack(model: TSModel, K, *, D=None, solver: str = "CLARABEL") -> DesignResult:
    """Thesis Theorem A.1 (eq. A.9-A.11) for given gains (slack matrices Q_ij)."""
    theorem = "Theorem A.1 (eq. A.9-A.11)"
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
    return DesignResult(theorem=theorem, method="analysis-slack", law="regulation", gains={"K": np.asarray(K, float)},
                        lyapunov={"P": sol["P"]}, bound={"kind": "stable", "value": float("nan")},
                        params={"D": Dm}, info=sol.info, report=sol.report, model=model)
