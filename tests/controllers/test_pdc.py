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


@pytest.mark.parametrize("name, law", [("two_link_9rule", "tracking_x"), ("two_link_9rule", "tracking_e"),
                                       ("two_link_plant_25rule", "regulation"), ("cartpole_5rule", "regulation"),
                                       ("tora_4rule", "regulation"), ("lee4_4rule", "tracking_x"),
                                       ("flexjoint_2rule", "regulation")])
def test_batched_law_rows_equal_single_calls_bit_for_bit(name, law):
    """Issue 19 item 4: one implementation of the law, so row k of a batch of any N is the call at
    observation k bit for bit (grids with and without transforms, a rule base with "don't care"
    premises, sector weights), and both are eq. 2.45 / 3.10 / 4.52 to rounding."""
    m = get_model(name)
    rb, n, nu = m.rule_base, m.n_states, m.n_inputs
    rng = np.random.default_rng(11)
    G = rng.normal(size=(2, rb.n_rules, nu, n))
    kw = dict(K=G[0]) if law == "regulation" else dict(K1=G[0], K2=G[1])
    pol = PDCPolicy(rb, law, **kw)
    nz = n if law == "regulation" else 2 * n
    O = rng.uniform(-2.0, 2.0, size=(257, nz))      # (beyond the shoulders of the two-link sets)
    U = pol.batch(O)
    singles = np.array([pol(o) for o in O])
    assert np.array_equal(U, singles)
    for a, N in ((0, 1), (3, 2), (10, 63), (100, 157)):      # sub-batches of other sizes: the same rows
        assert np.array_equal(pol.batch(O[a: a + N]), U[a: a + N])
    mu = rb.memberships(O[:, :n])
    x, xr = O[:, :n], O[:, n:]
    if law == "regulation":
        want = np.einsum("nr,rmj,nj->nm", mu, G[0], x)
    else:
        e = x - xr if law == "tracking_e" else x
        want = np.einsum("nr,rmj,nj->nm", mu, G[0], e) + np.einsum("nr,rmj,nj->nm", mu, G[1], xr)
    np.testing.assert_allclose(U, want, rtol=1e-12, atol=1e-12)
    assert pol.n_calls == 257 + 257 + 1 + 2 + 63 + 157
    np.testing.assert_allclose(pol.memberships(O[7]), mu[7], rtol=0, atol=1e-15)


def test_one_row_law_with_operating_point_saturation_and_feedforward_equals_the_batch():
    m = get_model("two_link_9rule")
    rng = np.random.default_rng(12)
    K = rng.normal(size=(9, 2, 4))
    pol = PDCPolicy(m.rule_base, "regulation", K=10 * K, x_eq=[0.1, 0, -0.2, 0], u_eq=[0.5, -0.5],
                    saturation=(-3.0, 3.0), feedforward=lambda o: np.array([o[1], -o[3]]))
    O = rng.uniform(-1, 1, size=(40, 4))
    U = pol.batch(O)
    assert np.array_equal(U, np.array([pol(o) for o in O]))
    dev = O - [0.1, 0, -0.2, 0]
    mu = m.rule_base.memberships(dev)
    raw = np.einsum("nr,rmj,nj->nm", mu, 10 * K, dev) + [0.5, -0.5] + np.c_[O[:, 1], -O[:, 3]]
    np.testing.assert_allclose(U, np.clip(raw, -3, 3), rtol=1e-12, atol=1e-12)
    n_clipped = int(np.any(np.abs(raw) > 3, axis=1).sum())
    assert n_clipped > 0 and pol.n_saturated == 2 * n_clipped
    with pytest.raises(ValueError, match="row 1: no rule fires|row 1: control is not finite"):
        pol.batch(np.array([[0.0] * 4, [np.nan, 0, 0, 0]]))
