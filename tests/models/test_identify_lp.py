"""models.identify.lp: the LP (2.17) on cases with known answers, the Skrjanc baselines, least
squares with residual covering, identify_ts, TSModel.linear and bad input."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.models.fuzzy import RuleBase
from tsfuzzy.models.identify import (
    cover_residual,
    fit_weighted_ls,
    identify_interval,
    identify_ts,
    skrjanc_interval,
    uniform_premise,
    uniform_triangular,
)
from tsfuzzy.models.ts_model import TSModel


def _rb(n=3, lo=-1.0, hi=1.0):
    return RuleBase((uniform_premise("v", 0, lo, hi, n),))


def test_exact_blended_linear_function_is_recovered_with_zero_lambda():
    """g(v) = sum_i mu_i(v) theta_i v with known theta: lambda = 0, theta back, dtheta = 0."""
    v = np.linspace(-1, 1, 41)[:, None]
    rb = _rb()
    mu = rb.memberships(v)
    theta = np.array([2.0, -1.0, 0.5])
    g = mu @ theta * v[:, 0]
    fit = identify_interval(v, g, g, mu)
    assert fit.lam == pytest.approx(0, abs=1e-9)
    assert np.allclose(fit.theta[:, 0], theta, atol=1e-7) and np.allclose(fit.dtheta, 0, atol=1e-9)
    assert fit.n_constraints == 3 * 41 + 3


def test_constant_band_gives_known_dtheta():
    """g in [v - c|v|, v + c|v|] with one rule: the narrowest model is theta = 1, dtheta = c, and
    lambda = 0 (the band equals the family's).  A wider family needs the same dtheta."""
    v = np.linspace(-2, 2, 21)[:, None]
    mu = np.ones((21, 1))
    c = 0.3
    fit = identify_interval(v, v[:, 0] - c * np.abs(v[:, 0]), v[:, 0] + c * np.abs(v[:, 0]), mu)
    assert fit.theta[0, 0] == pytest.approx(1.0, abs=1e-9) and fit.dtheta[0, 0] == pytest.approx(c, abs=1e-9)
    assert fit.lam == pytest.approx(0.0, abs=1e-9)
    # a function the linear model cannot follow: g = v^2 on [0, 2] (one rule, theta v +- dtheta v):
    # the best band satisfies 2 dtheta v - 0 <= lambda with (theta - dtheta) v <= v^2 <= (theta + dtheta) v,
    # i.e. theta - dtheta <= min v = 0.2 (first sample) and theta + dtheta >= 2 -> dtheta >= 0.9,
    # lambda = 2 * 0.9 * 2 = 3.6 at v = 2
    v = np.linspace(0.2, 2, 10)[:, None]
    fit = identify_interval(v, v[:, 0] ** 2, v[:, 0] ** 2, np.ones((10, 1)))
    assert fit.dtheta[0, 0] == pytest.approx(0.9, abs=1e-9) and fit.lam == pytest.approx(3.6, abs=1e-8)


def test_affine_form_handles_offsets():
    v = np.linspace(-1, 1, 21)[:, None]
    mu = np.ones((21, 1))
    g = 0.7 + 2 * v[:, 0]
    with pytest.raises(ValueError, match=r"2\.31"):
        identify_interval(v, g, g, mu)           # v = 0 is a sample and g(0) = 0.7
    fit = identify_interval(v, g, g, mu, affine=True)
    assert np.allclose(fit.theta[0], [2.0, 0.7], atol=1e-9) and fit.lam == pytest.approx(0, abs=1e-9)
    assert fit.n_constraints == 3 * 21 + 2


def test_skrjanc_counts_and_enclosure():
    v = np.linspace(-1, 1, 31)[:, None]
    mu = _rb(4).memberships(v)
    lo, hi = np.sin(v[:, 0]) - 0.1 * np.abs(v[:, 0]), np.sin(v[:, 0]) + 0.1 * np.abs(v[:, 0])
    for norm, count in (("l1", 6 * 31), ("linf", 4 * 31 + 2)):
        sk = skrjanc_interval(v, lo, hi, mu, norm=norm)
        assert sk.n_constraints == count
        assert np.all(sk.lower(v, mu) <= lo + 1e-9) and np.all(sk.upper(v, mu) >= hi - 1e-9)
    with pytest.raises(ValueError, match="norm"):
        skrjanc_interval(v, lo, hi, mu, norm="l2")


def test_least_squares_and_residual_cover():
    rng = np.random.default_rng(0)
    V = rng.uniform(-1, 1, size=(400, 2))
    mu = _rb(3).memberships(V)
    f = np.sin(V[:, 0]) * 2 + V[:, 1] * np.cos(V[:, 0])
    theta = fit_weighted_ls(V, f, mu)
    theta_loc = fit_weighted_ls(V, f, mu, mode="local")
    pred = np.einsum("jr,jr->j", mu, V @ theta.T)
    pred_loc = np.einsum("jr,jr->j", mu, V @ theta_loc.T)
    assert np.sqrt(np.mean((pred - f) ** 2)) <= np.sqrt(np.mean((pred_loc - f) ** 2)) + 1e-12  # global = best blend
    dtheta, _ = cover_residual(V, f, f, mu, theta)
    band = np.einsum("jr,jr->j", mu, np.abs(V) @ dtheta.T)
    assert np.all(np.abs(f - pred) <= band * (1 + 1e-12) + 1e-15)


def test_identify_ts_builds_the_norm_bounded_model():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, size=(300, 2))
    U = rng.uniform(-1, 1, size=(300, 1))
    rb = RuleBase((uniform_premise("x1", 0, -1, 1, 3),))
    f_nom = np.c_[X[:, 1], np.sin(X[:, 0]) * 9.8 - 0.2 * X[:, 1] + U[:, 0]]
    model = identify_ts("toy", rb, X, U, f_nom - [0, 0.05], f_nom + [0, 0.05], rows={0: [0, 1, 0]})
    assert model.n_rules == 3 and model.norm_bounded is not None
    assert np.allclose(model.A[:, 0], [[0, 1]] * 3)
    dA = np.array(model.meta["identification"]["delta_A"])
    dB = np.array(model.meta["identification"]["delta_B"])
    dA2, dB2 = model.norm_bounded.delta_matrices([1.0] * model.norm_bounded.n_terms)
    assert np.allclose(dA2, dA, atol=1e-12) and np.allclose(dB2, dB, atol=1e-12)
    with pytest.raises(ValueError, match="method"):
        identify_ts("toy", rb, X, U, f_nom, f_nom, method="svd")


