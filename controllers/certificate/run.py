"""A run as the certificate checks read it (:class:`_Run`: the seed states, the reference, the
input, the disturbance and the run's conditions) and the quadratures and domain exits they use."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from tsfuzzy.models.ts_model import TSModel

#: relative slack on the comparisons (quadrature of 1 ms samples is far more accurate)
_REL = 1e-9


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
