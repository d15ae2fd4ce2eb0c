"""The tracking theorems with the model-matching feed-forward (two-degree-of-freedom PDC).

An addition to the thesis: its tracking laws u = sum mu_j (K1_j x + K2_j x_r) have no
feed-forward of the reference, so one quadratic function has to hold the initial error and the
reference orbit together (the certificate's level grows with int r'r).  With the feed-forward
of :meth:`TSModel.matching_input`,

    u = sum_j mu_j K_j e + u_ff,   u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu),   e = x - x_r,

the error obeys e' = sum_i sum_j mu_i mu_j (A_i + B_i K_j) e + D_mu w exactly where B_mu reaches
x_r' - A_mu x_r - a0_mu (every rule's B_i invertible on the actuated rows; the reference must
move only what the inputs reach: refused otherwise), so the tracking theorems become their
regulation theorems on the error system:

* guaranteed cost (thesis Thm 3.2 / 3.4 with the feed-forward): J = int_0^inf e'Qe + v'Rv dt
  <= e(0)' P e(0) for the feedback part v = u - u_ff (``stability.quadratic_cost_regulation`` on e);
* H-infinity tracking (Thm 4.6 with the feed-forward): int e'Qe <= rho^2 int w'w from e(0) = 0
  (``hinf.hinf_stabilize`` with output e); the reference input r no longer enters the error.

The input budget splits into the feed-forward along the reference (computed on [0, t_final] over
the tube of the premise states, ``tracking.feedforward_bound``, reported as ``u_ff_max``) and the
feedback on the certified ellipsoid {e'Pe <= level}: |(K_j e)_k| <= sqrt(level K_jk P^-1 K_jk')
(``u_fb_max``); ``u_total_max`` is their sum.  Neither theorem allows saturation: a run that
saturates breaks their hypothesis (``saturated_tracking`` is the theorem that allows it).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import hurwitz
from .result import DesignResult
from .tracking import feedforward_bound, reference_trajectory

__all__ = ["with_feedforward", "check_matched"]


def check_matched(model: TSModel, Ar, Dr, theorem: str) -> None:
    """ValueError unless the feed-forward can cancel the reference exactly: every B_i has full
    column rank on its non-zero rows, and the rows no input reaches move with the model (the
    rows of A_r and every A_i agree there, no a0 there; the reference input on those rows is
    checked along the reference by :func:`with_feedforward`)."""
    act = np.any(model.B != 0, axis=(0, 2))
    for i, B in enumerate(model.B):
        if np.linalg.matrix_rank(B[act]) < model.n_inputs:
            raise ValueError(f"{theorem}: rule {i + 1}'s B has rank < {model.n_inputs} on its actuated rows: the "
                             "model-matching feed-forward is not unique")
    un = np.flatnonzero(~act)
    Ar = np.asarray(Ar, dtype=float)
    bad = [int(k) + 1 for k in un if not (np.allclose(model.A[:, k], Ar[k])
                                          and (model.a0 is None or np.allclose(model.a0[:, k], 0)))]
    if bad:
        raise ValueError(f"{theorem}: the reference moves state(s) {bad} differently from the model and no input "
                         "reaches them: the feed-forward cannot cancel it (use saturated_tracking, which carries "
                         "the unmatched residual as a disturbance)")


def with_feedforward(base: DesignResult, model: TSModel, Ar, *, reference=None, Dr=None, xr0=None, x0=None,
                     t_final: float | None = None, tube=None, kind_note: str = "") -> DesignResult:
    """The two-DOF design of a regulation design ``base`` on the error system (module docstring):
    law ``two_dof`` with gains K = base's, the feed-forward budget along the reference
    (``t_final`` s of r(t) = ``reference``) and, for a J0 bound, the feedback budget on its
    ellipsoid.  ``x0``, ``xr0``: the initial states (e(0) = x0 - xr0)."""
    n = model.n_states
    Ar_ = hurwitz("Ar", Ar, n)
    xr0_ = np.zeros(n) if xr0 is None else np.asarray(xr0, dtype=float).reshape(n)
    K = np.asarray(base.gains["K"], dtype=float)
    bound = dict(base.bound, feedforward=True)
    if t_final is not None:
        _, xr, xrd = reference_trajectory(Ar_, Dr, reference, xr0_, float(t_final))
        lo, hi = (np.array(model.domain.state, dtype=float).T if model.domain is not None and model.domain.state
                  is not None else (np.full(n, -np.inf), np.full(n, np.inf)))
        rho = np.minimum(hi - xr, xr - lo).min(axis=0)
        tb = rho if tube is None else np.minimum(rho, np.broadcast_to(np.asarray(tube, dtype=float), (n,)))
        uff, res = feedforward_bound(model, xr, xrd, np.where(np.isfinite(tb), np.maximum(tb, 0.0), 0.0))
        if np.any(res > 1e-9 * max(1.0, float(np.abs(xrd).max()))):
            k = int(np.argmax(res))
            raise ValueError(f"{base.theorem} with the feed-forward: the reference input moves state {k + 1}, which no "
                             f"input reaches (residual up to {res[k]:.3g}); use saturated_tracking, which carries the "
                             "unmatched residual as a disturbance")
        bound["u_ff_max"] = uff.tolist()
        bound["horizon"] = float(t_final)
        if bound.get("kind") == "J0":
            level = float(bound["value"]) if x0 is not None else None
            if level is not None and level > 0:
                Pi = np.linalg.inv(np.asarray(base.lyapunov["P"], dtype=float))
                ufb = np.sqrt(level * np.einsum("jkn,nm,jkm->jk", K, Pi, K).max(axis=0))
                bound["u_fb_max"] = ufb.tolist()
                bound["u_total_max"] = (uff + ufb).tolist()
    params = dict(base.params, Ar=Ar_, Dr=None if Dr is None else np.asarray(Dr, dtype=float), xr0=xr0_,
                  x0=None if x0 is None else np.asarray(x0, dtype=float).reshape(n), feedforward=True,
                  t_final=t_final)
    return dataclasses.replace(base, theorem=base.theorem + " on the error system, with the model-matching "
                               "feed-forward (two-DOF PDC, an addition)" + kind_note,
                               law="two_dof", gains={"K": K}, bound=bound, params=params, model=model)


def error_output_model(model: TSModel) -> TSModel:
    """The model with output y = e (C_i = I, no feed-through or output uncertainty: the performance output
    is the error, not the model's y): the H-infinity error system of the feed-forward law."""
    r, n = model.n_rules, model.n_states
    return dataclasses.replace(model, C=np.repeat(np.eye(n)[None], r, axis=0), Du=None, Dw=None,
                               output_uncertainty=None)


