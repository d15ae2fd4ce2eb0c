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
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .funnel import check_funnel

__all__ = ["check_certificate", "CERTIFICATE_KINDS", "CHECKS", "register_check", "hypotheses", "no_certificate",
           "verdict"]

#: relative slack on the comparisons (quadrature of 1 ms samples is far more accurate)
_REL = 1e-9


def no_certificate(reason: str = "baseline policy: no certificate") -> dict[str, Any]:
    """The certificate entry of a policy without a design."""
    return {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False,
            "reasons": [reason], "verdict": "no certificate"}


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


def _input_exit(model: TSModel, t: np.ndarray, u: np.ndarray) -> str:
    """"" while the applied input stays in the model's input domain (an identified model holds
    only over the inputs it was identified on), else where it left it."""
    dom = model.domain
    if dom is None or getattr(dom, "input", None) is None or len(t) < 2:
        return ""
    lo, hi = np.array(dom.input, dtype=float).T
    uu = u[1:]
    bad = ~((uu >= lo) & (uu <= hi))
    if not bad.any():
        return ""
    k, j = np.argwhere(bad)[0]
    return (f"input left the model's domain (u{j + 1} = {uu[k, j]:.4g} outside [{lo[j]:.4g}, {hi[j]:.4g}] "
            f"at t = {t[k + 1]:.4g} s)")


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


@dataclass
class _Run:
    """One run's arrays (``x`` the seed states) and conditions, as a check reads them."""

    t: np.ndarray
    x: np.ndarray
    xr: np.ndarray
    u: np.ndarray
    w: np.ndarray
    r: Any
    Dr: Any
    A_r: Any
    cond: dict
    finite: bool
    reasons: list = field(default_factory=list)
    covered: list = field(default_factory=list)   # margin certificates covering broken design hypotheses

    @property
    def e(self) -> np.ndarray:
        return self.x - self.xr

    @property
    def xb0(self) -> np.ndarray:
        return np.concatenate([self.x[0], self.xr[0]])


def _run_of(design, traj: Mapping[str, Any], cond: dict) -> _Run:
    model: TSModel = design.model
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
    x_eq = getattr(model, "x_eq", None)
    if x_eq is not None and traj.get("A_r") is None and dict(design.bound or {}).get("kind") != "funnel":
        # regulation of a model in deviations from its operating point (TSModel.x_eq, u_eq, e.g.
        # identified about an equilibrium): the theorem's x and u are x - x_eq, u - u_eq (the funnel
        # check shifts its own tracking coordinates)
        x, u = x - x_eq, u - model.u_eq
    finite = bool(np.all(np.isfinite(x))) and bool(np.all(np.isfinite(u)))
    return _Run(t, x, xr, u, w, traj.get("r"), traj.get("D_r"), traj.get("A_r"), cond, finite)


def _delay_and_masses(design, run: _Run, sampled: bool = False) -> dict[str, list[str]]:
    """The delay and mass hypotheses, ``{"delay": [...], "masses": [...]}``: ``cond["coverage"]``
    (the design's theorem and its margin certificates, :func:`controllers.coverage.coverage`; sets
    ``run.covered``), else the design's theorem alone (a delay beyond its tau_bar, or any delay
    without one; ``cond["mass_issue"]``).  ``sampled``: a held loop whose delay the sampled-data
    check judges (:func:`_hold_hypothesis`): no delay entries here."""
    cond = run.cond
    cover = cond.get("coverage")
    if cover is None:
        from .coverage import coverage

        cover = coverage(design, None, delay=0.0 if sampled else float(cond.get("delay", 0.0) or 0.0), scales={},
                         model_issue=str(cond.get("mass_issue") or ""))
    elif sampled:
        cover = {"delay": [], "masses": list(cover.get("masses") or []),
                 "covered": [c for c in cover.get("covered") or [] if not c.startswith("delay")]}
    run.covered = list(cover.get("covered") or [])
    return cover


#: what a funnel certificate (two-DOF law under saturation) absorbs into its measured mismatch
#: delta instead of assuming it away: delay, zero-order hold, saturation, noise, disturbances, masses
_ABSORBED_BY_MISMATCH = ("funnel",)


def hypotheses(design, run: _Run) -> list[str]:
    """The theorem's hypotheses this run broke (empty: the certificate applies)."""
    cond, b, params = run.cond, dict(design.bound or {}), design.params or {}
    kind = b.get("kind", "none")
    if kind in _ABSORBED_BY_MISMATCH:
        return _funnel_hypotheses(design, run)
    delay = float(cond.get("delay", 0.0) or 0.0)
    hold, step = cond.get("control_dt"), cond.get("physics_dt")
    # a held loop's stability is certified with the run's delay (controllers.sampled, below)
    sampled = kind == "stable" and hold is not None and step is not None and float(hold) > float(step) * (1 + 1e-9)
    dm = _delay_and_masses(design, run, sampled)
    reasons: list[str] = list(dm["delay"])
    sat = int(cond.get("saturated_steps", 0) or 0)
    if sat:
        reasons.append(f"actuator saturation in {sat} of {int(cond.get('steps', len(run.t) - 1))} control steps: "
                       "the theorem assumes none")
    reasons += _hold_hypothesis(design, cond, kind, delay)
    reasons += _step_hypothesis(design, cond)
    if cond.get("noise"):
        reasons.append("measurement noise: the theorem assumes exact state feedback")
    w = run.w
    has_w = bool(cond.get("disturbance")) or (w.size > 0 and bool(np.any(w != 0)))
    if has_w and kind in ("J0", "sum_J0", "decay_rate", "stable"):
        reasons.append("disturbance: the theorem has none")
    reasons.extend(dm["masses"])
    reasons += _common_hypotheses(design, run)
    return reasons


