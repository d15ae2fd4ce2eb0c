"""Common-Lyapunov PDC stabilization and guaranteed-cost regulation.

Synthesis (Y = P^-1, X_j = K_j Y):
* ``stabilize`` -- PDC stabilization (Tanaka & Wang 2001, Thm 2.2 in LMI form) with a required
  decay rate alpha: Phi_ij = He(A_i Y + B_i X_j) + 2 alpha Y < 0 (relaxed).  The LMIs are
  homogeneous, so Y >= I is a normalization, and the solver minimizes t with ||X_j|| <= t: since
  ||Y^-1|| <= 1 this minimizes a bound on max_j ||K_j||; alpha > 0 keeps that optimum off the
  stability boundary.  ``objective="min_trace_P"`` instead minimizes trace(P) (seed 001, step 1)
  with P >= I.  Norm-bounded uncertainty adds the rows of Thm 4.1; affine models need an
  ``operating_point`` (thesis Appendix A).
* ``quadratic_cost_regulation`` -- thesis Thm 3.2 with x_r = 0 (rows of Thm 3.4 with uncertainty).

The maximum decay rate with an input constraint is ``decay.max_decay_rate``; the analysis of
given gains (``analyze_quadratic``, ``max_decay_rate_analysis``, ``analyze_slack``) is ``analysis``.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import (
    epsilon_names,
    epsilon_vars,
    gain_limit,
    gains_from,
    input_scaling,
    model_terms,
    psd_sqrt,
    trace_of,
    uncertain_phi,
    uncertainty_terms,
    weight,
)
from .blocks import operating_point as _operating_point
from .core import LMIProblem, assemble, he, problem_scale
from .relax import add_double_sum
from .result import DesignResult, finish

__all__ = ["stabilize", "quadratic_cost_regulation", "default_decay_rate"]


def _scale(model: TSModel) -> float:
    """The margin scale of every theorem: ``core.problem_scale`` (max(1, max_i ||A_i||_2))."""
    return problem_scale(model)


#: Objectives of ``stabilize``.
STABILIZE_OBJECTIVES = ("min_gain", "min_trace_P")


def default_decay_rate(model: TSModel) -> float:
    """The decay rate ``stabilize`` requires by default: 0.02 max(1, max_i ||A_i||_2) [1/s], 2 % of the
    fastest open-loop rate the data can produce (at least 0.02 /s).  Small enough that common-P designs of
    typical plants stay feasible with moderate gains (a 4-state cart-pendulum: 0.43 /s, ||K|| ~ 100; its
    common-P limit is ~1.8 /s), large enough to keep the loop off the stability boundary."""
    return 0.02 * _scale(model)


def _stab_problem(model: TSModel, relaxation: str, theorem: str, alpha=None, input_bound=None,
                  gain_limits=None, margin=1e-6, robust: bool = False, normalize: str = "Y >= I", S=None):
    """The common-P problem; ``S`` (m,): input scaling, X_j = diag(S) Xh_j (``blocks.input_scaling``)."""
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    X = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    if S is not None:
        X = [np.diag(S) @ Xj for Xj in X]
    if input_bound is not None:
        mu, phi0 = input_bound
        prob.lmi("Y >= phi^2 I (||x(0)|| <= phi)", "Y", Y - phi0 ** 2 * np.eye(n), sense=">=")
        for j in range(r):
            prob.lmi("[[Y, X_j'], [X_j, mu^2 I]] >= 0 (||u|| <= mu)", f"j={j + 1}",
                     [[Y], [X[j], mu ** 2 * np.eye(m)]], sense=">=")
    elif normalize == "Y >= I":
        prob.lmi("Y >= I (normalization)", "Y", Y - np.eye(n), sense=">=")
    else:   # "Y <= I": P >= I, with Y > 0
        prob.lmi("Y <= I (normalization, P >= I)", "Y", np.eye(n) - Y, sense=">=")
        prob.lmi("Y > 0", "Y>0", Y, sense=">")
    eps = epsilon_vars(prob, model, per_rule=False, eq="(4.5)") if robust else None

    def phi(i, j):
        F = he(model.A[i] @ Y + model.B[i] @ X[j])
        if alpha is not None:
            F = F + 2 * alpha * Y
        if not robust:
            return F
        return uncertain_phi([[F]], model, i, eps, Y, X[j])   # rows kept per (i, j) in the pairs

    name = "He(A_i Y + B_i X_i)" + (" + 2 alpha Y" if alpha is not None else "")
    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii=f"{name} < 0",
                   eq_ij=f"{name} pair condition", pairs=model.rule_base.coactive_pairs())
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits)
    return prob, Y, X


def _op_extras(model: TSModel, op):
    """(law, extras) for a design about an operating point (or plain regulation)."""
    if op is None:
        return "regulation", {}
    return "operating_point", {"operating_point": {
        "x_d": op["x_d"], "u_d_at_rules": op["u_d_at_rules"],
        "law": "u = sum_j mu_j K_j (x - x_d) + u_d(mu), u_d(mu) = -B_mu^+ (A_mu x_d + a0_mu) (App. A, eq. A.7)"}}


def stabilize(model: TSModel, *, objective: str = "min_gain", decay_rate: float | None = None,
              robust: bool | None = None, operating_point=None, relaxation: str = "tanaka_wang",
              gain_limits=None, solver: str = "auto", margin: float = 1e-6) -> DesignResult:
    """PDC stabilization with a common quadratic Lyapunov function and a required decay rate.

    Conditions (Tanaka-Wang Thm 2.2 in LMI form, Y = P^-1, X_j = K_j Y; seed 001 eq. (10)-(11))::

        He(A_i Y + B_i X_j) + 2 alpha Y < 0   (relaxed),   so  V' <= -2 alpha V,  ||x(t)|| <= c e^(-alpha t).

    ``decay_rate`` alpha (default ``default_decay_rate``: 0.02 max(1, max_i ||A_i||)) keeps the loop a
    stated distance from the stability boundary: without it the minimum-gain objective drives the
    closed loop onto the boundary (x' = x + u gave K = -1.0000005, eigenvalue -5e-7).

    objective:

    * "min_gain" (default) -- Y >= I (the LMIs are homogeneous in (Y, X)) and minimize t with
      ``||X_j|| <= t``, a bound on max_j ``||K_j||`` (since ``||Y^-1|| <= 1``); the optimum has the slowest
      closed-loop mode at about -alpha.
    * "min_trace_P" -- seed 001's start point (Algorithm step 1): min trace(V) with
      [[V, I], [I, Y]] >= 0, i.e. V >= Y^-1 = P.  Homogeneity makes inf trace(P) = 0 as Y -> inf, so the
      scale is fixed by Y <= I (P >= I); then trace(P) >= n and the optimum is the roundest P
      certifying the decay rate.  Gains are not penalized (add ``gain_limits`` to bound them).

    ``robust``: with norm-bounded uncertainty (default: used when the model has it) the conditions
    get the S-procedure rows of Thm 4.1 (eq. 4.5, shared eps_l).  ``operating_point`` = x_d:
    regulation about a virtual desired state (thesis Appendix A, eq. A.4-A.8; required for models with
    affine terms a0_i, see ``blocks.operating_point``): the error e = x - x_d has exactly the dynamics
    (A_i, B_i) under u = sum mu_j K_j e + u_d(mu).  With uncertainty the feedforward is nominal, so
    dA x_d + dB u_d enters the error dynamics as a bounded offset that the certificate does not cover
    (its bound is reported as ``bound["uncertain_offset"]``).

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules): A_i, B_i; optional norm-bounded uncertainty
        (used by default) and affine terms a0_i (then ``operating_point`` is required).  Descriptor
        models (E_i) are refused.
    objective : {"min_gain", "min_trace_P"}, optional
        What the feasible set is optimized for (above); default "min_gain".
    decay_rate : float, optional
        The required decay rate alpha > 0 [1/s] of the term 2 alpha Y; default
        ``default_decay_rate(model)`` = 0.02 max(1, max_i ``||A_i||_2``).
    robust : bool, optional
        None (default): add the rows of Thm 4.1 (eq. 4.5) when the model has norm-bounded
        uncertainty; False: design for the nominal model; True: require the uncertainty.
    operating_point : array_like, optional
        x_d, shape (n,): regulate e = x - x_d with the feedforward u_d(mu) of Appendix A (eq. A.7).
    relaxation : str, optional
        The double-sum relaxation of the pair conditions (``relax.RELAXATIONS``); default
        "tanaka_wang" (Tanaka-Wang Thm 2.2).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 (eq. 4.77-4.78): Y > a1 I and ``||X_j||^2 < a2``, hence
        ``||K_j|| < sqrt(a2) / a1``.  Default: none.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route; "auto" is CVXOPT with Clarabel as fallback.
    margin : float, optional
        Relative strictness margin: F < 0 is imposed as F <= -margin * scale I (``LMIProblem``).

    Returns
    -------
    DesignResult
        ``method="stabilize"``, law ``"regulation"`` (``"operating_point"`` with ``operating_point``,
        x_d and u_d in ``extras["operating_point"]``); ``gains["K"]`` of shape (r, m, n);
        ``lyapunov["P"]`` (n, n) = Y^-1 (and ``lyapunov["eps"]``, the multipliers, when robust);
        ``bound`` of kind ``"decay_rate"``: ``value`` = alpha and ``gain_bound`` (objective
        "min_gain", a bound on max_j ``||K_j||``) or ``trace_P`` ("min_trace_P"), plus
        ``uncertain_offset`` for a robust design about an operating point.

    Raises
    ------
    InfeasibleDesign
        The LMIs have no solution at this decay rate (with its numpy-checked Farkas certificate).
    NotVerified
        The solvers returned points that fail the numpy check, and no infeasibility certificate passed.
    ValueError
        An unknown ``objective``, a non-positive ``decay_rate``, a descriptor model, an affine
        model without ``operating_point``, or ``robust=True`` without norm-bounded uncertainty.

    Examples
    --------
    The 2-rule inverted pendulum of eq. (4.81), nominal model:

    >>> import numpy as np
    >>> from tsfuzzy import get_model, stabilize
    >>> m = get_model("pendulum_2rule")
    >>> d = stabilize(m, decay_rate=0.5, robust=False)
    >>> d.verified, d.law, d.gains["K"].shape, d.bound["kind"], d.bound["value"]
    (True, 'regulation', (2, 1, 2), 'decay_rate', 0.5)
    >>> P, K = d.lyapunov["P"], d.gains["K"]
    >>> G = m.A[0] + m.B[0] @ K[0]          # the rule-1 closed loop decays at the rate 0.5 at least
    >>> bool(np.linalg.eigvalsh(G.T @ P + P @ G + 2 * 0.5 * P).max() < 0)
    True
    """
    if objective not in STABILIZE_OBJECTIVES:
        raise ValueError(f"objective must be one of {STABILIZE_OBJECTIVES}, got {objective!r}")
    alpha = default_decay_rate(model) if decay_rate is None else decay_rate
    if not (isinstance(alpha, (int, float, np.floating)) and np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"decay_rate must be a positive number, got {decay_rate!r} (a zero rate puts the "
                         "minimum-gain optimum on the stability boundary)")
    alpha = float(alpha)
    theorem = (f"PDC stabilization with decay rate {alpha:.4g} (Tanaka-Wang Thm 2.2, LMI form; "
               f"objective {objective})")
    robust = model_terms(model, theorem, robust=robust, affine=True, operating_point=operating_point)
    if robust:
        theorem += ", robust rows of Thm 4.1 (eq. 4.5)"
    op = None if operating_point is None else _operating_point(model, operating_point)
    n, m = model.n_states, model.n_inputs
    S = input_scaling(model)
    scaled = bool(np.any(S != 1.0))
    prob, Y, X = _stab_problem(model, relaxation, theorem, alpha=alpha, gain_limits=gain_limits, margin=margin,
                               robust=robust, normalize="Y >= I" if objective == "min_gain" else "Y <= I",
                               S=S if scaled else None)
    bound = {"kind": "decay_rate", "value": alpha}
    if objective == "min_gain":
        th = prob.scalar("gain_bound")
        tk = float(S.max()) * th if scaled else th          # t in the units of X_j
        for j, Xj in enumerate(X):
            prob.lmi("||X_j|| <= t", f"j={j + 1}", [[tk * np.eye(m)], [Xj.T, tk * np.eye(n)]], sense=">=")
        prob.minimize(th)
    else:
        V = prob.sym("V", n)
        prob.lmi("[[V, I], [I, Y]] >= 0 (V >= P, seed 001 step 1)", "V", [[V], [np.eye(n), Y]], sense=">=")
        prob.minimize(trace_of(V))
    sol = prob.solve(solver)
    if objective == "min_gain":
        bound["gain_bound"] = float(sol["gain_bound"]) * (float(S.max()) if scaled else 1.0)
    else:
        bound["trace_P"] = float(np.trace(np.linalg.inv(sol["Y"])))
    law, extras = _op_extras(model, op)
    if op is not None and robust:
        bound["uncertain_offset"] = _uncertain_offset(model, op)
    gains = {"K": gains_from([Xj.value for Xj in X], sol["Y"])} if scaled else None
    return finish(sol, model, theorem=theorem, method="stabilize", law=law, bound=bound, gains=gains,
                  params={"objective": objective, "decay_rate": alpha, "robust": robust, "relaxation": relaxation,
                          "gain_limits": gain_limits, "margin": margin,
                          "operating_point": None if op is None else op["x_d"],
                          **({"input_scaling": S.tolist()} if scaled else {})},
                  eps=epsilon_names(model, False) if robust else None, extras=extras)


def _uncertain_offset(model: TSModel, op) -> float:
    """max_i sum_l ||M_il|| ||N1_il x_d + N2_il u_d,i||: a bound on |dA x_d + dB u_d| at the rules."""
    worst = 0.0
    for i in range(model.n_rules):
        tot = 0.0
        for M, N1, N2 in uncertainty_terms(model, i):
            tot += np.linalg.norm(M, 2) * np.linalg.norm(N1 @ op["x_d"] + N2 @ op["u_d_at_rules"][i])
        worst = max(worst, tot)
    return float(worst)


def quadratic_cost_regulation(model: TSModel, Q, R, x0=None, *, robust: bool | None = None,
                              relaxation: str = "tanaka_wang", gain_limits=None, solver: str = "auto",
                              margin: float = 1e-6) -> DesignResult:
    """Guaranteed quadratic cost for regulation (Theorem 3.2 with x_r = 0, r = 0; Theorem 3.4 rows with
    norm-bounded uncertainty): J = int_0^inf x'Qx + u'Ru dt <= x(0)' P x(0) for u = sum mu_j K_j x, from::

        [[He(A_i Y + B_i X_j), *, *], [Q^(1/2) Y, -I, *], [R^(1/2) X_j, 0, -I]] < 0  (relaxed)

    (plus the S-procedure rows N1_il Y + N2_il X_j against -eps_il I and eps_il M_il M_il' in the
    (1,1) block when ``robust``, eq. 3.45), minimizing sum_k x0_k' Y^-1 x0_k through
    [[alpha_k, x0_k'], [x0_k, Y]] >= 0.  ``x0`` is one initial state (n,) or several (n, K); the
    default, the identity, minimizes trace(P), whose minimizer for one rule is the Riccati solution
    (the LQR cross-check of the tests).  Models with affine terms or E are refused; an uncertain model
    is designed robustly unless ``robust=False``.

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules); optional norm-bounded uncertainty (used by
        default).  Affine terms a0_i and descriptor matrices E_i are refused.
    Q, R : float or array_like
        Weights of the cost J (eq. 3.6 with x_r = 0), n x n and m x m symmetric positive definite;
        a scalar is a multiple of I, a vector a diagonal.  They enter the Schur rows Q^(1/2) Y and
        R^(1/2) X_j.
    x0 : array_like, optional
        The initial state(s) whose bound x0' P x0 is minimized: shape (n,) for one state, (n, K)
        for K states (their sum is minimized).  Default: the identity (K = n columns), i.e.
        minimize trace(P).
    robust : bool, optional
        None (default): use the model's norm-bounded uncertainty (Thm 3.4 rows, eq. 3.45, one eps
        per rule); False: the nominal model.
    relaxation : str, optional
        Double-sum relaxation of the pair conditions (default "tanaka_wang").
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1: Y > a1 I and ``||X_j||^2 < a2``.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.

    Returns
    -------
    DesignResult
        ``method="quadratic-cost"``, law ``"regulation"``, ``gains["K"]`` (r, m, n);
        ``lyapunov["P"]`` (n, n) (the cost matrix: J <= x(0)' P x(0)) and ``lyapunov["eps"]`` when
        robust; ``bound`` of kind ``"J0"`` (one x0) or ``"sum_J0"`` (several): ``value`` =
        sum_k x0_k' P x0_k and ``per_x0``, the bound of each column.

    Raises
    ------
    InfeasibleDesign
        No common P satisfies the cost LMIs (with the checked Farkas certificate).
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        Q or R not positive definite or of the wrong size, an affine or descriptor model, or
        ``robust=True`` without norm-bounded uncertainty.

    Examples
    --------
    For one rule the minimum trace(P) is the Riccati solution (the LQR cost matrix):

    >>> import numpy as np
    >>> from scipy.linalg import solve_continuous_are
    >>> from tsfuzzy import TSModel, get_model, quadratic_cost_regulation
    >>> A, B = get_model("pendulum_2rule").A[0], get_model("pendulum_2rule").B[0]
    >>> d = quadratic_cost_regulation(TSModel.linear(A, B), 1.0, 1.0)
    >>> d.verified, d.bound["kind"], d.gains["K"].shape
    (True, 'sum_J0', (1, 1, 2))
    >>> P_lqr = solve_continuous_are(A, B, np.eye(2), np.eye(1))
    >>> bool(abs(d.bound["value"] - np.trace(P_lqr)) < 1e-3 * np.trace(P_lqr))
    True
    """
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    theorem = "Quadratic-cost PDC regulation (Thm 3.2 with x_r = 0)"
    robust = model_terms(model, theorem, robust=robust)
    if robust:
        theorem = "Robust quadratic-cost PDC regulation (Thm 3.4 with x_r = 0)"
    Q = weight("Q", Q, n)
    R = weight("R", R, m)
    X0 = np.eye(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n, -1)
    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))
    Sq, Sr = psd_sqrt(Q / s), psd_sqrt(R / s)
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    X = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    alphas = [prob.scalar(f"alpha{k + 1}") for k in range(X0.shape[1])]
    for k, a in enumerate(alphas):
        prob.lmi("[[alpha_k, x0_k'], [x0_k, Y]] >= 0", f"k={k + 1}", [[a * np.ones((1, 1))], [X0[:, k:k + 1], Y]],
                 sense=">=")
    eps = epsilon_vars(prob, model, per_rule=True, eq="(3.45)") if robust else None

    def phi(i, j):
        rows = [[he(model.A[i] @ Y + model.B[i] @ X[j])], [Sq @ Y, -np.eye(n)], [Sr @ X[j], None, -np.eye(m)]]
        if robust:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            return uncertain_phi(rows, model, i, eps[i], Y, X[j])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="cost phi_ii < 0", eq_ij="cost pair condition",
                   pairs=model.rule_base.coactive_pairs())
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits)
    prob.minimize(sum(alphas))
    sol = prob.solve(solver)
    P = s * np.linalg.inv(sol["Y"])
    costs = [float(X0[:, k] @ P @ X0[:, k]) for k in range(X0.shape[1])]
    bound = {"kind": "J0" if X0.shape[1] == 1 else "sum_J0", "value": float(sum(costs)), "per_x0": costs}
    return finish(sol, model, theorem=theorem, method="quadratic-cost", bound=bound, P_scale=s,
                  params={"Q": Q, "R": R, "x0": X0, "robust": robust, "relaxation": relaxation,
                          "gain_limits": gain_limits},
                  eps=epsilon_names(model, True) if robust else None)


# ------------------------------------------------------------------ design records (lmi.registry)
from .registry import COMMON, Theorem, register  # noqa: E402  (records after the functions they name)

register(Theorem(
    method="stabilize", function=stabilize, bound="decay_rate", law="regulation",
    cite="Tanaka & Wang 2001, Thm 2.2 in LMI form; seed 001 eq. (10)-(11); thesis App. A (operating point)",
    summary="PDC stabilization, common P, required decay rate (min gain bound or min trace P)",
    flags=("decay_rate", "objective", "operating_point", *COMMON),
    call=lambda inp: stabilize(inp.model, **inp.common(), **inp.kwargs("decay_rate", "objective", "operating_point"))))
register(Theorem(
    method="quadratic-cost", function=quadratic_cost_regulation, bound="J0", law="regulation",
    cite="thesis Thm 3.2 with x_r = 0 (Thm 3.4 rows with uncertainty)",
    summary="guaranteed quadratic cost for regulation (LQR for one rule)",
    flags=("Q", "R", "x0", *COMMON), needs=("Q", "R"),
    call=lambda inp: quadratic_cost_regulation(inp.model, inp.get("Q"), inp.get("R"), inp.get("x0"), **inp.common())))
