"""An invariant ellipsoid through the initial state, inside the model's domain and the input range:
the option ``x0`` / ``u_max`` / ``state_bounds`` / ``objective="region"`` of ``robust_stabilize``
(an addition to the thesis, whose Theorem 2.1 / 4.1 certify V' < 0 wherever the T-S model holds but
not that the trajectory stays where it holds).

With Y = P^-1, W_j = K_j Y and the error e = x - x_d (x without an operating point), the ellipsoid
E = {e : e' Y^-1 e <= 1} is constrained by

    [[1, e0'], [e0, Y]] >= 0                       e(0) in E              (objective "min_gain")
    [[1, s e0'], [s e0, Y]] >= 0, maximize s       s e(0) in E            (objective "region")
    d_i^2 - Y_ii >= 0                              |e_i| <= d_i on E      (every bounded state)
    [[u_max,k^2, W_jk], [W_jk', Y]] >= 0           |(K_j e)_k| <= u_max,k on E (every rule j, input k)

(Schur complements of e0' Y^-1 e0 <= 1, max_E |e_i| = sqrt(Y_ii) and max_E |K_jk e| = sqrt(W_jk Y^-1
W_jk')).  Together with the theorem's V' <= -2 alpha V (every ||Delta(t)|| <= 1) on the domain box,
a first-exit argument makes E invariant: while e(t) is in E it is in the box (where the model holds)
and the feedback part of the input, sum_j mu_j K_j e, is within u_max (a convex combination of the
K_j e), so V does not grow and e(t) cannot leave E.  Hence from every e(0) in E: the state stays in
the box, the input within u_d +- u_max (no saturation) and V(e(t)) <= e^(-2 alpha t) V(e(0)).

``u_max`` bounds the feedback part of the input; the caller subtracts the feed-forward's range from
the actuator's (the buck converter: u = u_ff + K e in [0, 1] with u_ff in [0.379, 0.479] over
V_in in [27, 33] V gives u_max = 0.379).  ``state_bounds`` default: the model's domain box about x_d,
d_i = min(x_d,i - lo_i, hi_i - x_d,i) (a symmetric ellipsoid sees the nearer side).

An e(0) on a bound (|e0_i| = d_i) admits only ellipsoids that touch the bound at e(0)
(Cauchy-Schwarz: (c_i' e0)^2 <= (c_i' Y c_i)(e0' Y^-1 e0) <= d_i^2), a set without interior; the
"region" objective then gives the largest certified fraction s < 1 of the start-up error.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["ELLIPSOID_OBJECTIVES", "EllipsoidSpec", "ellipsoid_spec", "add_ellipsoid", "ellipsoid_bound"]

#: objectives of ``robust_stabilize``: the minimum gain bound (the thesis's normalization, or e(0) in E
#: with ``x0``) and the largest certified region along e(0)
ELLIPSOID_OBJECTIVES = ("min_gain", "region")


class EllipsoidSpec:
    """The validated data of the ellipsoid conditions: e0 (n,), d (n,) with inf for unbounded states,
    u_max (m,) or None, the objective."""

    def __init__(self, e0: np.ndarray, d: np.ndarray, u_max: np.ndarray | None, objective: str):
        self.e0, self.d, self.u_max, self.objective = e0, d, u_max, objective


def _vector(name: str, v, size: int) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.size == 1 and size > 1:
        a = np.repeat(a, size)
    if a.size != size or np.any(np.isnan(a)):
        raise ValueError(f"{name} must be {size} numbers, got {np.ravel(v).tolist()}")
    return a


def ellipsoid_spec(model, x0, u_max, state_bounds, objective: str, x_d) -> EllipsoidSpec | None:
    """Check the options (module docstring) and return their data, or None without ``x0``."""
    if objective not in ELLIPSOID_OBJECTIVES:
        raise ValueError(f"objective must be one of {ELLIPSOID_OBJECTIVES}, got {objective!r}")
    n, m = model.n_states, model.n_inputs
    if x0 is None:
        if u_max is not None or state_bounds is not None or objective == "region":
            raise ValueError("u_max, state_bounds and objective='region' bound the invariant ellipsoid through "
                             "x(0): give x0")
        return None
    x0_ = _vector("x0", x0, n)
    if not np.all(np.isfinite(x0_)):
        raise ValueError(f"x0 must be {n} finite numbers, got {x0_.tolist()}")
    center = np.zeros(n) if x_d is None else np.asarray(x_d, dtype=float).reshape(n)
    e0 = x0_ - center
    if state_bounds is None:
        dom = getattr(model.domain, "state", None)
        if dom is None:
            d = np.full(n, np.inf)
        else:
            lo, hi = np.asarray(dom, dtype=float).T
            d = np.minimum(center - lo, hi - center)
            if np.any(d <= 0):
                i = int(np.argmin(d))
                raise ValueError(f"the centre {center[i]:.6g} of state {i + 1} is not inside the model's domain "
                                 f"[{lo[i]:.6g}, {hi[i]:.6g}]: no state bound about it")
    else:
        d = _vector("state_bounds", state_bounds, n)
        if np.any(~(d > 0)):
            raise ValueError(f"state_bounds must be positive (inf for an unbounded state), got {d.tolist()}")
    um = None
    if u_max is not None:
        um = _vector("u_max", u_max, m)
        if np.any(~(um > 0)) or not np.all(np.isfinite(um)):
            raise ValueError(f"u_max must be {m} positive finite bounds on the feedback input, got {um.tolist()}")
    if objective == "region" and not np.any(e0 != 0):
        raise ValueError("objective 'region' maximizes the certified region along e(0) = x0 - x_d, which is 0 here")
    if objective == "region" and um is None and not np.any(np.isfinite(d)):
        raise ValueError("objective 'region' needs a state or an input bound (the region is otherwise unbounded)")
    return EllipsoidSpec(e0, d, um, objective)


def add_ellipsoid(prob, spec: EllipsoidSpec, Y, W) -> None:
    """Add the conditions of the module docstring to ``prob`` (Y the n x n variable, W the r gains'
    m x n variables); objective "region" adds the scalar ``region_scale`` and maximizes it."""
    n = Y.shape[0]
    e0 = spec.e0.reshape(n, 1)
    one = np.ones((1, 1))
    if spec.objective == "region":
        s = prob.scalar("region_scale")
        prob.lmi("[[1, s e0'], [s e0, Y]] >= 0 (s e(0) in the ellipsoid, addition)", "e0",
                 [[one], [s * e0, Y]], sense=">=")
        prob.minimize(-1.0 * s)
    else:
        prob.lmi("[[1, e0'], [e0, Y]] >= 0 (e(0) in the ellipsoid, addition)", "e0", [[one], [e0, Y]], sense=">=")
    eye = np.eye(n)
    for i in range(n):
        if math.isfinite(spec.d[i]):
            prob.lmi("d_i^2 - Y_ii >= 0 (ellipsoid inside the domain, addition)", f"x{i + 1}",
                     spec.d[i] ** 2 * one - eye[i:i + 1] @ Y @ eye[:, i:i + 1], sense=">=")
    if spec.u_max is not None:
        m = spec.u_max.size
        Em = np.eye(m)
        for j, Wj in enumerate(W):
            for k in range(m):
                prob.lmi("[[u_max_k^2, W_jk], [W_jk', Y]] >= 0 (|K_j e| <= u_max on the ellipsoid, addition)",
                         f"j={j + 1},k={k + 1}", [[spec.u_max[k] ** 2 * one], [(Em[k:k + 1] @ Wj).T, Y]], sense=">=")


def ellipsoid_bound(spec: EllipsoidSpec, sol, Yv: np.ndarray, K: np.ndarray) -> dict:
    """What the ellipsoid certifies, in the result's ``bound``: e0, e0'Pe0, the state bounds on E
    (sqrt(Y_ii)) against the limits d, the feedback-input bound on E (max_j sqrt(K_jk Y K_jk')) against
    u_max, and ``region_scale`` (objective "region": s e(0) is in E; ``x0_certified`` = s >= 1)."""
    Yv = 0.5 * (Yv + Yv.T)
    out = {"e0": spec.e0.tolist(), "x0_P_x0": float(spec.e0 @ np.linalg.solve(Yv, spec.e0)),
           "state_bound": np.sqrt(np.diag(Yv)).tolist(),
           "state_limits": [float(v) if math.isfinite(v) else None for v in spec.d],
           "u_bound": np.sqrt(np.einsum("jkn,nl,jkl->jk", K, Yv, K).max(axis=0)).tolist()}
    if spec.u_max is not None:
        out["u_max"] = spec.u_max.tolist()
    if spec.objective == "region":
        s = float(sol["region_scale"])
        out["region_scale"] = s
        out["x0_certified"] = bool(s >= 1.0)
    else:
        out["x0_certified"] = True
    return out
