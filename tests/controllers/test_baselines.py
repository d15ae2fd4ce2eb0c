"""Baselines (controllers.baselines, controllers.evaluation): the LQR baseline's linearization
against the plants' analytic Jacobians, and the mass check of robust designs."""
from __future__ import annotations

import numpy as np

from tsfuzzy.controllers.baselines import lqr_gain
from tsfuzzy.controllers.evaluation import mass_issue
from tsfuzzy.envs.config import make_env


def test_lqr_baseline_linearizes_the_analytic_plants():
    """Two-link at upright: A = [[0,1,0,0],[2g,0,-g,0],[0,0,0,1],[-2g,0,2g,0]], B = [0; M(0)^-1]
    (M(0) = [[2, 1], [1, 1]]).  B equals the 9-rule model's B5; A differs from its A5
    (a21 = 11.13 vs 2g = 19.62): the Tseng et al. local models are not Jacobians."""
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.plants.cartpole import CartPole
    from tsfuzzy.models.plants.two_link import TwoLink

    g = 9.81
    K, lin = lqr_gain(TwoLink(), np.eye(4), np.eye(2))
    A = np.array([[0, 1, 0, 0], [2 * g, 0, -g, 0], [0, 0, 0, 1], [-2 * g, 0, 2 * g, 0]])
    np.testing.assert_allclose(lin["A"], A, atol=1e-6)
    np.testing.assert_allclose(lin["B"], get_model("two_link_9rule").B[4], atol=1e-9)
    assert np.all(np.linalg.eigvals(lin["A"] + lin["B"] @ K).real < 0)
    # cart-pole: x2' = (g x1 - a u) / (4l/3 - a m l) at the origin, a = 1/(m + M)
    K, lin = lqr_gain(CartPole(), np.eye(2), np.eye(1))
    a, m, l = 1 / 11.5, 2.5, 0.5
    den = 4 * l / 3 - a * m * l
    np.testing.assert_allclose(lin["A"], [[0, 1], [9.8 / den, 0]], rtol=1e-7)
    np.testing.assert_allclose(lin["B"], [[0], [-a / den]], rtol=1e-7)


def test_mass_issue_uses_the_model_ranges_for_robust_designs(cartpole_design):
    env = make_env("TSFuzzy/CartPole-v0", {})
    d = cartpole_design
    names = ("cart", "pole")
    u = env.unwrapped
    assert mass_issue(u.plant, u.nominal_values(), d, np.array([[8.0, 2.0], [10.0, 3.0]]), names) == ""
    msg = mass_issue(u.plant, u.nominal_values(), d, np.array([[9.0, 2.5], [9.0, 3.5]]), names)
    assert "pole mass gives m = 3.5, outside the model's range [2, 3]" in msg
    env.close()
