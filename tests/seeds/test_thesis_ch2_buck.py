"""Thesis Sec. 2.5.2 / Fig. 2.8: the buck converter's law (2.51) on TSFuzzy/Buck-v0 from x(0) = 0 to
x_d = [2 A, 12 V] over V_in in [27, 33] V, with the printed K1, K2 and with our Theorem 2.1 design on the
Algorithm 2.1 model (reproduction.thesis_ch2_buck).

Our design: Thm 2.1 (per-rule eps, the identified dB_i = 3/L) about x_d, decay rate 500/s, with the
invariant ellipsoid E of controllers.lmi.ellipsoid inside the domain (|i_L - 2| <= 2 A, |v_C - 12| <= 12 V)
and |K e| <= 0.379 on E (the duty ratio u_ff + K e then stays in [0, 1] at every V_in in [27, 33] V),
maximizing the certified fraction s of the start-up error e(0) = (-2 A, -12 V).  e(0) lies on the bound
i_L = 0, so an ellipsoid through it must touch the bound there (and i_L = 4 A at -e(0)); with the V_in
spread of the input gain no such ellipsoid exists (the engine's checked Farkas certificate), and the
largest s is 0.80 even at a decay rate of 1/s, 0.668 at 500/s (the printed gains: 0.443 at 500/s).  The
runs enter E at 250 / 270 / 340 us, after which the domain and the duty-ratio range are certified.  Without
the ellipsoid, Thm 2.1's min-gain design at the same rate is practically the open loop (|K| < 0.002), and
its start-up inrush leaves the domain i_L <= 4 A at 40 us (4.75 A).

Measured (RK4 1 us, 10 us control, 20 ms), 27 / 30 / 33 V: ours peak i_L 2.28 / 2.00 / 2.00 A, 1 %
settling of v_C 4.84 / 6.09 / 7.70 ms; printed 2.87 / 2.18 / 2.00 A, 3.91 / 5.15 / 6.80 ms.  Fig. 2.8 shows
i_L on a 0-2 A axis settling to 2 A and v_C to 12 V within the 20 ms; both loops meet that.  With the
nominal 30 V in the feed-forward instead of the measured V_in, v_C(20 ms) = 9.23 / 15.88 V at 27 / 33 V.
"""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi import InfeasibleDesign
from tsfuzzy.models.plants.buck import BuckParams
from tsfuzzy.reproduction import thesis_ch2_buck as buck

#: the numbers below belong to the CVXOPT route's solutions (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("recorded_route")

P = BuckParams()
#: measured at 27 / 30 / 33 V: (peak i_L [A], min i_L after the start [A], 1 % settling [ms]; ours: the
#: first time in the certified ellipsoid [us])
OURS = {27.0: (2.277, 0.612, 4.84, 250), 30.0: (2.000, 0.547, 6.09, 270), 33.0: (2.000, 0.483, 7.70, 340)}
PRINTED = {27.0: (2.871, 0.563, 3.91), 30.0: (2.178, 0.493, 5.15), 33.0: (2.000, 0.423, 6.80)}


@pytest.fixture(scope="module")
def alg():
    return buck.identified()


def test_region_design_on_the_algorithm_2_1_model_is_verified_in_numpy(alg):
    d, m = alg.design, alg.design.model
    assert [h["step"] for h in alg.history] == [3, 7] and d.verified and d.theorem.startswith("Theorem 2.1")
    # the design model is eq. (2.50)'s error system under law (2.51): A_e exact, dB_i = 3/L (V_in +- 3 V)
    A_e = np.array([[0.0, -1 / P.L], [1 / P.C, -1 / (P.R * P.C)]])
    np.testing.assert_allclose(m.A, np.tile(A_e, (2, 1, 1)), rtol=0, atol=1e-6 * np.abs(A_e).max())
    dB = [float(M[i, 0, 0] * N2[i, 0, 0]) for M, N2 in zip(m.norm_bounded.M, m.norm_bounded.N2) for i in range(2)]
    np.testing.assert_allclose(dB, 3.0 / P.L, rtol=1e-6)
    assert buck.feedback_margin() == pytest.approx((12 + P.V_D) / (33 + P.V_D), rel=1e-12)
    s = d.bound["region_scale"]
    assert s == pytest.approx(0.668, abs=0.002) and not d.bound["x0_certified"]
    # independent numpy check: V = e'Pe decays at 2 alpha for the exact input gain at every (i_L, V_in) of a grid
    Pm, K, alpha = d.lyapunov["P"], d.gains["K"][:, 0, :], d.bound["value"]
    worst = -np.inf
    for iL in np.linspace(0.0, P.i_max, 21):
        mu1 = iL / P.i_max                             # N1 = x1 / 4 (rule 1), N2 = 1 - N1
        Kmu = mu1 * K[0] + (1 - mu1) * K[1]
        for vin in np.linspace(*buck.V_IN_RANGE, 13):
            b = (vin + P.V_D - P.R_M * iL) / P.L
            Acl = A_e + np.outer([b, 0.0], Kmu)
            Q = Acl.T @ Pm + Pm @ Acl + 2 * alpha * Pm
            worst = max(worst, np.linalg.eigvalsh(Q).max() / np.linalg.eigvalsh(Pm).max())
    assert worst < 0
    # the ellipsoid: inside the domain, |K_j e| <= 0.379 on it, s e(0) on its boundary
    Y = np.linalg.inv(Pm)
    assert np.sqrt(Y[0, 0]) <= 2.0 * (1 + 1e-6) and np.sqrt(Y[1, 1]) <= 12.0 * (1 + 1e-6)
    assert max(np.sqrt(k @ Y @ k) for k in K) <= buck.feedback_margin() * (1 + 1e-6)
    e0 = -buck.X_D
    assert s ** 2 * (e0 @ Pm @ e0) == pytest.approx(1.0, rel=1e-5)
    # the printed gains certify a smaller region at the same rate (the same LMIs, gains fixed); ours, analysed, s
    assert buck.certified_region(m, buck.printed_gains()) == pytest.approx(0.443, abs=0.002)
    assert buck.certified_region(m, d.gains["K"]) == pytest.approx(s, rel=1e-3)


