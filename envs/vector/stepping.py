"""The vector env's step (a mixin of :class:`envs.vector.env.TSFuzzyVectorEnv`; package
docstring of :mod:`envs.vector`): the whole-array step when every env is on the rollout path
(``_step_all``), the general step in named parts otherwise (``_step_general``) and the
termination checks (``_finish``).  The cost, the domain and the termination reasons are the
single env's own (:mod:`envs.judgement`): a row is judged bit for bit as its single env."""
from __future__ import annotations

import math

import numpy as np

from ..judgement import NOISE_OVERFLOW, end_reason

__all__ = ["VectorStepping"]


class VectorStepping:
    """Step methods of :class:`envs.vector.env.TSFuzzyVectorEnv` (they use its state arrays and
    the physics of :class:`envs.vector.physics.VectorPhysics`)."""

    def step(self, actions):
        """Step every env (NEXT_STEP autoreset for envs whose episode ended at the last step)."""
        if not self._was_reset:
            raise RuntimeError("step() called before reset(); call reset() first")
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
        sat = np.zeros(N, dtype=bool)
        if live.size:
            c, te, tr, uc = self._step_idx(live, A[live])
            cost[live], term[live], trunc[live], ucmd[live] = c, te, tr, uc
            rew[live] = -c
            AL = A[live]          # the single env's info["saturated"]: a finite action clipped to the limits
            sat[live] = np.any(uc != AL, axis=1) & np.isfinite(AL).all(axis=1)
        self._done = term | trunc
        info = self._info_all(cost, ucmd, sat)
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
        self._step_out = None
        if self._all_simple and len(idx) == self.num_envs and (np.isfinite(A).all() if finite is None else finite):
            return self._step_all(A)
        try:
            return self._step_general(idx, A)
        finally:
            self._k_max = int(self._k.max())

    def _cost(self, E, Uapp, idx):
        """The rows' :class:`~envs.judgement.StageCost` (the applied input held ``frame_skip``
        physics steps): one call for all when the envs share one cost, else row by row."""
        n_f = self.frame_skip
        if self._same_cost:
            return self.layout.cost.rows(E, Uapp, n_f)
        il = range(len(E)) if idx is None else idx.tolist()
        return np.array([self.envs[i].layout.cost.one(E[j].tolist(), ((Uapp[j], n_f),)) for j, i in enumerate(il)])

    def _step_all(self, A: np.ndarray):
        """:meth:`_step_idx` for every env when all are on the rollout path with plain
        observations (``_all_simple``) and every action is finite: whole-array operations on the
        arrays kept between steps, no per-env Python; rows that leave the domain or whose
        physics reported a problem go to :meth:`_finish` like the general path's."""
        N = self.num_envs
        lo, hi = self._bounds_all
        U = np.maximum(A, lo)
        np.minimum(U, hi, out=U)
        if self._any_delay:
            Uapp = U.copy()
            self._ring_delay(self._all_idx, U, Uapp)
        else:
            Uapp = U
        problems = [None] * N
        nbad = self._rollout_all(Uapp, problems) if self.frame_skip == 1 else self._rollout(None, None, Uapp, problems)
        Xn = self._read_all()
        if nbad:
            for j, p in enumerate(problems):
                if p is not None:
                    Xn[j] = self._X[j]
        self._kphys += self.frame_skip
        self._k += 1
        self._k_max += 1
        XR = self._XR
        if self._ref_all is not None:
            xr = self._ref_all.next()            # (a row of the group's block, never written again)
            XR[...] = xr
        else:
            for g in self._ref_groups:
                XR[g.members] = g.next()
            xr = None
        domain = self.layout.domain
        ok = not nbad and domain.all_inside(Xn)
        if ok and self._defer_cost and self._cost_surely_finite(Xn, XR if xr is None else xr, Uapp):
            cost = None          # run_episodes' records compute it with the run of steps (bit for bit)
        else:
            with np.errstate(over="ignore", invalid="ignore"):
                E = np.subtract(Xn if self.n_extra == 0 else Xn[:, : self.n_x], XR)
                cost = self._cost(E, Uapp, None)
            ok = ok and math.isfinite(np.add.reduce(cost, axis=None))
        if not ok:   # (all_inside is exact when True; the rows decide otherwise)
            obs_rows = np.concatenate((Xn, XR), axis=1) if self.layout.has_reference else Xn.copy()
            term = self._finish(self._all_idx, A, Xn, obs_rows, cost, np.ones(N, dtype=bool), problems)
            self._obs[:] = obs_rows
            ok = not term.any()
        else:
            term = self._no_term
            self._X[:] = Xn
            self._obs_x[:] = Xn
            if self._obs_r is not None:
                self._obs_r[:] = XR
            # the step's own arrays, for run_episodes' records (fresh: nothing writes them again)
            self._step_out = (Xn, XR.copy() if xr is None else xr, Uapp if Uapp is U else Uapp.copy())
        self._Xinfo[:] = Xn
        self._U_app[:] = Uapp
        if ok:                                   # nothing terminated
            self._terminated[:] = False
            if self._k_max < self._k_limit:      # no env at its horizon: the shared all-False array
                trunc = self._no_term
            else:
                trunc = self._k >= self.max_steps
                if self.max_episode_steps is not None:
                    trunc |= self._k >= self.max_episode_steps
        else:
            self._terminated[:] = term
            trunc = self._truncated(None, term)
        return cost, term, trunc, U     # (term, trunc: the shared read-only _no_term when nothing ended)

    def _cost_surely_finite(self, Xn, XR, Uapp) -> bool:
        """Whether every row's cost of a whole-array step is finite, from sums of squares alone
        (:meth:`~envs.judgement.StageCost.bound_coefficients`; e'e <= 2 x'x + 2 x_r'x_r): the
        check of a step whose cost :func:`run_episodes` computes later, with its run of steps."""
        ab = self._cost_bound
        if ab is None:
            return False
        x, u, r = Xn.reshape(-1), Uapp.reshape(-1), XR.reshape(-1)
        with np.errstate(over="ignore", invalid="ignore"):
            ssq = (2.0 * float(np.dot(x, x)) + 2.0 * float(np.dot(r, r)) * (self.num_envs if XR.ndim == 1 else 1),
                   float(np.dot(u, u)))
        return ab[0] * ssq[0] + ab[1] * ssq[1] < 1e300

    def _step_general(self, idx: np.ndarray, A: np.ndarray):
        """:meth:`_step_idx` for any rows: per-env paths where an env needs them (steps: inputs
        and delays, the physics of the fast and the per-env rows, states, references, cost,
        observation and termination)."""
        M = len(idx)
        finite = np.isfinite(A).all(axis=1)
        all_finite = bool(finite.all())
        U = np.minimum(np.maximum(A, self._lo), self._hi)
        Uapp = U.copy()
        problems: list = [None] * M
        il = idx.tolist()
        # ---- delays: the ring for the envs it serves (vectorized), the delay line for the others
        if self._any_delay:
            self._ring_delay(idx, U, Uapp)
        fast_rows, slow_rows = self._route_rows(il, finite, all_finite, Uapp)
        if fast_rows:
            self._rollout(idx, fast_rows, Uapp, problems)
        multi = self._advance_slow(il, slow_rows, U, Uapp, problems)
        adv = idx[finite]
        Xn = self._read_states(idx, il, fast_rows, slow_rows, finite, problems)
        self._kphys[adv] += self.frame_skip
        self._k[adv] += 1
        self._step_references(adv)
        XR = self._XR[idx]
        cost = self._general_cost(idx, Xn, XR, Uapp, multi)
        obs_rows = self._observe_rows(il, Xn, XR, finite, problems)
        term = self._finish(idx, A, Xn, obs_rows, cost, finite, problems)
        if self._sched_any:
            for i in il:
                rt = self._rt[i]
                if rt.scheduled:
                    ms = rt.masses
                    self._masses[i] = [ms[b] for b in self.mass_names]
        self._Xinfo[idx] = Xn
        self._obs[idx] = obs_rows
        self._U_app[idx] = Uapp
        self._terminated[idx] = term
        return cost, term, self._truncated(idx, term), U

    def _route_rows(self, il: list, finite, all_finite: bool, Uapp) -> tuple[list, list]:
        """(rows on the rollout path, rows stepped per env) of a general step; non-finite rows in
        neither; a huge input (which MuJoCo may zero) goes to the env's own path."""
        simple = self._simple
        if len(il) == self.num_envs and all_finite:    # every env: the plans cached at reset
            fast_rows, slow_rows = self._fast_list, self._slow_list
        else:
            fast_rows = [j for j, i in enumerate(il) if simple[i] and (all_finite or finite[j])]
            slow_rows = [j for j, i in enumerate(il) if not simple[i] and (all_finite or finite[j])]
        if fast_rows:
            big = np.abs(Uapp[fast_rows]).max(axis=1) > self.HUGE_INPUT if Uapp.size else None
            if big is not None and big.any():   # (MuJoCo may zero such inputs: the env's own path)
                slow_rows = sorted(slow_rows + [j for j, b in zip(fast_rows, big) if b])
                fast_rows = [j for j, b in zip(fast_rows, big) if not b]
        return fast_rows, slow_rows

    def _advance_slow(self, il: list, slow_rows: list, U, Uapp, problems: list) -> dict[int, list]:
        """The per-env physics of ``slow_rows`` (their own step, the backend on the delay line's
        runs); returns the rows whose input over the step has several runs, with the runs."""
        multi: dict[int, list] = {}
        n_f = self.frame_skip
        simple = self._simple
        for j in slow_rows:
            i = il[j]
            rt = self._rt[i]
            if simple[i]:                        # a fast-path env this step on its own data
                self._own_step(j, i, Uapp[j], problems)
            elif self._nd[i] == 0 or self._ring_ok[i]:
                problems[j] = rt.advance(((Uapp[j].copy(), n_f),), int(self._kphys[i]))
            else:
                runs = rt.push_delay(U[j].copy(), n_f)   # the line keeps the array
                Uapp[j] = runs[-1][0]
                if len(runs) > 1:
                    multi[j] = [(v.copy(), c) for v, c in runs]
                problems[j] = rt.advance(runs, int(self._kphys[i]))
        return multi

    def _read_states(self, idx, il: list, fast_rows: list, slow_rows: list, finite, problems: list) -> np.ndarray:
        """The states after the step (the last finite one where the backend reported a problem
        or the action was not finite)."""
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
                    Xn[j] = self._rt[i].read_state()
        for j, p in enumerate(problems):
            if p is not None or not finite[j]:
                Xn[j] = self._X[idx[j]]
        return Xn

    def _step_references(self, adv) -> None:
        """One step per group of envs sharing a reference model, for the envs ``adv`` advanced."""
        if self._ref_groups:
            stepped = np.zeros(self.num_envs, dtype=bool)
            stepped[adv] = True
            for g in self._ref_groups:
                sel = stepped[g.members]
                if sel.any():                # (members not stepped have ended their episode)
                    self._XR[g.members[sel]] = g.next()

    def _general_cost(self, idx, Xn, XR, Uapp, multi: dict) -> np.ndarray:
        """:meth:`_cost` of the rows, each run of the applied input counted where it changed
        within the step (the delay line's runs, as the single env counts them)."""
        with np.errstate(over="ignore", invalid="ignore"):
            E = Xn[:, : self.n_x] - XR
            cost = self._cost(E, Uapp, idx)
            for j, runs in multi.items():        # the applied input changed within the step
                cost[j] = self.envs[idx[j]].layout.cost.one(E[j].tolist(), runs)
        return cost

    def _observe_rows(self, il: list, Xn, XR, finite, problems: list) -> np.ndarray:
        """The observations of the rows (the env's own where it defines one; the last one where
        the row did not advance or its physics reported a problem)."""
        if self._custom_obs:
            obs_rows = np.empty((len(il), self._n_obs))
            for j, i in enumerate(il):
                obs_rows[j] = (self._rt[i].observe(Xn[j], XR[j], self._kphys[i]) if (finite[j] and problems[j] is None)
                               else self._obs[i])
            return obs_rows
        return np.concatenate((Xn, XR), axis=1) if self.layout.has_reference else Xn.copy()

    def _finish(self, idx, A, Xn, obs_rows, cost, finite, problems) -> np.ndarray:
        """Termination of the rows ``idx``: the single env's reasons (non-finite action, physics
        problem, domain, cost overflow, noisy observation overflow: :func:`envs.judgement.end_reason`),
        measurement noise drawn from each env's own generator, the kept state updated; returns
        terminated (len(idx),)."""
        inside = self.layout.domain.inside_rows(Xn)
        plain = inside & np.isfinite(cost) & self._plain[idx] & finite
        plain &= np.array([p is None for p in problems], dtype=bool)
        term = np.zeros(len(idx), dtype=bool)
        if plain.all():
            self._X[idx] = Xn
            return term
        il = idx.tolist()
        for j in np.flatnonzero(~plain).tolist():
            i = il[j]
            if not finite[j]:
                self._reason[i] = f"policy: action must be finite (NaN and +-inf are rejected), got {A[j]!r}"
                term[j] = True
                obs_rows[j] = self._obs[i]
                cost[j] = 0.0
                continue
            p, x, rt = problems[j], Xn[j], self._rt[i]
            outside = "" if p is not None or (inside[j] and self._same_domain[i]) else \
                self.envs[i].layout.domain.reason(x)
            reason = end_reason(p, outside, cost[j], x)
            noisy = p is None and rt.noise.std is not None
            if noisy and not self._custom_obs:
                obs_rows[j, : self.n_state] = rt.noise.apply(x, self.envs[i].np_random)
            if noisy and not reason and not np.all(np.isfinite(obs_rows[j])):
                reason = NOISE_OVERFLOW
            if reason:
                term[j] = True
                if p is not None or not np.all(np.isfinite(obs_rows[j])):
                    obs_rows[j] = self._obs[i]
            self._reason[i] = reason
        keep = plain | ~term
        self._X[idx[keep]] = Xn[keep]
        return term