def test_degenerate_premises_and_bad_values():
    v = np.linspace(0, 0.4, 11)[:, None]
    mu = _rb(3).memberships(v)      # the set at -1 never fires on [0, 0.4]
    with pytest.raises(ValueError, match="rule 1 fires on none"):
        identify_interval(v, v[:, 0], v[:, 0], mu)
    with pytest.raises(ValueError, match="g_lo > g_hi"):
        identify_interval(v, v[:, 0] + 1, v[:, 0], np.ones((11, 1)))
    with pytest.raises(ValueError, match="not finite"):
        identify_interval(v, np.full(11, np.nan), v[:, 0], np.ones((11, 1)))
    with pytest.raises(ValueError, match=">= 2"):
        uniform_triangular(-1, 1, 1)
    with pytest.raises(ValueError, match="lo < hi"):
        uniform_triangular(1, 1, 3)


def test_uniform_partition_of_fig_2_1():
    sets = uniform_triangular(-1, 1, 8)
    centres = [s.center for s in sets.values()]
    assert np.allclose(centres, np.linspace(-1, 1, 8))
    v = np.linspace(-1, 1, 57)[:, None]
    mu = RuleBase((uniform_premise("v", 0, -1, 1, 8),)).memberships(v)
    assert np.allclose(mu.sum(axis=1), 1) and np.all((mu > 0).sum(axis=1) <= 2)


def test_tsmodel_linear_one_rule(tmp_path):
    A = np.array([[0.0, 1.0], [3.0, -0.5]])
    B = np.array([0.0, 2.0])
    m = TSModel.linear(A, B, name="lin", x_eq=[0.1, 0.0], u_eq=[0.2], state_names=("q", "qd"))
    assert m.n_rules == 1 and m.B.shape == (1, 2, 1)
    assert np.allclose(m.memberships(np.array([[5.0, -3.0], [0.0, 0.0]])), 1.0)
    back = TSModel.load(m.save(tmp_path / "lin.json"))
    assert np.array_equal(back.x_eq, m.x_eq) and np.array_equal(back.u_eq, m.u_eq) and back.name == "lin"
    # a model without an operating point writes no such key (old files and fingerprints unchanged)
    plain = TSModel.linear(A, B)
    assert "operating_point" not in plain.to_dict() and plain.x_eq is None
    with pytest.raises(ValueError, match="both x_eq and u_eq"):
        TSModel.linear(A, B, x_eq=[0, 0])
    with pytest.raises(ValueError, match="operating point"):
        TSModel.linear(A, B, x_eq=[0, 0, 0], u_eq=[0])


def test_pdc_policy_acts_on_deviations():
    from tsfuzzy.controllers.pdc import PDCPolicy
    m = TSModel.linear([[0.0, 1.0], [2.0, 0.0]], [0.0, 1.0], x_eq=[0.1, 0.0], u_eq=[0.3])
    K = np.array([[[-5.0, -2.0]]])
    p = PDCPolicy(m.rule_base, "regulation", K=K, x_eq=m.x_eq, u_eq=m.u_eq)
    assert p(np.array([0.1, 0.0])) == pytest.approx([0.3])
    assert p(np.array([0.2, 1.0])) == pytest.approx([0.3 - 5 * 0.1 - 2 * 1.0])
    with pytest.raises(ValueError, match="both"):
        PDCPolicy(m.rule_base, "regulation", K=K, x_eq=m.x_eq)


def test_skrjanc_method_in_identify_ts_contains_its_lower_upper_pair():
    """method="skrjanc": the baseline's lower/upper models as an interval model that contains
    them (and so every sample), with the l1 condition count 6N."""
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, size=(200, 1))
    U = rng.uniform(-1, 1, size=(200, 1))
    rb = RuleBase((uniform_premise("x1", 0, -1, 1, 3),))
    f = np.sin(2 * X) + 0.5 * U
    lo, hi = f - 0.1 * np.abs(X), f + 0.1 * np.abs(X)
    model = identify_ts("sk", rb, X, U, lo, hi, method="skrjanc", affine=True, auto_linear=False)
    assert model.meta["identification"]["n_constraints"] == 6 * 200
    from tsfuzzy.models.identify.mujoco import validate_coverage
    assert validate_coverage(model, X, U, lo, hi)["coverage"] == 1.0
