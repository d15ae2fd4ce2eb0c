"""Step size from the fastest closed-loop mode (controllers/stepsize.py) and the feasibility map
(controllers/lmi/feasibility_map.py)."""
import numpy as np
import pytest

from tsfuzzy.controllers.lmi.feasibility_map import design_check, feasibility_map, plot_feasibility_map
from tsfuzzy.controllers.stepsize import STEP_BOUNDS, check_integrator_step, fastest_mode, required_step
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed import thesis_4 as printed

K42_FLF, K42_PLF = (np.array(K, float)[:, None, :] for K in (printed.K42_FLF, printed.K42_PLF))   # Table 4.2


def _g(K):
    return {"K1": K[:, :, :2], "K2": K[:, :, 2:]}


def test_fastest_mode_matches_the_closed_form_eigenvalue():
    m = get_model("pendulum_2rule")
    fm = fastest_mode(m, _g(K42_FLF), "tracking_e")
    # independent: the largest |eigenvalue| of every A_i(theta) + B_i(theta) K1_j over the box vertices
    best = 0.0
    import itertools
    for v in itertools.product(*m.parametric.theta_box.tolist()):
        A, B = m.parametric.at(m.A, m.B, v)
        for i in range(2):
            for j in range(2):
                best = max(best, np.abs(np.linalg.eigvals(A[i] + B[i] @ K42_FLF[j, :, :2])).max())
    assert fm["lambda_max"] == pytest.approx(best, rel=1e-12)
    assert fm["lambda_max"] == pytest.approx(5507, rel=1e-3)


def test_table_4_2_fixed_gains_need_a_sub_millisecond_step():
    m = get_model("pendulum_2rule")
    with pytest.raises(ValueError, match=r"physics step 0.001 s does not resolve.*at most 0.000272 s"):
        check_integrator_step(m, _g(K42_FLF), 1e-3, law="tracking_e")
    assert check_integrator_step(m, _g(K42_FLF), 2e-4, law="tracking_e")["resolved"]     # tracks at 0.2 ms (TARGETS.md)
    assert check_integrator_step(m, _g(K42_PLF), 1e-3, law="tracking_e")["resolved"]     # the PLF gains at 1 ms
    assert required_step(1000.0, "rk4") == pytest.approx(STEP_BOUNDS["rk4"] / 1000.0)
    with pytest.raises(ValueError, match="unknown integrator"):
        required_step(1.0, "leapfrog")


def test_feasibility_map_grid_parallel_and_plot(tmp_path):
    grid = {"ad1": [0.5, 30.0], "ad2": [0.5]}
    fm1 = feasibility_map(design_check("lee4_4rule", "hinf", gain_limits=(0.001, 100.0)), grid, workers=1)
    fm2 = feasibility_map(design_check("lee4_4rule", "hinf", gain_limits=(0.001, 100.0)), grid, workers=2)
    assert fm1.feasible.tolist() == [[True], [False]] == fm2.feasible.tolist()
    assert fm1.outcome[1, 0].startswith("InfeasibleDesign")
    with pytest.raises(ValueError, match="two-parameter"):
        plot_feasibility_map(feasibility_map(design_check("lee4_4rule", "hinf"), {"ad1": [0.5]}), tmp_path / "x.png")
    p = plot_feasibility_map(fm1, tmp_path / "map.png", title="test")
    assert p.stat().st_size > 1000
    with pytest.raises(ValueError, match="unknown method"):
        design_check("lee4_4rule", "nope")
    with pytest.raises(ValueError, match="empty"):
        feasibility_map(design_check("lee4_4rule", "hinf"), {"ad1": []})


def test_certificate_reports_an_unresolved_step_as_a_broken_hypothesis():
    from types import SimpleNamespace

    from tsfuzzy.controllers.certificate import _run_of, hypotheses
    m = get_model("pendulum_2rule")
    d = SimpleNamespace(model=m, gains=_g(K42_FLF), law="tracking_e", bound={"kind": "rho2", "value": 0.05},
                        params={})
    t = np.linspace(0, 1, 11)
    x = np.zeros((11, 2))
    traj = {"t": t, "x": x, "u": np.zeros((11, 1)), "x_r": x}
    r1 = hypotheses(d, _run_of(d, traj, {"physics_dt": 1e-3, "control_dt": 1e-3}))
    assert any(r.startswith("physics step 1 ms does not resolve the fastest closed-loop mode |lambda| = 5507")
               and "at most 0.272 ms" in r for r in r1)
    r2 = hypotheses(d, _run_of(d, traj, {"physics_dt": 2e-4, "control_dt": 2e-4}))
    assert not any("physics step" in r for r in r2)
