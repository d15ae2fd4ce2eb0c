"""PDC policy of an operating-point design (affine model, thesis Appendix A eq. A.4-A.8)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsfuzzy.controllers.lmi import stabilize
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model


def test_buck_operating_point_policy_holds_x_d_on_the_affine_model():
    """u = sum mu_j K_j (x - x_d) + u_d(mu): the blended affine model (eq. 2.50 as identified) is
    driven from x(0) = 0 to x_d = [2 A, 12 V]; the error decays at the certified rate at least
    (||e(t)|| <= c e^(-alpha t) ||e(0)||, c = sqrt(cond P))."""
    m = get_model("buck_2rule")
    xd = np.array([2.0, 12.0])
    res = stabilize(m, operating_point=xd, robust=False)
    pol = PDCPolicy.from_design(res)
    # at x_d the command is exactly u_d(mu(x_d))
    mu = m.memberships(xd)
    assert pol(xd) == pytest.approx(m.holding_input(xd, mu), rel=1e-12)
    alpha = res.bound["value"]
    P = res.lyapunov["P"]
    c = np.sqrt(np.linalg.cond(P))
    tf = 5.0 / alpha
    sol = solve_ivp(lambda t, x: m.rhs(x, pol(x)), (0.0, tf), [0.0, 0.0], rtol=1e-9, atol=1e-12,
                    dense_output=True)
    assert sol.success
    e0 = np.linalg.norm(xd)
    for t in np.linspace(0.0, tf, 41):
        e = np.linalg.norm(sol.sol(t) - xd)
        assert e <= c * np.exp(-alpha * t) * e0 * (1 + 1e-6) + 1e-9
    assert np.linalg.norm(sol.y[:, -1] - xd) < 1e-2 * e0


def test_operating_point_design_refuses_a_second_feedforward():
    m = get_model("buck_2rule")
    res = stabilize(m, operating_point=[2.0, 12.0], robust=False)
    with pytest.raises(ValueError, match="own feed-forward"):
        PDCPolicy.from_design(res, feedforward=lambda obs: 0.0)
