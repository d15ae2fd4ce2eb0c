"""Seed 001 (Liu, Sun, Sun, Li): partial-state PDC by homotopy on the flexible-joint pendulum.

Printed data (signs lost in extraction; Table I row 8 prints them negative):
    partial-state K1 = [2.4222 2.287 0 0], K2 = [24.7666 2.548 0 0], N = 8, 8 iterations (Table I).

Readings of the printed gains.  The model's rule 1 is sin x1/x1 = 1 (mu1 = sin x1/x1, Fig. 2; A1
carries the gravity column 7.35 / 73.5).  For K = [k1, k2, 0, 0] the characteristic polynomial of
A1 + B K has the constant term det(-(A1 + B K)) = -150 (k1 + 9.8) (B = [0, 0, 0, -10]): rule 1
needs k1 < -m g l = -9.8 N m/rad (the loop must out-stiffen gravity), whatever k2.  |2.4222| < 9.8,
so no sign choice makes rule 1 Hurwitz with the digits as extracted (best max Re = +1.3609).  Two
one-change readings repair that (signs of Table I row 8):

(a) labels swapped (K1 <-> K2): both local loops Hurwitz (-0.559, -0.492), the nonlinear loop from
    x0 = [1, 0, 0, 0] converges -- but no common P satisfies (6)-(7);
(b) one lost digit "1" (the extraction drops every "1"), labels as printed: K1 = [-12.4222, -2.287]
    (local loops -0.502, -0.555, converges, no common P) or K1 = [-21.4222, -2.287] (-0.502, -0.555,
    converges, and a common P exists).

The check that decides is the seed's own claim, "with the common matrix P": only (b) with 21.4222
passes it among the one-change readings ((a) with a lost "1" as well, two changes, passes too).  It is
also the reading closest to our homotopy design (rule 1 k1 = -19.2), and the printed full-state gains
K1*, K2* of Step 1 are consistent with the printed labels (with the signs that make each local loop
Hurwitz, a common P of (10)-(11) exists; they need no swap).  The printed P itself (extracted digits,
leading zeros restored) is not a certificate under any reading: no choice of its six off-diagonal
signs and lost leading "1"s on its diagonal makes (6)-(7) hold (best lambda_max > 160).  So the
project settles on reading (b), K1 = [-21.4222, -2.287], K2 = [-24.7666, -2.548].

Table I's iterates are one feasible point each of LMIs with infinitely many solutions (the
seed's solver picks one); what is reproduced is the run: N = 8, lambda_k = k/8, 8 iterations,
no refinement, a verified structured solution at lambda = 1.
"""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import InfeasibleDesign, NotVerified, analyze_quadratic
from tsfuzzy.controllers.lmi.homotopy import full_state_min_trace, partial_state_homotopy
from tsfuzzy.controllers.observer_policy import partial_state_policy
from tsfuzzy.controllers.pdc import PDCPolicy
from tsfuzzy.models.library import get_model
from tsfuzzy.models.plants.flexjoint import FlexJointParams, dynamics, ts_matrices
from tsfuzzy.models.printed.seed001 import K1_FULL_PRINTED, K1_PRINTED, K2_FULL_PRINTED, K2_PRINTED, P_PRINTED


@pytest.fixture(scope="module")
def model():
    return get_model("flexjoint_2rule")


@pytest.fixture(scope="module")
def designs(model):
    fs = full_state_min_trace(model, solver="CLARABEL")
    return fs, partial_state_homotopy(model, measured=[0, 1], N=8, start=fs, solver="CLARABEL")


def _max_re(A, B, k):
    K = np.zeros((1, 4))
    K[0, :2] = k
    return float(np.linalg.eigvals(A + B @ K).real.max())


