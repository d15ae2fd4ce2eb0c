"""T-S models of MJCF files by sampling MuJoCo (models.identify.mujoco): equilibrium, linearization
against independent finite differences and closed forms, the project's cart-pole MJCF against
thesis Table 2.1, the two-link MJCF against the Sec. 3.5.1 9-rule model, coverage of the
norm-bounded form on fresh samples, and bad input."""
from __future__ import annotations

import math
import os
import re

import mujoco
import numpy as np
import pytest

from tsfuzzy.models.identify import identify_mujoco, linearize
from tsfuzzy.models.identify.mujoco import MujocoSystem, find_equilibrium, validate_coverage
from tsfuzzy.models.plants.cartpole import CartPoleParams
from tsfuzzy.models.plants.cartpole import mjcf as cartpole_mjcf
from tsfuzzy.models.plants.two_link import TwoLinkParams
from tsfuzzy.models.plants.two_link import mjcf as two_link_mjcf
from tsfuzzy.models.printed.thesis_2_models import TABLE_2_1  # a21, a22, b21, delta a21, delta a22, delta b21

PI = math.pi
gymnasium = pytest.importorskip("gymnasium")
PENDULUM_XML = os.path.join(os.path.dirname(gymnasium.__file__), "envs/mujoco/assets/inverted_pendulum.xml")
PEND_STATE = ["q:slider", "q:hinge", "v:slider", "v:hinge"]


def _xdot_raw(m, d, q, v, ctrl):
    """Independent x' = [qvel; qacc] of a MuJoCo model (all dofs), for the finite differences."""
    d.qpos[:] = q
    d.qvel[:] = v
    d.ctrl[:] = ctrl
    mujoco.mj_forward(m, d)
    return np.concatenate([d.qvel, d.qacc])


def test_equilibrium_found_not_assumed():
    """gymnasium's pole geom runs from (0, 0, 0) to (0.001, 0, 0.6): its centre of mass is at
    x = 0.0005, z = 0.3, so the upright equilibrium is hinge = -atan(0.0005/0.3) = -1.6667 mrad,
    not 0 (the 1.7 mrad of issue 8).  The search finds it with u = 0 and x' = 0."""
    system = MujocoSystem(PENDULUM_XML, PEND_STATE, ["slide"])
    x_eq, u_eq = find_equilibrium(system)
    assert x_eq[1] == pytest.approx(-math.atan(0.0005 / 0.3), abs=1e-9)
    assert abs(x_eq[0]) < 1e-12 and np.all(x_eq[2:] == 0) and abs(u_eq[0]) < 1e-9
    assert np.abs(system.xdot(x_eq[None], u_eq[None])).max() < 1e-9


def test_linearize_against_independent_finite_differences():
    lin = linearize(PENDULUM_XML, PEND_STATE, ["slide"])
    assert lin.n_rules == 1 and lin.rule_base.premises == ()
    m = mujoco.MjModel.from_xml_path(PENDULUM_XML)
    d = mujoco.MjData(m)
    q0, v0, u0 = lin.x_eq[:2], lin.x_eq[2:], lin.u_eq
    A = np.zeros((4, 4))
    B = np.zeros((4, 1))
    h = 1e-5
    for k in range(4):
        e = np.zeros(4)
        e[k] = h
        fp = _xdot_raw(m, d, q0 + e[:2], v0 + e[2:], u0)
        fm = _xdot_raw(m, d, q0 - e[:2], v0 - e[2:], u0)
        A[:, k] = (fp - fm) / (2 * h)
    B[:, 0] = (_xdot_raw(m, d, q0, v0, u0 + h) - _xdot_raw(m, d, q0, v0, u0 - h)) / (2 * h)
    assert np.allclose(lin.A[0], A, rtol=1e-5, atol=1e-6)
    assert np.allclose(lin.B[0], B, rtol=1e-5, atol=1e-6)
    # gear respected: u = 1 is gear = 100 N on the slider, so [q''] = M(q)^-1 [100, 0] (mj_fullM)
    d.qpos[:] = q0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)          # MuJoCo 4 API: (m, d, dst); d.qM is gone
    assert m.actuator_gear[0, 0] == 100.0
    assert np.allclose(lin.B[0, 2:, 0], np.linalg.solve(M, [100.0, 0.0]), rtol=1e-6)


