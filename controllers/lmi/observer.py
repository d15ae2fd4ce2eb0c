"""Fuzzy observers for output-feedback PDC (thesis Ch. 1 observers; Tanaka, Ikeda & Wang 1998).

Observer  xhat' = sum_i mu_i [A_i xhat + B_i u + L_i (y - C_i xhat)],  controller u = sum_j mu_j K_j xhat.
When the premises are measured (mu evaluated at y), the estimation error e = x - xhat obeys exactly

    e' = sum_i sum_j mu_i mu_j (A_i - L_j C_i) e,

and the separation principle holds for the PDC pair (Tanaka-Wang): K_j from any state-feedback
theorem, L_j from the observer LMIs (dual of the PDC stabilization, W_j = P_o L_j)

    P_o > 0,   He(P_o A_i - W_j C_i) + 2 alpha P_o < 0   (relaxed double sum, Tanaka-Wang pairs),

which give ||e(t)|| <= c e^(-alpha t) ||e(0)||.  With premises on unmeasured states (thesis Ch. 1, observer case (ii),
eq. 1.24/1.26: mu evaluated at xhat) the error gains the mismatch

    delta = sum_i (mu_i(x) - mu_i(xhat)) (A_i x + B_i u) = E d,   ||d|| <= lam ||e||

on a box of states and inputs (``premise_mismatch_bound``: since sum_i (mu_i(x) - mu_i(xhat)) = 0,
delta = sum_i (mu_i(x) - mu_i(xhat)) ((A_i - A_1) x + (B_i - B_1) u) lies in the range E of the rule
differences, and lam = Lip(mu) max_i ||(A_i - A_1) x + (B_i - B_1) u||, a sound bound for triangular /
sector partitions of unity); ``observer_gains(..., mismatch=(lam, E))`` adds it by the S-procedure
(d'd <= lam^2 e'e):

    [[He(P_o A_i - W_j C_i) + 2 alpha P_o + tau lam^2 I, P_o E], [E' P_o, -tau I]] < 0,

so the error decays at alpha for every such delta -- while the state and input stay in that box
(the certificate's hypothesis, which the user checks).

Seed 002's observer-based H-infinity tracking on the fuzzy-spatial model is
:mod:`controllers.lmi.observer_hinf` (its names are re-exported here).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import refuse_output_channel, refuse_state_channel
from .core import LMIProblem, assemble, he
from .relax import add_double_sum
from .result import DesignResult

__all__ = ["observer_gains", "observer_pdc", "output_matrix", "observer_hinf_tracking", "tracking_condition",
           "design_nerve_fibre", "SpatialDesign", "premise_lipschitz", "premise_mismatch_bound"]


def _scale(model: TSModel) -> float:
    return float(max(1.0, max(np.linalg.norm(a, 2) for a in model.A)))


def output_matrix(model: TSModel, C=None, measured=None) -> np.ndarray:
    """Output matrices (r, q, n): ``C`` (q, n) or (r, q, n), else rows of the identity for the
    ``measured`` states, else the model's C."""
    refuse_state_channel(model, "the fuzzy observer")
    n, r = model.n_states, model.n_rules
    if C is None and measured is not None:
        idx = [int(i) for i in np.atleast_1d(measured)]
        bad = [i for i in idx if not 0 <= i < n]
        if not idx or bad:
            raise ValueError(f"measured states must be indices in 0..{n - 1}, got {list(np.atleast_1d(measured))}")
        C = np.eye(n)[idx]
    if C is None:
        C = model.C
        if C is not None:
            refuse_output_channel(model, "the fuzzy observer (y = C_i x)")
    if C is None:
        raise ValueError("an observer needs outputs: give C= or measured=, or a model with C")
    C = np.asarray(C, dtype=float)
    if C.ndim == 2:
        C = np.broadcast_to(C, (r,) + C.shape).copy()
    if C.ndim != 3 or C.shape[0] != r or C.shape[2] != n:
        raise ValueError(f"C must be (q, {n}) or ({r}, q, {n}), got {C.shape}")
    return C


