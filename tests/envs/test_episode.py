"""The episode loop (envs.episode.run_episode): recorded keys and shapes, the stateful-policy
protocol (reset/estimate), policy errors, early ends, and agreement with stepping the env by hand."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs.episode import run_episode
from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K


class _Integrator:
    """x' = u on a 0.1 s grid (exact), 5 steps: x_k = x_0 + 0.1 sum u; reward -x^2."""

    def __init__(self, steps=5):
        self.unwrapped = self
        self.max_steps, self.n_state, self.n_x, self.n_u = steps, 1, 1, 1

    def _info(self):
        return {"t": self.k * 0.1, "x": np.array([self.x]), "x_r": np.zeros(1), "u": np.array([self.u]),
                "u_cmd": np.array([min(self.u, 1.0)]), "w": np.zeros(0), "masses": {"m": 1.0 + self.k},
                "termination": "done" if self.x > 10 else "", "saturated": self.u > 1.0}

    def reset(self, seed=None, options=None):
        self.k, self.x, self.u = 0, 1.0, 0.0
        return np.array([self.x]), self._info()

    def step(self, a):
        a = np.asarray(a, dtype=float)
        if not np.all(np.isfinite(a)):
            raise ValueError("action must be finite")
        self.k += 1
        self.u = float(a[0])
        self.x += 0.1 * min(self.u, 1.0)
        info = self._info()
        return np.array([self.x]), -self.x ** 2, self.x > 10, self.k >= self.max_steps, info


class _Observer:
    """A stateful policy: counts its calls, estimate = [calls, last obs]."""

    def __init__(self):
        self.resets = 0
        self.estimate = None

    def reset(self):
        self.resets += 1
        self.calls = 0
        self.estimate = np.array([0.0, np.nan])

    def __call__(self, obs):
        self.calls += 1
        self.estimate = np.array([self.calls, obs[0]])
        return 2.0                                               # clipped to 1 by the env: saturated


def test_keys_shapes_and_values_of_the_trajectory():
    tr = run_episode(_Integrator(), lambda obs: np.array([0.5]))
    assert tr["steps"] == 5 and tr["max_steps"] == 5 and tr["termination"] == ""
    np.testing.assert_allclose(tr["t"], 0.1 * np.arange(6))
    np.testing.assert_allclose(tr["x"][:, 0], 1.0 + 0.05 * np.arange(6))
    np.testing.assert_array_equal(tr["u_raw"][:, 0], [0, 0.5, 0.5, 0.5, 0.5, 0.5])
    np.testing.assert_allclose(tr["reward"][1:], -tr["x"][1:, 0] ** 2)
    assert tr["reward"][0] == 0.0 and tr["w"].shape == (6, 0)
    assert tr["mass_names"] == ("m",) and tr["masses"][:, 0].tolist() == [1, 2, 3, 4, 5, 6]
    assert not tr["saturated"].any() and "x_hat" not in tr


def test_stateful_policy_is_reset_and_its_estimate_recorded():
    pol = _Observer()
    env = _Integrator()
    for episode in (1, 2):
        tr = run_episode(env, pol)
        assert pol.resets == episode and pol.calls == 5
    xh = tr["x_hat"]
    assert xh.shape == (6, 2)
    np.testing.assert_array_equal(xh[:5, 0], [1, 2, 3, 4, 5])           # after the call at t[k]
    np.testing.assert_allclose(xh[:5, 1], tr["x"][:5, 0])               # it saw the observation at t[k]
    np.testing.assert_array_equal(xh[5], xh[4])                         # no call at the final time
    assert tr["saturated"][1:].all() and not tr["saturated"][0]


def test_policy_error_and_non_finite_action_end_the_episode_with_a_reason():
    def bad(obs):
        raise ValueError("no gain for this\n state")
    tr = run_episode(_Integrator(), bad)
    assert tr["steps"] == 0 and tr["termination"] == "policy: no gain for this state" and len(tr["t"]) == 1
    tr = run_episode(_Integrator(), lambda obs: np.array([np.inf]))
    assert tr["termination"] == "policy: action must be finite"


def test_max_steps_and_early_termination():
    tr = run_episode(_Integrator(steps=100), lambda obs: np.array([1.0]), max_steps=3)
    assert tr["steps"] == 3 and len(tr["t"]) == 4 and tr["termination"] == ""
    env = _Integrator(steps=1000)
    tr = run_episode(env, lambda obs: np.array([1.0]))
    assert tr["termination"] == "done" and tr["x"][-1, 0] > 10 and tr["steps"] == 91


def test_agrees_with_stepping_a_real_env_by_hand():
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_2.5.1", t_final=0.5).unwrapped
    K = TABLE_2_2_K[0, 0]          # thesis Table 2.2, rule 1
    pol = lambda o: np.array([K @ (o[:2] - o[4:6])])  # noqa: E731
    tr = run_episode(env, pol, seed=3)
    obs, info = env.reset(seed=3)
    xs, us = [info["x"]], [info["u"]]
    for _ in range(env.max_steps):
        obs, r, term, trunc, info = env.step(pol(obs))
        xs.append(info["x"])
        us.append(info["u"])
        if term or trunc:
            break
    np.testing.assert_array_equal(tr["x"], np.array(xs))
    np.testing.assert_array_equal(tr["u"], np.array(us))
    assert tr["steps"] == env.max_steps == 100


def test_recorder_sees_every_step():
    seen = []

    class Rec:
        def on_step(self, k, info):
            seen.append((k, info["t"]))

    run_episode(_Integrator(), lambda o: np.array([0.0]), recorder=Rec())
    assert [k for k, _ in seen] == list(range(6)) and seen[-1][1] == pytest.approx(0.5)
