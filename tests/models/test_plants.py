"""Plants: MJCF loads and steps, MuJoCo agrees with the seeds' analytic equations.

The agreement tests evaluate MuJoCo's accelerations (mj_forward) and the analytic equations
at 200 random states and inputs inside each operating domain, with nominal and perturbed
masses, and require 1e-6 relative agreement (norm of the difference over the norm of the
analytic state derivative).  Measured worst cases (nominal / perturbed masses): cart-pole
1.5e-15 / 1.2e-15, two-link 2.6e-9 / 2.5e-9 (the 1e-9 kg m^2 per kg point-mass inertia), TORA
2.0e-10 / 1.2e-10, flexible joint 2.8e-15 / 4.7e-15.
"""


import math
from pathlib import Path

import mujoco
import numpy as np
import pytest

from tsfuzzy.models.plants import (
    MUJOCO_PLANTS,
    Buck,
    CartPole,
    Lee4,
    Tora,
    ToraParams,
    TwoLink,
)
from tsfuzzy.models.plants import buck as buck_mod
from tsfuzzy.models.plants import cartpole as cp_mod
from tsfuzzy.models.plants import flexjoint as fj_mod
from tsfuzzy.models.plants import lee4 as lee4_mod
from tsfuzzy.models.plants import tora as tora_mod
from tsfuzzy.models.plants import two_link as tl_mod
from tsfuzzy.models.plants.common import MJCF_DIR

N_SAMPLES = 200
RTOL = 1e-6


def sample_state(plant, rng):
    """A random full state inside the plant's operating domain (finite boxes where unbounded)."""
    box = {
        "cartpole": [(-math.pi / 3, math.pi / 3), (-4, 4), (-2, 2), (-3, 3)],
        "two_link": [(-math.pi / 2, math.pi / 2), (-5, 5), (-math.pi / 2, math.pi / 2), (-5, 5)],
        "tora": [(-1.5, 1.5), (-2, 2), (-math.pi, math.pi), (-3, 3)],
        "flexjoint": [(-math.pi, math.pi), (-5, 5), (-2, 2), (-5, 5)],
    }[plant.name]
    return np.array([rng.uniform(lo, hi) for lo, hi in box])


def mujoco_state_derivative(plant, model, data, x, u):
    """Seed-convention xdot from MuJoCo's mj_forward at full state x and input u."""
    data.qpos[:], data.qvel[:] = plant.mujoco_from_state(x)
    data.ctrl[:] = u
    mujoco.mj_forward(model, data)
    return plant.state_derivative_from_mujoco(data.qvel, data.qacc)


def worst_relative_error(plant, model, rng, n=N_SAMPLES):
    data = mujoco.MjData(model)
    worst = 0.0
    for _ in range(n):
        x = sample_state(plant, rng)
        u = rng.uniform(plant.u_low, plant.u_high)
        xd = mujoco_state_derivative(plant, model, data, x, u)
        an = plant.dynamics(x[: plant.n_x], u)
        worst = max(worst, np.linalg.norm(xd[: plant.n_x] - an) / np.linalg.norm(an))
    return worst


def rescaled_model(plant, masses):
    """The nominal model with body masses rescaled in place (inertia along), as the envs do."""
    model = plant.load_model()
    for body, value in masses.items():
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, body)
        s = value / model.body_mass[i]
        model.body_mass[i] = value
        model.body_inertia[i] *= s
    return model


