"""``TSFuzzy/FlexJoint-v0``: flexible-joint inverted pendulum (seed 001 eq. 17-22)."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.flexjoint import FlexJoint

from .mujoco_env import MujocoPlantEnv
from .presets import apply_scenario


class FlexJointEnv(MujocoPlantEnv):
    """Flexible-joint inverted pendulum on MuJoCo (rotor + pendulum on a compliant shaft).

    ## Description
    Parameters are the reading recovered from seed 001's surviving digits
    (:mod:`models.plants.flexjoint`): I1 = 1, I2 = 4/3, m = l = 1, beta_s = 2, beta_d = 3,
    eps = 0.1, g = 9.8.

    ## Action Space
    | Num | Action       | Min | Max | Actuator (MJCF) | Unit |
    |-----|--------------|-----|-----|-----------------|------|
    | 0   | rotor torque | -20 | 20  | ``torque``      | N m  |

    ## Observation Space
    ``Box(-inf, inf, (4,) or (8,), float64)``:

    | Num | Observation                        | Joint (MJCF)             | Unit  |
    |-----|------------------------------------|--------------------------|-------|
    | 0   | x1 = th2, pendulum angle (upright) | ``rotor`` + ``shaft``    | rad   |
    | 1   | x2 = th2'                          | ``rotor`` + ``shaft``    | rad/s |
    | 2   | x3 = (th2 - th1)/eps^2             | ``shaft``                | rad   |
    | 3   | x4 = (th2' - th1')/eps             | ``shaft``                | rad/s |
    | 4-7 | reference (if set)                 | --                       |       |

    ## Perturbations
    Bodies ``"rotor"`` (I1 scales along) and ``"pendulum"`` (m and I2).  Scenario
    ``"seed001"`` (x(0) = [1, 0, 0, 0], 10 s).

    ## Episode End
    Pendulum angle outside [-pi, pi] or MuJoCo instability; truncation at ``t_final``
    (10 s by default).

    ## Rewards
    ``-(e' Q e dt + sum_j u_j' R u_j h)`` per control period ``dt`` (:mod:`envs.core`): the
    guaranteed-cost integrand with ``e = x - x_r`` (``x_r = 0`` without a reference) and the
    applied input over each physics step ``h``; ``info["cost"]`` is its negative.

    ## Starting State
    ``x0`` (default zero; a scenario's or ``reset(options={"x0": ...})`` otherwise) plus uniform
    noise of half-width ``init_noise`` on every state (0.01 with ``gym.make``, 0 in the testbed).

    ## Arguments
    | Argument | Default | Meaning |
    |----------|---------|---------|
    | ``params`` | ``FlexJointParams()`` | plant parameters (:mod:`models.plants.flexjoint`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 ms, 5 ms, 10 s | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    | ``width``, ``height``, ``render_quality`` | 480, 480, ``"full"`` | ``render_mode="rgb_array"`` frames |
    """

    default_t_final = 10.0

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(FlexJoint.name, scenario, params, kwargs)
        super().__init__(FlexJoint(params), **kwargs)
