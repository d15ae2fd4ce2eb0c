"""``TSFuzzy/MJCF-v0``: any MuJoCo model as a plant, from a plant spec
(:mod:`models.plants.mjcf_spec`: the MJCF file, the state map, the inputs, the operating point,
the control period, the domain and the input limits).

    env = gymnasium.make("TSFuzzy/MJCF-v0", plant="runs/pend.plant.json", delay=0.02,
                         perturbation={"scale": {"pole": 1.2}})

The scripts take the spec file in place of an env id (``python scripts/rollout.py
runs/pend.plant.json --design d.json``; :mod:`envs.targets`).  The env is a
:class:`~envs.mujoco_env.MujocoPlantEnv` like the hand-written ones, so every injection (mass
scaling by body name, actuator delay, disturbances, measurement noise, references, schedules),
the certificates, rendering and the vector env are the same code; on the project's own
cart-pole MJCF it equals ``TSFuzzy/CartPole-v0`` step for step (``tests/envs/test_mjcf_env.py``).
Its defaults are the spec's: control period, physics step, episode length, x(0) = the operating
point.
"""
from __future__ import annotations

from typing import Any

import numpy as np

from tsfuzzy.models.plants.mjcf_spec import MjcfPlant, load_plant_spec

from .mujoco_env import MujocoPlantEnv

__all__ = ["MjcfEnv", "default_plant_spec"]


def default_plant_spec() -> dict:
    """The plant ``gym.make("TSFuzzy/MJCF-v0")`` builds without ``plant=``: the project's own
    cart-pole MJCF (``models/mjcf/cartpole.xml``) with ``TSFuzzy/CartPole-v0``'s layout (pole angle
    and rate, then the cart as extras; 5 ms control, 1 ms physics, 20 s, the seed's domain)."""
    import math

    from tsfuzzy.models.plants.common import MJCF_DIR

    return {"format": "tsfuzzy-plant/1", "name": "mjcf:cartpole", "mjcf": str(MJCF_DIR / "cartpole.xml"),
            "state": ["q:hinge", "v:hinge"], "extras": ["q:slider", "v:slider"], "inputs": ["force"],
            "control_dt": 0.005, "physics_dt": 0.001, "domain": [[-math.pi / 3, math.pi / 3], [-4.0, 4.0]],
            "t_final": 20.0, "source": "the project's cart-pole MJCF (TSFuzzy/CartPole-v0's layout)"}


class MjcfEnv(MujocoPlantEnv):
    """A plant spec (module docstring) on MuJoCo.

    ## Action Space
    ``Box(input_limits)`` of the spec (default the actuators' ``ctrlrange``), the actuators'
    ``ctrl``; ``normalize_actions=True``: ``Box(-1, 1)`` scaled onto the limits.

    ## Observation Space
    ``[x, extras, x_r]``: the spec's state (``q:JOINT`` / ``v:JOINT`` through its state map),
    the extras, the reference state if a reference model is set.

    ## Episode End
    Outside the spec's domain, on MuJoCo instability; truncation at ``t_final`` (the spec's).

    ## Rewards
    ``-(e' Q e dt + sum_j u_j' R u_j h)`` per control period, e = x - x_r (:mod:`envs.core`;
    with the operating point, e is measured from the origin of the state: give ``Q`` accordingly
    or read ``info["x"]``).

    ## Arguments
    ``plant``: the spec (file path, dict or :class:`~models.plants.mjcf_spec.PlantSpec`; default
    :func:`default_plant_spec`, the project's cart-pole MJCF); the other keywords are those of
    every testbed env (:class:`envs.core.TSFuzzyEnv`).
    """

    def __init__(self, plant: Any = None, scenario: str | None = None, params: Any = None, **kwargs: Any) -> None:
        if plant is None:
            plant = default_plant_spec()
        if scenario is not None:
            raise ValueError(f"an MJCF plant has no scenarios, got scenario={scenario!r}")
        if params:
            raise ValueError(f"an MJCF plant has no parameters (its physics is the MJCF file), got params={params!r}")
        p = plant if isinstance(plant, MjcfPlant) else MjcfPlant(load_plant_spec(plant))
        self.default_physics_dt = p.physics_dt
        self.default_control_dt = p.control_dt
        self.default_t_final = float(p.spec.t_final)
        super().__init__(p, **kwargs)

    def _backend_disturbance(self, dist):
        rt = super()._backend_disturbance(dist)
        if rt.vel_D is not None and int(self.model.opt.integrator) != 0:
            raise ValueError(f"{self.plant.name}: a disturbance on the velocity states needs MuJoCo's Euler integrator "
                             "(mj_step1/mj_step2); this MJCF uses another one")
        return rt

    @property
    def operating_point(self) -> tuple[np.ndarray, np.ndarray] | None:
        return self.plant.operating_point
