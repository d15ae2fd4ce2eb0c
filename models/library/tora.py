"""The TORA's T-S models: thesis Table 2.5 (4 rules) and the one identified from the MJCF in SI units (3 rules)."""
from __future__ import annotations

import math

import numpy as np

from ..fuzzy import Premise, RuleBase, Triangular
from ..ts_model import Domain, TSModel
from ..uncertainty import NormBounded

PI = math.pi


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
    from ..printed.thesis_2_models import TABLE_2_5 as table  # a23, a41, a43, b41, d a23, d a41, d a43, d a44, d b41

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
