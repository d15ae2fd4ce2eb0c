"""The seeds' published T-S models as data.

Each builder returns a validated ``TSModel`` and cites where its numbers come from ("thesis" is
seed ``000_69ea3b85dbaf11f1.txt``, D. Senthilkumar, IIT Guwahati 2010).  ``get_model(name)``
looks a model up by name; ``MODELS`` lists the names.  One module per plant family:
``two_link``, ``cartpole``, ``tora``, ``uncertain`` (thesis Ch. 4, with
``parametric_to_norm_bounded``) and ``benchmarks`` (buck converter, flexible joint).
"""
from __future__ import annotations

from typing import Callable

from ..ts_model import TSModel
from .benchmarks import buck_2rule, flexjoint_2rule
from .cartpole import cartpole4_5rule, cartpole_5rule
from .tora import tora_4rule, tora_si_3rule
from .two_link import two_link_9rule, two_link_plant_25rule
from .uncertain import lee4_4rule, parametric_to_norm_bounded, pendulum_2rule

__all__ = ["MODELS", "get_model", "two_link_9rule", "two_link_plant_25rule", "cartpole_5rule", "cartpole4_5rule",
           "tora_4rule", "tora_si_3rule",
           "pendulum_2rule", "lee4_4rule", "buck_2rule", "flexjoint_2rule", "parametric_to_norm_bounded"]

MODELS: dict[str, Callable[..., TSModel]] = {
    "two_link_9rule": two_link_9rule,
    "two_link_plant_25rule": two_link_plant_25rule,
    "cartpole_5rule": cartpole_5rule,
    "cartpole4_5rule": cartpole4_5rule,
    "tora_4rule": tora_4rule,
    "tora_si_3rule": tora_si_3rule,
    "pendulum_2rule": pendulum_2rule,
    "lee4_4rule": lee4_4rule,
    "buck_2rule": buck_2rule,
    "flexjoint_2rule": flexjoint_2rule,
}


def get_model(name: str, **kwargs) -> TSModel:
    """Build a library model by name (see ``MODELS``)."""
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}; the library has {sorted(MODELS)}")
    return MODELS[name](**kwargs)
