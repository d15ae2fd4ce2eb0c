"""``TSFuzzy/Buck-v0``: PWM buck converter, averaged model (thesis eq. 2.50), ODE-backed."""

from __future__ import annotations

from typing import Any

from tsfuzzy.models.plants.buck import Buck

from .ode import OdePlantEnv
from .presets import apply_scenario


class BuckEnv(OdePlantEnv):
    """Buck converter of thesis Sec. 2.5.2 (RK4, 1 us physics, 10 us control, 20 ms episodes).

    ## Action Space
    | Num | Action     | Min | Max | Unit |
    |-----|------------|-----|-----|------|
    | 0   | duty ratio | 0   | 1   | --   |

    ## Observation Space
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

    ## Episode End
    Outside i_L in [0, 4] A (the premise range of the thesis' model; the averaged model needs
    continuous conduction) or v_C in [0, 40] V; truncation at ``t_final``.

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
    | ``params`` | ``BuckParams()`` | plant parameters (:mod:`models.plants.buck`; dataclass or dict) |
    | ``scenario`` | None | a seed's set-up (:data:`envs.presets.SCENARIOS`), keywords override it |
    | ``physics_dt``, ``control_dt``, ``t_final`` | 1 us, 10 us, 20 ms | time grid, s |
    | ``perturbation``, ``delay``, ``disturbance``, ``noise``, ``reference`` | none | specs (:mod:`envs.specs`) |
    | ``Q``, ``R`` | I, I | reward weights (scalar, diagonal or matrix) |
    | ``domain`` | the plant's | ``(n_x, 2)`` bounds of the seed states, or False (no domain) |
    | ``x0``, ``init_noise`` | 0, 0.01 | starting state (above) |
    """

    def __init__(self, params: Any = None, scenario: str | None = None, **kwargs: Any) -> None:
        params, kwargs = apply_scenario(Buck.name, scenario, params, kwargs)
        super().__init__(Buck(params), **kwargs)
