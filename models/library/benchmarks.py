"""Two-rule benchmarks: the buck converter (thesis eq. 2.50) and the flexible joint (seed 001)."""
from __future__ import annotations

import math

import numpy as np

from ..fuzzy import Premise, RuleBase, SectorWeight
from ..ts_model import Domain, TSModel
from ..uncertainty import NormBounded

PI = math.pi


def buck_2rule(Vin: float = 30.0) -> TSModel:
    """PWM buck converter, thesis eq. (2.50) and the identified model of Sec. 2.5.2.

    x = [i_L (A), v_C (V)], u = duty ratio.  A_1 = A_2 = 1e3 [[0, -10.14], [4.938, -0.823]]
    (= [[0, -1/L], [1/C, -1/(RC)]]), B_1 = [301.68e3, 0], B_2 = [312.64e3, 0],
    delta B_1 = [211.5, 0], delta B_2 = [209.9, 0] as printed; the affine term
    a0 = [-V_D/L, 0] of eq. (2.50).  Memberships N1 = (x1 - x1_min)/(x1_max - x1_min),
    N2 = 1 - N1.  The bounds of x1 are not printed: B_i = (Vin + V_D - R_M x1)/L at
    Vin = 30 V gives x1 = 4.0 A for B_1 and x1 = 0 for B_2, so [x1_min, x1_max] = [0, 4] A.
    """
    from ..plants.buck import BuckParams
    from ..printed.thesis_2_5 import BUCK_A, BUCK_B, BUCK_DB  # eq. (2.50) as printed

    p = BuckParams()
    L, RM, VD = p.L, p.R_M, p.V_D

    x1_max = (Vin + VD - BUCK_B[0] * L) / RM
    A = np.tile(BUCK_A, (2, 1, 1))
    B = np.array([[[BUCK_B[0]], [0.0]], [[BUCK_B[1]], [0.0]]])
    nb = NormBounded.from_interval_bounds(np.zeros((2, 2, 2)),
                                          np.array([[[BUCK_DB[0]], [0.0]], [[BUCK_DB[1]], [0.0]]]))
    sets = {"N1": SectorWeight(0.0, x1_max), "N2": SectorWeight(0.0, x1_max, complement=True)}
    rb = RuleBase((Premise("iL", 0, sets, domain=(0.0, x1_max)),))
    return TSModel(
        name="buck_2rule", rule_base=rb, A=A, B=B, a0=np.tile([-VD / L, 0.0], (2, 1)), norm_bounded=nb,
        domain=Domain(state=((0.0, x1_max), (0.0, 40.0)), input=((0.0, 1.0),)),
        state_names=("i_L [A]", "v_C [V]"), input_names=("duty [-]",),
        source="thesis eq. (2.50), Sec. 2.5.2 (identified model, Vin in [27, 33] V)",
        meta={"plant": "buck", "params": {"L": L, "C": p.C, "R": p.R, "RM": RM, "VD": VD,
                                           "Vin": Vin, "Vin_range": [27.0, 33.0]}})


def flexjoint_2rule() -> TSModel:
    """Flexible-joint inverted pendulum, the exact two-rule T-S model of seed 001 (eq. 19-22).

    x = [th2, th2', (th2 - th1)/eps^2, (th2' - th1')/eps], u = rotor torque (N m).  With
    sin x1 = (sin x1 / x1) x1, rule 1 (F1, mu1 = sin x1 / x1, Fig. 2) has sin x1/x1 = 1 and
    rule 2 (F2, mu2 = 1 - mu1) has 0: A1 = [[0,1,0,0],[7.35,0,-1.5,-2.25],[0,0,0,10],
    [73.5,0,-35,-52.5]], A2 = A1 without the gravity column, B1 = B2 = [0,0,0,-10]
    (recovered parameters, ``models.plants.flexjoint``).  Exact on x1 in [-pi, pi], where
    sin x1/x1 is in [0, 1].
    """
    from ..plants.flexjoint import ts_matrices
    A1, A2, B = ts_matrices()
    sets = {"F1": SectorWeight(0.0, 1.0), "F2": SectorWeight(0.0, 1.0, complement=True)}
    rb = RuleBase((Premise("sinc_x1", 0, sets, transform="sinc", domain=(0.0, 1.0)),))
    inf = math.inf
    return TSModel(
        name="flexjoint_2rule", rule_base=rb, A=np.array([A1, A2]), B=np.array([B, B]),
        domain=Domain(state=((-PI, PI), (-inf, inf), (-inf, inf), (-inf, inf))),
        state_names=("th2 [rad]", "th2dot [rad/s]", "(th2-th1)/eps^2 [rad]", "(th2dot-th1dot)/eps [rad/s]"),
        input_names=("u [N m]",),
        source="seed 001 eq. (19)-(22), rules of Fig. 2 (mu1 = sin x1/x1), recovered parameters",
        meta={"plant": "flexjoint", "params": {"I1": 1.0, "I2": 4.0 / 3.0, "m": 1.0, "l": 1.0, "g": 9.8,
                                                "beta_s": 2.0, "beta_d": 3.0, "eps": 0.1}})
