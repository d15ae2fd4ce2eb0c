"""What a design certified against what a trajectory measured (pure numpy).

``check_certificate(design, traj, conditions)`` returns ``{kind, bound, measured, holds,
applies, reasons, ...}``:

=============  ===============================================  ============================
kind           bound (recomputed for this run)                  measured
=============  ===============================================  ============================
``J0``         tracking (Thm 3.2/3.4, eq. 3.15/3.30):            J = int_0^T e'Qe + u'Ru dt
               x_bar(0)' P x_bar(0) + a^2 int_0^T r'r dt with    (design's Q, R), held if
               the run's x(0), x_r(0), r(t) and horizon T;       J <= bound
               regulation (quadratic cost): x(0)' P x(0)
``gamma2``     gamma^2 (Thm 4.4, eq. 4.32)                       int y'Qy / int w'w, y = C x
                                                                 (+ Du u + Dw w where given)
               seed-003 delay design (eq. 9), recognized by      int |C_bar x_bar|^2 / int (w'w + r'r)
               ``params["C_bar"]``
``rho2``       rho^2 (Thm 4.6, eq. 4.50)                         int e'Qe / int (w'w + r'r)
``decay_rate`` alpha                                             min_t -ln(V(t)/V(0)) / (2t),
                                                                 V = x'Px; held if >= alpha
``stable``     convergence tolerance (ratio); 1 with             late max_i |e_i| / max_i |e_i(0)|;
               ``measure = "decaying"`` (sampled-data; the       last / second quarter's envelope
               margin certificates' claim)
``funnel``     v(t) = e^(-lam t) V(e(0)) + 1 - e^(-lam t)        max_t V(e(t)) / v(t), V = e'Pe;
               (two-DOF law under saturation,                    held if <= 1; the measured
               ``lmi.saturated_tracking``)                       mismatch, feed-forward and the
                                                                 initial region are hypotheses
=============  ===============================================  ============================

``holds`` compares measured with bound (None if nothing could be measured; ``sense`` says which
way: "<=" unless the check states ">=", the decay rate).  ``applies`` says whether the run met the
theorem's hypotheses; ``reasons`` lists those it broke (input delay beyond what the theorem
covers, actuator saturation, measurement noise, a disturbance the theorem has none of, masses
outside the model, the state or the input leaving the model's domain, the end of a cart's rail,
a zero-order hold longer than the physics step (the theorems are continuous-time), a reference
model other than the design's, a nonzero initial state for the H-infinity bounds).  Delay and
masses are judged by ``conditions["coverage"]`` when the caller gives it
(:mod:`controllers.coverage`: the design's theorem, else the certified margins of its gains): a
run the margin certificates cover is checked for what they prove, asymptotic stability (kind
``stable`` with ``measure`` "decaying": the error's envelope over the last quarter below that over
the second; ``covered_by`` naming them, the design's own comparison under ``design_check``).
``verdict``: "certified" (applies and holds), "FAILED", "not covered", "n/a".
A certificate that holds although it does not apply is reported as such: that is the
physics-in-the-loop answer to "how conservative is the theorem".  H-infinity bounds from
x(0) = 0 hold for every finite horizon (V(T) >= 0), so a finite run is a valid check.

Trajectory arrays: as in :mod:`envs.metrics` (``t`` (N+1,), ``x``, ``x_r`` (N+1, n), ``u``
(N+1, m) held on (t[k-1], t[k]], ``w`` (N+1, n_w)); ``r`` (N+1, n_r) the reference input at the
sample times and ``D_r`` its input matrix; ``A_r`` the run's reference model.  This module
knows designs, not environments: the caller measures the run's conditions.

Dispatch.  :data:`CHECKS` maps a certificate kind (``design.bound["kind"]``) to its check
``check(design, run) -> dict`` (``run``: the arrays and conditions above, :class:`_Run`); a new
theorem with a new kind of bound adds its check with :func:`register_check`.  The hypotheses
(delay, saturation, noise, ...) are checked the same way for every kind (:func:`hypotheses`).
Modules: ``run`` (the run's arrays), ``hypotheses``, ``checks`` (one check per kind, ``CHECKS``).
"""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping

