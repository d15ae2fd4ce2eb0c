"""Environments: gymnasium compliance, seeding, delay, mass schedules, disturbances, reference,
rendering, vector envs and input validation."""


import math
import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from scipy.integrate import solve_ivp

from tsfuzzy import envs
from tsfuzzy.envs import presets
from tsfuzzy.envs.specs import DelaySpec, DisturbanceSpec, NoiseSpec, PerturbationSpec
from tsfuzzy.models.plants import cartpole as cp_mod
from tsfuzzy.models.plants import lee4 as lee4_mod
from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K

ALL_IDS = sorted(envs.ENV_IDS)
MUJOCO_IDS = ["TSFuzzy/CartPole-v0", "TSFuzzy/FlexJoint-v0", "TSFuzzy/TORA-v0", "TSFuzzy/TwoLink-v0"]


def make(env_id, **kw):
    return gym.make(env_id, **kw).unwrapped


# ----------------------------------------------------------------------------- compliance
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_check_env(env_id):
    env = make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # infinite observation bounds, unnormalized actions
        check_env(env, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ["TSFuzzy/TwoLink-v0", "TSFuzzy/CartPole-v0"])
def test_check_env_with_all_specs(env_id):
    sc = {"TSFuzzy/TwoLink-v0": "thesis_5.7.1", "TSFuzzy/CartPole-v0": "thesis_4.5.2"}[env_id]
    env = make(env_id, scenario=sc, delay=0.03, noise=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_sync_vector_env(env_id):
    vec = gym.vector.SyncVectorEnv([lambda: gym.make(env_id) for _ in range(2)])
    obs, info = vec.reset(seed=3)
    assert obs.shape == (2,) + vec.single_observation_space.shape
    for _ in range(3):
        obs, rew, term, trunc, info = vec.step(vec.action_space.sample())
    assert rew.shape == (2,) and np.all(np.isfinite(obs))
    assert info["x"].shape[0] == 2 and info["t"].shape == (2,)
    vec.close()


# ----------------------------------------------------------------------------- observation, info
def test_observation_layout_and_info_keys():
    env = make("TSFuzzy/CartPole-v0", reference="eq2.49")
    obs, info = env.reset(seed=0)
    assert obs.shape == (6,)
    assert env.obs_slices == {"x": slice(0, 2), "extra": slice(2, 4), "x_r": slice(4, 6)}
    obs, r, term, trunc, info = env.step(np.array([1.0]))
    assert set(info) == {"t", "x", "x_r", "e", "u", "u_cmd", "w", "masses", "delay", "cost", "termination",
                         "saturated"}
    np.testing.assert_array_equal(obs[:4], info["x"])
    np.testing.assert_array_equal(obs[4:], info["x_r"])
    np.testing.assert_array_equal(info["e"], info["x"][:2] - info["x_r"])
    assert info["t"] == pytest.approx(env.control_dt) and env.time == info["t"]
    np.testing.assert_array_equal(env.state, info["x"])
    assert info["masses"] == {"cart": 9.0, "pole": 2.5} and info["delay"] == 0.0
    assert r == -info["cost"]
    # without reference: no x_r in the observation
    assert make("TSFuzzy/CartPole-v0").observation_space.shape == (4,)
    assert make("TSFuzzy/TwoLink-v0", reference="eq3.54").observation_space.shape == (8,)


def test_reward_is_guaranteed_cost_integrand():
    Q, R = np.diag([3.0, 0.5]), 2.0
    env = make("TSFuzzy/CartPole-v0", Q=Q, R=R)
    env.reset(seed=0)
    u = np.array([7.0])
    _, r, _, _, info = env.step(u)
    e = info["e"]
    assert -r == pytest.approx((e @ Q @ e + R * 49.0) * env.control_dt, rel=1e-13)


def test_actions_are_clipped_to_actuator_limits():
    env = make("TSFuzzy/TwoLink-v0")
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([100.0, -100.0]))
    np.testing.assert_array_equal(info["u"], [25.0, -15.0])