def premise_lipschitz(model: TSModel) -> np.ndarray:
    """c (n,) with sum_i |mu_i(x) - mu_i(xhat)| <= sum_k c_k |x_k - xhat_k| for every x, xhat: the l1
    Lipschitz bound of the normalized memberships, for rule bases whose premises are partitions of unity
    (every premise's sets sum to 1, so no normalization is needed) of triangular or sector sets on
    z = x_k or |x_k|.  Per premise sum_s |w_s(z) - w_s(zhat)| <= 2 s_max |z - zhat| (s_max its steepest
    slope; a partition of unity moves two sets at a time), and a product of premises adds them up
    (telescoping).  ValueError for other premises."""
    c = np.zeros(model.n_states)
    n_grid = int(np.prod([len(p.sets) for p in model.rule_base.premises]))
    if model.n_rules != n_grid:
        raise ValueError(f"premise_lipschitz needs the full grid of premise sets ({n_grid} rules), "
                         f"{model.name!r} has {model.n_rules}")
    for p in model.rule_base.premises:
        if p.transform not in ("identity", "abs"):
            raise ValueError(f"premise {p.name!r}: transform {p.transform!r} has no Lipschitz bound here")
        slopes = []
        for name, mf in p.sets.items():
            if mf.kind == "triangular":
                slopes += [1.0 / (mf.center - mf.left)] if mf.left is not None else []
                slopes += [1.0 / (mf.right - mf.center)] if mf.right is not None else []
            elif mf.kind == "sector":
                slopes.append(1.0 / (mf.f_max - mf.f_min))
            else:
                raise ValueError(f"premise {p.name!r}: set {name!r} of kind {mf.kind!r} has no Lipschitz bound here")
        lo, hi = p.domain if p.domain is not None else (-10.0, 10.0)
        z = np.linspace(lo, hi, 2001)
        total = sum(mf(z) for mf in p.sets.values())
        if not np.allclose(total, 1.0, atol=1e-9):
            raise ValueError(f"premise {p.name!r}: its sets are not a partition of unity on {(lo, hi)}")
        c[p.state] += 2.0 * max(slopes)
    return c


def premise_mismatch_bound(model: TSModel, state_box, input_box) -> tuple[float, np.ndarray]:
    """(lam, E): the mismatch delta = sum_i (mu_i(x) - mu_i(xhat)) (A_i x + B_i u) is E d with
    ||d|| <= lam ||x - xhat|| for x, xhat in ``state_box`` ((n, 2) bounds) and u in ``input_box`` ((m, 2)).
    E (n, k): orthonormal basis of the range of [A_i - A_1, B_i - B_1] over the rules; lam = ||c||_2
    max_i max ||(A_i - A_1) x + (B_i - B_1) u|| (``premise_lipschitz``; the norm of a linear map is largest
    at a vertex of the box).  A model whose rules share A and B has no mismatch: (0, an (n, 0) E)."""
    import itertools
    n, m = model.n_states, model.n_inputs
    X, U = np.asarray(state_box, dtype=float), np.asarray(input_box, dtype=float)
    if X.shape != (n, 2) or U.shape != (m, 2) or not (np.all(np.isfinite(X)) and np.all(np.isfinite(U))):
        raise ValueError(f"state_box must be finite ({n}, 2) and input_box ({m}, 2), got {X.shape} and {U.shape}")
    D = np.concatenate([np.hstack([model.A[i] - model.A[0], model.B[i] - model.B[0]]) for i in range(model.n_rules)],
                       axis=1)
    Uo, sv, _ = np.linalg.svd(D)
    E = Uo[:, : int(np.sum(sv > 1e-12 * max(1.0, sv.max(initial=0.0))))]
    if E.shape[1] == 0:
        return 0.0, E
    peak = max(float(np.linalg.norm((model.A[i] - model.A[0]) @ v[:n] + (model.B[i] - model.B[0]) @ v[n:]))
               for v in map(np.array, itertools.product(*np.vstack([X, U]).tolist())) for i in range(model.n_rules))
    return float(np.linalg.norm(premise_lipschitz(model)) * peak), E


