"""The two-link manipulator's T-S models: thesis Sec. 3.5.1 (9 rules) and the plant's own equations (25 rules)."""
from __future__ import annotations

import math

import numpy as np

from ..fuzzy import Premise, RuleBase, Triangular
from ..ts_model import Domain, TSModel

PI = math.pi


def _three_sets(c: float) -> dict:
    """Fig. 3.3 / Sec. 5.7.1: shoulders at -c and c, a triangle about zero."""
    return {"neg": Triangular(None, -c, 0.0), "zero": Triangular(-c, 0.0, c), "pos": Triangular(0.0, c, None)}


def two_link_9rule() -> TSModel:
    """Two-link manipulator, 9-rule T-S model of thesis Sec. 3.5.1 (from Tseng et al. [92]).

    States x = [q1, q1dot, q2, q2dot] (rad, rad/s), inputs u = [tau1, tau2] (N m),
    m1 = m2 = 1 kg, l1 = l2 = 1 m.  Rule i = (x1 about c_a, x3 about c_b) with
    c in (-pi/2, 0, pi/2), x1 slowest (rule 1 = (-pi/2, -pi/2), rule 9 = (pi/2, pi/2)); the
    triangular memberships of Fig. 3.3 with shoulders beyond +-pi/2.  A_1..A_9, B_1..B_9 as
    printed on thesis pp. 56-57; C_i = [[1,0,0,0],[0,0,1,0]].  The B_i equal [0; M(q)^-1]
    rows of eq. (3.52) at the rule centres (checked in the tests).  Domain: q1, q2 in
    [-pi/2, pi/2]; the thesis states no velocity or torque bounds.
    """
    rows = {  # (row 2, row 4) of A_i
        1: ([5.927, -0.001, -0.315, -8.4e-6], [-6.859, 0.002, 3.155, 6.2e-6]),
        2: ([3.0428, -0.001, 0.1791, -0.0002], [3.5436, 0.0313, 2.5611, 1.14e-5]),
        3: ([6.2728, 0.003, 0.4339, -0.0001], [9.1041, 0.0158, -1.0574, -3.2e-5]),
        4: ([6.4535, 0.0017, 1.243, 0.0002], [-3.187, -0.031, 5.191, -1.8e-5]),
        5: ([11.1336, 0.0, -1.8145, 0.0], [-9.0918, 0.0, 9.1638, 0.0]),
        6: ([6.1702, -0.001, 1.6870, -0.0002], [-2.3559, 0.0314, 4.5298, 1.1e-5]),
        7: ([6.1206, -0.0041, 0.6205, 0.0001], [8.8794, -0.0193, -1.0119, 4.4e-5]),
        8: ([3.6421, 0.0018, 0.0721, 0.0002], [2.4290, -0.031, 2.9832, -1.9e-5]),
        9: ([6.293, -0.001, -0.218, -1.2e-5], [-7.464, 0.0024, 3.2693, 9.2e-6]),
    }
    A = []
    for i in range(1, 10):
        a = np.zeros((4, 4))
        a[0, 1] = a[2, 3] = 1.0
        a[1], a[3] = rows[i]
        A.append(a)
    b_same = [[0, 0], [1, -1], [0, 0], [-1, 2]]     # cos(q1 - q2) = +1
    b_half = [[0, 0], [0.5, 0], [0, 0], [0, 1]]     # cos(q1 - q2) = 0
    b_opp = [[0, 0], [1, 1], [0, 0], [1, 2]]        # cos(q1 - q2) = -1
    B = [b_same, b_half, b_opp, b_half, b_same, b_half, b_opp, b_half, b_same]
    sets = _three_sets(PI / 2)
    rb = RuleBase((Premise("x1", 0, sets, domain=(-PI / 2, PI / 2)),
                   Premise("x3", 2, sets, domain=(-PI / 2, PI / 2))))
    C = [np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])] * 9
    inf = math.inf
    return TSModel(
        name="two_link_9rule", rule_base=rb, A=np.array(A), B=np.array(B, dtype=float), C=np.array(C),
        domain=Domain(state=((-PI / 2, PI / 2), (-inf, inf), (-PI / 2, PI / 2), (-inf, inf))),
        state_names=("q1 [rad]", "q1dot [rad/s]", "q2 [rad]", "q2dot [rad/s]"),
        input_names=("tau1 [N m]", "tau2 [N m]"),
        source="thesis Sec. 3.5.1, A_1..A_9, B_1..B_9, Fig. 3.3 (Tseng, Chen, Uang 2001)",
        meta={"plant": "two_link", "params": {"m1": 1.0, "m2": 1.0, "l1": 1.0, "l2": 1.0, "g": 9.81}})


