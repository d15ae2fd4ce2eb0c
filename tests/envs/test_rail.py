"""The cart-pole's rail (envs.core ``rail=``, +-2.4 m by default): its end terminates the episode
with a reason, on the single env and on the vector env's whole-array path alike; the certificate
lists it as a broken hypothesis; the metrics report the cart's drift."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.envs.config import make_env
from tsfuzzy.envs.episode import run_episode
from tsfuzzy.envs.vector import run_episodes

PUSH = 50.0    # N on the cart from rest, pole down-weighted by no domain: s = F t^2 / (2 (m + M)) at first


def _push(obs):
    return np.array([PUSH])


def test_the_end_of_the_rail_terminates_the_episode_with_a_reason():
    env = make_env("TSFuzzy/CartPole-v0", {"domain": False, "t_final": 5.0, "control_dt": 0.001, "init_noise": 0.0})
    tr = run_episode(env, _push, seed=0)
    s = tr["x"][:, 2]
    assert tr["termination"].startswith("rail: cart at x = ")
    assert "beyond the end of the rail at +-2.4 m" in tr["termination"]
    assert abs(s[-1]) > 2.4 and np.all(np.abs(s[:-1]) <= 2.4)
    # the cart's free motion under a constant force: s ~ F t^2 / (2 (m + M)) while the pole is near upright
    t_end = tr["t"][-1]
    assert 0.3 * np.sqrt(2 * 2.4 * 11.5 / PUSH) < t_end < 3.0
    env.close()
    # a shorter rail ends it earlier, no rail not at all
    short = run_episode(make_env("TSFuzzy/CartPole-v0", {"domain": False, "t_final": 5.0, "rail": 1.0}), _push)
    assert short["termination"].startswith("rail") and short["t"][-1] < t_end
    free = run_episode(make_env("TSFuzzy/CartPole-v0", {"domain": False, "t_final": 2.0 * t_end, "rail": False}),
                       _push)
    assert free["termination"] == "" and np.abs(free["x"][:, 2]).max() > 2.4


def test_the_vector_env_ends_at_the_rail_like_the_single_env():
    kws = [{"domain": False, "t_final": 5.0, "control_dt": 0.001, "init_noise": 0.0, "rail": r} for r in (2.4, 1.0)]
    envs_, trajs = run_episodes("TSFuzzy/CartPole-v0", kws, _push, seeds=[0, 0])
    for kw, tr in zip(kws, trajs):
        single = run_episode(make_env("TSFuzzy/CartPole-v0", kw), _push, seed=0)
        assert tr["termination"] == single["termination"] and tr["termination"].startswith("rail")
        np.testing.assert_array_equal(tr["x"], single["x"])
    for e in envs_:
        e.close()


def test_bad_rail_is_a_clear_error():
    with pytest.raises(ValueError, match="no cart on a rail"):
        make_env("TSFuzzy/TwoLink-v0", {"rail": 2.0})
    with pytest.raises(ValueError, match="half-length > 0"):
        make_env("TSFuzzy/CartPole-v0", {"rail": -1.0})