def test_linearize_cartpole_mjcf_matches_eq_2_47():
    """The project's cart-pole MJCF about the upright: eq. (2.47) gives
    a21 = g/(4l/3 - a m l), b21 = -a/(4l/3 - a m l) with a = 1/(m + M) (closed form)."""
    p = CartPoleParams()
    lin = linearize(cartpole_mjcf(p), ["q:hinge", "v:hinge"], ["force"])
    a = 1 / (p.m + p.M)
    den = 4 * p.l / 3 - a * p.m * p.l
    assert np.allclose(lin.A[0], [[0, 1], [p.g / den, 0]], rtol=1e-6, atol=1e-8)
    assert np.allclose(lin.B[0], [[0], [-a / den]], rtol=1e-6, atol=1e-10)
    assert np.allclose(lin.x_eq, 0, atol=1e-12) and np.allclose(lin.u_eq, 0, atol=1e-12)



def test_cartpole_mjcf_identified_against_table_2_1():
    """Thesis Sec. 2.5.1 from the project's MJCF instead of eq. (2.48): the same grid (31 x 5 x 5),
    the same premises (triangles on |x1| at 0 .. pi/3) and the masses m in [2, 3], M in [8, 10]
    as interval parameters (MuJoCo evaluated at the mass bounds; on the thesis's grid these
    corner values agree with the branch and bound of eq. 2.48 to 1e-6 rad/s^2).  Same
    tolerances as the equation-based reproduction (tests/seeds/test_thesis_ch2_identification.py)."""
    model = identify_mujoco(
        cartpole_mjcf(CartPoleParams()), state=["q:hinge", "v:hinge"], inputs=["force"],
        domain=[[-PI / 3, PI / 3], [-4, 4]], input_domain=[[-1000, 1000]],
        premises=[("q:hinge", [0, PI / 12, PI / 6, PI / 4, PI / 3], "abs")], sampler="grid", grid=[31, 5, 5],
        mass_ranges={"pole": (2.0, 3.0), "cart": (8.0, 10.0)}, validation_samples=256)
    ident = model.meta["identification"]
    dA, dB = np.array(ident["delta_A"]), np.array(ident["delta_B"])
    T = TABLE_2_1
    print("\nMJCF cart-pole: a21", model.A[:, 1, 0].round(4), "thesis", T[:, 0])
    print("                da21", dA[:, 1, 0].round(4), "thesis", T[:, 3])
    assert np.allclose(model.A[:, 0], [[0, 1]] * 5, atol=1e-9)
    assert np.allclose(model.A[:, 1, 0], T[:, 0], rtol=0.007)
    assert np.allclose(model.A[:, 1, 1], 0, atol=1e-9)
    assert np.allclose(model.B[:, 1, 0], T[:, 2], atol=1.2e-4)
    assert np.allclose(dB[:, 1, 0], T[:, 5], atol=1.2e-4)
    assert np.allclose(dA[1:4, 1, 0], T[1:4, 3], rtol=0.03) and np.allclose(dA[:, 1, 0], T[:, 3], rtol=0.12)
    assert np.allclose(dA[1:4, 1, 1], T[1:4, 4], atol=0.0011) and np.allclose(dA[:, 1, 1], T[:, 4], atol=0.0063)
    assert ident["train_coverage"]["coverage"] == 1.0
    # x1' = x2 is exact and linear: written directly (Remark 2.3); only x2' goes through the LP
    assert ident["linear_rows"] == [0] and ident["n_constraints"] == 3 * 775 + 5 * 3


