"""The vector env's physics plans (a mixin of :class:`envs.vector.env.TSFuzzyVectorEnv`).

* The MuJoCo fast path: envs without a mass schedule or a disturbance are stepped together by
  one call of MuJoCo's ``rollout`` on physics-only twins of their models (the same MJCF without
  texture and material, the env's masses and inertias), from physics states kept here
  (``mjSTATE_FULLPHYSICS``): the same ``mj_step`` sequence as the env's own fast path, so the
  states are bit-identical, without a Python call per env.
* The vectorized delay ring: one control step per physics step and a constant initial
  history; the applied input is the command of n_d steps earlier, or the history before --
  exactly the values of the env's delay line.
* ``sync``: the kept states written back into the envs' own MjData (for ``render``, ``state``).
"""
from __future__ import annotations

import copy
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout as _rollout

from ..mujoco_env import MujocoPlantEnv

__all__ = ["VectorPhysics"]

#: mjSTATE_FULLPHYSICS = [time, qpos, qvel, act, ...]
_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS
#: rollout's control specification (its default: the controls)
_CTRL_SPEC = mujoco.mjtState.mjSTATE_CTRL.value


class VectorPhysics:
    """Physics state and plans of the vector env (attributes set by :meth:`_init_physics`)."""

    #: inputs above this (in any unit) take the env's own MuJoCo path, which reports MuJoCo's
    #: bad-control warning (|ctrl| > mjMAXVAL = 1e10) and the accelerations such inputs cause
    HUGE_INPUT = 1e8

    def _init_physics(self) -> None:
        envs, N = self.envs, self.num_envs
        e0 = envs[0]
        self._mujoco = all(isinstance(e, MujocoPlantEnv) for e in envs)
        self._roller = None
        if self._mujoco:
            ph = [e.physics for e in envs]
            self._S = np.asarray(ph[0].S, dtype=float)
            self._ST_T = np.ascontiguousarray(self._S.T)
            self._nq = ph[0].nq
            self._QV = np.zeros((N, self._S.shape[1]))
            self._qpos = [p.qpos for p in ph]
            self._qvel = [p.qvel for p in ph]
            self._twin = [p.rollout_twin for p in ph]
            self._spec = _SPEC
            m0 = e0.model
            self._nst = mujoco.mj_stateSize(m0, _SPEC)
            self._ST = np.zeros((N, self._nst))       # physics states of the fast-path envs
            self._ST_spare = np.zeros((N, self._nst))  # rollout's output, swapped with _ST (n_f = 1)
            S = self._S
            select = bool(np.all(((S == 0) | (S == 1)).all(axis=1) & (np.count_nonzero(S, axis=1) == 1)))
            #: the state as columns of the physics state where S selects coordinates (the single
            #: env's own read, exact), else None (the product with S)
            self._S_cols = (1 + np.argmax(S, axis=1)).astype(np.intp) if select else None
            self._roller = _rollout.Rollout(nthread=0)  # kept: no thread pool built per call
            # its compiled call itself (what the wrapper's skip_checks=True calls, without the wrapper)
            self._roll_call = self._roller.rollout_.rollout
            self._roll_data = [mujoco.MjData(m0)]     # the one MjData rollout steps them with
            self._roll_out = None
            self._qv_slice = slice(1, 1 + m0.nq + m0.nv)
            self._insync = np.ones(N, dtype=bool)     # env i's own MjData holds its state
            self._lean_base: dict[str, Any] = {}      # MJCF text -> physics-only model
            self._lean_pool: dict[tuple, Any] = {}    # (MJCF, masses, inertias) -> its model
            self._roll_models: list = [None] * N
        self._fast = [False] * N
        self._simple = [False] * N
        self._plain = np.zeros(N, dtype=bool)
        self._sched_any = False
        self._nd = np.zeros(N, dtype=np.int64)
        self._ring_ok = np.zeros(N, dtype=bool)
        self._hist = np.zeros((N, self.n_u))
        self._ring = np.zeros((N, 1, self.n_u))
        self._any_delay = False
        self._all_simple = False
        limits = np.concatenate((self._lo, self._hi))
        self._small_limits = bool(np.all(np.abs(limits) <= self.HUGE_INPUT))

    def _prepare_fast(self, idx) -> None:
        """Per-env plans after a reset of the envs ``idx`` (module docstring)."""
        N = self.num_envs
        for i in idx:
            rt = self._rt[i]
            self._fast[i] = self._mujoco and self._twin[i] and not rt.scheduled and not rt.disturbed
            # nothing in the observation but the state (and reference), a domain like env 0's
            self._plain[i] = rt.noise.std is None and self._same_domain[i]
            nd, hist = rt.delay_steps, rt.delay_history
            self._nd[i] = nd
            ok = self.frame_skip == 1 and (nd == 0 or hist is not None)   # a constant initial history
            self._ring_ok[i] = ok
            self._hist[i] = hist if (ok and nd > 0) else 0.0
        L = int(self._nd.max()) + 1
        if self._ring.shape[1] < L:
            self._ring = np.zeros((N, L, self.n_u))
        self._any_delay = bool((self._nd > 0).any())
        self._simple = [bool(self._fast[i] and (self._nd[i] == 0 or self._ring_ok[i])) for i in range(N)]
        self._fast_list = [i for i in range(N) if self._simple[i]]
        self._slow_list = [i for i in range(N) if not self._simple[i]]
        self._fast_models = [self._roll_models[i] for i in self._fast_list] if self._roller is not None else []
        self._fast_arr = np.array(self._fast_list, dtype=np.intp)
        self._sched_any = any(rt.scheduled for rt in self._rt)
        # every env on the rollout path, nothing per env after it (the step's streamlined case)
        self._all_simple = bool(self._roller is not None and len(self._fast_list) == N and self._plain.all()
                                and not self._custom_obs and self._small_limits
                                and np.all(np.abs(self._hist) <= self.HUGE_INPUT))

    def _lean_model(self, e):
        """The physics-only twin of env ``e``'s MjModel for ``rollout``: the same MJCF without its
        texture and material (visual only; 196 kB of texture data per model would make N
        models thrash the caches), the env's current masses and inertias; envs with identical
        ones share it."""
        xml = e.plant.mjcf()
        base = self._lean_base.get(xml)
        if base is None:
            # an MJCF file resolves its assets from its folder (MjcfPlant.mjspec)
            spec = e.plant.mjspec() if hasattr(e.plant, "mjspec") else mujoco.MjSpec.from_string(xml)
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

    def _capture(self, i: int) -> None:
        """Env ``i`` (just reset) onto the rollout path: its state and its model's twin."""
        e = self.envs[i]
        mujoco.mj_getState(e.model, e.data, self._ST[i], _SPEC)
        self._insync[i] = True
        self._roll_models[i] = self._lean_model(e)

    def _rollout(self, idx, rows, Uapp, problems) -> int:
        """One physics control step of the fast-path envs ``idx[rows]`` (``rows`` None: every env,
        in order, with ``Uapp`` (N, m)) in one call of ``rollout`` on the envs' model twins and
        the states kept here.  A MuJoCo warning of a bad qpos/qvel/qacc during the call re-runs
        the step env by env on the envs' own data, for the per-env problem report in
        ``problems``; returns the number of such envs."""
        n_f = self.frame_skip
        if rows is None:                         # every env (the whole-array step, n_f > 1)
            ii, il, models, U = None, None, self._fast_models, Uapp
        elif rows is self._fast_list:            # every fast env (the common case)
            ii, il, models, U = self._fast_arr, self._fast_list, self._fast_models, Uapp[rows]
        else:
            ii = idx[rows]
            il = ii.tolist()
            models = [self._roll_models[i] for i in il]
            U = Uapp[rows]
        M = len(models)
        if n_f == 1:
            ctrl = U.reshape(M, 1, self.n_u)
        else:
            ctrl = np.repeat(U[:, None, :], n_f, axis=1)
        ctrl = np.ascontiguousarray(ctrl)
        st0 = self._ST.copy() if ii is None else self._ST[ii]
        out = self._roll_out
        if out is None or out.shape[0] < M or out.shape[1] != n_f:
            out = self._roll_out = np.empty((self.num_envs, n_f, self._nst))
        out = out[:M]
        self._roller.rollout(models, self._roll_data, st0, ctrl, nstep=n_f, state=out, skip_checks=True)
        if ii is None:
            self._ST[:] = out[:, -1, :]
            self._insync[:] = False
        else:
            self._ST[ii] = out[:, -1, :]
            self._insync[ii] = False
        # rollout reports no MuJoCo warnings; a bad qpos/qvel/qacc makes MuJoCo reset the data,
        # which shows in the time: rows whose time did not advance by n_f steps are redone on
        # the env's own data, with its problem report (huge inputs never come here: _step_idx)
        t = st0[:, 0] + self.physics_dt
        for _ in range(n_f - 1):
            t = t + self.physics_dt
        tend = out[:, -1, 0]
        if (tend == t).all():
            return 0
        return self._redo_bad(np.flatnonzero(tend != t), rows, il, st0, Uapp, problems)

    def _rollout_all(self, U: np.ndarray, problems: list) -> int:
        """:meth:`_rollout` for every env (all on the rollout path) at one physics step per
        control step, the streamlined case: rollout writes into the spare state array, which
        then becomes the kept one; the same check of the time, the same re-run of bad rows."""
        N = self.num_envs
        st0, out = self._ST, self._ST_spare
        ctrl = U if U.flags.c_contiguous else np.ascontiguousarray(U)
        # (model, data, nstep, control_spec, initial_state, initial_warmstart, control, state,
        # sensordata, chunk_size): Rollout.rollout's skip_checks=True call
        self._roll_call(self._fast_models, self._roll_data, 1, _CTRL_SPEC, st0.reshape(N, 1, self._nst), None,
                        ctrl.reshape(N, 1, self.n_u), out.reshape(N, 1, self._nst), None, None)
        self._ST, self._ST_spare = out, st0
        self._insync[:] = False
        # (rollout reports no warnings; MuJoCo resets the data of a bad qpos/qvel/qacc: _rollout)
        t = st0[:, 0] + self.physics_dt
        if (out[:, 0] == t).all():
            return 0
        return self._redo_bad(np.flatnonzero(out[:, 0] != t), None, None, st0, U, problems)

    def _redo_bad(self, bad, rows, il, st0, Uapp, problems) -> int:
        """Rows ``bad`` of a rollout call whose physics reset: the step again on the env's own
        data, for its problem report (``rows``/``il``: the call's rows and envs, None: all)."""
        n_f = self.frame_skip
        for k in bad.tolist():
            r = k if rows is None else rows[k]
            i = k if il is None else il[k]
            e = self.envs[i]
            mujoco.mj_setState(e.model, e.data, st0[k], _SPEC)
            e.data.warning.number[:] = 0
            problems[r] = self._rt[i].advance(((Uapp[r].copy(), n_f),), int(self._kphys[i]))
            mujoco.mj_getState(e.model, e.data, self._ST[i], _SPEC)
        return len(bad)

    def _read_all(self) -> np.ndarray:
        """The states (N, n_state) of every env from the kept physics states."""
        if self._S_cols is not None:
            return self._ST.take(self._S_cols, 1)
        return self._ST[:, self._qv_slice] @ self._ST_T

    def _own_step(self, j: int, i: int, u: np.ndarray, problems: list) -> None:
        """Fast-path env ``i`` (row ``j``) stepped this once on its own MjData (e.g. huge inputs)."""
        e = self.envs[i]
        if not self._insync[i]:
            mujoco.mj_setState(e.model, e.data, self._ST[i], _SPEC)
        problems[j] = self._rt[i].advance(((u.copy(), self.frame_skip),), int(self._kphys[i]))
        mujoco.mj_getState(e.model, e.data, self._ST[i], _SPEC)
        self._insync[i] = True

    def _ring_delay(self, idx, U, Uapp) -> None:
        """The delayed inputs of the ring-served envs among ``idx`` into ``Uapp`` (rows of ``idx``)."""
        nd = self._nd[idx]
        ring_rows = (nd > 0) & self._ring_ok[idx]
        if not ring_rows.any():
            return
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

    def sync(self) -> None:
        """Write the fast-path envs' physics states back into their own MjData (``mj_forward``
        after), so that ``envs[i].data`` / ``render`` / ``state`` show the current state."""
        if self._roller is None:
            return
        for i in np.flatnonzero(~self._insync).tolist():
            e = self.envs[i]
            mujoco.mj_setState(e.model, e.data, self._ST[i], _SPEC)
            mujoco.mj_forward(e.model, e.data)
            self._insync[i] = True

    def _close_physics(self) -> None:
        if self._roller is not None:
            self._roller.close()
            self._roller = None
