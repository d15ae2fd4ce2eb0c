"""Baseline policies to compare a design with: zero input and LQR on the plant's linearization.

A policy is a callable ``policy(obs) -> action`` on an env's observation layout
``[x, extras, x_r]`` (``x_index`` / ``r_index`` pick the seed states and the reference).
numpy/scipy only; no env is imported.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["LinearPolicy", "ZeroPolicy", "lqr_gain", "regulation_policy", "BASELINES"]

#: baseline names accepted by :func:`controllers.evaluation.load_source`
BASELINES = ("zero", "lqr")


class LinearPolicy:
    """u = K (x - x_r) (or K x without a reference) on the env's observation layout."""

    def __init__(self, K: np.ndarray, x_index: Sequence[int], r_index: Sequence[int] | None):
        self.K = np.asarray(K, dtype=float)
        self.xi = np.asarray(x_index, dtype=np.intp)
        self.ri = None if not r_index else np.asarray(r_index, dtype=np.intp)

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=float)
        e = obs[self.xi] if self.ri is None else obs[self.xi] - obs[self.ri]
        return self.K @ e


class ZeroPolicy:
    """u = 0 (the open loop)."""

    def __init__(self, m: int):
        self.m = m

    def __call__(self, obs):
        return np.zeros(self.m)


def lqr_gain(plant, Q, R, eps: float = 1e-6) -> tuple[np.ndarray, dict]:
    """LQR gain K (u = K x) of the plant's analytic model linearized at the origin.

    The Jacobians are central differences of ``plant.dynamics`` at x = 0, u = 0 (step ``eps``);
    the origin must be an equilibrium.  Returns K and {A, B, P}.
    """
    import scipy.linalg as sl

    n, m = plant.n_x, plant.n_u
    x0, u0 = np.zeros(n), np.zeros(m)
    f0 = np.asarray(plant.dynamics(x0, u0), dtype=float)
    if np.abs(f0).max() > 1e-9:
        raise ValueError(f"the origin is not an equilibrium of {plant.name} (f(0, 0) = {f0.tolist()}); "
                         "the LQR baseline linearizes there")
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for i in range(n):
        d = np.zeros(n)
        d[i] = eps
        A[:, i] = (np.asarray(plant.dynamics(d, u0)) - np.asarray(plant.dynamics(-d, u0))) / (2 * eps)
    for j in range(m):
        d = np.zeros(m)
        d[j] = eps
        B[:, j] = (np.asarray(plant.dynamics(x0, d)) - np.asarray(plant.dynamics(x0, -d))) / (2 * eps)
    Q = np.asarray(Q, dtype=float)
    R = np.asarray(R, dtype=float)
    P = sl.solve_continuous_are(A, B, Q, R)
    K = -np.linalg.solve(R, B.T @ P)
    return K, {"A": A, "B": B, "P": P}


def regulation_policy(K, rule_base=None, **kw):
    """A PDC regulation policy u = sum mu_i K_i x; ``K`` (m, n) with no rule base: one rule."""
    from tsfuzzy.models.fuzzy import RuleBase

    from .pdc import PDCPolicy

    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        K = K[None]
    if rule_base is None:
        if K.shape[0] != 1:
            raise ValueError("several rules need a rule base")
        rule_base = RuleBase(premises=(), rules=({},))
    return PDCPolicy(rule_base, "regulation", K=K, **kw)
