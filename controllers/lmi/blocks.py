"""Numeric building blocks shared by the theorems: weights, uncertainty rows, gain limits, the
tracking augmentation in error coordinates."""
from __future__ import annotations

import numpy as np

from models.ts_model import TSModel

from .core import LMIProblem

__all__ = ["psd_sqrt", "weight", "hurwitz", "tracking_augmentation", "gain_limit",
           "uncertainty_terms", "epsilon_vars", "with_uncertainty", "gains_from"]


def weight(name: str, W, size: int) -> np.ndarray:
    """Validate a symmetric positive-definite weight of the given size (scalars allowed)."""
    W = np.atleast_2d(np.asarray(W, dtype=float))
    if W.shape == (1, 1) and size > 1:
        W = W[0, 0] * np.eye(size)
    if W.shape != (size, size):
        raise ValueError(f"{name} must be {size}x{size}, got shape {W.shape}")
    if not np.all(np.isfinite(W)):
        raise ValueError(f"{name} has non-finite entries")
    if not np.allclose(W, W.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise ValueError(f"{name} must be symmetric")
    lam = np.linalg.eigvalsh(0.5 * (W + W.T))
    if lam[0] <= 0:
        raise ValueError(f"{name} must be positive definite, smallest eigenvalue is {lam[0]:.3g}")
    return 0.5 * (W + W.T)


def psd_sqrt(W: np.ndarray) -> np.ndarray:
    """Symmetric square root of a positive-definite matrix (Schur blocks W^(1/2) Y with -I)."""
    lam, V = np.linalg.eigh(W)
    return (V * np.sqrt(lam)) @ V.T


def hurwitz(name: str, A, n: int) -> np.ndarray:
    A = np.asarray(A, dtype=float)
    if A.shape != (n, n):
        raise ValueError(f"{name} must be {n}x{n}, got shape {A.shape}")
    ev = np.linalg.eigvals(A)
    if not np.all(ev.real < 0):
        raise ValueError(f"{name} must be asymptotically stable (Hurwitz); eigenvalues {np.round(ev, 4).tolist()}")
    return A


def tracking_augmentation(model: TSModel, Ar: np.ndarray):
    """Augmented tracking matrices in error coordinates xi = (e, x_r), e = x - x_r.

    From x_bar = (x, x_r) with A_bar_i = diag(A_i, A_r), B_bar_i = [B_i; 0] (eq. 3.12), the
    congruence T = [[I, -I], [0, I]] gives (eq. 4.54)
        A_xi_i = [[A_i, A_i - A_r], [0, A_r]],   B_xi_i = [B_i; 0].
    Returns (A_xi (r, 2n, 2n), B_xi (r, 2n, m), T).
    """
    n, r, m = model.n_states, model.n_rules, model.n_inputs
    I = np.eye(n)
    T = np.block([[I, -I], [np.zeros((n, n)), I]])
    Ax = np.zeros((r, 2 * n, 2 * n))
    Ax[:, :n, :n] = model.A
    Ax[:, :n, n:] = model.A - Ar
    Ax[:, n:, n:] = Ar
    Bx = np.zeros((r, 2 * n, m))
    Bx[:, :n, :] = model.B
    return Ax, Bx, T


def uncertainty_terms(model: TSModel, i: int, n_aug: int = 0, repeat_n1: bool = False):
    """(M, N1, N2) per uncertainty term for rule i, padded to the augmented state if needed.

    For tracking in error coordinates (eq. 4.54): M_bar = [M; 0], N1_bar = [N1, N1]
    (because dA acts on x = e + x_r), N2_bar = N2.  Without norm-bounded data returns [].
    """
    nb = model.norm_bounded
    if nb is None:
        return []
    out = []
    n = model.n_states
    for Ml, N1l, N2l in zip(nb.M, nb.N1, nb.N2):
        M, N1, N2 = Ml[i], N1l[i], N2l[i]
        if n_aug:
            M = np.vstack([M, np.zeros((n_aug - n, M.shape[1]))])
            N1 = np.hstack([N1, N1]) if repeat_n1 else np.hstack([N1, np.zeros((N1.shape[0], n_aug - n))])
        out.append((M, N1, N2))
    return out


def with_uncertainty(rows: list, terms, eps, Y, X) -> list:
    """Add one rule's norm-bounded uncertainty to a lower-triangular block list (in place):
    sum_l eps_l M_l M_l^T to block (0, 0) and the Schur rows [N1_l Y + N2_l X, 0, ..., -eps_l I]
    -- the S-procedure bound of Appendix A (eq. A.14/A.19) in Y coordinates, used by eq. (2.46),
    (3.50), (4.5), (4.34) and (4.55)."""
    for (M, _, _), e in zip(terms, eps):
        rows[0][0] = rows[0][0] + e * (M @ M.T)
    for (M, N1, N2), e in zip(terms, eps):
        rows.append([N1 @ Y + N2 @ X] + [None] * (len(rows) - 1) + [-e * np.eye(M.shape[1])])
    return rows


def epsilon_vars(prob: LMIProblem, model: TSModel, per_rule: bool, eq: str):
    """Scalar multipliers eps (shared over rules: eps[l]; per rule: eps[i][l]), each > 0."""
    nb = model.norm_bounded
    L = nb.n_terms
    if per_rule:
        eps = [[prob.scalar(f"eps_{i + 1}_{l + 1}") for l in range(L)] for i in range(model.n_rules)]
        flat = [e for row in eps for e in row]
    else:
        eps = [prob.scalar(f"eps_{l + 1}") for l in range(L)]
        flat = eps
    for k, e in enumerate(flat):
        prob.lmi(f"{eq} epsilon > 0", f"{e.name()}", [[e]], sense=">")
    return eps


def gain_limit(prob: LMIProblem, Y, Xs, a1: float, a2: float, eq: str = "(4.77)-(4.78)"):
    """Remark 4.1: Y > a1 I (4.77) and [[-a2 I, *], [X_j^T, -I]] < 0 (4.78), i.e.
    ||X_j||^2 < a2, so ||K_j|| = ||X_j Y^-1|| < sqrt(a2)/a1.  (4.79)-(4.80) is the same
    with X_j = [X1_j, X2_j]."""
    if not (a1 > 0 and a2 > 0):
        raise ValueError(f"gain limits need a1 > 0 and a2 > 0, got a1={a1!r}, a2={a2!r}")
    k = Y.shape[0]
    prob.lmi(f"{eq} Y > a1 I", "Y", Y - a1 * np.eye(k), sense=">")
    for j, X in enumerate(Xs):
        m = X.shape[0]
        prob.lmi(f"{eq} ||X_j|| limit", f"j={j + 1}", [[-a2 * np.eye(m)], [X.T, -np.eye(X.shape[1])]], sense="<")


def gains_from(Xs, Y) -> np.ndarray:
    """K_j = X_j Y^-1 for all j (solved, not inverted)."""
    Y = 0.5 * (Y + Y.T)
    return np.stack([np.linalg.solve(Y, X.T).T for X in Xs])