# ----------------------------------------------------------------------------- seeding
@pytest.mark.parametrize("env_id", ["TSFuzzy/CartPole-v0", "TSFuzzy/Lee4-v0"])
def test_seeded_reset_is_bit_for_bit_reproducible(env_id):
    pert = {"TSFuzzy/CartPole-v0": {"scale_range": {"pole": (0.8, 1.2), "cart": (0.9, 1.1)}},
            "TSFuzzy/Lee4-v0": {"scale_range": {"a_d1": (1.0, 3.0)}}}[env_id]

    def run(seed):
        env = make(env_id, perturbation=pert, noise=0.01, init_noise=0.05)
        rng = np.random.default_rng(0)
        obs, info = env.reset(seed=seed)
        out = [obs, info["x"], np.array(list(info["masses"].values()))]
        for _ in range(40):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.n_u))
            out += [obs, info["x"], np.array([r])]
            if term:
                break
        return np.concatenate(out)

    a, b, c = run(123), run(123), run(124)
    assert a.shape == b.shape and np.array_equal(a, b)
    assert a.shape != c.shape or not np.array_equal(a, c)


def test_per_episode_mass_range_is_drawn_from_the_seeded_generator():
    env = make("TSFuzzy/CartPole-v0", perturbation={"scale_range": {"pole": (0.8, 1.2)}})
    pole = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, "pole")
    I0 = env.model.body_inertia[pole].copy()
    seen = []
    for seed in range(5):
        _, info = env.reset(seed=seed)
        m = info["masses"]["pole"]
        assert 2.0 <= m <= 3.0 and info["masses"]["cart"] == 9.0
        assert env.model.body_mass[pole] == m
        np.testing.assert_allclose(env.model.body_inertia[pole], I0 * m / 2.5, rtol=1e-14)
        assert env.current_plant().params.m == m
        seen.append(m)
    assert len(set(seen)) == 5
    env.reset(seed=2)
    assert env.model.body_mass[pole] == seen[2]


# ----------------------------------------------------------------------------- delay
@pytest.mark.parametrize("tau", [0.024, 0.030])
def test_delay_shifts_applied_input_by_exactly_tau(tau):
    """1 ms control = 1 ms physics: u applied at step k is the command of step k - tau/h."""
    env = make("TSFuzzy/TwoLink-v0", control_dt=0.001, delay=tau, domain=False)
    n_d = round(tau / 0.001)
    env.reset(seed=0)
    rng = np.random.default_rng(1)
    cmds, applied = [], []
    for _ in range(100):
        u = rng.uniform(-5, 5, 2)
        _, _, _, _, info = env.step(u)
        cmds.append(u)
        applied.append(info["u"])
        assert info["delay"] == pytest.approx(tau)
    cmds, applied = np.array(cmds), np.array(applied)
    np.testing.assert_array_equal(applied[:n_d], 0.0)  # zero initial history
    np.testing.assert_array_equal(applied[n_d:], cmds[:-n_d])


