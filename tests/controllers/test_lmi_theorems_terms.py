"""Issue 7 (parts 3, 4, 5b, 7): well-posed stabilization objectives, no silently dropped model terms
(affine a0, descriptor E, uncertainty), one end-of-theorem helper, input-constrained guaranteed cost."""
import inspect
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tsfuzzy.controllers.lmi as lmi
from tsfuzzy.controllers.lmi import (
    analyze_quadratic,
    analyze_slack,
    delay_hinf_tracking,
    guaranteed_cost_tracking,
    hinf_stabilize,
    hinf_tracking,
    max_decay_rate,
    quadratic_cost_regulation,
    robust_stabilize,
    stabilize,
)
from tsfuzzy.controllers.lmi.blocks import feedforward, operating_point
from tsfuzzy.controllers.lmi.stability import default_decay_rate
from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.library import get_model
from tsfuzzy.models.printed.thesis_2_5 import BUCK_K
from tsfuzzy.models.ts_model import TSModel

AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)


def one_rule(A, B, **kw):
    rb = RuleBase((Premise("x1", 0, {"all": Triangular(None, 0.0, None)}),))
    return TSModel("linear", rb, np.atleast_2d(np.asarray(A, float))[None], np.atleast_2d(np.asarray(B, float))[None],
                   **kw)


def cart_pendulum_2rule():
    """Cart-pendulum x = [cart position, velocity, angle from upright, rate], M = 1 kg, m = 0.1 kg,
    l = 0.5 m: rule 1 the linearization at the upright, rule 2 at |angle| = pi/3 (sin x / x and cos x
    on the gravity and input terms)."""
    M, m, l, g = 1.0, 0.1, 0.5, 9.8
    A, B = [], []
    for s, c in ((1.0, 1.0), (math.sin(math.pi / 3) / (math.pi / 3), math.cos(math.pi / 3))):
        A.append([[0, 1, 0, 0], [0, 0, -m * g / M * s, 0], [0, 0, 0, 1], [0, 0, (M + m) * g / (M * l) * s, 0]])
        B.append([[0], [1 / M], [0], [-c / (M * l)]])
    sets = {"up": Triangular(None, 0.0, math.pi / 3), "tilt": Triangular(0.0, math.pi / 3, None)}
    rb = RuleBase((Premise("absth", 2, sets, transform="abs"),))
    return TSModel("cart_pendulum", rb, np.array(A, float), np.array(B, float))


# ------------------------------------------------------------ part 3: stabilize objectives
def test_stabilize_keeps_the_stated_decay_margin_on_x_dot_equals_x_plus_u():
    """x' = x + u: the minimum-gain design used to return K = -1.0000005 (eigenvalue -5e-7); with the
    required decay rate (default 0.02 max(1, ||A||) = 0.02) the eigenvalue is <= -0.02, and the minimum
    gain is exactly the one that puts it there (K = -1.02)."""
    m = one_rule([[1.0]], [[1.0]])
    res = stabilize(m)
    K = res.gains["K"][0, 0, 0]
    assert res.verified and res.bound["kind"] == "decay_rate" and res.bound["value"] == pytest.approx(0.02)
    assert 1 + K <= -0.02 and K == pytest.approx(-1.02, rel=1e-5)
    fast = stabilize(m, decay_rate=2.0)
    assert 1 + fast.gains["K"][0, 0, 0] <= -2.0
    trace = stabilize(m, objective="min_trace_P")
    assert trace.verified and 1 + trace.gains["K"][0, 0, 0] <= -0.02
    assert trace.bound["trace_P"] == pytest.approx(1.0, rel=1e-6)    # P >= I fixes the scale; P = 1 optimal