PERTURBED = {
    "cartpole": {"cart": 8.0, "pole": 3.0},
    "two_link": {"link1": 1.05, "link2": 0.95},
    "tora": {"cart": 0.7, "rotor": 0.25, "proof_mass": 0.15},
    "flexjoint": {"rotor": 1.2, "pendulum": 0.9},
}


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_committed_mjcf_matches_generator(cls):
    path = Path(MJCF_DIR) / f"{cls.name}.xml"
    assert path.read_text() == cls().mjcf(), "regenerate with models.plants.regenerate_mjcf()"


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_input_map_is_mujocos_actuator_moment(cls):
    plant = cls()
    model = plant.load_model()
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = plant.mujoco_from_state(np.full(plant.n_x, 0.3))
    for k in range(plant.n_u):
        data.ctrl[:] = 0.0
        data.ctrl[k] = 1.0
        mujoco.mj_forward(model, data)
        np.testing.assert_allclose(data.qfrc_actuator, plant.input_map[:, k], atol=1e-14)


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_mujoco_accelerations_match_seed_equations(cls):
    rng = np.random.default_rng(1)
    plant = cls()
    assert worst_relative_error(plant, plant.load_model(), rng) < RTOL


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_mujoco_matches_analytic_with_perturbed_masses(cls):
    """Masses rescaled in place (inertia along) agree with the analytic params of those masses."""
    rng = np.random.default_rng(2)
    nominal = cls()
    masses = PERTURBED[cls.name]
    perturbed = nominal.with_masses(masses)
    assert perturbed.masses() == pytest.approx({**nominal.masses(), **masses})
    assert worst_relative_error(perturbed, rescaled_model(nominal, masses), rng, n=N_SAMPLES) < RTOL
    # ... and equal the model compiled from the perturbed parameters
    m1, m2 = rescaled_model(nominal, masses), perturbed.load_model()
    np.testing.assert_allclose(m1.body_mass, m2.body_mass, rtol=1e-15)
    np.testing.assert_allclose(m1.body_inertia, m2.body_inertia, rtol=1e-14)


def test_cartpole_eq_4_81_gain_and_cart_acceleration():
    rng = np.random.default_rng(3)
    plant = CartPole(m=2.0, M=8.0, eta=1000.0)
    model = plant.load_model()
    data = mujoco.MjData(model)
    assert worst_relative_error(plant, model, rng) < RTOL
    for _ in range(50):
        x = sample_state(plant, rng)
        u = rng.uniform(-1.0, 1.0, 1)
        xd = mujoco_state_derivative(plant, model, data, x, u)
        assert xd[3] == pytest.approx(plant.cart_acceleration(x[:2], u), rel=1e-9, abs=1e-9)


def test_cartpole_sign_convention():
    """Positive force pushes the cart to +x and swings the upright pole back (-a cos(x1) u)."""
    plant = CartPole()
    model = plant.load_model()
    xd = mujoco_state_derivative(plant, model, mujoco.MjData(model), np.zeros(4), [100.0])
    assert xd[3] > 0 and xd[1] < 0
    assert xd[1] == pytest.approx(cp_mod.dynamics([0, 0], 100.0)[1], rel=1e-12)
    # gravity: tilted towards +x falls further towards +x
    xd = mujoco_state_derivative(plant, model, mujoco.MjData(model), np.array([0.1, 0, 0, 0]), [0.0])
    assert xd[1] > 0


def test_two_link_mass_matrix_is_seed_M():
    """MuJoCo's M in joint coordinates is T^T M(q) T with M(q) of eq. (3.52)."""
    rng = np.random.default_rng(4)
    plant = TwoLink()
    model = plant.load_model()
    data = mujoco.MjData(model)
    Ti = np.linalg.inv(tl_mod.T)
    M = np.zeros((2, 2))
    worst = 0.0
    for _ in range(N_SAMPLES):
        x = sample_state(plant, rng)
        data.qpos[:], data.qvel[:] = plant.mujoco_from_state(x)
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, M)
        M_abs = Ti.T @ M @ Ti
        seed = tl_mod.mass_matrix(x[[0, 2]])
        worst = max(worst, np.abs(M_abs - seed).max() / np.abs(seed).max())
    assert worst < 1e-8  # the point masses' 1e-9 kg m^2 inertia is the whole difference


def test_two_link_printed_equations_disagree_with_mujoco_as_derived():
    """Eq. (3.52)'s printed C and G2 are not the physics of its M(q).

    The disagreement is exactly ``M(q) (qdd_true - qdd_printed) = [0, 2 k s12 q1'^2 + 2 m2 g l2 s2]``
    with k = m2 l1 l2, s12 = sin(q1 - q2) (thesis) and ``[0, 2 k s12 q1'^2]`` (seed 003 eq. 2).
    """
    rng = np.random.default_rng(5)
    plant = TwoLink()
    p = plant.params
    model = plant.load_model()
    data = mujoco.MjData(model)
    rel = []
    for _ in range(N_SAMPLES):
        x = sample_state(plant, rng)
        u = rng.uniform(plant.u_low, plant.u_high)
        xd = mujoco_state_derivative(plant, model, data, x, u)
        M = tl_mod.mass_matrix(x[[0, 2]], p)
        k, s12 = p.m2 * p.l1 * p.l2, math.sin(x[0] - x[2])
        for source, g_term in (("thesis", 2 * p.m2 * p.g * p.l2 * math.sin(x[2])), ("seed003", 0.0)):
            pr = tl_mod.dynamics_printed(x, u, p, source)
            gap = M @ (xd[[1, 3]] - pr[[1, 3]])
            expected = np.array([0.0, 2 * k * s12 * x[1] ** 2 + g_term])
            np.testing.assert_allclose(gap, expected, atol=1e-7 * (1 + np.abs(expected).max()))
        rel.append(np.linalg.norm(xd - tl_mod.dynamics_printed(x, u, p)) / np.linalg.norm(xd))
    # the measured disagreement of the printed thesis form is O(1), not a rounding effect
    assert np.median(rel) > 0.3


