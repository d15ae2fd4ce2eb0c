"""Thesis Figs. 5.3-5.5 (Sec. 5.7.1): the two-link descriptor manipulator on MuJoCo, scenario
two_link/thesis_5.7.1 (zero initial state, masses 1 + 0.05 sin 2t / 1 + 0.05 cos 2t, torques
w1/w2, reference (5.81), Q = 0.01 I), for rho^2 = 0.001 and 0.01.

Gain sets: the printed PLF and fixed-LF gains (rho^2 = 0.001; both pass Thm 5.6 for given gains at
0.001, tests/seeds/test_thesis_ch5_uncertain.py), our stored Algorithm 5.1 gains
(tests/seeds/_thesis_ch5_ours.json, Thm 5.6 at c = 0, rho^2 = 0.001) and our Thm 5.6 design at
0.01 (no gains are printed for 0.01).  Each runs at the largest of 1, 0.5, 0.2, 0.1, ... ms that
the step rule allows (controllers.stepsize, semi-implicit Euler, loops E_k^-1 (A_i + B_i K1_j)):
0.5 ms for the printed PLF gains, 20 us for the printed fixed-LF, 50 us for ours.

The certificate from the zero state: V(0) = x*' E*' X^-1 x* depends on (e, x_r) only (E* zeroes
the e' block, (5.11)), so V(0) = 0 and (5.5) reads int e'Qe <= rho^2 int (w'w + r'r) (w the
torques, r = [7 sin t, 7 cos t] on D_r = [e2 e4]).  Asserted on 2 s (1 s for the 20 us run), with
the inputs inside the scenario's 25/15 N m limits (no saturation: the hypothesis of the design
holds).  Measured ratios are 1e-7 to 5e-10, four to seven decades below the levels.
Full horizon (20 s) and plots: ``python scripts/thesis_ch5.py --skip-example --figs-5-3-5``.
"""
import json
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy.reproduction import thesis_ch5 as ch5

#: the numbers below belong to the CVXOPT route's solutions (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("recorded_route")

pr = ch5._printed()


@pytest.fixture(scope="module")
def gain_sets():
    o = json.loads((Path(__file__).parent / "_thesis_ch5_ours.json").read_text())
    K1, K2 = ch5.our_fixed_lf_design(0.01)          # Thm 5.6 at 0.01, verified in numpy (3 s)
    return {"printed_plf": (pr.PLF_K1, pr.PLF_K2, 1e-3), "printed_flf": (pr.FLF_K1, pr.FLF_K2, 1e-3),
            "ours_0.001": (np.asarray(o["K1"], float), np.asarray(o["K2"], float), 1e-3),
            "ours_0.01": (K1, K2, 1e-2)}


# name: (physics step, horizon, measured ratio, measured max |e| over 1 s-T)
MEASURED = {"printed_plf": (5e-4, 2.0, 9.00e-8, [0.0161, 0.0078, 0.0107, 0.0127]),
            "ours_0.001": (5e-5, 2.0, 4.84e-10, [5.2e-4, 7.5e-4, 1.13e-3, 7.7e-4]),
            "ours_0.01": (5e-5, 2.0, 4.73e-10, [5.0e-4, 7.7e-4, 1.12e-3, 7.7e-4]),
            "printed_flf": (2e-5, 1.0, None, None)}


def _int_w2(T):
    """int_0^T |w|^2 dt, w1 = 0.4 cos 10t cos 2t + 0.2 e^-t sin 4t, w2 = 0.3 sin 5t + 0.25 e^-2t."""
    t = np.linspace(0.0, T, 200001)
    w1 = 0.4 * np.cos(10 * t) * np.cos(2 * t) + 0.2 * np.exp(-t) * np.sin(4 * t)
    w2 = 0.3 * np.sin(5 * t) + 0.25 * np.exp(-2 * t)
    return float(np.trapezoid(w1 ** 2 + w2 ** 2, t))


@pytest.mark.parametrize("name", list(MEASURED))
def test_figs_5_3_5_zero_start_l2_ratio_below_the_level(gain_sets, name):
    K1, K2, rho2 = gain_sets[name]
    h, T, ratio, late = MEASURED[name]
    st = ch5.physics_step_for(K1)
    assert st["physics_dt"] == h and h <= st["required_step"]
    r = ch5.run_5_7_1(K1, K2, t_final=T, physics_dt=h, transient=T / 2, scenario="thesis_5.7.1")
    assert r["completed"]
    # the zero start: e after the first step is the reference's own move, x_r4' (0) = 7 cos 0 = 7
    assert r["e0"][3] == pytest.approx(-7 * h, rel=0.02) and np.all(np.abs(r["e0"][:3]) < 0.05 * 7 * h)
    assert np.all(r["max_abs_u_cmd"] < [25.0, 15.0])             # unsaturated: max |u| 16.9 / 7.5 N m
    # w'w from the applied torques, r'r = 49: against int_0^T (w1^2 + w2^2) of Sec. 5.7.1's formulas
    assert r["int_w2_r2"] == pytest.approx(49 * T + _int_w2(T), abs=1e-3)
    assert r["ratio"] < rho2                                     # the certificate's claim (V(0) = 0)
    if ratio is not None:
        assert r["ratio"] == pytest.approx(ratio, rel=0.05)
        np.testing.assert_allclose(r["max_abs_e_after_transient"], late, rtol=0.1)
        # Fig. 5.4's axes: |e1|, |e3| <= 0.06 rad, |e2|, |e4| <= 0.1 rad/s
        assert np.all(r["max_abs_e_after_transient"] < [0.06, 0.1, 0.06, 0.1])


def test_ours_at_0_01_is_as_high_gain_as_at_0_001(gain_sets):
    """Thm 5.6 at 0.01 does not trade tracking for gain here: |K1| 2.25e4 vs 2.19e4 at 0.001,
    fastest mode 24121 vs 23899 1/s (both need <= 63 us); the printed PLF gains: |K1| 821."""
    K1, _, _ = gain_sets["ours_0.01"]
    assert np.abs(K1).max() == pytest.approx(22523, rel=0.01)
    assert ch5.physics_step_for(K1)["lambda_max"] == pytest.approx(24121, rel=0.01)
