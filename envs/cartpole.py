"""``TSFuzzy/CartPole-v0``: inverted pendulum on a cart (thesis eq. 2.47 / 3.58 / 4.81)."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.cartpole import CartPole

from .mujoco_env import MujocoPlantEnv
from .presets import apply_scenario


class CartPoleEnv(MujocoPlantEnv):
    """Cart-pole of thesis Sec. 2.5.1, 3.5.2, 4.5.2 on MuJoCo (uniform rod on a sliding cart).

    ## Action Space
    ``Box(-u_max, u_max, (1,), float64)``; the force on the cart is ``eta * u``.

    | Num | Action              | Min   | Max  | Actuator (MJCF) | Unit                  |
    |-----|---------------------|-------|------|-----------------|-----------------------|
    | 0   | force on the cart u | -1000 | 1000 | ``force``       | N (kN with eta=1000)  |

    ## Observation Space
    ``Box(-inf, inf, (4,) or (6,), float64)``:

    | Num | Observation                          | Joint (MJCF)      | Unit  |
    |-----|--------------------------------------|-------------------|-------|
    | 0   | x1: pole angle from upright          | ``hinge``         | rad   |
    | 1   | x2: pole angular velocity            | ``hinge``         | rad/s |
    | 2   | cart position (extra state)          | ``slider``        | m     |
    | 3   | cart velocity (extra state)          | ``slider``        | m/s   |
    | 4-5 | reference x_r1, x_r2 (if reference)  | --                | rad, rad/s |

    Positive angle: the pole top leans towards +x, the direction of positive force.

    ## Parameters and perturbations
    ``params``: :class:`~models.plants.cartpole.CartPoleParams` (m = 2.5, M = 9, 2l = 1 m,
    g = 9.8, eta = 1, u_max = 1000) or a dict of its fields.  Perturbable bodies: ``"cart"``
    (M) and ``"pole"`` (m).  Mass schedule presets ``"thesis_2.5.1"``, ``"thesis_3.5.2"``;
    disturbance preset ``"thesis_4.5.2"`` (w on x2', realized as a hinge torque); reference
    presets ``"eq2.49"``, ``"eq3.59"``, ``"eq4.82"``; scenarios ``"thesis_2.5.1"``,
    ``"thesis_3.5.2"``, ``"thesis_4.5.2"``.

    ## Episode End
    Outside the operating domain x1 in [-pi/3, pi/3], x2 in [-4, 4] (Sec. 2.5.1), at the end of
    the cart's rail (|cart position| > 2.4 m: "rail: cart at x = ... m beyond ..."; ``rail=`` sets
    the half-length, ``rail=False`` removes it, as the thesis scenarios do) or on MuJoCo
    instability; truncation at ``t_final`` (20 s by default).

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
    | ``params`` | ``CartPoleParams()`` | plant parameters (:mod:`models.plants.cartpole`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 ms, 5 ms, 20 s | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``rail`` | 2.4 | half-length of the cart's rail, m, or False (no rail) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    | ``width``, ``height``, ``render_quality`` | 480, 480, ``"full"`` | ``render_mode="rgb_array"`` frames |
    """

    default_t_final = 20.0

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(CartPole.name, scenario, params, kwargs)
        super().__init__(CartPole(params), **kwargs)
