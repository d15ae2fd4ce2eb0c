"""Thesis Chapter 4 with parametric Lyapunov functions: example (4.30) (Sec. 4.5.1, Table 4.1)
and the pendulum (4.81) (Sec. 4.5.2, Table 4.2).

What is asserted, and against what:
* min gamma^2 of Thm 4.5 for the gains of the fixed-LF design (Thm 4.4, a1 = 0.001, a2 = 100, full
  box; the first ILMI iterate of Alg. 4.2): 0.0731 vs the thesis's 0.076 (tolerance 5 %), and
  strictly below the fixed-LF value of the same design.
* Table 4.1: the printed *fixed-LF* gains pass Thm 4.5 (our implementation, our model (4.30)) at
  gamma^2 = 0.1 (min 0.096-0.098) -- an independent consistency check of model and theorem.  The
  printed *PLF* gains do not: their minimum gamma^2 under (4.37)-(4.41) is 0.50 (0.4956 CVXOPT); frozen parameters
  (rate box 0) already need 0.275 while the nominal model (theta = 0) gives 0.0137, so the
  printed gains only miss the level through the theta-dependence.  The printed P0, P1, P2 with
  those gains violate (4.38) at samples of the box (lambda_max ~ +0.09).  We cannot make the
  printed PLF column follow from the printed equations.
* Table 4.2: the printed PLF gains pass Thm 4.7 at rho^2 = 0.05 (their min rho^2 is 0.0412).
"""
import numpy as np
import pytest

from controllers.lmi.hinf import hinf_stabilize, hinf_tracking
from controllers.lmi.parametric import check_plf, plf_analysis, plf_system
from models.library import get_model

K41_PLF = np.array([[-41.87, -379.3, 135.8, 26.85], [-42.09, -381.6, 136.7, 27.02],
                    [-34.73, -310.3, 110.0, 21.76], [-35.12, -314.1, 111.4, 22.06]])[:, None, :]
K41_FLF = np.array([[-124.7, -1472, 604.2, 99.60], [-124.5, -1469, 603.3, 99.44],
                    [-105.4, -1238, 506.7, 83.60], [-107.6, -1265, 517.7, 85.42]])[:, None, :]
K42_PLF = np.array([[[10.139, 2.4517, 0.1307, 0.0123]], [[9.3189, 3.0388, 0.2819, 0.0627]]])
AR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]])
DR_482 = np.array([[0.0], [1.0]])


def _sym(rows):
    n = len(rows)
    M = np.zeros((n, n))
    for i, row in enumerate(rows):
        for j, v in enumerate(row):
            M[i, j] = M[j, i] = v
    return M


@pytest.fixture(scope="module")
def lee4():
    m = get_model("lee4_4rule")
    return m, plf_system(m, "hinf", Q=1.0)


def test_plf_min_gamma2_example_4_30_beats_fixed(lee4):
    m, sysd = lee4
    fixed = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0))
    an = plf_analysis(sysd, fixed.gains["K"])
    check = check_plf(sysd, fixed.gains["K"], an.P0, an.Pl, an.gamma2, n_samples=300)
    print(f"\n(4.30) min gamma^2: PLF {an.gamma2:.4f} (thesis 0.076), fixed {fixed.bound['value']:.4f} "
          f"(thesis 0.087); PLF sample check max eig {check['max_eig_condition']:.2e}")
    assert an.report.passed and check["passed"]
    assert an.gamma2 == pytest.approx(0.076, rel=0.05)
    assert an.gamma2 < fixed.bound["value"]


def test_table_4_1_printed_fixed_gains_pass_thm_4_5_at_0_1(lee4):
    _, sysd = lee4
    an = plf_analysis(sysd, K41_FLF)
    # 0.0963 (CVXOPT) / 0.0979 (Clarabel, stops earlier); both verified
    assert 0.095 < an.gamma2 < 0.099


@pytest.mark.slow
def test_table_4_1_printed_plf_gains_do_not_reach_0_1(lee4):
    from dataclasses import replace
    _, sysd = lee4
    # the optimum of this SDP is 0.4956 (CVXOPT); Clarabel stops at 0.527 -- both verified points,
    # both five times the printed level 0.1
    assert 0.49 < plf_analysis(sysd, K41_PLF).gamma2 < 0.53
    frozen = replace(sysd, rate_box=np.zeros((2, 2)))
    assert 0.25 < plf_analysis(frozen, K41_PLF).gamma2 < 0.28
    nominal = replace(sysd, theta_box=np.zeros((2, 2)), rate_box=np.zeros((2, 2)))
    assert plf_analysis(nominal, K41_PLF).gamma2 == pytest.approx(0.0137, rel=0.03)
    P0 = _sym([[0.1814], [1.6846, 23.09], [-0.6131, -9.4643, 4.2464], [-0.1211, -1.873, 0.8597, 0.263]])
    P1 = 1e-6 * _sym([[-0.743], [-7.247, 25.319], [3.6347, 20.19, 93.15], [0.5971, -0.992, 10.07, 5004]])
    P2 = _sym([[0.0202], [0.2603, 3.0825], [-0.0986, -1.3846, 0.6414], [-0.0196, -0.2604, 0.12, 0.0191]])
    c = check_plf(sysd, K41_PLF, P0, np.stack([P1, P2]), 0.1, n_samples=100)
    assert c["min_eig_P"] > 0 and c["max_eig_condition"] > 0.05


def test_table_4_2_printed_plf_gains_pass_thm_4_7_at_0_05():
    m = get_model("pendulum_2rule")
    sysd = plf_system(m, "tracking", Q=100 * np.eye(2), Ar=AR_482, Dr=DR_482)
    an = plf_analysis(sysd, K42_PLF)
    print(f"\nTable 4.2 PLF gains: min rho^2 under Thm 4.7 = {an.gamma2:.4f} (designed for 0.05)")
    assert an.report.passed and an.gamma2 == pytest.approx(0.0412, rel=0.03) and an.gamma2 < 0.05


def test_pendulum_plf_of_fixed_gains_beats_fixed_rho2():
    m = get_model("pendulum_2rule")
    fixed = hinf_tracking(m, AR_482, 100 * np.eye(2), Dr=DR_482, gain_limits=(0.001, 10.0))
    K = np.concatenate([fixed.gains["K1"], fixed.gains["K2"]], axis=2)
    sysd = plf_system(m, "tracking", Q=100 * np.eye(2), Ar=AR_482, Dr=DR_482)
    an = plf_analysis(sysd, K)
    check = check_plf(sysd, K, an.P0, an.Pl, an.gamma2, n_samples=300)
    print(f"\n(4.81) min rho^2: fixed {fixed.bound['value']:.4f} (thesis 0.0326), PLF with those gains "
          f"{an.gamma2:.2e} (thesis PLF 0.01)")
    assert fixed.bound["value"] == pytest.approx(0.0286, rel=0.02)
    assert check["passed"] and an.gamma2 < fixed.bound["value"]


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
    import envs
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
    import envs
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
