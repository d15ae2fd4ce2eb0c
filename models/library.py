"""The seeds' published T-S models as data.

Each builder returns a validated ``TSModel`` and cites where its numbers come from ("thesis" is
seed ``000_69ea3b85dbaf11f1.txt``, D. Senthilkumar, IIT Guwahati 2010).  ``get_model(name)``
looks a model up by name; ``MODELS`` lists the names.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .fuzzy import Premise, RuleBase, SectorWeight, Triangular
from .ts_model import Domain, TSModel
from .uncertainty import NormBounded, Parametric

__all__ = ["MODELS", "get_model", "two_link_9rule", "two_link_plant_25rule", "cartpole_5rule", "cartpole4_5rule",
           "tora_4rule", "tora_si_3rule",
           "pendulum_2rule", "lee4_4rule", "buck_2rule", "flexjoint_2rule", "parametric_to_norm_bounded"]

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
    from .plants.two_link import TwoLinkParams, ts_coefficients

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
    from .printed.thesis_2_models import TABLE_2_1 as table  # a21, a22, b21, delta a21, delta a22, delta b21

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


def tora_4rule(a: float = 1.0) -> TSModel:
    """TORA 4-rule uncertain model, thesis Table 2.5 and eq. (2.55)-(2.56) (Sec. 2.5.3).

    States [z1, z2, y1, y2] of the transformed system (2.54); input u.  Rules: 1: y1 about
    +-pi; 2: y1 about +-pi/2; 3: y1 about 0 and y2 about 0; 4: y1 about 0 and y2 about +-a.
    The thesis takes the sets "as defined in [8]" without printing them: here triangles on |y1|
    centred at 0, pi/2, pi and on |y2| at 0 and ``a`` (default a = 1 rad/s, an assumption),
    with shoulders at the ends.  The bounds delta become M, N by eq. (2.35)-(2.40).
    """
    if not a > 0:
        raise ValueError(f"a must be positive, got {a!r}")
    from .printed.thesis_2_models import TABLE_2_5 as table  # a23, a41, a43, b41, d a23, d a41, d a43, d a44, d b41

    A, B, dA, dB = [], [], [], []
    for a23, a41, a43, b41, d23, d41, d43, d44, db41 in table:
        A.append([[0, 1, 0, 0], [-1, 0, a23, 0], [0, 0, 0, 1], [a41, 0, a43, 0]])
        B.append([[0], [0], [0], [b41]])
        dA.append([[0, 0, 0, 0], [0, 0, d23, 0], [0, 0, 0, 0], [d41, 0, d43, d44]])
        dB.append([[0], [0], [0], [db41]])
    y1_sets = {"0": Triangular(None, 0.0, PI / 2), "pi/2": Triangular(0.0, PI / 2, PI),
               "pi": Triangular(PI / 2, PI, None)}
    y2_sets = {"0": Triangular(None, 0.0, a), "a": Triangular(0.0, a, None)}
    rb = RuleBase((Premise("absy1", 2, y1_sets, transform="abs", domain=(0.0, PI)),
                   Premise("absy2", 3, y2_sets, transform="abs")),
                  rules=({"absy1": "pi"}, {"absy1": "pi/2"}, {"absy1": "0", "absy2": "0"},
                         {"absy1": "0", "absy2": "a"}))
    inf = math.inf
    return TSModel(
        name="tora_4rule", rule_base=rb, A=np.array(A, float), B=np.array(B, float),
        norm_bounded=NormBounded.from_interval_bounds(np.array(dA, float), np.array(dB, float)),
        domain=Domain(state=((-inf, inf), (-inf, inf), (-PI, PI), (-inf, inf))),
        state_names=("z1", "z2", "y1 [rad]", "y2 [rad/s]"), input_names=("u",),
        source="thesis Table 2.5, eq. (2.55)-(2.56), Sec. 2.5.3",
        meta={"plant": "tora", "params": {"epsilon": 0.1, "a": a}})


def tora_si_3rule() -> TSModel:
    """TORA in the env's own coordinates: a 3-rule uncertain model identified from the project's
    MJCF over a mass range (thesis Ch. 2 method, LP 2.17), for PDC on the measured state.

    x = [cart position (m), cart velocity (m/s), rotor angle (rad), rotor rate (rad/s)] (the
    SI state of ``TSFuzzy/TORA-v0``, eq. 2.52 at the default parameters), u = rotor torque (N m).
    The thesis designs on the transformed system (2.54) (:func:`tora_4rule`); in the measured
    coordinates the cart is driven by the torque's reaction, -eps cos(x3) u / den, which vanishes
    at x3 = +-pi/2 (a local model there is not stabilizable), so this model keeps the rotor within
    |x3| <= pi/3: triangles on |x3| at 0, pi/6, pi/3.  Rows x1' = x2, x3' = x4 exact; rows x2' and
    x4' identified by::

        identify_mujoco(models.plants.tora.mjcf(), state=["q:slider", "v:slider", "q:rotor", "v:rotor"],
                        inputs=["torque"], domain=[[-1.5, 1.5], [-1.5, 1.5], [-pi/3, pi/3], [-1, 1]],
                        input_domain=[[-3, 3]], premises=<these rules>, samples=4096, method="interval",
                        mass_ranges={"cart": (0.54, 0.66), "proof_mass": (0.19, 0.21)}, inflate=0.3)

    (cart body 0.6 kg +- 10 %, proof mass 0.2 kg +- 5 %; the rotor nominal; bands widened by
    30 %, the most Thm 4.1 still stabilizes (50 % is infeasible at any decay rate); 8192 fresh
    samples covered, ``tests/models/test_cartpole4_model.py``).  Stored here as
    data (A, B to 6 decimals, half-widths rounded up to 4), eq. (2.35)-(2.40) for M_i, N_i.
    """
    th = PI / 3
    table = [  # per rule: (row x2': A, b, delta A, delta b), (row x4': A, b, delta A, delta b)
        (([-1.014504, 0.003989, 0.079199, 0.000415], -0.104563, [0.0879, 0.0091, 0.1100, 0.0015], 0.0148),
         ([0.102824, 0.00011, -0.005184, 0.000082], 1.010171, [0.0138, 0.0006, 0.0277, 0.0014], 0.0024)),
        (([-1.018788, -0.002137, 0.040507, -0.003394], -0.088502, [0.0923, 0.0000, 0.0813, 0.0000], 0.0057),
         ([0.088869, 0.000155, -0.003806, -0.000062], 1.007875, [0.0090, 0.0000, 0.0171, 0.0000], 0.0007)),
        (([-1.005222, -0.001535, 0.043074, 0.003828], -0.05142, [0.0808, 0.0000, 0.0715, 0.0000], 0.0000),
         ([0.052313, -0.000355, -0.001471, -0.000101], 1.002096, [0.0010, 0.0000, 0.0128, 0.0000], 0.0028)),
    ]
    A, B, dA, dB = [], [], [], []
    for (a2, b2, d2, e2), (a4, b4, d4, e4) in table:
        A.append([[0.0, 1.0, 0.0, 0.0], a2, [0.0, 0.0, 0.0, 1.0], a4])
        B.append([[0.0], [b2], [0.0], [b4]])
        dA.append([[0.0] * 4, d2, [0.0] * 4, d4])
        dB.append([[0.0], [e2], [0.0], [e4]])
    sets = {"0": Triangular(None, 0.0, th / 2), "mid": Triangular(0.0, th / 2, th),
            "edge": Triangular(th / 2, th, None)}
    rb = RuleBase((Premise("absx3", 2, sets, transform="abs", domain=(0.0, th)),))
    return TSModel(
        name="tora_si_3rule", rule_base=rb, A=np.array(A), B=np.array(B),
        norm_bounded=NormBounded.from_interval_bounds(np.array(dA), np.array(dB)),
        domain=Domain(state=((-1.5, 1.5), (-1.5, 1.5), (-th, th), (-1.0, 1.0)), input=((-3.0, 3.0),)),
        state_names=("x1 [m]", "x2 [m/s]", "x3 [rad]", "x4 [rad/s]"), input_names=("N [N m]",),
        source="identified from the TORA MJCF (models/plants/tora.py) over cart 0.54-0.66 kg, proof mass "
               "0.19-0.21 kg (thesis Ch. 2, LP eq. 2.17); uncertainty form eq. (2.35)-(2.40)",
        meta={"plant": "tora", "params": {"m_cart": 0.6, "m_cart_range": [0.54, 0.66], "m": 0.2,
                                           "m_range": [0.19, 0.21], "m_rotor": 0.2, "I": 0.95, "e": 0.5, "k": 1.0},
              "identification": {"mass_ranges": {"cart": [0.54, 0.66], "proof_mass": [0.19, 0.21]},
                                 "input_domain": [[-3.0, 3.0]], "samples": 4096, "inflate": 0.3}})


def pendulum_2rule(beta_deg: float = 75.0) -> TSModel:
    """Two-rule inverted pendulum of thesis eq. (4.81) (Sec. 4.5.2, from [93]).

    m = 2 kg, M = 8 kg, a = 1/(m + M), l = 0.5 m, g = 9.8, eta = 1000 (u in kN).
    A01 = [[0, 1], [g/(4l/3 - aml), 0]],  A02 = [[0, 1], [2g/(pi (4l/3 - aml beta^2)), 0]],
    B01 = [0, -eta a/(4l/3 - aml)],       B02 = [0, -eta a beta/(4l/3 - aml beta^2)],
    memberships N1 = cos(x1), N2 = 1 - cos(x1) as printed.  The thesis does not define beta;
    the factor 2/pi is sin(x)/x at 88 deg, the value of the source [93], so beta = cos(88 deg)
    by default.  Parametric terms as printed: A_1i = [[0,0],[4.6757,0]], A_2i = [[0,0],[0,0.813]],
    B_3i = [0, 8.9697], theta_l in [-1, 1] (the |Delta_il| < 1 of the fixed-Lyapunov form) with
    rates in [-4, 4]; D_i = [0, 1], C_i = [1, 0].  Operating domain x1 in +-75 deg, x2 in
    [-6, 6], u in [-1000, 1000].
    """
    g, m, Mc, l, eta = 9.8, 2.0, 8.0, 0.5, 1000.0
    a = 1.0 / (m + Mc)
    beta = math.cos(math.radians(beta_deg))
    d1 = 4 * l / 3 - a * m * l
    d2 = 4 * l / 3 - a * m * l * beta ** 2
    A = np.array([[[0, 1], [g / d1, 0]], [[0, 1], [2 * g / (PI * d2), 0]]])
    B = np.array([[[0], [-eta * a / d1]], [[0], [-eta * a * beta / d2]]])
    Al = np.zeros((3, 2, 2, 2))
    Al[0, :, 1, 0] = 4.6757
    Al[1, :, 1, 1] = 0.813
    Bl = np.zeros((3, 2, 2, 1))
    Bl[2, :, 1, 0] = 8.9697
    par = Parametric(Al, Bl, theta_box=np.tile([-1.0, 1.0], (3, 1)), rate_box=np.tile([-4.0, 4.0], (3, 1)))
    sets = {"N1": SectorWeight(0.0, 1.0), "N2": SectorWeight(0.0, 1.0, complement=True)}
    rb = RuleBase((Premise("cosx1", 0, sets, transform="cos"),))
    x1max = math.radians(75.0)
    return TSModel(
        name="pendulum_2rule", rule_base=rb, A=A, B=B, D=np.tile([[[0.0], [1.0]]], (2, 1, 1)),
        C=np.tile([[[1.0, 0.0]]], (2, 1, 1)), parametric=par,
        norm_bounded=parametric_to_norm_bounded(A, B, par)[2],
        domain=Domain(state=((-x1max, x1max), (-6.0, 6.0)), input=((-1000.0, 1000.0),)),
        state_names=("theta [rad]", "thetadot [rad/s]"), input_names=("F [kN]",),
        source="thesis eq. (4.81), Sec. 4.5.2 (two-rule model of [93])",
        meta={"plant": "cartpole", "params": {"m": m, "M": Mc, "l": l, "g": g, "eta": eta,
                                               "beta_deg": beta_deg}})


def lee4_4rule(a: float = 0.8, b: float = 0.6, ad1: float = 1.0, ad2: float = 1.0,
               d1_factor: str = "exact") -> TSModel:
    """Four-state example of thesis eq. (4.30) (Sec. 4.3.5/4.5.1, from [2, 40]).

    The nominal system (d1 = d2 = 0) is
        x1' = x2 + sin x3 + (x1^2 + 1) u,  x2' = x1 + 2 x2,  x3' = x1^2 x2 + x1,  x4' = sin x3.
    Sector nonlinearity on z1 = x1^2 in [0, a^2] and z2 = sin(x3)/x3 in [sin(b)/b, 1]
    (x1 in [-a, a], x3 in [-b, b]; the thesis writes "x2 in [-b, b]", but only x3 enters a
    nonlinearity that b can bound) gives the weights M1 = z1/a^2, M2 = 1 - M1,
    S1 = (z2 - sin b/b)/(1 - sin b/b), S2 = 1 - S1 and four rules
        1: (z1 = a^2, z2 = 1), 2: (a^2, sin b/b), 3: (0, 1), 4: (0, sin b/b),
    A_i0 = [[0, 1, z2, 0], [1, 2, 0, 0], [1, z1, 0, 0], [0, 0, z2, 0]], B_i0 = [1 + z1, 0, 0, 0].
    The uncertainty of (4.30) is affine in theta_1 = d1 = ad1 sin(t/2)/sqrt(8) and
    theta_2 = d2 = ad2 cos(t/2)/2:  A_i1 = [[0,0,0,0],[0.5,1,0.75,0],[0,z1,0,0],[0,0,0,0]],
    B_i1 = [z1, 0, 0, 0], A_i2 = [[0,0,z2,0],[0,0,0,0],[0,0,0,0],[0,0,z2,0]], B_i2 = 0 -- exactly
    the printed A_11 = A_21, A_31 = A_41, A_12 = A_32, A_22 = A_42 and B_11 = B_21.  Boxes:
    theta_1 in ad1 [-1, 1]/sqrt(8), rate ad1 [-1, 1]/(2 sqrt(8)); theta_2 in ad2 [-1, 1]/2, rate
    ad2 [-1, 1]/4.  D_i = [[0,0],[0.1,0],[0,0],[0,0.1]] (Sec. 4.5.1), C = [0, 0.1, 0, 0.1].
    The norm-bounded form used by the fixed-Lyapunov theorems is, with ``d1_factor="exact"``, the exact
    rank factorization of each theta_l-term (``parametric_to_norm_bounded``).  ``d1_factor="thesis"``
    uses the factors printed on p. 75 instead: for the rules with z1 = a^2,
    dA = [0, 1/a, a, 0]' d1 [a/2, a, 3a/4, 0] (rank one; its row 3 is not the model's [0, a^2, 0, 0]) and
    dB = [a, 0, 0, 0]' d1 [a] as a term of its own; for z1 = 0 the exact [0, 1, 0, 0]' d1 [0.5, 1, 0.75, 0];
    the d2-term [1, 0, 0, 1]' d2 [0, 0, z2, 0]; every factor scaled by sqrt of the box half-width
    (|Delta| <= 1).  With it Thm 4.4 gives the thesis's min gamma^2 = 0.087 to 3 %.  (Over 80 lines:
    this derivation and the printed matrices as data.)
    """
    if d1_factor not in ("exact", "thesis"):
        raise ValueError(f"d1_factor must be 'exact' or 'thesis', got {d1_factor!r}")
    for name, v in (("a", a), ("b", b)):
        if not v > 0:
            raise ValueError(f"{name} must be positive, got {v!r}")
    for name, v in (("ad1", ad1), ("ad2", ad2)):
        if v < 0:
            raise ValueError(f"{name} must be non-negative, got {v!r}")
    s_b = math.sin(b) / b
    z1 = {1: a * a, 2: a * a, 3: 0.0, 4: 0.0}
    z2 = {1: 1.0, 2: s_b, 3: 1.0, 4: s_b}
    A, B, A1, B1, A2 = [], [], [], [], []
    for i in range(1, 5):
        A.append([[0, 1, z2[i], 0], [1, 2, 0, 0], [1, z1[i], 0, 0], [0, 0, z2[i], 0]])
        B.append([[1 + z1[i]], [0], [0], [0]])
        A1.append([[0, 0, 0, 0], [0.5, 1, 0.75, 0], [0, z1[i], 0, 0], [0, 0, 0, 0]])
        B1.append([[z1[i]], [0], [0], [0]])
        A2.append([[0, 0, z2[i], 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, z2[i], 0]])
    A, B = np.array(A, float), np.array(B, float)
    par = Parametric(
        A=np.array([A1, A2], float), B=np.array([B1, np.zeros((4, 4, 1))], float),
        theta_box=np.array([[-ad1, ad1], [-ad2 / 2, ad2 / 2]]) * np.array([[1 / math.sqrt(8)], [1.0]]),
        rate_box=np.array([[-ad1, ad1], [-ad2, ad2]]) * np.array([[1 / (2 * math.sqrt(8))], [0.25]]))
    x1_sets = {"big": SectorWeight(0.0, a * a), "small": SectorWeight(0.0, a * a, complement=True)}
    x3_sets = {"one": SectorWeight(s_b, 1.0), "low": SectorWeight(s_b, 1.0, complement=True)}
    rb = RuleBase((Premise("x1sq", 0, x1_sets, transform="square", domain=(0.0, a * a)),
                   Premise("sinc3", 2, x3_sets, transform="sinc", domain=(s_b, 1.0))),
                  rules=({"x1sq": "big", "sinc3": "one"}, {"x1sq": "big", "sinc3": "low"},
                         {"x1sq": "small", "sinc3": "one"}, {"x1sq": "small", "sinc3": "low"}))
    D = np.tile([[[0.0, 0.0], [0.1, 0.0], [0.0, 0.0], [0.0, 0.1]]], (4, 1, 1))
    inf = math.inf
    if d1_factor == "exact":
        nb = parametric_to_norm_bounded(A, B, par)[2]
    else:
        s1 = math.sqrt(ad1 / math.sqrt(8))
        s2 = math.sqrt(ad2 / 2)
        M1, N11 = np.zeros((4, 4, 1)), np.zeros((4, 1, 4))
        Mb, N2b = np.zeros((4, 4, 1)), np.zeros((4, 1, 1))
        M2, N12 = np.zeros((4, 4, 1)), np.zeros((4, 1, 4))
        for i in range(4):
            if z1[i + 1] > 0:
                M1[i, :, 0], N11[i, 0] = [0, 1 / a, a, 0], [a / 2, a, 3 * a / 4, 0]
                Mb[i, :, 0], N2b[i, 0, 0] = [a, 0, 0, 0], a
            else:
                M1[i, :, 0], N11[i, 0] = [0, 1, 0, 0], [0.5, 1, 0.75, 0]
            M2[i, :, 0], N12[i, 0] = [1, 0, 0, 1], [0, 0, z2[i + 1], 0]
        nb = NormBounded((s1 * M1, s1 * Mb, s2 * M2), (s1 * N11, np.zeros((4, 1, 4)), s2 * N12),
                         (np.zeros((4, 1, 1)), s1 * N2b, np.zeros((4, 1, 1))))
    return TSModel(
        name="lee4_4rule" if d1_factor == "exact" else "lee4_4rule_thesis_factor", rule_base=rb, A=A, B=B, D=D,
        C=np.tile([[[0.0, 0.1, 0.0, 0.1]]], (4, 1, 1)),
        parametric=par, norm_bounded=nb,
        domain=Domain(state=((-a, a), (-inf, inf), (-b, b), (-inf, inf))),
        state_names=("x1", "x2", "x3", "x4"), input_names=("u",),
        source="thesis eq. (4.30), Sec. 4.3.5 and 4.5.1 (rules by sector nonlinearity)",
        meta={"plant": "lee4", "params": {"a": a, "b": b, "ad1": ad1, "ad2": ad2}})


def buck_2rule(Vin: float = 30.0) -> TSModel:
    """PWM buck converter, thesis eq. (2.50) and the identified model of Sec. 2.5.2.

    x = [i_L (A), v_C (V)], u = duty ratio.  A_1 = A_2 = 1e3 [[0, -10.14], [4.938, -0.823]]
    (= [[0, -1/L], [1/C, -1/(RC)]]), B_1 = [301.68e3, 0], B_2 = [312.64e3, 0],
    delta B_1 = [211.5, 0], delta B_2 = [209.9, 0] as printed; the affine term
    a0 = [-V_D/L, 0] of eq. (2.50).  Memberships N1 = (x1 - x1_min)/(x1_max - x1_min),
    N2 = 1 - N1.  The bounds of x1 are not printed: B_i = (Vin + V_D - R_M x1)/L at
    Vin = 30 V gives x1 = 4.0 A for B_1 and x1 = 0 for B_2, so [x1_min, x1_max] = [0, 4] A.
    """
    L, RM, VD = 0.09858e-3, 0.27, 0.82
    from .printed.thesis_2_5 import BUCK_A, BUCK_B, BUCK_DB  # eq. (2.50) as printed

    x1_max = (Vin + VD - BUCK_B[0] * L) / RM
    A = np.tile(BUCK_A, (2, 1, 1))
    B = np.array([[[BUCK_B[0]], [0.0]], [[BUCK_B[1]], [0.0]]])
    nb = NormBounded.from_interval_bounds(np.zeros((2, 2, 2)), np.array([[[BUCK_DB[0]], [0.0]], [[BUCK_DB[1]], [0.0]]]))
    sets = {"N1": SectorWeight(0.0, x1_max), "N2": SectorWeight(0.0, x1_max, complement=True)}
    rb = RuleBase((Premise("iL", 0, sets, domain=(0.0, x1_max)),))
    return TSModel(
        name="buck_2rule", rule_base=rb, A=A, B=B, a0=np.tile([-VD / L, 0.0], (2, 1)), norm_bounded=nb,
        domain=Domain(state=((0.0, x1_max), (0.0, 40.0)), input=((0.0, 1.0),)),
        state_names=("i_L [A]", "v_C [V]"), input_names=("duty [-]",),
        source="thesis eq. (2.50), Sec. 2.5.2 (identified model, Vin in [27, 33] V)",
        meta={"plant": "buck", "params": {"L": L, "C": 0.2025e-3, "R": 6.0, "RM": RM, "VD": VD,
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
    from .plants.flexjoint import ts_matrices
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


def parametric_to_norm_bounded(A0: np.ndarray, B0: np.ndarray, par: Parametric, tol: float = 1e-12):
    """Turn A_i0 + sum_l theta_l A_il (theta in a box) into nominal + norm-bounded form (eq. 4.3).

    With c_l the box centre and rho_l its half-width, theta_l = c_l + rho_l delta_l, |delta_l| <= 1:
    the nominal becomes A_i0 + sum_l c_l A_il and each rho_l [A_il B_il] is split by its SVD into
    rank-one terms M_k delta_l N_k (one term per singular value, padded with zeros across rules).
    Returns (A_nominal, B_nominal, NormBounded).
    """
    c = par.theta_box.mean(axis=1)
    rho = 0.5 * (par.theta_box[:, 1] - par.theta_box[:, 0])
    An, Bn = par.at(A0, B0, c)
    r, n, _ = A0.shape
    Ms, N1s, N2s = [], [], []
    for l in range(par.n_params):
        stacked = rho[l] * np.concatenate([par.A[l], par.B[l]], axis=2)  # (r, n, n + m)
        svds = [np.linalg.svd(s) for s in stacked]
        scale = max((s[1].max() for s in svds), default=0.0)
        rank = max((int(np.sum(s[1] > tol * max(scale, 1.0))) for s in svds), default=0)
        for k in range(rank):
            M = np.zeros((r, n, 1))
            N = np.zeros((r, 1, stacked.shape[2]))
            for i, (U, S, Vt) in enumerate(svds):
                if k < S.size and S[k] > tol * max(scale, 1.0):
                    M[i, :, 0] = U[:, k] * math.sqrt(S[k])
                    N[i, 0, :] = Vt[k] * math.sqrt(S[k])
            Ms.append(M)
            N1s.append(N[:, :, :n])
            N2s.append(N[:, :, n:])
    if not Ms:
        raise ValueError("the parametric uncertainty is identically zero")
    return An, Bn, NormBounded(tuple(Ms), tuple(N1s), tuple(N2s))


MODELS: dict[str, Callable[..., TSModel]] = {
    "two_link_9rule": two_link_9rule,
    "two_link_plant_25rule": two_link_plant_25rule,
    "cartpole_5rule": cartpole_5rule,
    "cartpole4_5rule": cartpole4_5rule,
    "tora_4rule": tora_4rule,
    "tora_si_3rule": tora_si_3rule,
    "pendulum_2rule": pendulum_2rule,
    "lee4_4rule": lee4_4rule,
    "buck_2rule": buck_2rule,
    "flexjoint_2rule": flexjoint_2rule,
}


def get_model(name: str, **kwargs) -> TSModel:
    """Build a library model by name (see ``MODELS``)."""
    if name not in MODELS:
        raise ValueError(f"unknown model {name!r}; the library has {sorted(MODELS)}")
    return MODELS[name](**kwargs)