def test_delay_at_physics_resolution_within_control_periods():
    """24 ms delay with 5 ms control: the trajectory equals an undelayed 1 ms-control run fed
    with the command sequence shifted by exactly 24 physics steps (bit for bit)."""
    rng = np.random.default_rng(2)
    cmds = rng.uniform(-3, 3, (40, 2))
    delayed = make("TSFuzzy/TwoLink-v0", delay=0.024, domain=False, init_noise=0.0)
    ref = make("TSFuzzy/TwoLink-v0", control_dt=0.001, domain=False, init_noise=0.0)
    delayed.reset(seed=0)
    ref.reset(seed=0)
    for k, u in enumerate(cmds):
        _, _, _, _, info_d = delayed.step(u)
        for j in range(5):
            jj = 5 * k + j - 24
            _, _, _, _, info_r = ref.step(cmds[jj // 5] if jj >= 0 else np.zeros(2))
        np.testing.assert_array_equal(info_d["x"], info_r["x"])


def test_delay_initial_history_callable_and_constant():
    phi = lambda t: [math.sin(100 * t), 2.0]  # noqa: E731
    env = make("TSFuzzy/TwoLink-v0", control_dt=0.001, delay=DelaySpec(tau=0.005, history=phi))
    env.reset(seed=0)
    got = [env.step(np.zeros(2))[4]["u"] for _ in range(6)]
    for j in range(5):
        t = -0.005 + 0.001 * j
        np.testing.assert_allclose(got[j], [math.sin(100 * t), 2.0], rtol=1e-15)
    np.testing.assert_array_equal(got[5], [0.0, 0.0])
    env = make("TSFuzzy/CartPole-v0", control_dt=0.001, delay={"tau": 0.003, "history": 4.0})
    env.reset(seed=0)
    assert [env.step(np.zeros(1))[4]["u"][0] for _ in range(4)] == [4.0, 4.0, 4.0, 0.0]


def test_ode_env_delay_is_exact():
    env = make("TSFuzzy/Lee4-v0", control_dt=0.001, delay=0.03, domain=False)
    env.reset(seed=0)
    cmds = np.linspace(-1, 1, 60)
    applied = [env.step(np.array([c]))[4]["u"][0] for c in cmds]
    np.testing.assert_array_equal(applied[:30], 0.0)
    np.testing.assert_array_equal(applied[30:], cmds[:30])


# ----------------------------------------------------------------------------- mass schedules
def test_mass_schedule_changes_mujoco_body_mass():
    """thesis_2.5.1: m(t) = 2.5 + 0.5 sin 5t, M(t) = 9 + sin 4t at every physics step."""
    env = make("TSFuzzy/CartPole-v0", perturbation="thesis_2.5.1", domain=False)
    m = env.model
    pole = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "pole")
    cart = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "cart")
    I0 = m.body_inertia[pole].copy() / 2.5
    _, info = env.reset(seed=0)
    assert info["masses"] == {"cart": 9.0, "pole": 2.5}
    for k in range(1, 60):
        _, _, _, _, info = env.step(np.zeros(1))
        t_last = (k * env.frame_skip - 1) * env.physics_dt  # start of the last physics step
        assert m.body_mass[pole] == pytest.approx(2.5 + 0.5 * math.sin(5 * t_last), rel=1e-14)
        assert m.body_mass[cart] == pytest.approx(9 + math.sin(4 * t_last), rel=1e-14)
        np.testing.assert_allclose(m.body_inertia[pole], I0 * m.body_mass[pole], rtol=1e-13)
        assert info["masses"]["pole"] == m.body_mass[pole]
    plant = env.current_plant()
    assert (plant.params.m, plant.params.M) == (m.body_mass[pole], m.body_mass[cart])


def test_mass_schedule_presets_are_the_seeds():
    t = np.linspace(0, 3, 7)
    s = presets.PERTURBATION_SCHEDULES
    np.testing.assert_allclose(s["thesis_3.5.2"].bodies["pole"](t), 2.5 + 0.5 * np.sin(5 * t) ** 2)
    np.testing.assert_allclose(s["thesis_5.7.1"].bodies["link1"](t), 1 + 0.05 * np.sin(2 * t))
    np.testing.assert_allclose(s["thesis_5.7.1"].bodies["link2"](t), 1 + 0.05 * np.cos(2 * t))


def test_constant_scale_and_custom_schedule_callable():
    env = make("TSFuzzy/TwoLink-v0", perturbation=PerturbationSpec(scale={"link1": 1.1},
                                                                 schedule={"link2": lambda t: 1.0 + 0.0 * t + 0.2}))
    _, info = env.reset(seed=0)
    assert info["masses"] == pytest.approx({"link1": 1.1, "link2": 1.2})
    _, _, _, _, info = env.step(np.zeros(2))
    assert info["masses"] == pytest.approx({"link1": 1.1, "link2": 1.2})


# ----------------------------------------------------------------------------- disturbances
def _seed_xdot_from_last_step(env, x_prev):
    """Seed-state derivative that MuJoCo used in the last physics step (qacc stays in data)."""
    d = env.data
    qpos, qvel = env.plant.mujoco_from_state(x_prev)
    return env.plant.state_derivative_from_mujoco(qvel, d.qacc)


