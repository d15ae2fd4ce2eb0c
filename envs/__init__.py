"""Gymnasium environments of the testbed: the seeds' plants with their perturbations.

Registered ids (``import envs`` registers them)::

    TSFuzzy/CartPole-v0   TSFuzzy/TwoLink-v0   TSFuzzy/TORA-v0   TSFuzzy/FlexJoint-v0   (MuJoCo)
    TSFuzzy/Lee4-v0       TSFuzzy/Buck-v0      TSFuzzy/NerveHH-v0                        (ODE, RK4)
    TSFuzzy/MJCF-v0       (any MJCF from a plant spec, plant=...; envs.mjcf_env)
    TSFuzzy/GymMujoco-v0  (gymnasium's MuJoCo envs, gym_id=...; envs.gym_adapter)

:func:`make_env` (and every script's ENV_ID) also takes a plant spec file or a gymnasium
MuJoCo id directly (:mod:`envs.targets`).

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

from typing import Any

import gymnasium as gym

from tsfuzzy.models.lazy import lazy_exports

from .specs import (
    SPEC_KINDS,
    DelaySpec,
    DisturbanceSpec,
    MassSpec,
    NoiseSpec,
    PerturbationSpec,
    ReferenceSpec,
    Sinusoids,
    Spec,
    coerce_spec,
)

#: Registered id -> entry point.
ENV_IDS = {
    "TSFuzzy/CartPole-v0": f"{__name__}.cartpole:CartPoleEnv",
    "TSFuzzy/TwoLink-v0": f"{__name__}.two_link:TwoLinkEnv",
    "TSFuzzy/TORA-v0": f"{__name__}.tora:ToraEnv",
    "TSFuzzy/FlexJoint-v0": f"{__name__}.flexjoint:FlexJointEnv",
    "TSFuzzy/Lee4-v0": f"{__name__}.lee4:Lee4Env",
    "TSFuzzy/Buck-v0": f"{__name__}.buck:BuckEnv",
    "TSFuzzy/NerveHH-v0": f"{__name__}.nerve_hh:NerveHHEnv",
    "TSFuzzy/MJCF-v0": f"{__name__}.mjcf_env:MjcfEnv",
    "TSFuzzy/GymMujoco-v0": f"{__name__}.gym_adapter:GymMujocoEnv",
}

#: Registered id -> ``max_episode_steps`` (gymnasium's ``TimeLimit``): the default horizon,
#: t_final / control_dt of the env's defaults (tests/envs/test_gym_conventions.py checks each).
#: An env made with another t_final or control_dt by :func:`make_env` (and the testbed) gets a
#: TimeLimit at its own horizon; ``gym.make(id, t_final=...)`` keeps the registered one unless
#: ``max_episode_steps=`` is given too.
DEFAULT_MAX_EPISODE_STEPS = {
    "TSFuzzy/CartPole-v0": 4000, "TSFuzzy/TwoLink-v0": 6000, "TSFuzzy/TORA-v0": 20000, "TSFuzzy/FlexJoint-v0": 2000,
    "TSFuzzy/Lee4-v0": 1500, "TSFuzzy/Buck-v0": 2000, "TSFuzzy/NerveHH-v0": 600, "TSFuzzy/MJCF-v0": 4000,
    "TSFuzzy/GymMujoco-v0": 1000,
}

# Registered without gymnasium's passive env checker: in gymnasium 1.4.0 an env whose first
# reset() raises (e.g. a bad option) is broken for good behind it (every later step raises
# TypeError).  The API compliance it would check is tested with gymnasium's check_env.
for _id, _entry in ENV_IDS.items():
    if _id not in gym.registry:
        # vector entry point: envs.vector.<Name>_v0VectorEnv, N envs in lockstep (gym.make_vec)
        gym.register(id=_id, entry_point=_entry, disable_env_checker=True,
                     max_episode_steps=DEFAULT_MAX_EPISODE_STEPS[_id],
                     vector_entry_point=f"{__name__}.vector:" + _id.split("/")[-1].replace("-", "_") + "VectorEnv")


def make_env(env_id: str, **spec_fields: Any) -> gym.Env:
    """``gymnasium.make(env_id, **spec_fields)`` with a check of the id; ``env_id`` may also be a
    plant spec file or a gymnasium MuJoCo id (:mod:`envs.targets`).  The ``TimeLimit`` follows the
    env's own horizon (:func:`align_time_limit`).

    Every spec keyword accepts a dataclass, a dict of its fields or a shorthand, so a sweep can
    be written as plain data: ``make_env(id, perturbation={"scale": {"pole": 1.2}}, delay=0.03)``.
    """
    from .targets import resolve

    gid, fixed = resolve(env_id)
    for k in fixed:
        if k in spec_fields:
            raise ValueError(f"env id {env_id!r} sets {k!r} itself; do not pass {k}=")
    env = gym.make(gid, **fixed, **spec_fields)
    return env if "max_episode_steps" in spec_fields else align_time_limit(env)


def align_time_limit(env: gym.Env) -> gym.Env:
    """Set the ``TimeLimit`` that ``gym.make`` adds (the registered ``max_episode_steps``, the
    default horizon) to this env's own horizon ``t_final / control_dt``: an env made with another
    ``t_final`` or ``control_dt`` is truncated where its own clock says, not at the default."""
    e = env
    while isinstance(e, gym.Wrapper):
        if isinstance(e, gym.wrappers.TimeLimit):
            e._max_episode_steps = int(env.unwrapped.max_steps)
        e = e.env
    return env


#: lazily imported public names (PEP 562): name -> module
_LAZY = {
    "run_episode": "episode",
    "EpisodeConfig": "config", "env_kwargs": "config", "plant_info": "config",
    "Source": "testbed", "PolicySource": "testbed", "rollout": "testbed", "measure": "testbed",
    "summary_line": "testbed",
    "sweep": "sweep",
    "GRID_FIELDS": "grid", "parse_grid": "grid", "apply_field": "grid",
    "trajectory_metrics": "metrics", "METRIC_DOC": "metrics",
    "VideoRecorder": "video",
    "plot_trajectory": "plots", "plot_heatmap": "plots",
}


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())


# ``envs.sweep`` names both a submodule and its main function: bind the function now (the import
# system sets the package attribute only when a submodule is first loaded, so a later
# ``import envs.sweep`` cannot shadow it and ``from envs import sweep`` is always the function).
from .sweep import sweep  # noqa: E402, F401 (exported through _LAZY in __all__)

__all__ = [
    "ENV_IDS", "DEFAULT_MAX_EPISODE_STEPS", "make_env", "align_time_limit", "coerce_spec", "Spec", "SPEC_KINDS",
    "PerturbationSpec", "MassSpec", "DelaySpec", "DisturbanceSpec", "NoiseSpec", "ReferenceSpec",
    "Sinusoids", *_LAZY,
]
