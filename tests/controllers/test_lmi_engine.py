"""The numpy LMI engine: expressions, back ends, active set, fall-backs, searches.

Independent cross-checks: Riccati equations (scipy) and Hamiltonian-eigenvalue H-infinity norms
computed here, not by the engine.
"""
import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg as sl

from tsfuzzy.controllers.lmi import (
    InfeasibleDesign,
    SolverFailure,
    hinf_stabilize,
    max_decay_rate,
    quadratic_cost_regulation,
)
from tsfuzzy.controllers.lmi.attempts import SOLVER_DEFAULTS
from tsfuzzy.controllers.lmi.core import LMIProblem, SolveInfo, assemble, he, problem_scale, trace
from tsfuzzy.controllers.lmi.relax import add_double_sum, max_coactive
from tsfuzzy.controllers.lmi.search import bisect_max, probe_solution
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel

# the singular H-infinity reproducer of issue 7 (Riccati infimum gamma^2 = 4.781)
A_S = np.array([[0.034, 1.36, 1.225], [-0.51, -0.298, -0.527], [0.57, -0.056, 0.747]])
B_S = np.array([[-1.847], [1.567], [-0.096]])
D_S = np.array([[0.68], [-0.137], [-0.379]])
Q_S = np.diag([1.682, 1.506, 1.269])


def one_rule(A, B, **kw):
    rb = RuleBase((Premise("x1", 0, {"all": Triangular(None, 0.0, None)}),))
    return TSModel("linear", rb, np.asarray(A, float)[None], np.asarray(B, float)[None], **kw)


