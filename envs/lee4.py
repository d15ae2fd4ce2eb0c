"""``TSFuzzy/Lee4-v0``: the uncertain four-state example of thesis eq. (4.30), ODE-backed."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.lee4 import Lee4

from .ode import OdePlantEnv
from .presets import apply_scenario


class Lee4Env(OdePlantEnv):
    """Example (4.30) with d1 = a_d1 sin(t/2)/sqrt(8), d2 = a_d2 cos(t/2)/2 (RK4, 1 ms / 10 ms).

    ## Action Space
    | Num | Action | Min  | Max | Unit |
    |-----|--------|------|-----|------|
    | 0   | u      | -100 | 100 | --   |

    ## Observation Space
    ``Box(-inf, inf, (4,) or (8,), float64)``: x1, x2, x3, x4 of eq. (4.30), then the
    reference state if a reference model is set.

    ## Perturbations and disturbances
    Perturbable parameters ``"a_d1"``, ``"a_d2"`` (nominal 1).  Disturbance preset
    ``"thesis_4.5.1"``: unit square waves of period 1 s for t <= 5 s into x2' and x4' through
    D = [[0, 0], [0.1, 0], [0, 0], [0, 0.1]].  Scenarios ``"thesis_4.5.1"`` (x(0) = 0, with the
    square waves) and ``"thesis_4.5.1_x0"`` (x(0) = [0.8, 0.1, -0.1, -0.5]).

    ## Episode End
    Outside |x1| <= 0.8, |x3| <= 0.6 (Sec. 4.3.5; see :mod:`models.plants.lee4` for why the
    bound b applies to x3); truncation at ``t_final`` (15 s by default).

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
    | ``params`` | ``Lee4Params()`` | plant parameters (:mod:`models.plants.lee4`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 ms, 10 ms, 15 s | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    """

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(Lee4.name, scenario, params, kwargs)
        super().__init__(Lee4(params), **kwargs)