def test_two_link_mjcf_against_sec_3_5_1():
    """The project's two-link MJCF (relative MuJoCo joints, absolute angles by the state map
    x = [q1, q1', q1 + q_elbow, q1' + q_elbow']) identified with the 9 rules of Sec. 3.5.1
    (triangles on x1, x3 at -pi/2, 0, pi/2), by weighted least squares.  The printed A_i/B_i
    are not a fit of the consistent equations over the domain (Tseng et al.'s model; B_i is
    [0; M^-1] at the rule centres), so we compare predictions: on fresh samples of the domain
    our model's x' error against MuJoCo is well below the printed model's, and our B_i keep the
    printed sign pattern of M(q)^-1."""
    from tsfuzzy.models.library import two_link_9rule
    T = np.array([[1, 0, 0, 0], [0, 0, 1, 0], [1, 1, 0, 0], [0, 0, 1, 1]], float)
    dom = [[-PI / 2, PI / 2], [-1, 1], [-PI / 2, PI / 2], [-1, 1]]
    kw = dict(state=["q:shoulder", "q:elbow", "v:shoulder", "v:elbow"], inputs=["tau1", "tau2"], state_map=T,
              state_names=["x1", "x2", "x3", "x4"], domain=dom, input_domain=[[-25, 25], [-15, 15]])
    model = identify_mujoco(two_link_mjcf(TwoLinkParams()), premises=[("x1", [-PI / 2, 0, PI / 2]),
                                                                      ("x3", [-PI / 2, 0, PI / 2])],
                            samples=2048, method="ls", validation_samples=256, **kw)
    printed = two_link_9rule()
    system = MujocoSystem(two_link_mjcf(TwoLinkParams()), kw["state"], kw["inputs"], state_map=T)
    rng = np.random.default_rng(5)
    X = rng.uniform([d[0] for d in dom], [d[1] for d in dom], size=(500, 4))
    U = rng.uniform([-25, -15], [25, 15], size=(500, 2))
    f = system.xdot(X, U)
    err_ours = np.sqrt(np.mean((model.rhs(X, U) - f)[:, [1, 3]] ** 2))
    err_printed = np.sqrt(np.mean((printed.rhs(X, U) - f)[:, [1, 3]] ** 2))
    print(f"\ntwo-link 9 rules: RMS x' error vs MuJoCo, ours {err_ours:.3f}, printed Sec. 3.5.1 {err_printed:.3f}")
    assert err_ours < 0.5 * err_printed
    # sign pattern of [0; M^-1] at the centres where cos(q1 - q2) = +1 (rules 1, 5, 9)
    for i in (0, 4, 8):
        assert model.B[i, 1, 0] > 0 and model.B[i, 1, 1] < 0 and model.B[i, 3, 0] < 0 and model.B[i, 3, 1] > 0
    assert model.meta["identification"]["train_coverage"]["coverage"] == 1.0


def test_norm_bounded_form_covers_fresh_samples():
    """Identified about the equilibrium with 3 rules on the hinge from 2048 Sobol samples, the
    interval model widened by 100 % (``inflate=1``) contains x' at every one of 2000 fresh
    uniform-random samples (not the Sobol validation set), checked here from the norm-bounded
    matrices M, N1, N2 (eq. 2.35-2.40) with MuJoCo called directly.  (Measured: a 50 % widening
    leaves 1 of the 2000 outside by 1.2e-3 with 2048 training samples and none with 8192.)"""
    dom = [[-0.9, 0.9], [-0.2, 0.2], [-2, 2], [-2, 2]]
    model = identify_mujoco(PENDULUM_XML, state=PEND_STATE, inputs=["slide"], domain=dom, premises=["q:hinge:3"],
                            about_equilibrium=True, samples=2048, inflate=1.0, validation_samples=512)
    val = model.meta["identification"]["validation"]
    assert val["coverage"] == 1.0 and val["n_outside"] == 0
    m = mujoco.MjModel.from_xml_path(PENDULUM_XML)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(11)
    X = rng.uniform([a for a, _ in dom], [b for _, b in dom], size=(2000, 4))
    U = rng.uniform(-3, 3, size=(2000, 1))
    F = np.array([_xdot_raw(m, d, x[:2], x[2:], u) for x, u in zip(X, U)])
    Xd, Ud = X - model.x_eq, U - model.u_eq
    mu = model.memberships(Xd)
    nominal = np.einsum("jr,rik,jk->ji", mu, model.A, Xd) + np.einsum("jr,rik,jk->ji", mu, model.B, Ud)
    nb = model.norm_bounded
    half = np.zeros_like(nominal)
    for M, N1, N2 in zip(nb.M, nb.N1, nb.N2):        # scalar terms: |M Delta N v| <= |M| |N v|
        Nv = np.einsum("rk,jk->jr", N1[:, 0], Xd) + np.einsum("rk,jk->jr", N2[:, 0], Ud)
        half += np.einsum("jr,ri,jr->ji", mu, np.abs(M[:, :, 0]), np.abs(Nv))
    assert np.all(np.abs(F - nominal) <= half + 1e-9)
    # and without the widening some fresh samples do fall outside (the margin is needed)
    bare = identify_mujoco(PENDULUM_XML, state=PEND_STATE, inputs=["slide"], domain=dom, premises=["q:hinge:3"],
                           about_equilibrium=True, samples=2048, validation_samples=64)
    assert validate_coverage(bare, X, U, F, F)["coverage"] < 1.0


