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

Pair conditions (``uncertainty_pairs``): the printed eq. (4.6)/(2.46) sum Phi_ij + Phi_ji entry-wise,
so the rows of (i, j) and (j, i) share one block row and their Schur complement is
(N_ij + N_ji)^T (N_ij + N_ji) / (2 eps); the closed loop's terms mu_i mu_j M_i Delta_i N_ij need
N_ij^T N_ij / eps + N_ji^T N_ji / eps.  The default "sound" keeps the two rows apart
(``blocks.UncertainPhi``, ``relax.add_double_sum``); "thesis" is the printed form, not sufficient for
rule-dependent uncertainty (a 2-rule model it certifies has an unstable frozen closed loop:
tests/controllers/test_robust_pair_soundness.py).  Terms equal in every rule are summed in both.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import epsilon_names, epsilon_vars, gain_limit, model_terms, uncertain_phi
from .blocks import operating_point as _operating_point
from .core import LMIProblem, he
from .ellipsoid import add_ellipsoid, ellipsoid_bound, ellipsoid_spec
from .relax import UNCERTAINTY_PAIRS, add_double_sum
from .result import DesignResult, finish
from .stability import _op_extras, _scale, _uncertain_offset, default_decay_rate

__all__ = ["robust_stabilize", "robust_stability_of_gains"]


