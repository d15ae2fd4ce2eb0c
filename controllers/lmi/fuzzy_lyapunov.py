"""Stability with a fuzzy (membership-dependent) Lyapunov function, thesis Ch. 1 eq. (1.17)
(Tanaka, Hori & Wang 2003, "A multiple Lyapunov function approach to stabilization of fuzzy control
systems", IEEE TFS 11(4), Theorem 2, the analysis form).

For x' = sum_i mu_i A_i x (Theorem 1) or the PDC loop x' = sum_i sum_j mu_i mu_j G_ij x, G_ij = A_i + B_i K_j
(Theorem 2), and V = x' P(mu) x, P(mu) = sum_k mu_k P_k, with the membership rates bounded, |mu_k'| <= phi_k:

    V' = x' (sum_k mu_k' P_k + sum_k sum_i sum_j mu_k mu_i mu_j He(P_k G_ij)) x.

Since sum_k mu_k' = 0, sum_k mu_k' P_k = sum_k mu_k' (P_k + X) for any symmetric X, and with P_k + X >= 0
it is at most P_phi = sum_k phi_k (P_k + X).  So V' < 0 whenever P_k > 0, P_k + X >= 0 (k = 1..r) and

    open loop:  P_phi + He(P_i A_i) < 0,  2 P_phi + He(P_i A_j + P_j A_i) < 0     (i < j)
    PDC loop:   P_phi + He(P_k G_ii) < 0,  2 P_phi + He(P_k (G_ij + G_ji)) < 0     (all k, i < j)

(each multiplied by mu_k mu_i (mu_j) and summed, with sum mu_i mu_j = 1).  The result is local in the
sense of its hypothesis: it holds along trajectories whose memberships change no faster than phi (the
user checks |mu_k'| <= phi_k on the region of interest, e.g. from bounds on x' and the slopes of the sets).
With P_1 = ... = P_r it is the common quadratic Lyapunov function (then P_phi drops out: X = -P).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .core import LMIProblem, he

__all__ = ["fuzzy_lyapunov_stability"]


def fuzzy_lyapunov_stability(model: TSModel, phi, K=None, *, solver: str = "auto", margin: float = 1e-7):
    """The conditions of the module docstring for ``model`` (its A_i, or A_i + B_i K_j with PDC gains ``K``
    (r, m, n)) and membership-rate bounds ``phi`` (scalar or (r,), >= 0).  Returns the verified Solution
    (``P1``..``Pr``, ``X``); raises the engine's LMIError (InfeasibleDesign...) when not certified."""
    n, r = model.n_states, model.n_rules
    ph = np.broadcast_to(np.asarray(phi, dtype=float), (r,)).copy()
    if not np.all(np.isfinite(ph)) or np.any(ph < 0):
        raise ValueError(f"phi must be >= 0 (scalar or one per rule), got {phi!r}")
    if K is not None:
        Ks = np.asarray(K, dtype=float)
        if Ks.shape != (r, model.n_inputs, n) or not np.all(np.isfinite(Ks)):
            raise ValueError(f"K must be finite of shape {(r, model.n_inputs, n)}, got {Ks.shape}")
        G = [[model.A[i] + model.B[i] @ Ks[j] for j in range(r)] for i in range(r)]
    prob = LMIProblem("fuzzy Lyapunov function (Tanaka-Hori-Wang 2003), membership rates |mu_k'| <= phi_k",
                      margin=margin)
    P = [prob.sym(f"P{k + 1}", n) for k in range(r)]
    X = prob.sym("X", n)
    for k in range(r):
        prob.lmi("P_k >= I (normalization: the conditions are homogeneous)", f"k={k + 1}", P[k] - np.eye(n),
                 sense=">=")
        prob.lmi("P_k + X >= 0", f"k={k + 1}", P[k] + X, sense=">=")
    Pphi = sum(ph[k] * (P[k] + X) for k in range(r))
    if K is None:       # Theorem 1
        for i in range(r):
            prob.lmi("P_phi + He(P_i A_i) < 0", f"i={i + 1}", Pphi + he(P[i] @ model.A[i]), sense="<")
            for j in range(i + 1, r):
                prob.lmi("2 P_phi + He(P_i A_j + P_j A_i) < 0", f"i={i + 1},j={j + 1}",
                         2 * Pphi + he(P[i] @ model.A[j] + P[j] @ model.A[i]), sense="<")
    else:               # Theorem 2 (analysis of given gains)
        for k in range(r):
            for i in range(r):
                prob.lmi("P_phi + He(P_k G_ii) < 0", f"k={k + 1},i={i + 1}", Pphi + he(P[k] @ G[i][i]), sense="<")
                for j in range(i + 1, r):
                    prob.lmi("2 P_phi + He(P_k (G_ij + G_ji)) < 0", f"k={k + 1},i={i + 1},j={j + 1}",
                             2 * Pphi + he(P[k] @ (G[i][j] + G[j][i])), sense="<")
    return prob.solve(solver)
