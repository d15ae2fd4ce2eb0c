"""Thesis Figs. 4.2-4.5 (Sec. 4.5.1, example (4.30) on the ODE env TSFuzzy/Lee4-v0) with our
Algorithm 4.2 designs (Thm 4.4 -> Thm 4.5, a1 = 0.001, a2 = 100) and the printed Table 4.1 gains.

The certificate of Thm 4.5 is the dissipation inequality (4.42)-(4.46) integrated over [0, T]:
    int_0^T z'z dt + V(T) <= gamma^2 int_0^T w'w dt + V(0),   V = x' P(theta(t)) x,  z = C x,
with theta = (d1, d2)(t) of Sec. 4.5.1 in the box and its rate in the rate box (the env's d1, d2
satisfy both), valid while x stays in the model's domain |x1| <= 0.8, |x3| <= 0.6.  From x(0) = 0
(Figs. 4.2-4.3) V(0) = 0 and the claim is the L2 ratio int z'z / int w'w < gamma^2 -- asserted per
run with V(T) kept, over 6 s (the square waves stop at 5 s: int w'w = 10).  The measured ratio is
about 5e-6, five decades below the level: the square wave is far from the worst-case input.

From x(0) = [0.8, 0.1, -0.1, -0.5] (Figs. 4.4-4.5, x1(0) on the domain bound) every gain set
swings x1 out of the domain (the thesis's own Fig. 4.4 reaches x1 = -2), so the bound is checked
but not implied there.  Scenario lee4/thesis_4.5.1_x0 (u_max 1000, domain widened) was fixed
earlier (commit ac46a5c); at control period = physics step = 1 ms the printed fixed-LF gains
match a 0.1 ms run (int z'z 0.02607 vs 0.02609 over 6 s), the rule of controllers.stepsize asks
for <= 8.9 ms for them.

gamma^2 = 0.08 (the thesis's dashed curve) is below our minimum (0.0853, 0.0866]
(tests/seeds/test_thesis_ch4_readings.py): Algorithm 4.2 refuses it with its iteration history.
Full-horizon runs and plots: ``python scripts/thesis_ch4.py --parts figs_4_2_5``.
"""
import numpy as np
import pytest

from tsfuzzy.models.printed.thesis_4 import K41_FLF
from tsfuzzy.reproduction import thesis_ch4_figs as ch4

#: the numbers below belong to the CVXOPT route's solutions (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("recorded_route")


@pytest.fixture(scope="module")
def designs():
    """Our designs at 0.1 and 0.5 and the printed fixed-LF gains with their Thm 4.5 certificate at 0.1
    (the printed PLF gains certify only 0.496: tests/seeds/test_thesis_ch4.py)."""
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_hinf, plf_system
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    out = {}
    for g in (0.1, 0.5):
        d = plf_hinf(m, 1.0, gamma2=g, gain_limits=(0.001, 100.0), n_samples=50)
        assert d.verified and d.extras["sample_check"]["passed"]
        out[g] = (d.gains["K"], d.lyapunov["P0"], d.lyapunov["Pl"], d.extras["ilmi"][-1]["factor"])
    K = np.array(K41_FLF, float)[:, None, :]
    an = plf_analysis(plf_system(m, "hinf", Q=1.0), K, gamma2=0.1)
    assert an.report.passed
    out["printed_flf"] = (K, an.P0, an.Pl, None)
    return out


def _VT(P0, Pl, x, t):
    return ch4.lee4_V0(P0, Pl, x, t0=t)


