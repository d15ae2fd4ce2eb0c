"""Shared checks of parameters: each returns the checked value or raises a ValueError naming the
parameter and the value (the project's rule for bad input).  Used by the plants' parameter
checks (``models.plants``), the env core (time grid, weights, initial noise) and ``LMIProblem``
(scale, margin); the message wording is the caller's (``what``), so errors read as before."""
from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["positive", "nonnegative", "weight_matrix"]


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(value)
    except TypeError:  # not a real number (a string, None, an array)
        return False


def positive(name: str, value: Any, what: str = "positive") -> float:
    """``value`` as a float if it is a finite number > 0, else ``ValueError("<name> must be <what>,
    got <value>")``."""
    if not (_finite(value) and value > 0):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return float(value)


def nonnegative(name: str, value: Any, what: str = ">= 0") -> float:
    """``value`` as a float if it is a finite number >= 0, else ``ValueError`` as :func:`positive`."""
    if not (_finite(value) and value >= 0):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return float(value)


def weight_matrix(name: str, M: Any, n: int, *, definite: str = "semidefinite") -> np.ndarray:
    """An (n, n) weight from a scalar (times I), a length-n diagonal or an (n, n) matrix: finite,
    symmetric and positive semidefinite (``definite="semidefinite"``, the envs' reward weights) or
    positive definite (``"positive"``, the theorems' Q and R); the one validator of envs and
    theorems.  A symmetric matrix is returned exactly as given (an env's Q is used as it is)."""
    if definite not in ("semidefinite", "positive"):
        raise ValueError(f"definite must be 'semidefinite' or 'positive', got {definite!r}")
    try:
        A = np.asarray(M, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a scalar, a length-{n} vector or a finite ({n}, {n}) matrix, "
                         f"got {M!r}") from None
    if A.ndim == 0 or A.shape == (1, 1) and n > 1:
        A = float(A.reshape(())) * np.eye(n)
    elif A.ndim == 1:
        if A.shape != (n,):
            raise ValueError(f"{name} diagonal must have length {n}, got {A.shape}")
        A = np.diag(A)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise ValueError(f"{name} must be a scalar, a length-{n} vector or a finite ({n}, {n}) matrix, got {M!r}")
    if not np.allclose(A, A.T, rtol=1e-12, atol=1e-12 * max(1.0, float(np.abs(A).max()))):
        raise ValueError(f"{name} must be symmetric, got {M!r}")
    lam = float(np.linalg.eigvalsh(0.5 * A + 0.5 * A.T)[0])      # (A + A' overflows for entries near 1.8e308)
    if definite == "positive" and lam <= 0:
        raise ValueError(f"{name} must be positive definite, smallest eigenvalue is {lam:.3g}")
    if definite == "semidefinite" and lam < -1e-12 * max(1.0, float(np.abs(A).max())):
        raise ValueError(f"{name} must be positive semidefinite, smallest eigenvalue is {lam:.3g}")
    return A