def test_library_model_is_the_exact_two_rule_model(model):
    A1, A2, B = ts_matrices()
    assert np.array_equal(model.A[0], A1) and np.array_equal(model.A[1], A2)
    assert model.A[0][1, 0] == pytest.approx(7.35) and model.A[0][3, 0] == pytest.approx(73.5)
    assert np.allclose(model.B[:, :, 0], [0, 0, 0, -10])
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.uniform([-3, -3, -3, -3], [3, 3, 3, 3])
        u = rng.uniform(-5, 5)
        mu = model.rule_base.memberships(x)
        assert mu[0] == pytest.approx(math.sin(x[0]) / x[0], rel=1e-12)     # Fig. 2
        xdot = sum(mu[i] * (model.A[i] @ x + model.B[i][:, 0] * u) for i in range(2))
        assert np.allclose(xdot, dynamics(x, u), atol=1e-12)                 # exact on |x1| < pi


def test_table_I_run_8_iterations_at_N_8_and_verified_partial_gains(designs, model):
    fs, d = designs
    hist = d.extras["homotopy"]
    acc = [s for s in hist["steps"] if s["feasible"]]
    assert hist["converged"] and hist["N_final"] == 8 and hist["iterations"] == 8       # Table I: k = 1..8
    assert [s["lambda"] for s in acc] == [k / 8 for k in range(1, 9)]
    K, P = d.gains["K"], d.lyapunov["P"]
    assert np.all(K[:, :, 2:] == 0.0)                                                   # (12)
    # independent numpy check of (6)-(7) at lambda = 1
    def G(i, j):
        return model.A[i] + model.B[i] @ K[j]

    for F in (G(0, 0).T @ P + P @ G(0, 0), G(1, 1).T @ P + P @ G(1, 1),
              (G(0, 1) + G(1, 0)).T @ P + P @ (G(0, 1) + G(1, 0))):
        assert np.linalg.eigvalsh(F)[-1] < -1e-6
    assert np.linalg.eigvalsh(P)[0] > 0 and d.verified
    # the rule with sin x1/x1 = 1 carries a gain beyond m g l, as the resolved labelling requires
    assert K[0, 0, 0] < -9.8
    # and the full-state start satisfies (10)-(11) with min trace(P) under P >= I
    assert fs.verified and np.linalg.eigvalsh(fs.lyapunov["P"])[0] >= 1 - 1e-6


def test_printed_labels_cannot_stabilize_rule_1_swapped_labels_do(model):
    A1, A2, B = model.A[0], model.A[1], model.B[0]
    # the characteristic polynomial's constant term is -150 (k1 + 9.8)
    for k1 in (-20.0, -9.0, 3.0):
        K = np.array([[k1, 1.0, 0, 0]])
        assert np.poly(A1 + B @ K)[-1] == pytest.approx(-150 * (k1 + 9.8), rel=1e-9)
    best_printed = min(max(_max_re(A1, B, s[:2] * K1_PRINTED), _max_re(A2, B, s[2:] * K2_PRINTED))
                       for s in map(np.array, itertools.product((1, -1), repeat=4)))
    rule1_printed = min(_max_re(A1, B, np.array(s) * K1_PRINTED) for s in itertools.product((1, -1), repeat=2))
    assert rule1_printed == pytest.approx(1.3609, abs=1e-3) and best_printed > 0
    # swapped, with Table I row 8's negative signs: both local loops Hurwitz
    assert _max_re(A1, B, -K2_PRINTED) == pytest.approx(-0.5590, abs=1e-3)
    assert _max_re(A2, B, -K1_PRINTED) == pytest.approx(-0.4918, abs=1e-3)


def _nonlinear(K, t_final=10.0):
    from scipy.integrate import solve_ivp

    def f(t, x):
        mu1 = math.sin(x[0]) / x[0] if x[0] != 0 else 1.0
        return dynamics(x, (mu1 * K[0] + (1 - mu1) * K[1]) @ x)
    return solve_ivp(f, (0, t_final), [1.0, 0, 0, 0], rtol=1e-8, atol=1e-10).y[:, -1]


def _K(k_rule1, k_rule2):
    K = np.zeros((2, 1, 4))
    K[0, 0, :2], K[1, 0, :2] = k_rule1, k_rule2
    return K