def test_two_link_printed_C_breaks_skew_symmetry():
    """Mdot - 2C is skew-symmetric for the Lagrangian C, not for the printed one."""
    p = tl_mod.TwoLinkParams()
    q1, q2, w1, w2 = 0.4, -0.3, 1.1, -0.7
    k, s12 = p.m2 * p.l1 * p.l2, math.sin(q1 - q2)
    mdot12 = -k * s12 * (w1 - w2)
    Mdot = np.array([[0.0, mdot12], [mdot12, 0.0]])
    C_lagrange = k * s12 * np.array([[0.0, w2], [-w1, 0.0]])
    C_printed = k * (math.cos(q1) * math.sin(q2) - math.sin(q1) * math.cos(q2)) * np.array([[0.0, -w2], [-w1, 0.0]])
    for C, skew in ((C_lagrange, True), (C_printed, False)):
        N = Mdot - 2 * C
        assert np.allclose(N, -N.T) is skew
    # and C_lagrange q' is the velocity term of dynamics(): M qdd = tau - C q' - G
    x = np.array([q1, w1, q2, w2])
    M = tl_mod.mass_matrix([q1, q2], p)
    G = np.array([-(p.m1 + p.m2) * p.g * p.l1 * math.sin(q1), -p.m2 * p.g * p.l2 * math.sin(q2)])
    qdd = np.linalg.solve(M, -C_lagrange @ [w1, w2] - G)
    np.testing.assert_allclose(tl_mod.dynamics(x, [0, 0], p)[[1, 3]], qdd, rtol=1e-12)


def test_tora_parameters_give_eps_and_unit_scales():
    p = ToraParams()
    assert p.eps == pytest.approx(0.1, abs=1e-15)
    assert (p.omega, p.length_scale, p.torque_scale) == pytest.approx((1.0, 1.0, 1.0), abs=1e-15)
    # at unit scales the SI derivative is eq. (2.52) itself
    x = np.array([0.3, -0.2, 1.1, 0.7])
    np.testing.assert_allclose(tora_mod.dynamics_si(x, 0.4, p), tora_mod.dynamics(x, 0.4, 0.1), rtol=1e-14)


def test_tora_other_scales_agree_with_mujoco():
    """A Bupp-like TORA (eps = 0.2, omega = 11.3 1/s): the scaling algebra against MuJoCo."""
    plant = Tora(ToraParams(m_cart=1.2648, m_rotor=0.096, I=0.0002175, m=0.096, e=0.0592, k=186.3))
    assert plant.eps == pytest.approx(0.2, abs=1e-3)
    assert worst_relative_error(plant, plant.load_model(), np.random.default_rng(6)) < RTOL


def test_tora_transformed_system_is_eq_2_54():
    """From MuJoCo's accelerations: z2' = -z1 + eps sin y1 and y2' = v of eq. (2.53)."""
    rng = np.random.default_rng(7)
    plant = Tora()
    eps = plant.eps
    model = plant.load_model()
    data = mujoco.MjData(model)
    for _ in range(50):
        x = sample_state(plant, rng)
        u = rng.uniform(-5, 5, 1)
        xd = mujoco_state_derivative(plant, model, data, x, u)
        z = tora_mod.transform(x, eps)
        # d/dt z2 = x2' + eps x4' cos x3 - eps x4^2 sin x3
        z2dot = xd[1] + eps * xd[3] * math.cos(x[2]) - eps * x[3] ** 2 * math.sin(x[2])
        assert z2dot == pytest.approx(-z[0] + eps * math.sin(z[2]), rel=1e-8, abs=1e-9)
        v = tora_mod.v_from_torque(x, u[0], eps)
        assert xd[3] == pytest.approx(v, rel=1e-8, abs=1e-9)
        assert tora_mod.torque_from_v(x, v, eps) == pytest.approx(u[0], rel=1e-12, abs=1e-12)
        np.testing.assert_allclose(tora_mod.untransform(z, eps), x, atol=1e-14)