@pytest.mark.parametrize("objective", ["min_gain", "min_trace_P"])
def test_stabilize_cart_pendulum_4_states_verified_with_margin(objective):
    m = cart_pendulum_2rule()
    res = stabilize(m, objective=objective)
    alpha = default_decay_rate(m)
    assert res.verified and res.bound["value"] == pytest.approx(alpha)
    P, K = res.lyapunov["P"], res.gains["K"]
    assert np.linalg.eigvalsh(P)[0] > 0
    if objective == "min_trace_P":
        assert np.linalg.eigvalsh(P)[0] >= 1 - 1e-6                  # the normalization P >= I
    # independent: V' <= -2 alpha V at the memberships of sampled angles, and local loops decay at >= alpha
    for th in np.linspace(-math.pi / 3, math.pi / 3, 41):
        mu = m.memberships(np.array([[0.0, 0.0, th, 0.0]]))[0]
        Acl = np.einsum("r,rij->ij", mu, m.A) + np.einsum("r,rij->ij", mu, m.B) @ np.einsum("r,rij->ij", mu, K)
        assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl + 2 * alpha * P)[-1] < 0
    for i in range(2):
        assert np.linalg.eigvals(m.A[i] + m.B[i] @ K[i]).real.max() <= -alpha + 1e-9


def test_stabilize_rejects_bad_objective_and_rates():
    m = one_rule([[1.0]], [[1.0]])
    with pytest.raises(ValueError, match="objective must be one of"):
        stabilize(m, objective="fastest")
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="decay_rate must be a positive number"):
            stabilize(m, decay_rate=bad)


# ------------------------------------------------------------ part 4: affine terms (Appendix A)
def test_buck_affine_model_needs_an_operating_point_and_gets_the_feedforward_of_eq_2_51():
    m = get_model("buck_2rule")
    with pytest.raises(ValueError, match="operating_point"):
        stabilize(m)
    x2d = 12.0
    xd = [x2d / 6.0, x2d]                       # x1d = x2d / R holds v_C at x2d
    res = stabilize(m, operating_point=xd, robust=False)
    assert res.verified and res.law == "operating_point"
    assert res.extras["operating_point"]["x_d"].tolist() == xd
    alpha = res.bound["value"]
    p = m.meta["params"]
    for x1 in np.linspace(0.0, 4.0, 9):
        mu = m.memberships(np.array([[x1, x2d]]))[0]
        ud = feedforward(m, xd, mu)[0]
        # eq. (2.51): u_d = (x2d + V_D) / (V_in + V_D - R_M x1); the identified B_i match it to 1e-3
        assert ud == pytest.approx((x2d + p["VD"]) / (p["Vin"] + p["VD"] - p["RM"] * x1), rel=2e-3)
        # x_d is an equilibrium of the blended affine model under u_d, and the error loop decays at alpha
        Am, Bm, a0 = (np.einsum("r,rij->ij", mu, m.A), np.einsum("r,rij->ij", mu, m.B), mu @ m.a0)
        assert np.abs(Am @ xd + Bm @ [ud] + a0).max() < 1e-9 * np.abs(a0).max()
        Km = np.einsum("r,rij->ij", mu, res.gains["K"])
        assert np.linalg.eigvals(Am + Bm @ Km).real.max() <= -alpha * (1 - 1e-6)
    # Theorem A.1 (the thesis's own check of its eq. 2.51 gains, sign u = +K x here) about the same x_d
    K = -BUCK_K
    assert analyze_slack(m, K, robust=False, operating_point=xd).verified
    with pytest.raises(ValueError, match="cannot be held"):
        operating_point(m, [1.0, 12.0])          # x1d != x2d / R: no duty ratio holds it


def test_robust_buck_design_reports_the_uncovered_feedforward_offset():
    m = get_model("buck_2rule")
    res = robust_stabilize(m, epsilon="per_rule", operating_point=[2.0, 12.0])
    assert res.verified and res.law == "operating_point"
    # dB u_d: |dB| <= 211.5, u_d ~ 0.43 -> offset ~ 91 A/s, reported, not certified
    assert 50 < res.bound["uncertain_offset"] < 150


def test_theorems_refuse_affine_terms_they_cannot_use():
    buck = get_model("buck_2rule")
    calls = [
        lambda: quadratic_cost_regulation(buck, np.eye(2), 1.0, robust=False),
        lambda: max_decay_rate(buck, 1.0, 1.0, robust=False),
        lambda: guaranteed_cost_tracking(buck, np.eye(2), 1.0, -np.eye(2), [0, 0], [0, 0], 1.0, robust=False),
        lambda: hinf_stabilize(buck.with_(D=np.ones((2, 2, 1)), C=np.ones((2, 1, 2))), 1.0, robust=False),
        lambda: hinf_tracking(buck.with_(D=np.ones((2, 2, 1))), -np.eye(2), np.eye(2), robust=False),
    ]
    for call in calls:
        with pytest.raises(ValueError, match="affine terms a0_i"):
            call()