def test_nonlinear_loop_from_x0_converges_only_with_swapped_labels():
    # printed labels with the signs that make rule 2 Hurwitz: the pendulum does not come up
    x_printed = _nonlinear(_K(-K1_PRINTED, -K2_PRINTED)[:, 0, :])
    assert abs(x_printed[0]) > 1.0
    x_swapped = _nonlinear(_K(-K2_PRINTED, -K1_PRINTED)[:, 0, :])
    assert np.linalg.norm(x_swapped) < 0.05 and abs(x_swapped[0]) < 0.005


def test_printed_digits_are_not_a_common_P_certificate_but_a_lost_leading_1_is(model):
    for K in (_K(-K1_PRINTED, -K2_PRINTED), _K(-K2_PRINTED, -K1_PRINTED)):
        with pytest.raises((InfeasibleDesign, NotVerified)):
            analyze_quadratic(model, K)
    d = analyze_quadratic(model, _K(-K2_PRINTED, -np.array([12.4222, 2.287])))
    assert d.verified


READINGS = {"swapped": (-K2_PRINTED, -K1_PRINTED), "lost 1: 12.4222": (-np.array([12.4222, 2.287]), -K2_PRINTED),
            "lost 1: 21.4222": (-np.array([21.4222, 2.287]), -K2_PRINTED)}


def _common_P(model, K):
    try:
        return analyze_quadratic(model, K, relaxation="tanaka_wang").verified
    except (InfeasibleDesign, NotVerified):
        return False


def test_one_change_readings_and_the_common_P_that_decides(model):
    A1, A2, B = model.A[0], model.A[1], model.B[0]
    expected = {"swapped": (-0.5590, -0.4918, False), "lost 1: 12.4222": (-0.5021, -0.5553, False),
                "lost 1: 21.4222": (-0.5016, -0.5553, True)}
    for name, (k1, k2) in READINGS.items():
        r1, r2, common = expected[name]
        assert _max_re(A1, B, k1) == pytest.approx(r1, abs=1e-3) and _max_re(A2, B, k2) == pytest.approx(r2, abs=1e-3)
        assert np.linalg.norm(_nonlinear(_K(k1, k2)[:, 0, :])) < 0.1, name        # converges from ||x0|| = 1
        assert _common_P(model, _K(k1, k2)) is common, name
    # the settled reading is the closest to our own homotopy gain on rule 1 (k1 = -19.2)
    assert abs(-21.4222 - (-19.21)) < abs(-12.4222 - (-19.21))


def test_printed_full_state_gains_are_consistent_with_the_printed_labels(model):
    """Step 1's K1*, K2* (signs lost): the sign choices that make A_i + B K_i* Hurwitz include all-negative K1*
    and K2* = -[6.8366, 27.489, 6.85, -4.2573]; with those (labels as printed) a common P of (10)-(11) exists."""
    A1, A2, B = model.A[0], model.A[1], model.B[0]
    k1, k2 = -K1_FULL_PRINTED, -K2_FULL_PRINTED * np.array([1, 1, 1, -1])
    assert np.linalg.eigvals(A1 + B @ k1[None]).real.max() < 0 and np.linalg.eigvals(A2 + B @ k2[None]).real.max() < 0
    K = np.stack([k1[None], k2[None]])
    assert _common_P(model, K)
    # with the signs that make rule 2 Hurwitz only one way: (+, -, -, +) on K1* breaks the common P
    assert not _common_P(model, np.stack([(K1_FULL_PRINTED * np.array([1, -1, -1, 1]))[None], k2[None]]))


