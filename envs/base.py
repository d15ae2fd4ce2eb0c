"""Compatibility names: the core env moved to :mod:`envs.core`, the MuJoCo backend to
:mod:`envs.mujoco_env`, ``apply_scenario`` to :mod:`envs.presets` (import from there)."""
from __future__ import annotations

from .core import TSFuzzyEnv
from .mujoco_env import MujocoPlantEnv
from .presets import apply_scenario

__all__ = ["TSFuzzyEnv", "MujocoPlantEnv", "apply_scenario"]
