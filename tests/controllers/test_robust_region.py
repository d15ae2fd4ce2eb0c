"""The invariant-ellipsoid option of robust_stabilize / robust_stability_of_gains
(controllers.lmi.ellipsoid) against closed forms.

x' = a x + (b + delta Delta(t)) u, |Delta| <= 1: the S-procedure is lossless for one scalar uncertainty, so
Thm 4.1 with decay rate alpha holds iff (a + alpha) + (b - delta) K < 0, i.e. K < -(a + alpha)/(b - delta).
On E = {x^2 <= Y}: |K x| <= u_max iff K^2 Y <= u_max^2 and |x| <= d iff Y <= d^2, so the largest region
along x0 is s = min(u_max (b - delta)/(a + alpha), d) / |x0|, reached with K = -(a + alpha)/(b - delta)
when the input bound binds."""
import numpy as np
import pytest

from tsfuzzy import TSModel
from tsfuzzy.controllers.lmi import InfeasibleDesign, robust_stabilize
from tsfuzzy.controllers.lmi.robust import robust_stability_of_gains
from tsfuzzy.models.uncertainty import NormBounded


def scalar(a, b, delta):
    nb = NormBounded(M=(np.array([[[delta]]]),), N1=(np.zeros((1, 1, 1)),), N2=(np.ones((1, 1, 1)),))
    return TSModel.linear([[a]], [[b]]).with_(norm_bounded=nb)


@pytest.mark.parametrize("a, b, delta, alpha, umax, x0, d", [
    (1.0, 1.0, 0.5, 0.25, 1.0, 0.5, np.inf),      # input bound binds: s = 0.4 / 0.5
    (-0.5, 2.0, 0.4, 1.0, 0.3, -2.0, np.inf),     # a stable plant pushed to rate 1: s = 0.3 * 1.6 / 0.5 / 2
    (1.0, 1.0, 0.5, 0.25, 1.0, 0.5, 0.3),         # the state bound binds: s = 0.3 / 0.5
])
def test_largest_region_is_the_closed_form(a, b, delta, alpha, umax, x0, d):
    m = scalar(a, b, delta)
    dsg = robust_stabilize(m, decay_rate=alpha, x0=[x0], u_max=[umax], state_bounds=[d], objective="region")
    edge = umax * (b - delta) / (a + alpha)
    s = min(edge, d) / abs(x0)
    assert dsg.verified and dsg.bound["region_scale"] == pytest.approx(s, rel=1e-4)
    assert dsg.bound["x0_certified"] is bool(s >= 1) and "region" in dsg.theorem
    K = float(dsg.gains["K"][0, 0, 0])
    # numpy: every input gain in [b - delta, b + delta] gives rate >= alpha, and the ellipsoid's bounds hold
    Y = 1.0 / float(dsg.lyapunov["P"][0, 0])
    assert (a + alpha) + (b - delta) * K < 0 and (a + alpha) + (b + delta) * K < 0
    assert abs(K) * np.sqrt(Y) <= umax * (1 + 1e-6) and np.sqrt(Y) <= d * (1 + 1e-6)
    assert dsg.bound["u_bound"][0] == pytest.approx(abs(K) * np.sqrt(Y), rel=1e-9)
    assert (dsg.bound["region_scale"] * x0) ** 2 <= Y * (1 + 1e-6)
    if edge < d:      # the input bound binds: the least gain that reaches the rate
        assert K == pytest.approx(-(a + alpha) / (b - delta), rel=1e-3)


def test_containing_x0_is_feasible_inside_the_region_and_certified_infeasible_outside():
    m = scalar(1.0, 1.0, 0.5)                       # region |x| <= 0.4 at alpha = 0.25, |u| <= 1
    ok = robust_stabilize(m, decay_rate=0.25, x0=[0.3], u_max=[1.0])
    assert ok.verified and ok.bound["x0_P_x0"] <= 1 + 1e-6 and "invariant ellipsoid" in ok.theorem
    with pytest.raises(InfeasibleDesign) as exc:
        robust_stabilize(m, decay_rate=0.25, x0=[0.5], u_max=[1.0])
    assert exc.value.certificate is not None and exc.value.certificate.passed


def test_fixed_gain_region_is_u_max_over_the_gain():
    m = scalar(1.0, 1.0, 0.5)
    sol = robust_stability_of_gains(m, [[[-2.5]]], decay_rate=0.1, x0=[0.5], u_max=[1.0], objective="region")
    assert sol["region_scale"] == pytest.approx(1.0 / (2.5 * 0.5), rel=1e-4)
    sol = robust_stability_of_gains(m, [[[-2.5]]], decay_rate=0.1, x0=[0.5], u_max=[1.0], state_bounds=[0.3],
                                    objective="region")
    assert sol["region_scale"] == pytest.approx(0.3 / 0.5, rel=1e-4)


def test_default_state_bounds_are_the_domain_about_the_operating_point():
    from tsfuzzy.models.library import get_model
    m = get_model("buck_2rule")                     # domain i_L in [0, 4] A, v_C in [0, 40] V
    d = robust_stabilize(m, epsilon="per_rule", operating_point=[2.0, 12.0], decay_rate=100.0, x0=[1.5, 10.0],
                         u_max=[0.4], objective="region")
    assert d.bound["state_limits"] == [2.0, 12.0] and d.bound["e0"] == [-0.5, -2.0]
    assert d.bound["state_bound"][0] <= 2.0 * (1 + 1e-6) and d.bound["u_bound"][0] <= 0.4 * (1 + 1e-6)


@pytest.mark.parametrize("kw, msg", [
    ({"u_max": [1.0]}, "give x0"),
    ({"objective": "region"}, "give x0"),
    ({"objective": "max_s", "x0": [0.5]}, "objective must be one of"),
    ({"x0": [0.0], "objective": "region", "u_max": [1.0]}, "which is 0 here"),
    ({"x0": [0.5], "u_max": [-1.0]}, "u_max must be 1 positive"),
    ({"x0": [0.5], "state_bounds": [0.0]}, "state_bounds must be positive"),
    ({"x0": [0.5, 1.0]}, "x0 must be 1 numbers"),
    ({"x0": [0.5], "objective": "region"}, "needs a state or an input bound"),
])
def test_bad_ellipsoid_options_are_one_line_errors(kw, msg):
    with pytest.raises(ValueError, match=msg):
        robust_stabilize(scalar(1.0, 1.0, 0.5), decay_rate=0.25, **kw)
