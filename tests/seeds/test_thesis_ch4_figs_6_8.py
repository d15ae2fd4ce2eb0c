"""Thesis Figs. 4.6-4.8 (Sec. 4.5.2: pendulum (4.81) on MuJoCo, scenario cartpole/thesis_4.5.2,
x(0) = [pi/3, 0], x_r(0) = 0, w of Sec. 4.5.2, reference (4.82), Q = 100 I) at the levels rho^2 =
0.01 and 0.1 beside 0.05 (tests/seeds/test_thesis_ch4_scenarios.py; Figs. 4.9-4.11 are the 0.05
PLF-vs-fixed comparison).

Our PLF designs: Algorithm 4.2's final iteration (Thm 4.6 on the factor-0.05 box, Thm 4.7 on the
full box, ``scripts/thesis_ch4.py: pendulum_plf_gains``) and, at 0.1, also its first passing
iteration (factor 1.0).  rho^2 = 0.01 is below our minimum [0.01078, 0.0110]
(tests/seeds/test_thesis_ch4_readings.py): Algorithm 4.2 refuses it; 0.011 is run instead.
Asserted on 5 s at the step controllers.stepsize asks for: no termination (the scenario ends the
episode outside the domain), the certificate's integrated bound
    int e'Qe dt <= rho^2 int (w^2 + r^2) dt + max_nu x~0' P(nu) x~0
(a test, not a consequence: the T-S model is not the MuJoCo plant), and the late error (3-5 s)
inside Fig. 4.7's axes (|e1| <= 0.01 rad, |e2| <= 0.03 rad/s).
Full horizon (15 s) and plots: ``python scripts/thesis_ch4.py --parts figs_4_6_8``.
"""
import numpy as np
import pytest

from tsfuzzy.models.printed.thesis_4 import AR_482, DR_482
from tsfuzzy.reproduction import thesis_ch4_figs as ch4

#: the numbers below belong to the CVXOPT route's solutions (tests/conftest.py)
pytestmark = pytest.mark.usefixtures("recorded_route")


def test_rho2_0_01_is_refused_with_the_ilmi_history():
    from tsfuzzy.controllers.lmi.parametric import plf_hinf_tracking
    from tsfuzzy.controllers.lmi.parametric.ilmi import ILMIFailed
    from tsfuzzy.models.library import get_model
    with pytest.raises(ILMIFailed, match="did not converge in 20 iterations") as exc:
        plf_hinf_tracking(get_model("pendulum_2rule"), AR_482, 100 * np.eye(2), Dr=DR_482, rho2=0.01,
                          gain_limits=(0.001, 10.0), n_samples=20)
    # Step 3 (Thm 4.6) fails on every box down to factor 0.05, whose minimum is 0.01078 > 0.01
    assert all(h["fixed_status"] == "InfeasibleDesign" for h in exc.value.history)


# (rho^2, factor): physics step, int e'Qe, bound, late |e| (measured, 5 s)
MEASURED = {(0.011, 0.05): (2e-4, 132.6, 255.3, (0.0065, 0.0112)),
            (0.1, 0.05): (1e-3, 134.2, 608.7, (0.0045, 0.0095)),
            (0.1, 1.0): (5e-4, 141.1, 620.2, (0.0067, 0.0085))}


@pytest.mark.parametrize("rho2,factor", list(MEASURED))
def test_figs_4_6_8_our_plf_design_on_mujoco(rho2, factor):
    g = ch4.pendulum_plf_gains(rho2, factor)
    assert g["verified"]
    r = ch4.pendulum_run(g["K"], g["P0"], g["Pl"], rho2, t_final=5.0)
    h, Je, bound, late = MEASURED[rho2, factor]
    assert r["physics_dt"] == h and r["physics_dt"] <= r["required_step"]
    assert r["completed"] and r["t_end"] == pytest.approx(5.0)
    assert r["int_eQe"] <= r["bound"]                                    # the certificate's bound
    assert r["int_eQe"] == pytest.approx(Je, rel=0.03) and r["bound"] == pytest.approx(bound, rel=0.03)
    e = r["max_abs_e_after_transient"]
    assert e[0] < 0.01 and e[1] < 0.03                                   # inside Fig. 4.7's axes
    np.testing.assert_allclose(e, late, rtol=0.1)
    # kN, the peak is at t = 0: |K1_1 e(0)| (ours 14.7-36.3); Fig. 4.8's axis (-0.2 to 0.6) cannot hold
    # u(0) of the printed Table 4.2 PLF gains either (10.139 * pi/3 = 10.6), so it shows no t = 0 peak
    x0 = np.array([np.pi / 3, 0.0])
    from tsfuzzy.models.library import get_model
    u0 = abs(float(get_model("pendulum_2rule").memberships(x0) @ g["K"][:, 0, :2] @ x0))
    assert r["max_abs_u"] == pytest.approx(u0, rel=0.02)