def two_link_plant_25rule(m1: float = 1.0, m2: float = 1.0, sets: int = 5) -> TSModel:
    """Two-link manipulator, T-S model of the plant's own equations (the MJCF's dynamics, not the
    thesis's table): ``sets`` x ``sets`` rules on (q1, q2) in [-pi/2, pi/2] (default 5 x 5 = 25).

    The Lagrangian equations of :mod:`models.plants.two_link` without the Coriolis terms are
    exactly x' = A(q) x + B(q) u with (sector form of gravity, sinc q = sin q / q)::

        A(q) = [[0, 1, 0, 0], M(q)^-1 [[G1 sinc q1, 0, 0, 0]], [0, 0, 0, 1], M(q)^-1 [[0, 0, G2 sinc q2, 0]]],
        B(q) = [0; M(q)^-1]  (rows 2 and 4),   G1 = (m1 + m2) g l1,  G2 = m2 g l2,

    and rule (a, b) takes A, B at the grid node (q1, q2) = (c_a, c_b); the triangular memberships
    on the node grid blend them bilinearly.  What the model leaves out -- the Coriolis terms
    m2 l1 l2 sin(q1 - q2) q_k'^2 and the interpolation error between nodes -- enters the input
    rows only (B is invertible there), so it is a torque-equivalent mismatch that a certificate
    bounds and a run measures (``controllers.lmi.saturated_tracking``).  ``m1``, ``m2``: the
    masses the model is built for (kg; e.g. the centre of a mass box).
    """
    from ..plants.two_link import TwoLinkParams, ts_coefficients

    if int(sets) != sets or sets < 2:
        raise ValueError(f"sets must be an integer >= 2, got {sets!r}")
    p = TwoLinkParams(m1=float(m1), m2=float(m2))
    c = np.linspace(-PI / 2, PI / 2, int(sets))
    names = [f"c{k + 1}" for k in range(len(c))]
    sets_ = {nm: Triangular(None if k == 0 else c[k - 1], c[k], None if k == len(c) - 1 else c[k + 1])
             for k, nm in enumerate(names)}
    rb = RuleBase((Premise("x1", 0, sets_, domain=(-PI / 2, PI / 2)),
                   Premise("x3", 2, sets_, domain=(-PI / 2, PI / 2))))
    AB = [ts_coefficients(a, b, p) for a in c for b in c]
    inf = math.inf
    return TSModel(
        name=f"two_link_plant_{len(c) ** 2}rule", rule_base=rb, A=np.array([a for a, _ in AB]),
        B=np.array([b for _, b in AB]),
        domain=Domain(state=((-PI / 2, PI / 2), (-inf, inf), (-PI / 2, PI / 2), (-inf, inf))),
        state_names=("q1 [rad]", "q1dot [rad/s]", "q2 [rad]", "q2dot [rad/s]"),
        input_names=("tau1 [N m]", "tau2 [N m]"),
        source=("models.plants.two_link equations (Lagrange, absolute angles) without Coriolis terms, "
                f"sector form at a {len(c)} x {len(c)} node grid on [-pi/2, pi/2]^2"),
        meta={"plant": "two_link", "params": {"m1": p.m1, "m2": p.m2, "l1": p.l1, "l2": p.l2, "g": p.g}})
