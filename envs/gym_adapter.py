"""gymnasium's own MuJoCo envs as testbed targets: ``TSFuzzy/GymMujoco-v0`` (``gym_id=``), or
the gymnasium id itself wherever the scripts take an env id (``python scripts/rollout.py
InvertedPendulum-v5 --design d.json``; :mod:`envs.targets`).

The adapter holds the gymnasium env (``gymnasium.make(gym_id).unwrapped``, unmodified) and runs
the testbed around it:

* physics: gymnasium's own ``do_simulation(ctrl, n_frames)`` on its own ``model``/``data``,
  one call per run of the delay line (the whole control period without a delay); mass
  perturbations scale ``body_mass`` / ``body_inertia`` of that model by body name, schedules and
  disturbances step it physics step by physics step (:mod:`envs.mujoco_env`);
* time: the control period is ``frame_skip x timestep`` (gymnasium's ``dt``), the physics step
  the MJCF's ``timestep``, the episode ``max_episode_steps x dt`` (gymnasium's registry);
* actions: the actuators' ``ctrlrange`` (the action space gymnasium builds from it);
* observation: gymnasium's observation (``_get_obs()``) mapped to the design's state by the
  target's :class:`ObservationMap` (:data:`GYM_TARGETS`: angles by ``atan2`` of their sin/cos,
  velocities as gymnasium clips them -- exact while |v| < the clip); the true state (``qpos``,
  ``qvel``) is in ``info["x"]``;
* episode end: gymnasium's termination rule of that env (``|hinge| > 0.2`` as the domain of
  InvertedPendulum; the tip height ``y <= 1`` of InvertedDoublePendulum).

The state of each target is in the order of gymnasium's ``qpos``, ``qvel`` (``"q:slider",
"q:hinge", "v:slider", "v:hinge"`` for InvertedPendulum), the entries ``scripts/identify.py
--state`` names; a design identified from the env's MJCF (``env.unwrapped.fullpath``) with that
state fits it.  :class:`StateObservation` is the same map as a gymnasium ``ObservationWrapper``
on a plain ``gymnasium.make(gym_id)`` env, for a project policy in user code.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping

import gymnasium as gym
import numpy as np

from tsfuzzy.models.plants.mjcf_spec import MjcfPlant, PlantSpec

from .mjcf_env import MjcfEnv
from .mujoco_env import _BAD, _BADCTRL, _BADQACC, _BADQPOS, _BADQVEL

__all__ = ["ObservationMap", "GymTarget", "GYM_TARGETS", "GymMujocoEnv", "StateObservation", "gym_target"]


@dataclass(frozen=True)
class ObservationMap:
    """State x (``entries``, raw ``q:``/``v:`` coordinates) from gymnasium's observation.

    ``position`` : per position entry, ``("obs", k)`` (obs[k] is the coordinate) or
    ``("sincos", k_sin, k_cos)`` (the angle atan2(obs[k_sin], obs[k_cos]), in (-pi, pi]);
    ``velocity`` : per velocity entry, the observation index; ``velocity_clip``: the bound
    gymnasium clips the velocities at (None: not clipped).
    """

    entries: tuple[str, ...]
    position: tuple[tuple, ...]
    velocity: tuple[int, ...]
    velocity_clip: float | None = None
    note: str = ""

    @property
    def exact(self) -> bool:
        """True when the map is the identity on obs (the observation is the state itself)."""
        ks = [p[1] for p in self.position if p[0] == "obs"] + list(self.velocity)
        return all(p[0] == "obs" for p in self.position) and self.velocity_clip is None and \
            ks == list(range(len(ks)))

    def decode(self, obs) -> np.ndarray:
        o = np.asarray(obs, dtype=float).reshape(-1)
        pos = [o[p[1]] if p[0] == "obs" else math.atan2(o[p[1]], o[p[2]]) for p in self.position]
        return np.concatenate([np.asarray(pos, dtype=float), o[list(self.velocity)]])


def _pendulum_terminated(env) -> str:
    return ""          # InvertedPendulum: |hinge| > 0.2 is the domain (and non-finite: instability)


def _double_pendulum_terminated(env) -> str:
    y = float(env.data.site_xpos[0][2])
    return "" if y > 1 else f"domain: gymnasium's termination, tip height y = {y:.6g} <= 1"


@dataclass(frozen=True)
class GymTarget:
    """A gymnasium MuJoCo env the testbed can run: its observation map, actuators and episode end."""

    obs_map: ObservationMap
    inputs: tuple[str, ...]
    domain: tuple
    terminated: Callable[[Any], str]
    termination_doc: str


_IP = GymTarget(
    ObservationMap(("q:slider", "q:hinge", "v:slider", "v:hinge"), (("obs", 0), ("obs", 1)), (2, 3),
                   note="obs = [qpos, qvel]: the state itself"),
    ("slide",), ((None, None), (-0.2, 0.2), (None, None), (None, None)), _pendulum_terminated,
    "terminated when |hinge| > 0.2 rad or the observation is not finite (gymnasium's rule)")
_IDP = {
    v: GymTarget(
        ObservationMap(("q:slider", "q:hinge", "q:hinge2", "v:slider", "v:hinge", "v:hinge2"),
                       (("obs", 0), ("sincos", 1, 3), ("sincos", 2, 4)), (5, 6, 7), velocity_clip=10.0,
                       note="obs = [x, sin q1, sin q2, cos q1, cos q2, clip(qvel, -10, 10), clip(qfrc_constraint, "
                            "-10, 10)" + ("[:1]" if v == "v5" else "") + "]: angles by atan2 (in (-pi, pi]), "
                            "velocities exact while |v| < 10"),
        ("slide",), ((None, None),) * 6, _double_pendulum_terminated,
        "terminated when the tip height y = site_xpos[0][2] <= 1 (gymnasium's rule)")
    for v in ("v4", "v5")}

#: gymnasium id -> target
GYM_TARGETS: dict[str, GymTarget] = {"InvertedPendulum-v4": _IP, "InvertedPendulum-v5": _IP,
                                     "InvertedDoublePendulum-v4": _IDP["v4"],
                                     "InvertedDoublePendulum-v5": _IDP["v5"]}


def gym_target(gym_id: str) -> GymTarget:
    if gym_id not in GYM_TARGETS:
        raise ValueError(f"gymnasium env {gym_id!r} has no adapter; gymnasium targets: "
                         f"{', '.join(sorted(GYM_TARGETS))}")
    return GYM_TARGETS[gym_id]


def _make_gym(gym_id: str, gym_kwargs: Mapping[str, Any] | None):
    import warnings

    import gymnasium.envs.mujoco  # noqa: F401  (registers gymnasium's MuJoCo ids)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)   # gymnasium's "-v4 is out of date"
            env = gym.make(gym_id, disable_env_checker=True, **dict(gym_kwargs or {}))
    except TypeError as exc:
        raise ValueError(f"{gym_id}: {exc}") from None
    return env


def _plant_spec(gym_id: str, g, target: GymTarget) -> PlantSpec:
    """The plant spec of a gymnasium MuJoCo env: its MJCF, the target's state map, its actuators,
    control period frame_skip x timestep, its domain and episode length."""
    m = g.model
    acts = [m.actuator(k).name for k in range(m.nu)]
    steps = gym.spec(gym_id).max_episode_steps or 1000
    return PlantSpec(mjcf=str(g.fullpath), state=target.obs_map.entries, inputs=tuple(acts), control_dt=float(g.dt),
                     physics_dt=float(m.opt.timestep), domain=[list(r) for r in target.domain],
                     t_final=steps * float(g.dt), name=f"mjcf:{Path(g.fullpath).stem}",
                     source=f"gymnasium {gym_id} ({target.termination_doc})")


class GymMujocoEnv(MjcfEnv):
    """A gymnasium MuJoCo env under the testbed (module docstring).

    ## Arguments
    ``gym_id`` (default ``"InvertedPendulum-v5"``; :data:`GYM_TARGETS`), ``gym_kwargs`` (passed
    to ``gymnasium.make``, e.g. ``{"reset_noise_scale": 0.1}``), and the keywords of every
    testbed env (:class:`envs.core.TSFuzzyEnv`: perturbation, delay, noise, t_final, ...).
    """

    #: the observation comes from gymnasium's data: the vector env steps this env itself
    rollout_twin = False

    def __init__(self, gym_id: str = "InvertedPendulum-v5", gym_kwargs: Mapping[str, Any] | None = None,
                 **kwargs: Any) -> None:
        target = gym_target(gym_id)
        self.gym_id, self._target, self._map = gym_id, target, target.obs_map
        env = _make_gym(gym_id, gym_kwargs)
        self.gym_env = env.unwrapped
        try:
            plant = MjcfPlant(_plant_spec(gym_id, self.gym_env, target), model=self.gym_env.model)
            super().__init__(plant, **kwargs)
        except BaseException:
            env.close()
            raise
        self._exact_obs = self._map.exact
        #: gymnasium's termination is more than the domain box (the vector env refuses such envs)
        self.extra_termination = target.terminated is not _pendulum_terminated

    # ---- backend: gymnasium's model, data and stepping
    def _load_model(self):
        m = self.gym_env.model
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), 1280)  # visual only: frames up to 1280 px
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), 1280)
        return m

    def _make_data(self, model):
        return self.gym_env.data

    def _advance(self, runs: list, k0: int) -> str | None:
        if self._pert.sched or self._dist.mode is not None:
            return super()._advance(runs, k0)
        sim = self.gym_env.do_simulation
        for v, c in runs:
            sim(v, c)
        nw = self._warn_number.tolist()
        if nw[_BADQPOS] or nw[_BADQVEL] or nw[_BADQACC] or nw[_BADCTRL]:
            which = [n for i, n in _BAD if nw[i]]
            return f"MuJoCo reports bad {'/'.join(which)} before t={(k0 + self.frame_skip) * self.physics_dt:.6g}"
        return None

    def _apply_specs(self, staged) -> None:
        super()._apply_specs(staged)
        if not getattr(self, "_exact_obs", self._map.exact):
            self._plain_obs = False

    def _observe(self, x: np.ndarray) -> np.ndarray:
        if not self._exact_obs:
            x = x.copy()
            x[: self.n_x] = self._map.decode(self.gym_env._get_obs())
        return super()._observe(x)

    def _outside(self, x, xl) -> str:
        reason = super()._outside(x, xl)
        return reason or (self._target.terminated(self.gym_env) if self.extra_termination else "")

    def close(self) -> None:
        super().close()
        self.gym_env.close()


class StateObservation(gym.ObservationWrapper):
    """``gymnasium.make(gym_id)`` with its observation mapped to the design's state
    (:class:`ObservationMap` of :data:`GYM_TARGETS`): a project policy ``policy(state)`` runs
    on gymnasium's env as it is (``env.unwrapped`` untouched)."""

    def __init__(self, env: gym.Env, gym_id: str | None = None) -> None:
        super().__init__(env)
        gid = gym_id or (env.spec.id if env.spec is not None else None)
        self.obs_map = gym_target(str(gid)).obs_map
        n = len(self.obs_map.entries)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)

    def observation(self, observation):
        return self.obs_map.decode(observation)
