"""``TSFuzzy/TwoLink-v0``: two-link manipulator (thesis eq. 3.52 / 5.80, seed 003 eq. 1-2)."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.two_link import TwoLink

from .mujoco_env import MujocoPlantEnv
from .presets import apply_scenario


class TwoLinkEnv(MujocoPlantEnv):
    """Two-link manipulator with point masses on MuJoCo; torques at both joints.

    ## Action Space
    ``Box([-25, -15], [25, 15], (2,), float64)`` (limits of thesis Sec. 5.7.1): the generalized
    forces conjugate to the absolute angles of eq. (3.52).  The MJCF applies ``tau2`` through
    the fixed tendon ``q2_abs`` so that MuJoCo's joint torques are ``T^T tau``.

    | Num | Action | Min | Max | Actuator (MJCF)        | Unit |
    |-----|--------|-----|-----|------------------------|------|
    | 0   | tau1   | -25 | 25  | ``tau1`` (shoulder)    | N m  |
    | 1   | tau2   | -15 | 15  | ``tau2`` (tendon q2_abs)| N m |

    ## Observation Space
    ``Box(-inf, inf, (4,) or (8,), float64)``:

    | Num | Observation                              | Joint (MJCF)               | Unit  |
    |-----|------------------------------------------|----------------------------|-------|
    | 0   | x1 = q1, link 1 angle from upright       | ``shoulder``               | rad   |
    | 1   | x2 = q1'                                 | ``shoulder``               | rad/s |
    | 2   | x3 = q2, link 2 *absolute* angle         | ``shoulder`` + ``elbow``   | rad   |
    | 3   | x4 = q2'                                 | ``shoulder`` + ``elbow``   | rad/s |
    | 4-7 | reference x_r (if reference)             | --                         |       |

    ## Parameters and perturbations
    ``params``: :class:`~models.plants.two_link.TwoLinkParams` (m1 = m2 = 1, l1 = l2 = 1,
    g = 9.81; seed 003 uses g = 9.8).  Perturbable bodies ``"link1"`` (m1), ``"link2"`` (m2).
    Mass schedule ``"thesis_5.7.1"``; disturbances ``"thesis_5.7.1"`` (torques w1, w2) and
    ``"seed003"`` (w1..w4 on all four state equations); references ``"eq3.54"``, ``"eq3.56"``,
    ``"eq5.81"``, ``"seed003"``; scenarios ``"thesis_3.5.1"``, ``"thesis_3.5.1_eq3.56"``,
    ``"thesis_5.7.1"``, ``"seed003_stabilization"`` (24 ms delay), ``"seed003_tracking"``
    (30 ms delay).

    ## Episode End
    Outside q1, q2 in [-pi/2, pi/2] (thesis Sec. 3.5.1) or on MuJoCo instability; truncation
    at ``t_final`` (30 s by default).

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
    | ``params`` | ``TwoLinkParams()`` | plant parameters (:mod:`models.plants.two_link`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 ms, 5 ms, 30 s | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    | ``width``, ``height``, ``render_quality`` | 480, 480, ``"full"`` | ``render_mode="rgb_array"`` frames |
    """

    default_t_final = 30.0

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(TwoLink.name, scenario, params, kwargs)
        super().__init__(TwoLink(params), **kwargs)
