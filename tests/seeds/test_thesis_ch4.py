"""Thesis Chapter 4 with parametric Lyapunov functions: example (4.30) (Sec. 4.5.1, Table 4.1)
and the pendulum (4.81) (Sec. 4.5.2, Table 4.2).  The minimum levels (0.076, 0.01) and which
procedure gives them: tests/seeds/test_thesis_ch4_readings.py.

What is asserted, and against what (bounds from feasibility solves of one compiled problem,
``PLFLevelCheck``; lower bounds from the frozen-parameter H-infinity norms, numpy, which no
Lyapunov function can beat):
* Reading (B) of the minimum (Step 4 minimizing gamma^2 for the gains of the fixed-LF minimum
  design, a1 = 0.001, a2 = 100, full box): gamma^2 in (0.0725, 0.0735], 4 % below the thesis's
  0.076 and strictly below the fixed-LF value of the same design (0.1555).  The same reading gives
  2.3e-4 against 0.01 on the pendulum, so the match here is not evidence for it.
* Table 4.1: the printed *fixed-LF* gains pass Thm 4.5 on our model (4.30) at gamma^2 = 0.1 (their
  minimum is in (0.095, 0.097]) -- an independent consistency check of model and theorem.  The
  printed *PLF* gains cannot: their frozen-parameter closed loops alone have H-infinity norm^2
  0.157 > 0.1 at a vertex of the theta box, so no P(theta) of any form certifies 0.1 (Thm 4.5 gives
  them 0.50: they pass at 0.53).  The printed P0, P1, P2 with those gains violate (4.38) at
  samples of the box (lambda_max ~ +0.09).  The printed PLF column cannot follow from the printed
  equations and model.
* Table 4.2: the printed PLF gains pass Thm 4.7 at rho^2 = 0.05 (their min rho^2 is 0.0412, the
  frozen lower bound 0.0256).  The printed P0..P3 violate (4.69) at theta = (1, 1, 1), rate
  (-4, -4, -4), rule 2 by lambda_max = +5.7; not a rounding effect: our certificate for the same
  gains rounded to 3 significant digits keeps its margin (-3.8e-4).
"""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.parametric import PLFLevelCheck, check_plf, plf_analysis, plf_system
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed import thesis_4 as printed

from . import _ch4_data as D

K41_PLF, K41_FLF = (np.array(K, float)[:, None, :] for K in (printed.K41_PLF, printed.K41_FLF))   # Table 4.1
K42_PLF = np.array(printed.K42_PLF, float)[:, None, :]                                            # Table 4.2
AR_482, DR_482 = printed.AR_482, printed.DR_482


@pytest.fixture(scope="module")
def lee4():
    m = get_model("lee4_4rule")
    return m, plf_system(m, "hinf", Q=1.0)


def _lee4_frozen_hinf2(m, K):
    """max over theta vertices and rules of the frozen (A_i(theta) + B_i(theta) K_i, D_i, C_i)
    H-infinity norm^2 (numpy frequency grid; a lower bound of any certified gamma^2)."""
    import itertools
    best = 0.0
    for v in itertools.product(*m.parametric.theta_box.tolist()):
        A, B = m.parametric.at(m.A, m.B, np.array(v))
        for i in range(m.n_rules):
            best = max(best, D.frozen_hinf2_lower(A[i] + B[i] @ K[i], m.D[i], m.C[i]))
    return best


def test_plf_reading_B_example_4_30_below_fixed(lee4):
    m, sysd = lee4
    fixed = D.lee4_fixed_min()
    K = fixed.gains["K"]
    chk = PLFLevelCheck(sysd, K)
    an = chk.check(0.0735)
    check = check_plf(sysd, K, an.P0, an.Pl, 0.0735, n_samples=300)
    assert an.report.passed and check["passed"]
    assert not chk.passes(0.0725)
    assert 0.0735 == pytest.approx(printed.MIN_LEVELS["plf_gamma2"], rel=0.04)
    assert 0.0735 < fixed.bound["value"] == pytest.approx(0.1555, rel=0.01)
    assert _lee4_frozen_hinf2(m, K) == pytest.approx(0.0620, rel=0.03)     # < 0.0725: consistent


def test_table_4_1_printed_fixed_gains_pass_thm_4_5_at_0_1(lee4):
    m, sysd = lee4
    chk = PLFLevelCheck(sysd, K41_FLF)
    assert chk.passes(0.1) and chk.passes(0.097) and not chk.passes(0.095)
    assert _lee4_frozen_hinf2(m, K41_FLF) == pytest.approx(0.0486, rel=0.03)


def test_table_4_1_printed_plf_gains_cannot_reach_0_1(lee4):
    m, sysd = lee4
    low = _lee4_frozen_hinf2(m, K41_PLF)
    assert low == pytest.approx(0.157, rel=0.03) and low > 0.1
    assert PLFLevelCheck(sysd, K41_PLF).passes(0.53)
    P0, P1, P2 = D.P41
    c = check_plf(sysd, K41_PLF, P0, np.stack([P1, P2]), 0.1, n_samples=100)
    assert c["min_eig_P"] > 0 and c["max_eig_condition"] > 0.05


