"""A native vector env: N episodes of one plant in lockstep, each with its own set-up.

    venv = gym.make_vec("TSFuzzy/TwoLink-v0", num_envs=64, vectorization_mode="vector_entry_point",
                        reference="eq3.54", control_dt=0.001,
                        per_env=[{"perturbation": {"scale": {"link2": s}}, "delay": tau} for s, tau in ...])
    obs, info = venv.reset(seed=0)          # env i gets seed 0 + i (or pass a list of seeds)
    obs, reward, terminated, truncated, info = venv.step(policy.batch(obs))   # (N, n_obs), (N, m)

Every env is a full single env (:class:`envs.core.TSFuzzyEnv` on its backend, built by
:func:`envs.make_env` with the common keywords updated by ``per_env[i]``), so per-env masses,
schedules, delays, disturbances, noise, references and initial states -- and their validation
-- are exactly the single env's.  What the vector env does itself, for all N envs at once in
numpy: clipping, the per-env physics call (the backend's own ``_advance`` on the delay line's
runs, i.e. one ``mj_step`` per run on the fast path), reading the states (one product with the
plant's selection matrix S for all envs), the reference models (one step per group of envs that
share a reference model and its initial state), reward, operating-domain and instability checks,
observation and ``info``.  Per env in Python there remain only the delay-line push, the
backend call and, when set, the measurement noise draw (each env's own generator, so the noise
sequences equal the single env's).

Equivalence.  For the same per-env settings, seeds and actions the physics, states and
observations are the single env's bit for bit (the same MuJoCo calls on the same inputs);
rewards agree to rounding (batched products; relative 1e-15).  :func:`run_episodes` runs
policies on it and returns per-env trajectories in the format of :func:`envs.run_episode`.

Semantics.  Gymnasium's vector API with ``AutoresetMode.NEXT_STEP`` (its default): after an env
terminated or was truncated, the next ``step`` resets it (its action is ignored; reward 0,
terminated = truncated = False) and returns its first observation.  A non-finite action row
ends that env's episode (termination "policy: action must be finite ...", the reason
:func:`envs.run_episode` records when the single env rejects it) without advancing it.
``info`` holds arrays over the envs: ``t``, ``x``, ``x_r``, ``e``, ``u``, ``u_cmd``, ``w``,
``cost``, ``delay``, ``masses`` (columns ``info_names["masses"]``) and ``termination``
(strings), with gymnasium's ``_<key>`` masks (all True).
"""
from __future__ import annotations

import math
import time
from typing import Any, Callable, Mapping, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["TSFuzzyVectorEnv", "run_episodes", "VECTOR_ENTRY_POINTS"]


