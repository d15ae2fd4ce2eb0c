"""One check per certificate kind (the measured quantity against the recomputed bound) and the
dispatch table :data:`CHECKS` (kind -> check)."""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..funnel import check_funnel
from .run import _REL, _arr, _energy_r, _hold, _quad, _Run


def _check_j0(design, run: _Run) -> dict[str, Any]:
    """Guaranteed cost (Thm 3.2/3.4 eq. 3.15/3.30 tracking; quadratic-cost regulation)."""
    b, params = dict(design.bound), design.params or {}
    n, t, x, u = design.model.n_states, run.t, run.x, run.u
    P = np.asarray(design.lyapunov["P"], dtype=float)
    Q, R = _arr(params, "Q"), _arr(params, "R")
    Q = np.eye(n) if Q is None else Q
    R = np.eye(u.shape[1]) if R is None else R
    out: dict[str, Any] = {}
    if P.shape == (2 * n, 2 * n):
        a2 = float(b["a2"])
        _, r_en = _energy_r(t, run.r, run.Dr)
        quad0 = float(run.xb0 @ P @ run.xb0)
        out["bound"] = quad0 + a2 * r_en
        out.update(x0_P_x0=quad0, a2=a2, r_energy=r_en, horizon=float(t[-1] - t[0]), design_bound=b.get("value"))
    elif design.law == "two_dof":     # guaranteed cost on the error system (lmi.feedforward): v = u - u_ff
        from ..funnel import reference_rate, two_dof_inputs

        e0 = run.e[0]
        out["bound"] = float(e0 @ P @ e0)
        out.update(e0_P_e0=out["bound"], horizon=float(t[-1] - t[0]), design_bound=b.get("value"))
        if run.finite:
            _, uff, _ = two_dof_inputs(design, x, run.xr, reference_rate(run, n))
            v = u.copy()
            v[1:] -= uff[:-1]            # u[k] is held on (t[k-1], t[k]]: its feed-forward is that of t[k-1]
            out["measured"] = _quad(t, run.e, Q) + _hold(t, v, R)
            out["holds"] = bool(out["measured"] <= out["bound"] * (1 + _REL))
        return out
    else:
        if design.law != "regulation":
            raise ValueError(f"design has P of shape {P.shape}, expected ({2 * n}, {2 * n})")
        out["bound"] = float(x[0] @ P @ x[0])
        out.update(x0_P_x0=out["bound"], horizon=float(t[-1] - t[0]), design_bound=b.get("value"))
        if np.any(run.xr != 0):
            run.reasons.append("a reference is set: the regulation bound is for x_r = 0")
    if run.finite:
        out["measured"] = _quad(t, run.e, Q) + _hold(t, u, R)
        out["holds"] = bool(out["measured"] <= out["bound"] * (1 + _REL))
    return out


def _check_ratio(design, run: _Run) -> dict[str, Any]:
    """L2-gain bounds from x(0) = 0: gamma^2 (Thm 4.4 output y = C x; y = C x + Du u + Dw w, the nominal
    output, for a model with feed-through; or seed 003 eq. 9 with ``params["C_bar"]``) and rho^2
    (Thm 4.6, the tracking error)."""
    model, params, t = design.model, design.params or {}, run.t
    n = model.n_states
    out: dict[str, Any] = {"bound": float(design.bound["value"])}
    if design.law == "two_dof":          # the error system of the feed-forward law: e(0) = 0 is what counts
        if float(np.abs(run.e[0]).max()) > 1e-9:
            run.reasons.append("nonzero initial error: the bound is for e(0) = 0")
    elif float(np.abs(run.xb0).max()) > 1e-9:
        run.reasons.append("nonzero initial state: the bound is for x(0) = 0 (and x_r(0) = 0)")
    rr, _ = _energy_r(t, run.r, run.Dr)
    ww = _quad(t, run.w) if run.w.size else 0.0
    if design.bound["kind"] == "gamma2" and "C_bar" not in params:   # Thm 4.4: y = C x over w
        C = model.C if model.C is not None else np.eye(n)[None].repeat(model.n_rules, 0)
        if getattr(model, "has_output_channel", False) and run.finite:   # y = C x + Du u + Dw w (eq. 1.1), nominal
            y = model.output(run.x, run.u, run.w if run.w.size else None)
        elif np.allclose(C, C[0]):
            y = run.x @ C[0].T
        else:
            mu = model.rule_base.memberships(run.x)
            y = np.einsum("kr,rqn,kn->kq", mu, C, run.x)
        num, den = _quad(t, y, _arr(params, "Q")), ww
        out.update(output_energy=num, disturbance_energy=den)
    elif design.bound["kind"] == "gamma2":                            # seed 003 eq. (9)
        Cb = np.asarray(params["C_bar"], dtype=float)
        num, den = _quad(t, np.hstack([run.x, run.xr]) @ Cb.T), ww + rr
        out.update(error_energy=num, disturbance_energy=ww, reference_energy=rr)
    else:                                                             # rho2, Thm 4.6
        Q = _arr(params, "Q")
        num, den = _quad(t, run.e, np.eye(n) if Q is None else Q), ww + rr
        out.update(error_energy=num, disturbance_energy=ww, reference_energy=rr)
    if den <= 0:
        run.reasons.append("no disturbance and no reference input: the ratio is undefined")
    elif run.finite:
        out["measured"] = num / den
        out["holds"] = bool(out["measured"] <= out["bound"] * (1 + _REL))
    return out


