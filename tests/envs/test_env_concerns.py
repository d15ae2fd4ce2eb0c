"""One owner per env concern: the per-step judgement (envs.judgement: cost, domain, end reasons)
is one function in two forms whose results are equal bit for bit; env.layout is read-only and
env.runtime is what a vector env reads; run_episode honours a user's wrappers or refuses them."""
from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs.episode import run_episode
from tsfuzzy.envs.judgement import Domain, StageCost, end_reason


@pytest.mark.parametrize("diag_q, scalar_r", [(True, True), (False, True), (True, False), (False, False)])
def test_stage_cost_rows_equal_one_bit_for_bit_and_the_closed_form(diag_q, scalar_r):
    rng = np.random.default_rng(1)
    n, m, N = 4, 2, 200
    A = rng.standard_normal((n, n))
    Q = np.diag(rng.uniform(0.5, 3.0, n)) if diag_q else A @ A.T + np.eye(n)
    B = rng.standard_normal((m, m))
    R = 0.7 * np.eye(m) if scalar_r else B @ B.T + np.eye(m)
    dt, h, cnt = 0.005, 0.001, 5
    sc = StageCost(Q, R, dt, h)
    E = rng.standard_normal((N, n)) * np.logspace(-3, 3, N)[:, None]
    U = rng.standard_normal((N, m)) * 10.0
    rows = sc.rows(E, U, cnt)
    one = np.array([sc.one(E[k].tolist(), ((U[k], cnt),)) for k in range(N)])
    assert np.array_equal(rows, one)                                 # the same bits, not to rounding
    ref = np.einsum("ni,ij,nj->n", E, Q, E) * dt + h * cnt * np.einsum("ni,ij,nj->n", U, R, U)
    np.testing.assert_allclose(rows, ref, rtol=1e-13)               # e'Qe dt + u'Ru h count
    # the input's runs (a delay line changing the input within a step) add up over their counts
    c2 = sc.one(E[0].tolist(), ((U[0], 2), (U[1], 3)))
    ref2 = E[0] @ Q @ E[0] * dt + h * (2 * U[0] @ R @ U[0] + 3 * U[1] @ R @ U[1])
    assert c2 == pytest.approx(ref2, rel=1e-13)


def test_domain_inside_rows_equals_inside_and_the_reasons():
    box = np.array([[-1.0, 1.0], [-np.inf, np.inf]])
    dom = Domain(box, 2, 2, rail=(2, 0.5))                          # a cart on a 0.5 m half-rail
    X = np.array([[0.5, 1e300, 0.4, 7.0], [1.5, 0.0, 0.0, 0.0], [0.0, np.inf, 0.0, 0.0],
                  [0.0, 0.0, 0.6, 0.0], [0.0, 0.0, 0.0, np.nan], [-1.0, -np.inf, -0.5, 0.0]])
    rows = dom.inside_rows(X)
    assert rows.tolist() == [dom.inside(x.tolist()) for x in X] == [True, False, False, False, False, False]
    assert dom.reason(X[0]) == ""
    assert dom.reason(X[1]) == "domain: x1=1.5 outside [-1, 1]"
    assert dom.reason(X[2]).startswith("instability: non-finite state")
    assert dom.reason(X[3]).startswith("rail: cart at x = 0.6 m")
    assert end_reason("mjWARN_BADQACC", "domain", 1.0, X[0]) == "instability: mjWARN_BADQACC"
    assert end_reason(None, "", float("inf"), X[0]).startswith("instability: the cost overflows")
    assert end_reason(None, "", 1.0, X[0]) == ""


def test_layout_is_read_only_and_runtime_follows_the_episode():
    env = envs.make_env("TSFuzzy/TwoLink-v0", control_dt=0.001, delay=0.003, noise=0.01,
                        perturbation={"scale": {"link2": 1.3}})
    u = env.unwrapped
    L = u.layout
    with pytest.raises(dataclasses.FrozenInstanceError):
        L.n_x = 3
    with pytest.raises(ValueError):
        L.u_low[0] = 0.0                                            # a read-only array
    with pytest.raises(TypeError):
        L.obs_slices["x"] = slice(0, 1)
    assert (L.n_x, L.n_u, L.frame_skip, L.control_dt) == (4, 2, 1, 0.001) and L.cost.Q.shape == (4, 4)
    env.reset(seed=0)
    rt = u.runtime
    assert rt.delay_steps == 3 and np.array_equal(rt.delay_history, np.zeros(2)) and not rt.scheduled
    assert rt.masses["link2"] == pytest.approx(1.3 * u.nominal_values()["link2"])
    assert rt.noise.std is not None and np.all(rt.noise.std == 0.01)
    for _ in range(4):
        env.step(np.zeros(2))
    assert (rt.k, rt.kphys) == (4, 4)
    other = envs.make_env("TSFuzzy/TwoLink-v0", control_dt=0.002).unwrapped.layout
    assert any(d.startswith("frame_skip = 2") for d in L.differences(other))


class _Double(gym.ActionWrapper):
    """The policy speaks in half units: u = 2 a."""

    def action(self, a):
        return 2.0 * np.asarray(a)


class _Bonus(gym.RewardWrapper):
    def reward(self, r):
        return r + 1.0


class _ThreeToTwo(gym.ActionWrapper):
    def __init__(self, env):
        super().__init__(env)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(3,))

    def action(self, a):
        return np.asarray(a)[:2]


class _DropInfo(gym.Wrapper):
    def step(self, a):
        obs, r, te, tr, info = self.env.step(a)
        return obs, r, te, tr, {k: v for k, v in info.items() if k != "u_cmd"}


def test_run_episode_honours_action_and_reward_wrappers():
    base = envs.make_env("TSFuzzy/Lee4-v0", t_final=0.05)
    wrapped = _Bonus(_Double(envs.make_env("TSFuzzy/Lee4-v0", t_final=0.05)))
    a = np.full(base.unwrapped.n_u, 0.01)
    t0 = run_episode(base, lambda o: 2.0 * a, seed=1)
    t1 = run_episode(wrapped, lambda o: a, seed=1)
    assert t1["steps"] == t0["steps"] > 0
    assert np.array_equal(t1["x"], t0["x"]) and np.array_equal(t1["u_cmd"], t0["u_cmd"])  # u = 2 a reached the env
    assert np.array_equal(t1["u_raw"][1:], np.tile(a, (t1["steps"], 1)))                  # the policy's own output
    assert np.array_equal(t1["reward"][1:], t0["reward"][1:] + 1.0)
    assert not t1["saturated"].any()                                # nothing was clipped: the env says so


def test_run_episode_refuses_the_wrappers_it_cannot_honour():
    with pytest.raises(ValueError, match="_ThreeToTwo change the action space"):
        run_episode(_ThreeToTwo(envs.make_env("TSFuzzy/TwoLink-v0", t_final=0.01)), lambda o: np.zeros(3))
    with pytest.raises(ValueError, match=r"info \['u_cmd'\].*_DropInfo"):
        run_episode(_DropInfo(envs.make_env("TSFuzzy/Lee4-v0", t_final=0.05)), lambda o: np.zeros(1))
