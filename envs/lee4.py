"""``TSFuzzy/Lee4-v0``: the uncertain four-state example of thesis eq. (4.30), ODE-backed."""

from __future__ import annotations

from typing import Any

from models.plants.lee4 import Lee4

from .presets import apply_scenario
from .ode import OdePlantEnv


class Lee4Env(OdePlantEnv):
    """Example (4.30) with d1 = a_d1 sin(t/2)/sqrt(8), d2 = a_d2 cos(t/2)/2 (RK4, 1 ms / 10 ms).

    ## Action space
    | Num | Action | Min  | Max | Unit |
    |-----|--------|------|-----|------|
    | 0   | u      | -100 | 100 | --   |

    ## Observation space
    ``Box(-inf, inf, (4,) or (8,), float64)``: x1, x2, x3, x4 of eq. (4.30), then the
    reference state if a reference model is set.

    ## Perturbations and disturbances
    Perturbable parameters ``"a_d1"``, ``"a_d2"`` (nominal 1).  Disturbance preset
    ``"thesis_4.5.1"``: unit square waves of period 1 s for t <= 5 s into x2' and x4' through
    D = [[0, 0], [0.1, 0], [0, 0], [0, 0.1]].  Scenarios ``"thesis_4.5.1"`` (x(0) = 0, with the
    square waves) and ``"thesis_4.5.1_x0"`` (x(0) = [0.8, 0.1, -0.1, -0.5]).

    ## Termination
    Outside |x1| <= 0.8, |x3| <= 0.6 (Sec. 4.3.5; see :mod:`models.plants.lee4` for why the
    bound b applies to x3); truncation at ``t_final`` (15 s by default).
    """

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(Lee4.name, scenario, params, kwargs)
        super().__init__(Lee4(params), **kwargs)
