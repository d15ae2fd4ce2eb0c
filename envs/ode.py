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

from tsfuzzy.models.plants.common import OdePlant

from .core import TSFuzzyEnv
from .injection import Window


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
        self._win = Window()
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

    def _prepare_episode(self) -> None:
        self._ep_sched = self._ep_W = self._ep_DW = None
        self._win = Window()
        if self._pert.sched or self._dist.mode is not None:
            self._fill_window(0)

    def _fill_window(self, k0: int) -> None:
        """Precompute schedules (held per physics step) and w on the half-step grid from step k0."""
        h = self.physics_dt
        n, ks = self._win.times(k0, self.frame_skip, h)
        if self._pert.sched:
            self._ep_sched = self._pert.at(ks * h)
        if self._dist.mode is not None:
            # RK4 stages of window row j use half-step points 2j, 2j+1, 2j+2
            W = self._dist.at((2 * k0 + np.arange(2 * n + 1)) * (0.5 * h))
            self._ep_W = W
            self._ep_DW = W @ self._dist.D.T if self._dist.mode == "state" else W

    def _advance(self, runs: list, k0: int) -> str | None:
        h = self.physics_dt
        mode = self._dist.mode
        sched_or_w = bool(self._pert.sched) or mode is not None
        if sched_or_w and not self._win.covers(k0, self.frame_skip):
            self._fill_window(k0)
        DW = self._ep_DW
        sched = self._ep_sched
        x = self._xs
        j = k0 - self._win.start if sched_or_w else 0  # row of the window
        k = k0
        f = self._plant_now.dynamics
        for v, c in runs:
            for _ in range(c):
                t = k * h
                if sched is not None:
                    for i, name in enumerate(self._pert.names):
                        self._current[name] = float(sched[j, i])
                    self._plant_now = self.plant.with_values(self._current)
                    f = self._plant_now.dynamics
                try:
                    if mode is None:
                        k1 = f(x, v, t)
                        k2 = f(x + 0.5 * h * k1, v, t + 0.5 * h)
                        k3 = f(x + 0.5 * h * k2, v, t + 0.5 * h)
                        k4 = f(x + h * k3, v, t + h)
                    elif mode == "input":
                        w0, w1, w2 = DW[2 * j], DW[2 * j + 1], DW[2 * j + 2]
                        k1 = f(x, v + w0, t)
                        k2 = f(x + 0.5 * h * k1, v + w1, t + 0.5 * h)
                        k3 = f(x + 0.5 * h * k2, v + w1, t + 0.5 * h)
                        k4 = f(x + h * k3, v + w2, t + h)
                    else:
                        w0, w1, w2 = DW[2 * j], DW[2 * j + 1], DW[2 * j + 2]
                        k1 = f(x, v, t) + w0
                        k2 = f(x + 0.5 * h * k1, v, t + 0.5 * h) + w1
                        k3 = f(x + 0.5 * h * k2, v, t + 0.5 * h) + w1
                        k4 = f(x + h * k3, v, t + h) + w2
                    x_new = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                except (ValueError, OverflowError, ZeroDivisionError, FloatingPointError) as exc:
                    self._xs = x  # the plant's equations fail for this state (e.g. sin of an overflowed angle)
                    return f"the plant's dynamics fail after t={t:.6g} ({type(exc).__name__}: {exc})"
                if not math.isfinite(float(x_new.sum())):
                    self._xs = x
                    return f"non-finite state after t={t + h:.6g}"
                x = x_new
                j += 1
                k += 1
        self._xs = x
        if mode is not None:
            self._w_last = self._ep_W[2 * (j - 1)].copy()
        return None

    def _read_state(self) -> np.ndarray:
        return self._xs.copy()

    def current_plant(self) -> OdePlant:
        return self._plant_now

    def render(self):
        """ODE plants have no rendering; returns None."""
        return None
