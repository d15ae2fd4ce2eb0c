"""Gymnasium environments of the testbed: the seeds' plants with their perturbations.

Registered ids (``import envs`` registers them)::

    TSFuzzy/CartPole-v0   TSFuzzy/TwoLink-v0   TSFuzzy/TORA-v0   TSFuzzy/FlexJoint-v0   (MuJoCo)
    TSFuzzy/Lee4-v0       TSFuzzy/Buck-v0                                                (ODE, RK4)

Build one with ``gymnasium.make(env_id, **kwargs)`` or :func:`make_env`, which also accepts
the specs as plain dicts (e.g. from a JSON sweep file)::

    env = make_env("TSFuzzy/TwoLink-v0", scenario="seed003_tracking",
                   delay={"tau": 0.024}, noise=0.001)

Specs: :mod:`envs.specs`; presets and scenarios: :mod:`envs.presets`.  ``envs`` imports
``models`` but never ``controllers``: a policy is any callable ``policy(obs) -> action``.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "osmesa")  # before mujoco is first imported

from typing import Any, Callable

import gymnasium as gym
import numpy as np

from .specs import (
    DelaySpec,
    DisturbanceSpec,
    MassSpec,
    NoiseSpec,
    PerturbationSpec,
    ReferenceSpec,
    Sinusoids,
    coerce_spec,
    spec_from_dict,
)

#: Registered id -> entry point.
ENV_IDS = {
    "TSFuzzy/CartPole-v0": "envs.cartpole:CartPoleEnv",
    "TSFuzzy/TwoLink-v0": "envs.two_link:TwoLinkEnv",
    "TSFuzzy/TORA-v0": "envs.tora:ToraEnv",
    "TSFuzzy/FlexJoint-v0": "envs.flexjoint:FlexJointEnv",
    "TSFuzzy/Lee4-v0": "envs.lee4:Lee4Env",
    "TSFuzzy/Buck-v0": "envs.buck:BuckEnv",
}

for _id, _entry in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(id=_id, entry_point=_entry)


def make_env(env_id: str, **spec_fields: Any) -> gym.Env:
    """``gymnasium.make(env_id, **spec_fields)`` with a check of the id.

    Every spec keyword accepts a dataclass, a dict of its fields or a shorthand, so a sweep can
    be written as plain data: ``make_env(id, perturbation={"scale": {"pole": 1.2}}, delay=0.03)``.
    """
    if env_id not in ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; ids: {sorted(ENV_IDS)}")
    return gym.make(env_id, **spec_fields)


def rollout(env: gym.Env, policy: Callable[[np.ndarray], Any], seed: int | None = None,
            options: dict | None = None, max_steps: int | None = None) -> dict[str, np.ndarray]:
    """Run one episode with ``policy(obs) -> action``; return stacked time series.

    Returns a dict with ``t``, ``x`` (true states), ``x_r``, ``u`` (applied input), ``u_cmd``,
    ``w``, ``reward`` and ``termination`` (the last step's reason, "" if none).
    """
    obs, info = env.reset(seed=seed, options=options)
    keys = ("t", "x", "x_r", "u", "u_cmd", "w")
    series: dict[str, list] = {k: [info[k]] for k in keys}
    rewards = []
    n = 0
    while True:
        obs, r, term, trunc, info = env.step(policy(obs))
        for k in keys:
            series[k].append(info[k])
        rewards.append(r)
        n += 1
        if term or trunc or (max_steps is not None and n >= max_steps):
            break
    out = {k: np.asarray(v) for k, v in series.items()}
    out["reward"] = np.asarray(rewards)
    out["termination"] = info["termination"]
    return out


__all__ = [
    "ENV_IDS", "make_env", "rollout", "spec_from_dict", "coerce_spec",
    "PerturbationSpec", "MassSpec", "DelaySpec", "DisturbanceSpec", "NoiseSpec", "ReferenceSpec",
    "Sinusoids",
]
