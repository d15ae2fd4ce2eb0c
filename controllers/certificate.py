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
               seed-003 delay design (eq. 9)                     int |C_bar x_bar|^2 / int (w'w + r'r)
``rho2``       rho^2 (Thm 4.6, eq. 4.50)                         int e'Qe / int (w'w + r'r)
``decay_rate`` alpha                                             min_t -ln(V(t)/V(0)) / (2t),
                                                                 V = x'Px; held if >= alpha
``stable``     convergence tolerance (ratio)                     late max_i |e_i| / max_i |e_i(0)|
=============  ===============================================  ============================

``holds`` compares measured with bound (None if nothing could be measured).  ``applies`` says
whether the run met the theorem's hypotheses; ``reasons`` lists those it broke (input delay
beyond what the theorem covers, actuator saturation, measurement noise, a disturbance the
theorem has none of, masses outside the model, the state leaving the model's domain, a
zero-order hold longer than the physics step (the theorems are continuous-time), a
reference model other than the design's, a nonzero initial state for the H-infinity bounds).
A certificate that holds although it does not apply is reported as such: that is the
physics-in-the-loop answer to "how conservative is the theorem".  H-infinity bounds from
x(0) = 0 hold for every finite horizon (V(T) >= 0), so a finite run is a valid check.