def test_state_disturbance_4_81_enters_x2_dot_exactly():
    env = make("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", control_dt=0.001, domain=False)
    p = env.plant.params
    _, info = env.reset(seed=0)
    x_prev, u = info["x"], np.array([0.01])
    for k in range(300):
        _, _, _, _, info = env.step(u)
        xd = _seed_xdot_from_last_step(env, x_prev)
        t = k * 0.001
        w = (5 * math.sin(3 * t) / (t + 0.1)) ** 2
        np.testing.assert_allclose(xd[:2], cp_mod.dynamics(x_prev[:2], u, p, w=w), rtol=1e-9, atol=1e-9)
        assert info["w"][0] == pytest.approx(w, rel=1e-14)
        x_prev = info["x"]


def test_seed003_disturbance_enters_all_four_state_equations():
    env = make("TSFuzzy/TwoLink-v0", disturbance="seed003", control_dt=0.001, domain=False)
    _, info = env.reset(seed=0)
    x_prev = info["x"]
    h = 0.001
    for k in range(50):
        _, _, _, _, info = env.step(np.array([1.0, -0.5]))
        t = k * h
        w = np.array([0.1 * math.sin(2 * t), 0.1 * math.cos(2 * t), 0.1 * math.cos(2 * t), 0.1 * math.sin(2 * t)])
        xd = _seed_xdot_from_last_step(env, x_prev)
        # 1e-8: the 1e-9 kg m^2 point-mass inertia (test_plants measures 2.5e-9)
        np.testing.assert_allclose(xd[[1, 3]], (env.plant.dynamics(x_prev, [1.0, -0.5]) + w)[[1, 3]], rtol=1e-8)
        # position rows: semi-implicit Euler q+ = q + h (q'+ + w_position)
        x = info["x"]
        np.testing.assert_allclose(x[[0, 2]], x_prev[[0, 2]] + h * (x[[1, 3]] + w[[0, 2]]), rtol=1e-12, atol=1e-15)
        x_prev = x


def test_input_disturbance_5_7_1_is_a_generalized_force():
    env = make("TSFuzzy/TwoLink-v0", disturbance="thesis_5.7.1", control_dt=0.001)
    env.reset(seed=0)
    for k in range(20):
        _, _, _, _, info = env.step(np.zeros(2))
    t = 19 * 0.001
    w = presets.torques_5_7_1(t)
    np.testing.assert_allclose(info["w"], w, rtol=1e-14)
    np.testing.assert_allclose(env.data.qfrc_applied, env.plant.input_map @ w, rtol=1e-14)


def test_square_wave_preset_4_5_1():
    w = presets.square_wave_4_5_1(np.array([0.1, 0.6, 4.9, 5.2]))
    np.testing.assert_array_equal(w, [[1, 1], [-1, -1], [-1, -1], [0, 0]])


def test_ode_env_with_disturbance_matches_accurate_integration():
    """Lee4 + square waves (thesis 4.5.1) against solve_ivp on the same piecewise-constant u."""
    env = make("TSFuzzy/Lee4-v0", scenario="thesis_4.5.1", domain=False)
    obs, _ = env.reset(seed=0)
    us = [np.array([0.3 * math.sin(k)]) for k in range(40)]
    xs = [obs]
    for u in us:
        xs.append(env.step(u)[0])
    p = env.plant.params
    x = np.zeros(4)
    for k, u in enumerate(us):
        def rhs(t, y, u=u):
            return lee4_mod.dynamics(y, u, t, p) + lee4_mod.D @ presets.square_wave_4_5_1(t)
        t0 = k * env.control_dt
        # the square wave switches at multiples of 0.5 s: integrate piecewise between switches
        edges = [t0] + [e for e in np.arange(0.5, 6, 0.5) if t0 < e < t0 + env.control_dt] + [t0 + env.control_dt]
        for a, b in zip(edges[:-1], edges[1:]):
            x = solve_ivp(rhs, (a, b), x, rtol=1e-12, atol=1e-14).y[:, -1]
        np.testing.assert_allclose(xs[k + 1], x, atol=1e-9)


# ----------------------------------------------------------------------------- noise, termination
def test_measurement_noise_is_seeded_and_leaves_truth_and_reference_clean():
    env = make("TSFuzzy/TwoLink-v0", noise=[0.1, 0.0, 0.1, 0.0], reference="eq3.54", domain=False)
    obs, info = env.reset(seed=5)
    diffs = []
    for _ in range(400):
        obs, _, _, _, info = env.step(np.zeros(2))
        diffs.append(obs[:4] - info["x"])
        np.testing.assert_array_equal(obs[4:], info["x_r"])
    diffs = np.array(diffs)
    assert np.all(diffs[:, [1, 3]] == 0)
    assert diffs[:, [0, 2]].std() == pytest.approx(0.1, rel=0.1)


