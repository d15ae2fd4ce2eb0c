"""The shared LMI path: assembly, margins, numpy verification, errors, design files."""
import json

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import DesignResult, quadratic_cost_regulation, stabilize
from tsfuzzy.controllers.lmi.core import LMIProblem, assemble
from tsfuzzy.controllers.pdc import PDCPolicy, load_policy
from tsfuzzy.models.library import get_model


def test_assemble_is_symmetric_from_lower_blocks():
    X = LMIProblem("assemble").var("X", (2, 3))
    X.value = np.arange(6.0).reshape(2, 3)
    F = assemble([[np.eye(3)], [X, -2 * np.eye(2)]])
    v = F.value
    np.testing.assert_array_equal(v, v.T)
    np.testing.assert_array_equal(v[3:, :3], X.value)
    with pytest.raises(ValueError, match="block \\(1, 0\\) has shape"):
        assemble([[np.eye(3)], [np.ones((2, 2)), np.eye(2)]])


def test_verification_catches_a_violated_lmi_and_margins_scale():
    prob = LMIProblem("toy", scale=10.0, margin=1e-3)
    Y = prob.sym("Y", 2)
    A = np.array([[-1.0, 2.0], [0.0, -3.0]])
    prob.lmi("Lyapunov", "A", A @ Y + Y @ A.T, sense="<")
    prob.lmi("Y >= I", "Y", Y - np.eye(2), sense=">=")
    sol = prob.solve()
    assert sol.report.passed
    lyap = next(c for c in sol.report.checks if c.family == "Lyapunov")
    assert lyap.delta == pytest.approx(1e-2)          # margin * scale
    assert lyap.lambda_max <= -0.5 * lyap.delta
    Y.value = -np.eye(2)                               # corrupt the solution
    rep = prob.verify()
    assert not rep.passed and rep.worst.family in ("Lyapunov", "Y >= I")


def test_not_verified_is_raised_when_the_margin_is_not_met(monkeypatch):
    prob = LMIProblem("toy2", margin=1e-6)
    Y = prob.sym("Y", 1)
    prob.lmi("Y < 0 with margin", "Y", Y, sense="<")
    prob.constraint_lmi("Y >= -1e-12", "Y", Y + 1e-12, sense=">=")   # forces Y into [-1e-12, 0): no margin left
    with pytest.raises(Exception) as exc:
        prob.solve()
    assert exc.type.__name__ in ("InfeasibleDesign", "NotVerified", "SolverFailure")


def test_design_file_round_trip_rebuilds_the_same_policy(tmp_path):
    m = get_model("two_link_9rule")
    res = stabilize(m)
    path = res.save(tmp_path / "d.json")
    back = DesignResult.load(path)
    assert back.theorem == res.theorem and back.verified == res.verified
    np.testing.assert_array_equal(back.gains["K"], res.gains["K"])
    p1, p2 = PDCPolicy.from_design(res), load_policy(path)
    obs = np.array([0.3, -0.2, 0.9, 0.1])
    np.testing.assert_array_equal(p1(obs), p2(obs))
    data = json.loads(path.read_text())
    assert data["model"]["name"] == "two_link_9rule" and data["solver"]["solver"] == res.info.solver == "IPM"
    # corrupt: change the model but keep the fingerprint
    data["model"]["A"][0][1][0] = 99.0
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match="corrupt"):
        DesignResult.load(tmp_path / "bad.json")
    (tmp_path / "junk.json").write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        DesignResult.load(tmp_path / "junk.json")
    with pytest.raises(ValueError, match="does not exist"):
        DesignResult.load(tmp_path / "missing.json")


def test_solver_info_and_timings_are_reported():
    m = get_model("lee4_4rule")
    res = quadratic_cost_regulation(m, np.eye(4), 1.0, x0=[1.0, 0.0, 0.0, 0.0])
    i = res.info
    assert i.solver == "IPM" and i.status == "optimal" and i.iterations > 0
    assert i.attempts and i.attempts[-1][1] == "optimal, verified"
    assert i.solve_time > 0 and i.setup_time > 0
    assert res.report.worst_margin > 0
    assert "verified" in res.summary()
