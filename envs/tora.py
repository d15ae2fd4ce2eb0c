"""``TSFuzzy/TORA-v0``: translational oscillator with rotational actuator (thesis eq. 2.52)."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.tora import Tora

from .mujoco_env import MujocoPlantEnv
from .presets import apply_scenario


class ToraEnv(MujocoPlantEnv):
    """TORA on MuJoCo, horizontal plane; default parameters give eps = 0.1 and unit scales.

    ## Description
    With the default :class:`~models.plants.tora.ToraParams` the time, length and torque scales
    of the normalization are exactly 1, so observation and action *are* the normalized variables
    of eq. (2.52) (see :mod:`models.plants.tora`).  A controller designed on the transformed
    system (2.54) converts its ``v`` with :func:`models.plants.tora.torque_from_v`.

    ## Action Space
    | Num | Action       | Min | Max | Actuator (MJCF) | Unit |
    |-----|--------------|-----|-----|-----------------|------|
    | 0   | rotor torque | -50 | 50  | ``torque``      | N m  |

    ## Observation Space
    ``Box(-inf, inf, (4,) or (8,), float64)``:

    | Num | Observation             | Joint (MJCF) | Unit  |
    |-----|-------------------------|--------------|-------|
    | 0   | x1: cart position       | ``slider``   | m     |
    | 1   | x2: cart velocity       | ``slider``   | m/s   |
    | 2   | x3: rotor angle         | ``rotor``    | rad   |
    | 3   | x4: rotor rate          | ``rotor``    | rad/s |
    | 4-7 | reference (if set)      | --           |       |

    ## Perturbations
    Bodies ``"cart"``, ``"rotor"`` (its inertia I scales along), ``"proof_mass"``; the analytic
    eps and scales follow (``env.unwrapped.current_plant()``).  Scenario ``"thesis_2.5.3"``
    (x(0) = [1, 0, 0, 0], 100 s).

    ## Episode End
    Rotor angle outside [-pi, pi] (the rules of Sec. 2.5.3) or MuJoCo instability; truncation
    at ``t_final`` (100 s by default).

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
    | ``params`` | ``ToraParams()`` | plant parameters (:mod:`models.plants.tora`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 ms, 5 ms, 100 s | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    | ``width``, ``height``, ``render_quality`` | 480, 480, ``"full"`` | ``render_mode="rgb_array"`` frames |
    """

    default_t_final = 100.0

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(Tora.name, scenario, params, kwargs)
        super().__init__(Tora(params), **kwargs)
