"""``TSFuzzy/NerveHH-v0``: the Hodgkin-Huxley nerve fibre of seed 002 (eq. 38-40), method of lines.

Units as printed by the seed: time in ms, voltage in mV, currents in uA/cm^2 (the HH rate
functions are per ms).  State: the membrane voltage y at the grid nodes (``n_grid`` nodes of
``models.plants.nerve_hh.grid``, Neumann boundaries by default).  RK4 at ``physics_dt``, which must
satisfy h rho(J) <= 2.5 (``NerveHH.stable_step``: Gershgorin bound of the Jacobian, RK4's real
stability limit is 2.785); by default the largest such step that divides the control period.

Observation = the sensor readings, not the state:  z = h(x) y + D_n n(t), the linear interpolation
of y at x = 0.2, 0.4, 0.6, 0.8 plus the measurement noise n(t) (seed: sin t, D_n = [0, 1, 0, 1]),
then the reference state y_R of eq. (40) on the same grid (the reference model runs beside the
controller and is known to it).  ``obs_slices``: "z", "x_r" ("x" and "extra" are empty).  The true
state stays in ``info["x"]``.  Action = the five injected currents I_inj at x = 0.1 ... 0.9.
Disturbance: d(t) = sin t through g_d at x = 0.5 (scenario "seed002", the default).

Rendering (``render_mode="rgb_array"``): the spatiotemporal profile so far, y(x, t) as a colour
image (x down, t across; blue -5 mV to red 30 mV by default): reference, system and tracking error
stacked, like Fig. 3 (a)-(c).
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
from gymnasium import spaces

from tsfuzzy.models.plants.nerve_hh import NerveHH, grid, laplacian, patch_influence, reference_input

from .ode import OdePlantEnv

__all__ = ["NerveHHEnv"]


def _sin(t):
    return np.sin(np.asarray(t, dtype=float))


class NerveHHEnv(OdePlantEnv):
    """Seed 002's nerve fibre (see the module docstring).

    Parameters
    ----------
    params : NerveHHParams or dict (``n_grid`` sets the simulation grid).
    scenario : "seed002" (default: d = sin t at x = 0.5, n = sin t, y(x, 0) = 0, reference (40), 30 ms)
        or None (no disturbance, no noise, no reference).
    noise_signal : callable t -> n(t) (scalar), overrides the scenario's.
    noise_std : extra Gaussian noise on each sensor (seeded by ``reset(seed=)``).
    physics_dt : RK4 step [ms]; a step above the stability bound is a ValueError.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(self, params: Any = None, scenario: str | None = "seed002", *, noise_signal: Callable | None = None,
                 noise_std: float = 0.0, physics_dt: float | None = None, control_dt: float | None = None,
                 render_range=(-5.0, 30.0), **kwargs: Any) -> None:
        plant = NerveHH(params)
        p = plant.params
        cdt = plant.default_control_dt if control_dt is None else control_dt
        h_max = plant.stable_step()
        if physics_dt is None:
            physics_dt = cdt / math.ceil(cdt / h_max - 1e-12)
        elif physics_dt > h_max:
            raise ValueError(f"physics_dt={physics_dt!r} ms exceeds the RK4 stability bound {h_max:.4g} ms for "
                             f"n_grid={p.n_grid} (h rho(J) <= 2.5); use a smaller step or a coarser grid")
        if scenario not in (None, "seed002"):
            raise ValueError(f"unknown NerveHH scenario {scenario!r}; scenarios: 'seed002'")
        if scenario == "seed002":
            kwargs.setdefault("disturbance", {"signal": _sin, "entry": "state", "D": plant.Bd / p.c_m})
            L = laplacian(p.n_grid, p.boundary)
            A_R = -np.eye(p.n_grid) + 0.5 * L
            B_R = patch_influence((0.3, 0.7), p.n_grid, p.boundary, gain=200.0, patch=p.patch,
                                  name="reference inputs")
            kwargs.setdefault("reference", {"A_r": A_R, "D_r": B_R, "r": reference_input,
                                            "x0": np.zeros(p.n_grid)})
            kwargs.setdefault("x0", np.zeros(p.n_grid))
            kwargs.setdefault("init_noise", 0.0)
            if noise_signal is None:
                noise_signal = _sin
        if noise_std < 0 or not math.isfinite(noise_std):
            raise ValueError(f"noise_std must be >= 0, got {noise_std!r}")
        self.noise_signal = noise_signal
        self.noise_std = float(noise_std)
        self.render_range = tuple(map(float, render_range))
        super().__init__(plant, physics_dt=physics_dt, control_dt=cdt, **kwargs)
        self.C = plant.C
        self.Dn = np.asarray(p.noise_map, dtype=float)
        q = self.C.shape[0]
        n_ref = self.n_x if self._has_reference else 0
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(q + n_ref,), dtype=np.float64)
        self.obs_slices = {"z": slice(0, q), "x": slice(0, 0), "extra": slice(0, 0),
                           "x_r": slice(q, q + n_ref)}
        self._last_obs = np.zeros(q + n_ref)
        self.x_nodes = grid(p.n_grid, p.boundary)[0]
        self._hist_y: list = []
        self._hist_r: list = []

    # ---- measurement model
    def measurement(self, x: np.ndarray, t: float) -> np.ndarray:
        z = self.C @ x[: self.n_x]
        if self.noise_signal is not None:
            z = z + self.Dn * float(np.asarray(self.noise_signal(t)).reshape(-1)[0])
        if self.noise_std > 0:
            z = z + self.noise_std * self.np_random.standard_normal(z.shape[0])
        return z

    def _observe(self, x: np.ndarray) -> np.ndarray:
        t = self._kphys * self.physics_dt
        z = self.measurement(x, t)
        if len(self._hist_y) == 0 or t > 0:
            self._hist_y.append(x[: self.n_x].copy())
            self._hist_r.append(self._xr.copy())
        if self._has_reference:
            return np.concatenate((z, self._xr))
        return z

    def _start(self, seed, staged_reset):
        self._hist_y, self._hist_r = [], []   # a new episode's profile (not on a rejected reset)
        return super()._start(seed, staged_reset)

    # ---- rendering: the spatiotemporal profile as an image (Fig. 3)
    def render(self):
        if self.render_mode != "rgb_array":
            return None
        Y = np.array(self._hist_y) if self._hist_y else np.zeros((1, self.n_x))
        R = np.array(self._hist_r) if self._hist_r else np.zeros((1, self.n_x))
        lo, hi = self.render_range
        panels = []
        for M, signed in ((R, False), (Y, False), (R - Y, True)):
            v = np.clip(0.5 + M.T / (hi - lo), 0.0, 1.0) if signed else np.clip((M.T - lo) / (hi - lo), 0.0, 1.0)
            rgb = np.stack([v, 1.0 - np.abs(2 * v - 1.0), 1.0 - v], axis=-1)      # blue - green - red
            img = np.repeat(np.repeat(rgb, max(1, 160 // self.n_x), axis=0), max(1, 480 // M.shape[0]), axis=1)
            img = img[:, :480] if img.shape[1] >= 480 else np.pad(img, ((0, 0), (0, 480 - img.shape[1]), (0, 0)))
            panels += [img, np.ones((4, 480, 3))]
        return (255 * np.concatenate(panels[:-1], axis=0)).astype(np.uint8)
