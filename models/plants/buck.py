"""PWM buck converter, averaged model: thesis eq. (2.50)-(2.51) (Sec. 2.5.2), an ODE plant.

Seed equations, ``x = [i_L, v_C]``, ``u = d_u`` the duty ratio::

    i_L' = -v_C/L - (R_M i_L - V_in - V_D) u / L - V_D / L
    v_C' = i_L/C - v_C/(R C)

Parameters (Sec. 2.5.2): ``R_M = 0.27 ohm`` (MOSFET on-resistance), ``V_D = 0.82 V`` (diode forward
voltage), ``L = 0.09858 mH``, ``C = 0.2025 mF``, ``R = 6 ohm``, ``V_in`` uncertain in [27, 33] V
(nominal 30 V: the thesis' ``B2 = 312.64e3 = (V_in + V_D)/L`` at ``i_L = 0`` needs V_in = 30;
``B1 = 301.68e3`` is the value at the premise bound ``i_L = 4 A``).

Time scale: the LC resonance is ``1/sqrt(L C) = 7.1e3 rad/s``, hence the 1 us physics step and
10 us control period by default.  The averaged model is valid in continuous conduction
(``i_L >= 0``); the operating domain is the premise range ``i_L in [0, 4] A`` of the thesis'
two-rule model and ``v_C in [0, 40] V``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..validate import positive
from .common import OdePlant


@dataclasses.dataclass(frozen=True)
class BuckParams:
    """Parameters of the PWM buck converter (SI units, thesis Sec. 2.5.2)."""

    R_M: float = 0.27
    V_D: float = 0.82
    L: float = 0.09858e-3
    C: float = 0.2025e-3
    R: float = 6.0
    V_in: float = 30.0
    i_max: float = 4.0
    v_max: float = 40.0


def dynamics(x: np.ndarray, u: float, p: BuckParams = BuckParams()) -> np.ndarray:
    """Eq. (2.50): ``[i_L', v_C']`` for duty ratio ``u``."""
    iL, vC = float(x[0]), float(x[1])
    u = float(np.asarray(u).reshape(-1)[0])
    return np.array(
        [
            -vC / p.L - (p.R_M * iL - p.V_in - p.V_D) * u / p.L - p.V_D / p.L,
            iL / p.C - vC / (p.R * p.C),
        ]
    )


def identification_data(p: BuckParams = BuckParams(), v_in: tuple[float, float] = (27.0, 33.0),
                        n: tuple[int, int, int] = (9, 9, 11)) -> tuple[np.ndarray, ...]:
    """The identification data of Sec. 2.5.2: a grid of ``n`` points of (i_L, v_C, u) over
    [0, i_max] x [0, v_max] x [0, 1], the enclosure of i_L' of eq. (2.50) over ``V_in`` in ``v_in``
    (``models.interval.bounds``) and v_C' (no uncertain parameter: its bounds coincide).  Returns
    ``(X, U, lo, hi)``: X (N, 2), U (N, 1), lo and hi (N, 2), the input of ``identify_ts``."""
    import itertools

    from ..interval import bounds

    G = np.array(list(itertools.product(np.linspace(0, p.i_max, n[0]), np.linspace(0, p.v_max, n[1]),
                                        np.linspace(0, 1, n[2]))))

    def g1(v, par):
        (x1, x2, u), (vin,) = v, par
        return -x2 / p.L - (p.R_M * x1 - vin - p.V_D) * u / p.L - p.V_D / p.L

    lo, hi = bounds(g1, G.T, [v_in])
    f2 = G[:, 0] / p.C - G[:, 1] / (p.R * p.C)
    return G[:, :2], G[:, 2:], np.c_[lo, f2], np.c_[hi, f2]


def feedforward_duty(x_d: np.ndarray, x: np.ndarray, p: BuckParams = BuckParams()) -> float:
    """Feed-forward term of eq. (2.51): ``(x2d + V_D)/(V_in + V_D + R_M x1)`` as printed.

    (The steady state of eq. 2.50 is ``u = (x2d + V_D)/(V_in + V_D - R_M x1d)``; the printed
    ``+ R_M x1`` is kept as written.)
    """
    return (float(x_d[1]) + p.V_D) / (p.V_in + p.V_D + p.R_M * float(x[0]))


class Buck(OdePlant):
    """PWM buck converter (thesis eq. 2.50); state ``[i_L, v_C]``, input duty ratio in [0, 1]."""

    name = "buck"
    state_labels = ("x1: inductor current i_L", "x2: capacitor voltage v_C")
    state_units = ("A", "V")
    input_labels = ("u: duty ratio",)
    input_units = ("-",)
    params_type = BuckParams
    perturbable = ("V_in", "R")
    default_physics_dt = 1e-6
    default_control_dt = 1e-5
    default_t_final = 0.02

    def _validate(self, p: BuckParams) -> None:
        super()._validate(p)
        for k in ("R_M", "V_D", "L", "C", "R", "V_in", "i_max", "v_max"):
            positive(f"buck parameter {k}", getattr(p, k))

    @property
    def u_low(self) -> np.ndarray:
        return np.array([0.0])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([1.0])

    @property
    def domain(self) -> np.ndarray:
        return np.array([[0.0, self.params.i_max], [0.0, self.params.v_max]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        return dynamics(x, u, self.params)