def observer_gains(model: TSModel, C, *, alpha: float = 0.0, relaxation: str = "tanaka_wang",
                   solver: str = "CLARABEL", margin: float = 1e-6, mismatch=None):
    """Observer gains L_j (r, n, q) and P_o from He(P_o A_i - W_j C_i) + 2 alpha P_o < 0, P_o >= I.

    ``mismatch`` = (lam, E) (``premise_mismatch_bound``; a bare lam means E = I): premises evaluated at the
    estimate (observer case (ii)), the S-procedure term of the module docstring for delta = E d,
    ||d|| <= lam ||e||.  Returns (L, P_o, Solution).  ``alpha`` is the certified decay rate of the
    estimation error."""
    C = output_matrix(model, C)
    n, r, q = model.n_states, model.n_rules, C.shape[1]
    if not alpha >= 0:
        raise ValueError(f"alpha must be >= 0, got {alpha!r}")
    if mismatch is not None:
        lam, Emap = mismatch if isinstance(mismatch, tuple) else (mismatch, np.eye(n))
        Emap = np.asarray(Emap, dtype=float).reshape(n, -1)
        if not (np.isfinite(lam) and lam >= 0):
            raise ValueError(f"mismatch must be a number >= 0 (or (lam, E)), got {lam!r}")
        if Emap.shape[1] == 0:
            mismatch = None
    prob = LMIProblem("Fuzzy observer (dual PDC, Tanaka-Ikeda-Wang 1998)"
                      + (", premises at the estimate (case ii)" if mismatch is not None else ""),
                      scale=_scale(model), margin=margin)
    P = prob.sym("Po", n)
    W = [prob.var(f"W{j + 1}", (n, q)) for j in range(r)]
    prob.lmi("P_o >= I (normalization)", "Po", P - np.eye(n), sense=">=")
    if mismatch is None:
        def phi(i, j):
            return he(P @ model.A[i] - W[j] @ C[i]) + 2 * alpha * P
    else:
        tau = prob.scalar("tau")
        prob.lmi("tau > 0", "tau", [[tau]], sense=">")

        def phi(i, j):
            return assemble([[he(P @ model.A[i] - W[j] @ C[i]) + 2 * alpha * P + tau * lam ** 2 * np.eye(n)],
                             [Emap.T @ P, -tau * np.eye(Emap.shape[1])]])
    add_double_sum(prob, r, phi, relaxation=relaxation,
                   eq_ii="He(P_o A_i - W_i C_i) + 2 alpha P_o < 0",
                   eq_ij="He(P_o A_i - W_j C_i) + 2 alpha P_o pair condition",
                   pairs=model.rule_base.coactive_pairs())
    # bounded gains: ||W_j|| <= t, minimized
    t = prob.scalar("gain_bound")
    for j in range(r):
        prob.lmi("||W_j|| <= t", f"j={j + 1}", [[t * np.eye(n)], [W[j].T, t * np.eye(q)]], sense=">=")
    prob.minimize(t)
    sol = prob.solve(solver)
    Po = 0.5 * (sol["Po"] + sol["Po"].T)
    L = np.stack([np.linalg.solve(Po, sol[f"W{j + 1}"]) for j in range(r)])
    return L, Po, sol