def test_the_start_up_error_itself_has_no_certificate(alg):
    m = alg.design.model
    with pytest.raises(InfeasibleDesign) as exc:
        buck.design(m, decay_rate=1.0, objective="min_gain")       # e(0) in E, E in the domain, |K e| <= 0.379
    assert exc.value.certificate is not None and exc.value.certificate.passed
    assert "e(0) in the ellipsoid" in str(exc.value) and "u_max on the ellipsoid" in str(exc.value)
    slow = buck.design(m, decay_rate=1.0)
    assert slow.verified and slow.bound["region_scale"] == pytest.approx(0.80, abs=0.005)


@pytest.mark.parametrize("v_in", buck.V_IN_RUNS)
def test_ours_and_the_printed_gains_regulate_on_buck_v0(alg, v_in):
    d = alg.design
    for K, meas, P_ in ((d.gains["K"], OURS[v_in], d.lyapunov["P"]), (buck.printed_gains(), PRINTED[v_in], None)):
        r = buck.run(K, v_in, P=P_)
        assert r["termination"] == "" and r["t_end"] == pytest.approx(0.02)          # never left the domain
        assert 0.0 < r["min_iL"] and r["peak_iL"] < P.i_max and 0.0 < r["u_min"] and r["u_max"] < 1.0
        np.testing.assert_allclose(r["x_final"], buck.X_D, atol=2e-4)
        assert r["peak_iL"] == pytest.approx(meas[0], abs=0.005) and r["min_iL"] == pytest.approx(meas[1], abs=0.005)
        assert r["settle"] == pytest.approx(meas[2] * 1e-3, abs=0.1e-3) and r["settle"] < 8e-3
        if P_ is not None:      # V = e'Pe never rises (to rounding); in the certified ellipsoid from t_in on
            assert r["V_rise"] <= 1e-9 * r["V0"]
            assert r["V0"] == pytest.approx(1 / d.bound["region_scale"] ** 2, rel=1e-9)
            assert r["t_in"] == pytest.approx(meas[3] * 1e-6, abs=10.5e-6)     # one 10 us control step


def test_the_min_gain_design_without_the_ellipsoid_leaves_the_domain_at_start_up(alg):
    from tsfuzzy.controllers.lmi import robust_stabilize
    d = robust_stabilize(alg.design.model, epsilon="per_rule", operating_point=buck.X_D, decay_rate=buck.DECAY_RATE)
    assert d.verified and np.abs(d.gains["K"]).max() < 0.002      # Thm 2.1 alone: practically the open loop
    r = buck.run(d.gains["K"], 30.0)
    assert r["termination"].startswith("domain: x1=") and r["t_end"] == pytest.approx(40e-6)
    assert r["peak_iL"] == pytest.approx(4.750, abs=0.005)


@pytest.mark.parametrize("v_in, vc", [(27.0, 9.226), (33.0, 15.884)])
def test_the_nominal_feed_forward_voltage_shifts_the_set_point(v_in, vc):
    r = buck.run(buck.printed_gains(), v_in, ff_vin=30.0)      # the law assumes 30 V
    assert r["termination"] == "" and r["x_final"][1] == pytest.approx(vc, abs=0.02)
