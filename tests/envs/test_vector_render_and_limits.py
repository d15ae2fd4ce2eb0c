"""The vector env's rendering (render_mode="rgb_array": a tuple of one frame per sub-env, gymnasium's
VectorEnv.render convention) and gymnasium's TimeLimit semantics (max_episode_steps) with the
NEXT_STEP autoreset.  Headless (MUJOCO_GL=osmesa unless set), 32 x 32 frames, episodes of a few
tens of steps."""
from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs.vector import TSFuzzyVectorEnv, run_episodes

ID = "TSFuzzy/TwoLink-v0"
RENDER = dict(scenario="thesis_3.5.1", control_dt=0.001, t_final=0.05, render_mode="rgb_array", width=32, height=32)
X0 = [[0.5, 0.0, -0.5, 0.0], [-0.3, 0.0, 0.2, 0.0], [0.1, 0.0, 0.4, 0.0]]


def test_render_gives_each_sub_envs_frame_equal_to_the_single_envs():
    """After 10 steps on the rollout path (states kept outside the envs' MjData) each frame is
    the single env's frame at the same state, reference ghost included, pixel for pixel."""
    per = [{"x0": x} for x in X0[:2]]
    venv = gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry_point", per_env=per, **RENDER)
    try:
        assert venv.render_mode == "rgb_array" and venv.metadata["render_modes"] == ["rgb_array"]
        venv.reset(seed=0)
        A = np.array([[1.0, 0.5], [-2.0, 1.0]])
        for _ in range(10):
            venv.step(A)
        assert venv._all_simple             # the streamlined step ran (the case that needs sync)
        frames = venv.render()
        assert isinstance(frames, tuple) and len(frames) == 2
        for f in frames:
            assert f.shape == (32, 32, 3) and f.dtype == np.uint8
        for i, x in enumerate(X0[:2]):
            e = envs.make_env(ID, x0=x, **RENDER)
            try:
                e.reset(seed=i)
                for _ in range(10):
                    e.step(A[i])
                assert np.array_equal(frames[i], e.render()), i
            finally:
                e.close()
        assert not np.array_equal(frames[0], frames[1])
    finally:
        venv.close()


def test_render_without_render_mode_and_on_envs_that_cannot_render():
    venv = TSFuzzyVectorEnv(ID, 2, t_final=0.01)
    venv.reset(seed=0)
    with pytest.warns(UserWarning, match="without render_mode"):
        assert venv.render_mode is None and venv.render() is None
    venv.close()
    with warnings.catch_warnings(), pytest.raises(ValueError, match=r"env 0: render_mode must be one of \[\]"):
        warnings.simplefilter("ignore", UserWarning)              # (gymnasium's own note on the mode)
        TSFuzzyVectorEnv("TSFuzzy/Lee4-v0", 2, render_mode="rgb_array")
    with pytest.raises(ValueError, match="render_mode"):
        TSFuzzyVectorEnv(ID, 2, per_env=[{"render_mode": "rgb_array"}, {}])


def test_max_episode_steps_truncates_then_next_step_autoreset():
    """K = 4 steps of a 1 s episode: truncated at step 4 (t = 4 ms), the next step resets (reward 0,
    t = 0, first observation), then 4 more steps truncate again."""
    venv = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", max_episode_steps=4,
                        scenario="seed003_stabilization", control_dt=0.001, t_final=1.0)
    try:
        assert venv.max_episode_steps == 4
        obs0, _ = venv.reset(seed=7)
        a = np.zeros((3, 2))
        for k in range(1, 5):
            obs, rew, term, trunc, info = venv.step(a)
            assert not term.any() and trunc.tolist() == [k == 4] * 3 and np.all(rew < 0)
        np.testing.assert_allclose(info["t"], 0.004, rtol=0, atol=1e-15)
        obs, rew, term, trunc, info = venv.step(a)                    # autoreset step
        assert not term.any() and not trunc.any() and np.all(rew == 0.0)
        np.testing.assert_array_equal(info["t"], 0.0)
        assert np.array_equal(obs, obs0)                              # the first observation (no x0 noise)
        for k in range(1, 5):
            _, _, term, trunc, _ = venv.step(a)
            assert trunc.tolist() == [k == 4] * 3
    finally:
        venv.close()


def test_max_episode_steps_equals_the_single_env_under_timelimit():
    """run_episodes with max_episode_steps = 30 gives the trajectories of gymnasium.make(id,
    max_episode_steps=30) stepped through its TimeLimit wrapper, bit for bit (states, inputs;
    rewards to rounding), truncated at step 30.  (The wrapped env is stepped here by hand:
    envs.run_episode steps the bare env and does not see a TimeLimit.)"""
    common = dict(scenario="thesis_3.5.1", control_dt=0.001, t_final=1.0)
    per = [{"x0": x} for x in X0]
    K = np.array([[-40.0, -8.0, 0.0, 0.0, 40.0, 8.0, 0.0, 0.0], [0.0, 0.0, -30.0, -6.0, 0.0, 0.0, 30.0, 6.0]])

    def pol(o):
        return K @ o

    venv = TSFuzzyVectorEnv(ID, 3, per_env=per, max_episode_steps=30, **common)
    _, trajs = run_episodes(venv, None, pol, seeds=[0, 1, 2])
    for i, p in enumerate(per):
        env = gym.make(ID, max_episode_steps=30, **common, **p)
        try:
            obs, info = env.reset(seed=i)
            X, U, RW = [info["x"]], [info["u"]], []
            trunc = term = False
            while not (term or trunc):
                obs, r, term, trunc, info = env.step(pol(obs))
                X.append(info["x"]), U.append(info["u"]), RW.append(r)
        finally:
            env.close()
        assert trunc and not term and len(RW) == 30
        tr = trajs[i]
        assert tr["steps"] == 30 and tr["termination"] == "" and tr["max_steps"] == 30
        assert np.array_equal(tr["x"], np.array(X)) and np.array_equal(tr["u"], np.array(U))
        np.testing.assert_allclose(tr["reward"][1:], RW, rtol=1e-12, atol=0)


def test_termination_at_the_limit_is_also_truncation_as_under_timelimit():
    """An env that leaves the operating domain exactly at step K returns terminated = truncated =
    True (gymnasium's TimeLimit sets truncated whatever the env says), like the wrapped single env."""
    common = dict(scenario="seed003_stabilization", control_dt=0.001, t_final=1.0)
    a = np.array([25.0, -15.0])
    single = envs.make_env(ID, **common)
    single.reset(seed=0)
    s = 0
    while True:
        s += 1
        _, _, term, trunc, info = single.step(a)
        if term or trunc:
            break
    single.close()
    reason = info["termination"]
    assert term and not trunc and reason.startswith("domain") and 5 < s < 1000
    wrapped = gym.make(ID, max_episode_steps=s, **common)
    wrapped.reset(seed=0)
    for _ in range(s):
        flags = wrapped.step(a)[2:4]
    wrapped.close()
    venv = TSFuzzyVectorEnv(ID, 2, max_episode_steps=s, **common)
    venv.reset(seed=0)                                                # env 0 gets seed 0
    for _ in range(s):
        _, _, term, trunc, info = venv.step(np.stack([a, np.zeros(2)]))
    assert flags == (True, True) and term.tolist() == [True, False] and trunc.tolist() == [True, True]
    assert info["termination"].tolist() == [reason, ""]


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "10"])
def test_bad_max_episode_steps_is_a_clear_error(bad):
    with pytest.raises(ValueError, match="max_episode_steps must be a positive integer"):
        TSFuzzyVectorEnv(ID, 2, max_episode_steps=bad)