@pytest.mark.parametrize("key,gamma2,factor", [(0.1, 0.1, 0.85), (0.5, 0.5, 1.0), ("printed_flf", 0.1, None)])
def test_fig_4_2_3_l2_ratio_below_the_design_level(designs, key, gamma2, factor):
    K, P0, Pl, f = designs[key]
    assert f == factor                       # Step 3's first feasible factor of Algorithm 4.2
    st = ch4.lee4_step(K)
    assert st["physics_dt"] == 1e-3          # fastest modes 154 / 71 / 223 1/s: RK4 at 1 ms resolves them
    r = ch4.lee4_run(K, scenario="thesis_4.5.1", t_final=6.0, physics_dt=st["physics_dt"])
    assert r["completed"] and not r["left_domain"]        # the certificate applies on the whole run
    # 2 channels x 5 s of unit square wave, + one 1 ms step at t = 5 s, where w(5) = 1 is applied
    assert r["int_ww"] == pytest.approx(10.002, abs=1e-9)
    VT = _VT(P0, Pl, r["x_final"], 6.0)
    assert VT >= 0 and r["int_zz"] + VT <= gamma2 * r["int_ww"]     # the certificate's claim
    assert r["ratio"] < gamma2
    # measured: ratio 4.5e-6 (ours 0.1), 4.7e-6 (ours 0.5), 5.5e-6 (printed FLF)
    assert r["ratio"] == pytest.approx({0.1: 4.51e-6, 0.5: 4.71e-6, "printed_flf": 5.51e-6}[key], rel=0.05)
    # Fig. 4.2: x1 within about [-0.2, 0.25]; Fig. 4.3: |u| <= 2 (ours: 2.65, 2.59; printed FLF 2.28)
    assert r["max_abs_x"][0] < 0.26 and r["max_abs_u"] < 2.7


@pytest.mark.parametrize("key,u0,umax", [(0.1, -210.1, 232.7), ("printed_flf", -357.2, 357.2)])
def test_fig_4_4_5_nonzero_start(designs, key, u0, umax):
    """x(0) = [0.8, 0.1, -0.1, -0.5] with the square waves (scenario thesis_4.5.1_x0_w), 3 s."""
    K, P0, Pl, _ = designs[key]
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    x0 = np.array([0.8, 0.1, -0.1, -0.5])
    assert float(m.memberships(x0) @ K[:, 0, :] @ x0) == pytest.approx(u0, abs=0.2)   # Fig. 4.5 inset: ~ -300
    r = ch4.lee4_run(K, scenario="thesis_4.5.1_x0_w", t_final=3.0)
    # measured peak |u| (ours: 232.7 at the swing, not at t = 0); printed PLF gains: 98.4
    assert r["completed"] and r["max_abs_u"] == pytest.approx(umax, abs=0.5) and r["max_abs_u"] < 1000
    V0 = ch4.lee4_V0(P0, Pl, x0)
    assert V0 == pytest.approx({0.1: 0.453, "printed_flf": 0.507}[key], rel=0.01)
    VT = _VT(P0, Pl, r["x_final"], 3.0)
    assert r["int_zz"] + VT <= 0.1 * r["int_ww"] + V0        # holds, though not implied:
    assert r["left_domain"] and r["max_abs_x"][0] > 1.9      # x1 leaves |x1| <= 0.8 (Fig. 4.4: to -2)


@pytest.mark.usefixtures("default_route")
def test_gamma2_0_08_is_refused_with_the_ilmi_history():
    """Fig. 4.2's gamma^2 = 0.08 curve: no design of ours exists (min in (0.0853, 0.0866]).  Each
    iteration's verdict is a feasibility fact with its certificate (a verified point or a checked
    infeasibility certificate), not a choice among solutions: the default route (7 s; the recorded
    CVXOPT route gives the same history in 22 s)."""
    r = ch4.lee4_refusal(0.08)
    assert r["refused"] and "ILMI did not converge in 20 iterations" in r["message"]
    h = r["history"]
    assert [x["factor"] for x in h] == pytest.approx(np.round(np.arange(1.0, 0.0, -0.05), 10))
    assert all(x["fixed_status"] == "InfeasibleDesign" for x in h[:4])            # factors 1.0-0.85
    assert all(x["fixed_status"] == "feasible" and x["plf_status"] == "InfeasibleDesign" for x in h[4:])
