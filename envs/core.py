"""The core environment: everything that does not depend on how the plant is simulated.

:class:`TSFuzzyEnv` owns the time grid, the specs (perturbation, delay, disturbance, noise,
reference; :mod:`envs.specs`, bound to the plant by :mod:`envs.injection`), the delay line,
the reference model, reward, observation, ``info``, termination and seeding.  A backend
subclass advances the physics: :class:`envs.mujoco_env.MujocoPlantEnv` (rigid bodies, the name
mirrors gymnasium's ``mujoco_env.py``) and :class:`envs.ode.OdePlantEnv` (plants without rigid
bodies).  Each plant's environment is a few lines on top (``envs/cartpole.py`` ...).

Conventions
-----------
* Observation: ``[x, extras, x_r]`` -- the seed's state vector, then the simulation's extra
  states (e.g. cart position), then the reference state when a reference model is set.
  ``env.obs_slices`` gives the three slices.  Measurement noise affects ``x, extras`` only.
  A noise spec with an ``output`` map (:class:`envs.specs.NoiseSpec`) observes ``[y, x_r]``,
  ``y = C x + n`` (slices ``"y"``, ``"x_r"``; ``"x"``, ``"extra"`` empty; ``info["x"]`` true).
  With ``reference_rate=True`` (and a reference model) ``x_r' = A_r x_r + D_r r(t)`` follows x_r
  (slice ``"xr_dot"``): what a two-degree-of-freedom tracking law needs for its feed-forward.
* Action: the physical input (force/torque/duty ratio), clipped to the actuator limits; a
  non-finite action (NaN or +-inf) raises ValueError.  ``normalize_actions=True``: the action
  space is ``[-1, 1]`` per input, scaled onto the limits (u = (hi + lo)/2 + a (hi - lo)/2; the
  limits must be finite); ``info["u"]``/``["u_cmd"]`` stay physical.
* Reward: ``-(e' Q e dt + sum_j u_j' R u_j h)``: the guaranteed-cost integrand over the control
  period ``dt``, with ``e = x - x_r`` (``x_r = 0`` without reference) at the end of the step and
  the applied input ``u_j`` over each physics step ``h`` (exact for the piecewise-constant input;
  :class:`envs.judgement.StageCost`, shared with the vector env).
  Its scale is physical, not normalized: with the default ``Q = I``, ``R = I`` the input term
  dominates for large actuator ranges -- on ``TSFuzzy/CartPole-v0`` (|u| <= 1000 N, 5 ms) a
  uniformly random action costs E[u^2] dt = 1000^2/3 x 0.005 = 1667 per step, so a random episode
  of ~100 steps sums to about -2e5; a stabilized pole costs ~1e-3 per step.  Rescale with ``R``
  (e.g. ``R = 1 / u_max^2``) or ``Q`` for learning; normalizing the actions does not change it.
* ``info``: ``t`` (time at the end of the step, s), ``x`` (true full state, noise-free),
  ``x_r``, ``e``, ``u`` (input applied at the last physics step, after delay and clipping),
  ``u_cmd`` (the clipped command), ``w`` (disturbance at the last physics step), ``masses``
  (current masses / perturbed parameter values), ``delay`` (s), ``cost`` (= -reward),
  ``termination`` ("" or the reason: "domain: x1=..." or "instability: ...") and ``saturated``
  (the action was clipped: to the input limits, or to [-1, 1] with ``normalize_actions``).
* Episode end: terminated outside the domain or when the simulation becomes unstable
  (non-finite or overflowing state, cost or observation; the observation returned is then the
  last finite one and ``step`` never raises for it); truncated at ``t_final`` (:mod:`envs.judgement`).
* ``env.layout`` / ``env.runtime`` (:mod:`envs.layout`): what other code reads instead of the
  env's private members (what the env fixes when built; a view of the episode in progress).

Defaults.  ``gym.make`` uses the plant's control period (5 ms on MuJoCo) and ``init_noise =
0.01``; the testbed (:mod:`envs.config`, the CLIs) uses one physics step and 0 -- the reasons
are in the table of :mod:`envs.config`.
"""

from __future__ import annotations

import math
from functools import cached_property
from typing import Any, Mapping

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from tsfuzzy.models.plants.common import Plant
from tsfuzzy.models.validate import nonnegative, positive, weight_matrix

from .delay import DelayLine
from .injection import Disturbance, MeasurementNoise, ParameterSchedule
from .judgement import NOISE_OVERFLOW, Domain, StageCost, end_reason
from .layout import EnvLayout, EnvRuntime
from .reference import ReferenceModel
from .specs import SPEC_KINDS, ReferenceSpec, coerce_spec