def _check_decay(design, run: _Run) -> dict[str, Any]:
    """Decay rate alpha: min over t of -ln(V(t)/V(0)) / (2t), V = e'Pe."""
    b, t, x = design.bound, run.t, run.x
    alpha = float(b["value"])
    out: dict[str, Any] = {"bound": alpha}
    P = np.asarray(design.lyapunov["P"], dtype=float)
    V = np.einsum("ij,jk,ik->i", run.e, P, run.e) if run.finite else None
    phi = b.get("phi")
    if phi is not None and float(np.linalg.norm(x[0])) > float(phi) * (1 + 1e-12):
        run.reasons.append(f"||x(0)|| = {np.linalg.norm(x[0]):.4g} exceeds the design's phi = {float(phi):.4g}")
    if V is not None and V[0] > 0 and len(t) > 1:
        ok = (t > t[0]) & (V > 1e-16 * V[0])
        if ok.any():
            rates = -np.log(np.maximum(V[ok], 1e-300) / V[0]) / (2 * (t[ok] - t[0]))
            out["measured"] = float(rates.min())
            out["holds"] = bool(out["measured"] >= alpha * (1 - 1e-6))
    out["sense"] = ">="   # a decay rate holds when the measured rate is at least the bound
    return out


def _check_decaying(design, run: _Run) -> dict[str, Any]:
    """Stability at an unknown rate (the sampled-data certificate, ``bound["measure"] = "decaying"``):
    the envelope max_i |e_i| over the last quarter of the run below that over the second quarter
    (measured = their ratio, held if < 1: asymptotic stability however slow)."""
    t = run.t
    out: dict[str, Any] = {"bound": 1.0}
    if not run.finite:
        out.update(measured=math.inf, holds=False)
        return out
    a = np.abs(run.e).max(axis=1)
    T0, T1 = t[0], t[-1]
    q2 = a[(t >= T0 + 0.25 * (T1 - T0)) & (t < T0 + 0.5 * (T1 - T0))]
    q4 = a[t >= T0 + 0.75 * (T1 - T0)]
    if q2.size and q4.size:
        p2, p4 = float(q2.max()), float(q4.max())
        ratio = (0.0 if p4 == 0.0 else math.inf) if p2 == 0.0 else p4 / p2
        if p2 <= 1e-9 * max(float(a[0]), 1e-300):      # already at the noise floor: converged
            ratio = 0.0
        out.update(measured=ratio, holds=bool(ratio < 1.0 and not run.cond.get("termination")))
    out["sense"] = "<"
    return out


def _check_stable(design, run: _Run) -> dict[str, Any]:
    """Stability only: the late error relative to the initial one against the convergence
    tolerance (``bound["measure"] == "decaying"``: :func:`_check_decaying`)."""
    if dict(design.bound or {}).get("measure") == "decaying":
        return _check_decaying(design, run)
    t = run.t
    tol = float(run.cond.get("converge_tol", 0.1))
    out: dict[str, Any] = {"bound": tol}
    einf = np.abs(run.e).max(axis=1) if run.finite else None
    if einf is not None and len(t) > 1:
        tail = t >= t[0] + 0.9 * (t[-1] - t[0])
        scale = max(float(einf[0]), 1e-12)
        out["measured"] = float(einf[tail].max() / scale)
        out["holds"] = bool(out["measured"] <= tol and not run.cond.get("termination"))
    elif not run.finite:
        out["measured"] = math.inf
        out["holds"] = False
    return out


#: certificate kind -> check(design, run) -> {bound, measured, holds, details}
CHECKS: dict[str, Callable[[Any, _Run], dict]] = {
    "J0": _check_j0, "sum_J0": _check_j0, "gamma2": _check_ratio, "rho2": _check_ratio,
    "decay_rate": _check_decay, "stable": _check_stable, "funnel": check_funnel,
}
CERTIFICATE_KINDS = (*CHECKS, "none")
