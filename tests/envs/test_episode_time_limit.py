"""run_episode honours a TimeLimit wrapper: gym.make(id, max_episode_steps=K) ends after K steps."""
import gymnasium as gym
import numpy as np

from tsfuzzy import envs  # noqa: F401  (registers the ids)
from tsfuzzy.envs.episode import run_episode


def test_run_episode_stops_at_the_time_limit_of_gym_make():
    env = gym.make("TSFuzzy/CartPole-v0", max_episode_steps=7)
    tr = run_episode(env, lambda obs: np.zeros(env.unwrapped.n_u), seed=0)
    assert tr["steps"] == 7 and tr["max_steps"] == 7
    assert tr["x"].shape[0] == 8 and tr["termination"] == ""
    bare = run_episode(gym.make("TSFuzzy/CartPole-v0").unwrapped, lambda obs: np.zeros(1), seed=0, max_steps=7)
    np.testing.assert_array_equal(tr["x"], bare["x"])  # the same 7 steps as the bare env's
    env.close()
