"""PDC policies (eq. 2.45, 3.10, 4.52): values against the formulas, layouts, saturation, errors."""
import numpy as np
import pytest

from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model


@pytest.fixture()
def gains():
    rng = np.random.default_rng(7)
    return rng.normal(size=(9, 2, 4)), rng.normal(size=(9, 2, 4))


def test_regulation_law_eq_2_45(gains):
    m = get_model("two_link_9rule")
    K, _ = gains
    pol = PDCPolicy(m.rule_base, "regulation", K=K)
    rng = np.random.default_rng(0)
    for x in rng.uniform(-1.5, 1.5, size=(50, 4)):
        mu = m.memberships(x)
        np.testing.assert_allclose(pol(x), sum(mu[i] * K[i] @ x for i in range(9)), atol=1e-12)
        np.testing.assert_allclose(pol.memberships(x.tolist()), mu, atol=1e-15)


def test_tracking_laws_eq_3_10_and_4_52(gains):
    m = get_model("two_link_9rule")
    K1, K2 = gains
    px = PDCPolicy(m.rule_base, "tracking_x", K1=K1, K2=K2)
    pe = PDCPolicy(m.rule_base, "tracking_e", K1=K1, K2=K2)
    rng = np.random.default_rng(1)
    for _ in range(30):
        x, xr = rng.uniform(-1.5, 1.5, 4), rng.uniform(-1, 1, 4)
        mu = m.memberships(x)              # premises read the plant state, not the reference
        obs = np.concatenate([x, xr])
        np.testing.assert_allclose(px(obs), sum(mu[i] * (K1[i] @ x + K2[i] @ xr) for i in range(9)), atol=1e-12)
        np.testing.assert_allclose(pe(obs), sum(mu[i] * (K1[i] @ (x - xr) + K2[i] @ xr) for i in range(9)),
                                   atol=1e-12)


def test_custom_observation_layout_and_feedforward(gains):
    """e.g. a cart-pole observation [theta, thetadot, cart pos, cart vel, x_r1, x_r2]."""
    m = get_model("cartpole_5rule")
    K1 = np.arange(10.0).reshape(5, 1, 2)
    K2 = -K1

    def ff(obs):
        return np.array([0.5])

    pol = PDCPolicy(m.rule_base, "tracking_x", K1=K1, K2=K2, state_index=[0, 1], reference_index=[4, 5],
                    feedforward=ff)
    obs = np.array([0.3, -0.1, 9.0, 9.0, 0.1, 0.2])
    mu = m.memberships(obs[:2])
    want = sum(mu[i] * (K1[i] @ obs[:2] + K2[i] @ obs[4:]) for i in range(5)) + 0.5
    np.testing.assert_allclose(pol(obs), want, atol=1e-12)


def test_saturation_is_explicit_and_counted(gains):
    m = get_model("two_link_9rule")
    K, _ = gains
    pol = PDCPolicy(m.rule_base, "regulation", K=100 * K, saturation=(-1.0, [1.0, 2.0]))
    x = np.array([0.5, 0.5, -0.5, 0.5])
    u = pol(x)
    assert np.all(u >= -1.0) and u[0] <= 1.0 and u[1] <= 2.0
    assert pol.n_saturated == 1 and pol.n_calls == 1
    free = PDCPolicy(m.rule_base, "regulation", K=100 * K)
    assert np.abs(free(x)).max() > 2.0     # without bounds nothing is clipped


def test_bad_policy_input(gains):
    m = get_model("two_link_9rule")
    K, _ = gains
    with pytest.raises(ValueError, match="gains are for 5 rules"):
        PDCPolicy(m.rule_base, "regulation", K=K[:5])
    with pytest.raises(ValueError, match="needs gains K1 and K2"):
        PDCPolicy(m.rule_base, "tracking_x", K1=K)
    pol = PDCPolicy(m.rule_base, "regulation", K=K)
    with pytest.raises(ValueError, match="at least 4 entries"):
        pol(np.zeros(3))
    with pytest.raises(ValueError, match="not finite|no rule fires"):
        pol(np.array([np.nan, 0, 0, 0]))
