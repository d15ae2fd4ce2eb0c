"""The episode loop: one function runs every episode of the testbed (rollouts, sweeps, videos,
benchmarks), for any policy ``policy(obs) -> action``.

Trajectory (a dict of arrays; row k is time ``t[k]``, row 0 the reset state):

============  ===================  ===============================================================
key           shape                content
============  ===================  ===============================================================
t             (N+1,)               time, s
x             (N+1, n_state)       true full state (seed states, then the simulation's extras)
x_r           (N+1, n_x)           reference state (zeros without a reference model)
u             (N+1, n_u)           input applied over (t[k-1], t[k]] (after delay and clipping)
u_cmd         (N+1, n_u)           the clipped command of step k
u_raw         (N+1, n_u)           the policy's output at step k (row 0: zeros)
w             (N+1, n_w)           disturbance at the last physics step of step k
reward        (N+1,)               the env's reward of step k (row 0: 0)
masses        (N+1, n_bodies)      current masses / perturbed parameter values, ``mass_names``
saturated     (N+1,) bool          the command was clipped at step k
x_hat         (N+1, n_est)         only for policies with ``estimate`` (below)
termination   str                  "" or the reason the episode ended early
steps         int                  control steps taken (N), ``max_steps`` the env's
wall_s        float                wall-clock seconds of the loop
============  ===================  ===============================================================

Wrappers.  The loop honours every wrapper around the env: it resets and steps the wrapped env
as given, so a user's observation, action or reward wrapper acts as it would in any gymnasium
loop (``u_raw`` is the policy's output, in the wrapper's units; ``saturated`` and ``reward``
are what the env and the wrappers report).  Only gymnasium's own ``TimeLimit``,
``OrderEnforcing`` and ``PassiveEnvChecker``, which change nothing the loop records, are stepped
through for speed (the ``TimeLimit``'s limit is applied by the loop itself).  Refused with a
``ValueError`` naming the wrapper: a wrapper that changes the action's shape (``u_raw`` is
recorded beside the input) or that drops the ``info`` keys the trajectory is made of (checked at
the reset and the first step of a wrapped env, or of an env that is not one of the testbed's).

Stateful policies (output feedback, observers).  If the policy has a ``reset()`` method it is
called once at the start of every episode, after ``env.reset``.  If it has an ``estimate``
attribute (an array, e.g. an observer's state estimate), it is read after every policy call:
row k of ``x_hat`` is the estimate after the policy processed the observation at ``t[k]``; the
last row (no policy call at the final time) repeats the last estimate.
"""
from __future__ import annotations

import time
from typing import Any, Callable, Mapping

import gymnasium as gym
import numpy as np

from .core import TSFuzzyEnv

__all__ = ["run_episode"]


#: gymnasium's wrappers that change nothing the loop records: stepped through (the bare env is faster)
_TRANSPARENT = (gym.wrappers.TimeLimit, gym.wrappers.OrderEnforcing, gym.wrappers.PassiveEnvChecker)

#: the ``info`` keys a trajectory is made of
_INFO_KEYS = ("t", "x", "x_r", "u", "u_cmd", "w", "masses", "termination", "saturated")


def _wrappers(env) -> list:
    out, e = [], env
    while isinstance(e, gym.Wrapper):
        out.append(e)
        e = e.env
    return out


def _stepper(env):
    """What the loop resets and steps: the bare env when every wrapper is one of
    :data:`_TRANSPARENT`, else the whole wrapped env (module docstring); ValueError for a
    wrapper the loop cannot honour."""
    u = env.unwrapped
    own = [w for w in _wrappers(env) if type(w) not in _TRANSPARENT]
    if not own:
        return u
    shape = getattr(env.action_space, "shape", None)
    if shape != (u.n_u,):
        names = ", ".join(type(w).__name__ for w in own)
        raise ValueError(f"run_episode records the policy's action beside the env's {u.n_u} inputs; the wrapper(s) "
                         f"{names} change the action space to {env.action_space}: wrap the policy instead")
    return env


def _check_info(info, env) -> None:
    missing = [k for k in _INFO_KEYS if k not in info]
    if missing:
        names = ", ".join(type(w).__name__ for w in _wrappers(env)) or type(env).__name__
        raise ValueError(f"run_episode records info {missing} of the env's step; the wrapper(s) {names} drop them")


