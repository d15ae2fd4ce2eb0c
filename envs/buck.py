"""``TSFuzzy/Buck-v0``: PWM buck converter, averaged model (thesis eq. 2.50), ODE-backed."""

from __future__ import annotations

from typing import Any

from models.plants.buck import Buck

from .presets import apply_scenario
from .ode import OdePlantEnv


class BuckEnv(OdePlantEnv):
    """Buck converter of thesis Sec. 2.5.2 (RK4, 1 us physics, 10 us control, 20 ms episodes).

    ## Action space
    | Num | Action     | Min | Max | Unit |
    |-----|------------|-----|-----|------|
    | 0   | duty ratio | 0   | 1   | --   |

    ## Observation space
    ``Box(-inf, inf, (2,) or (4,), float64)``:

    | Num | Observation               | Unit |
    |-----|---------------------------|------|
    | 0   | x1: inductor current i_L  | A    |
    | 1   | x2: capacitor voltage v_C | V    |
    | 2-3 | reference (if set)        | A, V |

    ## Perturbations
    Parameters ``"V_in"`` (nominal 30 V; the thesis' [27, 33] V is
    ``perturbation={"scale_range": {"V_in": (0.9, 1.1)}}``) and ``"R"``.  Reference preset
    ``"buck_setpoint"`` (constant x_d = [2 A, 12 V]); scenario ``"thesis_2.5.2"``.

    ## Termination
    Outside i_L in [0, 4] A (the premise range of the thesis' model; the averaged model needs
    continuous conduction) or v_C in [0, 40] V; truncation at ``t_final``.
    """

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(Buck.name, scenario, params, kwargs)
        super().__init__(Buck(params), **kwargs)