def test_termination_outside_domain_with_reason():
    env = make("TSFuzzy/CartPole-v0", init_noise=0.0, x0=[1.0, 0.0])
    env.reset(seed=0)
    for _ in range(200):
        obs, _, term, trunc, info = env.step(np.zeros(1))
        if term:
            break
    assert term and not trunc and info["termination"].startswith("domain: x1=")
    assert np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError):
        env.step(np.zeros(1))


def test_mujoco_instability_terminates_without_nan():
    env = make("TSFuzzy/CartPole-v0", domain=False, init_noise=0.0)
    messages = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)  # keep MuJoCo from writing MUJOCO_LOG.TXT
    try:
        obs0, _ = env.reset(seed=0, options={"x0": [0.5, 1e12, 0.0, 0.0]})
        obs, _, term, _, info = env.step(np.zeros(1))
    finally:
        mujoco.set_mju_user_warning(previous)
    assert messages and "unstable" in messages[0]
    assert term and info["termination"].startswith("instability: MuJoCo reports bad qvel")
    assert np.all(np.isfinite(obs))


def test_truncation_at_t_final():
    env = make("TSFuzzy/TORA-v0", t_final=0.05)
    env.reset(seed=0)
    out = [env.step(np.zeros(1))[3] for _ in range(10)]
    assert out == [False] * 9 + [True]


# ----------------------------------------------------------------------------- rendering
@pytest.mark.parametrize("env_id", MUJOCO_IDS)
def test_render_rgb_array(env_id):
    env = make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 10 and len(np.unique(img.reshape(-1, 3), axis=0)) > 20
    env.close()


def test_render_draws_reference_ghost():
    kw = dict(render_mode="rgb_array", width=160, height=160, init_noise=0.0)
    with_ref = make("TSFuzzy/TwoLink-v0", reference="eq3.54", **kw)
    without = make("TSFuzzy/TwoLink-v0", **kw)
    with_ref.reset(seed=0)
    without.reset(seed=0)
    a, b = with_ref.render(), without.render()
    assert np.abs(a.astype(int) - b).sum() > 1000  # the ghost arm at x_r(0) = [-0.5, 0, 0.5, 0]
    with_ref.close()
    without.close()


# ----------------------------------------------------------------------------- specs, make_env
def test_make_env_from_plain_dicts_and_reset_options():
    env = envs.make_env("TSFuzzy/TwoLink-v0", scenario="seed003_tracking",
                        perturbation={"scale": {"link2": 1.05}}, noise={"std": 0.0})
    u = env.unwrapped
    assert u.tau == pytest.approx(0.03) and u.plant.params.g == 9.8
    _, info = env.reset(seed=0)
    assert info["masses"]["link2"] == pytest.approx(1.05)
    np.testing.assert_array_equal(info["x"], [0.5, 0.0, -0.5, 0.0])
    _, info = env.reset(options={"delay": {"tau": 0.024}, "x0": [0.1, 0, 0, 0]})
    assert info["delay"] == pytest.approx(0.024) and info["x"][0] == 0.1
    _, info = env.reset()
    assert info["delay"] == pytest.approx(0.024) and info["x"][0] == 0.5  # specs persist, x0 does not
    assert DelaySpec.from_any({"tau": 0.01}) == DelaySpec(tau=0.01) == envs.coerce_spec("delay", 0.01)