def test_flexjoint_recovered_parameters_reproduce_surviving_digits():
    """Seed 001's A1, A2, B with digits 0/1 lost: 7.35, .5, 2.25, 73.5, 35, 52.5 survive."""
    A1, A2, B = fj_mod.ts_matrices()
    assert A1[1].tolist() == pytest.approx([7.35, 0, -1.5, -2.25], abs=1e-12)
    assert A1[2].tolist() == pytest.approx([0, 0, 0, 10], abs=1e-12)
    assert A1[3].tolist() == pytest.approx([73.5, 0, -35, -52.5], abs=1e-12)
    assert A2[1].tolist() == pytest.approx([0, 0, -1.5, -2.25], abs=1e-12)
    assert A2[3].tolist() == pytest.approx([0, 0, -35, -52.5], abs=1e-12)
    assert B.ravel().tolist() == pytest.approx([0, 0, 0, -10], abs=1e-12)
    # the two-rule model with mu1 = sin(x1)/x1 is exact
    rng = np.random.default_rng(8)
    for _ in range(20):
        x = rng.uniform(-3, 3, 4)
        u = rng.uniform(-5, 5)
        mu1 = math.sin(x[0]) / x[0]
        xd = (mu1 * A1 + (1 - mu1) * A2) @ x + B.ravel() * u
        np.testing.assert_allclose(xd, fj_mod.dynamics(x, u), rtol=1e-12, atol=1e-12)


def test_lee4_equations():
    p = lee4_mod.Lee4Params()
    t = 1.3
    d1, d2 = math.sin(t / 2) / math.sqrt(8), math.cos(t / 2) / 2
    assert lee4_mod.uncertainties(t, p) == pytest.approx((d1, d2), rel=1e-15)
    x = np.array([0.2, -0.1, 0.3, 0.05])
    u = 0.7
    expected = [
        x[1] + (1 + d2) * math.sin(x[2]) + ((1 + d1) * x[0] ** 2 + 1) * u,
        (1 + 0.5 * d1) * x[0] + (2 + d1) * x[1] + 0.75 * d1 * x[2],
        (1 + d1) * x[0] ** 2 * x[1] + x[0],
        (1 + d2) * math.sin(x[2]),
    ]
    np.testing.assert_allclose(Lee4().dynamics(x, u, t), expected, rtol=1e-14)
    assert Lee4().domain[2].tolist() == [-0.6, 0.6]  # b bounds x3 (see module docstring)


def test_buck_matches_thesis_fuzzy_model_numbers():
    """Eq. (2.50) reproduces A = 1e3 [[0, -10.14], [4.938, -0.823]], B2 = 312.64e3, B1 = 301.68e3."""
    p = buck_mod.BuckParams()
    f = lambda x, u: buck_mod.dynamics(x, u, p)  # noqa: E731
    A = np.column_stack([f([1, 0], 0) - f([0, 0], 0), f([0, 1], 0) - f([0, 0], 0)])
    np.testing.assert_allclose(A / 1e3, [[0, -10.14], [4.938, -0.823]], atol=6e-3)
    assert (f([0, 0], 1) - f([0, 0], 0))[0] / 1e3 == pytest.approx(312.64, abs=0.01)
    assert (f([4, 0], 1) - f([4, 0], 0))[0] / 1e3 == pytest.approx(301.68, abs=0.01)
    assert Buck().u_low.tolist() == [0.0] and Buck().u_high.tolist() == [1.0]


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_bad_plant_input_raises(cls):
    plant = cls()
    body = plant.mass_bodies[0]
    with pytest.raises(ValueError, match="-1"):
        plant.with_masses({body: -1.0})
    with pytest.raises(ValueError, match="nobody"):
        plant.with_masses({"nobody": 1.0})
    with pytest.raises(ValueError, match=r"\(3,\)"):
        plant.mujoco_from_state(np.zeros(3))