class TSFuzzyVectorEnv(gym.vector.VectorEnv):
    """N single envs of ``env_id`` stepped in lockstep (module docstring).

    Parameters
    ----------
    env_id : a registered id (``envs.ENV_IDS``); the subclasses registered as vector entry
        points fix it (``gym.make_vec`` passes only keywords).
    num_envs : N >= 1.
    per_env : optional list of N dicts of env keywords, each merged over ``kwargs`` for env i.
    kwargs : env keywords common to every env (those of ``gymnasium.make``).
    """

    metadata = {"autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP, "render_modes": []}
    #: inputs above this (in any unit) take the env's own MuJoCo path, which reports MuJoCo's
    #: bad-control warning (|ctrl| > mjMAXVAL = 1e10) and the accelerations such inputs cause
    HUGE_INPUT = 1e8
    env_id: str | None = None

    def __init__(self, env_id: str | None = None, num_envs: int = 1, *,
                 per_env: Sequence[Mapping[str, Any]] | None = None, max_episode_steps: int | None = None,
                 **kwargs: Any) -> None:
        from . import make_env

        env_id = env_id or type(self).env_id
        if env_id is None:
            raise ValueError("TSFuzzyVectorEnv needs an env id")
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        N = int(num_envs)
        if per_env is not None:
            per_env = list(per_env)
            if len(per_env) != N:
                raise ValueError(f"per_env must list {N} dicts (one per env), got {len(per_env)}")
        if max_episode_steps is not None:
            raise ValueError("max_episode_steps is not supported: the episode length is t_final")
        self.env_id = env_id
        self.num_envs = N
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
        self.envs = envs
        e0 = envs[0]
        for i, e in enumerate(envs[1:], 1):
            for attr in ("n_x", "n_extra", "n_u", "physics_dt", "frame_skip", "max_steps", "_has_reference"):
                if getattr(e, attr) != getattr(e0, attr):
                    raise ValueError(f"env {i}: {attr} = {getattr(e, attr)!r} differs from env 0's "
                                     f"{getattr(e0, attr)!r}; a vector env needs one time grid and one layout")
            if type(e.plant) is not type(e0.plant) or not (np.array_equal(e._u_lo, e0._u_lo)
                                                           and np.array_equal(e._u_hi, e0._u_hi)):
                raise ValueError(f"env {i}: another plant or other actuator limits than env 0")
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
        # MuJoCo fast state read: X = [qpos, qvel] S^T for all envs at once
        from .mujoco_env import MujocoPlantEnv

        self._mujoco = all(isinstance(e, MujocoPlantEnv) for e in envs)
        if self._mujoco:
            self._S = np.asarray(e0._S, dtype=float)
            self._nq = e0._nq
            self._QV = np.zeros((N, e0._S.shape[1]))
            self._qpos = [e._qpos for e in envs]
            self._qvel = [e._qvel for e in envs]
        from .core import TSFuzzyEnv

        self._custom_obs = type(e0)._observe is not TSFuzzyEnv._observe
        self._same_domain = [bool(np.array_equal(e._dom_lo, e0._dom_lo) and np.array_equal(e._dom_hi, e0._dom_hi))
                             for e in envs]
        self._Q = np.stack([e.Q for e in envs])
        q0, r0 = envs[0].Q, envs[0].R
        self._qr_diag = None
        if all(np.array_equal(e.Q, q0) and np.array_equal(e.R, r0) for e in envs) and \
                np.array_equal(q0, np.diag(np.diag(q0))) and np.array_equal(r0, np.diag(np.diag(r0))):
            self._qr_diag = (np.diag(q0).copy(), np.diag(r0).copy())
        self._R = np.stack([e.R for e in envs])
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
        self._reason = [""] * N
        self._fast = [False] * N
        self._simple = [False] * N
        self._plain = np.zeros(N, dtype=bool)
        self._sched_any = False
        self._nd = np.zeros(N, dtype=np.int64)
        self._ring_ok = np.zeros(N, dtype=bool)
        self._hist = np.zeros((N, self.n_u))
        self._ring = np.zeros((N, 1, self.n_u))
        self._any_delay = False
        import mujoco

        from .mujoco_env import _BADCTRL, _BADQACC, _BADQPOS, _BADQVEL

        self._mj_step = mujoco.mj_step
        self._roll = None
        if self._mujoco:
            from mujoco import rollout as _rollout

            self._roll = _rollout.rollout
            self._spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            m0 = envs[0].model
            self._nst = mujoco.mj_stateSize(m0, self._spec)
            self._ST = np.zeros((N, self._nst))      # physics states of the fast-path envs
            self._roll_data = mujoco.MjData(m0)      # the one MjData rollout steps them with
            self._roll_out = None
            nq, nv = m0.nq, m0.nv
            self._qv_slice = slice(1, 1 + nq + nv)   # [time, qpos, qvel, ...] of mjSTATE_FULLPHYSICS
            self._insync = np.ones(N, dtype=bool)    # env i's own MjData holds its state
            self._lean_base: dict[str, Any] = {}     # MJCF text -> physics-only model
            self._lean_pool: dict[tuple, Any] = {}   # (MJCF, masses, inertias) -> its model
            self._roll_models: list = [None] * N
        self._bad = (_BADQPOS, _BADQVEL, _BADQACC, _BADCTRL)
        self._ctrl = [getattr(e, "_ctrl", None) for e in envs]
        self._models = [getattr(e, "model", None) for e in envs]
        self._datas = [getattr(e, "data", None) for e in envs]
        self._warns = [e._warn.number if hasattr(e, "_warn") else None for e in envs]
        self._closed = False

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
        return self._obs.copy(), self._info_all(np.arange(N), np.zeros(N), np.zeros((N, self.n_u)))

    def _reset_envs(self, idx, seeds, opts) -> None:
        for j, i in enumerate(idx):
            e = self.envs[i]
            try:
                obs, info = e.reset(seed=seeds[j], options=opts[j])
            except ValueError as exc:
                raise ValueError(f"env {i}: {exc}") from None
            self._obs[i] = obs
            if self._roll is not None:
                import mujoco

                mujoco.mj_getState(e.model, e.data, self._ST[i], self._spec)
                self._insync[i] = True
                self._roll_models[i] = self._lean_model(e)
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
        import copy

        groups: dict[tuple, list] = {}
        if not self.envs[0]._has_reference:
            self._ref_groups = []
            return
        for i, e in enumerate(self.envs):
            ref = e.reference
            key = (ref._mode, ref._Phi.tobytes(), getattr(ref, "_Psi", np.zeros(0)).tobytes(),
                   getattr(ref, "_omega", np.zeros(0)).tobytes(), id(ref.r) if ref._mode == "poly" else 0,
                   self._XR[i].tobytes(), int(self._k[i]))
            groups.setdefault(key, []).append(i)
        self._ref_groups = []
        for key, members in groups.items():
            lead = copy.deepcopy(self.envs[members[0]].reference)
            lead.x = self._XR[members[0]].copy()
            lead._k = int(self._k[members[0]])
            self._ref_groups.append((np.array(members), lead))

    # ------------------------------------------------------------------ step
    def step(self, actions):
        """Step every env (NEXT_STEP autoreset for envs whose episode ended at the last step)."""
        A = np.asarray(actions, dtype=np.float64)
        N = self.num_envs
        if A.shape != (N, self.n_u):
            raise ValueError(f"actions must have shape ({N}, {self.n_u}), got {np.shape(actions)}")
        rew = np.zeros(N)
        term = np.zeros(N, dtype=bool)
        trunc = np.zeros(N, dtype=bool)
        restart = np.flatnonzero(self._done)
        live = np.flatnonzero(~self._done)
        if restart.size:
            self._reset_envs(restart, [None] * restart.size, [None] * restart.size)
        cost = np.zeros(N)
        ucmd = np.zeros((N, self.n_u))
        if live.size:
            c, te, tr, uc = self._step_idx(live, A[live])
            cost[live], term[live], trunc[live], ucmd[live] = c, te, tr, uc
            rew[live] = -c
        self._done = term | trunc
        info = self._info_all(np.arange(N), cost, ucmd)
        return self._obs.copy(), rew, term, trunc, info

    def _prepare_fast(self, idx) -> None:
        """Per-env plans after a reset: the MuJoCo fast path (no schedule, no disturbance: one
        ``mj_step(m, d, n_f)`` inlined here) and the vectorized delay ring (one control step per
        physics step and a constant initial history: the applied input is the command of n_d
        steps earlier, or the history before; exactly the delay line's values)."""
        from .mujoco_env import MujocoPlantEnv

        for i in idx:
            e = self.envs[i]
            self._fast[i] = isinstance(e, MujocoPlantEnv) and not e._pert.sched and e._dist.mode is None
            # nothing in the observation but the state (and reference), a domain like env 0's
            self._plain[i] = e._noise.std is None and self._same_domain[i]
            dl = e.delay_line
            self._nd[i] = dl.n_delay
            ok = self.frame_skip == 1 and not callable(dl._history)
            self._ring_ok[i] = ok
            self._hist[i] = dl._initial[0][0] if (ok and dl.n_delay > 0) else 0.0
        L = int(self._nd.max()) + 1
        if self._ring.shape[1] < L:
            ring = np.zeros((self.num_envs, L, self.n_u))
            self._ring = ring
        self._any_delay = bool((self._nd > 0).any())
        self._simple = [bool(self._fast[i] and (self._nd[i] == 0 or self._ring_ok[i])) for i in range(self.num_envs)]
        self._fast_list = [i for i in range(self.num_envs) if self._simple[i]]
        self._slow_list = [i for i in range(self.num_envs) if not self._simple[i]]
        self._fast_models = [self._roll_models[i] for i in self._fast_list] if self._roll is not None else []
        self._fast_arr = np.array(self._fast_list, dtype=np.intp)
        self._sched_any = any(bool(e._pert.sched) for e in self.envs)

    def _lean_model(self, e):
        """The physics-only twin of env ``e``'s MjModel for ``rollout``: the same MJCF without its
        texture and material (visual only; 196 kB of texture data per model would make N
        models thrash the caches), the env's current masses and inertias; envs with identical
        ones share it."""
        import copy

        import mujoco

        xml = e.plant.mjcf()
        base = self._lean_base.get(xml)
        if base is None:
            spec = mujoco.MjSpec.from_string(xml)
            for g in spec.geoms:
                g.material = ""
            for mat in list(spec.materials):
                spec.delete(mat)
            for tex in list(spec.textures):
                spec.delete(tex)
            base = spec.compile()
            base.opt.timestep = e.model.opt.timestep
            for name in ("body_mass", "body_inertia", "dof_damping", "dof_armature", "jnt_range", "actuator_gear"):
                if getattr(base, name).shape != getattr(e.model, name).shape:
                    raise RuntimeError(f"the physics-only model of {e.plant.name} differs in {name}")
            self._lean_base[xml] = base
        key = (xml, e.model.body_mass.tobytes(), e.model.body_inertia.tobytes())
        m = self._lean_pool.get(key)
        if m is None:
            if len(self._lean_pool) > 4 * self.num_envs:
                self._lean_pool.clear()
            m = copy.copy(base)
            m.body_mass[:] = e.model.body_mass
            m.body_inertia[:] = e.model.body_inertia
            self._lean_pool[key] = m
        return m

    def _rollout(self, idx, rows, Uapp, problems) -> None:
        """One physics control step of the fast-path envs ``idx[rows]`` in one call of MuJoCo's
        ``rollout`` (the same ``mj_step`` sequence as the env's fast path, on the envs' own
        models and their states kept here: bit-identical, without a Python call per env).
        A MuJoCo warning of a bad qpos/qvel/qacc/ctrl during the call re-runs the step env by
        env on the envs' own data, for the per-env problem report."""
        import mujoco

        n_f = self.frame_skip
        if rows is self._fast_list:              # every fast env (the common case)
            ii, il, models = self._fast_arr, self._fast_list, self._fast_models
        else:
            ii = idx[rows]
            il = ii.tolist()
            models = [self._roll_models[i] for i in il]
        ctrl = np.repeat(Uapp[rows][:, None, :], n_f, axis=1)
        d = self._roll_data
        st0 = self._ST[ii]
        out = self._roll_out
        if out is None or out.shape[0] < len(il):
            out = self._roll_out = np.empty((self.num_envs, n_f, self._nst))
        out = out[: len(il)]
        self._roll(models, d, st0, ctrl, nstep=n_f, state=out, skip_checks=True)
        self._ST[ii] = out[:, -1, :]
        self._insync[ii] = False
        # rollout reports no MuJoCo warnings; a bad qpos/qvel/qacc makes MuJoCo reset the data,
        # which shows in the time: rows whose time did not advance by n_f steps are redone on
        # the env's own data, with its problem report (huge inputs never come here: _step_idx)
        t = st0[:, 0].copy()
        h = self.physics_dt
        for _ in range(n_f):
            t = t + h
        bad = np.flatnonzero(out[:, -1, 0] != t)
        for k in bad.tolist():
            r, i = rows[k], il[k]
            e = self.envs[i]
            mujoco.mj_setState(e.model, e.data, st0[k], self._spec)
            e.data.warning.number[:] = 0
            problems[r] = e._advance(((Uapp[r].copy(), n_f),), int(self._kphys[i]))
            mujoco.mj_getState(e.model, e.data, self._ST[i], self._spec)

    def sync(self) -> None:
        """Write the fast-path envs' physics states back into their own MjData (``mj_forward``
        after), so that ``envs[i].data`` / ``render`` / ``state`` show the current state."""
        if self._roll is None:
            return
        import mujoco

        for i in np.flatnonzero(~self._insync).tolist():
            e = self.envs[i]
            mujoco.mj_setState(e.model, e.data, self._ST[i], self._spec)
            mujoco.mj_forward(e.model, e.data)
            self._insync[i] = True

    def _step_idx(self, idx: np.ndarray, A: np.ndarray):
        """Advance the envs ``idx`` by one control step with actions ``A`` (len(idx), m); updates
        the state arrays; returns (cost, terminated, truncated, u_cmd) for those envs.  The same
        operations as :meth:`envs.core.TSFuzzyEnv.step`, batched where they do not depend on the env."""
        envs = self.envs
        n, n_f, h = self.n_x, self.frame_skip, self.physics_dt
        M = len(idx)
        finite = np.isfinite(A).all(axis=1)
        all_finite = bool(finite.all())
        U = np.minimum(np.maximum(A, self._lo), self._hi)
        Uapp = U.copy()
        problems: list = [None] * M
        multi: dict[int, list] = {}          # rows whose input over the step has several runs
        il = idx.tolist()
        # ---- delays: the ring for the envs it serves (vectorized), the delay line for the others
        ring_rows = None
        if self._any_delay:
            nd = self._nd[idx]
            ring_rows = (nd > 0) & self._ring_ok[idx]
            if ring_rows.any():
                L = self._ring.shape[1]
                k = self._kphys[idx]
                r_idx = idx[ring_rows]
                kr = k[ring_rows]
                self._ring[r_idx, kr % L] = U[ring_rows]
                back = kr - nd[ring_rows]
                vals = self._ring[r_idx, back % L]
                early = back < 0
                if early.any():
                    vals[early] = self._hist[r_idx[early]]
                Uapp[ring_rows] = vals
        simple = self._simple
        if M == self.num_envs and all_finite:    # every env: the plans cached at reset
            fast_rows, slow_rows = self._fast_list, self._slow_list
        else:
            fast_rows = [j for j, i in enumerate(il) if simple[i] and (all_finite or finite[j])]
            slow_rows = [j for j, i in enumerate(il) if not simple[i] and (all_finite or finite[j])]
        if fast_rows:
            big = np.abs(Uapp[fast_rows]).max(axis=1) > self.HUGE_INPUT if Uapp.size else None
            if big is not None and big.any():   # (MuJoCo may zero such inputs: the env's own path)
                slow_rows = sorted(slow_rows + [j for j, b in zip(fast_rows, big) if b])
                fast_rows = [j for j, b in zip(fast_rows, big) if not b]
        if fast_rows:
            self._rollout(idx, fast_rows, Uapp, problems)
        for j in slow_rows:
            i = il[j]
            e = envs[i]
            if simple[i]:                        # a fast-path env this step on its own data
                import mujoco

                if not self._insync[i]:
                    mujoco.mj_setState(e.model, e.data, self._ST[i], self._spec)
                problems[j] = e._advance(((Uapp[j].copy(), n_f),), int(self._kphys[i]))
                mujoco.mj_getState(e.model, e.data, self._ST[i], self._spec)
                self._insync[i] = True
            elif self._nd[i] == 0 or self._ring_ok[i]:
                problems[j] = e._advance(((Uapp[j].copy(), n_f),), int(self._kphys[i]))
            else:
                runs = e.delay_line.push(U[j].copy(), n_f)   # the line keeps the array
                Uapp[j] = runs[-1][0]
                if len(runs) > 1:
                    multi[j] = [(v.copy(), c) for v, c in runs]
                problems[j] = e._advance(runs, int(self._kphys[i]))
        adv = idx[finite]
        # ---- states (the last finite one where the backend reported a problem)
        if self._mujoco:
            QV, nq = self._QV, self._nq
            if fast_rows:
                fi = idx[fast_rows]
                QV[fi] = self._ST[fi, self._qv_slice]
            for j in slow_rows:
                i = il[j]
                QV[i, :nq] = self._qpos[i]
                QV[i, nq:] = self._qvel[i]
            Xn = QV[idx] @ self._S.T
        else:
            Xn = self._X[idx].copy()
            for j, i in enumerate(il):
                if finite[j]:
                    Xn[j] = envs[i]._read_state()
        any_problem = any(p is not None for p in problems)
        if any_problem or not all_finite:
            for j, p in enumerate(problems):
                if p is not None or not finite[j]:
                    Xn[j] = self._X[idx[j]]
        self._kphys[adv] += n_f
        self._k[adv] += 1
        # ---- references: one step per group of envs sharing a reference model
        if self._ref_groups:
            stepped = np.zeros(self.num_envs, dtype=bool)
            stepped[adv] = True
            for members, lead in self._ref_groups:
                sel = stepped[members]
                if sel.any():                # (members not stepped have ended their episode)
                    self._XR[members[sel]] = lead.step()
        XR = self._XR[idx]
        # ---- cost: right-endpoint rule for e, exact for the piecewise-constant applied input
        E = Xn[:, :n] - XR
        with np.errstate(over="ignore", invalid="ignore"):
            if self._qr_diag is not None:        # one diagonal Q and R for every env
                qd, rd = self._qr_diag
                cost = ((E * E) @ qd) * self.control_dt
                cost += (h * n_f) * ((Uapp * Uapp) @ rd)
            else:
                cost = np.einsum("ni,nij,nj->n", E, self._Q[idx], E) * self.control_dt
                cost += (h * n_f) * np.einsum("ni,nij,nj->n", Uapp, self._R[idx], Uapp)
            for j, runs in multi.items():
                R = self._R[idx[j]]
                c = float(E[j] @ self._Q[idx[j]] @ E[j]) * self.control_dt
                for v, cnt in runs:
                    c += h * cnt * float(v @ R @ v)
                cost[j] = c
        # ---- termination, observation (per env in Python only where something is off)
        lo, hi = envs[0]._dom_lo, envs[0]._dom_hi
        inside = np.all((Xn[:, :n] >= lo) & (Xn[:, :n] <= hi), axis=1) & np.all(np.isfinite(Xn), axis=1)
        if self._custom_obs:                 # the env defines its own observation
            obs_rows = np.empty((M, self._n_obs))
            for j, i in enumerate(il):
                e = envs[i]
                e._xr = XR[j]
                obs_rows[j] = e._observe(Xn[j]) if (finite[j] and problems[j] is None) else self._obs[i]
        else:
            obs_rows = np.concatenate((Xn, XR), axis=1) if envs[0]._has_reference else Xn.copy()
        plain = inside & np.isfinite(cost) & self._plain[idx]
        if not all_finite:
            plain &= finite
        if any_problem:
            plain &= np.array([p is None for p in problems])
        term = np.zeros(M, dtype=bool)
        if plain.all():
            self._X[idx] = Xn
        else:
            for j in np.flatnonzero(~plain).tolist():
                i = il[j]
                e = envs[i]
                if not finite[j]:
                    self._reason[i] = f"policy: action must be finite (NaN and +-inf are rejected), got {A[j]!r}"
                    term[j] = True
                    obs_rows[j] = self._obs[i]
                    cost[j] = 0.0
                    continue
                p = problems[j]
                x = Xn[j]
                if p is not None:
                    reason = f"instability: {p}"
                elif inside[j] and self._same_domain[i]:
                    reason = ""
                else:
                    reason = e._domain_reason(x)
                if not reason and not math.isfinite(cost[j]):
                    reason = f"instability: the cost overflows (|x|_inf = {np.abs(x).max():.6g})"
                if p is None and e._noise.std is not None and not self._custom_obs:
                    obs_rows[j, : self.n_state] = e._noise.apply(x, e.np_random)
                if p is None and not reason and not np.all(np.isfinite(obs_rows[j])):
                    reason = "instability: non-finite observation (measurement noise overflows)"
                if reason:
                    term[j] = True
                    if p is not None or not np.all(np.isfinite(obs_rows[j])):
                        obs_rows[j] = self._obs[i]
                self._reason[i] = reason
            keep = plain | ~term
            self._X[idx[keep]] = Xn[keep]
        if self._sched_any:
            for j, i in enumerate(il):
                e = envs[i]
                if e._pert.sched:
                    self._masses[i] = [e._current[b] for b in self.mass_names]
        self._Xinfo[idx] = Xn
        self._obs[idx] = obs_rows
        self._U_app[idx] = Uapp
        self._terminated[idx] = term
        trunc = (~term) & (self._k[idx] >= self.max_steps)
        return cost, term, trunc, U

    def _info_all(self, idx, cost, ucmd) -> dict:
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

    def close(self, **kwargs):
        if not self._closed:
            for e in self.envs:
                e.close()
            self._closed = True


def _make_entry(env_id: str) -> type:
    name = env_id.split("/")[-1].replace("-", "_") + "VectorEnv"
    return type(name, (TSFuzzyVectorEnv,), {"env_id": env_id, "__doc__": f"{env_id} as a native vector env."})


def _entries() -> dict[str, str]:
    from . import ENV_IDS

    out = {}
    for env_id in ENV_IDS:
        cls = _make_entry(env_id)
        globals()[cls.__name__] = cls
        out[env_id] = f"envs.vector:{cls.__name__}"
    return out


#: registered id -> vector entry point (``gym.make_vec(..., vectorization_mode="vector_entry_point")``)
VECTOR_ENTRY_POINTS = _entries()


# ---------------------------------------------------------------------- episodes
def _batch_policy(policies: list):
    """One callable (M, n_obs) -> (M, m) for the rows, if every policy is the same batched PDC law."""
    p0 = policies[0]
    batch = getattr(p0, "batch", None)
    if batch is None or any(getattr(p, "estimate", None) is not None for p in policies):
        return None
    same = getattr(p0, "same_law", None)
    if same is None or not all(p is p0 or same(p) for p in policies[1:]):
        return None
    return batch


def run_episodes(env_id_or_venv, env_kwargs: Sequence[Mapping[str, Any]] | None, source_or_policies: Any, *,
                 seeds: Sequence[int | None] | None = None, max_steps: int | None = None, batch: bool = True):
    """Run one episode per env in lockstep; return (sub-envs, trajectories) with each trajectory
    in the format of :func:`envs.run_episode` (same keys; ``wall_s`` is the batch's wall time
    divided by N).

    ``env_id_or_venv``: an id (then ``env_kwargs`` lists the N envs' keywords) or a
    :class:`TSFuzzyVectorEnv`.  ``source_or_policies``: a source (``policy_for(env)`` per env),
    one callable for all, or N callables.  If every env's policy is the same PDC law with a
    ``batch`` method it is called once per step for all live envs; otherwise each policy is
    called per row (stateful policies: ``reset()`` at the start, as in ``run_episode``;
    ``batch=False`` forces the per-row calls: then every trajectory is the single env's bit for
    bit, not only to rounding).  A
    policy raising ValueError or returning a non-finite action ends that env's episode with
    termination "policy: <message>".
    """
    t0 = time.perf_counter()
    if isinstance(env_id_or_venv, TSFuzzyVectorEnv):
        venv = env_id_or_venv
    else:
        kws = list(env_kwargs or [])
        if not kws:
            raise ValueError("run_episodes needs at least one env's keywords")
        venv = TSFuzzyVectorEnv(env_id_or_venv, len(kws), per_env=kws)
    N = venv.num_envs
    envs = venv.envs
    if hasattr(source_or_policies, "policy_for"):
        policies = [source_or_policies.policy_for(e)[0] for e in envs]
    elif callable(source_or_policies):
        policies = [source_or_policies] * N
    else:
        policies = list(source_or_policies)
        if len(policies) != N:
            raise ValueError(f"give one policy or {N}, got {len(policies)}")
    obs, info = venv.reset(seed=list(seeds) if seeds is not None else None)
    seen = set()
    for p in policies:
        if id(p) not in seen and callable(getattr(p, "reset", None)):
            p.reset()
        seen.add(id(p))
    batch = _batch_policy(policies) if batch else None
    T = venv.max_steps if max_steps is None else min(int(max_steps), venv.max_steps)
    ns, nx, nu = venv.n_state, venv.n_x, venv.n_u
    nb = len(venv.mass_names)
    nw = info["w"].shape[1] if "w" in info else 0
    # time-major records: one contiguous block per step
    Tt = np.empty((T + 1, N))
    X = np.empty((T + 1, N, ns))
    XR = np.empty((T + 1, N, nx))
    U = np.empty((T + 1, N, nu))
    UC = np.empty((T + 1, N, nu))
    UR = np.empty((T + 1, N, nu))
    W = np.zeros((T + 1, N, nw))
    RW = np.zeros((T + 1, N))
    Mrec = np.empty((T + 1, N, nb))
    Tt[0], X[0], XR[0], U[0], UC[0], UR[0] = info["t"], info["x"], info["x_r"], info["u"], 0.0, 0.0
    if nw:
        W[0] = info["w"]
    Mrec[0] = info["masses"]
    steps = np.zeros(N, dtype=np.int64)
    term_reason = [""] * N
    active = np.ones(N, dtype=bool)
    sched = [i for i, e in enumerate(envs) if e._pert.sched]
    dist = [i for i, e in enumerate(envs) if e._dist.mode is not None]
    k = 0
    while k < T:
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        O = venv._obs[idx]
        A = None
        fail: dict[int, str] = {}
        if batch is not None:
            try:
                A = np.asarray(batch(O), dtype=float).reshape(idx.size, nu)
            except ValueError:
                A = None                     # find the failing rows with the per-row calls
        if A is None:
            A = np.empty((idx.size, nu))
            for j, i in enumerate(idx.tolist()):
                try:
                    A[j] = np.asarray(policies[i](O[j]), dtype=float).reshape(nu)
                except ValueError as exc:
                    fail[j] = f"policy: {' '.join(str(exc).split())}"
                    A[j] = 0.0
        if fail:
            for j, msg in fail.items():
                i = int(idx[j])
                term_reason[i] = msg
                active[i] = False
            keep = np.array([j not in fail for j in range(idx.size)])
            idx, A = idx[keep], A[keep]
            if idx.size == 0:
                continue
        nonfinite = ~np.isfinite(A).all(axis=1)
        cost, te, tr, uc = venv._step_idx(idx, A)
        kk = k + 1
        if nonfinite.any():
            stepped = ~nonfinite
            si, ucs, As, cs = idx[stepped], uc[stepped], A[stepped], cost[stepped]
        else:
            si, ucs, As, cs = idx, uc, A, cost
        if si.size == N:                     # every env stepped: whole blocks
            Tt[kk] = venv._kphys * venv.physics_dt
            X[kk], XR[kk], U[kk], UC[kk], UR[kk], RW[kk] = venv._Xinfo, venv._XR, venv._U_app, ucs, As, -cs
        else:
            Tt[kk, si] = venv._kphys[si] * venv.physics_dt
            X[kk, si] = venv._Xinfo[si]
            XR[kk, si] = venv._XR[si]
            U[kk, si] = venv._U_app[si]
            UC[kk, si] = ucs
            UR[kk, si] = As
            RW[kk, si] = -cs
        Mrec[kk] = Mrec[kk - 1]
        for i in sched:
            Mrec[kk, i] = venv._masses[i]
        if nw:
            W[kk] = W[kk - 1]
            for i in dist:
                W[kk, i] = envs[i]._w_last
        steps[si] = kk
        done = nonfinite | te | tr
        if done.any():
            for i in idx[done].tolist():
                term_reason[i] = venv._reason[i]
                active[i] = False
        k += 1
    venv.sync()
    wall = (time.perf_counter() - t0) / N
    trajs = []
    for i in range(N):
        n1 = int(steps[i]) + 1
        uc_i, ur_i = UC[:n1, i], UR[:n1, i]
        sat = np.zeros(n1, dtype=bool)
        sat[1:] = np.any(uc_i[1:] != ur_i[1:], axis=1)
        trajs.append({"t": Tt[:n1, i].copy(), "x": X[:n1, i].copy(), "x_r": XR[:n1, i].copy(),
                      "u": U[:n1, i].copy(), "u_cmd": uc_i.copy(), "u_raw": ur_i.copy(), "w": W[:n1, i].copy(),
                      "reward": RW[:n1, i].copy(), "masses": Mrec[:n1, i].copy(), "mass_names": venv.mass_names,
                      "saturated": sat, "termination": term_reason[i], "steps": n1 - 1, "max_steps": T,
                      "wall_s": wall})
    return envs, trajs


# ---------------------------------------------------------------------- sweeps
def run_tasks_vector(tasks: Sequence[Any], initargs: tuple, progress: bool = True, *, batch_size: int = 64,
                     log=None) -> list[dict[str, Any]]:
    """The sweep's tasks (:mod:`envs.sweep`, ``backend="vector"``) in lockstep batches of up to
    ``batch_size`` episodes of one source and one time grid, in this process.  Policies are called
    per row, so every episode is the single env's bit for bit and results.csv is byte-identical
    to the local backend's.  A task whose env or policy cannot be built is a failed result."""
    import sys

    from models.io import to_jsonable

    from .grid import apply_field
    from .testbed import measure

    env_id, sources, base_kw, axes, plant, transient, converge_tol = initargs
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="episodes (vector)", unit="ep", file=sys.stderr, dynamic_ncols=True)
    groups: dict[tuple, list] = {}
    kws = {}
    for tk in tasks:
        kw = base_kw
        for (name, _), v in zip(axes, tk.point):
            kw = apply_field(kw, name, v, plant)
        kws[tk.index] = kw
        key = (tk.source, repr(kw.get("t_final")), repr(kw.get("control_dt")), repr(kw.get("physics_dt")))
        groups.setdefault(key, []).append(tk)
    results = []
    try:
        for (si, *_), tks in groups.items():
            src = sources[si]
            for c in range(0, len(tks), int(batch_size)):
                chunk = tks[c: c + int(batch_size)]
                try:
                    venv = TSFuzzyVectorEnv(env_id, len(chunk), per_env=[kws[t.index] for t in chunk])
                except ValueError as exc:
                    for t in chunk:
                        results.append({"index": t.index, "source": t.source, "point": t.point, "seed": t.seed,
                                        "failed": f"ValueError: {exc}"})
                    continue
                try:
                    pols = [src.policy_for(e)[0] for e in venv.envs]
                    subs, trajs = run_episodes(venv, None, pols, seeds=[t.seed for t in chunk], batch=False)
                    for t, env, tr in zip(chunk, subs, trajs):
                        met = measure(tr, env, src, transient=transient, converge_tol=converge_tol)
                        results.append({"index": t.index, "source": t.source, "point": t.point, "seed": t.seed,
                                        "metrics": to_jsonable(met), "wall_s": tr["wall_s"]})
                finally:
                    venv.close()
                if bar is not None:
                    bar.update(len(chunk))
    finally:
        if bar is not None:
            bar.close()
    results.sort(key=lambda r: r["index"])
    return results