@pytest.mark.parametrize("plant, scenarios", sorted(presets.SCENARIOS.items()))
def test_every_scenario_builds_and_steps(plant, scenarios):
    env_id = {"cartpole": "TSFuzzy/CartPole-v0", "two_link": "TSFuzzy/TwoLink-v0", "tora": "TSFuzzy/TORA-v0",
              "flexjoint": "TSFuzzy/FlexJoint-v0", "lee4": "TSFuzzy/Lee4-v0", "buck": "TSFuzzy/Buck-v0"}[plant]
    for name in scenarios:
        env = make(env_id, scenario=name)
        obs, info = env.reset(seed=0)
        x0 = presets.SCENARIOS[plant][name]["x0"]
        np.testing.assert_array_equal(info["x"][: len(x0)], x0)
        # a seeded draw: unseeded, 1 % of the Lee4 x(0) scenarios' draws (|u| ~ 280 of their +-1000) blow
        # the state past 1e148 within the step (the env ends it at the domain with reward -inf: a failing
        # run, not this test's subject)
        env.action_space.seed(0)
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and math.isfinite(r)


BAD_INPUTS = [
    (dict(perturbation={"scale": {"pole": -1.0}}), "-1.0"),
    (dict(perturbation={"scale": {"pole": 0.0}}), "0.0"),
    (dict(perturbation={"scale_range": {"pole": (1.2, 0.8)}}), r"\(1.2, 0.8\)"),
    (dict(perturbation={"scale": {"wheel": 1.0}}), "wheel"),
    (dict(perturbation="no_such_schedule"), "no_such_schedule"),
    (dict(perturbation="thesis_5.7.1"), "thesis_5.7.1"),  # a two-link schedule on the cart-pole
    (dict(delay=-0.01), "-0.01"),
    (dict(delay=30.0), "30.0"),  # longer than the 20 s episode
    (dict(delay=0.0105), "0.0105"),  # not a multiple of the 1 ms physics step
    (dict(delay={"tau": 0.01, "history": [1.0, 2.0]}), r"\[1.0, 2.0\]"),
    (dict(disturbance="no_such_disturbance"), "no_such_disturbance"),
    (dict(disturbance="seed003"), "seed003"),  # a two-link disturbance on the cart-pole
    (dict(disturbance={"signal": 3.0}), "3.0"),
    (dict(disturbance=DisturbanceSpec(signal=lambda t: [t, t], entry="input")), r"\(2,\)"),
    (dict(disturbance=DisturbanceSpec(signal=lambda t: t, entry="state", D=np.ones((3, 1)))), r"\(3, 1\)"),
    (dict(disturbance={"signal": lambda t: t, "entry": "sideways"}), "sideways"),
    (dict(noise=-0.1), "-0.1"),
    (dict(noise=[0.1, 0.1, 0.1]), r"\[0.1, 0.1, 0.1\]"),
    (dict(reference="no_such_reference"), "no_such_reference"),
    (dict(reference="eq3.54"), r"\(4, 4\)"),  # 4-state reference on a 2-state plant
    (dict(reference={"A_r": [[0, 1], [-4, -3]], "x0": [1, 2, 3]}), r"\(3,\)"),
    (dict(x0=[0.1, 0.2, 0.3]), r"\[0.1, 0.2, 0.3\]"),
    (dict(Q=np.ones((3, 3))), "Q"),
    (dict(R=[1.0, 2.0]), "R"),
    (dict(control_dt=0.0015), "0.0015"),
    (dict(physics_dt=-1e-3), "-0.001"),
    (dict(domain=[[0, 1]]), r"\[\[0, 1\]\]"),
    (dict(scenario="no_such_scenario"), "no_such_scenario"),
    (dict(params={"m": -2.0}), "-2.0"),
    (dict(render_mode="rgb_arrays"), "rgb_arrays"),
    (dict(width=0), "0"),
]


