"""Episodes and sweeps on the vector env: :func:`run_episodes` (N episodes in lockstep, each
trajectory in the format of :func:`envs.run_episode`) and :func:`run_tasks_vector` (the sweep's
``backend="vector"``)."""
from __future__ import annotations

import math
import time
from typing import Any, Mapping, Sequence

import numpy as np

from .env import TSFuzzyVectorEnv

__all__ = ["run_episodes", "run_tasks_vector"]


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


def _policies(source_or_policies, envs) -> list:
    N = len(envs)
    if hasattr(source_or_policies, "policy_for"):
        return [source_or_policies.policy_for(e)[0] for e in envs]
    if callable(source_or_policies):
        return [source_or_policies] * N
    policies = list(source_or_policies)
    if len(policies) != N:
        raise ValueError(f"give one policy or {N}, got {len(policies)}")
    return policies


def _actions(batch, policies, O, idx, nu):
    """Actions of the rows ``idx`` (observations ``O``) and {row: reason} of failing policies."""
    fail: dict[int, str] = {}
    if batch is not None:
        try:
            return np.asarray(batch(O), dtype=float).reshape(idx.size, nu), fail
        except ValueError:
            pass                             # find the failing rows with the per-row calls
    A = np.empty((idx.size, nu))
    for j, i in enumerate(idx.tolist()):
        try:
            A[j] = np.asarray(policies[i](O[j]), dtype=float).reshape(nu)
        except ValueError as exc:
            fail[j] = f"policy: {' '.join(str(exc).split())}"
            A[j] = 0.0
    return A, fail


def run_episodes(env_id_or_venv, env_kwargs: Sequence[Mapping[str, Any]] | None, source_or_policies: Any, *,
                 seeds: Sequence[int | None] | None = None, max_steps: int | None = None, batch: bool = True):
    """Run one episode per env in lockstep; return (sub-envs, trajectories) with each trajectory
    in the format of :func:`envs.run_episode` (same keys; ``wall_s`` is the batch's wall time
    divided by N).

    ``env_id_or_venv``: an id (then ``env_kwargs`` lists the N envs' keywords) or a
    :class:`TSFuzzyVectorEnv`.  ``source_or_policies``: a source (``policy_for(env)`` per env),
    one callable for all, or N callables.  If every env's policy is the same PDC law with a
    ``batch`` method it is called once per step for all live envs (its rows are the per-env calls
    bit for bit: ``PDCPolicy.__call__`` is the batched law with one row); otherwise each policy is
    called per row (stateful policies: ``reset()`` at the start, as in ``run_episode``;
    ``batch=False`` forces the per-row calls).  Either way every trajectory is the single env's
    bit for bit.  A policy raising ValueError or returning a non-finite action
    ends that env's episode with termination "policy: <message>".  The episodes last at most
    the env's horizon, its ``max_episode_steps`` and ``max_steps``.
    """
    t0 = time.perf_counter()
    venv = _vector_env(env_id_or_venv, env_kwargs)
    N = venv.num_envs
    envs = venv.envs
    policies = _policies(source_or_policies, envs)
    _, info = venv.reset(seed=list(seeds) if seeds is not None else None)
    seen = set()
    for p in policies:
        if id(p) not in seen and callable(getattr(p, "reset", None)):
            p.reset()
        seen.add(id(p))
    batch = _batch_policy(policies) if batch else None
    # a batch that refuses non-finite controls (ValueError: the per-row calls then) returns finite ones
    batch_finite = batch is not None and getattr(policies[0], "batch_checks_finite", False) is True
    T = venv.max_steps if max_steps is None else min(int(max_steps), venv.max_steps)
    if venv.max_episode_steps is not None:
        T = min(T, venv.max_episode_steps)
    rec = _Records(venv, info, T)
    # the records compute the costs of their runs of whole-array steps (one call for many steps)
    venv._defer_cost = rec.pendable and venv._same_cost
    try:
        steps = np.zeros(N, dtype=np.int64)      # steps taken by the envs that ended (set at the end)
        term_reason = [""] * N
        active = np.ones(N, dtype=bool)
        n_active = N
        all_idx = np.arange(N)
        no_term = venv._no_term
        k = 0
        while k < T and n_active:
            full = n_active == N
            idx = all_idx if full else np.flatnonzero(active)
            if full:   # (the batched law reads the observations into arrays of its own)
                O = venv._obs if batch is not None else venv._obs.copy()
            else:
                O = venv._obs[idx]
            A, fail = _actions(batch, policies, O, idx, venv.n_u)
            if fail:
                for j, msg in fail.items():
                    i = int(idx[j])
                    term_reason[i] = msg
                    active[i] = False
                    steps[i] = k
                n_active -= len(fail)
                keep = np.array([j not in fail for j in range(idx.size)])
                idx, A = idx[keep], A[keep]
                if idx.size == 0:
                    continue
            fin = ((batch_finite and not fail) or math.isfinite(np.add.reduce(A, axis=None))
                   or bool(np.isfinite(A).all()))
            cost, te, tr, uc = venv._step_idx(idx, A, fin)
            kk = k + 1
            nonfinite = None if fin else ~np.isfinite(A).all(axis=1)
            rec.write(kk, idx, A, cost, uc, nonfinite)
            if nonfinite is None and te is no_term and (tr is no_term or not tr.any()):
                k += 1
                continue
            done = te | tr
            if nonfinite is not None or done.any():
                if nonfinite is not None:
                    done |= nonfinite
                for j in np.flatnonzero(done).tolist():
                    i = int(idx[j])
                    term_reason[i] = venv._reason[i]
                    active[i] = False
                    steps[i] = k if (nonfinite is not None and nonfinite[j]) else kk
                    n_active -= 1
            k += 1
    finally:               # (an interrupted run leaves the env's own step() computing its costs)
        venv._defer_cost = False
    steps[active] = k
    venv.sync()
    wall = (time.perf_counter() - t0) / N
    return envs, rec.trajectories(steps, term_reason, wall)


