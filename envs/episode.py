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

__all__ = ["run_episode"]


def _stepper(env):
    """What the loop resets and steps: the bare env (no per-step wrapper overhead) unless a wrapper
    changes what the policy observes (an ``ObservationWrapper`` such as
    :class:`envs.measurement.MeasuredObservation`), in which case the whole wrapped env."""
    e = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, gym.ObservationWrapper):
            return env
        e = e.env
    return env.unwrapped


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
    t0 = time.perf_counter()
    obs, info = top.reset(seed=seed, options=options)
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
    T[0], X[0], XR[0], U[0], UC[0], UR[0], W[0] = info["t"], info["x"], info["x_r"], info["u"], info["u_cmd"], 0.0, info["w"]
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
        T[k], X[k], XR[k], U[k], UC[k], UR[k], W[k], RW[k] = (info["t"], info["x"], info["x_r"], info["u"],
                                                              info["u_cmd"], a, info["w"], r)
        ms = info["masses"]
        M[k] = [ms[b] for b in names]
        if recorder is not None:
            recorder.on_step(k, info)
        if term or trunc:
            termination = info["termination"]
            break
    s = slice(0, k + 1)
    SAT[1 : k + 1] = np.any(UC[1 : k + 1] != UR[1 : k + 1], axis=1)
    out = {"t": T[s], "x": X[s], "x_r": XR[s], "u": U[s], "u_cmd": UC[s], "u_raw": UR[s], "w": W[s],
           "reward": RW[s], "masses": M[s], "mass_names": names, "saturated": SAT[s], "termination": termination,
           "steps": k, "max_steps": N, "wall_s": time.perf_counter() - t0}
    if XH is not None:
        if k >= 1 and np.isnan(XH[k]).all():
            XH[k] = XH[k - 1]
        out["x_hat"] = XH[s]
    return out
