"""Two-DOF PDC tracking under saturation (``lmi.saturated_tracking``, ``controllers.funnel``):
the feed-forward's exact error equation, the sector condition's region against the exact region
of attraction, and the funnel certificate on the manipulator (nominal, a wrong mass)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from tsfuzzy.controllers.examples import A_R_354, X_R0_351, reference_354
from tsfuzzy.controllers.lmi.tracking import saturated_tracking
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel


def test_feedforward_makes_the_error_obey_the_closed_loop_exactly():
    """Linear plant, invertible B: under u = K e + u_ff, u_ff = B^-1 (x_r' - A x_r), the error
    e = x - x_r obeys e' = (A + B K) e exactly, whatever the reference does (closed form
    e(t) = expm((A + B K) t) e(0), to 1e-8)."""
    A = np.array([[0.0, 1.0], [3.0, -0.5]])
    B = np.array([[1.0, 0.2], [0.0, 2.0]])
    K = np.array([[-4.0, -1.0], [-2.5, -3.0]])
    Ar = np.array([[0.0, 1.0], [-4.0, -2.0]])
    model = TSModel.linear(A, B)
    pol = PDCPolicy(model.rule_base, "two_dof", K=K[None], model=model)

    def r(t):
        return np.array([0.0, 3.0 * np.sin(2 * t) + 1.0])

    def rhs(t, z):
        x, xr = z[:2], z[2:]
        xrd = Ar @ xr + r(t)
        u = pol(np.concatenate([x, xr, xrd]))
        return np.concatenate([A @ x + B @ u, xrd])

    e0 = np.array([0.7, -0.4])
    xr0 = np.array([0.1, 0.3])
    ts = np.linspace(0, 4, 9)
    sol = solve_ivp(rhs, (0, 4), np.concatenate([xr0 + e0, xr0]), t_eval=ts, rtol=1e-12, atol=1e-13)
    e = (sol.y[:2] - sol.y[2:]).T
    exact = np.array([expm((A + B @ K) * t) @ e0 for t in ts])
    np.testing.assert_allclose(e, exact, rtol=0, atol=1e-8)
    # the batched law is the per-call law (to rounding: the per-call path sums with np.dot)
    O = np.array([np.concatenate([xr0 + e0, xr0, Ar @ xr0 + r(0.0)]), np.zeros(6) + 0.3])
    np.testing.assert_allclose(pol.batch(O), np.array([pol(o) for o in O]), rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("k", [2.0, 5.0])
def test_sector_region_approaches_the_exact_region_of_attraction(k):
    """x' = x + sat(u), |u| <= 1, u = -k x (k > 1): the exact region of attraction is |x| < 1.
    The certified region (largest s with s e0 in E(P), e0 = 1) lies inside it and approaches it
    as the required decay lam -> 0: s = 1 / (1 + lam / 2) (measured; the generalized sector
    condition with G = K + 1 + lam/2), 0.6667 at lam = 1, 0.9995 at lam = 1e-3."""
    m = TSModel.linear([[1.0]], [[1.0]])
    got = []
    for lam in (1.0, 0.1, 1e-3):
        d = saturated_tracking(m, u_max=[1.0], x0=[1.0], gains=[[[-k]]], objective="region", decay=lam)
        assert d.verified
        got.append(d.bound["region_scale"])
        assert got[-1] < 1.0
        assert got[-1] == pytest.approx(1.0 / (1.0 + lam / 2), rel=1e-4)
    assert got == sorted(got) and got[-1] > 0.999


@pytest.fixture(scope="module")
def manipulator_design():
    """The quickstart's design (Sec. 3.5.1 reference, 25/15 N m, 25-rule model of the plant's
    equations, lam = 6, dbar = 1.5 N m), for x(0) = x_r(0)."""
    m = get_model("two_link_plant_25rule")
    xr0 = np.array(X_R0_351)
    return saturated_tracking(m, A_R_354, u_max=[25, 15], reference=reference_354, xr0=xr0, x0=xr0, t_final=30.0,
                              decay=6.0, mismatch=[1.5, 1.5], tube=[0.05, np.inf, 0.05, np.inf])


def test_manipulator_design_is_verified_and_its_numbers(manipulator_design):
    d = manipulator_design
    b = d.bound
    assert d.verified and d.law == "two_dof" and b["kind"] == "funnel"
    # feed-forward peaks along eq. 3.55 within the 0.05 rad tube (the exact inverse dynamics along the
    # reference needs 19.06 / 9.28 N m; the 25-rule model's feed-forward on the tube 20.07 / 10.07)
    np.testing.assert_allclose(b["u_ff_max"], [20.07, 10.07], atol=0.01)
    assert b["value"] < 0.05 and b["value"] == pytest.approx(0.0303, rel=0.05)
    W = np.linalg.inv(d.lyapunov["P"])
    np.testing.assert_allclose(np.sqrt(np.diag(W)), b["error_bound"], rtol=1e-9)
    # E(P) inside the sector region: |(K_j - G_j) e|_k <= u0_k on E(P), i.e. (K-G)_k W (K-G)_k' <= u0_k^2
    D = d.gains["K"] - d.gains["G"]
    worst = np.einsum("jkn,nm,jkm->jk", D, W, D).max(axis=0)
    assert np.all(worst <= np.square(b["u0"]) * (1 + 1e-6))


def _run(design, t_final=3.0, **extra):
    from tsfuzzy.controllers.evaluation import DesignSource
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", x0=list(X_R0_351), t_final=t_final, **extra)
    return rollout(cfg, DesignSource(design, "sat2dof"), plot=False)["metrics"]


def test_funnel_certificate_applies_and_holds_on_mujoco(manipulator_design):
    met = _run(manipulator_design)
    c = met["certificate"]
    assert c["kind"] == "funnel" and c["applies"] and c["holds"], c["reasons"]
    assert c["measured"] < 1.0 and c["level_max"] < 1.0
    # the measured mismatch (Coriolis terms and the model's interpolation error) is below the design's
    assert max(c["mismatch_max"]) < 1.5
    assert met["saturated_steps"] == 0


def test_a_wrong_mass_breaks_the_mismatch_hypothesis(manipulator_design):
    """Link 2 at 2 kg (the model has 1 kg): the measured mismatch exceeds what the funnel absorbs,
    and the certificate says so (it does not apply)."""
    c = _run(manipulator_design, t_final=2.0, mass_scale={"link2": 2.0})["certificate"]
    assert not c["applies"]
    assert any("model mismatch above what the certificate absorbs" in r for r in c["reasons"]), c["reasons"]
    assert max(c["mismatch_max"]) > 1.5


def test_guaranteed_cost_with_feedforward_is_the_regulation_theorem_on_the_error():
    """Thm 3.2 with the feed-forward (lmi.feedforward): the gains and P of quadratic-cost regulation of
    e from e(0) = x0 - xr0, law two_dof; one rule: J0 = e(0)' P_Riccati e(0) and K the LQR gain (to the
    LMI solution's 2e-3).  On a 2-rule plant the realized J = int e'Qe + v'Rv (v the feedback part)
    of the simulated two-DOF loop stays below the certificate's e(0)' P e(0)."""
    from scipy.linalg import solve_continuous_are

    from tsfuzzy.controllers.certificate import check_certificate
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking
    from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular

    A = np.array([[0.0, 1.0], [2.0, -0.3]])
    B = np.array([[0.0], [1.0]])
    Ar = np.array([[0.0, 1.0], [-4.0, -2.0]])
    Q, R = np.diag([3.0, 1.0]), np.array([[0.5]])
    x0, xr0 = np.array([0.4, 0.0]), np.array([0.0, 0.0])

    def r(t):
        return np.array([0.0, np.sin(t)])

    d = guaranteed_cost_tracking(TSModel.linear(A, B), Q, R, Ar, x0, xr0, 0.0, feedforward=True, reference=r,
                                 t_final=10.0, relaxation="tanaka_wang")
    assert d.law == "two_dof" and d.bound["kind"] == "J0" and d.verified
    P = solve_continuous_are(A, B, Q, R)
    e0 = x0 - xr0
    assert d.bound["value"] == pytest.approx(e0 @ P @ e0, rel=2e-3)
    np.testing.assert_allclose(d.gains["K"][0], -np.linalg.solve(R, B.T @ P), rtol=2e-3, atol=1e-3)
    assert len(d.bound["u_ff_max"]) == 1 and d.bound["u_total_max"][0] > d.bound["u_ff_max"][0]
    # a 2-rule plant (a21 from 1 to 3 over x1 in [-1, 1]): simulate the two-DOF loop, check the certificate
    sets = {"lo": Triangular(None, -1.0, 1.0), "hi": Triangular(-1.0, 1.0, None)}
    A2 = np.array([A + [[0, 0], [-1.0, 0]], A + [[0, 0], [1.0, 0]]])
    m2 = TSModel(name="two_rule", rule_base=RuleBase((Premise("x1", 0, sets),)), A=A2, B=np.array([B, B]))
    d2 = guaranteed_cost_tracking(m2, Q, R, Ar, x0, xr0, 0.0, feedforward=True, reference=r, t_final=10.0,
                                  relaxation="tanaka_wang")
    pol = PDCPolicy.from_design(d2)

    def rhs(t, z):
        x, xr = z[:2], z[2:]
        xrd = Ar @ xr + r(t)
        return np.concatenate([m2.rhs(x, pol(np.concatenate([x, xr, xrd]))), xrd])

    ts = np.linspace(0, 20, 20001)
    sol = solve_ivp(rhs, (0, 20), np.concatenate([x0, xr0]), t_eval=ts, rtol=1e-10, atol=1e-12)
    X, XR = sol.y[:2].T, sol.y[2:].T
    U = np.array([pol(np.concatenate([x, xr, Ar @ xr + r(t)])) for t, x, xr in zip(ts, X, XR)])
    U = np.vstack([U[:1], U[:-1]])            # the certificate reads u[k] as held on (t[k-1], t[k]]
    c = check_certificate(d2, {"t": ts, "x": X, "x_r": XR, "u": U, "r": np.array([r(t) for t in ts]), "A_r": Ar})
    assert c["applies"], c["reasons"]
    assert c["holds"] and 0.2 < c["measured"] / c["bound"] < 1.0, (c["measured"], c["bound"])


def test_hinf_tracking_with_feedforward_is_theorem_4_4_on_the_error_and_refuses_unmatched_references():
    """Thm 4.6 with the feed-forward: min rho^2 equals Thm 4.4's gamma^2 with output e (pendulum 4.81,
    nominal), law two_dof, feed-forward budget along r = [0, 5 sin t]; a reference that moves a state
    no input reaches (x1' = x2 + r1) is refused with the reason."""
    from tsfuzzy.controllers.lmi import hinf_stabilize, hinf_tracking
    from tsfuzzy.controllers.lmi.feedforward import error_output_model

    m = get_model("pendulum_2rule")
    Ar = np.array([[0.0, 1.0], [-2.0, -3.0]])
    d = hinf_tracking(m, Ar, np.eye(2), feedforward=True, reference=lambda t: [0.0, 5 * np.sin(t)], xr0=[0, 0],
                      t_final=10.0, robust=False)
    base = hinf_stabilize(error_output_model(m), np.eye(2), robust=False)
    assert d.law == "two_dof" and d.bound["kind"] == "rho2" and d.verified
    assert d.bound["value"] == pytest.approx(base.bound["value"], rel=1e-9)
    np.testing.assert_array_equal(d.gains["K"], base.gains["K"])
    assert d.bound["u_ff_max"][0] > 0
    with pytest.raises(ValueError, match="which no input reaches"):
        hinf_tracking(m, Ar, np.eye(2), feedforward=True, reference=lambda t: [np.sin(t), 0.0], xr0=[0, 0],
                      t_final=5.0, robust=False)