def _vector_env(env_id_or_venv, env_kwargs) -> TSFuzzyVectorEnv:
    """The vector env of :func:`run_episodes`: the one given, or one built from an id and the N
    envs' keywords."""
    if isinstance(env_id_or_venv, TSFuzzyVectorEnv):
        return env_id_or_venv
    kws = list(env_kwargs or [])
    if not kws:
        raise ValueError("run_episodes needs at least one env's keywords")
    return TSFuzzyVectorEnv(env_id_or_venv, len(kws), per_env=kws)


class _Records:
    """The records of :func:`run_episodes`, env-major (a step writes column kk), and the
    trajectories in the format of :func:`envs.run_episode`: views of each env's contiguous
    rows (no copy at the end; the trajectories of one call share these arrays)."""

    def __init__(self, venv: TSFuzzyVectorEnv, info: Mapping[str, Any], T: int) -> None:
        self.venv, self.T = venv, T
        N = venv.num_envs
        ns, nx, nu = venv.n_state, venv.n_x, venv.n_u
        nb = len(venv.mass_names)
        self.nw = nw = info["w"].shape[1] if "w" in info else 0
        self.Tt = np.empty((N, T + 1))
        self.X = np.empty((N, T + 1, ns))
        self.XR = np.empty((N, T + 1, nx))
        self.U = np.empty((N, T + 1, nu))
        self.UC = np.empty((N, T + 1, nu))
        self.UR = np.empty((N, T + 1, nu))
        self.W = np.zeros((N, T + 1, nw))
        self.RW = np.zeros((N, T + 1))
        self.M = np.empty((N, T + 1, nb))
        self.Tt[:, 0], self.X[:, 0], self.XR[:, 0] = info["t"], info["x"], info["x_r"]
        self.U[:, 0], self.UC[:, 0], self.UR[:, 0] = info["u"], 0.0, 0.0
        if nw:
            self.W[:, 0] = info["w"]
        self.M[:, 0] = info["masses"]
        self.sched = [i for i, rt in enumerate(venv._rt) if rt.scheduled]
        self.dist = [i for i, rt in enumerate(venv._rt) if rt.disturbed]
        #: whole-array steps are kept by reference and written in runs (:meth:`write`)
        self.pendable = not self.sched and not (nw and self.dist)
        self.pend: list = []                # whole-array steps not yet written: their own arrays
        self.k0 = 0                         # the column of pend[0]
        self.kphys0 = None                  # the physics step counts at column k0

    def write(self, kk: int, idx, A, cost, uc, nonfinite) -> None:
        """Column kk after a step of the envs ``idx`` (rows with a non-finite action did not step).
        A whole-array step (``venv._step_out``: fresh arrays) is kept by reference and written
        with the run of such steps it belongs to (:meth:`flush`): no per-step copies."""
        venv = self.venv
        out = venv._step_out
        if out is not None and nonfinite is None and self.pendable:
            if not self.pend:
                self.k0, self.kphys0 = kk, venv._kphys.copy()
            self.pend.append(out + (uc, A.copy(), cost))
            return
        self.flush()
        tph = venv.physics_dt
        if nonfinite is None and idx.size == venv.num_envs:  # every env stepped: whole columns
            np.multiply(venv._kphys, tph, out=self.Tt[:, kk])
            self.X[:, kk], self.XR[:, kk], self.U[:, kk] = venv._Xinfo, venv._XR, venv._U_app
            self.UC[:, kk], self.UR[:, kk] = uc, A
            np.negative(cost, out=self.RW[:, kk])
        else:
            stepped = slice(None) if nonfinite is None else ~nonfinite
            si = idx[stepped]
            self.Tt[si, kk] = venv._kphys[si] * tph
            self.X[si, kk] = venv._Xinfo[si]
            self.XR[si, kk] = venv._XR[si]
            self.U[si, kk] = venv._U_app[si]
            self.UC[si, kk] = uc[stepped]
            self.UR[si, kk] = A[stepped]
            self.RW[si, kk] = -cost[stepped]
        if self.sched:
            self.M[:, kk] = self.M[:, kk - 1]
            for i in self.sched:
                self.M[i, kk] = venv._masses[i]
        if self.nw and self.dist:
            self.W[:, kk] = self.W[:, kk - 1]
            for i in self.dist:
                self.W[i, kk] = venv._rt[i].w_last

    def flush(self) -> None:
        """Write the pending whole-array steps, columns k0 .. k0 + len(pend) - 1 (every env
        stepped in each: its physics step count grew by ``frame_skip`` a step)."""
        if not self.pend:
            return
        venv, n = self.venv, len(self.pend)
        cols = slice(self.k0, self.k0 + n)
        X, XR, U, UC, UR, C = zip(*self.pend)
        self.pend = []
        kph = self.kphys0[:, None] + venv.frame_skip * np.arange(n)
        np.multiply(kph, venv.physics_dt, out=self.Tt[:, cols])
        _put_run(self.X[:, cols], X)
        if XR[0].ndim == 1:                 # one reference group: its rows, the same for every env
            self.XR[:, cols] = np.concatenate(XR).reshape(n, -1)
        else:
            _put_run(self.XR[:, cols], XR)
        _put_run(self.U[:, cols], U)
        _put_run(self.UC[:, cols], UC)
        _put_run(self.UR[:, cols], UR)
        if any(c is None for c in C):   # costs left to the records: the rows' operations on the run's rows
            self._run_costs(cols, n)
        else:
            _put_run(self.RW[:, cols], C)
            np.negative(self.RW[:, cols], out=self.RW[:, cols])

    def _run_costs(self, cols: slice, n: int) -> None:
        """The stage costs of columns ``cols`` (n whole-array steps) from the records' x, x_r and
        applied u: :meth:`~envs.judgement.StageCost.rows` on the (N n) rows, the same elementwise
        operations as each step's own call (bit for bit), in chunks of at most 2^18 rows."""
        venv = self.venv
        N, nx = venv.num_envs, venv.n_x
        cost = venv.layout.cost
        step = max(1, (1 << 18) // N)
        with np.errstate(over="ignore", invalid="ignore"):
            for a in range(cols.start, cols.start + n, step):
                b = min(a + step, cols.start + n)
                E = np.subtract(self.X[:, a:b, :nx], self.XR[:, a:b]).reshape(-1, nx)
                U = self.U[:, a:b].reshape(-1, venv.n_u)
                np.negative(cost.rows(E, U, venv.frame_skip).reshape(N, b - a), out=self.RW[:, a:b])

    def trajectories(self, steps, term_reason: list, wall: float) -> list[dict]:
        """One trajectory per env, its first ``steps[i]`` steps (views of its rows)."""
        self.flush()
        if not self.sched:                       # masses constant over each episode
            self.M[:, 1:] = self.M[:, :1]
        if self.nw and not self.dist:            # no disturbance: w stays at its first value
            self.W[:, 1:] = self.W[:, :1]
        SAT = np.zeros(self.RW.shape, dtype=bool)
        np.any(self.UC[:, 1:] != self.UR[:, 1:], axis=2, out=SAT[:, 1:])
        trajs = []
        for i in range(self.venv.num_envs):
            n1 = int(steps[i]) + 1
            trajs.append({"t": self.Tt[i, :n1], "x": self.X[i, :n1], "x_r": self.XR[i, :n1], "u": self.U[i, :n1],
                          "u_cmd": self.UC[i, :n1], "u_raw": self.UR[i, :n1], "w": self.W[i, :n1],
                          "reward": self.RW[i, :n1], "masses": self.M[i, :n1], "mass_names": self.venv.mass_names,
                          "saturated": SAT[i, :n1], "termination": term_reason[i], "steps": n1 - 1,
                          "max_steps": self.T, "wall_s": wall})
        return trajs


def _put_run(dst: np.ndarray, arrays) -> None:
    """``dst[:, k] = arrays[k]`` for a run of n steps' (N, ...) arrays into the (N, n, ...) view
    ``dst``: one concatenation and one copy (np.stack's per-array views cost more than the data)."""
    a = arrays[0]
    dst[...] = np.concatenate(arrays).reshape((len(arrays),) + a.shape).swapaxes(0, 1)


# ---------------------------------------------------------------------- sweeps
def run_tasks_vector(tasks: Sequence[Any], initargs: tuple, progress: bool = True, *, batch_size: int = 64,
                     log=None) -> list[dict[str, Any]]:
    """The sweep's tasks (:mod:`envs.sweep`, ``backend="vector"``) in lockstep batches of up to
    ``batch_size`` episodes of one source and one time grid, in this process.  A batch of one PDC
    law is one call per step (``PDCPolicy.batch``, whose rows are the single env's calls bit for
    bit: one implementation of the law), other policies are called per row; so every episode is
    the single env's bit for bit and results.csv is byte-identical to the local backend's.  A
    task whose env or policy cannot be built is a failed result."""
    import sys

    from tsfuzzy.models.io import to_jsonable

    from ..grid import apply_field
    from ..testbed import measure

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
                    subs, trajs = run_episodes(venv, None, pols, seeds=[t.seed for t in chunk])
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
