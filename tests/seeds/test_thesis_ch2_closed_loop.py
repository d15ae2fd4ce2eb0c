"""Thesis Ch. 2's closed loops with the printed gains (models.printed.thesis_2_5) on the testbed.

Sec. 2.5.1 / Fig. 2.6: Table 2.2's 5-rule PDC u = sum_j mu_j K_j (x - x_r) on the MuJoCo cart-pole
from x(0) = [pi/3, 0], reference eq. (2.49), 20 s, in the scenarios of the figure and the text: the
fixed masses m = 2 / M = 8 and m = 3 / M = 10 (scenarios thesis_2.5.1_m2_M8, _m3_M10), the
time-varying masses m = 2.5 + 0.5 sin 5t, M = 9 + sin 4t (thesis_2.5.1) and the gravity disturbance
(thesis_2.5.1_dg).  The law has no feed-forward of x_r, so it tracks with the steady-state error of
its linear loop, an independent closed form (eq. 2.47 linearized at x = 0, rule 1's gain, r = sin t):

    |e1| = (A21 + 1) |x_r1| / |1 + A21 + B K1 + j B K2|,  A21 = g/d, B = -a/d, d = 4l/3 - a m l,

0.0340 rad (m = 2, M = 8) and 0.0460 rad (m = 3, M = 10), which MuJoCo meets to 1 %; about 15-20 %
of the reference amplitude 0.2357, 3-4 % of Fig. 2.6's x1 axis.  The gravity disturbance
w = [0, dg sin x1 / (4l/3 - a m l cos^2 x1)] is exactly the dg-term of (2.47): realized as the plant's
gravity g + dg.  Printed "dg = g (6370e3 / 6370e3 + H)", H in [0, 100], read literally (dg = g R/(R+H),
gravity doubled) the loop still converges, error 0.091 rad (closed form); read physically
(g (R/(R+H))^2 - g: -3.1e-4 m/s^2 for H = 100 m, -0.30 for 100 km) nothing changes visibly.

Sec. 2.5.3 / Fig. 2.10: the printed TORA K1..K4 on MuJoCo from x(0) = [1 0 0 0] regulate within
100 s.  Sec. 2.5.2 / Fig. 2.8 (the buck converter): tests/seeds/test_thesis_ch2_buck.py.
"""
import math

import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K, TORA_K

AMP = 1.0 / abs(complex(3.0, 3.0))      # steady |x_r1| of eq. (2.49) at w = 1
R_EARTH, H = 6370e3, 100.0


def linear_error(K, m, M, g=9.8, l=0.5):
    a = 1.0 / (m + M)
    d = 4.0 * l / 3.0 - a * m * l
    A21, B = g / d, -a / d
    return (A21 + 1.0) * AMP / abs(complex(1.0 + A21 + B * K[0], B * K[1]))


def cartpole_late_error(scenario, **kw):
    pol = PDCPolicy(get_model("cartpole_5rule").rule_base, "tracking_e", K1=TABLE_2_2_K,
                    K2=np.zeros_like(TABLE_2_2_K), state_index=[0, 1], reference_index=[4, 5])
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario=scenario, **kw).unwrapped
    out = envs.run_episode(env, pol, seed=0)
    env.close()
    assert out["termination"] == "" and out["t"][-1] == pytest.approx(20.0)
    late = out["t"] > 10.0
    return float(np.abs(out["x"][late, 0] - out["x_r"][late, 0]).max()), out


