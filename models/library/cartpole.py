"""The cart-pole's T-S models: thesis Table 2.1 (5 rules, 2 states) and the one identified from the MJCF (4 states)."""
from __future__ import annotations

import math

import numpy as np

from ..fuzzy import Premise, RuleBase, Triangular
from ..ts_model import Domain, TSModel
from ..uncertainty import NormBounded

PI = math.pi


def cartpole_5rule() -> TSModel:
    """Inverted pendulum on a cart, 5-rule uncertain model of thesis Table 2.1 (Sec. 2.5.1).

    x = [pole angle from upright (rad), its rate (rad/s)], u = force on the cart (N).  Rule i:
    "x1 is about N_i" with N_i about 0, +-pi/12, +-pi/6, +-pi/4, +-pi/3, i.e. triangular sets
    on |x1| centred at those angles (shoulder beyond pi/3).  A_i = [[0, 1], [a_i21, a_i22]],
    B_i = [0, b_i21] (Ch. 3 prints A_i with a zero (1,2) entry; the model is x1dot = x2, as in
    Ch. 2).  The identified bounds |da_i21| <= delta a_i21 etc. become M_i, N_i by eq. (2.35)-
    (2.40) with m = n = sqrt(delta): one scalar term per uncertain entry.  Masses m in [2, 3] kg,
    M in [8, 10] kg; domain x1 in [-pi/3, pi/3], x2 in [-4, 4], u in [-1000, 1000].
    """
    from ..printed.thesis_2_models import TABLE_2_1 as table  # a21, a22, b21, delta a21, delta a22, delta b21

    A = np.array([[[0.0, 1.0], [a21, a22]] for a21, a22, *_ in table])
    B = np.array([[[0.0], [b]] for _, _, b, *_ in table])
    dA = np.array([[[0.0, 0.0], [da21, da22]] for *_, da21, da22, _ in table])
    dB = np.array([[[0.0], [db]] for *_, db in table])
    c = [0.0, PI / 12, PI / 6, PI / 4, PI / 3]
    sets = {"N1": Triangular(None, c[0], c[1])}
    for k in range(1, 4):
        sets[f"N{k + 1}"] = Triangular(c[k - 1], c[k], c[k + 1])
    sets["N5"] = Triangular(c[3], c[4], None)
    rb = RuleBase((Premise("absx1", 0, sets, transform="abs", domain=(0.0, PI / 3)),))
    return TSModel(
        name="cartpole_5rule", rule_base=rb, A=A, B=B, C=np.tile([[[1.0, 0.0]]], (5, 1, 1)),
        norm_bounded=NormBounded.from_interval_bounds(dA, dB),
        domain=Domain(state=((-PI / 3, PI / 3), (-4.0, 4.0)), input=((-1000.0, 1000.0),)),
        state_names=("theta [rad]", "thetadot [rad/s]"), input_names=("F [N]",),
        source="thesis Table 2.1, Sec. 2.5.1; uncertainty form eq. (2.35)-(2.40)",
        meta={"plant": "cartpole", "params": {"m": 2.5, "M": 9.0, "l": 0.5, "g": 9.8,
                                               "m_range": [2.0, 3.0], "M_range": [8.0, 10.0]}})


