"""ODE-backed environment: the same interface for the seeds' plants without rigid bodies.

Fixed-step classical Runge-Kutta (RK4) at ``physics_dt``.  The applied input is held constant
over each physics step (so a delay that is a multiple of the physics step is represented
exactly, as in the MuJoCo environments); the seed's time-varying uncertainties (e.g. d1(t),
d2(t) of eq. 4.30) and the disturbance ``w(t)`` are evaluated at the RK4 stage times;
perturbation schedules of parameters are held over each physics step.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from models.plants.common import OdePlant

from .base import TSFuzzyEnv, _vectorized


class OdePlantEnv(TSFuzzyEnv):
    """Environment integrating an :class:`~models.plants.common.OdePlant` with RK4.

    Perturbable names are the plant's parameters (``plant.perturbable``); ``info["masses"]``
    carries their current values.  No rendering (``render_modes = []``).
    """

    metadata = {"render_modes": [], "render_fps": 100}

    def __init__(self, plant: OdePlant, **kwargs: Any) -> None:
        self.default_physics_dt = plant.default_physics_dt
        self.default_control_dt = plant.default_control_dt
        self.default_t_final = plant.default_t_final
        super().__init__(plant, **kwargs)

    # ---- backend
    def _backend_init(self) -> None:
        self._xs = np.zeros(self.n_x)
        self._plant_now = self.plant
        self._current = self.plant.values()

    @property
    def perturbable(self) -> tuple[str, ...]:
        return tuple(self.plant.perturbable)

    def nominal_values(self) -> dict[str, float]:
        return self.plant.values()

    def _backend_reset(self, x0: np.ndarray, values: dict[str, float]) -> None:
        self._current = dict(values)
        self._plant_now = self.plant.with_values(values)
        self._xs = x0[: self.n_x].copy()

    def _advance(self, runs: list, k0: int) -> str | None:
        h = self.physics_dt
        n_f = self.frame_skip
        mode = self._w_mode
        W = None
        if mode is not None:
            # w at the RK4 stage times t, t + h/2, t + h of every physics step
            tk = (k0 + np.arange(n_f)) * h
            ts = np.stack([tk, tk + 0.5 * h, tk + h], axis=1).reshape(-1)
            W = _vectorized(self._w_signal, ts, "disturbance signal")
            if W.ndim == 1:
                W = W[:, None]
            W = (W * self._w_gain).reshape(n_f, 3, -1)
            self._w_last = W[-1, 0].copy()
            if mode == "state":
                W = W @ self._w_D.T  # D w, (n_f, 3, n_x)
        sched = self._p_sched
        x = self._xs
        j = 0
        for v, c in runs:
            for _ in range(c):
                t = (k0 + j) * h
                if sched:
                    vals = {k: float(_vectorized(fn, np.array([t]), k)[0]) for k, fn in sched.items()}
                    self._current.update(vals)
                    self._plant_now = self.plant.with_values(self._current)
                f = self._plant_now.dynamics
                if W is None:
                    k1 = f(x, v, t)
                    k2 = f(x + 0.5 * h * k1, v, t + 0.5 * h)
                    k3 = f(x + 0.5 * h * k2, v, t + 0.5 * h)
                    k4 = f(x + h * k3, v, t + h)
                elif mode == "input":
                    w = W[j]
                    k1 = f(x, v + w[0], t)
                    k2 = f(x + 0.5 * h * k1, v + w[1], t + 0.5 * h)
                    k3 = f(x + 0.5 * h * k2, v + w[1], t + 0.5 * h)
                    k4 = f(x + h * k3, v + w[2], t + h)
                else:
                    dw = W[j]
                    k1 = f(x, v, t) + dw[0]
                    k2 = f(x + 0.5 * h * k1, v, t + 0.5 * h) + dw[1]
                    k3 = f(x + 0.5 * h * k2, v, t + 0.5 * h) + dw[1]
                    k4 = f(x + h * k3, v, t + h) + dw[2]
                x_new = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                if not math.isfinite(float(x_new.sum())):
                    return f"non-finite state after t={t + h:.6g}"
                x = x_new
                j += 1
        self._xs = x
        return None

    def _read_state(self) -> np.ndarray:
        return self._xs.copy()

    def _current_values(self) -> dict[str, float]:
        return dict(self._current)

    def current_plant(self) -> OdePlant:
        return self._plant_now

    def render(self):
        """ODE plants have no rendering; returns None."""
        return None