def robust_stabilize(model: TSModel, *, epsilon: str = "shared", decay_rate: float | None = None,
                     operating_point=None, relaxation: str = "tuan", gain_limits=None,
                     solver: str = "auto", margin: float = 1e-6, uncertainty_pairs: str = "sound",
                     x0=None, u_max=None, state_bounds=None, objective: str = "min_gain") -> DesignResult:
    """Theorem 4.1 (``epsilon="shared"``) or Theorem 2.1 (``epsilon="per_rule"``).

    Robust PDC stabilization of the norm-bounded model (4.2)/(2.43) with a common P: the conditions
    Phi_ii < 0 and the pair conditions of eq. (4.5)-(4.6) (Thm 4.1, multipliers eps_l shared over the
    rules) or eq. (2.46) (Thm 2.1, one eps per rule), in Y = P^-1, W_j = K_j Y (module docstring),
    prove V = x' P x decreasing for every ``||Delta(t)|| <= 1``.

    ``uncertainty_pairs``: "sound" (default, pair rows kept apart) or "thesis" (printed eq. 4.6/2.46,
    not sufficient for rule-dependent uncertainty; see the module docstring).

    As in ``stabilize``, a decay rate alpha (default ``default_decay_rate``) is required,
    He(A_i Y + B_i W_j) + 2 alpha Y + ... < 0, so that the minimum-gain optimum keeps a margin from
    the stability boundary.  ``operating_point`` = x_d (needed for affine models such as the buck
    converter of Sec. 2.5.2): regulation about a virtual desired state (Appendix A, eq. A.4-A.8); the
    nominal feedforward leaves the offset dA x_d + dB u_d, whose bound is reported in
    ``bound["uncertain_offset"]`` and is not covered by the certificate.

    Invariant ellipsoid (``x0``, an addition; ``controllers.lmi.ellipsoid``): E = {e' P e <= 1} with
    e(0) = x0 - x_d in E (or, ``objective="region"``, the largest s with s e(0) in E), inside the
    domain box (``|e_i| <= d_i``) and with the feedback input ``|K_j e| <= u_max`` on E, which replace the
    normalization Y >= I.  Then from every e(0) in E the state stays in the box, the input within
    u_d +- u_max and V decays at 2 alpha: the certificate's hypotheses (the model holds, no
    saturation) hold along the whole trajectory.

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules) with norm-bounded uncertainty (required);
        affine terms a0_i need ``operating_point``; descriptor models are refused.
    epsilon : {"shared", "per_rule"}, optional
        "shared" (default): Theorem 4.1, one eps_l per uncertainty term; "per_rule": Theorem 2.1,
        eps_il per rule.
    decay_rate : float, optional
        The required decay rate alpha > 0 [1/s] (the term 2 alpha Y); default
        ``default_decay_rate(model)``.
    operating_point : array_like, optional
        x_d (n,): regulate e = x - x_d with the nominal feedforward of Appendix A (eq. A.7).
    relaxation : str, optional
        Double-sum relaxation; default "tuan" (Lemma A.1).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1: Y > a1 I, ``||W_j||^2 < a2``.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.
    uncertainty_pairs : {"sound", "thesis"}, optional
        The pair form (above); default "sound".
    x0 : array_like, optional
        The initial state (n,) the invariant ellipsoid is built through (e(0) = x0 - x_d).
    u_max : array_like, optional
        (m,) bounds on the feedback part of the input, ``|(K_j e)_k| <= u_max_k`` on E (needs ``x0``).
    state_bounds : array_like, optional
        (n,) half-widths d_i of the box ``|e_i| <= d_i`` that holds E (``inf``: unbounded); default the
        model's domain about x_d, d_i = min(x_d,i - lo_i, hi_i - x_d,i) (needs ``x0``).
    objective : {"min_gain", "region"}, optional
        "min_gain" (default): minimize the gain bound (with ``x0``: e(0) in E); "region": maximize s
        with s e(0) in E, the largest certified fraction of the initial error (needs ``x0``).

    Returns
    -------
    DesignResult
        ``method="robust"``, law ``"regulation"`` (``"operating_point"`` with ``operating_point``);
        ``gains["K"]`` (r, m, n); ``lyapunov["P"]`` (n, n) and ``lyapunov["eps"]`` (the
        multipliers: one per term, or (r, terms) for "per_rule"); ``bound`` of kind
        ``"decay_rate"``: ``value`` = alpha, ``gain_bound`` (the minimized bound on max_j
        ``||W_j||``; "min_gain" only), and ``uncertain_offset`` about an operating point; with ``x0``
        also ``e0``, ``x0_P_x0``, ``state_bound`` (sqrt(Y_ii), the bound on ``|e_i|`` over E) and
        ``state_limits``, ``u_bound`` (max over E of ``|sum_j mu_j K_jk e|``) and ``u_max``,
        ``region_scale`` ("region") and ``x0_certified``.

    Raises
    ------
    InfeasibleDesign
        No common P exists at this decay rate (with the checked Farkas certificate).
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        A model without norm-bounded uncertainty, an unknown ``epsilon`` or ``uncertainty_pairs``,
        a non-positive ``decay_rate``, a descriptor model, or an affine model without
        ``operating_point``; ellipsoid options without ``x0`` or with bad sizes, an unknown
        ``objective``, "region" with e(0) = 0.

    Examples
    --------
    >>> from tsfuzzy import get_model, robust_stabilize
    >>> m = get_model("pendulum_2rule")             # eq. (4.81), three norm-bounded terms
    >>> d = robust_stabilize(m, decay_rate=0.5)
    >>> d.verified, d.theorem, d.gains["K"].shape, d.lyapunov["eps"].shape
    (True, 'Theorem 4.1 (eq. 4.5-4.6)', (2, 1, 2), (3,))
    >>> d2 = robust_stabilize(m, epsilon="per_rule", decay_rate=0.5)
    >>> d2.verified, d2.theorem, d2.lyapunov["eps"].shape
    (True, 'Theorem 2.1 (eq. 2.46)', (2, 3))

    The largest certified region of x' = x + (1 + 0.5 Delta) u, ``|u| <= 1``, at decay rate 0.25 from
    x(0) = 0.5: every input gain in [0.5, 1.5] needs K < -2 (1 + 0.25), so ``|K x| <= 1`` holds for
    ``|x| <= 0.4``, i.e. s = 0.4 / 0.5 = 0.8 of x(0):

    >>> import numpy as np
    >>> from tsfuzzy import TSModel
    >>> from tsfuzzy.models.uncertainty import NormBounded
    >>> m1 = TSModel.linear([[1.0]], [[1.0]]).with_(norm_bounded=NormBounded(
    ...     M=(np.array([[[0.5]]]),), N1=(np.zeros((1, 1, 1)),), N2=(np.ones((1, 1, 1)),)))
    >>> d3 = robust_stabilize(m1, decay_rate=0.25, x0=[0.5], u_max=[1.0], objective="region")
    >>> d3.verified, round(d3.bound["region_scale"], 4), round(float(d3.gains["K"][0, 0, 0]), 3)
    (True, 0.8, -2.5)
    """
    if epsilon not in ("shared", "per_rule"):
        raise ValueError(f"epsilon must be 'shared' (Thm 4.1) or 'per_rule' (Thm 2.1), got {epsilon!r}")
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    per_rule = epsilon == "per_rule"
    theorem = "Theorem 2.1 (eq. 2.46)" if per_rule else "Theorem 4.1 (eq. 4.5-4.6)"
    if uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    if model.norm_bounded is None:
        raise ValueError(f"robust stabilization needs norm-bounded uncertainty; model {model.name!r} has none")
    model_terms(model, theorem, robust=True, affine=True, operating_point=operating_point)
    alpha = default_decay_rate(model) if decay_rate is None else decay_rate
    if not (isinstance(alpha, (int, float, np.floating)) and np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"decay_rate must be a positive number, got {decay_rate!r}")
    alpha = float(alpha)
    op = None if operating_point is None else _operating_point(model, operating_point)
    eq = "(2.46)" if per_rule else "(4.5)"
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    spec = ellipsoid_spec(model, x0, u_max, state_bounds, objective, None if op is None else op["x_d"])
    if spec is not None:
        theorem += (", largest certified region along x(0)" if objective == "region" else
                    ", invariant ellipsoid through x(0)") + " (addition)"
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    W = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    if spec is None:
        prob.lmi("Y >= I (normalization)", "Y", Y - np.eye(n), sense=">=")
    else:
        add_ellipsoid(prob, spec, Y, W)
    eps = epsilon_vars(prob, model, per_rule=per_rule, eq=eq)

    def phi(i, j):
        rows = [[he(model.A[i] @ Y + model.B[i] @ W[j]) + 2 * alpha * Y]]
        return uncertain_phi(rows, model, i, eps[i] if per_rule else eps, Y, W[j])

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii=f"{eq} phi_ii + 2 alpha Y < 0",
                   eq_ij=f"{'(2.46)' if per_rule else '(4.6)'} pair condition",
                   pairs=model.rule_base.coactive_pairs(), uncertainty_pairs=uncertainty_pairs)
    if objective == "min_gain":
        tk = prob.scalar("gain_bound")
        for j, Wj in enumerate(W):
            prob.lmi("||W_j|| <= t", f"j={j + 1}", [[tk * np.eye(m)], [Wj.T, tk * np.eye(n)]], sense=">=")
        prob.minimize(tk)
    if gain_limits is not None:
        gain_limit(prob, Y, W, *gain_limits)
    sol = prob.solve(solver)
    law, extras = _op_extras(model, op)
    bound = {"kind": "decay_rate", "value": alpha}
    if objective == "min_gain":
        bound["gain_bound"] = float(sol["gain_bound"])
    if op is not None:
        bound["uncertain_offset"] = _uncertain_offset(model, op)
    res = finish(sol, model, theorem=theorem, method="robust", law=law, bound=bound,
                 params={"epsilon": epsilon, "decay_rate": alpha, "relaxation": relaxation,
                         "uncertainty_pairs": uncertainty_pairs,
                         "gain_limits": gain_limits, "operating_point": None if op is None else op["x_d"],
                         "x0": None if x0 is None else np.asarray(x0, dtype=float).reshape(n),
                         "u_max": None if spec is None or spec.u_max is None else spec.u_max,
                         "state_bounds": None if spec is None else [v if np.isfinite(v) else None for v in spec.d],
                         "objective": objective},
                 eps=epsilon_names(model, per_rule), extras=extras)
    if spec is not None:
        res.bound.update(ellipsoid_bound(spec, sol, sol["Y"], res.gains["K"]))
    return res


