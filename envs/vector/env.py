"""The vector env class (see the package docstring, :mod:`envs.vector`)."""
from __future__ import annotations

import copy
import math
from typing import Any, Mapping, Sequence

import gymnasium as gym
import numpy as np

from ..core import TSFuzzyEnv
from .physics import VectorPhysics

__all__ = ["TSFuzzyVectorEnv"]


class TSFuzzyVectorEnv(VectorPhysics, gym.vector.VectorEnv):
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
        from .. import make_env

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
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or not isinstance(
                max_episode_steps, (int, np.integer)) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be a positive integer or None, got {max_episode_steps!r}")
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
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
        try:
            self._check_layout()
        except ValueError:
            for e in envs:
                e.close()
            raise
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
        self._custom_obs = type(e0)._observe is not TSFuzzyEnv._observe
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
        self._init_physics()
        self._closed = False

    def _check_layout(self) -> None:
        """One time grid, one observation/action layout, one plant type and actuator limits."""
        e0 = self.envs[0]
        for i, e in enumerate(self.envs[1:], 1):
            for attr in ("n_x", "n_extra", "n_u", "physics_dt", "frame_skip", "max_steps", "_has_reference",
                         "render_mode"):
                if getattr(e, attr) != getattr(e0, attr):
                    raise ValueError(f"env {i}: {attr} = {getattr(e, attr)!r} differs from env 0's "
                                     f"{getattr(e0, attr)!r}; a vector env needs one time grid and one layout")
            if type(e.plant) is not type(e0.plant) or not (np.array_equal(e._u_lo, e0._u_lo)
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
        info = self._info_all(cost, ucmd)
        return self._obs.copy(), rew, term, trunc, info

    def _truncated(self, idx, term) -> np.ndarray:
        k = self._k if idx is None else self._k[idx]
        trunc = (~term) & (k >= self.max_steps)
        if self.max_episode_steps is not None:        # gymnasium's TimeLimit over the env
            trunc |= k >= self.max_episode_steps
        return trunc

    def _step_idx(self, idx: np.ndarray, A: np.ndarray, finite: bool | None = None):
        """Advance the envs ``idx`` by one control step with actions ``A`` (len(idx), m); updates
        the state arrays; returns (cost, terminated, truncated, u_cmd) for those envs.  The same
        operations as :meth:`envs.core.TSFuzzyEnv.step`, batched where they do not depend on the env.
        ``finite``: whether every action is finite, if the caller knows."""
        if self._all_simple and len(idx) == self.num_envs and (np.isfinite(A).all() if finite is None else finite):
            return self._step_all(A)
        return self._step_general(idx, A)

    def _cost(self, E, Uapp, idx):
        """e'Qe dt + u'R u h n_f per row: right-endpoint rule for e, the applied input held."""
        h = self.physics_dt * self.frame_skip
        if self._qr_diag is not None:            # one diagonal Q and R for every env
            qd, rd = self._qr_diag
            cost = ((E * E) @ qd) * self.control_dt
            cost += h * ((Uapp * Uapp) @ rd)
            return cost
        Q = self._Q if idx is None else self._Q[idx]
        R = self._R if idx is None else self._R[idx]
        cost = np.einsum("ni,nij,nj->n", E, Q, E) * self.control_dt
        cost += h * np.einsum("ni,nij,nj->n", Uapp, R, Uapp)
        return cost

    def _step_all(self, A: np.ndarray):
        """:meth:`_step_idx` for every env when all are on the rollout path with plain
        observations (``_all_simple``) and every action is finite: whole-array operations, no
        per-env Python; rows that leave the domain or whose physics reported a problem go to
        :meth:`_finish` like the general path's."""
        N, n = self.num_envs, self.n_x
        U = np.maximum(A, self._lo)
        np.minimum(U, self._hi, out=U)
        if self._any_delay:
            Uapp = U.copy()
            self._ring_delay(self._all_idx, U, Uapp)
        else:
            Uapp = U
        problems = [None] * N
        nbad = self._rollout(None, None, Uapp, problems)
        Xn = self._ST[:, self._qv_slice] @ self._ST_T
        if nbad:
            for j, p in enumerate(problems):
                if p is not None:
                    Xn[j] = self._X[j]
        self._kphys += self.frame_skip
        self._k += 1
        if self._ref_all is not None:
            self._XR[:] = self._ref_all.step()
        elif self._ref_groups:
            for members, lead in self._ref_groups:
                self._XR[members] = lead.step()
        XR = self._XR
        with np.errstate(over="ignore", invalid="ignore"):
            E = Xn[:, :n] - XR
            cost = self._cost(E, Uapp, None)
        lo, hi = self._dom
        Xs = Xn[:, :n]
        ok = (not nbad and bool((Xs >= lo).all()) and bool((Xs <= hi).all()) and bool(np.isfinite(cost).all())
              and (self.n_extra == 0 or bool(np.isfinite(Xn[:, n:]).all())))
        if not ok:
            obs_rows = np.concatenate((Xn, XR), axis=1) if self.envs[0]._has_reference else Xn.copy()
            term = self._finish(self._all_idx, A, Xn, obs_rows, cost, np.ones(N, dtype=bool), problems)
            self._obs[:] = obs_rows
        else:
            term = self._no_term
            self._X[:] = Xn
            ns = self.n_state
            self._obs[:, :ns] = Xn
            if self._obs.shape[1] > ns:
                self._obs[:, ns:] = XR
        self._Xinfo[:] = Xn
        self._U_app[:] = Uapp
        self._terminated[:] = term
        if ok:                                   # nothing terminated
            trunc = self._k >= self.max_steps
            if self.max_episode_steps is not None:
                trunc |= self._k >= self.max_episode_steps
        else:
            trunc = self._truncated(None, term)
        return cost, term.copy(), trunc, U

    def _step_general(self, idx: np.ndarray, A: np.ndarray):
        """:meth:`_step_idx` for any rows: per-env paths where an env needs them."""
        envs = self.envs
        n_f = self.frame_skip
        M = len(idx)
        finite = np.isfinite(A).all(axis=1)
        all_finite = bool(finite.all())
        U = np.minimum(np.maximum(A, self._lo), self._hi)
        Uapp = U.copy()
        problems: list = [None] * M
        multi: dict[int, list] = {}          # rows whose input over the step has several runs
        il = idx.tolist()
        # ---- delays: the ring for the envs it serves (vectorized), the delay line for the others
        if self._any_delay:
            self._ring_delay(idx, U, Uapp)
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
                self._own_step(j, i, Uapp[j], problems)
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
        with np.errstate(over="ignore", invalid="ignore"):
            cost = self._cost(Xn[:, : self.n_x] - XR, Uapp, idx)
            h = self.physics_dt
            for j, runs in multi.items():        # the applied input changed within the step
                R = self._R[idx[j]]
                E = Xn[j, : self.n_x] - XR[j]
                c = float(E @ self._Q[idx[j]] @ E) * self.control_dt
                for v, cnt in runs:
                    c += h * cnt * float(v @ R @ v)
                cost[j] = c
        # ---- observation (the env's own where it defines one), termination
        if self._custom_obs:
            obs_rows = np.empty((M, self._n_obs))
            for j, i in enumerate(il):
                e = envs[i]
                e._xr = XR[j]
                obs_rows[j] = e._observe(Xn[j]) if (finite[j] and problems[j] is None) else self._obs[i]
        else:
            obs_rows = np.concatenate((Xn, XR), axis=1) if envs[0]._has_reference else Xn.copy()
        term = self._finish(idx, A, Xn, obs_rows, cost, finite, problems)
        if self._sched_any:
            for i in il:
                e = envs[i]
                if e._pert.sched:
                    self._masses[i] = [e._current[b] for b in self.mass_names]
        self._Xinfo[idx] = Xn
        self._obs[idx] = obs_rows
        self._U_app[idx] = Uapp
        self._terminated[idx] = term
        return cost, term, self._truncated(idx, term), U

    def _finish(self, idx, A, Xn, obs_rows, cost, finite, problems) -> np.ndarray:
        """Termination of the rows ``idx``: the single env's reasons (non-finite action, physics
        problem, domain, cost overflow, noisy observation overflow), measurement noise drawn
        from each env's own generator, the kept state updated; returns terminated (len(idx),)."""
        envs, n = self.envs, self.n_x
        lo, hi = self._dom
        inside = np.all((Xn[:, :n] >= lo) & (Xn[:, :n] <= hi), axis=1) & np.all(np.isfinite(Xn), axis=1)
        plain = inside & np.isfinite(cost) & self._plain[idx] & finite
        plain &= np.array([p is None for p in problems], dtype=bool)
        term = np.zeros(len(idx), dtype=bool)
        if plain.all():
            self._X[idx] = Xn
            return term
        il = idx.tolist()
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
        return term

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
