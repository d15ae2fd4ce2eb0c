"""The episode loop honours a measurement model: a policy behind ``MeasuredObservation`` sees
y = x[index] + noise, while the trajectory records the true state."""
import numpy as np

from tsfuzzy import envs
from tsfuzzy.envs.episode import run_episode
from tsfuzzy.envs.measurement import MeasuredObservation


class _Recorder:
    def __init__(self, m):
        self.seen, self.m = [], m

    def __call__(self, obs):
        self.seen.append(np.array(obs, dtype=float))
        return np.zeros(self.m)


def test_policy_behind_a_measurement_wrapper_sees_the_measured_entries():
    env = MeasuredObservation(envs.make_env("TSFuzzy/Lee4-v0"), index=[0, 2], noise_std=0.0)
    pol = _Recorder(env.unwrapped.n_u)
    traj = run_episode(env, pol, seed=3, max_steps=25)
    seen = np.array(pol.seen)
    assert seen.shape == (25, 2)
    np.testing.assert_array_equal(seen, traj["x"][:25][:, [0, 2]])      # y_k = x_k[index] exactly
    assert traj["x"].shape[1] == env.unwrapped.n_state                 # the true state is recorded


def test_measurement_noise_reaches_the_policy_and_is_seeded():
    def run(seed):
        env = MeasuredObservation(envs.make_env("TSFuzzy/Lee4-v0"), index=[0], noise_std=0.05)
        pol = _Recorder(env.unwrapped.n_u)
        traj = run_episode(env, pol, seed=seed, max_steps=200)
        return np.array(pol.seen)[:, 0] - traj["x"][:200, 0]
    n1, n1b, n2 = run(1), run(1), run(2)
    np.testing.assert_array_equal(n1, n1b)
    assert not np.array_equal(n1, n2)
    assert 0.04 < n1.std() < 0.06                                       # 200 draws of sigma = 0.05