def hinf_norm2(A, Bw, Cz, rtol=1e-6):
    """||Cz (sI - A)^-1 Bw||_inf^2 by bisection on the imaginary-axis eigenvalues of the
    Hamiltonian [[A, Bw Bw'/g], [-Cz'Cz, -A']] (A Hurwitz)."""
    assert np.all(np.linalg.eigvals(A).real < 0)

    def below(g):     # True if the norm^2 is below g
        H = np.block([[A, Bw @ Bw.T / g], [-Cz.T @ Cz, -A.T]])
        ev = np.linalg.eigvals(H)
        return not np.any(np.abs(ev.real) < 1e-9 * max(1.0, np.abs(ev).max()))

    lo, hi = 0.0, 1.0
    while not below(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if below(mid) else (mid, hi)
    return hi


def riccati_gamma2(A, B, D, Cz, rho=1e-4, rtol=1e-5):
    """Smallest gamma^2 for which the state-feedback H-inf ARE
    A'X + XA + X (D D'/g - B B'/rho^2) X + Cz'Cz = 0 has a stabilizing solution X >= 0
    (control weight rho -> 0 approaches the Thm 4.4 problem, whose output has no u)."""
    def ok(g):
        H = np.block([[A, D @ D.T / g - B @ B.T / rho ** 2], [-Cz.T @ Cz, -A.T]])
        ev = np.linalg.eigvals(H)
        if np.any(np.abs(ev.real) < 1e-10 * np.abs(ev).max()):
            return False
        T, Z, sdim = sl.schur(H, sort="lhp")
        n = A.shape[0]
        X = np.linalg.solve(Z[:n, :n].T, Z[n:, :n].T).T
        X = 0.5 * (X + X.T)
        return sdim == n and np.linalg.eigvalsh(X)[0] > -1e-9

    lo, hi = 1e-6, 1.0
    while not ok(hi):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


# ------------------------------------------------------------------ expressions
def test_affine_expressions_match_numpy():
    prob = LMIProblem("expr")
    Y, X, g = prob.sym("Y", 3), prob.var("X", (2, 3)), prob.scalar("g")
    a = prob.parameter("a", 0.25)
    rng = np.random.default_rng(1)
    A, B = rng.normal(size=(3, 3)), rng.normal(size=(3, 2))
    Yv = rng.normal(size=(3, 3))
    Y.value, X.value, g.value = Yv + Yv.T, rng.normal(size=(2, 3)), 1.5
    E = he(A @ Y + B @ X) + g * np.eye(3) - 2 * a * Y + 1.0
    ref = he(A @ Y.value + B @ X.value) + 1.5 * np.eye(3) - 0.5 * Y.value + 1.0
    np.testing.assert_allclose(E.value, ref, atol=1e-12)
    assert trace(E).value == pytest.approx(np.trace(ref))
    np.testing.assert_allclose(E[1:, :2].value, ref[1:, :2], atol=1e-12)
    np.testing.assert_allclose((X.T @ B.T).value, X.value.T @ B.T, atol=1e-12)
    np.testing.assert_allclose(sum([Y, Y, -Y]).value, Y.value, atol=1e-12)
    F = assemble([[Y], [X, -g * np.eye(2)]])
    np.testing.assert_allclose(F.value, np.block([[Y.value, X.value.T], [X.value, -1.5 * np.eye(2)]]))
    with pytest.raises(TypeError):
        Y @ Y


def test_importing_policies_and_results_does_not_import_cvxpy():
    code = ("import sys; from tsfuzzy.controllers.pdc import PDCPolicy; import controllers.lmi.result; "
            "import controllers.lmi; print('cvxpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_parameter_re_solve_uses_the_new_value():
    prob = LMIProblem("param")
    y = prob.scalar("y")
    p = prob.parameter("p")
    prob.lmi("y >= p", "y", [[y - p * np.ones((1, 1))]], sense=">=")
    prob.minimize(y)
    for v in (0.5, 2.0, -3.0):
        p.value = v
        assert prob.solve()["y"] == pytest.approx(v, abs=1e-6)


def test_solve_info_round_trip_and_old_files():
    info = SolveInfo("CVXOPT", "optimal", 3, 0.1, 0.2, 0.0, 1.0, (("CVXOPT", "optimal, verified", 0.2),))
    back = SolveInfo.from_dict(json.loads(json.dumps(info.to_dict())))
    assert back == info
    old = {k: v for k, v in info.to_dict().items() if k != "attempts"}
    assert SolveInfo.from_dict(old).attempts == ()


def test_problem_scale_is_the_largest_system_norm():
    m = get_model("two_link_9rule")
    assert problem_scale(m) == pytest.approx(max(1.0, max(np.linalg.norm(a, 2) for a in m.A)))
    assert LMIProblem("s", model=m).scale == problem_scale(m)


# -------------------------------------------------------- cross-checks, outcomes
@pytest.mark.parametrize("solver", ["auto", "CLARABEL", "SCS"])
def test_single_rule_quadratic_cost_equals_riccati(solver):
    A = np.array([[0.0, 1.0], [3.0, -0.5]])
    B = np.array([[0.0], [2.0]])
    Q, R = np.diag([4.0, 1.0]), np.array([[0.3]])
    res = quadratic_cost_regulation(one_rule(A, B), Q, R, solver=solver)
    P = sl.solve_continuous_are(A, B, Q, R)
    assert res.verified
    np.testing.assert_allclose(res.lyapunov["P"], P, rtol=1e-4 if solver != "SCS" else 2e-3)


def test_hinf_without_input_is_the_hinf_norm():
    """B = 0: min gamma^2 of Thm 4.4 is ||Q^(1/2) C (sI - A)^-1 D||^2 (the X_j are unused)."""
    A = np.array([[-1.0, 2.0], [0.0, -0.5]])
    D = np.array([[1.0], [0.3]])
    m = one_rule(A, np.zeros((2, 1)), D=D[None], C=np.eye(2)[None])
    res = hinf_stabilize(m, np.eye(2))
    ref = hinf_norm2(A, D, np.eye(2))
    assert res.verified and res.bound["minimized"]
    assert res.bound["value"] == pytest.approx(ref, rel=1e-4)


def test_singular_hinf_minimum_within_2_percent_of_riccati_and_gain_certified():
    m = one_rule(A_S, B_S, D=D_S[None], C=np.eye(3)[None])
    ric = riccati_gamma2(A_S, B_S, D_S, sl.sqrtm(Q_S).real)
    assert ric == pytest.approx(4.781, rel=2e-3)
    res = hinf_stabilize(m, Q_S)
    g2 = res.bound["value"]
    print(f"\nsingular H-inf: LMI gamma^2 = {g2:.5f}, Riccati infimum {ric:.5f}, status {res.info.status}, "
          f"||K|| = {np.linalg.norm(res.gains['K'][0]):.3g}")
    assert res.verified and ric * (1 - 1e-3) <= g2 <= 1.02 * ric
    assert res.bound["gain_norm"] == pytest.approx(np.linalg.norm(res.gains["K"][0], 2))
    assert res.bound["gain_norm"] > 1e3
    Acl = A_S + B_S @ res.gains["K"][0]
    assert hinf_norm2(Acl, D_S, sl.sqrtm(Q_S).real) <= g2 * (1 + 1e-6)
    # a fixed level 3 % above the infimum is certified, one 3 % below is proven infeasible by a
    # Farkas certificate that passes the engine's numpy check and the independent one here
    fixed = hinf_stabilize(m, Q_S, gamma2=1.03 * ric)
    assert fixed.verified and hinf_norm2(A_S + B_S @ fixed.gains["K"][0], D_S, sl.sqrtm(Q_S).real) <= 1.03 * ric
    check_hinf_certificate(m, 0.97 * ric)


def check_hinf_certificate(m, gamma2):
    """Thm 4.4 at a level below the infimum: never a verified design; ``InfeasibleDesign`` with a
    certificate (Z_Y, Z_phi) that makes <-Y - theta I, Z_Y> + <Phi(Y, W) - theta I, Z_phi> the same
    positive number for every (Y, W) (theta = -delta/2, the numpy check's threshold), so no (Y, W)
    passes the check.  The singular problem's certificate is exact only up to rounding: the
    constant is checked to a relative 1e-6 of the terms at |Y|, |W| ~ 1e3."""
    with pytest.raises(InfeasibleDesign) as exc:
        hinf_stabilize(m, Q_S, gamma2=gamma2)
    assert any(f.startswith("(4.34)") for f, _ in exc.value.families)
    cert = exc.value.certificate
    assert cert.passed and cert.value > 0
    ZY, Zphi = cert.duals[:2]
    assert ZY.shape == (3, 3) and Zphi.shape == (7, 7)
    assert min(np.linalg.eigvalsh(ZY)[0], np.linalg.eigvalsh(Zphi)[0]) >= -1e-14
    theta = -0.5 * 1e-6 * problem_scale(m)
    Sq = sl.sqrtm(Q_S).real

    def combination(Y, W):
        phi = np.block([[he(A_S @ Y + B_S @ W), D_S, Y @ Sq.T], [D_S.T, -gamma2 * np.eye(1), np.zeros((1, 3))],
                        [Sq @ Y, np.zeros((3, 1)), -np.eye(3)]])
        return float(np.sum((-Y - theta * np.eye(3)) * ZY) + np.sum((phi - theta * np.eye(7)) * Zphi))

    v0 = combination(np.zeros((3, 3)), np.zeros((1, 3)))
    assert v0 == pytest.approx(cert.value, rel=1e-6) and v0 > 0
    rng = np.random.default_rng(3)
    for _ in range(4):
        G = rng.normal(size=(3, 3))
        Y, W = 1e3 * (G + G.T), 1e3 * rng.normal(size=(1, 3))
        assert abs(combination(Y, W) - v0) <= 1e-6 * 1e3 * (np.abs(Zphi).sum() + np.abs(ZY).sum()) + 1e-3 * v0


# the outcome below the infimum must not hinge on the solvers' last digits (issue 21, item 3)
TOLERANCES = {
    "loose": ({"feastol": 1e-6, "abstol": 1e-6, "reltol": 1e-5}, {"tol_feas": 1e-6, "tol_gap_abs": 1e-6,
                                                                  "tol_gap_rel": 1e-6}),
    "tight": ({"feastol": 1e-9, "abstol": 1e-9, "reltol": 1e-8}, {"tol_feas": 1e-10, "tol_gap_abs": 1e-10,
                                                                  "tol_gap_rel": 1e-10}),
    "few iterations": ({"feastol": 3e-8, "maxiters": 40}, {"max_iter": 30}),
}


@pytest.mark.parametrize("tol", list(TOLERANCES))
def test_singular_hinf_below_the_infimum_is_infeasible_under_perturbed_solver_tolerances(tol, monkeypatch):
    cv, cl = TOLERANCES[tol]
    monkeypatch.setitem(SOLVER_DEFAULTS, "CVXOPT", {"refinement": 2, **cv})
    monkeypatch.setitem(SOLVER_DEFAULTS, "IPM", dict(cv))
    monkeypatch.setitem(SOLVER_DEFAULTS, "CLARABEL", dict(cl))
    m = one_rule(A_S, B_S, D=D_S[None], C=np.eye(3)[None])
    check_hinf_certificate(m, 0.97 * 4.7816)


def test_decay_rate_of_x_dot_equals_x_plus_u():
    """Issue 7 reproducer: sup alpha = 1 (Y >= 1/4, X^2 <= Y, X < -(1 + alpha) Y)."""
    res = max_decay_rate(one_rule([[1.0]], [[1.0]]), 1.0, 0.5)
    assert res.verified
    assert 0.998 <= res.bound["value"] <= 1.0 and res.bound["infeasible_above"] <= 1.0 + 1e-9


def test_bisection_survives_an_injected_solver_failure(monkeypatch):
    orig = LMIProblem.solve
    calls = {"n": 0}

    def flaky(self, *a, **k):
        calls["n"] += 1
        if calls["n"] == 3:
            raise SolverFailure(self.theorem, "solver_error", "injected")
        return orig(self, *a, **k)

    monkeypatch.setattr(LMIProblem, "solve", flaky)
    res = max_decay_rate(one_rule([[1.0]], [[1.0]]), 1.0, 0.5)
    assert calls["n"] > 3 and res.verified
    assert 0.99 <= res.bound["value"] <= 1.0


def test_generic_bisection_keeps_going_past_failed_probes():
    def fail():
        raise SolverFailure("toy", "solver_error", "injected")

    def probe(level):       # certified up to 0.72, but the solver breaks down on (0.55, 0.65)
        if 0.55 < level < 0.65:
            return probe_solution(fail)
        return (level <= 0.72, level, "ok" if level <= 0.72 else "InfeasibleDesign")

    res = bisect_max(probe, 0.0, 0.1, rel_tol=1e-4)
    assert [round(lv, 9) for lv, o in res.probes if "SolverFailure" in o] == [0.6]   # met one, looked past it
    assert 0.72 * (1 - 1e-4) <= res.value <= 0.72 < res.bracket[1] <= 0.72 * (1 + 1e-4)


def test_infeasible_lmis_give_families_from_the_fast_path():
    prob = LMIProblem("unstable Lyapunov")
    Y = prob.sym("Y", 2)
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    prob.lmi("Y > 0", "Y", Y, sense=">")
    prob.lmi("A Y + Y A' < 0", "A", A @ Y + Y @ A.T, sense="<")
    with pytest.raises(InfeasibleDesign) as exc:
        prob.solve()
    fams = dict(exc.value.families)
    assert set(fams) <= {"Y > 0", "A Y + Y A' < 0"} and "A Y + Y A' < 0" in fams
    with pytest.raises(InfeasibleDesign):
        prob.solve("CLARABEL")
    sol = prob.solve(raise_on_fail=False)
    assert sol.info.status == "infeasible" and sol.info.attempts[0][0].startswith("IPM")


def test_fast_path_equals_cvxpy_clarabel_and_active_set_equals_whole_problem():
    m = get_model("two_link_9rule")
    kw = dict(Q=np.eye(4), R=np.eye(2), x0=[0.5, 0.0, -0.5, 0.0], relaxation="tuan")
    fast = quadratic_cost_regulation(m, **kw)
    ref = quadratic_cost_regulation(m, solver="CVXPY_CLARABEL", **kw)
    assert fast.verified and ref.verified
    assert "active set" in fast.info.attempts[0][0]
    assert fast.bound["value"] == pytest.approx(ref.bound["value"], rel=1e-4)
    lee = get_model("lee4_4rule")
    f2 = hinf_stabilize(lee, 1.0, gain_limits=(0.001, 100.0))
    r2 = hinf_stabilize(lee, 1.0, gain_limits=(0.001, 100.0), solver="CVXPY_CLARABEL")
    assert f2.bound["value"] == pytest.approx(r2.bound["value"], rel=1e-4)


def test_active_set_gives_the_whole_problems_optimum():
    m = get_model("two_link_9rule")
    r = m.n_rules

    def build():
        prob = LMIProblem("active set check", model=m)
        Y = prob.sym("Y", 4)
        X = [prob.var(f"X{j}", (2, 4)) for j in range(r)]
        t = prob.scalar("t")
        prob.lmi("Y >= I", "Y", Y - np.eye(4), sense=">=")
        add_double_sum(prob, r, lambda i, j: he(m.A[i] @ Y + m.B[i] @ X[j]) + 0.2 * Y, relaxation="tuan")
        for j in range(r):
            prob.lmi("||X_j|| <= t", f"{j}", [[t * np.eye(2)], [X[j].T, t * np.eye(4)]], sense=">=")
        prob.minimize(t)
        return prob

    a = build().solve(active_set=True)
    b = build().solve(active_set=False)
    assert a.report.passed and b.report.passed and len(a.report.checks) == len(b.report.checks)
    assert a.info.objective == pytest.approx(b.info.objective, rel=1e-5)
    assert "active set" in a.info.attempts[0][0] and "active set" not in b.info.attempts[0][0]


def test_coactive_lemma_a1_is_a_named_less_conservative_relaxation():
    m = get_model("two_link_9rule")
    assert max_coactive(m.n_rules, m.rule_base.coactive_pairs()) == 4     # 3 x 3 grid of triangles
    kw = dict(Q=np.eye(4), R=np.eye(2), x0=[0.5, 0.0, -0.5, 0.0])
    tuan = quadratic_cost_regulation(m, relaxation="tuan", **kw)
    co = quadratic_cost_regulation(m, relaxation="tuan_coactive", **kw)
    assert co.verified and co.bound["value"] <= tuan.bound["value"] * (1 + 1e-6)
