"""Local linear models at operating points that are not equilibria: thesis Ch. 1 eq. (1.6)-(1.12)
(Teixeira & Zak 1999, "Stabilizing controller design for uncertain nonlinear systems using fuzzy models",
IEEE TFS 7(2)).

For x' = f(x, u) and an operating point (x_d, u_d) the local model x' ~ A x + B u must be exact there,
a_i' x_d + b_i' u_d = f_i(x_d, u_d) (1.9), and close to the first-order expansion, a_i ~ grad_x f_i,
b_i ~ grad_u f_i (1.11)-(1.12).  The convex problem of the thesis ("a convex constrained optimization is
formulated [45]"), row by row,

    minimize ||theta_i - c_i||^2  subject to  theta_i' v_d = f_i(v_d),   theta_i = [a_i; b_i], v_d = [x_d; u_d],

c_i = [grad_x f_i; grad_u f_i] at v_d, has the closed form of the projection of c_i onto that hyperplane:

    theta_i = c_i + (f_i(v_d) - c_i' v_d) / ||v_d||^2  v_d.

With ``fix_input=True`` (Teixeira-Zak's form for input-affine f = F(x) + G(x) u) b_i = grad_u f_i is kept
and only a_i is projected, onto a_i' x_d = f_i - b_i' u_d.  At v_d = 0 (or x_d = 0 with ``fix_input``) the
constraint is void and the model is the Jacobian (the linearization about an equilibrium).
"""
from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["local_linear_model"]


def _jacobian(f, v, n, step):
    J = []
    for k in range(v.size):
        h = step * max(1.0, abs(v[k]))
        vp, vm = v.copy(), v.copy()
        vp[k] += h
        vm[k] -= h
        J.append((np.asarray(f(vp[:n], vp[n:]), dtype=float) - np.asarray(f(vm[:n], vm[n:]), dtype=float)) / (2 * h))
    return np.array(J).T


def local_linear_model(f: Callable, x_d, u_d, *, fix_input: bool = False, step: float = 1e-6,
                       jacobian=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of eq. (1.6)-(1.12) at (x_d, u_d) (module docstring).

    f : callable (x (n,), u (m,)) -> x' (n,).  ``jacobian`` : optional [df/dx, df/du] (n, n + m) at the point
    (central differences with relative ``step`` otherwise).  Raises ValueError for non-finite data."""
    x_d = np.asarray(x_d, dtype=float).reshape(-1)
    u_d = np.asarray(u_d, dtype=float).reshape(-1)
    n, m = x_d.size, u_d.size
    v = np.concatenate([x_d, u_d])
    fd = np.asarray(f(x_d, u_d), dtype=float).reshape(-1)
    if fd.size != n or not (np.all(np.isfinite(v)) and np.all(np.isfinite(fd))):
        raise ValueError(f"f(x_d, u_d) must be a finite vector of {n} entries at a finite point, got {fd}")
    J = _jacobian(f, v, n, step) if jacobian is None else np.asarray(jacobian, dtype=float)
    if J.shape != (n, n + m) or not np.all(np.isfinite(J)):
        raise ValueError(f"jacobian must be finite of shape {(n, n + m)}, got {J.shape}")
    A, B = J[:, :n].copy(), J[:, n:].copy()
    if fix_input:
        s = float(x_d @ x_d)
        if s > 0:
            A += np.outer((fd - B @ u_d - A @ x_d) / s, x_d)
    else:
        s = float(v @ v)
        if s > 0:
            T = np.hstack([A, B]) + np.outer((fd - J @ v) / s, v)
            A, B = T[:, :n], T[:, n:]
    return A, B