def test_printed_P_is_no_certificate_under_any_sign_or_lost_leading_one(model):
    k1, k2 = READINGS["lost 1: 21.4222"]
    K = _K(k1, k2)
    G = lambda i, j: model.A[i] + model.B[i] @ K[j]          # noqa: E731
    best = np.inf
    for diag in itertools.product((0.0, 1.0), repeat=4):
        for signs in itertools.product((1, -1), repeat=6):
            P = P_PRINTED.copy()
            P[np.diag_indices(4)] += diag
            iu = np.triu_indices(4, 1)
            P[iu] *= signs
            P[(iu[1], iu[0])] = P[iu]
            if np.linalg.eigvalsh(P)[0] <= 0:
                continue
            F = (G(0, 0).T @ P + P @ G(0, 0), G(1, 1).T @ P + P @ G(1, 1),
                 (G(0, 1) + G(1, 0)).T @ P + P @ (G(0, 1) + G(1, 0)))
            best = min(best, max(np.linalg.eigvalsh(f)[-1] for f in F))
    assert 160 < best < np.inf          # positive definite variants exist; none satisfies (6)-(7)


@pytest.fixture(scope="module")
def mujoco_runs(designs):
    from tsfuzzy.envs import make_env
    fs, d = designs
    out = {}
    for name, pol in (("full", PDCPolicy.from_design(fs)), ("partial", partial_state_policy(d))):
        env = make_env("TSFuzzy/FlexJoint-v0", scenario="seed001", control_dt=0.001, t_final=10.0,
                       params=FlexJointParams(u_max=200.0))
        obs, _ = env.reset(seed=0)
        X, U = [], []
        while True:
            u = pol(obs)
            obs, _, term, trunc, info = env.step(u)
            X.append(info["x"][:4])
            U.append(info["u"][0])
            if term or trunc:
                break
        out[name] = (np.array(X), np.array(U), term)
    return out


def test_mujoco_full_and_partial_state_bring_the_pendulum_up(mujoco_runs):
    for name, (X, U, term) in mujoco_runs.items():
        assert not term, name
        assert np.abs(X[-1]).max() < 5e-3, (name, X[-1])
        assert np.abs(U).max() < 200.0                     # never at the actuator range
    # the partial-state loop settles x1 within 2% in under 5 s (seed-001 scenario, 10 s)
    X = mujoco_runs["partial"][0]
    assert np.abs(X[5000:, 0]).max() < 0.02


def test_partial_state_policy_reads_only_the_measured_entries(designs):
    pol = partial_state_policy(designs[1])
    obs = np.array([0.3, -0.2, 5.0, -7.0])
    u = pol(obs)
    assert np.array_equal(u, pol(np.array([0.3, -0.2, -100.0, 42.0])))
    K = designs[1].gains["K"]
    mu1 = math.sin(0.3) / 0.3
    assert u[0] == pytest.approx((mu1 * K[0, 0, :2] + (1 - mu1) * K[1, 0, :2]) @ obs[:2], rel=1e-12)
    # a measurement wrapper that returns only [x1, x2]
    pol2 = partial_state_policy(designs[1], obs_index=[0, 1])
    assert pol2(obs[:2]) == pytest.approx(u)
    with pytest.raises(ValueError, match="unmeasured"):
        partial_state_policy(designs[0], measured=[0, 1])      # full-state gains


@pytest.mark.slow
def test_design_cli_partial_state(run_cli, tmp_path):
    out = tmp_path / "ps.json"
    r = run_cli("design.py", "flexjoint_2rule", "partial-state", "--measured", "0,1", "--solver", "CLARABEL",
                "--out", out)
    assert r.returncode == 0, r.stderr
    from tsfuzzy.controllers.lmi import DesignResult
    d = DesignResult.load(out)
    assert d.method == "partial-state" and np.all(d.gains["K"][:, :, 2:] == 0)
    r = run_cli("design.py", "flexjoint_2rule", "partial-state", "--measured", "1", "--N-max", "16",
                "--solver", "CLARABEL", "--out", tmp_path / "bad.json")
    assert r.returncode == 2 and "lambda =" in r.stderr and not (tmp_path / "bad.json").exists()
    r = run_cli("design.py", "flexjoint_2rule", "partial-state", "--out", tmp_path / "bad2.json")
    assert r.returncode == 2 and "--measured" in r.stderr
