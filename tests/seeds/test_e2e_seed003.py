"""Seed 003 (input-delayed manipulator) on MuJoCo: gain (23) with and without a 24 ms delay
(its Figs. 2-3) and the delay-dependent design for tau_bar = 30 ms (its Fig. 4).

Set-up of the seed's Sec. 4 (scenario "seed003_stabilization"): g = 9.8, x(0) = [1.2, 0, -1.2, 0],
zero reference and disturbance, 10 s, the same delay on both torques, 1 ms physics and control.
The env keeps the actuator limits of thesis Sec. 5.7.1 (|tau1| <= 25, |tau2| <= 15 N m), which
the seed does not state; the "unsaturated" runs (limits raised to 1e6) are the seed's model
proper.  MuJoCo agrees with every claim of the seed tested here.
"""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.controllers.baselines import regulation_policy
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.models.printed.seed003 import K23 as SEED003_K23
from tsfuzzy.models.printed.seed003 import K24 as SEED003_K24

#: seed 003 eq. (23): the one-rule "robust" gain of Sun et al. 2007, u = K x

UNSATURATED = {"u1_max": 1e6, "u2_max": 1e6}
#: seed 003 eq. (24), printed: u = K [x; x_r]


@pytest.fixture
def _run(episode):
    return lambda source, delay, params=None: _run_one(episode, source, delay, params)


def _run_one(episode, source, delay, params=None):
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", delay=delay, params=params or {})
    traj, met = episode(cfg, source)
    return traj, met, traj["x"][:, :4], traj["t"]


@pytest.mark.parametrize("params", [None, UNSATURATED], ids=["limits_25_15", "unsaturated"])
def test_gain_23_without_delay_brings_the_manipulator_to_rest(params, _run):
    """Seed Fig. 2: 'all the state variables converge to the equilibrium states quickly'.
    Measured: ||x(10 s)|| = 4.7e-10 (limits; saturated 4.9% of the steps) / 2.5e-10
    (unsaturated); settling (10% of |x(0)|_inf) at 1.8 s / 1.5 s; max |x_i| after 3 s 0.0096 / 0.0052."""
    traj, met, x, t = _run(regulation_policy(SEED003_K23), 0.0, params)
    assert traj["termination"] == "" and t[-1] == pytest.approx(10.0)
    assert np.linalg.norm(x[-1]) < 1e-6
    assert met["converged"] and met["settling_time"] < 2.5
    assert np.abs(x[t >= 3.0]).max() < 0.02


@pytest.mark.parametrize("params", [None, UNSATURATED], ids=["limits_25_15", "unsaturated"])
def test_gain_23_with_24ms_delay_does_not_converge(params, _run):
    """Seed Fig. 3: with 24 ms on both torques 'the state variables do not converge'.  Measured:
    ||x(10 s)|| = 1.11 (limits) / 1.71 (unsaturated) from ||x(0)|| = 1.70; the peak of ||x|| over
    8-10 s equals that over 4-6 s (1.23 / 1.23 with limits: a limit cycle bounded by the
    saturation; 13.2 / 22.8 unsaturated, mostly the rates), never a slow decay."""
    traj, met, x, t = _run(regulation_policy(SEED003_K23), 0.024, params)
    assert traj["termination"] == ""
    peak_late = np.linalg.norm(x[t >= 8.0], axis=1).max()
    peak_mid = np.linalg.norm(x[(t >= 4.0) & (t < 6.0)], axis=1).max()
    assert np.linalg.norm(x[-1]) > 0.5
    assert peak_late > 0.5 and peak_late > 0.5 * peak_mid
    assert not met["converged"] and met["settling_time"] is None


@pytest.mark.parametrize("which", ["lmi_common_gain", "printed_eq24"])
def test_delay_dependent_design_converges_with_30ms_delay(which, _run, request):
    """Seed Fig. 4: the delay-dependent controller (one common gain, tau_bar = 30 ms, reference
    and disturbance zero) brings the manipulator to rest with 30 ms on both torques.  Measured,
    re-solved LMI design: ||x(10 s)|| = 1.0e-10 (limits) / 2.7e-11 (unsaturated); the printed
    gain (24): 7.6e-11 (limits).  K(23) with the same 30 ms keeps oscillating (||x(10 s)|| = 1.42)."""
    if which == "lmi_common_gain":
        d = request.getfixturevalue("delay_design")
        assert d.verified and d.bound["tau_bar"] == pytest.approx(0.030)
        source, cases = d, (None, UNSATURATED)
    else:
        source, cases = regulation_policy(SEED003_K24[:, :4]), (None,)  # x_r = 0: u = K1 x
    for params in cases:
        traj, met, x, t = _run(source, 0.030, params)
        assert traj["termination"] == ""
        assert np.linalg.norm(x[-1]) < 1e-6
        assert met["converged"] and met["settling_time"] < 2.5
        if which == "lmi_common_gain":
            # the H-infinity certificate is stated from x(0) = 0: reported, not applicable here
            c = met["certificate"]
            assert c["kind"] == "gamma2" and not c["applies"] and c["measured"] is None
            assert any("nonzero initial state" in r for r in c["reasons"])
            assert not any("delay" in r for r in c["reasons"])   # 30 ms <= tau_bar
    _, _, x23, _ = _run(regulation_policy(SEED003_K23), 0.030)
    assert np.linalg.norm(x23[-1]) > 0.5


def test_delay_design_gamma_certificate_from_zero_state_with_seed_disturbance(delay_design, episode):
    """Eq. (9) from x(0) = x_r(0) = 0, 30 ms delay, the seed's w = 0.1 [sin 2t, cos 2t, cos 2t,
    sin 2t] and r = [0, 8 sin t, 0, 8 cos t]: int |C_bar x_bar|^2 <= gamma^2 int (w'w + r'r).
    Measured over 10 s: 77.53 / (0.200 + 640.0) = 0.121 against gamma^2 = 45.1, no saturation,
    so the certificate applies and holds with a factor 370 to spare."""
    d = delay_design
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_tracking", x0=[0, 0, 0, 0], t_final=10.0)
    traj, met = episode(cfg, d)
    c = met["certificate"]
    assert traj["termination"] == "" and met["saturated_steps"] == 0
    assert c["kind"] == "gamma2" and c["bound"] == pytest.approx(d.bound["value"])
    assert c["applies"], c["reasons"]
    assert c["holds"] and 0.01 < c["measured"] < 0.05 * c["bound"]
    assert c["reference_energy"] == pytest.approx(640.0, rel=1e-6)      # int 64 (sin^2 + cos^2) dt
    assert c["disturbance_energy"] == pytest.approx(0.2, rel=1e-3)      # int 0.01 * 2 dt