def robust_stability_of_gains(model: TSModel, K, *, epsilon: str = "shared", relaxation: str = "tanaka_wang",
                              decay_rate: float = 0.0, solver: str = "auto", margin: float = 1e-7,
                              uncertainty_pairs: str = "sound", x0=None, u_max=None, state_bounds=None,
                              objective: str = "min_gain"):
    """Fixed-gain analysis of Theorem 4.1 / 2.1: the given PDC gains K_j (``(r, m, n)``, or one
    ``(m, n)`` gain for every rule) keep the norm-bounded model (4.2) quadratically stable.

    Phi_ij of ``robust_stabilize`` with W_j = K_j Y (K fixed, so linear in Y and eps):
    [[He((A_i + B_i K_j) Y) + 2 alpha Y + sum_l eps_l M_il M_il^T, *], [(N_i1l + N_i2l K_j) Y, -eps_l I]]
    < 0 over the relaxation's pairs, Y >= I (the conditions are homogeneous).  The pair conditions
    keep one Schur row (N_i1 + N_i2 K_j) Y per (i, j) (``uncertainty_pairs="sound"``, each term of
    the double sum has its own S-procedure bound; rows of a term equal in every rule are summed,
    which is exact); "thesis" sums them as printed (not sufficient in general).  With one gain for
    every rule Phi_ij = Phi_ii for all j, so the diagonal conditions suffice.  By the S-procedure
    of Appendix A (eq. A.14-A.20) this proves V = x^T Y^-1 x decreasing for every Delta(t) with
    ||Delta|| <= 1.  ``x0``, ``u_max``, ``state_bounds``, ``objective``: the invariant ellipsoid of
    ``robust_stabilize`` (``controllers.lmi.ellipsoid``; e(0) = x0, the model's error coordinates)
    in place of Y >= I; "region" maximizes s with s x0 in it (the Solution's ``region_scale``).
    Returns the verified Solution (``Y``, eps); raises the engine's LMIError when not certified."""
    if epsilon not in ("shared", "per_rule"):
        raise ValueError(f"epsilon must be 'shared' (Thm 4.1) or 'per_rule' (Thm 2.1), got {epsilon!r}")
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    if model.norm_bounded is None:
        raise ValueError(f"robust analysis needs norm-bounded uncertainty; model {model.name!r} has none")
    if not (np.isfinite(decay_rate) and decay_rate >= 0):
        raise ValueError(f"decay_rate must be a number >= 0, got {decay_rate!r}")
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Ks = np.asarray(K, dtype=float)
    if Ks.ndim == 2:
        Ks = np.repeat(Ks[None], r, axis=0)
    if Ks.shape != (r, m, n) or not np.all(np.isfinite(Ks)):
        raise ValueError(f"gains must be finite, ({m}, {n}) or ({r}, {m}, {n}) for {model.name}, got {Ks.shape}")
    per_rule = epsilon == "per_rule"
    eq = "(2.46)" if per_rule else "(4.5)"
    theorem = f"{'Theorem 2.1 (eq. 2.46)' if per_rule else 'Theorem 4.1 (eq. 4.5-4.6)'}, fixed gains (analysis)"
    if uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    spec = ellipsoid_spec(model, x0, u_max, state_bounds, objective, None)
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    if spec is None:
        prob.lmi("Y >= I (normalization)", "Y", Y - np.eye(n), sense=">=")
    else:
        add_ellipsoid(prob, spec, Y, [Kj @ Y for Kj in Ks])
    eps = epsilon_vars(prob, model, per_rule=per_rule, eq=eq)
    common = bool(np.all(Ks == Ks[0]))

    def phi(i, j):
        rows = [[he((model.A[i] + model.B[i] @ Ks[j]) @ Y) + 2 * float(decay_rate) * Y]]
        return uncertain_phi(rows, model, i, eps[i] if per_rule else eps, Y, Ks[j] @ Y)

    if common:
        for i in range(r):
            prob.lmi(f"{eq} Phi_ii < 0 (K fixed)", f"i={i + 1}", phi(i, i).matrix(), sense="<")
    else:
        add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii=f"{eq} Phi_ii < 0 (K fixed)",
                       eq_ij=f"{eq} pair condition (K fixed)", pairs=model.rule_base.coactive_pairs(),
                       uncertainty_pairs=uncertainty_pairs)
    return prob.solve(solver)


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import Theorem, register  # noqa: E402

register(Theorem(
    method="robust", function=robust_stabilize, bound="decay_rate", law="regulation",
    cite="thesis Thm 4.1 (eq. 4.5-4.6, --epsilon shared), Thm 2.1 (eq. 2.46, --epsilon per_rule)",
    summary="robust PDC stabilization with the norm-bounded uncertainty and a decay rate (--x0, --u-max, "
            "--state-bounds, --objective region: an invariant ellipsoid through x(0), an addition)",
    flags=("epsilon", "decay_rate", "operating_point", "x0", "u_max", "state_bounds", "objective", "relaxation",
           "gain_limits", "solver"),
    call=lambda inp: robust_stabilize(inp.model, epsilon=inp.get("epsilon"), **inp.common(robust=False),
                                      **inp.kwargs("decay_rate", "operating_point", "x0", "u_max", "state_bounds",
                                                   "objective"))))
