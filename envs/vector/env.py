"""The vector env class (see the package docstring, :mod:`envs.vector`); its step is in
:mod:`envs.vector.stepping`, its physics plans in :mod:`envs.vector.physics`."""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np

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
        self._was_reset = False    # step() needs a reset() first (the single env's rule)
        self._closed = False

    def _init_layout(self) -> None:
        """Layout, spaces, limits and the judgement (cost, domain), from env 0's ``layout`` (one
        layout for all: ``_check_layout``); the sub-envs' runtime views."""
        envs = self.envs
        e0 = envs[0]
        L = self.layout = e0.layout
        N = self.num_envs
        self._rt = [e.runtime for e in envs]
        self.render_mode = e0.render_mode
        self.metadata = dict(type(self).metadata, render_modes=list(e0.metadata.get("render_modes", [])),
                             render_fps=e0.metadata.get("render_fps"))
        self.n_x, self.n_extra, self.n_u, self.n_state = L.n_x, L.n_extra, L.n_u, L.n_state
        self.physics_dt, self.frame_skip, self.control_dt = L.physics_dt, L.frame_skip, L.control_dt
        self.max_steps, self.t_final = L.max_steps, L.t_final
        self.obs_slices = dict(L.obs_slices)
        self.single_observation_space = e0.observation_space
        self.single_action_space = e0.action_space
        self.observation_space = gym.vector.utils.batch_space(e0.observation_space, N)
        self.action_space = gym.vector.utils.batch_space(e0.action_space, N)
        self._lo, self._hi = L.u_low, L.u_high
        self._n_obs = L.n_obs
        self.mass_names = tuple(self._rt[0].masses) or tuple(e0.nominal_values())
        self.info_names = {"masses": self.mass_names}
        self._custom_obs = L.own_observation      # the env's own observation per row
        # rows judged with env 0's domain / cost in whole-array operations; the others row by row
        self._same_domain = [bool(e.layout.domain == L.domain) for e in envs]
        self._same_cost = all(e.layout.cost == L.cost for e in envs)
        self._cost_bound = L.cost.bound_coefficients(self.frame_skip) if self._same_cost else None

    def _check_layout(self) -> None:
        """One time grid, one observation/action layout, one plant type and actuator limits."""
        e0 = self.envs[0]
        L = e0.layout
        if L.normalize_actions:
            raise ValueError("the vector env takes physical actions: build it without normalize_actions=True")
        if L.extra_termination:
            raise ValueError(f"{L.plant}: the env ends episodes by a rule of its own beyond the domain box "
                             "(a gymnasium termination), which the vector env does not evaluate: use single envs")
        for i, e in enumerate(self.envs[1:], 1):
            diff = L.differences(e.layout)
            if e.render_mode != e0.render_mode:
                diff.append(f"render_mode = {e.render_mode!r} differs from env 0's {e0.render_mode!r}")
            if diff:
                raise ValueError(f"env {i}: {diff[0]}; a vector env needs one time grid, one layout and one plant")

    def _init_state_arrays(self) -> None:
        """The per-env state arrays the step updates (the single envs' state, batched)."""
        N = self.num_envs
        self._all_idx = np.arange(N)
        self._no_term = np.zeros(N, dtype=bool)     # the whole-array step's `terminated` when nothing ended
        self._no_term.flags.writeable = False
        self._X = np.zeros((N, self.n_state))       # the last state inside (the single env's _x)
        self._Xinfo = np.zeros((N, self.n_state))   # info["x"] of the last step
        self._XR = np.zeros((N, self.n_x))
        self._obs = np.zeros((N, self._n_obs))
        ns = self.n_state      # the plain observation [x, x_r]: views written by the whole-array step
        self._obs_x = self._obs[:, :ns]
        self._obs_r = self._obs[:, ns:] if self._n_obs > ns else None
        self._k = np.zeros(N, dtype=np.int64)
        self._k_max = 0                            # max of _k (kept by the steps and resets)
        #: the step count at which an env's episode is truncated (its horizon, the time limit)
        self._k_limit = self.max_steps if self.max_episode_steps is None else min(self.max_steps,
                                                                                   self.max_episode_steps)
        self._step_out = None                      # the whole-array step's (x, x_r, u applied), else None
        #: set by run_episodes while its records compute the whole-array steps' costs themselves
        #: (``_step_all`` then returns cost None where every row's cost is surely finite)
        self._defer_cost = False
        self._bounds_all = (np.tile(self._lo, (N, 1)), np.tile(self._hi, (N, 1)))   # full-shape operands
        self._kphys = np.zeros(N, dtype=np.int64)
        self._done = np.zeros(N, dtype=bool)     # terminated or truncated: reset at the next step
        self._terminated = np.zeros(N, dtype=bool)
        self._U_app = np.zeros((N, self.n_u))
        self._masses = np.zeros((N, len(self.mass_names)))
        self._ref_groups: list = []
        self._ref_all = None                      # the one reference group, when there is one
        self._reason = [""] * N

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
            x0 = None if options is None else options.get("x0")
            if x0 is not None and np.ndim(x0) > 1:
                raise ValueError(f"options['x0'] has shape {np.shape(x0)}: one options dict sets every env's "
                                 f"x0 to one state; give a list of {N} dicts for one initial state per env")
            opts = [options] * N
        elif isinstance(options, (list, tuple)):
            opts = list(options)
            if len(opts) != N:
                raise ValueError(f"options must be one dict or {N} dicts, got {len(opts)}")
        else:
            raise ValueError(f"options must be one dict or a list of {N} dicts, got {options!r}")
        self._reset_envs(np.arange(N), seeds, opts)
        self._was_reset = True
        return self._obs.copy(), self._info_all(np.zeros(N), np.zeros((N, self.n_u)), np.zeros(N, dtype=bool))

    def _reset_envs(self, idx, seeds, opts) -> None:
        """Reset the envs ``idx``: every row's options are validated first (a rejected row
        changes no env: the single env's rule, :meth:`envs.core.TSFuzzyEnv.reset`)."""
        staged = []
        for j, i in enumerate(idx):
            try:
                staged.append(self._rt[i].stage_reset(opts[j]))
            except ValueError as exc:
                raise ValueError(f"env {i}: {exc}") from None
        for j, i in enumerate(idx):
            obs, info = self._rt[i].start(seeds[j], staged[j])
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
        self._k_max = int(self._k.max())
        self._prepare_fast(list(idx))
        self._group_references()

    def _group_references(self) -> None:
        """Envs with identical reference models (matrices, input, initial state) at the same step
        share one model (a copy of the first one's), stepped once for the group
        (:class:`_ReferenceGroup`)."""
        groups: dict[tuple, list] = {}
        self._ref_groups, self._ref_all = [], None
        if not self.layout.has_reference:
            return
        for i, rt in enumerate(self._rt):
            key = (rt.reference.signature(), self._XR[i].tobytes(), int(self._k[i]))
            groups.setdefault(key, []).append(i)
        limit = self.max_steps if self.max_episode_steps is None else min(self.max_steps, self.max_episode_steps)
        for key, members in groups.items():
            i0 = members[0]
            lead = self._rt[i0].reference.at(self._XR[i0], int(self._k[i0]))
            self._ref_groups.append(_ReferenceGroup(np.array(members), lead, limit - int(self._k[i0])))
        if len(self._ref_groups) == 1:
            self._ref_all = self._ref_groups[0]

    def _info_all(self, cost, ucmd, saturated) -> dict:
        N = self.num_envs
        info = {
            "t": self._kphys * self.physics_dt, "x": self._Xinfo.copy(), "x_r": self._XR.copy(),
            "e": self._Xinfo[:, : self.n_x] - self._XR, "u": self._U_app.copy(), "u_cmd": np.asarray(ucmd).copy(),
            "cost": np.asarray(cost, dtype=float).copy(), "delay": np.array([e.tau for e in self.envs]),
            "masses": self._masses.copy(), "termination": np.array(self._reason, dtype=object),
            "saturated": saturated,
        }
        w = [np.asarray(rt.w_last, dtype=float).reshape(-1) for rt in self._rt]
        if len({v.size for v in w}) == 1:
            info["w"] = np.array(w).reshape(N, w[0].size)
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
        return tuple(rt.render(self._XR[i]) for i, rt in enumerate(self._rt))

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


