"""Four-state uncertain example of thesis eq. (4.30) (Sec. 4.3.5 and 4.5.1), an ODE plant.

Seed equations (w = [w1, w2] enters through D, see :data:`D`)::

    x1' = x2 + (1 + d2) sin x3 + [(1 + d1) x1^2 + 1] u
    x2' = (1 + 0.5 d1) x1 + (2 + d1) x2 + 0.75 d1 x3 + 0.1 w1
    x3' = (1 + d1) x1^2 x2 + x1
    x4' = (1 + d2) sin x3 + 0.1 w2
    y   = 0.1 x2 + 0.1 x4

with the time-varying uncertainties ``d1 = a_d1 sin(t/2)/sqrt(8)``, ``d2 = a_d2 cos(t/2)/2``
(Sec. 4.3.5; ``a_d1 = a_d2 = 1`` in Sec. 4.5.1).  ``D = [[0, 0], [0.1, 0], [0, 0], [0, 0.1]]``
(the D_i of Sec. 4.5.1).

Operating domain.  The text says ``x1 in [-a, a], x2 in [-b, b]`` with a = 0.8, b = 0.6, but
the rules have premises on x1 and x3 and the uncertain matrices use ``a^2`` (from ``x1^2``) and
``sin(b)/b`` in the x3 column (from ``sin x3``), so the bound b belongs to x3: the domain used
here is ``x1 in [-a, a]``, ``x3 in [-b, b]`` (x2, x4 unbounded).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..validate import positive
from .common import OdePlant

#: Disturbance input matrix of Sec. 4.5.1 (w1 into x2', w2 into x4').
D = np.array([[0.0, 0.0], [0.1, 0.0], [0.0, 0.0], [0.0, 0.1]])

_SQRT8 = math.sqrt(8.0)


@dataclasses.dataclass(frozen=True)
class Lee4Params:
    """Parameters of example (4.30).

    Attributes
    ----------
    a_d1, a_d2 : float
        Amplitudes of the uncertainties d1, d2 (1 in Sec. 4.5.1; Fig. 4.1 sweeps 1..3, 1..2).
    a, b : float
        Domain bounds |x1| <= a = 0.8, |x3| <= b = 0.6 (Sec. 4.3.5, module docstring).
    u_max : float
        Input limit (100; the seed gives none).
    """

    a_d1: float = 1.0
    a_d2: float = 1.0
    a: float = 0.8
    b: float = 0.6
    u_max: float = 100.0


def uncertainties(t: float, p: Lee4Params = Lee4Params()) -> tuple[float, float]:
    """``(d1(t), d2(t)) = (a_d1 sin(t/2)/sqrt(8), a_d2 cos(t/2)/2)``."""
    return p.a_d1 * math.sin(0.5 * t) / _SQRT8, p.a_d2 * math.cos(0.5 * t) / 2.0


def dynamics(x: np.ndarray, u: float, t: float = 0.0, p: Lee4Params = Lee4Params()) -> np.ndarray:
    """Eq. (4.30) without the disturbance term (the environment adds ``D w``)."""
    x1, x2, x3, _ = (float(v) for v in x)
    u = float(np.asarray(u).reshape(-1)[0])
    d1, d2 = uncertainties(t, p)
    s3 = math.sin(x3)
    return np.array(
        [
            x2 + (1.0 + d2) * s3 + ((1.0 + d1) * x1 * x1 + 1.0) * u,
            (1.0 + 0.5 * d1) * x1 + (2.0 + d1) * x2 + 0.75 * d1 * x3,
            (1.0 + d1) * x1 * x1 * x2 + x1,
            (1.0 + d2) * s3,
        ]
    )


class Lee4(OdePlant):
    """Example (4.30) of the thesis as an ODE plant; state x1..x4, scalar input u."""

    name = "lee4"
    state_labels = ("x1", "x2", "x3", "x4")
    state_units = ("-", "-", "-", "-")
    input_labels = ("u",)
    input_units = ("-",)
    params_type = Lee4Params
    perturbable = ("a_d1", "a_d2")
    default_physics_dt = 1e-3
    default_control_dt = 1e-2
    default_t_final = 15.0
    D = D

    def _validate(self, p: Lee4Params) -> None:
        super()._validate(p)
        for k in ("a", "b", "u_max"):
            positive(f"lee4 parameter {k}", getattr(p, k))

    @property
    def domain(self) -> np.ndarray:
        p, inf = self.params, np.inf
        return np.array([[-p.a, p.a], [-inf, inf], [-p.b, p.b], [-inf, inf]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        return dynamics(x, u, t, self.params)

    def output(self, x) -> float:
        """``y = 0.1 x2 + 0.1 x4`` (eq. 4.30)."""
        return 0.1 * float(x[1]) + 0.1 * float(x[3])
