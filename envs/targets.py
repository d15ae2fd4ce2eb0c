"""What the scripts accept as ENV_ID, and how each becomes an env:

* a registered testbed id (``envs.ENV_IDS``: ``TSFuzzy/CartPole-v0``, ...);
* a plant spec file (``tsfuzzy-plant/1``, e.g. the ``*.plant.json`` that ``scripts/identify.py``
  writes beside its model): ``TSFuzzy/MJCF-v0`` with ``plant=<the file>`` (:mod:`envs.mjcf_env`);
* a gymnasium MuJoCo id with an adapter (``InvertedPendulum-v5``, ...;
  :data:`envs.gym_adapter.GYM_TARGETS`): ``TSFuzzy/GymMujoco-v0`` with ``gym_id=<the id>``
  (:mod:`envs.gym_adapter`).

:func:`resolve` gives (registered id, fixed keywords); :func:`envs.make_env` and
:func:`envs.config.make_env` build every target through it.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any

__all__ = ["resolve", "describe_targets"]


def describe_targets() -> str:
    """One line naming what ENV_ID may be (for ``--help`` and error messages)."""
    from . import ENV_IDS
    from .gym_adapter import GYM_TARGETS

    ids = sorted(i for i in ENV_IDS if i not in ("TSFuzzy/MJCF-v0", "TSFuzzy/GymMujoco-v0"))
    return (f"a testbed id ({', '.join(ids)}), a plant spec file (tsfuzzy-plant/1, e.g. the .plant.json "
            f"scripts/identify.py writes) or a gymnasium MuJoCo id ({', '.join(sorted(GYM_TARGETS))})")


def resolve(env_id: Any) -> tuple[str, dict[str, Any]]:
    """(registered id, keywords it needs) of an ENV_ID (module docstring); ValueError naming the
    value for anything else."""
    from . import ENV_IDS

    text = str(env_id)
    if text in ENV_IDS:
        return text, {}
    from tsfuzzy.models.plants.mjcf_spec import is_plant_spec_file

    if is_plant_spec_file(text):
        return "TSFuzzy/MJCF-v0", {"plant": str(Path(text).resolve())}
    from .gym_adapter import GYM_TARGETS

    if text in GYM_TARGETS:
        return "TSFuzzy/GymMujoco-v0", {"gym_id": text}
    if text.lower().endswith(".json"):
        p = Path(text)
        why = "does not exist" if not p.exists() else "is not a plant spec (format tsfuzzy-plant/1)"
        raise ValueError(f"env id {text!r}: the file {why}; ENV_ID is {describe_targets()}")
    raise ValueError(f"unknown env id {text!r}; ENV_ID is {describe_targets()}")