#: envs built before the memory of all N is estimated from them (:func:`_check_env_memory`)
_MEASURED_ENVS = 4


def env_bytes(e, measured: float | None) -> int:
    """Bytes one sub-env holds (an estimate, upwards): the resident growth ``measured`` per env
    while the first few were built, at least 4 x MuJoCo's model and data buffers (measured: a
    vector env of 200 cart-poles holds 0.79 MB per env, 4 x (212 + 7) kB = 0.88 MB) or 20 kB for
    an ODE plant; the vector env's own per-env arrays besides."""
    floor = 20_000
    model, data = getattr(e, "model", None), getattr(e, "data", None)
    if model is not None and hasattr(model, "nbuffer"):
        floor = 4 * (int(model.nbuffer) + int(getattr(data, "nbuffer", 0) or 0))
    own = 8 * (4 * e.n_state + 3 * e.n_x + 2 * e.n_u + e.observation_space.shape[0] + 16)
    return int(max(measured or 0, floor)) + own


def _check_env_memory(envs: list, N: int, rss0: int | None) -> None:
    """ValueError with the figure when N envs like the first ones would not fit in memory."""
    from tsfuzzy.models.resources import check_memory, fmt_bytes, resident_bytes

    from ..guards import available_memory

    k = len(envs)
    rss = resident_bytes()
    measured = None if rss is None or rss0 is None or k < 2 else max(0, rss - rss0) / (k - 1)
    per = env_bytes(envs[0], measured)
    check_memory((N - k) * per, f"{N - k} more envs x {fmt_bytes(per)} each, estimated from the first {k}",
                 f"a vector env of {N} envs", "use fewer envs (num_envs)", available_memory())