def test_ls_nominal_on_a_small_domain_is_the_linearization():
    """One rule on a small box: the least-squares model approaches the Jacobians."""
    lin = linearize(PENDULUM_XML, PEND_STATE, ["slide"])
    h = 1e-4
    dom = [[lin.x_eq[k] - h, lin.x_eq[k] + h] for k in range(4)]
    model = identify_mujoco(PENDULUM_XML, state=PEND_STATE, inputs=["slide"], domain=dom,
                            input_domain=[[-h, h]], method="ls", about_equilibrium=True, samples=256,
                            validation_samples=64)
    assert np.allclose(model.A[0], lin.A[0], rtol=1e-3, atol=1e-4)
    assert np.allclose(model.B[0], lin.B[0], rtol=1e-3, atol=1e-4)


def test_model_file_round_trip_with_operating_point(tmp_path):
    from tsfuzzy.models.ts_model import TSModel
    lin = linearize(PENDULUM_XML, PEND_STATE, ["slide"])
    path = lin.save(tmp_path / "pend.json")
    back = TSModel.load(path)
    assert np.array_equal(back.x_eq, lin.x_eq) and np.array_equal(back.u_eq, lin.u_eq)
    assert np.array_equal(back.A, lin.A)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kwargs, match", [
    (dict(state=["q:slidr"], inputs=["slide"]), "unknown joint 'slidr'"),
    (dict(state=["slider"], inputs=["slide"]), "use 'q:JOINT'"),
    (dict(state=PEND_STATE, inputs=["push"]), "unknown actuator 'push'"),
    (dict(state=PEND_STATE, inputs=["slide"], state_map=np.zeros((4, 4))), "invertible"),
])
def test_bad_system_declarations(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MujocoSystem(PENDULUM_XML, **kwargs)


def test_bad_identification_input():
    dom = [[-0.5, 0.5], [-0.2, 0.2], [-1, 1], [-1, 1]]
    base = dict(state=PEND_STATE, inputs=["slide"], samples=64, validation_samples=16)
    with pytest.raises(ValueError, match=r"joint 'slider' positions \[-2, 2\] outside its range \[-1, 1\]"):
        identify_mujoco(PENDULUM_XML, domain=[[-2, 2]] + dom[1:], **base)
    with pytest.raises(ValueError, match="outside its ctrlrange"):
        identify_mujoco(PENDULUM_XML, domain=dom, input_domain=[[-5, 5]], **base)
    with pytest.raises(ValueError, match="degenerate premise"):
        identify_mujoco(PENDULUM_XML, domain=dom, premises=["q:hinge:1"], **base)
    with pytest.raises(ValueError, match="unknown state 'elbow'"):
        identify_mujoco(PENDULUM_XML, domain=dom, premises=["elbow:3"], **base)
    with pytest.raises(ValueError, match="rule 4 fires on none"):     # a set beyond the sampled domain
        identify_mujoco(PENDULUM_XML, domain=dom, premises=[("q:hinge", [-0.2, 0.0, 0.5, 0.6])], **base)
    with pytest.raises(ValueError, match="unknown body 'payload'"):
        identify_mujoco(PENDULUM_XML, domain=dom, mass_ranges={"payload": (0.8, 1.2)}, **base)
    # homogeneous model in absolute coordinates of a plant whose x' is not 0 at x = 0 (the 1.7 mrad):
    # the grid contains x = 0, u = 0, where the LP (2.17) is infeasible -- the error names eq. 2.31
    with pytest.raises(ValueError, match=r"infeasible.*2\.31"):
        identify_mujoco(PENDULUM_XML, domain=dom, sampler="grid", grid=[3, 3, 3, 3, 3],
                        state=PEND_STATE, inputs=["slide"], validation_samples=16)
    with pytest.raises(ValueError, match="does not exist"):
        identify_mujoco("/nonexistent/robot.xml", domain=dom, **base)


def test_mass_range_payload_widens_bounds():
    """A payload mass range (pole 0.8-1.2 x nominal) enters as an interval parameter: zero
    half-widths without it, positive with it, and the nominal pole mass inside."""
    pole = mujoco.MjModel.from_xml_path(PENDULUM_XML).body("pole").mass[0]
    dom = [[-0.5, 0.5], [-0.2, 0.2], [-1, 1], [-1, 1]]
    kw = dict(state=PEND_STATE, inputs=["slide"], domain=dom, samples=256, validation_samples=64,
              about_equilibrium=True, premises=["q:hinge:2"])
    wide = identify_mujoco(PENDULUM_XML, mass_ranges={"pole": (0.8 * pole, 1.2 * pole)}, **kw)
    narrow = identify_mujoco(PENDULUM_XML, **kw)
    w = np.sum(wide.meta["identification"]["delta_B"])
    n = np.sum(narrow.meta["identification"]["delta_B"])
    assert w > n
    assert wide.meta["identification"]["mass_ranges"] == {"pole": [0.8 * pole, 1.2 * pole]}


def test_activation_states_are_refused():
    xml = """<mujoco><worldbody><body><joint name="j" type="hinge" axis="0 1 0"/>
      <geom type="capsule" fromto="0 0 0 0 0 1" size="0.05"/></body></worldbody>
      <actuator><general name="a" joint="j" dyntype="filter" dynprm="0.1"/></actuator></mujoco>"""
    with pytest.raises(ValueError, match="activation state"):
        MujocoSystem(xml, ["q:j", "v:j"], ["a"])


def test_non_finite_mjcf_attributes_are_named_before_mujoco_computes_with_them(capfd):
    """gear="nan" gave a LAPACK message (or an LP's "g_lo is not finite") after MuJoCo's own
    stderr warning; now the element and attribute are named, from the text (no MuJoCo warning)
    or, for a model MuJoCo already compiled, from its arrays."""
    xml = cartpole_mjcf(CartPoleParams())
    bad = re.sub(r'gear="[^"]*"', 'gear="nan"', xml, count=1)
    assert bad != xml
    with pytest.raises(ValueError, match=r"<motor name='[^']+'> has a non-finite gear='nan'"):
        MujocoSystem(bad, ["q:hinge", "v:hinge"], ["force"])
    assert "NaN" not in capfd.readouterr().err          # refused before MuJoCo's parser warned
    model = mujoco.MjModel.from_xml_string(bad)
    with pytest.raises(ValueError, match=r"MJCF '<MjModel>': actuator '[^']+' has a non-finite gear \[nan, "):
        MujocoSystem(model, ["q:hinge", "v:hinge"], ["force"])
    with pytest.raises(ValueError, match=r"<inertial> of <body name='cart'> has a non-finite mass='inf'"):
        MujocoSystem(re.sub(r'mass="[^"]*"', 'mass="inf"', xml, count=1), ["q:hinge"], ["force"])
