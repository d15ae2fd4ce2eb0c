"""Trajectory metrics of one episode (pure numpy; no controller knowledge).

Conventions of the arrays (what :func:`envs.episode.run_episode` records, one row per
control step plus the initial row at ``t = 0``):

* ``t`` (N+1,): times, s.
* ``x`` (N+1, n): the seed's states (true, noise-free); ``x_r`` (N+1, n): reference states
  (zeros without a reference model); the tracking error is ``e = x - x_r``.
* ``u`` (N+1, m): the input *applied* on the interval ``(t[k-1], t[k]]`` in row ``k`` (row 0 is
  ignored).  Exact when the control period equals the physics step (the testbed's default);
  with a longer control period and a delay that is not a multiple of it, the input can change
  within a control step and the integrals of ``u`` are approximate.

Integrals of the state/error use the trapezoidal rule on ``t``; integrals of ``u`` the
piecewise-constant hold above.  All norms of vectors are 2-norms unless named ``_inf``
(the largest absolute component).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = [
    "integrate_quadratic",
    "integrate_abs",
    "integrate_hold",
    "trajectory_metrics",
    "cart_drift",
    "METRIC_DOC",
]

#: What each scalar metric of :func:`trajectory_metrics` means (printed by the scripts' --help
#: and used as the README table).
METRIC_DOC: dict[str, str] = {
    "duration": "simulated time reached, s",
    "completed": "the episode reached t_final (no early termination)",
    "ise": "integral of e'e dt, e = x - x_r (seed states)",
    "iae": "integral of sum_i |e_i| dt",
    "control_energy": "integral of u'u dt (applied input)",
    "cost_J": "realized cost integral of e'Qe + u'Ru dt (Q, R of the design, else of the env)",
    "max_abs_u": "largest |u_j| over the run and the inputs",
    "final_error": "||e(T)|| at the last step",
    "final_error_inf": "max_i |e_i(T)| at the last step",
    "error_after_transient": "max over t >= transient of max_i |e_i(t)|",
    "rms_error_after_transient": "root mean square of ||e(t)|| for t >= transient",
    "transient": "start of the 'after the transient' window, s",
    "settling_time": "first time after which max_i |e_i| stays within the convergence tolerance, s (None if never)",
    "converged": "max_i |e_i| over the last 10% of the run is within converge_tol x scale "
                 "(scale = max(max_i |e_i(0)|, max |x_r|, 1e-3))",
    "diverged": "early termination (instability, operating domain, policy failure), a non-finite state, "
                "or a final error above diverge_factor x scale",
    "divergence_reason": "why it diverged ('' if it did not)",
    "saturated_steps": "control steps in which the policy's command was clipped to the actuator limits",
    "saturated_fraction": "saturated_steps / control steps",
    "tracking_tolerance": "the tolerance 'tracks' is judged against: converge_tol x scale (as 'converged')",
    "tracks": "the run did not diverge and error_after_transient <= tracking_tolerance",
    "cart_max_abs_position": "plants with a cart: max |cart position| over the run, m",
    "cart_final_position": "plants with a cart: the cart position at the last step, m",
    "cart_final_velocity": "plants with a cart: the cart velocity at the last step, m/s",
}


def _hold_dt(t: np.ndarray) -> np.ndarray:
    return np.diff(np.asarray(t, dtype=float))


def integrate_quadratic(t, v, W=None) -> float:
    """Trapezoidal integral of ``v(t)' W v(t)`` (W identity if None)."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float).reshape(len(t), -1)
    if len(t) < 2:
        return 0.0
    q = np.einsum("ij,ij->i", v, v) if W is None else np.einsum("ij,jk,ik->i", v, np.asarray(W, float), v)
    return float(np.trapezoid(q, t))


def integrate_abs(t, v) -> float:
    """Trapezoidal integral of ``sum_i |v_i(t)|``."""
    t = np.asarray(t, dtype=float)
    v = np.asarray(v, dtype=float).reshape(len(t), -1)
    if len(t) < 2:
        return 0.0
    return float(np.trapezoid(np.abs(v).sum(axis=1), t))