from .checks import CERTIFICATE_KINDS, CHECKS, _check_decaying
from .hypotheses import hypotheses
from .run import _Run, _run_of

__all__ = ["check_certificate", "CERTIFICATE_KINDS", "CHECKS", "register_check", "hypotheses", "no_certificate",
           "verdict"]


def no_certificate(reason: str = "baseline policy: no certificate") -> dict[str, Any]:
    """The certificate entry of a policy without a design."""
    return {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False,
            "reasons": [reason], "verdict": "no certificate"}


def register_check(kind: str, check: Callable[[Any, _Run], dict]) -> None:
    """Add the check of a new certificate kind (a theorem whose ``bound["kind"]`` is ``kind``)."""
    CHECKS[kind] = check


def check_certificate(design, traj: Mapping[str, Any], conditions: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Compare ``design``'s certificate with the trajectory ``traj`` (module docstring).

    Parameters
    ----------
    design : :class:`controllers.lmi.DesignResult`.
    traj : mapping with ``t, x, x_r, u`` and optionally ``w, r, D_r, A_r`` (see above); ``x``
        holds the seed's states only.
    conditions : the run's conditions, all optional: ``delay`` (s), ``saturated_steps``,
        ``steps``, ``noise`` (bool), ``disturbance`` (bool), ``mass_issue`` (str, "" if the
        masses are those the model covers), ``termination`` (str), ``control_dt`` and
        ``physics_dt`` (s; a hold longer than one physics step is a sampled-data loop, which the
        continuous-time theorems do not cover), ``converge_tol`` (kind "stable").

    Returns
    -------
    dict with ``kind, bound, measured, holds, applies, reasons`` and the components used
    (``ratio`` = measured / bound, kind-specific details).
    """
    run = _run_of(design, traj, dict(conditions or {}))
    kind = dict(design.bound or {}).get("kind", "none")
    run.reasons = hypotheses(design, run)
    term = str(run.cond.get("termination", "") or "")
    notes = [f"episode ended early at t = {run.t[-1]:.4g} s ({term}); measured over the simulated part"] if term else []
    out: dict[str, Any] = {"kind": kind, "bound": None, "measured": None, "holds": None}
    check = CHECKS.get(kind)
    if check is None:
        run.reasons.append(f"certificate kind {kind!r} has no measurement in this testbed")
    else:
        out.update(check(design, run))
    if run.covered and not run.reasons:
        out = _margin_claim(design, run, out)
    elif run.covered:                    # covered for delay / masses, but another hypothesis is broken
        out["covered_by"] = list(run.covered)
    if out["measured"] is not None and out["bound"]:
        out["ratio"] = float(out["measured"] / out["bound"]) if math.isfinite(out["measured"]) else None
    out["applies"] = not run.reasons
    out["reasons"] = run.reasons
    out["verdict"] = verdict(out)
    if notes:
        out["notes"] = notes
    return out


def _margin_claim(design, run: _Run, design_out: dict[str, Any]) -> dict[str, Any]:
    """A run the design's theorem does not cover but margin certificates of its gains do
    (:mod:`controllers.coverage`): their claim, asymptotic stability, checked as kind ``stable``
    with the ``decaying`` measure (the error's envelope shrinks over the run); the design's own comparison is kept under
    ``design_check`` for information."""
    keep = {k: design_out.get(k) for k in ("kind", "bound", "measured", "holds")}
    out = {"kind": "stable", "measure": "decaying", "bound": None, "measured": None, "holds": None,
           **_check_decaying(design, run)}
    out.update(design_check=keep, covered_by=list(run.covered),
               claim="asymptotic stability (margin certificates of the design's gains)")
    return out


def verdict(c: Mapping[str, Any]) -> str:
    """One word for a certificate entry: "certified" (applies and holds), "FAILED" (applies, does
    not hold), "not covered" (a hypothesis broken), "n/a" (applies, nothing measured)."""
    if not c.get("applies"):
        return "not covered"
    return {True: "certified", False: "FAILED"}.get(c.get("holds"), "n/a")