def observer_pdc(model: TSModel, *, C=None, measured=None, controller: DesignResult | None = None,
                 alpha: float = 1.0, relaxation: str = "tanaka_wang", solver: str = "CLARABEL",
                 margin: float = 1e-6) -> DesignResult:
    """Observer-based PDC by separation (thesis Ch. 1 eq. 1.22-1.24, case (i): premises measured).

    The controller gains K_j come from ``controller`` (default: the nominal common-P PDC of seed 001
    Step 1, ``homotopy.full_state_min_trace``); the observer gains L_j from the observer LMIs
    He(P_o A_i - W_j C_i) + 2 alpha P_o < 0, L_j = P_o^-1 W_j (``observer_gains``), relaxed over the
    rule pairs.  By the separation principle of the fuzzy observer with measured premises, the
    closed loop on (x, x - x_hat) is stable when both designs are.

    Parameters
    ----------
    model : TSModel
        The T-S model (r rules, n states, m inputs); affine terms and descriptor forms are refused.
    C : array_like, optional
        Output matrix (q, n), or one per rule (r, q, n).  Default: rows of the identity for
        ``measured``, else the model's own C.
    measured : sequence of int, optional
        Indices of the measured states (y = x[measured]); used when ``C`` is not given.
    controller : DesignResult, optional
        A regulation design whose gains K are used (law "regulation"); default
        ``full_state_min_trace(model)``.
    alpha : float, optional
        Decay rate of the observer error, 1/s (the 2 alpha P_o term).
    relaxation : str, optional
        Double-sum relaxation of the observer conditions (``relax.RELAXATIONS``).
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.

    Returns
    -------
    DesignResult
        ``method`` "observer-pdc", law "regulation" (applied to the estimate by
        ``ObserverPDCPolicy``); gains ``K`` (r, m, n) and ``L`` (r, n, q); ``lyapunov`` ``P``
        (the controller's) and ``P_o`` (n, n); ``bound`` of kind ``"decay_rate"`` with the observer's
        ``alpha``; ``extras["C"]`` the output matrices and ``extras["observer"]`` the measured states.

    Raises
    ------
    InfeasibleDesign
        The observer LMIs (or the default controller's) have no solution.
    ValueError
        ``measured`` indices out of range, a controller whose law is not "regulation", shapes.

    Examples
    --------
    >>> from tsfuzzy.models.library import get_model
    >>> from tsfuzzy.controllers.lmi import observer_pdc
    >>> d = observer_pdc(get_model("flexjoint_2rule"), measured=[0, 1], alpha=1.0)
    >>> d.method, d.gains["K"].shape, d.gains["L"].shape, d.report.passed
    ('observer-pdc', (2, 1, 4), (2, 4, 2), True)
    """
    from .homotopy import full_state_min_trace
    Cm = output_matrix(model, C, measured)
    ctrl = controller if controller is not None else full_state_min_trace(model, relaxation=relaxation, solver=solver)
    if ctrl.law != "regulation":
        raise ValueError(f"observer_pdc needs a regulation controller, got law {ctrl.law!r}")
    L, Po, sol = observer_gains(model, Cm, alpha=alpha, relaxation=relaxation, solver=solver, margin=margin)
    meas = None
    if measured is not None:
        meas = [int(i) for i in np.atleast_1d(measured)]
    return DesignResult(
        theorem="Observer-based PDC (separation; observer LMIs He(P_o A_i - W_j C_i) + 2 alpha P_o < 0)",
        method="observer-pdc", law="regulation", gains={"K": ctrl.gains["K"], "L": L},
        lyapunov={"P": ctrl.lyapunov.get("P", np.full((model.n_states,) * 2, np.nan)), "P_o": Po},
        bound={"kind": "decay_rate", "value": float(alpha), "observer_decay_rate": float(alpha)},
        params={"alpha": alpha, "relaxation": relaxation, "measured": meas, "controller": ctrl.method},
        info=sol.info, report=sol.report, model=model,
        extras={"C": Cm, "observer": {"measured_index": meas, "tracking": False}})


# ------------------------------------------------------------------ design records (lmi.registry)
from .registry import Theorem, register  # noqa: E402

register(Theorem(
    method="observer-pdc", function=observer_pdc, bound="decay_rate", law="regulation",
    cite="thesis Ch. 1 survey (separation); seed 001 Step 1 for K",
    summary="fuzzy observer (outputs = --measured states, decay --alpha) + min-trace PDC",
    flags=("measured", "alpha", "relaxation", "solver"), needs=("measured",),
    call=lambda inp: observer_pdc(inp.model, measured=inp.get("measured"), alpha=inp.get("alpha"),
                                  **inp.common(robust=False, gain_limits=False))))

# the seed 002 observer-based H-infinity tracking, re-exported here (registers its record after this one)
from .observer_hinf import SpatialDesign, design_nerve_fibre, observer_hinf_tracking, tracking_condition  # noqa: E402
