"""The identified library models (cartpole4_5rule, tora_si_3rule): their stored bands contain what
MuJoCo computes on fresh samples of the domain at the corners of the seed's mass ranges, and its
x2' row is the Table 2.1 model's within Table 2.1's own bands."""
from __future__ import annotations

import math

import numpy as np

from tsfuzzy.models.identify import MujocoSystem
from tsfuzzy.models.identify.mujoco import sample_domain, validate_coverage
from tsfuzzy.models.library import cartpole4_5rule, cartpole_5rule
from tsfuzzy.models.plants.cartpole import mjcf

STATE = ["q:hinge", "v:hinge", "q:slider", "v:slider"]


def test_stored_bands_cover_fresh_mujoco_samples_over_the_mass_ranges():
    m = cartpole4_5rule()
    sys_ = MujocoSystem(mjcf(), STATE, ["force"])
    box = np.array(m.domain.state)
    X, U = sample_domain(box, np.array(m.domain.input), 3000, seed=12345)   # not the identification's seed
    lo, hi = sys_.xdot_bounds(X, U, {"pole": (2.0, 3.0), "cart": (8.0, 10.0)}, 2)
    cov = validate_coverage(m, X, U, lo, hi)
    assert cov["coverage"] == 1.0, cov
    # the bands matter: without them (nominal model only) most samples are outside
    cov0 = validate_coverage(m.with_(norm_bounded=None), X, U, lo, hi)
    assert cov0["coverage"] < 0.2


def test_pole_row_agrees_with_table_2_1_and_the_cart_row_with_the_equations():
    m4, m2 = cartpole4_5rule(), cartpole_5rule()
    d2 = np.abs(m2.norm_bounded.M[0][:, 1, 0] * m2.norm_bounded.N1[0][:, 0, 0])   # delta a_i21 of Table 2.1
    assert np.all(np.abs(m4.A[:, 1, 0] - m2.A[:, 1, 0]) <= np.maximum(d2, 0.8))
    np.testing.assert_allclose(m4.B[:, 1, 0], m2.B[:, 1, 0], rtol=0.02)
    # s'' = a (4l/3) / den(x1) u at the rule centres, nominal masses (eq. 2.47's first Lagrange equation)
    a, mm, l = 1 / 11.5, 2.5, 0.5
    c = np.array([0, math.pi / 12, math.pi / 6, math.pi / 4, math.pi / 3])
    b4 = a * (4 * l / 3) / (4 * l / 3 - a * mm * l * np.cos(c) ** 2)
    np.testing.assert_allclose(m4.B[:, 3, 0], b4, rtol=0.03)


def test_tora_si_model_bands_cover_fresh_mujoco_samples_over_its_mass_range():
    from tsfuzzy.models.library import tora_si_3rule
    from tsfuzzy.models.plants.tora import mjcf as tora_mjcf

    m = tora_si_3rule()
    sys_ = MujocoSystem(tora_mjcf(), ["q:slider", "v:slider", "q:rotor", "v:rotor"], ["torque"])
    X, U = sample_domain(np.array(m.domain.state), np.array(m.domain.input), 3000, seed=4242)
    lo, hi = sys_.xdot_bounds(X, U, {"cart": (0.54, 0.66), "proof_mass": (0.19, 0.21)}, 2)
    assert validate_coverage(m, X, U, lo, hi)["coverage"] == 1.0
    assert validate_coverage(m.with_(norm_bounded=None), X, U, lo, hi)["coverage"] < 0.2
    # the cart row's input gain is -eps cos(x3) / (1 - eps^2 cos^2 x3) at the rule centres (eq. 2.52)
    c = np.array([0.0, np.pi / 6, np.pi / 3])
    np.testing.assert_allclose(m.B[:, 1, 0], -0.1 * np.cos(c) / (1 - 0.01 * np.cos(c) ** 2), rtol=0.08)