def cartpole4_5rule() -> TSModel:
    """Inverted pendulum on a cart with the cart's states: a 4-state, 5-rule uncertain model
    identified from the project's MJCF over the seed's mass ranges (thesis Ch. 2 method, LP 2.17).

    x = [pole angle from upright (rad), its rate (rad/s), cart position (m), cart velocity (m/s)]
    -- the env's observation order (seed states, then the extras) --, u = force on the cart (N).
    The seed's model (Table 2.1, :func:`cartpole_5rule`) eliminates the cart; with it the PDC
    law can hold the cart near the middle of the rail.  Rules and memberships as Table 2.1's
    (triangles on |x1| at 0, pi/12, ..., pi/3).  Rows x1' = x2 and s' = s'dot are exact; rows x2'
    and s'' were identified by::

        identify_mujoco(models.plants.cartpole.mjcf(), state=["q:hinge", "v:hinge", "q:slider", "v:slider"],
                        inputs=["force"], domain=[[-pi/3, pi/3], [-4, 4], [-2.4, 2.4], [-3, 3]],
                        input_domain=[[-300, 300]], premises=cartpole_5rule().rule_base,
                        mass_ranges={"pole": (2, 3), "cart": (8, 10)}, samples=4096, method="interval",
                        inflate=0.25)

    (MuJoCo 3 at m in [2, 3] kg, M in [8, 10] kg, the seed's ranges; bands widened by 25 %;
    training and 4096 fresh samples covered, ``tests/models/test_cartpole4_model.py``).  Stored
    here as data: A and B to 6 decimals, the half-widths rounded up to 4.  The x2' row's nominal
    values agree with Table 2.1 (a_i21 17.04 / 16.27, b_i21 -0.1595 / -0.1590 in rule 1).  The
    half-widths become M_i, N_i by eq. (2.35)-(2.40).  Domain: x1 in [-pi/3, pi/3], x2 in [-4, 4],
    the cart on the env's rail |s| <= 2.4 m, |s'| <= 3 m/s, |u| <= 300 N (the identified range).
    """
    table = [  # per rule: (row x2': A, b, delta A, delta b), (row s'': A, b, delta A, delta b)
        (([17.044624, 0.001406, -0.004901, 0.01706], -0.159491, [0.0000, 0.0121, 0.0067, 0.0410], 0.0246),
         ([-1.819593, -0.000916, 0.007765, 0.000971], 0.105561, [0.0069, 0.0003, 0.0082, 0.0155], 0.0156)),
        (([16.475674, 0.001365, -0.022746, -0.030563], -0.151443, [2.1057, 0.1196, 0.0100, 0.0000], 0.0222),
         ([-1.676813, 0.0036, 0.004013, -0.006765], 0.104199, [0.7015, 0.1396, 0.0000, 0.0002], 0.0151)),
        (([15.077615, -0.00427, 0.030025, 0.007863], -0.131231, [1.7953, 0.0293, 0.0000, 0.0000], 0.0199),
         ([-0.841868, -0.002034, 0.010612, 0.016605], 0.100633, [1.1804, 0.0796, 0.0007, 0.0208], 0.0148)),
        (([13.621197, 0.002089, -0.024321, 0.00596], -0.102102, [1.2763, 0.0102, 0.0000, 0.0021], 0.0159),
         ([-0.35773, -0.001765, -0.008235, -0.018593], 0.095806, [1.2538, 0.0143, 0.0000, 0.0003], 0.0147)),
        (([11.988976, -0.094983, 0.002161, 0.001919], -0.0691, [1.0195, 0.0000, 0.0026, 0.0000], 0.0108),
         ([-0.009934, 0.00047, 0.015926, 0.008226], 0.091778, [0.9702, 0.0000, 0.0000, 0.0000], 0.0147)),
    ]
    A, B, dA, dB = [], [], [], []
    for (a2, b2, d2, e2), (a4, b4, d4, e4) in table:
        A.append([[0.0, 1.0, 0.0, 0.0], a2, [0.0, 0.0, 0.0, 1.0], a4])
        B.append([[0.0], [b2], [0.0], [b4]])
        dA.append([[0.0] * 4, d2, [0.0] * 4, d4])
        dB.append([[0.0], [e2], [0.0], [e4]])
    rb = cartpole_5rule().rule_base
    return TSModel(
        name="cartpole4_5rule", rule_base=rb, A=np.array(A), B=np.array(B),
        norm_bounded=NormBounded.from_interval_bounds(np.array(dA), np.array(dB)),
        domain=Domain(state=((-PI / 3, PI / 3), (-4.0, 4.0), (-2.4, 2.4), (-3.0, 3.0)), input=((-300.0, 300.0),)),
        state_names=("theta [rad]", "thetadot [rad/s]", "s [m]", "sdot [m/s]"), input_names=("F [N]",),
        source="identified from the cart-pole MJCF (models/plants/cartpole.py) over m in [2, 3] kg, M in [8, 10] kg "
               "(thesis Ch. 2, LP eq. 2.17; Table 2.1's rules); uncertainty form eq. (2.35)-(2.40)",
        meta={"plant": "cartpole", "params": {"m": 2.5, "M": 9.0, "l": 0.5, "g": 9.8,
                                               "m_range": [2.0, 3.0], "M_range": [8.0, 10.0]},
              "identification": {"mass_ranges": {"pole": [2.0, 3.0], "cart": [8.0, 10.0]},
                                 "input_domain": [[-300.0, 300.0]], "samples": 4096, "inflate": 0.25}})
