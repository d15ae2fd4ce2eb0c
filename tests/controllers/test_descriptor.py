"""Descriptor T-S models (models/descriptor.py) and Thm 5.1/5.2 (controllers/lmi/descriptor.py)."""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.descriptor import check_descriptor_lmis, descriptor_control, descriptor_hinf_tracking
from tsfuzzy.models.descriptor import DescriptorModel, descriptor_1dof, simulate
from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight

AR = np.array([[0.0, 1.0], [-2.0, -3.0]])
DR = np.array([[0.0], [1.0]])


def test_descriptor_model_is_the_nonlinear_system_5_23():
    m = descriptor_1dof()
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform([-3, -4], [3, 4])
        u, w = rng.normal(), rng.normal()
        exact = [x[1], (-x[1] ** 3 - x[0] + 10 * u + 0.1 * w) / (1 + 0.2 * np.cos(x[0]))]
        np.testing.assert_allclose(m.rhs(x, [u], [w]), exact, rtol=1e-12, atol=1e-12)
    assert m.check_regular() == pytest.approx(0.8, rel=1e-9)     # min of 1 + a cos x1 over the domain


def test_descriptor_file_round_trip(tmp_path):
    m = descriptor_1dof()
    m2 = DescriptorModel.load(m.save(tmp_path / "d.json"))
    np.testing.assert_array_equal(m2.E, m.E)
    x = np.array([0.4, -1.1])
    np.testing.assert_array_equal(m2.rhs(x, [0.3], [0.2]), m.rhs(x, [0.3], [0.2]))
    (tmp_path / "bad.json").write_text('{"format": "tsfuzzy-model/1"}')
    with pytest.raises(ValueError, match="not a descriptor model"):
        DescriptorModel.load(tmp_path / "bad.json")


def test_singular_E_on_the_domain_is_an_error():
    p = descriptor_1dof().plant
    erb = RuleBase((Premise("c", 0, {"e1": SectorWeight(-1.0, 1.0), "e2": SectorWeight(-1.0, 1.0, complement=True)},
                            transform="cos"),), rules=({"c": "e1"}, {"c": "e2"}))
    # E(x) = diag(1, cos x1): singular at x1 = pi/2, inside the domain [-pi, pi]
    m = DescriptorModel(p, np.array([np.diag([1.0, 1.0]), np.diag([1.0, -1.0])]), erb)
    with pytest.raises(ValueError, match=r"E\(x\) is singular on the domain"):
        m.check_regular(n_grid=5)
    with pytest.raises(ValueError, match="singular at x"):
        m.rhs([np.pi / 2, 0.0], [0.0])
    with pytest.raises(ValueError, match="E must have shape"):
        DescriptorModel(p, np.zeros((3, 2, 2)), erb)
    with pytest.raises(ValueError, match="a must be below 1"):
        descriptor_1dof(a=1.0)


@pytest.fixture(scope="module")
def thm52():
    """Theorem 5.2 on (5.23)/(5.24), Q = 0.1 I, rho^2 = 0.01: solved once for the tests that use it,
    on the CVXOPT route (a feasibility problem: the measured tracking below is that of its solution,
    tests/conftest.py ``recorded_route``)."""
    from tsfuzzy.controllers.lmi.core import solve_options
    m = descriptor_1dof()
    with solve_options(solver="CVXOPT"):
        return m, descriptor_hinf_tracking(m, AR, 0.1 * np.eye(2), Dr=DR, rho2=0.01)


def test_thm_5_2_design_verified_and_independently_rechecked(thm52):
    m, d = thm52
    assert d.verified and d.theorem.startswith("Theorem 5.2")
    c = check_descriptor_lmis(m, AR, 0.1, DR, 0.01, d.X, d.K1, d.K2)
    assert c["max_condition"] < 0 and c["min_eig_S"] > 0
    # the same gains and X fail a far smaller level (1e-9): the check can fail
    assert check_descriptor_lmis(m, AR, 0.1, DR, 1e-9, d.X, d.K1, d.K2)["max_condition"] > 0


def test_thm_5_1_general_B_equals_5_2_feasibility_on_common_B():
    m = descriptor_1dof()
    d = descriptor_hinf_tracking(m, AR, 0.1 * np.eye(2), Dr=DR, rho2=0.01, common_B=False)
    assert d.verified and d.theorem.startswith("Theorem 5.1")
    assert d.K1.shape == (2, 2, 1, 2)


def test_descriptor_closed_loop_tracks_short_horizon(thm52):
    m, d = thm52
    res = simulate(m, descriptor_control(d), [0.5, 0.0], 8.0, 4e-3, w=lambda t: [np.sin(5 * t)],
                   reference=(AR, DR, lambda t: [2 * np.sin(t / 2)], [0.0, 0.0]))
    e = res["x"] - res["x_r"]
    late = res["t"] > 4.0
    assert np.abs(e[late]).max() < 0.02       # measured 0.007 over 10-50 s at 2 ms (scripts/thesis_ch5.py)