def _hold_hypothesis(design, cond: Mapping, kind: str, delay: float) -> list[str]:
    """A zero-order hold longer than the physics step: the sampled-data check of
    :mod:`controllers.sampled` (stability of the held loop, all ordered rule pairs, with the run's
    delay).  A period beyond the certified one is a broken hypothesis; within it the loop is
    certified stable, which covers kind "stable" -- the bounds of the other kinds are
    continuous-time and the hold still breaks them (the message gives the certified period)."""
    hold, step = cond.get("control_dt"), cond.get("physics_dt")
    if hold is None or step is None or float(hold) <= float(step) * (1 + 1e-9):
        return []
    from .sampled import certified_period, control_period_hypothesis

    try:
        why = control_period_hypothesis(design, float(hold), float(delay), physics_dt=float(step))
        cp = None if why is not None or kind == "stable" else certified_period(design, float(delay))["max_period"]
    except (AttributeError, KeyError, TypeError):      # not a design the sampled-data check can read
        return [f"zero-order hold of {float(hold) * 1e3:g} ms (longer than the {float(step) * 1e3:g} ms physics "
                "step): the theorem is continuous-time"]
    if why is not None:
        return [why]
    if kind == "stable":
        return []
    return [f"zero-order hold of {float(hold) * 1e3:g} ms: the {kind} bound is continuous-time (the held loop is "
            f"certified stable up to {cp * 1e3:.4g} ms, controllers.sampled)"]


def _step_hypothesis(design, cond: Mapping) -> list[str]:
    """The physics step must resolve the fastest closed-loop mode (controllers.stepsize):
    ``cond["step_requirement"]`` when the caller has it (a design source computes it once, for
    the testbed's choice of step and for this check), else computed here."""
    step = cond.get("physics_dt")
    if step is None:
        return []
    if "step_requirement" in cond:
        req = cond["step_requirement"]
    else:
        from .stepsize import design_step_requirement
        try:
            req = design_step_requirement(design, str(cond.get("integrator", "semi_implicit_euler")))
        except (AttributeError, KeyError, TypeError, ValueError):   # no gains / a model without them
            req = None
    if req is not None and float(step) > req["max_step"]:
        return [f"physics step {float(step) * 1e3:g} ms does not resolve the fastest closed-loop mode "
                f"|lambda| = {req['lambda_max']:.4g} 1/s (h |lambda| = {float(step) * req['lambda_max']:.3g} > "
                f"{req['bound']}); a step of at most {req['max_step'] * 1e3:.3g} ms is needed"]
    return []


def _funnel_hypotheses(design, run: _Run) -> list[str]:
    """A funnel certificate's hypotheses that are not measured by its check: the physics step,
    the domain and the reference model (delay, hold, saturation, noise, disturbances and masses
    are in the measured mismatch, which ``_check_funnel`` compares with the certified bound)."""
    return _step_hypothesis(design, run.cond) + _common_hypotheses(design, run)


def _common_hypotheses(design, run: _Run) -> list[str]:
    """The state and input domain, the end of a cart's rail and the reference model: hypotheses
    of every kind."""
    reasons, params, cond = [], design.params or {}, run.cond
    exit_msg = _domain_exit(design.model, run.t, run.x) if run.finite else "non-finite state"
    if exit_msg:
        reasons.append(exit_msg)
    in_msg = _input_exit(design.model, run.t, run.u) if run.finite else ""
    if in_msg:
        reasons.append(in_msg)
    term = str(cond.get("termination", "") or "")
    if term.startswith("rail"):      # the cart's rail (envs.core): its end is outside every theorem here
        reasons.append(f"the episode ended at the end of the cart's rail ({term[6:]}): the theorem has no rail")
    Ar_design = _arr(params, "Ar")
    if design.law != "regulation" and Ar_design is not None and run.A_r is not None:
        Ar_run = np.asarray(run.A_r, dtype=float)
        if Ar_run.shape != Ar_design.shape or not np.allclose(Ar_run, Ar_design, rtol=1e-9, atol=1e-12):
            reasons.append("the run's reference model A_r differs from the design's")
    return reasons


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
        from .funnel import reference_rate, two_dof_inputs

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
    """L2-gain bounds from x(0) = 0: gamma^2 (Thm 4.4 output y = C x, or seed 003 eq. 9 with
    ``params["C_bar"]``) and rho^2 (Thm 4.6, the tracking error)."""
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
        if np.allclose(C, C[0]):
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
