"""The measurement is part of the noise spec (envs.specs.NoiseSpec ``output``): a policy sees
y = x[index] + noise (or y = C x + noise), seeded by the env's reset, while the trajectory
records the true state; the output map is fixed when the env is built."""
import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs.episode import run_episode


class _Recorder:
    def __init__(self, m):
        self.seen, self.m = [], m

    def __call__(self, obs):
        self.seen.append(np.array(obs, dtype=float))
        return np.zeros(self.m)


def test_policy_sees_the_measured_entries_and_the_true_state_is_recorded():
    env = envs.make_env("TSFuzzy/Lee4-v0", noise={"output": [0, 2]})
    u = env.unwrapped
    assert env.observation_space.shape == (2,) and u.obs_slices["y"] == slice(0, 2) and u.layout.measured
    pol = _Recorder(u.n_u)
    traj = run_episode(env, pol, seed=3, max_steps=25)
    seen = np.array(pol.seen)
    assert seen.shape == (25, 2)
    np.testing.assert_array_equal(seen, traj["x"][:25][:, [0, 2]])      # y_k = x_k[index] exactly
    assert traj["x"].shape[1] == u.n_state                               # the true state is recorded


def test_an_output_matrix_measures_y_equal_C_x_beside_the_reference():
    C = np.array([[1.0, 0.0, -1.0, 0.0]])
    env = envs.make_env("TSFuzzy/TwoLink-v0", reference="eq3.54", noise={"output": C.tolist()}, control_dt=0.001)
    obs, info = env.reset(seed=0)
    u = env.unwrapped
    assert obs.shape == (1 + 4,) and u.obs_slices["x_r"] == slice(1, 5)
    np.testing.assert_array_equal(obs[:1], C @ info["x"][:4])
    np.testing.assert_array_equal(obs[1:], info["x_r"])
    obs, *_, info = env.step(np.zeros(2))
    np.testing.assert_array_equal(obs[:1], C @ info["x"][:4])


def test_measurement_noise_reaches_the_policy_and_is_seeded():
    def run(seed):
        env = envs.make_env("TSFuzzy/Lee4-v0", noise={"std": 0.05, "output": [0]})
        pol = _Recorder(env.unwrapped.n_u)
        traj = run_episode(env, pol, seed=seed, max_steps=200)
        return np.array(pol.seen)[:, 0] - traj["x"][:200, 0]
    n1, n1b, n2 = run(1), run(1), run(2)
    np.testing.assert_array_equal(n1, n1b)
    assert not np.array_equal(n1, n2)
    assert 0.04 < n1.std() < 0.06                                       # 200 draws of sigma = 0.05


def test_the_output_map_is_checked_and_fixed_at_construction():
    with pytest.raises(ValueError, match="0..3"):
        envs.make_env("TSFuzzy/Lee4-v0", noise={"output": [0, 4]})
    with pytest.raises(ValueError, match="4 columns"):
        envs.make_env("TSFuzzy/Lee4-v0", noise={"output": [[1.0, 0.0]]})
    with pytest.raises(ValueError, match="length 2"):
        envs.make_env("TSFuzzy/Lee4-v0", noise={"std": [0.1, 0.1, 0.1], "output": [0, 1]})
    with pytest.raises(ValueError, match="state indices"):
        envs.NoiseSpec(output=[0.5])
    env = envs.make_env("TSFuzzy/Lee4-v0", noise={"output": [0, 2]})
    env.reset(options={"noise": {"std": 0.1, "output": [1, 3]}})        # the same number of outputs
    with pytest.raises(ValueError, match="output map cannot change"):
        env.reset(options={"noise": 0.1})                                # the full state: another space
