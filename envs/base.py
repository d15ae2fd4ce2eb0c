"""Base environments: the shared core and the MuJoCo-backed environment.

:class:`TSFuzzyEnv` owns everything that does not depend on how the plant is simulated: the
specs (perturbation, delay, disturbance, noise, reference; :mod:`envs.specs`), the delay line,
the reference model, reward, observation, ``info``, termination and seeding.  A backend
subclass advances the physics: :class:`MujocoPlantEnv` here (rigid bodies), and
:class:`envs.ode.OdePlantEnv` (plants without rigid bodies).  Each plant's environment is a
few lines on top (``envs/cartpole.py`` ...).

Conventions
-----------
* Observation: ``[x, extras, x_r]`` -- the seed's state vector, then the simulation's extra
  states (e.g. cart position), then the reference state when a reference model is set.
  ``env.obs_slices`` gives the three slices.  Measurement noise affects ``x, extras`` only.
* Action: the physical input (force/torque/duty ratio), clipped to the actuator limits.
* Reward: ``-(e' Q e dt + sum_j u_j' R u_j h)``: the guaranteed-cost integrand over the control
  period ``dt``, with ``e = x - x_r`` (``x_r = 0`` without reference) at the end of the step and
  the applied input ``u_j`` over each physics step ``h`` (exact for the piecewise-constant input).
* ``info``: ``t`` (time at the end of the step, s), ``x`` (true full state, noise-free),
  ``x_r``, ``e``, ``u`` (input applied at the last physics step, after delay and clipping),
  ``u_cmd`` (the clipped command), ``w`` (disturbance at the last physics step), ``masses``
  (current masses / perturbed parameter values), ``delay`` (s), ``cost`` (= -reward) and
  ``termination`` ("" or the reason: "domain: x1=..." or "instability: ...").
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")  # before mujoco is first imported

import dataclasses
import math
from typing import Any, Mapping

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from models.plants.common import MujocoPlant, Plant

from . import presets
from .presets import apply_scenario  # noqa: F401  (re-exported)
from .delay import DelayLine
from .reference import ReferenceModel
from .specs import (
    DelaySpec,
    DisturbanceSpec,
    NoiseSpec,
    PerturbationSpec,
    ReferenceSpec,
    coerce_spec,
)

_SPEC_KINDS = ("perturbation", "delay", "disturbance", "noise", "reference")
_RESET_OPTIONS = set(_SPEC_KINDS) | {"x0", "x_r0"}
_EMPTY = np.zeros(0)
_BADQPOS = int(mujoco.mjtWarning.mjWARN_BADQPOS)
_BADQVEL = int(mujoco.mjtWarning.mjWARN_BADQVEL)
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)


def _vectorized(fn, t: np.ndarray, name: str) -> np.ndarray:
    """Evaluate ``fn`` at the times ``t``: shape ``(len(t),) + shape of fn(t0)``.

    Tries one vectorized call (numpy-aware callables) and keeps it only if it has exactly that
    shape; otherwise evaluates element by element (scalar-only callables).
    """
    t = np.asarray(t, dtype=float)
    try:
        first = np.asarray(fn(float(t[0])), dtype=float)
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"{name} could not be evaluated at t={float(t[0])!r}: {exc}") from exc
    want = t.shape + first.shape
    try:
        out = np.asarray(fn(t), dtype=float)
        if out.shape == want:
            return out
    except Exception:  # noqa: BLE001 - scalar-only callables raise on arrays
        pass
    try:
        out = np.asarray([np.asarray(fn(float(tj)), dtype=float) for tj in t])
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"{name} could not be evaluated on [{float(t[0])!r}, {float(t[-1])!r}]: {exc}") from exc
    if out.shape != want:
        raise ValueError(f"{name} must return values of one shape {first.shape}, got {out.shape[1:]}")
    return out


def _square(name: str, M: Any, n: int) -> np.ndarray:
    """Weight matrix from a scalar, a diagonal vector or an (n, n) matrix."""
    A = np.asarray(M, dtype=float)
    if A.ndim == 0:
        A = float(A) * np.eye(n)
    elif A.ndim == 1:
        if A.shape != (n,):
            raise ValueError(f"{name} diagonal must have length {n}, got {A.shape}")
        A = np.diag(A)
    if A.shape != (n, n) or not np.all(np.isfinite(A)):
        raise ValueError(f"{name} must be a scalar, a length-{n} vector or a finite ({n}, {n}) matrix, got {M!r}")
    return A


class TSFuzzyEnv(gym.Env):
    """Shared core of the testbed's environments (see the module docstring).

    Parameters
    ----------
    plant : Plant
        The plant (parameters and analytic model).  Subclasses build it from ``params``.
    scenario : str, optional
        A name of :data:`envs.presets.SCENARIOS` for this plant: a bundle of the keywords below
        reproducing a seed's set-up; explicit keywords override it.
    control_dt : float
        Control period, s (a multiple of ``physics_dt``).
    physics_dt : float
        Physics (integration) step, s.
    t_final : float
        Episode length, s; the episode is truncated when it is reached.
    perturbation, delay, disturbance, noise, reference
        Specs (:mod:`envs.specs`): dataclass, dict of fields, or shorthand.
    Q, R : float, vector or matrix
        Weights of the reward (default identity).
    domain : array (n_x, 2), False or None
        Operating domain of the seed states (terminate outside); None: the plant's; False: none.
    x0 : sequence
        Initial state (seed states, optionally followed by the extras); default zero.
    init_noise : float
        Half-width of the uniform noise added to ``x0`` at reset (seeded); default 0.01.
    """

    metadata = {"render_modes": [], "render_fps": 100}

    #: defaults a backend may override
    default_physics_dt = 1e-3
    default_control_dt = 5e-3
    default_t_final = 10.0

    def __init__(
        self,
        plant: Plant,
        *,
        control_dt: float | None = None,
        physics_dt: float | None = None,
        t_final: float | None = None,
        perturbation: Any = None,
        delay: Any = None,
        disturbance: Any = None,
        noise: Any = None,
        reference: Any = None,
        Q: Any = None,
        R: Any = None,
        domain: Any = None,
        x0: Any = None,
        init_noise: float | None = None,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        self.plant = plant
        self.n_x, self.n_extra, self.n_u = plant.n_x, plant.n_extra, plant.n_u
        self.n_state = self.n_x + self.n_extra

        # ---- time grid
        h = self.default_physics_dt if physics_dt is None else physics_dt
        dt = self.default_control_dt if control_dt is None else control_dt
        tf = self.default_t_final if t_final is None else t_final
        for name, v in (("physics_dt", h), ("control_dt", dt), ("t_final", tf)):
            if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number of seconds, got {v!r}")
        n_f = round(dt / h)
        if n_f < 1 or abs(n_f * h - dt) > 1e-9 * dt:
            raise ValueError(f"control_dt={dt!r} must be a multiple of physics_dt={h!r}")
        self.physics_dt = float(h)
        self.frame_skip = int(n_f)
        self.control_dt = self.frame_skip * self.physics_dt
        self.t_final = float(tf)
        self.max_steps = max(1, math.ceil(self.t_final / self.control_dt - 1e-9))
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / self.control_dt)))

        # ---- reward weights, domain, initial state
        self.Q = _square("Q", 1.0 if Q is None else Q, self.n_x)
        self.R = _square("R", 1.0 if R is None else R, self.n_u)
        qd = np.diag(self.Q)
        self._Q_diag = qd.tolist() if np.array_equal(self.Q, np.diag(qd)) else None
        rd = np.diag(self.R)
        self._R_scalar = float(rd[0]) if np.array_equal(self.R, rd[0] * np.eye(self.n_u)) else None
        if domain is None:
            dom = plant.domain
        elif domain is False:
            dom = np.tile([-np.inf, np.inf], (self.n_x, 1))
        else:
            dom = np.asarray(domain, dtype=float)
        if dom.shape != (self.n_x, 2) or np.any(dom[:, 0] > dom[:, 1]) or np.any(np.isnan(dom)):
            raise ValueError(f"domain must be an ({self.n_x}, 2) array of [low, high] rows, got {domain!r}")
        self.domain = dom
        self._dom_lo = dom[:, 0].copy()
        self._dom_hi = dom[:, 1].copy()
        self._dom_lo_l = self._dom_lo.tolist()
        self._dom_hi_l = self._dom_hi.tolist()
        self.x0 = self._full_state(plant.default_x0() if x0 is None else x0, "x0")
        self.init_noise = 0.01 if init_noise is None else float(init_noise)
        if not (np.isfinite(self.init_noise) and self.init_noise >= 0):
            raise ValueError(f"init_noise must be >= 0, got {init_noise!r}")

        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode

        # ---- backend, then specs (they may need the backend's sizes)
        self._current: dict[str, float] = {}
        self._backend_init()
        self._specs: dict[str, Any] = {}
        self._has_reference = coerce_spec("reference", reference).active
        for kind, value in zip(_SPEC_KINDS, (perturbation, delay, disturbance, noise, reference)):
            self._set_spec(kind, value)

        # ---- spaces
        lo = np.asarray(plant.u_low, dtype=np.float64)
        hi = np.asarray(plant.u_high, dtype=np.float64)
        self.action_space = spaces.Box(lo, hi, dtype=np.float64)
        self._u_lo, self._u_hi = lo.copy(), hi.copy()
        n_obs = self.n_state + (self.n_x if self._has_reference else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)
        self.obs_slices = {
            "x": slice(0, self.n_x),
            "extra": slice(self.n_x, self.n_state),
            "x_r": slice(self.n_state, n_obs) if self._has_reference else slice(n_obs, n_obs),
        }
        self._u_shape = (self.n_u,)
        self._k = 0
        self._kphys = 0
        self._terminated = False
        self._last_obs = np.zeros(n_obs)
        self._x = self.x0.copy()

    # ================================================================= configuration
    def _full_state(self, x: Any, name: str) -> np.ndarray:
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.shape == (self.n_x,):
            x = np.concatenate([x, np.zeros(self.n_extra)])
        if x.shape != (self.n_state,) or not np.all(np.isfinite(x)):
            raise ValueError(
                f"{name} must be {self.n_x} seed states (or {self.n_state} with extras), finite, got {x!r}"
            )
        return x

    @property
    def perturbable(self) -> tuple[str, ...]:
        """Names the perturbation spec may use (bodies or parameters)."""
        raise NotImplementedError

    def nominal_values(self) -> dict[str, float]:
        """Nominal mass (kg) / parameter value for each perturbable name."""
        raise NotImplementedError

    @property
    def specs(self) -> dict[str, Any]:
        """The resolved specs in force, by kind (read-only copies are cheap: they are frozen)."""
        return dict(self._specs)

    def _set_spec(self, kind: str, value: Any) -> None:
        spec = coerce_spec(kind, value)
        getattr(self, f"_configure_{kind}")(spec)
        self._specs[kind] = spec

    # ---- perturbation
    def _configure_perturbation(self, spec: PerturbationSpec) -> None:
        names = set(self.perturbable)
        sched = spec.schedule
        if isinstance(sched, str):
            preset = presets.PERTURBATION_SCHEDULES.get(sched)
            if preset is None:
                raise ValueError(
                    f"unknown perturbation schedule preset {sched!r}; presets: {sorted(presets.PERTURBATION_SCHEDULES)}"
                )
            if preset.plant != self.plant.name:
                raise ValueError(f"schedule preset {sched!r} is for plant {preset.plant!r}, not {self.plant.name!r}")
            sched = dict(preset.bodies)
            clash = set(sched) & (set(spec.scale) | set(spec.scale_range))
            if clash:
                raise ValueError(f"{sorted(clash)} are both scheduled by {spec.schedule!r} and scaled")
        sched = dict(sched or {})
        for k in set(spec.scale) | set(spec.scale_range) | set(sched):
            if k not in names:
                raise ValueError(f"{self.plant.name} has no perturbable {k!r}; names: {sorted(names)}")
        nominal = self.nominal_values()
        for k, fn in sched.items():
            v = _vectorized(fn, np.array([0.0, self.t_final]), f"schedule of {k!r}")
            if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"schedule of {k!r} must return positive values, got {v!r} at t=0, t_final")
        self._p_scale = dict(spec.scale)
        self._p_range = {k: tuple(map(float, v)) for k, v in spec.scale_range.items()}
        self._p_sched = sched
        self._p_sched_names = tuple(sched)
        self._p_nominal = nominal

    # ---- delay
    def _configure_delay(self, spec: DelaySpec) -> None:
        h = self.physics_dt
        n_d = round(spec.tau / h)
        if abs(n_d * h - spec.tau) > 1e-9 * max(spec.tau, h):
            raise ValueError(f"delay tau={spec.tau!r} must be a multiple of physics_dt={h!r}")
        if spec.tau >= self.t_final:
            raise ValueError(f"delay tau={spec.tau!r} is not shorter than the episode t_final={self.t_final!r}")
        self.delay_line = DelayLine(n_d, self.n_u, spec.history, h)
        self._delayed = n_d > 0
        self.tau = n_d * h

    # ---- disturbance
    def _configure_disturbance(self, spec: DisturbanceSpec) -> None:
        # validate everything first: a bad spec leaves the previous one in force
        if spec.preset is not None:
            preset = presets.DISTURBANCES.get(spec.preset)
            if preset is None:
                raise ValueError(f"unknown disturbance preset {spec.preset!r}; presets: {sorted(presets.DISTURBANCES)}")
            if self.plant.name not in preset.plants:
                raise ValueError(
                    f"disturbance preset {spec.preset!r} is for {preset.plants}, not {self.plant.name!r}"
                )
            spec = dataclasses.replace(preset.spec, gain=spec.gain)
        if spec.signal is None:
            self._w_mode, self._w_signal, self._n_w = None, None, 0
            return
        w0 = _vectorized(spec.signal, np.array([0.0, self.control_dt]), "disturbance signal")
        if w0.ndim == 1:
            w0 = w0[:, None]
        n_w = w0.shape[1]
        if spec.entry == "input":
            if n_w != self.n_u:
                raise ValueError(f"an input disturbance must have {self.n_u} components, got w(0) of shape {w0[0].shape}")
            D = None
        else:
            D = np.eye(self.n_x, n_w) if spec.D is None else np.asarray(spec.D, dtype=float)
            if D.shape != (self.n_x, n_w):
                raise ValueError(f"disturbance D must have shape ({self.n_x}, {n_w}), got {D.shape}")
        if not np.all(np.isfinite(w0)):
            raise ValueError(f"disturbance signal must be finite, got w(0)={w0[0]!r}")
        self._w_mode = spec.entry
        self._w_signal = spec.signal
        self._w_gain = float(spec.gain)
        self._w_D = D
        self._n_w = n_w
        self._configure_disturbance_backend()

    def _configure_disturbance_backend(self) -> None:
        """Backend hook: precompute what the disturbance entry needs."""

    def _w_at(self, t: np.ndarray) -> np.ndarray:
        """Disturbance at the times ``t`` (vectorized), shape ``(len(t), n_w)``, gain applied."""
        W = _vectorized(self._w_signal, t, "disturbance signal")
        if W.ndim == 1:
            W = W[:, None]
        if W.shape != (len(t), self._n_w) or not np.all(np.isfinite(W)):
            raise ValueError(f"disturbance signal must give {self._n_w} finite values per time, got shape {W.shape}")
        return W * self._w_gain if self._w_gain != 1.0 else W

    def _schedule_at(self, t: np.ndarray) -> np.ndarray:
        """Scheduled values at times ``t``, shape ``(len(t), n_scheduled)``, checked positive."""
        cols = []
        for k in self._p_sched_names:
            v = _vectorized(self._p_sched[k], t, f"schedule of {k!r}")
            if v.shape != t.shape or not (np.all(np.isfinite(v)) and np.all(v > 0)):
                raise ValueError(f"schedule of {k!r} must give one positive finite value per time")
            cols.append(v)
        return np.stack(cols, axis=1)

    #: physics steps of schedule / disturbance values precomputed at a time (vectorized)
    _WINDOW = 1024

    def _prepare_episode(self) -> None:
        """Backend hook: called at reset, after the state is set."""

    # ---- noise
    def _configure_noise(self, spec: NoiseSpec) -> None:
        std = np.asarray(spec.std, dtype=float)
        if std.ndim == 0:
            std = np.full(self.n_state, float(std))
        if std.shape != (self.n_state,):
            raise ValueError(f"noise std must be a scalar or have length {self.n_state}, got {spec.std!r}")
        self._noise_std = std if np.any(std > 0) else None
        self._plain_obs = self._noise_std is None and not self._has_reference

    # ---- reference
    def _configure_reference(self, spec: ReferenceSpec) -> None:
        if spec.active != self._has_reference:
            raise ValueError(
                "a reference model cannot be added or removed after construction (it changes the "
                f"observation space); got {spec!r}"
            )
        if not spec.active:
            self.reference = None
            return
        x0_override = spec.x0
        if spec.preset is not None:
            preset = presets.REFERENCES.get(spec.preset)
            if preset is None:
                raise ValueError(f"unknown reference preset {spec.preset!r}; presets: {sorted(presets.REFERENCES)}")
            spec = preset.spec
        A = np.asarray(spec.A_r, dtype=float)
        n = self.n_x
        if A.shape != (n, n):
            raise ValueError(f"reference A_r must be ({n}, {n}) for {self.plant.name}, got {A.shape}")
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
        self.reference = ReferenceModel(A, D_r, spec.r, x0, self.control_dt)

    # ================================================================= gym API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode.

        ``options`` may hold any spec keyword (the new spec stays in force for later episodes)
        and ``x0`` / ``x_r0`` (initial states for this episode only).
        """
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - _RESET_OPTIONS
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {sorted(_RESET_OPTIONS)}")
        for kind in _SPEC_KINDS:
            if kind in options:
                self._set_spec(kind, options[kind])
        x0 = self.x0 if options.get("x0") is None else self._full_state(options["x0"], "x0")
        if self.init_noise > 0:
            x0 = x0 + self.np_random.uniform(-self.init_noise, self.init_noise, size=self.n_state)
        # per-episode masses / parameters
        values = dict(self._p_nominal)
        for k, s in self._p_scale.items():
            values[k] = self._p_nominal[k] * s
        for k, (lo, hi) in self._p_range.items():
            values[k] = self._p_nominal[k] * float(self.np_random.uniform(lo, hi))
        for k, fn in self._p_sched.items():
            values[k] = float(_vectorized(fn, np.array([0.0]), k)[0])
        self._episode_values = values
        self.delay_line.reset()
        self._k = 0
        self._kphys = 0
        self._terminated = False
        self._u_applied = np.zeros(self.n_u)
        self._w_last = np.zeros(self._n_w) if self._n_w else _EMPTY
        if self.reference is not None:
            xr0 = options.get("x_r0")
            if xr0 is not None:
                xr0 = np.asarray(xr0, dtype=float).reshape(-1)
                if xr0.shape != (self.n_x,) or not np.all(np.isfinite(xr0)):
                    raise ValueError(f"x_r0 must be {self.n_x} finite numbers, got {options['x_r0']!r}")
            self._xr = self.reference.reset(xr0)
        else:
            self._xr = np.zeros(self.n_x)
        self._backend_reset(x0, values)
        self._prepare_episode()
        x = self._read_state()
        self._x = x
        obs = self._observe(x)
        self._last_obs = obs
        info = self._info(x, np.zeros(self.n_u), 0.0, "")
        return obs, info

    def step(self, action):
        # hot path: tiny vectors, so plain Python floats where numpy would cost ~1 us per call
        if self._terminated:
            raise RuntimeError("step() called after the episode terminated; call reset()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._u_shape:
            if a.size != self.n_u:
                raise ValueError(f"action must have shape ({self.n_u},), got {np.shape(action)}")
            a = a.reshape(self.n_u)
        u = np.minimum(np.maximum(a, self._u_lo), self._u_hi)  # fresh array, owned by the delay line
        uu = 0.0
        for v in u.tolist():
            uu += v * v
        if not math.isfinite(uu):
            raise ValueError(f"action must be finite, got {action!r}")
        n_f = self.frame_skip
        runs = self.delay_line.push(u, n_f) if self._delayed else ((u, n_f),)
        k0 = self._kphys
        problem = self._advance(runs, k0)
        self._kphys = k0 + n_f
        self._k += 1
        u_app = runs[-1][0]
        self._u_applied = u_app
        n = self.n_x
        x = self._read_state() if problem is None else self._x
        xl = x.tolist()
        # cost: right-endpoint rule for e, exact for the piecewise-constant applied input
        if self.reference is not None:
            xr = self._xr = self.reference.step()
            e = x[:n] - xr
            el = e.tolist()
        else:
            xr = self._xr
            e = x[:n].copy()
            el = xl
        qd = self._Q_diag
        if qd is not None:
            c = 0.0
            for i in range(n):
                c += qd[i] * el[i] * el[i]
        else:
            c = float(e @ self.Q @ e)
        cost = c * self.control_dt
        h = self.physics_dt
        rs = self._R_scalar
        if rs is not None and not self._delayed:
            cost += rs * h * n_f * uu
        elif rs is not None:
            for v, cnt in runs:
                cost += rs * h * cnt * float(np.dot(v, v))
        else:
            for v, cnt in runs:
                cost += h * cnt * float(v @ self.R @ v)
        # termination (NaN compares False, so it is caught here too)
        lo, hi = self._dom_lo_l, self._dom_hi_l
        inside = True
        for i in range(n):
            if not (lo[i] <= xl[i] <= hi[i]):
                inside = False
                break
        reason = ""
        if problem is not None:
            reason = f"instability: {problem}"
        elif not inside:
            reason = self._domain_reason(x)
        if reason:
            self._terminated = True
            obs = self._last_obs.copy() if problem is not None else self._observe(x)
        else:
            self._x = x
            obs = x.copy() if self._plain_obs else self._observe(x)
        self._last_obs = obs
        truncated = (not self._terminated) and self._k >= self.max_steps
        info = {
            "t": self._kphys * h,
            "x": x,
            "x_r": xr.copy(),
            "e": e,
            "u": u_app.copy(),
            "u_cmd": u.copy(),
            "w": self._w_last,
            "masses": dict(self._current),
            "delay": self.tau,
            "cost": cost,
            "termination": reason,
        }
        return obs, -cost, self._terminated, truncated, info

    def _domain_reason(self, x: np.ndarray) -> str:
        if not np.all(np.isfinite(x)):
            return f"instability: non-finite state {x!r}"
        for i in range(self.n_x):
            if not (self._dom_lo[i] <= x[i] <= self._dom_hi[i]):
                return f"domain: x{i + 1}={x[i]:.6g} outside [{self._dom_lo[i]:.6g}, {self._dom_hi[i]:.6g}]"
        return "domain"

    def _observe(self, x: np.ndarray) -> np.ndarray:
        if self._noise_std is not None:
            x = x + self._noise_std * self.np_random.standard_normal(self.n_state)
        elif not self._has_reference:
            return x.copy()
        if self._has_reference:
            return np.concatenate((x, self._xr))
        return x

    def _info(self, x: np.ndarray, u_cmd: np.ndarray, cost: float, reason: str) -> dict:
        return {
            "t": self._kphys * self.physics_dt,
            "x": x.copy(),
            "x_r": self._xr.copy(),
            "e": x[: self.n_x] - self._xr,
            "u": self._u_applied.copy(),
            "u_cmd": u_cmd.copy(),
            "w": self._w_last,
            "masses": dict(self._current),
            "delay": self.tau,
            "cost": cost,
            "termination": reason,
        }

    # ---- convenience for scripts
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return self._kphys * self.physics_dt

    @property
    def state(self) -> np.ndarray:
        """True full state (seed states then extras), noise-free."""
        return self._x.copy()

    @property
    def reference_state(self) -> np.ndarray:
        """Current reference state (zeros without a reference model)."""
        return self._xr.copy()

    def current_plant(self) -> Plant:
        """The analytic plant with the current masses / parameter values."""
        raise NotImplementedError

    # ================================================================= backend hooks
    def _backend_init(self) -> None:
        raise NotImplementedError

    def _backend_reset(self, x0: np.ndarray, values: dict[str, float]) -> None:
        raise NotImplementedError

    def _advance(self, runs: list, k0: int) -> str | None:
        """Advance ``frame_skip`` physics steps applying ``runs``; return a problem string or None."""
        raise NotImplementedError

    def _read_state(self) -> np.ndarray:
        raise NotImplementedError



class MujocoPlantEnv(TSFuzzyEnv):
    """Environment backed by MuJoCo for a :class:`~models.plants.common.MujocoPlant`.

    Semi-implicit Euler at ``physics_dt`` (1 ms by default), 5 ms control period by default.
    The model is compiled from the plant's generated MJCF.  Mass perturbations rescale
    ``body_mass`` and ``body_inertia`` in place (no recompilation, no ``mj_setConst``: nothing
    derived from them is used without constraints).  Rendering: ``render_mode="rgb_array"``
    through ``mujoco.Renderer`` off-screen (``MUJOCO_GL=osmesa`` unless set; EGL works too),
    camera ``"frame"`` of the MJCF, reference drawn as a translucent ghost.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 200}

    def __init__(self, plant: MujocoPlant, *, width: int = 480, height: int = 480, **kwargs: Any) -> None:
        for name, v in (("width", width), ("height", height)):
            if not (isinstance(v, (int, np.integer)) and 16 <= v <= 1280):
                raise ValueError(f"{name} must be an integer pixel count in [16, 1280], got {v!r}")
        self.width, self.height = int(width), int(height)
        self._renderer = None
        super().__init__(plant, **kwargs)

    # ---- backend
    def _backend_init(self) -> None:
        plant: MujocoPlant = self.plant
        self.model = plant.load_model()
        self.model.opt.timestep = self.physics_dt
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._S = plant.S
        self._nq = plant.nq
        self._body_ids = {b: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in plant.mass_bodies}
        self._mass0 = {b: float(m.body_mass[i]) for b, i in self._body_ids.items()}
        self._inertia0 = {b: m.body_inertia[i].copy() for b, i in self._body_ids.items()}
        self._body_mass = m.body_mass  # cached views (attribute access allocates)
        self._body_inertia = m.body_inertia
        self._qfrc = self.data.qfrc_applied
        self._warn = self.data.warning
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, fixed for data's lifetime
        self._ctrl = self.data.ctrl
        self._ghost_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in plant.ghost_bodies]
        self._ghost_mocap = [int(m.body_mocapid[i]) for i in self._ghost_ids]
        # the nominal masses are those of the compiled model
        assert all(abs(self._mass0[b] - v) < 1e-12 for b, v in plant.masses().items())

    @property
    def perturbable(self) -> tuple[str, ...]:
        return tuple(self.plant.mass_bodies)

    def nominal_values(self) -> dict[str, float]:
        return dict(self._mass0)

    def _configure_reference(self, spec: ReferenceSpec) -> None:
        super()._configure_reference(spec)
        # hide the ghost without a reference
        alpha = 0.35 if self.reference is not None else 0.0
        for bid in self._ghost_ids:
            for g in range(self.model.ngeom):
                if self.model.geom_bodyid[g] == bid:
                    self.model.geom_rgba[g, 3] = alpha

    def _configure_disturbance_backend(self) -> None:
        plant: MujocoPlant = self.plant
        nq = self._nq
        S = self._S[: self.n_x]
        if self._w_mode == "input":
            self._w_input_map = plant.input_map  # (nv, n_u)
            return
        # state entry: split the seed rows into position-type and velocity-type rows
        pos_rows = [i for i in range(self.n_x) if not np.any(S[i, nq:])]
        vel_rows = [i for i in range(self.n_x) if not np.any(S[i, :nq])]
        if len(pos_rows) + len(vel_rows) != self.n_x:
            raise ValueError(f"{plant.name}: seed states mix positions and velocities; state disturbances unsupported")
        D = self._w_D
        self._w_pos = None
        if np.any(D[pos_rows]):
            # x_p' = Sp qpos' + (D w)_p  ->  qpos += h pinv(Sp) (D w)_p
            self._w_pos = np.linalg.pinv(S[pos_rows, :nq]) @ D[pos_rows]  # (nq, n_w)
        self._w_vel = None
        if np.any(D[vel_rows]):
            dofs = list(plant.disturbance_dofs)
            if len(dofs) != len(vel_rows):
                raise ValueError(f"{plant.name}: disturbance_dofs must match the seed's velocity states")
            self._w_vel_D = D[vel_rows]  # (n_v, n_w): target extra accelerations of the seed rates
            self._w_Sv = S[vel_rows, nq:]  # (n_v, nv)
            self._w_dofs = np.array(dofs)
            self._w_unit = np.zeros((len(dofs), self.model.nv))
            self._w_unit[np.arange(len(dofs)), dofs] = 1.0
            self._w_minv = np.zeros_like(self._w_unit)
            self._w_vel = True

    def _backend_reset(self, x0: np.ndarray, values: dict[str, float]) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        for b, v in values.items():
            self._set_mass(b, v)
        qpos, qvel = self.plant.mujoco_from_state(x0)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.time = 0.0
        self._current = dict(values)
        mujoco.mj_forward(m, d)

    def _set_mass(self, body: str, value: float) -> None:
        i = self._body_ids[body]
        s = value / self._mass0[body]
        self._body_mass[i] = value
        self._body_inertia[i] = self._inertia0[body] * s

    def _advance(self, runs: list, k0: int) -> str | None:
        m, d = self.model, self.data
        ctrl = self._ctrl
        n_f = self.frame_skip
        if not self._p_sched and self._w_mode is None:
            for v, c in runs:  # fast path: one mj_step call per run
                ctrl[:] = v
                mujoco.mj_step(m, d, c)
        else:
            self._advance_per_step(runs, k0, n_f)
        nw = self._warn.number  # counters are cleared by mj_resetData at every env reset
        if nw[_BADQPOS] or nw[_BADQVEL] or nw[_BADQACC]:
            # MuJoCo detected a NaN/Inf/huge value and reset the data
            which = [n for i, n in ((_BADQPOS, "qpos"), (_BADQVEL, "qvel"), (_BADQACC, "qacc")) if nw[i]]
            return f"MuJoCo reports bad {'/'.join(which)} before t={(k0 + n_f) * self.physics_dt:.6g}"
        return None

    def _prepare_episode(self) -> None:
        self._ep_masses = self._ep_inertia = None
        self._ep_qin = self._ep_qpos = self._ep_acc = None
        self._win_start = self._win_end = 0
        if self._p_sched or self._w_mode is not None:
            self._fill_window(0)

    def _fill_window(self, k0: int) -> None:
        """Precompute scheduled masses and disturbance terms for physics steps k0, k0 + 1, ..."""
        h = self.physics_dt
        n = max(self._WINDOW, self.frame_skip)
        t = (k0 + np.arange(n)) * h
        self._win_start, self._win_end = k0, k0 + n
        if self._p_sched:
            masses = self._schedule_at(t)  # (N, nb)
            names = self._p_sched_names
            ids = [self._body_ids[b] for b in names]
            m0 = np.array([self._mass0[b] for b in names])
            I0 = np.stack([self._inertia0[b] for b in names])  # (nb, 3)
            self._ep_masses = masses
            self._ep_inertia = (masses / m0)[:, :, None] * I0[None]  # inertia scales with mass
            lo = min(ids)
            if ids == list(range(lo, lo + len(ids))):  # contiguous bodies: write through views
                self._sched_mass_view = self._body_mass[lo : lo + len(ids)]
                self._sched_inertia_view = self._body_inertia[lo : lo + len(ids)]
                self._sched_sel = None
            else:
                self._sched_sel = np.array(ids)
        mode = self._w_mode
        if mode is not None:
            W = self._w_at(t)  # zero-order hold at the start of each physics step
            self._ep_W = W
            if mode == "input":
                self._ep_qin = W @ self._w_input_map.T  # generalized forces (N, nv)
            else:
                if self._w_pos is not None:
                    self._ep_qpos = h * (W @ self._w_pos.T)  # position increments (N, nq)
                if self._w_vel is not None:
                    self._ep_acc = W @ self._w_vel_D.T  # extra seed accelerations (N, n_v)

    def _advance_per_step(self, runs: list, k0: int, n_f: int) -> None:
        m, d = self.model, self.data
        ctrl, qfrc = self._ctrl, self._qfrc
        step, step1, step2 = mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2
        if k0 + n_f > self._win_end:
            self._fill_window(k0)
        masses, inert = self._ep_masses, self._ep_inertia
        sel = None
        if masses is not None:
            sel = self._sched_sel
            if sel is None:
                mview, iview = self._sched_mass_view, self._sched_inertia_view
            else:
                bm, bi = self._body_mass, self._body_inertia
        qin, qpos_inc, acc = self._ep_qin, self._ep_qpos, self._ep_acc
        j = k0 - self._win_start  # row of the window
        for v, c in runs:
            ctrl[:] = v
            for _ in range(c):
                if masses is not None:
                    if sel is None:
                        mview[:] = masses[j]
                        iview[:] = inert[j]
                    else:
                        bm[sel] = masses[j]
                        bi[sel] = inert[j]
                if qin is not None:
                    qfrc[:] = qin[j]
                if acc is None:
                    step(m, d)
                else:
                    step1(m, d)
                    # generalized force on the disturbance dofs giving the seed rates the
                    # extra acceleration D w, with the mass matrix of the current state
                    mujoco.mj_solveM(m, d, self._w_minv, self._w_unit)
                    G = self._w_Sv @ self._w_minv.T
                    qfrc[:] = 0.0
                    qfrc[self._w_dofs] = np.linalg.solve(G, acc[j])
                    step2(m, d)
                if qpos_inc is not None:
                    d.qpos[:] += qpos_inc[j]
                j += 1
        if masses is not None:
            last = masses[j - 1]
            for i, b in enumerate(self._p_sched_names):
                self._current[b] = float(last[i])
        if self._w_mode is not None:
            self._w_last = self._ep_W[j - 1].copy()

    def _read_state(self) -> np.ndarray:
        return np.dot(self._S, np.concatenate((self._qpos, self._qvel)))

    def current_plant(self) -> MujocoPlant:
        return self.plant.with_masses(self._current)

    # ---- rendering
    def render(self):
        """RGB image ``(height, width, 3)`` uint8 from camera ``"frame"`` (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        m, d = self.model, self.data
        if self._renderer is None:
            self._renderer = mujoco.Renderer(m, self.height, self.width)
        if self.reference is not None:
            qpos = d.qpos.copy()
            for mid, (pos, quat) in zip(self._ghost_mocap, self.plant.ghost_poses(self._xr, qpos)):
                d.mocap_pos[mid] = pos
                d.mocap_quat[mid] = quat
        mujoco.mj_forward(m, d)  # positions of the current state (changes no state variable)
        self._renderer.update_scene(d, camera=self.plant.camera)
        return self._renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        super().close()
