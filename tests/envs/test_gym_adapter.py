"""gymnasium's own MuJoCo envs as testbed targets (envs.gym_adapter): the adapter's observation
map and control period equal gymnasium's own definitions, its physics is gymnasium's (bit for
bit under the same actions), and the testbed's mass and delay perturbations act on gymnasium's
model; a project policy runs on the unmodified gymnasium env through StateObservation."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs.gym_adapter import GYM_TARGETS, StateObservation

IDS = sorted(GYM_TARGETS)


def _gym(gym_id):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return gym.make(gym_id)


@pytest.mark.parametrize("gym_id", IDS)
def test_observation_map_and_control_period_are_gymnasiums(gym_id):
    ref = _gym(gym_id)
    g = ref.unwrapped
    env = envs.make_env(gym_id)
    u = env.unwrapped
    # control period = frame_skip x timestep = gymnasium's dt; the episode = its max_episode_steps
    assert u.control_dt == pytest.approx(g.frame_skip * g.model.opt.timestep, rel=1e-12) and u.dt == u.control_dt
    assert u.control_dt == pytest.approx(g.dt, rel=1e-12) and u.physics_dt == g.model.opt.timestep
    assert u.max_steps == ref.spec.max_episode_steps == 1000
    # saturation = the actuators' ctrlrange = gymnasium's action space
    np.testing.assert_array_equal(u.action_space.low, g.action_space.low)
    np.testing.assert_array_equal(u.action_space.high, g.action_space.high)
    np.testing.assert_array_equal(np.c_[u.action_space.low, u.action_space.high], g.model.actuator_ctrlrange)
    # the observation map inverts gymnasium's _get_obs: angles from sin/cos, velocities below the clip
    omap = u._map
    rng = np.random.default_rng(0)
    clip = omap.velocity_clip or math.inf
    for _ in range(50):
        qpos = g.init_qpos + rng.uniform(-3.0, 3.0, g.model.nq) * np.r_[0.2, np.ones(g.model.nq - 1)]
        qvel = rng.uniform(-12.0, 12.0, g.model.nv)
        g.set_state(qpos, qvel)
        x = omap.decode(g._get_obs())
        nq = g.model.nq
        wrapped = (qpos[1:] + math.pi) % (2 * math.pi) - math.pi     # atan2's range (-pi, pi]
        np.testing.assert_allclose(x[:1], qpos[:1], rtol=0, atol=0)
        np.testing.assert_allclose(x[1:nq], wrapped if omap.position[1][0] == "sincos" else qpos[1:], atol=1e-12)
        np.testing.assert_array_equal(x[nq:], np.clip(qvel, -clip, clip))
    assert list(omap.entries) == [f"q:{g.model.joint(j).name}" for j in range(nq)] + \
        [f"v:{g.model.joint(j).name}" for j in range(nq)]
    env.close()
    ref.close()


@pytest.mark.parametrize("gym_id", IDS)
def test_the_adapters_physics_is_gymnasiums_step_for_step(gym_id):
    env = envs.make_env(gym_id, init_noise=0.0)
    u = env.unwrapped
    g = _gym(gym_id).unwrapped
    n = u.n_x // 2
    x0 = np.r_[0.05 * np.ones(n), 0.1 * np.ones(n)]
    obs, _ = u.reset(seed=0, options={"x0": x0})
    g.reset(seed=0)
    g.set_state(x0[:n], x0[n:])
    rng = np.random.default_rng(1)
    for k in range(300):
        a = rng.uniform(-1, 1, u.n_u)
        o1, _, t1, _, i1 = u.step(a)
        o2, _, t2, _, _ = g.step(a)
        np.testing.assert_array_equal(i1["x"], np.r_[g.data.qpos, g.data.qvel])
        np.testing.assert_array_equal(o1, u._map.decode(o2))
        assert t1 == t2, (k, i1["termination"])
        if t1:
            break
    assert 3 <= k < 299 and i1["termination"].startswith("domain")
    env.close()


def test_mass_and_delay_perturbations_act_on_gymnasiums_model():
    """A pole 1.5 x heavier and a delay of two control periods: the adapter's run equals the
    unmodified gymnasium env whose model has that mass, stepped with the actions two steps late
    (zero before), bit for bit; and the mass is the gymnasium model's own body_mass."""
    env = envs.make_env("InvertedPendulum-v5", init_noise=0.0, perturbation={"scale": {"pole": 1.5}}, delay=0.08,
                        domain=False)
    u = env.unwrapped
    g = _gym("InvertedPendulum-v5").unwrapped
    m0 = float(g.model.body_mass[2])
    u.reset(seed=0, options={"x0": [0.0, 0.02, 0.0, 0.0]})
    assert float(u.gym_env.model.body_mass[2]) == pytest.approx(1.5 * m0, rel=1e-15)
    g.reset(seed=0)
    g.model.body_mass[2] *= 1.5
    g.model.body_inertia[2] *= 1.5
    g.set_state(np.array([0.0, 0.02]), np.zeros(2))
    acts = [np.array([np.sin(0.3 * k)]) for k in range(40)]
    for k, a in enumerate(acts):
        _, _, _, _, info = u.step(a)
        g.step(acts[k - 2] if k >= 2 else np.zeros(1))
        np.testing.assert_array_equal(info["x"], np.r_[g.data.qpos, g.data.qvel])
    env.close()


def test_a_project_policy_on_the_unmodified_gymnasium_env():
    """StateObservation maps gymnasium's observation to the state; an LQR-like PDC policy from a
    linearization of the env's own MJCF keeps the pole up for the whole 1000-step episode."""
    from tsfuzzy.controllers.lmi import quadratic_cost_regulation
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.identify import linearize

    env = StateObservation(_gym("InvertedPendulum-v5"))
    model = linearize(env.unwrapped.fullpath, list(env.obs_map.entries), ["slide"])
    design = quadratic_cost_regulation(model, np.diag([1.0, 10.0, 1.0, 1.0]), np.eye(1))
    policy = PDCPolicy.from_design(design, saturation=(-3.0, 3.0))
    obs, _ = env.reset(seed=0)
    for k in range(1000):
        obs, _, term, trunc, _ = env.step(policy(obs))
        if term or trunc:
            break
    assert k == 999 and trunc and not term
    assert abs(obs[1] - model.x_eq[1]) < 1e-4
    env.close()