def integrate_hold(t, u, W=None) -> float:
    """Integral of ``u' W u`` for the piecewise-constant input held in row k on (t[k-1], t[k]]."""
    t = np.asarray(t, dtype=float)
    u = np.asarray(u, dtype=float).reshape(len(t), -1)
    if len(t) < 2:
        return 0.0
    uk = u[1:]
    q = np.einsum("ij,ij->i", uk, uk) if W is None else np.einsum("ij,jk,ik->i", uk, np.asarray(W, float), uk)
    return float(np.dot(q, _hold_dt(t)))


def _finite_or_none(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def _arrays(t, x, x_r, u, Q, R):
    """(t, x_r, e, u, Q, R) as float arrays of consistent shapes (None weights stay None)."""
    t = np.asarray(t, dtype=float).reshape(-1)
    N1 = t.shape[0]
    if N1 < 1:
        raise ValueError("a trajectory needs at least one sample")
    x = np.asarray(x, dtype=float).reshape(N1, -1)
    n = x.shape[1]
    xr = np.zeros_like(x) if x_r is None else np.asarray(x_r, dtype=float).reshape(N1, n)
    u = np.zeros((N1, 0)) if u is None else np.asarray(u, dtype=float).reshape(N1, -1)
    m = u.shape[1]
    Qm = None if Q is None else np.asarray(Q, dtype=float)
    Rm = None if R is None else np.asarray(R, dtype=float)
    if Qm is not None and Qm.shape != (n, n):
        raise ValueError(f"Q must be ({n}, {n}), got {Qm.shape}")
    if Rm is not None and m and Rm.shape != (m, m):
        raise ValueError(f"R must be ({m}, {m}), got {Rm.shape}")
    return t, xr, x - xr, u, Qm, Rm


def _settling_time(t: np.ndarray, einf: np.ndarray, tol: float) -> float:
    """The first time after which max_i |e_i| stays <= tol (NaN if it never does)."""
    above = np.flatnonzero(~(einf <= tol))
    if above.size == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return math.nan
    return float(t[above[-1] + 1])


def _divergence(termination: str, finite: bool, e_end: float, factor: float, scale: float) -> str:
    """Why the run diverged ("" if it did not): an early end, non-finite values, a grown error."""
    if termination and not termination.startswith("truncat"):
        return termination
    if not finite:
        return "non-finite state or input"
    if e_end > factor * scale:
        return f"error grew: max_i |e_i(T)| = {e_end:.4g} > {factor:g} x {scale:.4g}"
    return ""


def trajectory_metrics(t, x, x_r=None, u=None, *, Q=None, R=None, transient: float | None = None,
                       t_final: float | None = None, termination: str = "", saturated=None,
                       converge_tol: float = 0.1, diverge_factor: float = 10.0) -> dict[str, Any]:
    """Metrics of one trajectory (see :data:`METRIC_DOC` for every key).

    Parameters
    ----------
    t, x, x_r, u : arrays as in the module docstring (``x_r`` None: regulation, zeros).
    Q, R : weights of ``cost_J`` (identity if None).
    transient : start of the "after the transient" window, s (default: a quarter of the run).
    t_final : the episode's nominal length (for ``completed``); default the last time.
    termination : the env's termination reason of the last step ("" if none).
    saturated : boolean per control step (N,) or (N+1,): the command was clipped.
    converge_tol, diverge_factor : relative tolerances of ``converged`` / ``diverged``.

    Returns
    -------
    dict of scalars (floats, ints, bools, strings; ``None`` for undefined values) plus the
    per-state / per-input lists ``error_after_transient_per_state``, ``ise_per_state`` and
    ``max_abs_u_per_input``.  (Over 80 lines with this docstring, which defines every metric; the
    code, about 65 lines, computes them in the order listed.)
    """
    t, xr, e, u, Qm, Rm = _arrays(t, x, x_r, u, Q, R)
    N1, n = e.shape
    m = u.shape[1]

    duration = float(t[-1] - t[0])
    tf = duration if t_final is None else float(t_final)
    finite = bool(np.all(np.isfinite(e))) and bool(np.all(np.isfinite(u)))
    ef = np.where(np.isfinite(e), e, np.inf)
    einf = np.abs(ef).max(axis=1) if n else np.zeros(N1)
    enorm = np.sqrt(np.einsum("ij,ij->i", e, e)) if finite else np.full(N1, np.inf)

    tr = 0.25 * duration if transient is None else float(transient)
    late = t >= t[0] + tr
    if not late.any():
        late = np.zeros(N1, dtype=bool)
        late[-1] = True
    tail = t >= t[0] + 0.9 * duration
    if not tail.any():
        tail[-1] = True
    xr_peak = float(np.abs(xr).max()) if xr.size else 0.0
    scale = max(float(einf[0]) if math.isfinite(einf[0]) else 0.0, xr_peak, 1e-3)
    tol = converge_tol * scale

    settling = _settling_time(t, einf, tol)
    sat = np.zeros(0, dtype=bool) if saturated is None else np.asarray(saturated, dtype=bool).reshape(-1)
    if sat.shape[0] == N1:
        sat = sat[1:]
    n_steps = N1 - 1
    sat_steps = int(sat.sum())
    reason = _divergence(termination, finite, float(einf[-1]), diverge_factor, scale)
    converged = (not reason) and bool(np.all(einf[tail] <= tol))

    with np.errstate(invalid="ignore", over="ignore"):
        ise_ps = [integrate_quadratic(t, e[:, i]) for i in range(n)] if finite else [math.inf] * n
        out: dict[str, Any] = {
            "duration": duration,
            "completed": (not termination) and duration >= tf - 1e-9 * max(1.0, tf),
            "ise": float(sum(ise_ps)),
            "iae": integrate_abs(t, e) if finite else math.inf,
            "control_energy": integrate_hold(t, u) if m else 0.0,
            "cost_J": ((integrate_quadratic(t, e, Qm) + (integrate_hold(t, u, Rm) if m else 0.0)) if finite
                       else math.inf),
            "max_abs_u": float(np.abs(u[1:]).max()) if (m and N1 > 1) else 0.0,
            "final_error": float(enorm[-1]),
            "final_error_inf": float(einf[-1]),
            "error_after_transient": float(einf[late].max()),
            "rms_error_after_transient": float(np.sqrt(np.mean(enorm[late] ** 2))),
            "transient": tr,
            "settling_time": _finite_or_none(settling),
            "converged": converged,
            "diverged": bool(reason),
            "divergence_reason": reason,
            "saturated_steps": sat_steps,
            "saturated_fraction": sat_steps / n_steps if n_steps else 0.0,
            "tracking_tolerance": tol,
            "tracks": (not reason) and bool(einf[late].max() <= tol),
            "error_after_transient_per_state": [float(np.abs(ef[late, i]).max()) for i in range(n)],
            "ise_per_state": [float(v) for v in ise_ps],
            "max_abs_u_per_input": [float(np.abs(u[1:, j]).max()) if N1 > 1 else 0.0 for j in range(m)],
        }
    for k in ("ise", "iae", "control_energy", "cost_J", "final_error", "final_error_inf",
              "error_after_transient", "rms_error_after_transient"):
        if not math.isfinite(out[k]):
            out[k] = None
    return out


def cart_drift(x_full, labels) -> dict[str, float]:
    """``cart_max_abs_position``, ``cart_final_position``, ``cart_final_velocity`` of a plant with
    a cart (``labels``: the plant's state then extra labels, the cart's ending in "cart position"
    and "cart velocity"); {} for a plant without one.  ``x_full`` (N+1, states + extras)."""
    labels = [str(s) for s in labels]
    pos = next((i for i, s in enumerate(labels) if s.endswith("cart position")), None)
    vel = next((i for i, s in enumerate(labels) if s.endswith("cart velocity")), None)
    x = np.asarray(x_full, dtype=float)
    if pos is None or vel is None or x.ndim != 2 or x.shape[1] <= max(pos, vel):
        return {}
    p = x[:, pos]
    return {"cart_max_abs_position": float(np.abs(p).max()) if np.all(np.isfinite(p)) else None,
            "cart_final_position": float(p[-1]) if math.isfinite(p[-1]) else None,
            "cart_final_velocity": float(x[-1, vel]) if math.isfinite(x[-1, vel]) else None}