@pytest.mark.filterwarnings("ignore::UserWarning")
@pytest.mark.parametrize("kwargs, match", BAD_INPUTS, ids=[str(i) for i in range(len(BAD_INPUTS))])
def test_bad_input_raises_value_error_naming_the_value(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make("TSFuzzy/CartPole-v0", **kwargs)


def test_bad_step_and_reset_input():
    env = make("TSFuzzy/TwoLink-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"\(3,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match="nan"):
        env.step(np.array([np.nan, 0.0]))
    with pytest.raises(ValueError, match="bogus"):
        env.reset(options={"bogus": 1})
    with pytest.raises(ValueError, match="reference"):
        env.reset(options={"reference": "eq3.54"})  # would change the observation space
    with pytest.raises(ValueError, match="x_r0"):
        make("TSFuzzy/TwoLink-v0", reference="eq3.54").reset(options={"x_r0": [1.0]})
    with pytest.raises(ValueError, match="no_kind"):
        envs.coerce_spec("no_kind", {})
    with pytest.raises(ValueError, match="taux"):
        DelaySpec.from_any({"taux": 1.0})
    with pytest.raises(ValueError, match=r"\(1, 1\)"):
        NoiseSpec(std=[[5.0]])
    with pytest.raises(ValueError, match="no/such"):
        envs.make_env("no/such")


def test_precomputed_windows_roll_over_seamlessly():
    """Schedules and disturbances are precomputed in windows of physics steps; crossing a window
    boundary changes nothing (compare with a window as long as the episode)."""
    kw = dict(scenario="thesis_5.7.1", domain=False, t_final=2.5)
    a, b = make("TSFuzzy/TwoLink-v0", **kw), make("TSFuzzy/TwoLink-v0", **kw)
    b._WINDOW = 10**6
    for env in (a, b):
        env.reset(seed=0)
    for _ in range(500):
        ia, ib = a.step(np.array([0.5, -0.2]))[4], b.step(np.array([0.5, -0.2]))[4]
    np.testing.assert_array_equal(ia["x"], ib["x"])
    assert ia["masses"] == ib["masses"] and np.array_equal(ia["w"], ib["w"])
    c = make("TSFuzzy/Buck-v0", perturbation={"schedule": {"V_in": lambda t: 30 + 3 * np.sin(300 * t)}},
             domain=False, t_final=0.03)
    c.reset(seed=0)
    for _ in range(300):
        info = c.step(np.array([0.45]))[4]
    assert info["masses"]["V_in"] == pytest.approx(30 + 3 * math.sin(300 * (2999 * 1e-6)), rel=1e-12)


def test_thesis_gain_tracks_reference_on_mujoco_cartpole():
    """End-to-end sign check: the rule-1 gain of thesis Table 2.2, u = K (x - x_r), stabilizes the
    MuJoCo cart-pole from x(0) = [pi/3, 0] under the Sec. 2.5.1 mass schedule and tracks eq. (2.49)."""
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_2.5.1").unwrapped
    K = TABLE_2_2_K[0, 0]          # thesis Table 2.2, rule 1
    out = envs.run_episode(env, lambda o: np.array([K @ (o[:2] - o[4:6])]), seed=0)
    assert out["termination"] == "" and out["t"][-1] == pytest.approx(20.0)
    late = out["t"] > 10.0
    assert np.abs(out["x"][late, 0] - out["x_r"][late, 0]).max() < 0.06


def test_signal_callables_scalar_only_and_list_returning_are_evaluated_correctly():
    """A list-returning numpy callable must not be taken as transposed time series."""
    sig_np = lambda t: [np.sin(t), 0.5 * np.cos(t)]  # noqa: E731  (shape (2, N) on arrays)
    sig_math = lambda t: [math.sin(t), 0.5 * math.cos(t)]  # noqa: E731  (scalar only)
    outs = []
    for sig in (sig_np, sig_math):
        env = make("TSFuzzy/TwoLink-v0", disturbance={"signal": sig}, control_dt=0.001)
        env.reset(seed=0)
        for _ in range(3):
            info = env.step(np.zeros(2))[4]
        outs.append(info["w"])
    np.testing.assert_allclose(outs[0], [math.sin(0.002), 0.5 * math.cos(0.002)], rtol=1e-15)
    np.testing.assert_array_equal(outs[0], outs[1])


def test_rejected_reset_option_keeps_the_previous_spec():
    env = make("TSFuzzy/TwoLink-v0", disturbance="thesis_5.7.1", reference="eq3.54")
    env.reset(seed=0)
    with pytest.raises(ValueError):
        env.reset(options={"disturbance": {"signal": lambda t: [t, t, t]}})
    with pytest.raises(ValueError):
        env.reset(options={"reference": {"A_r": np.eye(3)}})
    _, info = env.reset(seed=0)
    info = env.step(np.zeros(2))[4]
    assert info["w"].shape == (2,) and info["x_r"].shape == (4,)
