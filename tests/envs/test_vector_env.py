"""The native vector env (envs.vector): gym.make_vec for every id, trajectories equal to the
single env's for the same per-env settings and seeds, gymnasium's NEXT_STEP autoreset, the
batched PDC policy, bad input.  Short episodes (0.3-1 s at 1 ms) keep it fast."""
from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.controllers.baselines import regulation_policy
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.envs.episode import run_episode
from tsfuzzy.envs.vector import TSFuzzyVectorEnv, run_episodes
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed.seed003 import K23

KEYS = ("t", "x", "x_r", "u", "u_cmd", "u_raw", "w", "masses", "saturated")


def _single(env_id, kw, policy, seed):
    env = envs.make_env(env_id, **kw)
    try:
        return run_episode(env, policy, seed=seed)
    finally:
        env.close()


def _assert_same(a, b, *, exact=True, atol=1e-12):
    assert a["termination"] == b["termination"] and a["steps"] == b["steps"]
    for k in KEYS:
        if exact:
            assert np.array_equal(a[k], b[k]), k
        else:
            np.testing.assert_allclose(a[k], b[k], rtol=0, atol=atol, err_msg=k)
    if exact:    # one cost function for both envs (envs.judgement.StageCost): the same bits
        assert np.array_equal(a["reward"], b["reward"])
    else:
        np.testing.assert_allclose(a["reward"], b["reward"], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("env_id", sorted(envs.ENV_IDS))
def test_make_vec_with_the_vector_entry_point(env_id):
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", t_final=0.05)
    try:
        assert isinstance(venv, TSFuzzyVectorEnv) and venv.num_envs == 3
        obs, info = venv.reset(seed=5)
        assert obs.shape == (3,) + venv.single_observation_space.shape
        assert venv.action_space.shape == (3,) + venv.single_action_space.shape
        obs2, rew, term, trunc, info = venv.step(np.zeros(venv.action_space.shape))
        assert obs2.shape == obs.shape and rew.shape == (3,) and info["x"].shape[0] == 3
    finally:
        venv.close()


def test_per_env_masses_delays_and_initial_states_equal_the_single_env_bit_for_bit():
    """Seed 003 K(23), 0.6 s, per env: link-2 mass, delay, x(0).  Per-row policy calls: states,
    inputs, masses and rewards are the single env's exactly."""
    pol = regulation_policy(K23)
    common = dict(scenario="seed003_stabilization", control_dt=0.001, t_final=0.6)
    per = [{"delay": 0.0}, {"delay": 0.012, "perturbation": {"scale": {"link2": 1.2}}},
           {"delay": 0.024, "x0": [0.3, 0, -0.3, 0]}, {"perturbation": {"scale": {"link1": 0.7}}, "init_noise": 0.05}]
    venv = gym.make_vec("TSFuzzy/TwoLink-v0", num_envs=4, vectorization_mode="vector_entry_point", per_env=per,
                        **common)
    _, trajs = run_episodes(venv, None, lambda o: pol(o), seeds=[3, 4, 5, 6])
    for i, p in enumerate(per):
        _assert_same(trajs[i], _single("TSFuzzy/TwoLink-v0", {**common, **p}, pol, 3 + i))
    # the batched PDC law (one call per step for all envs; the single env's law is it with one
    # row): the same bits
    venv2 = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 4, per_env=per, **common)
    _, trajs2 = run_episodes(venv2, None, pol, seeds=[3, 4, 5, 6])
    for a, b in zip(trajs, trajs2):
        _assert_same(a, b)


@pytest.mark.parametrize("env_id, common, per", [
    ("TSFuzzy/TwoLink-v0", dict(scenario="seed003_tracking", t_final=0.4, control_dt=0.001),
     [{"noise": 0.001}, {"delay": 0.005, "disturbance": {"preset": "seed003", "gain": 2.0}}, {}]),
    ("TSFuzzy/CartPole-v0", dict(scenario="thesis_3.5.2", t_final=0.4, control_dt=0.005), [{}, {"delay": 0.012}]),
    ("TSFuzzy/Lee4-v0", dict(scenario="thesis_4.5.1", t_final=0.4), [{}, {"delay": 0.02, "noise": 0.01}]),
    ("TSFuzzy/NerveHH-v0", dict(t_final=0.01), [{}, {"noise": 0.01}]),       # its own observation
    ("TSFuzzy/Lee4-v0", dict(t_final=0.2, noise={"std": 0.01, "output": [0, 2]}),      # a measured output y
     [{}, {"delay": 0.02}, {"noise": {"std": 0.0, "output": [1, 3]}}]),
])
def test_disturbances_noise_schedules_references_and_ode_plants_equal_the_single_env(env_id, common, per):
    """The per-env (slow) paths: disturbances, measurement noise (each env's own generator),
    time-varying mass schedules (cart-pole Sec. 3.5.2), delays with frame skip > 1 (5 ms control,
    the delay line's runs), an ODE plant; a zero-gain linear policy on the observation."""
    u = envs.make_env(env_id, **common).unwrapped
    rng = np.random.default_rng(0)
    G = 0.1 * rng.standard_normal((u.n_u, u.observation_space.shape[0]))

    def pol(o):
        return G @ o

    venv = TSFuzzyVectorEnv(env_id, len(per), per_env=per, **common)
    _, trajs = run_episodes(venv, None, pol, seeds=list(range(len(per))))
    for i, p in enumerate(per):
        _assert_same(trajs[i], _single(env_id, {**common, **p}, pol, i))


