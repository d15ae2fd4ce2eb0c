"""Fuzzy observers for output-feedback PDC (thesis Ch. 1 observers; Tanaka, Ikeda & Wang 1998).

Observer  xhat' = sum_i mu_i [A_i xhat + B_i u + L_i (y - C_i xhat)],  controller u = sum_j mu_j K_j xhat.
When the premises are measured (mu evaluated at y), the estimation error e = x - xhat obeys exactly

    e' = sum_i sum_j mu_i mu_j (A_i - L_j C_i) e,

and the separation principle holds for the PDC pair (Tanaka-Wang): K_j from any state-feedback
theorem, L_j from the observer LMIs (dual of the PDC stabilization, W_j = P_o L_j)

    P_o > 0,   He(P_o A_i - W_j C_i) + 2 alpha P_o < 0   (relaxed double sum, Tanaka-Wang pairs),

which give ||e(t)|| <= c e^(-alpha t) ||e(0)||.  With premises on unmeasured states the error gains
the mismatch sum_i (mu_i(x) - mu_i(xhat)) (A_i x + B_i u), which these LMIs do not cover (the
design then certifies only the local error dynamics).
"""
from __future__ import annotations

import numpy as np

from models.ts_model import TSModel

from .core import LMIProblem, he
from .relax import add_double_sum
from .result import DesignResult

__all__ = ["observer_gains", "observer_pdc", "output_matrix"]


def _scale(model: TSModel) -> float:
    return float(max(1.0, max(np.linalg.norm(a, 2) for a in model.A)))


def output_matrix(model: TSModel, C=None, measured=None) -> np.ndarray:
    """Output matrices (r, q, n): ``C`` (q, n) or (r, q, n), else rows of the identity for the
    ``measured`` states, else the model's C."""
    n, r = model.n_states, model.n_rules
    if C is None and measured is not None:
        idx = [int(i) for i in np.atleast_1d(measured)]
        bad = [i for i in idx if not 0 <= i < n]
        if not idx or bad:
            raise ValueError(f"measured states must be indices in 0..{n - 1}, got {list(np.atleast_1d(measured))}")
        C = np.eye(n)[idx]
    if C is None:
        C = model.C
    if C is None:
        raise ValueError("an observer needs outputs: give C= or measured=, or a model with C")
    C = np.asarray(C, dtype=float)
    if C.ndim == 2:
        C = np.broadcast_to(C, (r,) + C.shape).copy()
    if C.ndim != 3 or C.shape[0] != r or C.shape[2] != n:
        raise ValueError(f"C must be (q, {n}) or ({r}, q, {n}), got {C.shape}")
    return C


def observer_gains(model: TSModel, C, *, alpha: float = 0.0, relaxation: str = "tanaka_wang",
                   solver: str = "CLARABEL", margin: float = 1e-6):
    """Observer gains L_j (r, n, q) and P_o from He(P_o A_i - W_j C_i) + 2 alpha P_o < 0, P_o >= I.

    Returns (L, P_o, Solution).  ``alpha`` is the certified decay rate of the estimation error."""
    C = output_matrix(model, C)
    n, r, q = model.n_states, model.n_rules, C.shape[1]
    if not alpha >= 0:
        raise ValueError(f"alpha must be >= 0, got {alpha!r}")
    prob = LMIProblem("Fuzzy observer (dual PDC, Tanaka-Ikeda-Wang 1998)", scale=_scale(model), margin=margin)
    P = prob.sym("Po", n)
    W = [prob.var(f"W{j + 1}", (n, q)) for j in range(r)]
    prob.lmi("P_o >= I (normalization)", "Po", P - np.eye(n), sense=">=")
    add_double_sum(prob, r, lambda i, j: he(P @ model.A[i] - W[j] @ C[i]) + 2 * alpha * P, relaxation=relaxation,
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
    """Observer-based PDC by separation: K from ``controller`` (default: the nominal common-P PDC of
    seed 001 Step 1, ``homotopy.full_state_min_trace``), L from
    ``observer_gains`` with decay rate ``alpha``.  Gains {"K", "L"}; law "regulation" is the law on
    the estimate (``ObserverPDCPolicy``); ``extras["observer"]`` holds C and the measured states."""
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
