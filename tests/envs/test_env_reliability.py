"""Reliability of the envs at the edges (issue 13, items 6, 7, 8, 12, 14): divergent states end
the episode with a reason and a finite observation instead of an exception; a failed reset does
not break the env; a rejected reset changes nothing; non-finite actions are rejected; MuJoCo's
warnings become the termination reason and one Python warning."""
from __future__ import annotations

import math
import re
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tsfuzzy import envs

ODE_IDS = ["TSFuzzy/Lee4-v0", "TSFuzzy/Buck-v0"]


def _drive_until_end(env, action, max_steps):
    obs, _ = env.reset(seed=0)
    for _ in range(max_steps):
        obs, r, term, trunc, info = env.step(action)
        if term or trunc:
            return obs, r, term, trunc, info
    raise AssertionError("episode did not end")


@pytest.mark.parametrize("env_id", ODE_IDS)
def test_ode_divergence_without_domain_terminates_with_a_reason_and_finite_observation(env_id):
    """Lee4 with the domain check off used to raise ``ValueError: math domain error`` from
    ``math.sin`` of an overflowed state (after a reward of -inf); every ODE env must end the
    episode instead."""
    x0 = [1e150] * 4 if env_id.endswith("Lee4-v0") else [1e300, 1e300]   # the buck is linear: start huge
    env = envs.make_env(env_id, domain=False, x0=x0, init_noise=0.0, t_final=50.0).unwrapped
    obs, r, term, trunc, info = _drive_until_end(env, env.action_space.high, 20000)
    assert term and not trunc
    assert info["termination"].startswith("instability: "), info["termination"]
    assert np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError, match="terminated"):
        env.step(env.action_space.high)
    env.reset(seed=0)                                      # usable again


def test_mujoco_control_beyond_its_bound_terminates_instead_of_being_zeroed():
    """MuJoCo silently zeroes a control above 1e10 (warning BADCTRL): the applied input would not
    be the one reported, so the episode ends with that reason."""
    env = envs.make_env("TSFuzzy/CartPole-v0", domain=False, init_noise=0.0, x0=[0.1, 0.0],
                        params={"u_max": 1e12}).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        obs, r, term, trunc, info = _drive_until_end(env, np.array([1e12]), 10)
    assert term and info["termination"].startswith("instability: MuJoCo reports bad ctrl"), info["termination"]
    assert np.all(np.isfinite(obs))


def test_env_works_after_a_failed_first_reset():
    """gymnasium 1.4.0's passive env checker broke an env for good when its first reset raised
    (every later step gave TypeError); the testbed's envs are registered without it (compliance
    is checked by ``check_env`` in test_envs.py)."""
    for env in (envs.make_env("TSFuzzy/CartPole-v0"), gym.make("TSFuzzy/Lee4-v0")):
        with pytest.raises(ValueError):
            env.reset(options={"delay": -1.0})
        obs, _ = env.reset(seed=0)
        obs, r, term, trunc, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and math.isfinite(r)
        env.close()


def test_rejected_reset_changes_nothing():
    """A valid delay beside an invalid noise: the call raises and the delay stays what it was."""
    env = envs.make_env("TSFuzzy/TwoLink-v0", delay=0.01, reference="eq3.54").unwrapped
    env.reset(seed=0)
    before = (env.tau, env.delay_line, env.specs)
    with pytest.raises(ValueError, match="noise"):
        env.reset(options={"delay": 0.03, "noise": [1.0, 2.0]})
    with pytest.raises(ValueError, match="x0"):
        env.reset(options={"delay": 0.03, "x0": [np.nan, 0, 0, 0]})
    with pytest.raises(ValueError, match="reference"):
        env.reset(options={"delay": 0.03, "reference": None})
    with pytest.raises(ValueError, match="x_r0"):
        env.reset(options={"delay": 0.03, "x_r0": [1.0]})
    assert (env.tau, env.delay_line, env.specs) == before
    _, info = env.reset(seed=0)
    assert info["delay"] == pytest.approx(0.01)
    _, info = env.reset(options={"delay": 0.03})
    assert info["delay"] == pytest.approx(0.03)