def test_next_step_autoreset_and_non_finite_actions():
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 3, t_final=0.003, control_dt=0.001)
    obs0, _ = venv.reset(seed=0)
    a = np.zeros((3, 2))
    for k in range(2):
        _, _, term, trunc, _ = venv.step(a)
        assert not term.any() and not trunc.any()
    bad = a.copy()
    bad[1, 0] = np.nan
    _, rew, term, trunc, info = venv.step(bad)                        # step 3: t_final reached
    assert trunc.tolist() == [True, False, True] and term.tolist() == [False, True, False]
    assert info["termination"][1].startswith("policy: action must be finite")
    obs, rew, term, trunc, info = venv.step(a)                        # every env restarts
    assert not term.any() and not trunc.any() and np.all(rew == 0.0)
    np.testing.assert_array_equal(info["t"], 0.0)
    assert obs.shape == obs0.shape
    with pytest.raises(ValueError, match="actions must have shape"):
        venv.step(np.zeros(2))


def test_info_saturated_equals_the_single_envs():
    """info["saturated"] of step(): True where a finite action was clipped to the input limits, as
    the single env's; False at reset, for an env that restarts, and for a rejected (NaN) action."""
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 3, t_final=0.003, control_dt=0.001)
    single = envs.make_env("TSFuzzy/TwoLink-v0", t_final=0.003, control_dt=0.001)
    try:
        _, info = venv.reset(seed=0)
        single.reset(seed=0)
        assert info["saturated"].tolist() == [False] * 3
        hi = single.action_space.high
        A = np.array([[0.0, 0.0], [hi[0] + 1.0, 0.0], [0.0, -hi[1] - 1.0]])
        _, _, _, _, info = venv.step(A)
        assert info["saturated"].tolist() == [False, True, True]
        for a, sat in zip(A, info["saturated"]):
            single.reset(seed=0)
            assert single.step(a)[4]["saturated"] == sat
        A[0, 0] = np.nan
        _, _, term, _, info = venv.step(A)
        assert term[0] and info["saturated"].tolist() == [False, True, True]
    finally:
        venv.close()
        single.close()


def test_batched_pdc_equals_the_per_call_law():
    rng = np.random.default_rng(1)
    gains = rng.normal(size=(9, 2, 8))
    pol = PDCPolicy(get_model("two_link_9rule").rule_base, "tracking_x", K1=gains[:, :, :4], K2=gains[:, :, 4:])
    O = rng.uniform(-1.5, 1.5, size=(200, 8))
    U = pol.batch(O)
    ref = np.array([pol(o) for o in O])
    assert np.array_equal(U, ref)          # one implementation of the law: the same bits
    assert pol.same_law(PDCPolicy(get_model("two_link_9rule").rule_base, "tracking_x", K1=gains[:, :, :4],
                                  K2=gains[:, :, 4:]))
    assert not pol.same_law(regulation_policy(K23))
    lin = regulation_policy(K23)
    np.testing.assert_allclose(lin.batch(O[:, :4]), O[:, :4] @ K23.T, rtol=1e-14)
    with pytest.raises(ValueError, match="observations must be"):
        pol.batch(O[0])


def test_bad_input_is_a_clear_error():
    with pytest.raises(ValueError, match="num_envs"):
        TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 0)
    with pytest.raises(ValueError, match="per_env must list 2"):
        TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=[{}])
    with pytest.raises(ValueError, match="differs from env 0"):
        TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=[{"t_final": 1.0}, {"t_final": 2.0}])
    with pytest.raises(ValueError, match="env 1:"):
        TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=[{}, {"delay": 0.0005}])
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2)
    with pytest.raises(ValueError, match="seed must be"):
        venv.reset(seed=[1, 2, 3])


