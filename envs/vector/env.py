"""The vector env class (see the package docstring, :mod:`envs.vector`); its step is in
:mod:`envs.vector.stepping`, its physics plans in :mod:`envs.vector.physics`."""
from __future__ import annotations

import copy
from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np

from ..core import TSFuzzyEnv
from .physics import VectorPhysics
from .stepping import VectorStepping

__all__ = ["TSFuzzyVectorEnv"]


class TSFuzzyVectorEnv(VectorStepping, VectorPhysics, gym.vector.VectorEnv):
    """N single envs of ``env_id`` stepped in lockstep (package docstring of :mod:`envs.vector`).

    Parameters
    ----------
    env_id : a registered id (``envs.ENV_IDS``); the subclasses registered as vector entry
        points fix it (``gym.make_vec`` passes only keywords).
    num_envs : N >= 1.
    per_env : optional list of N dicts of env keywords, each merged over ``kwargs`` for env i.
    max_episode_steps : optional step limit of gymnasium's ``TimeLimit`` (what
        ``gym.make(id, max_episode_steps=K)`` wraps the single env in): an env is truncated
        once it has taken K steps (also when it terminated at that step), besides the env's own
        truncation at ``t_final``.
    kwargs : env keywords common to every env (those of ``gymnasium.make``; e.g.
        ``render_mode="rgb_array", width=..., height=...``).
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP, "render_modes": []}
    env_id: str | None = None

    def __init__(self, env_id: str | None = None, num_envs: int = 1, *,
                 per_env: Sequence[Mapping[str, Any]] | None = None, max_episode_steps: int | None = None,
                 **kwargs: Any) -> None:
        env_id = env_id or type(self).env_id
        N, per_env = _check_arguments(env_id, num_envs, per_env, max_episode_steps)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.env_id = env_id
        self.num_envs = N
        self.envs = envs = _make_envs(env_id, N, per_env, kwargs)
        try:
            self._check_layout()
        except ValueError:
            for e in envs:
                e.close()
            raise
        self._init_layout()
        self._init_state_arrays()
        self._init_physics()
        self._closed = False

    def _init_layout(self) -> None:
        """Layout, spaces, limits, domain and cost weights, from env 0 (one layout: ``_check_layout``)."""
        envs = self.envs
        e0 = envs[0]
        N = self.num_envs
        self.render_mode = e0.render_mode
        self.metadata = dict(type(self).metadata, render_modes=list(e0.metadata.get("render_modes", [])),
                             render_fps=e0.metadata.get("render_fps"))
        self.n_x, self.n_extra, self.n_u = e0.n_x, e0.n_extra, e0.n_u
        self.n_state = e0.n_state
        self.physics_dt, self.frame_skip, self.control_dt = e0.physics_dt, e0.frame_skip, e0.control_dt
        self.max_steps, self.t_final = e0.max_steps, e0.t_final
        self.obs_slices = dict(e0.obs_slices)
        self.single_observation_space = e0.observation_space
        self.single_action_space = e0.action_space
        self.observation_space = gym.vector.utils.batch_space(e0.observation_space, N)
        self.action_space = gym.vector.utils.batch_space(e0.action_space, N)
        self._lo, self._hi = e0._u_lo.copy(), e0._u_hi.copy()
        self._n_obs = e0.observation_space.shape[0]
        self.mass_names = tuple(e0._current) if e0._current else tuple(e0.nominal_values())
        self.info_names = {"masses": self.mass_names}
        # the env's own observation per row: a subclass's, or x_r' after x_r (needs each row's time)
        self._custom_obs = type(e0)._observe is not TSFuzzyEnv._observe or e0._reference_rate
        self._same_domain = [bool(np.array_equal(e._dom_lo, e0._dom_lo) and np.array_equal(e._dom_hi, e0._dom_hi))
                             for e in envs]
        self._dom = (e0._dom_lo, e0._dom_hi)
        self._Q = np.stack([e.Q for e in envs])
        self._R = np.stack([e.R for e in envs])
        q0, r0 = e0.Q, e0.R
        self._qr_diag = None
        if all(np.array_equal(e.Q, q0) and np.array_equal(e.R, r0) for e in envs) and \
                np.array_equal(q0, np.diag(np.diag(q0))) and np.array_equal(r0, np.diag(np.diag(r0))):
            self._qr_diag = (np.diag(q0).copy(), np.diag(r0).copy())

    def _init_state_arrays(self) -> None:
        """The per-env state arrays the step updates (the single envs' state, batched)."""
        N = self.num_envs
        self._all_idx = np.arange(N)
        self._no_term = np.zeros(N, dtype=bool)
        self._X = np.zeros((N, self.n_state))       # the last state inside (the single env's _x)
        self._Xinfo = np.zeros((N, self.n_state))   # info["x"] of the last step
        self._XR = np.zeros((N, self.n_x))
        self._obs = np.zeros((N, self._n_obs))
        self._k = np.zeros(N, dtype=np.int64)
        self._kphys = np.zeros(N, dtype=np.int64)
        self._done = np.zeros(N, dtype=bool)     # terminated or truncated: reset at the next step
        self._terminated = np.zeros(N, dtype=bool)
        self._U_app = np.zeros((N, self.n_u))
        self._masses = np.zeros((N, len(self.mass_names)))
        self._ref_groups: list = []
        self._ref_all = None                      # the one reference group, when it holds every env
        self._reason = [""] * N

    def _check_layout(self) -> None:
        """One time grid, one observation/action layout, one plant type and actuator limits."""
        e0 = self.envs[0]
        if e0.normalize_actions:
            raise ValueError("the vector env takes physical actions: build it without normalize_actions=True")
        if getattr(e0, "extra_termination", False):
            raise ValueError(f"{e0.plant.name}: the env ends episodes by a rule of its own beyond the domain box "
                             "(a gymnasium termination), which the vector env does not evaluate: use single envs")
        for i, e in enumerate(self.envs[1:], 1):
            for attr in ("n_x", "n_extra", "n_u", "physics_dt", "frame_skip", "max_steps", "_has_reference",
                         "_reference_rate", "render_mode"):
                if getattr(e, attr) != getattr(e0, attr):
                    raise ValueError(f"env {i}: {attr} = {getattr(e, attr)!r} differs from env 0's "
                                     f"{getattr(e0, attr)!r}; a vector env needs one time grid and one layout")
            if type(e.plant) is not type(e0.plant) or e.plant.name != e0.plant.name or not (np.array_equal(e._u_lo, e0._u_lo)
                                                           and np.array_equal(e._u_hi, e0._u_hi)):
                raise ValueError(f"env {i}: another plant or other actuator limits than env 0")

    # ------------------------------------------------------------------ reset
    def _seeds(self, seed) -> list:
        N = self.num_envs
        if seed is None:
            return [None] * N
        if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(N)]
        seeds = list(seed)
        if len(seeds) != N:
            raise ValueError(f"seed must be None, an int or {N} seeds, got {len(seeds)}")
        return seeds

    def reset(self, *, seed=None, options=None):
        """Reset every env: ``seed`` None, an int (env i gets seed + i, gymnasium's convention) or
        a list of N seeds; ``options`` one dict for all or a list of N (reset options of the
        single env: specs, ``x0``, ``x_r0``).  Returns (obs (N, n_obs), info)."""
        N = self.num_envs
        seeds = self._seeds(seed)
        if options is None or isinstance(options, Mapping):
            opts = [options] * N
        else:
            opts = list(options)
            if len(opts) != N:
                raise ValueError(f"options must be one dict or {N} dicts, got {len(opts)}")
        self._reset_envs(np.arange(N), seeds, opts)
        return self._obs.copy(), self._info_all(np.zeros(N), np.zeros((N, self.n_u)))

    def _reset_envs(self, idx, seeds, opts) -> None:
        for j, i in enumerate(idx):
            e = self.envs[i]
            try:
                obs, info = e.reset(seed=seeds[j], options=opts[j])
            except ValueError as exc:
                raise ValueError(f"env {i}: {exc}") from None
            self._obs[i] = obs
            if self._roller is not None:
                self._capture(i)
            self._X[i] = info["x"]
            self._Xinfo[i] = info["x"]
            self._XR[i] = info["x_r"]
            self._U_app[i] = 0.0
            self._masses[i] = [info["masses"][b] for b in self.mass_names]
            self._k[i] = self._kphys[i] = 0
            self._done[i] = self._terminated[i] = False
            self._reason[i] = ""
        self._prepare_fast(list(idx))
        self._group_references()

    def _group_references(self) -> None:
        """Envs with identical reference models (matrices, input, initial state) at the same step
        share one model (a copy of the first one's), stepped once for the group."""
        groups: dict[tuple, list] = {}
        self._ref_groups, self._ref_all = [], None
        if not self.envs[0]._has_reference:
            return
        for i, e in enumerate(self.envs):
            ref = e.reference
            key = (ref._mode, ref._Phi.tobytes(), getattr(ref, "_Psi", np.zeros(0)).tobytes(),
                   getattr(ref, "_omega", np.zeros(0)).tobytes(), id(ref.r) if ref._mode == "poly" else 0,
                   self._XR[i].tobytes(), int(self._k[i]))
            groups.setdefault(key, []).append(i)
        for key, members in groups.items():
            lead = copy.deepcopy(self.envs[members[0]].reference)
            lead.x = self._XR[members[0]].copy()
            lead._k = int(self._k[members[0]])
            self._ref_groups.append((np.array(members), lead))
        if len(self._ref_groups) == 1:
            self._ref_all = self._ref_groups[0][1]

    def _info_all(self, cost, ucmd) -> dict:
        N = self.num_envs
        info = {
            "t": self._kphys * self.physics_dt, "x": self._Xinfo.copy(), "x_r": self._XR.copy(),
            "e": self._Xinfo[:, : self.n_x] - self._XR, "u": self._U_app.copy(), "u_cmd": np.asarray(ucmd).copy(),
            "cost": np.asarray(cost, dtype=float).copy(), "delay": np.array([e.tau for e in self.envs]),
            "masses": self._masses.copy(), "termination": np.array(self._reason, dtype=object),
        }
        nw = [np.asarray(e._w_last).size for e in self.envs]
        if len(set(nw)) == 1:
            info["w"] = np.array([np.asarray(e._w_last, dtype=float).reshape(-1) for e in self.envs]).reshape(N, nw[0])
        for k in list(info):
            info[f"_{k}"] = np.ones(N, dtype=bool)
        return info

    # ------------------------------------------------------------------ rendering, closing
    def render(self) -> tuple | None:
        """Frames of every sub-env, a tuple of N images ``(height, width, 3)`` uint8 (gymnasium's
        ``VectorEnv.render`` convention, as ``SyncVectorEnv`` returns them), with the reference
        ghost at each env's current reference state; None unless ``render_mode="rgb_array"``.
        Each sub-env renders with its own off-screen renderer (built at its first frame)."""
        if self.render_mode is None:
            gym.logger.warn("render() called on a vector env made without render_mode; returns None")
            return None
        self.sync()
        for i, e in enumerate(self.envs):
            e._xr = self._XR[i].copy()
        return tuple(e.render() for e in self.envs)

    def close(self, **kwargs):
        if not self._closed:
            for e in self.envs:
                e.close()
            self._close_physics()
            self._closed = True
            self.closed = True