@pytest.mark.parametrize("bad", [np.inf, -np.inf, np.nan])
def test_non_finite_actions_are_rejected(bad):
    env = envs.make_env("TSFuzzy/TwoLink-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([bad, 0.0]))
    env.step(np.zeros(2))                                  # the env is unharmed


def test_overflowing_measurement_noise_terminates_with_finite_observation():
    """noise std 1e308: the noisy observation overflows to +-inf at the first draw beyond 1.8."""
    env = envs.make_env("TSFuzzy/CartPole-v0", noise=1e308, init_noise=0.0).unwrapped
    env.reset(seed=0)
    for _ in range(200):
        obs, r, term, trunc, info = env.step(np.zeros(1))
        assert np.all(np.isfinite(obs))
        if term:
            break
    assert term and "non-finite observation" in info["termination"]


def test_mujoco_warning_becomes_termination_reason_and_one_warning_line(capfd):
    """An absurd mass (1e-12 of the nominal pole) makes MuJoCo report a huge QACC: the episode
    ends with that as its reason; MuJoCo's text comes as a RuntimeWarning, not raw stderr."""
    env = envs.make_env("TSFuzzy/CartPole-v0", perturbation={"scale": {"pole": 1e-12, "cart": 1e-12}},
                        domain=False, init_noise=0.0, x0=[1.0, 0.0], params={"u_max": 1e6}).unwrapped
    env.reset(seed=0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for _ in range(2000):
            obs, r, term, trunc, info = env.step(np.array([1e6]))
            if term:
                break
    assert term and "MuJoCo reports bad" in info["termination"], info["termination"]
    assert np.all(np.isfinite(obs))
    mj = [w for w in caught if "MuJoCo:" in str(w.message)]
    assert mj and all(issubclass(w.category, RuntimeWarning) for w in mj)
    err = capfd.readouterr().err
    assert "WARNING" not in err, err


# ----------------------------------------------------------------- issue 21, items 1, 6, 10, 11, 12
def _venv(n=2, env_id="TSFuzzy/CartPole-v0", **kw):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)


def test_a_rejected_per_row_vector_reset_changes_no_row():
    """Row 1's options are refused after row 0's were valid: before the fix row 0 got its delay
    and was reset, so the rows ran out of step; now every row is validated first."""
    v = _venv()
    v.reset(seed=0)
    v.step(np.zeros((2, 1)))
    with pytest.raises(ValueError, match=r"env 1: .*noise"):
        v.reset(options=[{"delay": 0.03}, {"noise": -1}])
    assert [e.tau for e in v.envs] == [0.0, 0.0]                     # row 0's delay was not applied
    assert v._k.tolist() == [1, 1]                                   # nor was it reset
    _, _, _, _, info = v.step(np.zeros((2, 1)))
    assert info["t"].tolist() == [2 * v.control_dt, 2 * v.control_dt]
    v.close()


def test_an_initial_state_of_the_wrong_shape_is_refused_not_flattened():
    e = envs.make_env("TSFuzzy/CartPole-v0").unwrapped                # 2 seed states (4 with the cart)
    with pytest.raises(ValueError, match=r"x0 must be one state of 2 numbers \(or 4 with extras\), got an array "
                                         r"of shape \(2, 2\)"):
        e.reset(options={"x0": [[0.1, 0], [0.2, 0]]})
    with pytest.raises(ValueError, match=r"x0 must be one state .* shape \(1, 4\)"):
        envs.make_env("TSFuzzy/CartPole-v0", x0=[[0.1, 0, 0, 0]])
    v = _venv()
    with pytest.raises(ValueError, match=r"options\['x0'\] has shape \(2, 2\): one options dict sets every env's x0 "
                                         r"to one state; give a list of 2 dicts"):
        v.reset(options={"x0": [[0.1, 0], [0.2, 0]]})
    _, info = v.reset(options=[{"x0": [0.1, 0]}, {"x0": [0.2, 0]}], seed=0)   # one per row: fine
    assert abs(info["x"][0, 0] - 0.1) < 0.05 and abs(info["x"][1, 0] - 0.2) < 0.05
    v.close()


def test_step_before_reset_is_a_clear_runtime_error():
    e = envs.make_env("TSFuzzy/CartPole-v0").unwrapped
    with pytest.raises(RuntimeError, match=r"step\(\) called before reset\(\); call reset\(\) first"):
        e.step(np.zeros(1))
    e.reset(seed=0)
    e.step(np.zeros(1))                                               # then it steps
    v = _venv()
    with pytest.raises(RuntimeError, match=r"step\(\) called before reset\(\)"):
        v.step(np.zeros((2, 1)))
    v.reset(seed=0)
    v.step(np.zeros((2, 1)))
    v.close()


@pytest.mark.parametrize("bad", [[1, 2], "x0", 3.0])
def test_reset_options_that_are_not_a_dict_name_the_value(bad):
    e = envs.make_env("TSFuzzy/Lee4-v0").unwrapped
    msg = rf"options must be a dict of reset options \(.*\), got {re.escape(repr(bad))}"
    with pytest.raises(ValueError, match=msg):
        e.reset(options=bad)
    e.reset(seed=0)                                                   # nothing changed: still usable
    v = _venv(env_id="TSFuzzy/Lee4-v0")
    with pytest.raises(ValueError, match="options must be one dict" if isinstance(bad, (str, float))
                       else r"env 0: options must be a dict of reset options"):
        v.reset(options=bad)
    v.close()


def test_a_vector_env_that_would_not_fit_in_memory_is_refused_with_the_figure(monkeypatch):
    """num_envs = 10**6 cart-poles: about 0.8 MB each (measured), 800 GB; refused after the first
    few envs, in about a second, with the estimate and what is available."""
    import time

    from tsfuzzy.envs import guards

    t0 = time.monotonic()
    with pytest.raises(ValueError, match=r"a vector env of 1000000 envs needs about [\d.]+ [GT]B of memory \(999996 "
                                         r"more envs x [\d.]+ [kK]B each, estimated from the first 4\), but only"):
        _venv(10**6)
    assert time.monotonic() - t0 < 10
    monkeypatch.setattr(guards, "available_memory", lambda: 10 * 10**6)          # 10 MB free
    with pytest.raises(ValueError, match=r"a vector env of 64 envs needs about .* but only 10 MB is available: use "
                                         r"fewer envs \(num_envs\)"):
        _venv(64)
    monkeypatch.setattr(guards, "available_memory", lambda: 10**12)
    _venv(8).close()