def test_sweep_on_the_vector_backend_is_byte_identical_to_the_local_one(tmp_path, monkeypatch):
    """The vector backend runs a PDC law batched (one call per step for the batch: issue 19 item
    4), the single env calls it with one row: results.csv is byte-identical all the same."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.sweep import sweep

    batched = []
    batch = PDCPolicy.batch
    monkeypatch.setattr(PDCPolicy, "batch", lambda self, O: batched.append(len(O)) or batch(self, O))
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", t_final=0.5)
    K9 = np.stack([K23 * (1.0 + 0.04 * (i - 4)) for i in range(9)])     # 9 rules: the memberships matter
    pdc9 = PDCPolicy(get_model("two_link_9rule").rule_base, "regulation", K=K9)
    srcs = [load_source(regulation_policy(K23), "k23"), load_source("zero"), load_source(pdc9, "pdc9")]
    grid = ["mass=0.9,1.1", "delay=0,0.012"]
    sweep(cfg, srcs, grid, out_dir=tmp_path / "local", workers=1, progress=False)
    assert not batched
    res = sweep(cfg, srcs, grid, out_dir=tmp_path / "vec", progress=False, backend="vector")
    assert (tmp_path / "local" / "results.csv").read_bytes() == (tmp_path / "vec" / "results.csv").read_bytes()
    assert res["summary"]["timing"]["backend"] == "vector"
    assert len(batched) >= 2 * 500 and max(batched) == 4      # k23 and pdc9: 4 envs a batch, 500 steps


def test_mujoco_instability_reports_equal_the_single_env():
    """Inputs MuJoCo rejects (|ctrl| > 1e10: bad ctrl) or that blow up the accelerations (bad qacc)
    end the episode with the single env's reason at the same step; the other envs run on."""
    kw = dict(control_dt=0.001, t_final=0.02, domain=False, params={"u1_max": 1e15, "u2_max": 1e15})
    per = [{}, {"x0": [-2.0, 0, 0, 0]}, {"x0": [-1.5, 0, 0, 0]}]

    def pol(o):
        return np.array([1e14 if o[0] > -1 else (3e9 if o[0] > -1.8 else 0.0), 0.0])

    _, trajs = run_episodes(TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 3, per_env=per, **kw), None, pol, seeds=[0, 1, 2])
    with pytest.warns(RuntimeWarning):
        singles = [_single("TSFuzzy/TwoLink-v0", {**kw, **p}, pol, i) for i, p in enumerate(per)]
    for a, b in zip(trajs, singles):
        _assert_same(a, b)
    assert "bad ctrl" in trajs[0]["termination"] and trajs[1]["termination"] == ""
    assert "bad qacc" in trajs[2]["termination"]


def test_mujoco_instability_on_the_whole_array_step_equals_the_single_env():
    """Inputs of 1e8 N m (under the rollout path's 1e8 bound, so every env takes the whole-array
    step) make MuJoCo report a bad qacc at step 2: the row is redone on the env's own data and ends
    with the single env's reason and trajectory; the other env runs on."""
    kw = dict(control_dt=0.001, t_final=0.01, domain=False, params={"u1_max": 1e8, "u2_max": 1e8})

    def pol(o):
        return np.array([1e8, -1e8]) if o[0] > 0.2 else np.zeros(2)

    per = [{"x0": [0.3, 0, 0, 0]}, {"x0": [0.1, 0, 0, 0]}]
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=per, **kw)
    venv.reset(seed=0)
    assert venv._all_simple
    _, trajs = run_episodes(venv, None, pol, seeds=[0, 1])
    with pytest.warns(RuntimeWarning):
        singles = [_single("TSFuzzy/TwoLink-v0", {**kw, **p}, pol, i) for i, p in enumerate(per)]
    for a, b in zip(trajs, singles):
        _assert_same(a, b)
    assert "bad qacc" in trajs[0]["termination"] and trajs[0]["steps"] == 2 and trajs[1]["steps"] == 10