def test_theorems_refuse_descriptor_models():
    lin = cart_pendulum_2rule()
    desc = lin.with_(E=np.tile(np.eye(4), (2, 1, 1)))
    calls = [
        lambda: stabilize(desc), lambda: quadratic_cost_regulation(desc, np.eye(4), 1.0),
        lambda: max_decay_rate(desc, 1.0, 1.0), lambda: analyze_quadratic(desc, np.zeros((2, 1, 4))),
        lambda: analyze_slack(desc, np.zeros((2, 1, 4))),
        lambda: guaranteed_cost_tracking(desc, np.eye(4), 1.0, -np.eye(4), np.zeros(4), np.zeros(4), 1.0),
        lambda: hinf_stabilize(desc.with_(D=np.ones((2, 4, 1)), C=np.ones((2, 1, 4))), 1.0),
        lambda: hinf_tracking(desc.with_(D=np.ones((2, 4, 1))), -np.eye(4), np.eye(4)),
        lambda: delay_hinf_tracking(desc, -np.eye(4), np.zeros((1, 8)), 0.01, 0.1, 0.1, 0.1),
        lambda: lmi.max_decay_rate_analysis(desc, np.zeros((2, 1, 4))),
        lambda: robust_stabilize(get_model("tora_4rule").with_(E=np.tile(np.eye(4), (4, 1, 1)))),
    ]
    for call in calls:
        with pytest.raises(ValueError, match="descriptor model"):
            call()


def test_uncertainty_is_used_or_refused_never_dropped():
    tora = get_model("tora_4rule")          # norm-bounded uncertainty
    # nominal-only theorems refuse it unless told to design for the nominal model
    with pytest.raises(ValueError, match="robust=False"):
        analyze_slack(tora, np.zeros((4, 1, 4)))
    with pytest.raises(ValueError, match="robust=False"):
        delay_hinf_tracking(tora, -np.eye(4), np.zeros((1, 8)), 0.01, 0.1, 0.1, 0.1)
    # theorems with a robust form use it by default (and say so), or design nominally when asked
    rob = stabilize(tora)
    nom = stabilize(tora, robust=False)
    assert rob.params["robust"] and "Thm 4.1" in rob.theorem and rob.lyapunov["eps"].size > 0
    assert not nom.params["robust"] and "eps" not in nom.lyapunov
    qc = quadratic_cost_regulation(tora, np.eye(4), 1.0)
    assert qc.params["robust"] and qc.theorem.startswith("Robust")
    # parametric-only uncertainty cannot be used by the norm-bounded forms: refused, not dropped
    lee = get_model("lee4_4rule")
    par_only = lee.with_(norm_bounded=None)
    with pytest.raises(ValueError, match="parametric"):
        hinf_stabilize(par_only, 1.0)
    with pytest.raises(ValueError, match="parametric"):
        stabilize(par_only)


def test_robust_analysis_includes_the_uncertainty():
    """analyze_quadratic with norm-bounded terms (S-procedure): the robust design's gains pass; a large
    uncertainty on the input gain of a one-rule plant that the nominal gains cannot tolerate fails."""
    tora = get_model("tora_4rule")
    res = stabilize(tora)
    assert analyze_quadratic(tora, res.gains["K"]).verified
    from tsfuzzy.models.uncertainty import NormBounded
    m = one_rule([[1.0]], [[1.0]], norm_bounded=NormBounded.from_interval_bounds(np.zeros((1, 1, 1)),
                                                                                  np.array([[[2.0]]])))
    K = np.array([[[-1.5]]])                     # stable for b = 1, unstable for b = -1 in [1 - 2, 1 + 2]
    assert analyze_quadratic(m, K, robust=False).verified
    with pytest.raises(lmi.LMIError):
        analyze_quadratic(m, K)


# ------------------------------------------------------------ part 5b: one end-of-theorem helper
def test_every_theorem_ends_in_the_finish_helper():
    from tsfuzzy.controllers.lmi import cost, delay, hinf, robust, stability
    for mod in (stability, cost, robust, hinf, delay):
        src = inspect.getsource(mod)
        assert "return DesignResult(" not in src, mod.__name__
        assert "finish(" in src


