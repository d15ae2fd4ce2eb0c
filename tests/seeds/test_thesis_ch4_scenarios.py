"""Thesis Figs. 4.6-4.9 scenario (cartpole/thesis_4.5.2: pendulum (4.81) on MuJoCo, w(t) of
Sec. 4.5.2, reference (4.82), x0 = [pi/3, 0], x_r0 = 0) with *our* PLF design at rho^2 = 0.05.

The gains are the final iteration of Algorithm 4.2 as printed (``ilmi(mode="thesis")`` passes
Step 4 at every factor down to 0.05, so its gains are Step 3's on the factor-0.05 box), built here
directly: Thm 4.6 at rho^2 = 0.05 on the shrunk box, then Thm 4.7 at 0.05 on the full box.
Asserted on a 5 s horizon: no termination, and the certificate's own bound
    int_0^T e'Qe dt <= rho^2 int_0^T (w^2 + r^2) dt + max_nu x~0' P(nu) x~0
(eq. 4.76 integrated from a non-zero initial state) holds on MuJoCo (measured 137 vs 425; the
T-S model is not the MuJoCo plant, so this is a test, not a consequence).  The Step-3 gains of the
full box (the first passing factor, |K1| about 33) leave the model's domain (x2 = -6.2 rad/s past
6) at 0.65 s from the same state: the certificate's domain hypothesis breaks there.
"""
import itertools

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import hinf_tracking
from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_system, shrunk_model

from . import _ch4_data as D

#: the numbers below belong to the CVXOPT route's solutions (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("recorded_route")


def _gains_at(factor):
    m = D.pendulum()
    fixed = hinf_tracking(shrunk_model(m, factor), D.AR_482, D.Q_452, Dr=D.DR_482, rho2=0.05, robust=True,
                          gain_limits=(0.001, 10.0))
    K = D.tracking_gains(fixed)
    an = plf_analysis(plf_system(m, "tracking", Q=D.Q_452, Ar=D.AR_482, Dr=D.DR_482), K, gamma2=0.05)
    assert an.report.passed
    return K, an


def _run(K, t_final):
    from tsfuzzy import envs
    m = D.pendulum()
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", control_dt=1e-3, t_final=t_final)
    obs, _ = env.reset(seed=0)
    sl = env.unwrapped.obs_slices
    x0, xr0 = obs[sl["x"]].copy(), obs[sl["x_r"]].copy()
    Je = Jw = 0.0
    es = []
    while True:
        x, xr = obs[sl["x"]], obs[sl["x_r"]]
        Kmu = np.einsum("i,imn->mn", m.memberships(x), K)
        obs, _, term, trunc, info = env.step(Kmu[:, :2] @ (x - xr) + Kmu[:, 2:] @ xr)
        e = info["e"]
        es.append(e)
        Je += float(e @ D.Q_452 @ e) * 1e-3
        Jw += (float(np.sum(np.square(info["w"]))) + (5.0 * np.sin(info["t"])) ** 2) * 1e-3
        if term or trunc:
            return np.concatenate([x0 - xr0, xr0]), np.array(es), Je, Jw, info, term


def test_fig_4_9_scenario_our_plf_design_holds_its_bound_on_mujoco():
    K, an = _gains_at(0.05)
    xt0, es, Je, Jw, info, term = _run(K, 5.0)
    assert not term and info["t"] == pytest.approx(5.0)
    V0 = max(xt0 @ (an.P0 + np.tensordot(v, an.Pl, axes=1)) @ xt0 for v in itertools.product([-1.0, 1.0], repeat=3))
    assert Je <= 0.05 * Jw + V0
    assert Je == pytest.approx(137, rel=0.1) and 0.05 * Jw + V0 == pytest.approx(425, rel=0.1)
    assert np.abs(es[3000:, 0]).max() < 0.005     # measured late |e1| over 3-5 s: 0.0028 rad (Fig. 4.7: ~0.01)


def test_fig_4_9_scenario_full_box_gains_leave_the_domain():
    K, _ = _gains_at(1.0)
    _, _, _, _, info, term = _run(K, 1.0)
    assert term and info["t"] < 0.8 and info["termination"].startswith("domain: x2")