def test_records_costs_and_a_cost_that_overflows_equal_the_single_env():
    """run_episodes leaves the cost of a whole-array step to its records (one call for a run of
    steps) where the sums of squares bound every row's cost; with Q = 1e308 I a row's cost
    overflows at a finite state (q e^2 at e = 2 rad): no bound then, the step's own costs decide,
    and that row ends with the single env's reason ("the cost overflows") and rewards; the other
    (e = 0.01 rad) runs on."""
    kw = dict(control_dt=0.001, t_final=0.02, domain=False, Q=1e308 * np.eye(4))
    per = [{"x0": [2.0, 0, 0, 0]}, {"x0": [0.01, 0, 0, 0]}]
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=per, **kw)
    venv.reset(seed=0)
    a, b = venv.layout.cost.bound_coefficients(1)          # cost <= a e'e + b u'u over all rows
    assert venv._all_simple and a == (1e308 + 1.0) * 1.0 and b == 1.0 * 0.001 * 1 + 1.0
    assert a * 1e-9 < 1e300 < a * 1e-7

    def pol(o):
        return np.zeros(2)

    _, trajs = run_episodes(venv, None, pol, seeds=[0, 1])
    singles = [_single("TSFuzzy/TwoLink-v0", {**kw, **p}, pol, i) for i, p in enumerate(per)]
    for a, b in zip(trajs, singles):
        _assert_same(a, b)
    assert trajs[0]["termination"].startswith("instability: the cost overflows") and trajs[0]["steps"] == 1

    calls = []

    def interrupted(o):
        calls.append(1)
        if len(calls) > 6:
            raise KeyboardInterrupt
        return np.zeros(2)

    with pytest.raises(KeyboardInterrupt):         # an interrupted run: step() computes its own costs again
        run_episodes(venv, None, interrupted, seeds=[0, 1])
    venv.reset(seed=0)
    _, rew, *_ = venv.step(np.zeros((2, 2)))
    assert not venv._defer_cost and rew.shape == (2,) and rew[1] <= 0
    assert trajs[1]["termination"] == "" and trajs[1]["steps"] == 20 and np.all(np.isfinite(trajs[1]["reward"]))


@pytest.mark.parametrize("env_id", ["TSFuzzy/CartPole-v0", "TSFuzzy/TwoLink-v0", "TSFuzzy/TORA-v0",
                                    "TSFuzzy/FlexJoint-v0"])
def test_whole_array_step_equals_the_single_env_on_every_mujoco_plant(env_id):
    """Control at the physics step, so every env takes the whole-array step (rollout for all,
    the delay ring, the state product with the plant's S, whose FlexJoint rows scale and mix two
    coordinates): states, inputs and observations are the single env's bit for bit."""
    dt = envs.make_env(env_id).unwrapped.physics_dt
    common = dict(control_dt=dt, t_final=100 * dt)
    u = envs.make_env(env_id, **common).unwrapped
    G = 0.1 * np.random.default_rng(2).standard_normal((u.n_u, u.observation_space.shape[0]))

    def pol(o):
        return G @ o

    per = [{}, {"delay": 7 * dt}, {"init_noise": 0.05}]
    venv = TSFuzzyVectorEnv(env_id, 3, per_env=per, **common)
    venv.reset(seed=0)
    assert venv._all_simple
    _, trajs = run_episodes(venv, None, pol, seeds=[0, 1, 2])
    for i, p in enumerate(per):
        _assert_same(trajs[i], _single(env_id, {**common, **p}, pol, i))


@pytest.mark.parametrize("name", ["two_link_9rule", "cartpole_5rule", "tora_si_3rule"])
def test_batched_memberships_equal_the_scalar_sets_bit_for_bit(name):
    """The batched law's set memberships (all sets of all premises in one pass, controllers.pdc_law)
    against Triangular.scalar per set and row, at every foot and centre, one ulp either side of
    them, and at random points."""
    from tsfuzzy.models.fuzzy import TRANSFORMS

    m = get_model(name)
    rb = m.rule_base
    rng = np.random.default_rng(3)
    pol = PDCPolicy(rb, "regulation", K=rng.normal(size=(len(rb.rules), m.n_inputs, m.n_states)))
    pts = np.array(sorted({v for p in rb.premises for mf in p.sets.values()
                           for v in (mf.left, mf.center, mf.right) if v is not None}))
    zs = np.concatenate([pts, np.nextafter(pts, -np.inf), np.nextafter(pts, np.inf), -pts,
                         rng.uniform(2 * pts.min() - 1, 2 * pts.max() + 1, 400)])
    O = np.zeros((zs.size, m.n_states))
    for p in rb.premises:
        O[:, p.state] = rng.permutation(zs)
    assert pol._batch_grid is not None
    got = pol._workspace(len(O)).set_memberships(O)
    for j, p in enumerate(rb.premises):
        for k, mf in enumerate(p.sets.values()):
            ref = [mf.scalar(float(TRANSFORMS[p.transform](o[p.state]))) for o in O]
            assert np.array_equal(got[k, j], ref), (p.name, k)
    assert 0.0 < got.min() + 1 and got.max() == 1.0 and np.count_nonzero(got == 0.0) > 0
