"""Reference model ``x_r' = A_r x_r + D_r r(t)`` advanced exactly per control step.

For a :class:`~envs.specs.Sinusoids` input the model is augmented with the exosystem that
generates r (``s = [1, sin w_k t, cos w_k t, ...]``, itself known in closed form), so one
matrix exponential gives the exact transition: ``x_r(t+dt) = Phi x_r(t) + Psi s(t)``.  For any
other callable r, r is interpolated by the quadratic through its values at the start, midpoint
and end of the step and that polynomial input is integrated exactly (error O(dt^4) per step).
"""

from __future__ import annotations

import copy
from typing import Any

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

    @classmethod
    def from_spec(cls, spec, n_x: int, dt: float, plant: str = "the plant") -> "ReferenceModel":
        """The model of an active :class:`~envs.specs.ReferenceSpec` (a preset of
        :data:`envs.presets.REFERENCES` or ``A_r``, ``D_r``, ``r``, ``x0``) for ``n_x`` states on
        the control period ``dt``; ValueError names what does not fit."""
        from . import presets

        x0_override = spec.x0
        if spec.preset is not None:
            preset = presets.REFERENCES.get(spec.preset)
            if preset is None:
                raise ValueError(f"unknown reference preset {spec.preset!r}; presets: {sorted(presets.REFERENCES)}")
            spec = preset.spec
        A = np.asarray(spec.A_r, dtype=float)
        n = n_x
        if A.shape != (n, n):
            raise ValueError(f"reference A_r must be ({n}, {n}) for {plant}, got {A.shape}")
        if spec.r is not None:
            r0 = np.asarray(spec.r(0.0), dtype=float).reshape(-1)
            n_r = r0.shape[0]
            if not np.all(np.isfinite(r0)):
                raise ValueError(f"reference input must be finite, got r(0)={r0!r}")
        else:
            n_r = n
        D_r = np.eye(n, n_r) if spec.D_r is None else np.asarray(spec.D_r, dtype=float)
        if D_r.shape != (n, n_r):
            raise ValueError(f"reference D_r must have shape ({n}, {n_r}), got {D_r.shape}")
        x0 = spec.x0 if x0_override is None else x0_override
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
        if x0.shape != (n,):
            raise ValueError(f"reference x0 must have length {n}, got {x0.shape}")
        return cls(A, D_r, spec.r, x0, dt)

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
            # input polynomial over the step, r(t + s) ~ c0 + c1 s + c2 s^2 (through r at the start,
            # midpoint and end), integrated exactly: Van Loan's augmented exponential
            nr = self.D_r.shape[1]
            big = np.zeros((n + 3 * nr, n + 3 * nr))
            big[:n, :n] = self.A_r
            big[:n, n : n + nr] = self.D_r
            big[n : n + nr, n + nr : n + 2 * nr] = np.eye(nr)
            big[n + nr : n + 2 * nr, n + 2 * nr :] = np.eye(nr)
            E = expm(big * self.dt)
            self._Phi = E[:n, :n].copy()
            self._G0 = E[:n, n : n + nr].copy()
            self._G1 = E[:n, n + nr : n + 2 * nr].copy()
            self._G2 = 2.0 * E[:n, n + 2 * nr :]  # the third block carries 2 c2
            self._mode = "none" if r is None else "poly"
        self.reset()

    def reset(self, x0: np.ndarray | None = None) -> np.ndarray:
        """Restart at time 0 from ``x0`` (default: the model's initial state)."""
        self.x = (self.x0 if x0 is None else np.asarray(x0, dtype=float)).copy()
        self.t = 0.0
        self._k = 0
        return self.x

    def signature(self) -> tuple:
        """What the model's trajectory depends on besides its state and step (matrices, input):
        models with equal signatures, states and steps step identically (the vector env steps
        such a group once)."""
        return (self._mode, self._Phi.tobytes(), getattr(self, "_Psi", np.zeros(0)).tobytes(),
                getattr(self, "_omega", np.zeros(0)).tobytes(), id(self.r) if self._mode == "poly" else 0)

    def at(self, x: np.ndarray, k: int) -> "ReferenceModel":
        """A copy of the model at state ``x`` after ``k`` steps."""
        other = copy.deepcopy(self)
        other.x = np.asarray(x, dtype=float).copy()
        other._k = int(k)
        other.t = other._k * other.dt
        return other

    def rate(self, x_r: np.ndarray, t: float) -> np.ndarray:
        """``x_r' = A_r x_r + D_r r(t)`` (what a model-matching feed-forward needs besides x_r)."""
        return self.A_r @ x_r + self.input(t)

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
        elif self._mode == "poly":
            dt = self.dt
            r0 = np.asarray(self.r(t), dtype=float).reshape(-1)
            rm = np.asarray(self.r(t + 0.5 * dt), dtype=float).reshape(-1)
            r1 = np.asarray(self.r(t + dt), dtype=float).reshape(-1)
            c1 = (4.0 * rm - 3.0 * r0 - r1) / dt
            c2 = 2.0 * (r1 - 2.0 * rm + r0) / (dt * dt)
            self.x = self._Phi @ self.x + self._G0 @ r0 + self._G1 @ c1 + self._G2 @ c2
        else:
            self.x = self._Phi @ self.x
        self._k += 1
        self.t = self._k * self.dt
        return self.x
