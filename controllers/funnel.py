"""What a funnel certificate (``lmi.saturated_tracking``) measures on a run (pure numpy).

The LMIs give V' <= -lam V + d'Gamma d for V = e'Pe while e stays in the certified ellipsoid
E(P) = {V <= 1}, for the disturbance channels d = (delta, w) and the weights Gamma of the design
(``bound["channels"]``).  A run measures d and checks the funnel

    V(e(t)) <= v(t) = e^(-lam t) V(e(0)) + int_0^t e^(-lam (t - s)) d(s)' Gamma d(s) ds

(``holds``), under hypotheses that the run also measures (``applies``):

* the funnel stays inside E(P): v(t) <= 1 (so V(e(0)) <= 1 and the mismatch's effect bounded;
  with |delta_k| <= dbar_k all along, v(t) <= 1 is guaranteed by the design);
* the matched mismatch is ``delta = B_mu,act^-1 (x'_run - A_mu x - B_mu u_law - a0_mu)`` on the actuated rows
  (those where some B_i is non-zero), x'_run the run's derivative (the forward difference of the samples: for
  MuJoCo's semi-implicit Euler at one control step per physics step it is exactly the
  acceleration MuJoCo integrated) and u_law = sat(sum mu_j K_j e + u_ff) the law's input at the
  true state.  A delay, a longer zero-order hold, measurement noise, disturbances and perturbed
  masses all show up in delta, so they break the certificate exactly when they push delta past
  its bound;
* the feed-forward stays within its budget, |u_ff,k(t)| <= u_ff_max,k (the budget that set the
  sector region's u0 = u_max - u_ff_max).

The unmatched residual w (rows the inputs cannot reach, zero for the manipulator) is the
feed-forward's, recomputed from the run's reference.  ``v`` is integrated exactly for d held
over each sample interval.

The state's staying in the model's domain and the reference model are checked as for every kind
(``certificate._common_hypotheses``).

An input delay tau has a dead time: until t = tau no input of the law has reached the plant (the
actuator applies its history), so there is no closed loop to certify.  The funnel then starts at
the first sample with t >= tau, from the error measured there (``from_t`` in the result).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["two_dof_inputs", "measured_mismatch", "funnel_level", "check_funnel", "reference_rate"]

#: relative slack of the comparisons (the LMIs were verified with a margin)
_REL = 1e-6


def reference_rate(run, n: int) -> np.ndarray:
    """x_r' = A_r x_r + D_r r(t) at the samples (A_r of the run; x_r' = 0 without a reference)."""
    if run.A_r is None:
        return np.zeros_like(run.xr)
    xrd = run.xr @ np.asarray(run.A_r, dtype=float).T
    if run.r is not None:
        r = np.asarray(run.r, dtype=float).reshape(len(run.t), -1)
        if r.shape[1]:
            Dr = np.eye(n, r.shape[1]) if run.Dr is None else np.asarray(run.Dr, dtype=float)
            xrd = xrd + r @ Dr.T
    return xrd


def two_dof_inputs(design, x: np.ndarray, xr: np.ndarray, xrd: np.ndarray):
    """(memberships (N, r), u_ff (N, m), u_law (N, m)) of the two-DOF law at plant states ``x``
    (model coordinates) with references ``xr``, ``xrd``: u_law = sat(sum mu_j K_j e + u_ff)."""
    model = design.model
    mu = np.atleast_2d(model.rule_base.memberships(x))
    uff = model.matching_input(xr, xrd, mu)
    K = np.asarray(design.gains["K"], dtype=float)
    v = np.einsum("kr,rmn,kn->km", mu, K, x - xr) + uff
    if design.bound.get("u_max") is None:          # a two-DOF law without saturation (lmi.feedforward)
        return mu, uff, v
    umax = np.asarray(design.bound["u_max"], dtype=float)
    return mu, uff, np.clip(v, -umax, umax)


def measured_mismatch(design, t, x, u_law, mu) -> np.ndarray:
    """delta (N, m) on the actuated rows at the first N = len(t) - 1 samples (module docstring)."""
    model = design.model
    dt = np.diff(t)
    xdot = np.diff(x, axis=0) / dt[:, None]
    A = np.einsum("kr,rij->kij", mu[:-1], model.A)
    B = np.einsum("kr,rij->kij", mu[:-1], model.B)
    res = xdot - np.einsum("kij,kj->ki", A, x[:-1]) - np.einsum("kij,kj->ki", B, u_law[:-1])
    if model.a0 is not None:
        res = res - mu[:-1] @ model.a0
    act = np.flatnonzero(np.any(model.B != 0, axis=(0, 2)))
    Ba = B[:, act, :]
    return np.einsum("kij,kj->ki", np.linalg.pinv(Ba), res[:, act])


def _first_above(vals: np.ndarray, bound: np.ndarray, t: np.ndarray, what: str, unit: str) -> str | None:
    """The reason naming the worst entry of ``vals`` (N, m) above ``bound`` (m,), or None."""
    over = np.abs(vals) > bound * (1 + _REL) + 1e-9 * max(1.0, float(np.max(bound, initial=0.0)))
    if not over.any():
        return None
    k = int(np.argmax((np.abs(vals) - bound).max(axis=1)))
    i = int(np.argmax(np.abs(vals[k]) - bound))
    return (f"{what} above the certified bound: |{what.split()[-1]}_{i + 1}| = {abs(vals[k, i]):.4g}{unit} > "
            f"{bound[i]:.4g}{unit} at t = {t[k]:.4g} s")


def funnel_level(t: np.ndarray, V0: float, lam: float, q: np.ndarray) -> np.ndarray:
    """v(t_k) = e^(-lam t) V0 + int_0^t e^(-lam (t - s)) q(s) ds for q held on [t_k, t_k+1) (exact)."""
    v = np.empty(len(t))
    v[0] = V0
    a = np.exp(-lam * np.diff(t))
    for k in range(len(t) - 1):
        v[k + 1] = a[k] * v[k] + (1.0 - a[k]) / lam * q[k]
    return v


def _supply(design, delta: np.ndarray, x, xr, xrd, mu) -> np.ndarray:
    """q = d' Gamma d per interval: the matched mismatch channels, and the unmatched residual of
    the feed-forward on its rows (from the run's reference)."""
    q = np.zeros(len(delta))
    w = None
    for ch in design.bound.get("channels", []):
        if ch["kind"] == "delta":
            q += ch["gamma"] * delta[:, ch["index"]] ** 2
        else:
            if w is None:
                w = design.model.matching_input(xr[:-1], xrd[:-1], mu[:-1], residual=True)[1]
            q += ch["gamma"] * w[:, ch["index"]] ** 2
    return q


def check_funnel(design, run) -> dict[str, Any]:
    """The funnel check of ``certificate.CHECKS`` (module docstring): bound 1, measured
    max_{t > t0} V(e(t)) / v(t) (at t0 they are equal); appends the broken hypotheses to ``run.reasons``."""
    b = design.bound
    out: dict[str, Any] = {"bound": 1.0}
    if len(run.t) < 2:
        run.reasons.append("the run has no step: nothing to measure")
        return out
    if not run.finite:
        out.update(measured=math.inf, holds=False)
        return out
    model = design.model
    n = model.n_states
    tau = float(run.cond.get("delay", 0.0) or 0.0)
    k0 = int(np.searchsorted(run.t, run.t[0] + tau * (1 - 1e-9))) if tau > 0 else 0
    if k0 >= len(run.t) - 1:
        run.reasons.append(f"the run ends within the input delay's dead time ({tau:g} s): nothing to measure")
        return out
    t = run.t[k0:]
    x, xr = run.x[k0:], run.xr[k0:]
    xrd = reference_rate(run, n)[k0:]
    if model.x_eq is not None:                      # a model in deviations from its operating point
        x, xr = x - model.x_eq, xr - model.x_eq
    P = np.asarray(design.lyapunov["P"], dtype=float)
    lam = float(b["decay"])
    e = x - xr
    V = np.einsum("ki,ij,kj->k", e, P, e)
    mu, uff, ulaw = two_dof_inputs(design, x, xr, xrd)
    delta = measured_mismatch(design, t, x, ulaw, mu)
    v = funnel_level(t, float(V[0]), lam, _supply(design, delta, x, xr, xrd, mu))
    tiny = 1e-12
    ratio = np.where(v > tiny, V / np.maximum(v, tiny), np.where(V <= tiny, 0.0, np.inf))
    ratio = ratio[1:]                # V(t0) = v(t0) by construction: the ratio says something only after
    eb = np.sqrt(np.diag(np.linalg.inv(P)))
    out.update(measured=float(ratio.max()), holds=bool(ratio.max() <= 1 + _REL), V0=float(V[0]), from_t=float(t[0]),
               level_max=float(v.max()), error_bound_final=(eb * math.sqrt(max(v[-1], 0.0))).tolist(),
               error_final=np.abs(e[-1]).tolist(), mismatch_max=np.abs(delta).max(axis=0).tolist(),
               u_ff_max_run=np.abs(uff).max(axis=0).tolist())
    at = f"e({t[0]:.4g} s), after the input delay's dead time" if k0 else "e(0)"
    if V[0] > 1 + _REL:
        run.reasons.append(f"initial error outside the certified region: V({at}) = {V[0]:.4g} > 1")
    elif v.max() > 1 + _REL:
        k = int(np.argmax(v > 1 + _REL))
        dk = np.abs(delta[:k + 1]).max(axis=0)
        run.reasons.append(f"model mismatch above what the certificate absorbs: the funnel level reaches "
                           f"{v.max():.4g} > 1 (first at t = {t[k]:.4g} s; max |delta| so far "
                           f"{', '.join(f'{d:.3g}' for d in dk)} against the design's "
                           f"{', '.join(f'{d:.3g}' for d in b['mismatch'])})")
    ffmax = np.asarray(b["u_ff_max"], dtype=float)
    why = _first_above(uff, ffmax, t, "feed-forward u_ff", "")
    if why:
        run.reasons.append(why)
    return out
