"""Reference model ``x_r' = A_r x_r + D_r r(t)`` advanced exactly per control step.

For a :class:`~envs.specs.Sinusoids` input the model is augmented with the exosystem that
generates r (``s = [1, sin w_k t, cos w_k t, ...]``, itself known in closed form), so one
matrix exponential gives the exact transition: ``x_r(t+dt) = Phi x_r(t) + Psi s(t)``.  For any
other callable r the exact zero-order-hold map is used with r evaluated at the step midpoint.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
from scipy.linalg import expm

from .specs import Sinusoids


class ReferenceModel:
    """Discrete-time exact reference model.

    Parameters
    ----------
    A_r : (n, n) array
    D_r : (n, n_r) array
    r : Sinusoids, callable or None
    x0 : (n,) array
    dt : float
        Step of :meth:`step`, s (the control period).
    """

    def __init__(self, A_r: np.ndarray, D_r: np.ndarray, r: Any, x0: np.ndarray, dt: float) -> None:
        self.A_r = np.asarray(A_r, dtype=float)
        self.D_r = np.asarray(D_r, dtype=float)
        self.r = r
        self.x0 = np.asarray(x0, dtype=float).copy()
        self.dt = float(dt)
        n = self.A_r.shape[0]
        self.n = n
        if isinstance(r, Sinusoids):
            om = r._om
            k = len(om)
            ns = 1 + 2 * k
            S = np.zeros((ns, ns))
            Cs = np.zeros((r.n, ns))
            Cs[:, 0] = r._off
            for i, w in enumerate(om):
                a, b = 1 + 2 * i, 2 + 2 * i  # sin, cos
                S[a, b] = w
                S[b, a] = -w
                Cs[:, a] = r._sa[i]
                Cs[:, b] = r._ca[i]
            big = np.zeros((n + ns, n + ns))
            big[:n, :n] = self.A_r
            big[:n, n:] = self.D_r @ Cs
            big[n:, n:] = S
            E = expm(big * self.dt)
            self._Phi = E[:n, :n].copy()
            self._Psi = E[:n, n:].copy()
            self._omega = np.asarray(om, dtype=float)
            self._s = np.empty(ns)
            self._s[0] = 1.0
            self._mode = "exo"
        else:
            big = np.zeros((2 * n, 2 * n))
            big[:n, :n] = self.A_r
            big[:n, n:] = np.eye(n)
            E = expm(big * self.dt)
            self._Phi = E[:n, :n].copy()
            self._Gam = E[:n, n:] @ self.D_r  # int_0^dt e^{A s} ds D_r
            self._mode = "none" if r is None else "zoh"
        self.reset()

    def reset(self, x0: np.ndarray | None = None) -> np.ndarray:
        """Restart at time 0 from ``x0`` (default: the model's initial state)."""
        self.x = (self.x0 if x0 is None else np.asarray(x0, dtype=float)).copy()
        self.t = 0.0
        self._k = 0
        return self.x

    def input(self, t: float) -> np.ndarray:
        """``D_r r(t)``."""
        if self.r is None:
            return np.zeros(self.n)
        return self.D_r @ np.asarray(self.r(t), dtype=float).reshape(-1)

    def step(self) -> np.ndarray:
        """Advance by ``dt``; returns the new state (the same array object, updated)."""
        t = self._k * self.dt
        if self._mode == "exo":
            ph = self._omega * t
            s = self._s
            s[1::2] = np.sin(ph)
            s[2::2] = np.cos(ph)
            self.x = self._Phi @ self.x + self._Psi @ s
        elif self._mode == "zoh":
            r = np.asarray(self.r(t + 0.5 * self.dt), dtype=float).reshape(-1)
            self.x = self._Phi @ self.x + self._Gam @ r
        else:
            self.x = self._Phi @ self.x
        self._k += 1
        self.t = self._k * self.dt
        return self.x
