"""gymnasium conventions of every registered id: a default max_episode_steps (the env's own
horizon), env.unwrapped.dt = the control period, normalized actions in [-1, 1] on request, and a
clean exit with an unclosed rendering env."""
from __future__ import annotations

import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs


@pytest.mark.parametrize("env_id", sorted(envs.ENV_IDS))
def test_registered_horizon_and_dt(env_id):
    spec = gym.spec(env_id)
    env = gym.make(env_id)
    u = env.unwrapped
    assert spec.max_episode_steps == envs.DEFAULT_MAX_EPISODE_STEPS[env_id] == u.max_steps
    assert spec.max_episode_steps == round(u.t_final / u.control_dt)
    assert u.dt == u.control_dt == u.frame_skip * u.physics_dt
    env.close()


def test_make_env_follows_the_envs_own_horizon():
    """envs.make_env (and the testbed) set the TimeLimit to t_final / control_dt of the env made."""
    env = envs.make_env("TSFuzzy/CartPole-v0", t_final=30.0, control_dt=0.001)
    tr = envs.run_episode(env, lambda o: np.zeros(1), seed=0)
    assert env.unwrapped.max_steps == 30000 and tr["max_steps"] == 30000
    assert envs.make_env("TSFuzzy/CartPole-v0", max_episode_steps=7).spec.max_episode_steps == 7


def test_normalized_actions_scale_onto_the_input_limits():
    a = envs.make_env("TSFuzzy/TwoLink-v0", normalize_actions=True).unwrapped
    b = envs.make_env("TSFuzzy/TwoLink-v0").unwrapped
    assert a.action_space.low.tolist() == [-1.0, -1.0] and a.action_space.high.tolist() == [1.0, 1.0]
    assert b.action_space.high.tolist() == [25.0, 15.0]
    a.reset(seed=0), b.reset(seed=0)
    for act in ([0.5, -0.2], [1.7, -3.0], [-1.0, 1.0]):
        ra, rb = a.step(np.array(act)), b.step(np.clip(act, -1, 1) * np.array([25.0, 15.0]))
        np.testing.assert_array_equal(ra[4]["x"], rb[4]["x"])
        np.testing.assert_array_equal(ra[4]["u"], np.clip(act, -1, 1) * np.array([25.0, 15.0]))
        assert ra[1] == rb[1]
    with pytest.raises(ValueError, match="finite"):
        a.step(np.array([np.nan, 0.0]))
    # an asymmetric box: u = (hi + lo)/2 + a (hi - lo)/2
    c = envs.make_env("TSFuzzy/Buck-v0", normalize_actions=True).unwrapped
    lo, hi = c.plant.u_low, c.plant.u_high
    c.reset(seed=0)
    assert c.step(np.array([0.5]))[4]["u_cmd"][0] == pytest.approx((hi + lo)[0] / 2 + 0.5 * (hi - lo)[0] / 2)
    from tsfuzzy.envs.vector import TSFuzzyVectorEnv

    with pytest.raises(ValueError, match="physical actions"):
        TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, normalize_actions=True)


def test_an_unclosed_rendering_env_exits_cleanly():
    code = ("import gymnasium as gym\nfrom tsfuzzy import envs\n"
            "env = gym.make('TSFuzzy/CartPole-v0', render_mode='rgb_array', width=64, height=64)\n"
            "env.reset(seed=0); print(env.render().shape)\n"
            "g = envs.make_env('InvertedPendulum-v5', render_mode='rgb_array', width=64, height=64)\n"
            "g.reset(seed=0); print(g.render().shape)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.split() == ["(64,", "64,", "3)"] * 2
    assert out.stderr.strip() == "", out.stderr