def test_table_2_2_gains_track_within_their_linear_error_band():
    k = TABLE_2_2_K[0, 0]
    assert linear_error(k, 2.0, 8.0) == pytest.approx(0.0340, abs=1e-4)
    assert linear_error(k, 3.0, 10.0) == pytest.approx(0.0460, abs=1e-4)
    e_a, out_a = cartpole_late_error("thesis_2.5.1_m2_M8")
    e_b, out_b = cartpole_late_error("thesis_2.5.1_m3_M10")
    assert out_a["masses"][0].tolist() != out_b["masses"][0].tolist()         # the fixed masses are applied
    assert e_a == pytest.approx(linear_error(k, 2.0, 8.0), rel=0.02)
    assert e_b == pytest.approx(linear_error(k, 3.0, 10.0), rel=0.02)
    assert min(e_a, e_b) > 0.1 * AMP                                           # not within 10 % of the amplitude
    # Fig. 2.6(b): x2 dips to about -2.3 rad/s (the axis reaches -2.5) and recovers
    assert -2.5 < out_a["x"][:, 1].min() < -2.2 and -2.5 < out_b["x"][:, 1].min() < -2.2
    # the time-varying masses stay within the frozen loops' range over the mass box
    e_s, _ = cartpole_late_error("thesis_2.5.1")
    band = [linear_error(k, m, M) for m in (2.0, 3.0) for M in (8.0, 10.0)]
    assert min(band) < e_s < max(band)
    # gravity read literally: g + g R/(R + H); the error grows to the frozen prediction at that g (mid masses)
    g_lit = 9.8 + 9.8 * R_EARTH / (R_EARTH + H)
    e_g, out_g = cartpole_late_error("thesis_2.5.1_dg")
    assert e_g == pytest.approx(linear_error(k, 2.5, 9.0, g=g_lit), rel=0.05)
    # read physically (g (R/(R + H))^2 with H in km) nothing changes to 5 %
    e_km, _ = cartpole_late_error("thesis_2.5.1", params={"g": 9.8 * (R_EARTH / (R_EARTH + H * 1e3)) ** 2})
    assert e_km == pytest.approx(e_s, rel=0.05)


def test_tora_printed_gains_regulate_on_mujoco_fig_2_10():
    """u = sum mu_i K_i z on the transformed state (2.53), torque = torque_from_v(x, v); 100 s from [1 0 0 0]:
    ||x(100)|| = 4.6e-4, peaks [1.0, 0.92, 1.54, 1.54] (Fig. 2.10's axes 1, 1, 1.5, 1.5)."""
    from tsfuzzy.models.plants.tora import torque_from_v, transform
    pdc = PDCPolicy(get_model("tora_4rule").rule_base, "regulation", K=TORA_K)

    def policy(obs):
        x = np.asarray(obs, dtype=float)[:4]
        return np.array([torque_from_v(x, float(pdc(transform(x))[0]))])

    env = envs.make_env("TSFuzzy/TORA-v0", scenario="thesis_2.5.3").unwrapped
    out = envs.run_episode(env, policy, seed=0)
    env.close()
    assert out["termination"] == "" and out["t"][-1] == pytest.approx(100.0)
    x = out["x"][:, :4]
    assert np.linalg.norm(x[-1]) < 1e-3
    np.testing.assert_allclose(np.abs(x).max(axis=0), [1.0, 0.916, 1.537, 1.540], rtol=0.03)
    # the local loops are Hurwitz (slowest mode -0.0038 at rule 1: hence the 100 s)
    m = get_model("tora_4rule")
    worst = max(np.linalg.eigvals(m.A[i] + m.B[i] @ TORA_K[i]).real.max() for i in range(4))
    assert -0.005 < worst < 0


@pytest.mark.slow
def test_theorem_4_6_design_on_the_table_2_1_model():
    """Robust H-infinity tracking on the interval model with the dg channel D = [0; 1], Sec. 4.5.2's weights:
    verified, min rho^2 = 5.10, K_i1 within x0.75-1.35 of Table 2.2's (same order; no weights printed)."""
    from tsfuzzy.controllers.lmi import hinf_tracking
    m = get_model("cartpole_5rule").with_(D=np.tile([[[0.0], [1.0]]], (5, 1, 1)))
    d = hinf_tracking(m, np.array([[0.0, 1.0], [-4.0, -3.0]]), 100 * np.eye(2), Dr=np.array([[0.0], [1.0]]),
                      robust=True, gain_limits=(0.001, 10.0))
    assert d.verified and d.bound["value"] == pytest.approx(5.10, rel=0.02)
    ratio = d.gains["K1"][:, 0, 0] / TABLE_2_2_K[:, 0, 0]
    assert np.all((0.75 < ratio) & (ratio < 1.35)) and not math.isclose(ratio.min(), ratio.max(), rel_tol=0.05)