class _ReferenceGroup:
    """The envs ``members`` that share one reference model ``lead``: :meth:`next` is its next
    state, the model stepped ahead in blocks of up to :attr:`BLOCK` steps (the same ``step()``
    calls, in one tight loop; at most ``steps_left`` steps in all, the episode's rest)."""

    BLOCK = 256

    def __init__(self, members: np.ndarray, lead, steps_left: int) -> None:
        self.members, self.lead, self.left = members, lead, int(steps_left)
        self.buf = np.empty((0, lead.n))
        self.j = 0

    def next(self) -> np.ndarray:
        j = self.j
        if j == len(self.buf):
            n = max(1, min(self.BLOCK, self.left))
            buf = np.empty((n, self.lead.n))
            step = self.lead.step
            for k in range(n):
                buf[k] = step()
            self.buf, self.left, j = buf, self.left - n, 0
        self.j = j + 1
        return self.buf[j]


def _make_envs(env_id: str, N: int, per_env: list | None, kwargs: Mapping[str, Any]) -> list:
    """The N unwrapped single envs (common ``kwargs`` updated by ``per_env[i]``); the envs made
    so far are closed when one fails.  After the first :data:`_MEASURED_ENVS` the memory of
    the rest is estimated and refused with the figure if it is not available."""
    from tsfuzzy.models.resources import resident_bytes

    from .. import make_env

    envs = []
    rss0 = None
    try:
        for i in range(N):
            if i == 1:
                rss0 = resident_bytes()   # after env 0, which loads the libraries
            if i == _MEASURED_ENVS and N > i:
                _check_env_memory(envs, N, rss0)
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
