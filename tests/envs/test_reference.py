"""Reference models (envs.reference): exact integration of x_r' = A_r x_r + D_r r(t) for the
seeds' sinusoidal presets (exosystem), quadratic inputs (Van Loan), no input, and the env options."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import scipy.linalg as sl
from scipy.integrate import solve_ivp

from tsfuzzy import envs  # noqa: F401  (registration)
from tsfuzzy.envs import presets
from tsfuzzy.envs.reference import ReferenceModel
from tsfuzzy.envs.specs import ReferenceSpec, Sinusoids


def make(env_id, **kw):
    return gym.make(env_id, **kw).unwrapped

@pytest.mark.parametrize("preset", ["eq3.54", "eq3.56", "eq5.81", "seed003"])
def test_reference_model_is_integrated_exactly(preset):
    env = make("TSFuzzy/TwoLink-v0", reference=preset, domain=False)
    _, info = env.reset(seed=0)
    spec = presets.REFERENCES[preset].spec
    A = np.asarray(spec.A_r, float)
    sol = solve_ivp(lambda t, x: A @ x + spec.r(t), (0, 2.0), np.asarray(spec.x0, float),
                    rtol=1e-12, atol=1e-13, dense_output=True)
    np.testing.assert_allclose(info["x_r"], spec.x0)
    for k in range(1, 401):
        _, _, _, _, info = env.step(np.zeros(2))
    np.testing.assert_allclose(info["x_r"], sol.sol(2.0), atol=1e-10)


def test_reference_callable_and_options():
    A = [[0, 1], [-4, -3]]
    ref = ReferenceSpec(A_r=A, r=lambda t: [0.0, math.sin(t)], x0=[0.1, 0])
    env = make("TSFuzzy/CartPole-v0", reference=ref, domain=False)
    _, info = env.reset(seed=0, options={"x_r0": [0.2, 0.0]})
    np.testing.assert_array_equal(info["x_r"], [0.2, 0.0])
    for _ in range(200):
        _, _, _, _, info = env.step(np.zeros(1))
    sol = solve_ivp(lambda t, x: np.array(A) @ x + [0, math.sin(t)], (0, 1.0), [0.2, 0], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(info["x_r"], sol.y[:, -1], atol=1e-9)  # quadratic input: O(dt^3) global


def test_sinusoids_signal():
    s = Sinusoids(omega=[1.0, 2.0], sin_amp=[[1, 0], [0, 3]], cos_amp=[[0, 2], [0, 0]], offset=[5, 0])
    t = 0.7
    np.testing.assert_allclose(s(t), [5 + math.sin(t), 2 * math.cos(t) + 3 * math.sin(2 * t)])
    assert s(np.array([0.0, 1.0])).shape == (2, 2)


def test_quadratic_input_is_integrated_exactly_and_no_input_is_the_matrix_exponential():
    """r(t) = [1 + t^2]: the step's quadratic through r(t), r(t + dt/2), r(t + dt) is r itself, so
    the update is exact up to rounding; with r = None x_r(k dt) = expm(A_r k dt) x_r(0)."""
    A = np.array([[0.0, 1.0], [-2.0, -0.5]])
    D = np.array([[0.0], [1.0]])
    ref = ReferenceModel(A, D, lambda t: np.array([1.0 + t * t]), np.array([0.3, 0.0]), 0.05)
    for _ in range(40):
        x = ref.step()
    sol = solve_ivp(lambda t, x: A @ x + D[:, 0] * (1.0 + t * t), (0, 2.0), [0.3, 0.0], rtol=1e-13, atol=1e-14)
    np.testing.assert_allclose(x, sol.y[:, -1], atol=1e-11)
    free = ReferenceModel(A, D, None, np.array([0.3, 0.0]), 0.05)
    for _ in range(40):
        x = free.step()
    np.testing.assert_allclose(x, sl.expm(2.0 * A) @ [0.3, 0.0], rtol=1e-12)
    assert ref.reset()[0] == 0.3 and ref.t == 0.0
    np.testing.assert_allclose(ref.input(1.0), [0.0, 2.0])


def test_reference_rate_observation_is_the_reference_models_derivative_in_single_and_vector_envs():
    """``reference_rate=True`` appends x_r' = A_r x_r + D_r r(t) (eq. 3.54/3.55) after x_r; the
    vector env's rows equal the single env's (one with a delay, so the per-row path runs)."""
    import gymnasium as gym

    from tsfuzzy.envs.vector import TSFuzzyVectorEnv

    kw = dict(scenario="thesis_3.5.1", control_dt=0.001, reference_rate=True)
    env = gym.make("TSFuzzy/TwoLink-v0", **kw)
    obs, _ = env.reset(seed=0)
    sl = env.unwrapped.obs_slices
    assert obs.shape == (12,) and (sl["x_r"], sl["xr_dot"]) == (slice(4, 8), slice(8, 12))
    Ar = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], dtype=float)
    got = [obs]
    for _ in range(5):
        obs, _, _, _, info = env.step(np.array([1.0, -0.5]))
        got.append(obs)
    t = info["t"]
    np.testing.assert_allclose(obs[8:], Ar @ obs[4:8] + [0, 8 * np.sin(t), 0, 8 * np.cos(t)], rtol=0, atol=1e-12)
    venv = TSFuzzyVectorEnv("TSFuzzy/TwoLink-v0", 2, per_env=[{}, {"delay": 0.002}], **kw)
    O, _ = venv.reset(seed=0)
    for _ in range(5):
        O, *_ = venv.step(np.array([[1.0, -0.5]] * 2))
    np.testing.assert_array_equal(O[0], got[-1])
    with pytest.raises(ValueError, match="needs a reference model"):
        gym.make("TSFuzzy/TwoLink-v0", reference_rate=True)