def test_table_4_2_printed_plf_gains_pass_thm_4_7_at_0_05():
    m = get_model("pendulum_2rule")
    sysd = plf_system(m, "tracking", Q=100 * np.eye(2), Ar=AR_482, Dr=DR_482)
    an = plf_analysis(sysd, K42_PLF)
    print(f"\nTable 4.2 PLF gains: min rho^2 under Thm 4.7 = {an.gamma2:.4f} (designed for 0.05)")
    assert an.report.passed and an.gamma2 == pytest.approx(0.0412, rel=0.03) and an.gamma2 < 0.05
    assert D.pendulum_frozen_hinf2(K42_PLF[:, 0]) == pytest.approx(0.0256, rel=0.03)
    # the printed P(theta): (4.69) fails at a vertex; our P for the same gains survives rounding
    worst, where = D.pendulum_vertex_worst(K42_PLF[:, 0], D.P42[0], np.stack(D.P42[1:]), 0.05)
    assert worst == pytest.approx(5.72, rel=0.01) and where == ((1.0, 1.0, 1.0), (-4.0, -4.0, -4.0), "ii,i=2")
    ours = plf_analysis(sysd, K42_PLF, gamma2=0.05)
    r3 = [np.array([float(f"{x:.3g}") for x in M.ravel()]).reshape(M.shape) for M in (ours.P0, ours.Pl)]
    assert D.pendulum_vertex_worst(K42_PLF[:, 0], r3[0], r3[1], 0.05)[0] < -1e-4


def test_table_4_2_printed_P_fails_the_printed_minus_rate_form_too():
    """Theorem 4.7 prints Lambda = ... - (P(omega) - P0) + Q, the proof (4.74) + dP/dt (what the code
    implements).  The rate box {-4, 4}^3 is symmetric, so the printed form over all rate vertices is the same
    set of conditions with omega -> -omega: the printed P0..P3 fail it by the same +5.72, now at the rate vertex
    (4, 4, 4).  The printed P cannot follow from Thm 4.7 under either sign."""
    worst, where = D.pendulum_vertex_worst(K42_PLF[:, 0], D.P42[0], np.stack(D.P42[1:]), 0.05, rate_sign=-1.0)
    plus, _ = D.pendulum_vertex_worst(K42_PLF[:, 0], D.P42[0], np.stack(D.P42[1:]), 0.05)
    assert worst == pytest.approx(plus, rel=1e-12) and worst == pytest.approx(5.72, rel=0.01)
    assert where == ((1.0, 1.0, 1.0), (4.0, 4.0, 4.0), "ii,i=2")


# ------------------------------------------------ the printed gains on the ODE / MuJoCo plants
def _run_regulation(env, model, K, clip):
    obs, _ = env.reset(seed=0)
    xs, us = [], []
    while True:
        x = obs[:model.n_states]
        mu = model.memberships(np.clip(x, *clip))
        u = (mu @ K[:, 0, :]) @ x
        xs.append(x)
        us.append(u)
        obs, _, term, trunc, info = env.step(np.array([u]))
        if term or trunc:
            return np.array(xs), np.array(us), info, term


def test_fig_4_4_scenario_runs_the_printed_gains():
    """Scenario lee4/thesis_4.5.1_x0 (Figs. 4.4-4.5): no longer ends at 14-25 ms (actuator limit
    lifted to 1000, domain widened; see envs/presets.py)."""
    from tsfuzzy import envs
    m = get_model("lee4_4rule")
    clip = ([-0.8, -1e9, -0.6, -1e9], [0.8, 1e9, 0.6, 1e9])   # memberships hold their edge values outside
    env = envs.make_env("TSFuzzy/Lee4-v0", scenario="thesis_4.5.1_x0", control_dt=1e-3, t_final=3.0)
    xs, us, info, term = _run_regulation(env, m, K41_PLF, clip)
    assert not term and info["t"] == pytest.approx(3.0)
    # measured: |u| <= 98.4; x(3 s) = [-0.033, 0.001, 0.111, -0.600] (x4 decays slowly; |x| < 0.011 at 15 s)
    assert np.abs(us).max() < 100 and np.abs(info["x"][:2]).max() < 0.05 and np.abs(info["x"]).max() < 0.65
    # fixed-LF gains: u(0) = K x(0) = -357 (Fig. 4.5's inset reaches about -300), x1 swings to -2 (Fig. 4.4)
    env = envs.make_env("TSFuzzy/Lee4-v0", scenario="thesis_4.5.1_x0", physics_dt=1e-4, control_dt=1e-4, t_final=0.3)
    xs, us, info, term = _run_regulation(env, m, K41_FLF, clip)
    assert not term
    assert us[0] == pytest.approx(-357.2, abs=0.5) and xs[:, 0].min() == pytest.approx(-1.99, abs=0.03)


@pytest.mark.slow
def test_fig_4_9_pendulum_printed_plf_gains_track_on_mujoco():
    """cartpole/thesis_4.5.2 with Table 4.2's PLF gains at the 1 ms step (the fixed-LF gains need
    <= 0.27 ms by controllers.stepsize and track at 0.2 ms)."""
    from tsfuzzy import envs
    m = get_model("pendulum_2rule")
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", control_dt=1e-3, t_final=5.0)
    obs, _ = env.reset(seed=0)
    sl = env.unwrapped.obs_slices
    es = []
    while True:
        x, xr = obs[sl["x"]], obs[sl["x_r"]]
        Kmu = np.einsum("i,imn->mn", m.memberships(x), K42_PLF)
        obs, _, term, trunc, info = env.step(Kmu[:, :2] @ (x - xr) + Kmu[:, 2:] @ xr)
        es.append(info["e"])
        if term or trunc:
            break
    es = np.array(es)
    assert not term and info["t"] == pytest.approx(5.0)
    assert np.abs(es[3000:]).max() < 0.015        # measured 0.0083 over 3-6 s