# ------------------------------------------------------------ part 7: input-constrained guaranteed cost
def _simulate_tracking(model, design, x0, xr0, Ar, r, tf):
    K1, K2 = design.gains["K1"], design.gains["K2"]

    def u_of(x, xr):
        mu = model.memberships(x[None])[0]
        return np.einsum("r,rij->ij", mu, K1) @ x + np.einsum("r,rij->ij", mu, K2) @ xr

    def f(t, z):
        n = model.n_states
        x, xr = z[:n], z[n:]
        return np.concatenate([model.rhs(x, u_of(x, xr)), Ar @ xr + r(t)])

    ts = np.linspace(0, tf, 1501)
    sol = solve_ivp(f, (0, tf), np.concatenate([x0, xr0]), t_eval=ts, max_step=tf / 3000, rtol=1e-8, atol=1e-10)
    n = model.n_states
    return np.array([u_of(z[:n], z[n:]) for z in sol.y.T])


def test_input_bound_on_a_linear_plant_holds_along_the_trajectory():
    A = np.array([[0.0, 1.0], [2.0, -0.5]])
    B = np.array([[0.0], [1.0]])
    m = one_rule(A, B)
    Ar = np.array([[0.0, 1.0], [-4.0, -3.0]])

    def r(t):
        return np.array([0.0, 2.0 * math.sin(t)])

    x0, xr0, tf = np.array([0.5, 0.0]), np.zeros(2), 10.0
    E = lmi.reference_energy(r, tf)
    free = guaranteed_cost_tracking(m, 100 * np.eye(2), 0.1, Ar, x0, xr0, E, reference_channel="reference")
    u_free = np.abs(_simulate_tracking(m, free, x0, xr0, Ar, r, tf)).max()
    umax = 0.5 * u_free
    res = guaranteed_cost_tracking(m, 100 * np.eye(2), 0.1, Ar, x0, xr0, E, reference_channel="reference",
                                   u_max=umax)
    assert res.verified and res.bound["u_bound"][0] <= umax
    assert res.bound["value"] >= free.bound["value"] and res.bound["u_level"] >= res.bound["value"]
    u = np.abs(_simulate_tracking(m, res, x0, xr0, Ar, r, tf)).max()
    print(f"\ninput bound {umax:.3f}: max |u| free {u_free:.3f}, constrained {u:.3f}, J0 {free.bound['value']:.4g}"
          f" -> {res.bound['value']:.4g}")
    assert u <= umax
    with pytest.raises(ValueError, match="u_max must be 1 positive"):
        guaranteed_cost_tracking(m, np.eye(2), 1.0, Ar, x0, xr0, E, u_max=[1.0, 2.0])
    with pytest.raises(ValueError, match="u_level needs u_max"):
        guaranteed_cost_tracking(m, np.eye(2), 1.0, Ar, x0, xr0, E, u_level=10.0)


@pytest.mark.slow
def test_manipulator_input_bounded_design_respects_the_torque_limits_on_the_model():
    """Thesis Sec. 3.5.1 scenario with the env's torque limits 25 / 15 N m (an addition to the thesis):
    the certified level L = 9.0e7 found by the search (tanaka_wang, reference channel) used directly."""
    m = get_model("two_link_9rule")
    res = guaranteed_cost_tracking(m, 25e3 * np.eye(4), np.diag([0.5, 0.5]), AR_354, [0.5, 0, -0.5, 0],
                                   [-0.5, 0, 0.5, 0], 64 * 30, relaxation="tanaka_wang",
                                   reference_channel="reference", u_max=[25, 15], u_level=9.01e7)
    assert res.verified and all(b <= u for b, u in zip(res.bound["u_bound"], (25, 15)))

    def r(t):
        return np.array([0, 8 * math.sin(t), 0, 8 * math.cos(t)])

    u = _simulate_tracking(m, res, np.array([0.5, 0, -0.5, 0]), np.array([-0.5, 0, 0.5, 0]), AR_354, r, 30.0)
    assert np.abs(u[:, 0]).max() <= 25 and np.abs(u[:, 1]).max() <= 15