__all__ = ["TSFuzzyEnv", "RESET_OPTIONS"]

RESET_OPTIONS = frozenset(SPEC_KINDS) | {"x0", "x_r0"}
_EMPTY = np.zeros(0)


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
    rail : float, False or None
        Half-length (m) of the rail a plant's cart runs on (the cart-pole's, +-2.4 m by default):
        the episode ends when the cart passes an end ("rail: cart at x = ... m beyond ...");
        None: the plant's; False: no rail.  Plants without a cart refuse a number.
    x0 : sequence
        Initial state (seed states, optionally followed by the extras); default zero.
    init_noise : float
        Half-width of the uniform noise added to ``x0`` at reset (seeded); default 0.01.

    Backend protocol (what a subclass implements): ``_backend_init()``, ``perturbable``,
    ``nominal_values()``, ``_backend_disturbance(dist)`` (precompute, without side effects),
    ``_backend_reset(x0, values)``, ``_prepare_episode()``, ``_advance(runs, k0) -> problem or
    None``, ``_read_state()``, ``current_plant()``; it keeps ``self._current`` (current masses /
    parameter values) and ``self._w_last`` (disturbance at the last physics step) up to date.
    """

    metadata = {"render_modes": [], "render_fps": 100}

    #: defaults a backend may override
    default_physics_dt = 1e-3
    default_control_dt = 5e-3
    default_t_final = 10.0

    def __init__(self, plant: Plant, *, control_dt: float | None = None, physics_dt: float | None = None,
                 t_final: float | None = None, perturbation: Any = None, delay: Any = None, disturbance: Any = None,
                 noise: Any = None, reference: Any = None, Q: Any = None, R: Any = None, domain: Any = None,
                 x0: Any = None, init_noise: float | None = None, render_mode: str | None = None,
                 reference_rate: bool = False, normalize_actions: bool = False, rail: Any = None) -> None:
        super().__init__()
        if not isinstance(normalize_actions, (bool, np.bool_)):
            raise ValueError(f"normalize_actions must be True or False, got {normalize_actions!r}")
        self.normalize_actions = bool(normalize_actions)
        self.plant = plant
        self.n_x, self.n_extra, self.n_u = plant.n_x, plant.n_extra, plant.n_u
        self.n_state = self.n_x + self.n_extra
        self._init_time_grid(physics_dt, control_dt, t_final)
        self.Q = weight_matrix("Q", 1.0 if Q is None else Q, self.n_x)
        self.R = weight_matrix("R", 1.0 if R is None else R, self.n_u)
        self._stage_cost = StageCost(self.Q, self.R, self.control_dt, self.physics_dt)
        self._domain = Domain.of_plant(plant, domain, rail)
        self.domain, self.rail = self._domain.box, self._domain.rail
        self.x0 = self._full_state(plant.default_x0() if x0 is None else x0, "x0")
        self.init_noise = 0.01 if init_noise is None else nonnegative("init_noise", float(init_noise))
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode

        # backend, then specs (they may need the backend's sizes)
        self._current: dict[str, float] = {}
        self._backend_init()
        self._specs: dict[str, Any] = {}
        self._has_reference = coerce_spec("reference", reference).active
        self._reference_rate = bool(reference_rate)
        if self._reference_rate and not self._has_reference:
            raise ValueError("reference_rate=True observes x_r' and needs a reference model (reference=...)")
        values = dict(zip(SPEC_KINDS, (perturbation, delay, disturbance, noise, reference)))
        self._apply_specs({kind: self._build_spec(kind, v) for kind, v in values.items()})
        self._init_spaces()

    # ================================================================= configuration
    def _init_time_grid(self, physics_dt, control_dt, t_final) -> None:
        h = self.default_physics_dt if physics_dt is None else physics_dt
        dt = self.default_control_dt if control_dt is None else control_dt
        tf = self.default_t_final if t_final is None else t_final
        for name, v in (("physics_dt", h), ("control_dt", dt), ("t_final", tf)):
            positive(name, v, "a positive number of seconds")
        n_f = round(dt / h)
        if n_f < 1 or abs(n_f * h - dt) > 1e-9 * dt:
            raise ValueError(f"control_dt={dt!r} must be a multiple of physics_dt={h!r}")
        self.physics_dt = float(h)
        self.frame_skip = int(n_f)
        self.control_dt = self.frame_skip * self.physics_dt
        self.t_final = float(tf)
        self.max_steps = max(1, math.ceil(self.t_final / self.control_dt - 1e-9))
        self.metadata = dict(self.metadata, render_fps=max(1, round(1.0 / self.control_dt)))

    def _init_spaces(self) -> None:
        lo = np.asarray(self.plant.u_low, dtype=np.float64)
        hi = np.asarray(self.plant.u_high, dtype=np.float64)
        self.action_space = spaces.Box(lo, hi, dtype=np.float64)
        if self.normalize_actions:
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
                raise ValueError(f"normalize_actions=True scales [-1, 1] onto the input limits, which must be finite; "
                                 f"{self.plant.name} has {lo.tolist()} .. {hi.tolist()}")
            self.action_space = spaces.Box(-np.ones_like(lo), np.ones_like(hi), dtype=np.float64)
            self._a_mid, self._a_half = ((hi + lo) / 2).tolist(), ((hi - lo) / 2).tolist()
        self._u_lo, self._u_hi = lo.copy(), hi.copy()
        self._u_lo_l, self._u_hi_l = lo.tolist(), hi.tolist()
        q = self._noise.n_out
        n_plant = self.n_state if q is None else q
        n_ref = n_plant + (self.n_x if self._has_reference else 0)
        n_obs = n_ref + (self.n_x if self._reference_rate else 0)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(n_obs,), dtype=np.float64)
        if q is None:
            self.obs_slices = {"x": slice(0, self.n_x), "extra": slice(self.n_x, self.n_state),
                               "x_r": slice(self.n_state, n_ref)}
        else:   # a measured output y = C x: the plant part of the observation is y alone
            self.obs_slices = {"y": slice(0, q), "x": slice(0, 0), "extra": slice(0, 0), "x_r": slice(q, n_ref)}
        if self._reference_rate:
            self.obs_slices["xr_dot"] = slice(n_ref, n_obs)
        self._u_shape = (self.n_u,)
        self._k = 0
        self._kphys = 0
        self._terminated = True    # no episode yet: step() asks for reset() (gymnasium's order)
        self._started = False
        self._last_obs = np.zeros(n_obs)
        self._x = self.x0.copy()

    def _full_state(self, x: Any, name: str) -> np.ndarray:
        try:
            x = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"{name} must be {self.n_x} seed states (or {self.n_state} with extras), "
                             f"finite numbers, got {x!r}") from None
        if x.ndim > 1:   # e.g. one row per vector-env row: never read as one long state
            raise ValueError(f"{name} must be one state of {self.n_x} numbers (or {self.n_state} with extras), "
                             f"got an array of shape {x.shape}: {x.tolist()!r}")
        x = x.reshape(-1)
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

    @cached_property
    def layout(self) -> EnvLayout:
        """What the env fixes when it is built (:class:`envs.layout.EnvLayout`)."""
        own = type(self)._observe is not TSFuzzyEnv._observe      # a backend's own observation
        return EnvLayout.of(self, own_observation=own)

    @cached_property
    def runtime(self) -> EnvRuntime:
        """A view of the episode in progress (:class:`EnvRuntime`)."""
        return EnvRuntime(self)

    @property
    def specs(self) -> dict[str, Any]:
        """The resolved specs in force, by kind (read-only copies are cheap: they are frozen)."""
        return dict(self._specs)

    # ---- specs: build (validate, no side effects), then apply
    def _build_spec(self, kind: str, value: Any) -> tuple[Any, Any]:
        """(spec, runtime object) of one spec keyword; raises ValueError and changes nothing."""
        spec = coerce_spec(kind, value)
        if kind == "perturbation":
            rt = ParameterSchedule.build(spec, self.plant.name, self.perturbable, self.nominal_values(), self.t_final)
        elif kind == "delay":
            rt = DelayLine.from_spec(spec, self.physics_dt, self.n_u, self.t_final)
        elif kind == "disturbance":
            dist = Disturbance.build(spec, self.plant.name, self.n_x, self.n_u, self.control_dt)
            rt = (dist, self._backend_disturbance(dist) if dist.mode is not None else None)
        elif kind == "noise":
            rt = MeasurementNoise.build(spec, self.n_state, self.n_x)
            old = getattr(self, "_noise", None)
            if old is not None and old.n_out != rt.n_out:
                raise ValueError("a noise spec's output map cannot change after construction (it changes the "
                                 f"observation space); got {spec!r}")
        else:
            rt = self._build_reference(spec)
        return spec, rt

    def _apply_specs(self, staged: Mapping[str, tuple[Any, Any]]) -> None:
        for kind, (spec, rt) in staged.items():
            if kind == "perturbation":
                self._pert = rt
            elif kind == "delay":
                self.delay_line, self.tau = rt
                self._delayed = self.delay_line.n_delay > 0
            elif kind == "disturbance":
                self._dist, self._dist_rt = rt
            elif kind == "noise":
                self._noise = rt
            else:
                self.reference = rt
                self._on_reference(rt)
            self._specs[kind] = spec
        self._plain_obs = self._noise.std is None and self._noise.n_out is None and not self._has_reference

    def _build_reference(self, spec: ReferenceSpec) -> ReferenceModel | None:
        if spec.active != self._has_reference:
            raise ValueError(
                "a reference model cannot be added or removed after construction (it changes the "
                f"observation space); got {spec!r}"
            )
        return ReferenceModel.from_spec(spec, self.n_x, self.control_dt, self.plant.name) if spec.active else None

    # ================================================================= gym API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode.

        ``options`` may hold any spec keyword (the new spec stays in force for later episodes)
        and ``x0`` / ``x_r0`` (initial states for this episode only).  Every option is validated
        before any is applied: a rejected call changes nothing.
        """
        return self._start(seed, self._stage_reset(options))

    def _stage_reset(self, options: Mapping[str, Any] | None) -> tuple:
        """Validate the reset ``options`` and build what they set, changing nothing: ``(specs,
        x0, x_r0)`` for :meth:`_start` (the vector env stages every row before it starts any)."""
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"options must be a dict of reset options ({', '.join(sorted(RESET_OPTIONS))}), "
                             f"got {options!r}")
        options = dict(options or {})
        unknown = set(options) - RESET_OPTIONS
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; allowed: {sorted(RESET_OPTIONS)}")
        staged = {kind: self._build_spec(kind, options[kind]) for kind in SPEC_KINDS if kind in options}
        x0 = self.x0 if options.get("x0") is None else self._full_state(options["x0"], "x0")
        xr0 = options.get("x_r0")
        if xr0 is not None and self._has_reference:
            xr0 = np.asarray(xr0, dtype=float)
            xr0 = xr0.reshape(-1) if xr0.ndim == 0 else xr0
            if xr0.shape != (self.n_x,) or not np.all(np.isfinite(xr0)):
                raise ValueError(f"x_r0 must be {self.n_x} finite numbers, got {options['x_r0']!r}")
        return staged, x0, xr0

    def _start(self, seed: int | None, staged_reset: tuple):
        """Apply a reset staged by :meth:`_stage_reset` and start the episode (obs, info)."""
        staged, x0, xr0 = staged_reset
        super().reset(seed=seed)
        self._apply_specs(staged)
        if self.init_noise > 0:
            x0 = x0 + self.np_random.uniform(-self.init_noise, self.init_noise, size=self.n_state)
        values = self._pert.episode_values(self.np_random)
        self._episode_values = values
        self.delay_line.reset()
        self._k = 0
        self._kphys = 0
        self._terminated = False
        self._started = True
        self._u_applied = np.zeros(self.n_u)
        self._w_last = np.zeros(self._dist.n_w) if self._dist.n_w else _EMPTY
        self._xr = self.reference.reset(xr0) if self.reference is not None else np.zeros(self.n_x)
        self._backend_reset(x0, values)
        self._prepare_episode()
        x = self._read_state()
        self._x = x
        obs = self._observe(x)
        self._last_obs = obs
        return obs, self._info(x, np.zeros(self.n_u), 0.0, "")

    def step(self, action):
        """One control period.  Hot path, measured by ``scripts/bench_env.py``: the vectors are tiny,
        so the checks (finite action, state, cost, observation) and the clip run on Python floats
        of one ``tolist()`` each, where a numpy call would cost about 1 us."""
        if self._terminated:
            raise RuntimeError("step() called after the episode terminated; call reset()" if self._started
                               else "step() called before reset(); call reset() first")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self._u_shape:
            if a.size != self.n_u:
                raise ValueError(f"action must have shape ({self.n_u},), got {np.shape(action)}")
            a = a.reshape(self.n_u)
        al = a.tolist()
        sat = False
        if self.normalize_actions:   # [-1, 1] -> the input limits (clipped to [-1, 1] first)
            for v in al:
                if v - v != 0.0:
                    raise ValueError(f"action must be finite (NaN and +-inf are rejected), got {action!r}")
                if v > 1.0 or v < -1.0:
                    sat = True
            al = [c + h * (1.0 if v > 1.0 else -1.0 if v < -1.0 else v)
                  for v, c, h in zip(al, self._a_mid, self._a_half)]
            a = np.array(al)
        ul = []
        for v, lo, hi in zip(al, self._u_lo_l, self._u_hi_l):
            if v - v != 0.0:  # NaN or +-inf
                raise ValueError(f"action must be finite (NaN and +-inf are rejected), got {action!r}")
            ul.append(hi if v > hi else lo if v < lo else v)
        # clipped to the action space; a fresh array (never the caller's), owned by the delay line
        if ul == al:
            u = a.copy()
        else:
            u, sat = np.array(ul), True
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
        if self.reference is not None:
            xr = self._xr = self.reference.step()
            e = x[:n] - xr
            el = e.tolist()
        else:
            xr = self._xr
            e = x.copy() if self.n_extra == 0 else x[:n].copy()
            el = xl
        cost = self._stage_cost.one(el, runs)
        reason = end_reason(problem, "" if problem is not None else self._outside(x, xl), cost, x)
        if problem is not None:
            obs = None
        elif self._plain_obs:
            obs = x.copy()
        else:
            obs = self._observe(x)
            if self._noise.std is not None and not reason and not np.all(np.isfinite(obs)):
                reason = NOISE_OVERFLOW
        if reason:
            self._terminated = True
            if obs is None or not np.all(np.isfinite(obs)):
                obs = self._last_obs.copy()
        else:
            self._x = x
        self._last_obs = obs
        truncated = (not self._terminated) and self._k >= self.max_steps
        # u_cmd: without a delay line nothing else holds u (self._u_applied is only read at reset)
        info = {"t": self._kphys * self.physics_dt, "x": x, "x_r": xr.copy(), "e": e, "u": u_app.copy(),
                "u_cmd": u.copy() if self._delayed else u, "w": self._w_last, "masses": dict(self._current),
                "delay": self.tau, "cost": cost, "termination": reason, "saturated": sat}
        return obs, -cost, self._terminated, truncated, info

    def _outside(self, x: np.ndarray, xl: list) -> str:
        """"" inside the domain, else why not (:meth:`envs.judgement.Domain.reason`); ``xl`` is
        ``x.tolist()``.  Backend hook: an env with a termination rule of its own adds it."""
        return "" if self._domain.inside(xl) else self._domain.reason(x)

    def _observe(self, x: np.ndarray) -> np.ndarray:
        if self._plain_obs:
            return x.copy()
        if self._noise.n_out is not None:
            x = self._noise.measure(x, self.np_random)
        elif self._noise.std is not None:
            x = self._noise.apply(x, self.np_random)
        if self._reference_rate:
            return np.concatenate((x, self._xr, self.reference.rate(self._xr, self._kphys * self.physics_dt)))
        if self._has_reference:
            return np.concatenate((x, self._xr))
        return x

    def _info(self, x: np.ndarray, u_cmd: np.ndarray, cost: float, reason: str) -> dict:
        return {
            "t": self._kphys * self.physics_dt, "x": x.copy(), "x_r": self._xr.copy(), "e": x[: self.n_x] - self._xr,
            "u": self._u_applied.copy(), "u_cmd": u_cmd.copy(), "w": self._w_last, "masses": dict(self._current),
            "delay": self.tau, "cost": cost, "termination": reason, "saturated": False,
        }

    # ---- convenience for scripts
    @property
    def time(self) -> float:
        """Simulation time, s."""
        return self._kphys * self.physics_dt

    @property
    def dt(self) -> float:
        """The time one ``step()`` covers: the control period ``control_dt``, s (gymnasium's
        MuJoCo envs name it ``dt``: frame_skip x timestep)."""
        return self.control_dt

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

    def _backend_disturbance(self, dist: Disturbance) -> Any:
        """What the backend precomputes for a disturbance (no side effects; ValueError if unsupported)."""
        return None

    def _on_reference(self, reference: ReferenceModel | None) -> None:
        """Backend hook: a reference model was set (e.g. show or hide its ghost)."""

    def _backend_reset(self, x0: np.ndarray, values: dict[str, float]) -> None:
        raise NotImplementedError

    def _prepare_episode(self) -> None:
        """Backend hook: called at reset, after the state is set."""

    def _advance(self, runs: list, k0: int) -> str | None:
        """Advance ``frame_skip`` physics steps applying ``runs``; return a problem string or None."""
        raise NotImplementedError

    def _read_state(self) -> np.ndarray:
        raise NotImplementedError