def _time_limit(env) -> int | None:
    """The step limit of a ``gymnasium.wrappers.TimeLimit`` in the wrapper chain (``gym.make(...,
    max_episode_steps=K)``), or None: the loop steps the bare env, so it applies the limit itself."""
    e = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, gym.wrappers.TimeLimit):
            return int(e._max_episode_steps)
        e = e.env
    return None


def run_episode(env, policy: Callable, *, seed: int | None = None, options: Mapping | None = None,
                recorder=None, max_steps: int | None = None) -> dict[str, Any]:
    """Run one episode of ``policy`` on ``env``; return the trajectory (module docstring).

    ``recorder.on_step(k, info)`` (e.g. :class:`envs.video.VideoRecorder`) is called at the reset
    (k = 0) and after every step.  A policy that raises ``ValueError`` -- or returns a
    non-finite action, which the env rejects -- ends the episode with termination
    "policy: <message>".  ``max_steps`` stops earlier than the env's horizon, and so does a
    ``TimeLimit`` wrapper (``gym.make(..., max_episode_steps=K)``); a run cut by either ends with
    an empty termination, as at the horizon.
    """
    u = env.unwrapped
    top = _stepper(env)
    checked = isinstance(top, TSFuzzyEnv)     # the testbed's own env: its info has every key
    t0 = time.perf_counter()
    obs, info = top.reset(seed=seed, options=options)
    if not checked:
        _check_info(info, env)
    if callable(getattr(policy, "reset", None)):
        policy.reset()
    N = u.max_steps if max_steps is None else min(int(max_steps), u.max_steps)
    limit = _time_limit(env)
    if limit is not None:
        N = min(N, limit)
    ns, nx, nu = u.n_state, u.n_x, u.n_u
    names = tuple(info["masses"])
    nw = np.asarray(info["w"]).size
    has_est = getattr(policy, "estimate", None) is not None
    T = np.empty(N + 1)
    X = np.empty((N + 1, ns))
    XR = np.empty((N + 1, nx))
    U = np.empty((N + 1, nu))
    UC = np.empty((N + 1, nu))
    UR = np.empty((N + 1, nu))
    W = np.empty((N + 1, nw))
    RW = np.zeros(N + 1)
    M = np.empty((N + 1, len(names)))
    SAT = np.zeros(N + 1, dtype=bool)
    XH = None
    T[0], X[0], XR[0], U[0], UC[0], UR[0], W[0] = (info["t"], info["x"], info["x_r"], info["u"], info["u_cmd"], 0.0,
                                                   info["w"])
    M[0] = [info["masses"][k] for k in names]
    if recorder is not None:
        recorder.on_step(0, info)
    step = top.step
    termination = ""
    k = 0
    while k < N:
        try:
            a = policy(obs)
            if type(a) is not np.ndarray or a.shape != (nu,):
                a = np.asarray(a, dtype=float).reshape(nu)
            if has_est:
                est = np.asarray(policy.estimate, dtype=float).reshape(-1)
                if XH is None:
                    XH = np.full((N + 1, est.size), np.nan)
                XH[k] = est
            obs, r, term, trunc, info = step(a)  # raises ValueError on a non-finite action
        except ValueError as exc:
            termination = f"policy: {' '.join(str(exc).split())}"
            break
        k += 1
        if k == 1 and not checked:
            _check_info(info, env)
        T[k], X[k], XR[k], U[k], UC[k], UR[k], W[k], RW[k] = (info["t"], info["x"], info["x_r"], info["u"],
                                                              info["u_cmd"], a, info["w"], r)
        ms = info["masses"]
        M[k] = [ms[b] for b in names]
        SAT[k] = info["saturated"]
        if recorder is not None:
            recorder.on_step(k, info)
        if term or trunc:
            termination = info["termination"]
            break
    s = slice(0, k + 1)
    out = {"t": T[s], "x": X[s], "x_r": XR[s], "u": U[s], "u_cmd": UC[s], "u_raw": UR[s], "w": W[s],
           "reward": RW[s], "masses": M[s], "mass_names": names, "saturated": SAT[s], "termination": termination,
           "steps": k, "max_steps": N, "wall_s": time.perf_counter() - t0}
    if XH is not None:
        if k >= 1 and np.isnan(XH[k]).all():
            XH[k] = XH[k - 1]
        out["x_hat"] = XH[s]
    return out
