"""Measurement model as a wrapper: the observation becomes y = C x + noise; the full state stays in
``info["x"]`` for metrics.

``MeasuredObservation(env, index=[0, 2], noise_std=0.01)`` returns ``[x[index] + n, x_r]`` (the
reference part of the observation, if the env has one, is passed on unchanged: the reference model
runs in the controller's environment).  ``C=`` gives a general output matrix instead of ``index``.
y is computed from the true (noise-free) plant state ``env.unwrapped.state``; the noise is Gaussian,
seeded from the env's ``reset(seed=...)``.  A small gymnasium
``ObservationWrapper`` until the core envs carry a measurement spec of their own.
"""
from __future__ import annotations

from typing import Sequence

import gymnasium as gym
import numpy as np

__all__ = ["MeasuredObservation"]


class MeasuredObservation(gym.ObservationWrapper):
    def __init__(self, env: gym.Env, index: Sequence[int] | None = None, *, C=None, noise_std=0.0):
        super().__init__(env)
        base = env.unwrapped
        n = int(getattr(base, "n_x", env.observation_space.shape[0]))
        if (index is None) == (C is None):
            raise ValueError("give exactly one of index= (measured state entries) or C= (output matrix)")
        if C is None:
            idx = [int(i) for i in index]
            bad = [i for i in idx if not 0 <= i < n]
            if not idx or bad:
                raise ValueError(f"measured indices must lie in 0..{n - 1}, got {list(index)}")
            C = np.eye(n)[idx]
        C = np.atleast_2d(np.asarray(C, dtype=float))
        if C.shape[1] != n:
            raise ValueError(f"C must have {n} columns (the plant state), got shape {C.shape}")
        self.C = C
        q = C.shape[0]
        std = np.broadcast_to(np.asarray(noise_std, dtype=float), (q,)).copy()
        if np.any(std < 0) or not np.all(np.isfinite(std)):
            raise ValueError(f"noise_std must be finite and >= 0, got {noise_std!r}")
        self.noise_std = std
        slices = getattr(base, "obs_slices", None)
        self._ref = slices.get("x_r") if isinstance(slices, dict) else None
        n_ref = 0 if self._ref is None else len(range(*self._ref.indices(env.observation_space.shape[0])))
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (q + n_ref,), np.float64)
        self._rng = np.random.default_rng()

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng([int(seed), 7919])
        return super().reset(seed=seed, options=options)

    def observation(self, obs):
        base = self.env.unwrapped
        x = np.asarray(base.state if hasattr(base, "state") else obs, dtype=float)[: self.C.shape[1]]
        y = self.C @ x
        if np.any(self.noise_std > 0):
            y = y + self.noise_std * self._rng.standard_normal(y.shape[0])
        if self._ref is None:
            return y
        return np.concatenate([y, np.asarray(obs, dtype=float)[self._ref]])