Trajectory arrays: as in :mod:`envs.metrics` (``t`` (N+1,), ``x``, ``x_r`` (N+1, n), ``u``
(N+1, m) held on (t[k-1], t[k]], ``w`` (N+1, n_w)); ``r`` (N+1, n_r) the reference input at the
sample times and ``D_r`` its input matrix; ``A_r`` the run's reference model.  This module
knows designs, not environments: the caller measures the run's conditions.
"""
from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from models.ts_model import TSModel

__all__ = ["check_certificate", "CERTIFICATE_KINDS", "no_certificate"]

CERTIFICATE_KINDS = ("J0", "sum_J0", "gamma2", "rho2", "decay_rate", "stable", "none")

#: relative slack on the comparisons (quadrature of 1 ms samples is far more accurate)
_REL = 1e-9


def no_certificate(reason: str = "baseline policy: no certificate") -> dict[str, Any]:
    """The certificate entry of a policy without a design."""
    return {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False,
            "reasons": [reason]}


def _trap(t: np.ndarray, q: np.ndarray) -> float:
    return float(np.trapezoid(q, t)) if len(t) > 1 else 0.0


def _quad(t, v, W=None) -> float:
    v = np.asarray(v, dtype=float).reshape(len(t), -1)
    q = np.einsum("ij,ij->i", v, v) if W is None else np.einsum("ij,jk,ik->i", v, W, v)
    return _trap(t, q)


def _hold(t, u, W=None) -> float:
    u = np.asarray(u, dtype=float).reshape(len(t), -1)[1:]
    if len(t) < 2 or u.shape[1] == 0:
        return 0.0
    q = np.einsum("ij,ij->i", u, u) if W is None else np.einsum("ij,jk,ik->i", u, W, u)
    return float(np.dot(q, np.diff(t)))


def _arr(params: Mapping, key: str):
    v = params.get(key)
    return None if v is None else np.asarray(v, dtype=float)


def _domain_exit(model: TSModel, t: np.ndarray, x: np.ndarray) -> str:
    dom = model.domain
    if dom is None or dom.state is None:
        return ""
    lo, hi = np.array(dom.state, dtype=float).T
    bad = ~((x >= lo) & (x <= hi))
    if not bad.any():
        return ""
    k, i = np.argwhere(bad)[0]
    return (f"state left the model's domain (x{i + 1} = {x[k, i]:.4g} outside [{lo[i]:.4g}, {hi[i]:.4g}] "
            f"at t = {t[k]:.4g} s)")


def _energy_r(t, r, Dr) -> tuple[float, float]:
    """(int r'r, int (D_r r)'(D_r r)) over the samples."""
    if r is None:
        return 0.0, 0.0
    r = np.asarray(r, dtype=float).reshape(len(t), -1)
    if r.shape[1] == 0:
        return 0.0, 0.0
    rr = _quad(t, r)
    if Dr is None:
        return rr, rr
    return rr, _quad(t, r @ np.asarray(Dr, dtype=float).T)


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
    cond = dict(conditions or {})
    model: TSModel = design.model
    b = dict(design.bound or {})
    kind = b.get("kind", "none")
    params = design.params or {}
    t = np.asarray(traj["t"], dtype=float).reshape(-1)
    N1 = len(t)
    n = model.n_states
    x = np.asarray(traj["x"], dtype=float).reshape(N1, -1)
    if x.shape[1] != n:
        raise ValueError(f"trajectory has {x.shape[1]} states, the design's model {model.name!r} has {n}")
    xr = traj.get("x_r")
    xr = np.zeros_like(x) if xr is None else np.asarray(xr, dtype=float).reshape(N1, n)
    u = np.asarray(traj["u"], dtype=float).reshape(N1, -1)
    w = traj.get("w")
    w = np.zeros((N1, 0)) if w is None else np.asarray(w, dtype=float).reshape(N1, -1)
    r, Dr = traj.get("r"), traj.get("D_r")
    e = x - xr
    finite = bool(np.all(np.isfinite(x))) and bool(np.all(np.isfinite(u)))

    reasons: list[str] = []
    notes: list[str] = []
    delay = float(cond.get("delay", 0.0) or 0.0)
    tau_bar = b.get("tau_bar", params.get("tau_bar"))
    if delay > 0:
        if tau_bar is None:
            reasons.append(f"input delay {delay * 1e3:g} ms: the theorem assumes none")
        elif delay > float(tau_bar) * (1 + 1e-12):
            reasons.append(f"input delay {delay * 1e3:g} ms exceeds the design's tau_bar {float(tau_bar) * 1e3:g} ms")
    sat = int(cond.get("saturated_steps", 0) or 0)
    if sat:
        reasons.append(f"actuator saturation in {sat} of {int(cond.get('steps', N1 - 1))} control steps: "
                       "the theorem assumes none")
    hold, step = cond.get("control_dt"), cond.get("physics_dt")
    if hold is not None and step is not None and float(hold) > float(step) * (1 + 1e-9):
        reasons.append(f"zero-order hold of {float(hold) * 1e3:g} ms (longer than the {float(step) * 1e3:g} ms physics "
                       "step): the theorem is continuous-time")
    if cond.get("noise"):
        reasons.append("measurement noise: the theorem assumes exact state feedback")
    has_w = bool(cond.get("disturbance")) or (w.size > 0 and bool(np.any(w != 0)))
    if has_w and kind in ("J0", "sum_J0", "decay_rate", "stable"):
        reasons.append("disturbance: the theorem has none")
    if cond.get("mass_issue"):
        reasons.append(str(cond["mass_issue"]))
    exit_msg = _domain_exit(model, t, x) if finite else "non-finite state"
    if exit_msg:
        reasons.append(exit_msg)
    Ar_design = _arr(params, "Ar")
    Ar_run = traj.get("A_r")
    tracking = design.law != "regulation"
    if tracking and Ar_design is not None and Ar_run is not None:
        Ar_run = np.asarray(Ar_run, dtype=float)
        if Ar_run.shape != Ar_design.shape or not np.allclose(Ar_run, Ar_design, rtol=1e-9, atol=1e-12):
            reasons.append("the run's reference model A_r differs from the design's")
    term = str(cond.get("termination", "") or "")
    if term:
        notes.append(f"episode ended early at t = {t[-1]:.4g} s ({term}); measured over the simulated part")

    out: dict[str, Any] = {"kind": kind, "bound": None, "measured": None, "holds": None}
    xb0 = np.concatenate([x[0], xr[0]])
    if kind in ("J0", "sum_J0"):
        P = np.asarray(design.lyapunov["P"], dtype=float)
        Q = _arr(params, "Q")
        R = _arr(params, "R")
        Q = np.eye(n) if Q is None else Q
        R = np.eye(u.shape[1]) if R is None else R
        if P.shape == (2 * n, 2 * n):
            a2 = float(b["a2"])
            _, r_en = _energy_r(t, r, Dr)
            quad0 = float(xb0 @ P @ xb0)
            out["bound"] = quad0 + a2 * r_en
            out.update(x0_P_x0=quad0, a2=a2, r_energy=r_en, horizon=float(t[-1] - t[0]),
                       design_bound=b.get("value"))
        else:
            if tracking:
                raise ValueError(f"design has P of shape {P.shape}, expected ({2 * n}, {2 * n})")
            out["bound"] = float(x[0] @ P @ x[0])
            out.update(x0_P_x0=out["bound"], horizon=float(t[-1] - t[0]), design_bound=b.get("value"))
            if np.any(xr != 0):
                reasons.append("a reference is set: the regulation bound is for x_r = 0")
        if finite:
            out["measured"] = _quad(t, e, Q) + _hold(t, u, R)
            out["holds"] = bool(out["measured"] <= out["bound"] * (1 + _REL))
    elif kind in ("gamma2", "rho2"):
        out["bound"] = float(b["value"])
        if float(np.abs(xb0).max()) > 1e-9:
            reasons.append("nonzero initial state: the bound is for x(0) = 0 (and x_r(0) = 0)")
        rr, _ = _energy_r(t, r, Dr)
        ww = _quad(t, w) if w.size else 0.0
        if design.method == "hinf":
            C = model.C if model.C is not None else np.eye(n)[None].repeat(model.n_rules, 0)
            if np.allclose(C, C[0]):
                y = x @ C[0].T
            else:
                mu = model.rule_base.memberships(x)
                y = np.einsum("kr,rqn,kn->kq", mu, C, x)
            Qy = _arr(params, "Q")
            num = _quad(t, y, Qy)
            den = ww
            out.update(output_energy=num, disturbance_energy=den)
        elif design.method == "delay-hinf-tracking":
            Cb = np.asarray(params["C_bar"], dtype=float)
            num = _quad(t, np.hstack([x, xr]) @ Cb.T)
            den = ww + rr
            out.update(error_energy=num, disturbance_energy=ww, reference_energy=rr)
        else:  # rho2, Theorem 4.6
            Q = _arr(params, "Q")
            num = _quad(t, e, np.eye(n) if Q is None else Q)
            den = ww + rr
            out.update(error_energy=num, disturbance_energy=ww, reference_energy=rr)
        if den <= 0:
            reasons.append("no disturbance and no reference input: the ratio is undefined")
        elif finite:
            out["measured"] = num / den
            out["holds"] = bool(out["measured"] <= out["bound"] * (1 + _REL))
    elif kind == "decay_rate":
        alpha = float(b["value"])
        out["bound"] = alpha
        P = np.asarray(design.lyapunov["P"], dtype=float)
        V = np.einsum("ij,jk,ik->i", e, P, e) if finite else None
        phi = b.get("phi")
        if phi is not None and float(np.linalg.norm(x[0])) > float(phi) * (1 + 1e-12):
            reasons.append(f"||x(0)|| = {np.linalg.norm(x[0]):.4g} exceeds the design's phi = {float(phi):.4g}")
        if V is not None and V[0] > 0 and N1 > 1:
            ok = (t > t[0]) & (V > 1e-16 * V[0])
            if ok.any():
                rates = -np.log(np.maximum(V[ok], 1e-300) / V[0]) / (2 * (t[ok] - t[0]))
                out["measured"] = float(rates.min())
                out["holds"] = bool(out["measured"] >= alpha * (1 - 1e-6))
    elif kind == "stable":
        tol = float(cond.get("converge_tol", 0.1))
        out["bound"] = tol
        einf = np.abs(e).max(axis=1) if finite else None
        if einf is not None and N1 > 1:
            tail = t >= t[0] + 0.9 * (t[-1] - t[0])
            scale = max(float(einf[0]), 1e-12)
            out["measured"] = float(einf[tail].max() / scale)
            out["holds"] = bool(out["measured"] <= tol and not term)
        elif not finite:
            out["measured"] = math.inf
            out["holds"] = False
    else:
        reasons.append(f"certificate kind {kind!r} has no measurement in this testbed")
    if out["measured"] is not None and out["bound"]:
        out["ratio"] = float(out["measured"] / out["bound"]) if math.isfinite(out["measured"]) else None
    out["applies"] = not reasons
    out["reasons"] = reasons
    if notes:
        out["notes"] = notes
    return out