def _check_arguments(env_id, num_envs, per_env, max_episode_steps) -> tuple[int, list | None]:
    """(N, per_env as a list) after checking the arguments of :class:`TSFuzzyVectorEnv` (ValueError
    naming the value)."""
    if env_id is None:
        raise ValueError("TSFuzzyVectorEnv needs an env id")
    if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
    N = int(num_envs)
    if per_env is not None:
        per_env = list(per_env)
        if len(per_env) != N:
            raise ValueError(f"per_env must list {N} dicts (one per env), got {len(per_env)}")
    if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or not isinstance(
            max_episode_steps, (int, np.integer)) or max_episode_steps < 1):
        raise ValueError(f"max_episode_steps must be a positive integer or None, got {max_episode_steps!r}")
    return N, per_env


def _make_envs(env_id: str, N: int, per_env: list | None, kwargs: Mapping[str, Any]) -> list:
    """The N unwrapped single envs (common ``kwargs`` updated by ``per_env[i]``); the envs made
    so far are closed when one fails."""
    from .. import make_env

    envs = []
    try:
        for i in range(N):
            kw = dict(kwargs)
            if per_env is not None:
                if not isinstance(per_env[i], Mapping):
                    raise ValueError(f"per_env[{i}] must be a dict of env keywords, got {per_env[i]!r}")
                kw.update(per_env[i])
            try:
                envs.append(make_env(env_id, **kw).unwrapped)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"env {i}: {exc}") from None
    except BaseException:
        for e in envs:
            e.close()
        raise
    return envs
