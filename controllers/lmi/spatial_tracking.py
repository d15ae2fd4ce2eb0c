"""Seed 002 (Chang & Chen 2010): a gain-independent lower bound on the attenuation level rho of
Theorems 3-5, and the frozen-membership H-infinity norm it bounds.

Why a bound and not Theorem 5.  Theorem 5's LMI (36) is a sufficient condition for Theorem 4's
(31), which is Theorem 3's (27) for every pair of node-wise memberships (mu, muhat) (Lemma 3,
eq. (32)).  So whatever the relaxation of (36) -- the lifted matrices of Appendix B, the relaxed
matrices Xi, the bounding of Lemma 5 -- the rho0 of (37) can be no smaller than the smallest rho for
which (27) holds at ONE membership pair with SOME gains K_i, G_i.  This module computes a lower
bound on that, valid for every controller and observer gain:

At mu = muhat = the same constant membership at every node (e.g. a vertex: all nodes in rule i)
Psi_32 = 0 in eq. (22), and (27), after a Schur complement on its -rho^2 I block and dropping the
positive terms xi Sigma, P P / xi and Q, gives the bounded-real inequality

    A' P + P A + R' R + rho^-2 P [I, B_v] [I, B_v]' P < 0,   P > 0,

for the augmented matrix A = A(mu, mu) of (22): the identity columns are the truncation error
O(dx^2) of (22), which (A2) and (23) treat as an input of the performance ratio.  Hence A is
Hurwitz and ||R (jw - A)^-1 [I, B_v]|| < rho at every frequency w.  Two sub-channels of this map
do not depend on the gains:

* reference channel (inputs r and the y_R rows of O): y_R(jw) = (jw - A_R)^-1 (B_R r + O_R) is
  untouched by the loop, while y(jw) = (jw - A(mu) - T)^-1 B u(jw) for whatever u(jw) the observer
  and controller (18)-(20) produce (the y rows of (22) are (A(mu) + T) y + B u).  So the tracking
  output R_1 (y_R - y) is at least R_1 times the part of y_R orthogonal to range((jw - A(mu) - T)^-1 B):

      rho > w_1 || Pi_perp(w) (jw - A_R)^-1 [B_R, I] ||;

* estimation channel (the e rows of O): e(jw) = (jw - A(mu) - T - G C)^-1 O_e, and for v in ker C
  (jw - A(mu) - T - G C) v = (jw - A(mu) - T) v, so for every G

      rho > w_2 / min_{v in ker C, |v| = 1} |(jw - A(mu) - T) v|.

w_1, w_2: the weights of (23), R_1 = diag(dx R_1, ...) as printed (``weight="dx"``) or the 1-D
Riemann weight sqrt(dx) R_1 of ``controllers.lmi.observer._weights`` (``weight="sqrt_dx"``).

``frozen_hinf_gain`` evaluates ||R (jw - A)^-1 [I, B_v]|| for given gains (the quantity bounded),
so the bound can be checked against any concrete design.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as sl

__all__ = ["tracking_lower_bound", "frozen_closed_loop", "frozen_hinf_gain", "riemann_weight"]


def riemann_weight(dx: float, weight: str) -> float:
    """The per-node factor of R_1, R_2 in eq. (23): ``"dx"`` as printed, ``"sqrt_dx"`` (1-D Riemann sum)."""
    if weight == "dx":
        return float(dx)
    if weight == "sqrt_dx":
        return float(np.sqrt(dx))
    raise ValueError(f"weight must be 'dx' (eq. 23 as printed) or 'sqrt_dx', got {weight!r}")


def _default_omegas():
    return np.concatenate([[0.0], np.logspace(-3, 3, 241)])


def _check(sm, R1, R2, memberships):
    for name, v in (("R1", R1), ("R2", R2)):
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    M = len(sm.A_local)
    if memberships is None:
        return np.eye(M)
    mus = np.atleast_2d(np.asarray(memberships, dtype=float))
    if mus.shape[1] != M or np.any(mus < 0) or not np.allclose(mus.sum(axis=1), 1.0):
        raise ValueError(f"memberships must be rows of {M} non-negative numbers summing to 1, got {memberships!r}")
    return mus


def tracking_lower_bound(sm, *, R1: float = 1.0, R2: float = 1.0, weight: str = "dx", omegas=None,
                         memberships=None) -> dict:
    """Gain-independent lower bound on rho of eq. (27) (hence on rho0 of (37)) for the fuzzy-spatial
    model ``sm`` (``models.plants.nerve_hh.SpatialModel``); see the module docstring.

    ``memberships``: rows (mu_1, ..., mu_M), each used at every node with muhat = mu (default: the
    vertices).  Returns {"bound", "reference", "estimation"} with, for each channel, the value, the
    membership row and the frequency [rad/ms] where it is attained."""
    mus = _check(sm, R1, R2, memberships)
    w = riemann_weight(sm.dx, weight)
    om = _default_omegas() if omegas is None else np.asarray(omegas, dtype=float)
    if om.ndim != 1 or om.size == 0 or np.any(~np.isfinite(om)) or np.any(om < 0):
        raise ValueError(f"omegas must be a non-empty 1-D array of finite frequencies >= 0, got {omegas!r}")
    N = sm.N
    I = np.eye(N)
    ker_C = sl.null_space(sm.C)
    inputs_R = np.hstack([sm.B_R, I])                 # r and the y_R rows of O(dx^2)
    best = {"reference": (0.0, None, None), "estimation": (0.0, None, None)}
    for mu in mus:
        Amu = float(mu @ np.asarray(sm.A_local, dtype=float)) * I + sm.T
        for wk in om:
            s = 1j * wk
            Z = np.linalg.solve(s * I - Amu, sm.B)
            Q, _ = np.linalg.qr(Z)
            YR = np.linalg.solve(s * I - sm.A_R, inputs_R)
            ref = R1 * w * np.linalg.norm(YR - Q @ (Q.conj().T @ YR), 2)
            if ref > best["reference"][0]:
                best["reference"] = (float(ref), mu.tolist(), float(wk))
            if ker_C.shape[1]:
                smin = np.linalg.svd((s * I - Amu) @ ker_C, compute_uv=False)[-1]
                est = R2 * w / smin
                if est > best["estimation"][0]:
                    best["estimation"] = (float(est), mu.tolist(), float(wk))
    out = {k: {"value": v[0], "membership": v[1], "omega": v[2]} for k, v in best.items()}
    out["bound"] = max(out["reference"]["value"], out["estimation"]["value"])
    out["weight"] = weight
    out["R1"], out["R2"] = float(R1), float(R2)
    return out


def frozen_closed_loop(sm, K, G, mu):
    """A(mu, mu) and B_v(mu) of eq. (22) with the same membership row ``mu`` at every node
    (Psi_32 = 0), gains K (M, p, N), G (M, N, q)."""
    N = sm.N
    mu = np.asarray(mu, dtype=float)
    Z = np.zeros((N, N))
    Amu = float(mu @ np.asarray(sm.A_local, dtype=float)) * np.eye(N) + sm.T
    Kmu = sum(mu[i] * np.asarray(K[i]) for i in range(len(mu)))
    Gmu = sum(mu[i] * np.asarray(G[i]) for i in range(len(mu)))
    BK = sm.B @ Kmu
    A = np.block([[sm.A_R, Z, Z], [-BK, Amu + BK, -BK], [Z, Z, Amu + Gmu @ sm.C]])
    nr, nd, nn = sm.B_R.shape[1], sm.Bd.shape[1], sm.Dn.shape[1]
    Bv = np.block([[sm.B_R, np.zeros((N, nd + nn))],
                   [np.zeros((N, nr)), sm.Bd, np.zeros((N, nn))],
                   [np.zeros((N, nr)), sm.Bd, Gmu @ sm.Dn]])
    return A, Bv


def frozen_hinf_gain(sm, K, G, mu, *, R1: float = 1.0, R2: float = 1.0, weight: str = "dx", omegas=None) -> dict:
    """max_w ||R (jw - A)^-1 [I, B_v]|| for the frozen loop of ``frozen_closed_loop`` (R of (24)
    with the weights of ``riemann_weight``); raises ValueError if A is not Hurwitz (no finite gain)."""
    A, Bv = frozen_closed_loop(sm, K, G, mu)
    ev = np.linalg.eigvals(A).real.max()
    if ev >= 0:
        raise ValueError(f"frozen closed loop at mu={list(mu)} is not Hurwitz (max Re eig {ev:.4g}): no finite gain")
    N = sm.N
    w = riemann_weight(sm.dx, weight)
    R = np.zeros((2 * N, 3 * N))
    R[:N, :N] = R1 * w * np.eye(N)
    R[:N, N:2 * N] = -R1 * w * np.eye(N)
    R[N:, 2 * N:] = R2 * w * np.eye(N)
    Bfull = np.hstack([np.eye(3 * N), Bv])
    om = _default_omegas() if omegas is None else np.asarray(omegas, dtype=float)
    vals = [np.linalg.norm(R @ np.linalg.solve(1j * wk * np.eye(3 * N) - A, Bfull), 2) for wk in om]
    k = int(np.argmax(vals))
    return {"value": float(vals[k]), "omega": float(om[k]), "per_omega": np.asarray(vals)}
