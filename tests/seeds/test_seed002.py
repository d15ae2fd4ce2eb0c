"""Seed 002 (Chang & Chen 2010): Hodgkin-Huxley fibre, fuzzy-spatial model, observer-based H-inf tracking.

Published: A1 = -0.8089, A2 = -2.6473, sigma = 1.67e-2 (Sec. V), rho0 = 0.0440 (eq. 37), N = 10,
dx = 0.1111.  A1 is reproduced as the secant f(-5)/(-5) of the printed f.  A2 and sigma are not:
the same secant at the other operating point (30 mV) is -11.901; -2.6473 is the secant at 9.665 mV,
and with the printed A1, A2 no membership in [0, 1] brings the fuzzy model within 9.25 |y| of
f(30) -- the printed sigma = 1.67e-2 cannot follow from the printed f.  rho0 is not reproduced
(our alternating LMI design certifies rho = 11.84 on the printed model, N = 10, 3 alternations;
scripts/seed002_nerve.py).  It cannot follow from (27) with R_1 = 1: a gain-independent lower bound
(reference channel at the vertex mu = muhat = (0, 1)) is 0.0886 with (23)'s weight dx; the seed's own
simulated ratio 0.01712 exceeds its rho0^2 = 0.001936.  Theorem 5's (36) (controllers/lmi/
spatial_tracking.py): infeasible for M >= 2 with Lemma 3's identity form of Xi; with Appendix B's
printed Xi, rho = 42.47 at N = 3 (slow test) and 44.53 at N = 10, varsigma = 10 (script).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from tsfuzzy.models.plants.nerve_hh import (
    NerveHH,
    NerveHHParams,
    approximation_bound,
    grid,
    ionic_current,
    laplacian,
    patch_influence,
    point_sampling,
    secant_models,
    spatial_model,
    truncation_check,
)
from tsfuzzy.models.printed.seed002 import PRINTED as S002


def test_local_model_A1_reproduced_A2_and_sigma_inconsistent_with_printed_f():
    A = secant_models()
    assert A[0] == pytest.approx(S002["A1"], abs=5e-5)
    assert A[1] == pytest.approx(-11.9012, abs=1e-3)
    y_star = brentq(lambda y: ionic_current(y) / y - S002["A2"], 5.0, 9.9)
    assert y_star == pytest.approx(9.665, abs=2e-3)          # where the printed A2 is a secant
    b = approximation_bound([S002["A1"], S002["A2"]])
    assert b["sigma"] >= 9.25 and b["argmax_y"] == pytest.approx(30.0)
    assert b["sigma"] / S002["sigma"] > 500
    # f(0, 0) = 0 of eq. (1) holds up to the rounding of V_leak
    assert abs(ionic_current(0.0)) == pytest.approx(4.22e-3, abs=1e-4)


def test_finite_difference_operators_and_seed_grid():
    x, dx = grid(10, "neumann")
    assert dx == pytest.approx(0.1111, abs=1e-4) and x[0] == 0 and x[-1] == pytest.approx(1.0)
    L = laplacian(10, "neumann")
    assert np.allclose(L @ np.ones(10), 0)                   # y_x = 0: constants are steady
    k = np.arange(1, 10)
    ev = np.sort(np.linalg.eigvals(L).real)[::-1][1:]
    assert np.allclose(np.sort(-4 * np.sin(k * np.pi * dx / 2) ** 2 / dx ** 2)[::-1], ev)
    xd, dxd = grid(9, "dirichlet")
    Ld = laplacian(9, "dirichlet")
    f = np.sin(np.pi * xd)
    assert np.allclose(Ld @ f, -4 * np.sin(np.pi * dxd / 2) ** 2 / dxd ** 2 * f)
    # O(dx^2): the truncation error of the slowest modes falls 4x when dx halves
    e1 = truncation_check(11, modes=2, tol=1.0)
    e2 = truncation_check(21, modes=2, tol=1.0)
    assert e1 / e2 == pytest.approx(4.0, rel=0.05)


def test_grid_too_coarse_and_points_outside_the_fibre_are_errors():
    with pytest.raises(ValueError, match="grid too coarse"):
        spatial_model(NerveHHParams(n_grid=10), check_modes=3, tol=0.05)
    spatial_model(NerveHHParams(n_grid=31), check_modes=3, tol=0.05)
    with pytest.raises(ValueError, match=r"sensors at x = \[1.2\] lie outside"):
        NerveHH(NerveHHParams(sensors=(0.2, 0.4, 0.6, 1.2)))
    with pytest.raises(ValueError, match="actuators"):
        NerveHH(NerveHHParams(actuators=(-0.1, 0.3, 0.5, 0.7, 0.9)))
    with pytest.raises(ValueError, match="at least 3 nodes"):
        grid(2)


def test_influence_functions():
    # patches conserve their integral (g times the patch width) on any grid that resolves them
    for n in (10, 19, 37):
        x, dx = grid(n)
        B = patch_influence([0.3, 0.5], n, gain=200.0)
        cell = np.minimum(x + dx / 2, 1) - np.maximum(x - dx / 2, 0)
        assert np.allclose(cell @ B, 200.0 / 9.0)
    # on the seed grid a point on a node with the seed's cell is g at that node (eq. (10))
    B = patch_influence([1 / 3], 10, gain=200.0)
    assert B[3, 0] == pytest.approx(200.0) and np.count_nonzero(np.round(B, 12)) == 1
    # sensors interpolate: exact on linear profiles
    C = point_sampling([0.2, 0.4, 0.6, 0.8], 10)
    x, _ = grid(10)
    assert np.allclose(C @ (3 * x - 1), 3 * np.array([0.2, 0.4, 0.6, 0.8]) - 1)


@pytest.fixture(scope="module")
def small_design():
    from tsfuzzy.controllers.lmi.observer import observer_hinf_tracking
    sm = spatial_model(NerveHHParams(n_grid=4), A_local=[S002["A1"], S002["A2"]])
    sm.sigma = S002["sigma"]
    return sm, observer_hinf_tracking(sm, iterations=1, k0=20.0, gain_bound=200.0)


def test_observer_tracking_design_certifies_27_at_every_membership(small_design):
    from tsfuzzy.controllers.lmi.observer import tracking_condition
    sm, d = small_design
    rho = [h["rho"] for h in d["history"]]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(rho, rho[1:]))        # alternation never loses
    assert np.isfinite(d["rho"]) and d["rho"] == rho[-1]
    rng = np.random.default_rng(3)
    worst = -np.inf
    for k in range(60):
        mu, mh = rng.uniform(size=sm.N), rng.uniform(size=sm.N)
        if k < 4:   # uniform vertices
            mu, mh = np.full(sm.N, float(k & 1)), np.full(sm.N, float(k >> 1))
        worst = max(worst, tracking_condition(sm, d["P"], d["K"], d["G"], d["xi"], d["rho2"],
                                              np.c_[mu, 1 - mu], np.c_[mh, 1 - mh]))
    assert worst < 0
    # and a smaller rho fails the same condition somewhere (the bound is tight for this P, gains)
    assert tracking_condition(sm, d["P"], d["K"], d["G"], d["xi"], 1e-4 * d["rho2"],
                              np.full((sm.N, 2), 0.5), np.full((sm.N, 2), 0.5)) > 0


def test_env_observation_is_sensors_plus_noise_and_state_is_in_info():
    import gymnasium as gym

    from tsfuzzy import envs  # noqa: F401
    env = gym.make("TSFuzzy/NerveHH-v0", render_mode="rgb_array").unwrapped
    obs, info = env.reset(seed=0)
    assert obs.shape == (4 + 10,) and env.obs_slices["z"] == slice(0, 4)
    for _ in range(20):
        obs, _, term, trunc, info = env.step(np.full(5, 2.0))
    z = env.C @ info["x"] + np.array([0, 1, 0, 1]) * math.sin(info["t"])
    assert np.allclose(obs[:4], z) and np.allclose(obs[4:], info["x_r"])
    assert info["x"].shape == (10,) and not term
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8 and img.std() > 0
    with pytest.raises(ValueError, match="stability bound"):
        gym.make("TSFuzzy/NerveHH-v0", params={"n_grid": 41}, physics_dt=0.01)
    # the default step follows the grid: stable RK4 on a fine grid
    env41 = gym.make("TSFuzzy/NerveHH-v0", params={"n_grid": 41}).unwrapped
    assert env41.physics_dt <= env41.plant.stable_step()


def test_observer_based_loop_on_the_env(small_design):
    """The N = 4 design on a 4-node fibre, noise and disturbance off: the estimation error of
    the fuzzy observer (18) converges and the loop stays in the domain."""
    import gymnasium as gym

    from tsfuzzy import envs  # noqa: F401
    from tsfuzzy.controllers.observer_policy import SpatialObserverPolicy
    sm, d = small_design
    env = gym.make("TSFuzzy/NerveHH-v0", params={"n_grid": 4, "u_max": 1e7}, control_dt=0.01,
                   noise_signal=lambda t: 0.0, disturbance=None, t_final=12.0).unwrapped
    env.noise_signal = None
    pol = SpatialObserverPolicy(sm, d["K"], d["G"], dt=env.control_dt, x_env=env.x_nodes)
    obs, info = env.reset(seed=0)
    pol.reset(np.full(4, 3.0))           # a wrong initial estimate
    E = []
    while True:
        u = pol(obs)
        obs, _, term, trunc, info = env.step(u)
        E.append(np.abs(info["x"] - pol.estimate_next).max())
        if term or trunc:
            break
    assert not term, info["termination"]
    E = np.array(E)
    e0 = 3.0                             # |x(0) - xhat(0)|: y(x, 0) = 0
    assert E[-1] < 0.05 * e0 and E[len(E) // 2:].max() < 0.5 * e0


def test_state_delay_terms_of_eq_27_are_certified():
    """The fibre has no delayed term; with A_tau,i = (-0.2, -0.4) and sigma_tau = 0.01 the design
    adds the Lyapunov-Krasovskii Q of eq. (26) and the check of (27) with its delay blocks holds."""
    from tsfuzzy.controllers.lmi.observer import observer_hinf_tracking, tracking_condition
    sm = spatial_model(NerveHHParams(n_grid=3), A_local=[S002["A1"], S002["A2"]])
    sm.sigma, sm.A_delay, sm.sigma_tau = S002["sigma"], np.array([-0.2, -0.4]), 0.01
    d = observer_hinf_tracking(sm, iterations=0, k0=20.0, gain_bound=200.0)
    assert d["Q"] is not None and np.linalg.eigvalsh(d["Q"])[0] > 0
    rng = np.random.default_rng(5)
    for _ in range(30):
        mu, mh = rng.uniform(size=3), rng.uniform(size=3)
        assert tracking_condition(sm, d["P"], d["K"], d["G"], d["xi"], d["rho2"], np.c_[mu, 1 - mu],
                                  np.c_[mh, 1 - mh], Q=d["Q"]) < 0


# ---- rho0 = 0.0440 of eq. (37): a gain-independent lower bound (controllers/lmi/spatial_tracking.py) ----
# Theorem 5's LMI (36) is sufficient for (27) at every membership pair, so rho0 >= the smallest rho
# for which (27) holds at the vertex mu = muhat = (0, 1) with ANY gains.  There (27) implies
# ||R (jw - A)^-1 [I, B_v]|| < rho, and its reference channel (r, 200-gain patches at 0.3 and 0.7)
# cannot be tracked by the five patch actuators better than the projection bound.
_OM = np.array([0.0, 0.1, 1.0, 10.0, 100.0])


def _printed(n=10):
    sm = spatial_model(NerveHHParams(n_grid=n), A_local=[S002["A1"], S002["A2"]])
    sm.sigma = S002["sigma"]
    return sm


def test_rho0_0440_is_below_a_gain_independent_lower_bound_of_27():
    from tsfuzzy.controllers.lmi.spatial_tracking import tracking_lower_bound
    sm = _printed()                                    # N = 10, dx = 0.1111 as printed, R_1 = R_2 = 1
    b = tracking_lower_bound(sm, weight="dx", omegas=_OM)          # R_1 = diag(dx R_1) as in (23)
    assert b["bound"] == pytest.approx(0.088568, rel=1e-4)
    assert b["reference"]["membership"] == [0.0, 1.0] and b["reference"]["omega"] == 0.0
    assert b["estimation"]["value"] == pytest.approx(3.9597e-3, rel=1e-3)   # the e channel is weak
    assert b["bound"] > 2.0 * S002["rho0"]                   # printed rho0 cannot satisfy (27), hence not (36)
    # rho0 = 0.0440 would need R_1 <= 0.0440 / 0.08857 = 0.497 (R_1, R_2 are not printed)
    assert S002["rho0"] / b["bound"] == pytest.approx(0.4968, abs=1e-3)
    # with the 1-D Riemann weight sqrt(dx) (observer._weights) and on the secant model (A_2 = -11.90)
    assert tracking_lower_bound(sm, weight="sqrt_dx", omegas=_OM)["bound"] == pytest.approx(0.26570, rel=1e-4)
    assert tracking_lower_bound(spatial_model(NerveHHParams(n_grid=10)), omegas=_OM)["bound"] == \
        pytest.approx(0.46688, rel=1e-4)
    # interior memberships (same at every node) do not raise it: the vertex (0, 1) is the worst
    mus = np.c_[np.linspace(0, 1, 6), 1 - np.linspace(0, 1, 6)]
    assert tracking_lower_bound(sm, memberships=mus, omegas=_OM)["bound"] == pytest.approx(b["bound"], rel=1e-12)


def test_seed_simulated_ratio_0_01712_is_not_below_rho0_squared():
    """Sec. V prints int ||R ybar||^2 / int ||v||^2 = 0.01712 < rho0^2 = 0.0440^2; but 0.0440^2 =
    0.001936, so the printed ratio exceeds the certified bound (24) by 8.8x (y(0) = 0: V(0) = 0);
    it would need the truncation energy int ||O(dx^2)||^2 >= 7.8 int ||v||^2.  The printed ratio alone
    implies rho >= 0.1308, itself above 0.0440 and consistent with the lower bound 0.0886."""
    assert S002["rho0"] ** 2 == pytest.approx(1.936e-3)
    assert S002["ratio"] / S002["rho0"] ** 2 == pytest.approx(8.843, abs=1e-3)
    assert math.sqrt(S002["ratio"]) == pytest.approx(0.13084, abs=1e-5)


def test_reading_B_printed_0_0440_is_rho0_squared_and_consistent():
    """Reading B (the project's): (37) minimizes rho^2, so the printed "rho0 = 0.0440" is rho0^2, rho0 = 0.2098.
    Then the gain-independent lower bound 0.0886 (R1 = R2 = 1, weight dx) is met (0.2098 > 0.0886) and the
    printed simulated ratio 0.01712 < 0.0440 holds; reading A (rho0 = 0.0440) breaks both."""
    from tsfuzzy.controllers.lmi.spatial_tracking import tracking_lower_bound
    b = tracking_lower_bound(_printed(), weight="dx", omegas=_OM)["bound"]
    rho0_b = math.sqrt(S002["rho0"])
    assert rho0_b == pytest.approx(0.20976, abs=1e-5)
    assert b < rho0_b and S002["ratio"] < rho0_b ** 2                # reading B: consistent
    assert not (b < S002["rho0"]) and not (S002["ratio"] < S002["rho0"] ** 2)    # reading A: neither holds


def test_lower_bound_holds_for_concrete_gains_and_the_alternating_design(small_design):
    """Independent check of the bound: the frozen closed loop of (22) with any stabilizing gains has
    ||R (jw - A)^-1 [I, B_v]|| >= the bound at the same w and vertex; and the alternating design's
    certified rho (R_1 = R_2 = 1, sqrt(dx) weights) exceeds both."""
    from tsfuzzy.controllers.lmi.spatial_tracking import frozen_hinf_gain, tracking_lower_bound
    sm = _printed()
    rng = np.random.default_rng(11)
    for k0 in (0.0, 5.0, 50.0, 500.0):
        K = np.stack([-k0 * sm.B.T + rng.normal(scale=0.3, size=sm.B.T.shape) for _ in range(2)])
        G = np.stack([-k0 * sm.C.T + rng.normal(scale=0.3, size=sm.C.T.shape) for _ in range(2)])
        for mu in ([1.0, 0.0], [0.0, 1.0]):
            g = frozen_hinf_gain(sm, K, G, mu, omegas=_OM)["per_omega"]
            for w, gw in zip(_OM, g):
                lb = tracking_lower_bound(sm, memberships=[mu], omegas=[w])["bound"]
                assert gw >= lb * (1 - 1e-9), (k0, mu, w)
    sm4, d = small_design
    for mu in ([1.0, 0.0], [0.0, 1.0]):
        g = frozen_hinf_gain(sm4, d["K"], d["G"], mu, weight="sqrt_dx", omegas=_OM)["value"]
        lb = tracking_lower_bound(sm4, weight="sqrt_dx", memberships=[mu], omegas=_OM)["bound"]
        assert lb <= g < d["rho"]


def test_lower_bound_rejects_bad_input():
    from tsfuzzy.controllers.lmi.spatial_tracking import frozen_hinf_gain, tracking_lower_bound
    sm = _printed(4)
    with pytest.raises(ValueError, match="weight must be"):
        tracking_lower_bound(sm, weight="dx2")
    with pytest.raises(ValueError, match="R1 must be"):
        tracking_lower_bound(sm, R1=-1.0)
    with pytest.raises(ValueError, match="memberships must be"):
        tracking_lower_bound(sm, memberships=[[0.7, 0.7]])
    with pytest.raises(ValueError, match="omegas must be"):
        tracking_lower_bound(sm, omegas=[-1.0])
    K = np.zeros((2, 5, 4))
    G = np.zeros((2, 4, 4))
    K[:, 0, 0] = 1e4                                   # positive feedback at node 0: unstable
    with pytest.raises(ValueError, match="not Hurwitz"):
        frozen_hinf_gain(sm, K, G, [1.0, 0.0])


# ---- Theorem 5, LMI (36): controllers.lmi.spatial_tracking.theorem5_lmi ----
def _lifted(sm, K, G, P11, P12, P33, rng, w3_diagonal_only=False):
    """Lifted (11)/(22) matrices of Lemma 3 (Appendix B) with a random relaxation Xi, and P-bar."""
    from tsfuzzy.controllers.lmi.spatial_tracking import _bmat, _null_relaxation
    N = sm.N
    a, I, Z = sm.A_local, np.eye(N), np.zeros((N, N))
    pairs = [(0, 0), (0, 1), (1, 0), (1, 1)]
    L = 5
    Bt = np.vstack([np.zeros_like(sm.B), sm.B])
    e11 = {(0, 0): np.block([[sm.A_R, Z], [Z, Z]])}
    e12, e21, e22 = {}, {}, {}
    for k, (i1, i2) in enumerate(pairs, 1):
        e11[(k, 0)] = np.block([[Z, Z], [Z, a[i1] * I + sm.T]])
        e11[(0, k)] = Bt @ np.hstack([-K[i2], K[i2]])
        e12[(0, k)] = Bt @ (-K[i2])
        e21[(k, 0)] = np.hstack([Z, (a[i1] - a[i2]) * I])
        e22[(k, 0)] = a[i2] * I + sm.T + G[i2] @ sm.C
    for e, n, nm in ((e11, 2 * N, "x"), (e22, N, "y")):
        xi, _ = _null_relaxation(None, nm, L, lambda _n: rng.normal(size=(n, n)), w3_diagonal_only)
        for key, E in xi.items():
            e[key] = e.get(key, 0) + E
    r1, r2 = [2 * N] * L, [N] * L
    A = np.block([[_bmat(e11, r1, r1), _bmat(e12, r1, r2)], [_bmat(e21, r2, r1), _bmat(e22, r2, r2)]])
    Pa = np.block([[P11, P12], [P12, P11]])
    Pbar = np.block([[np.kron(np.eye(L), Pa), np.zeros((L * 2 * N, L * N))],
                     [np.zeros((L * N, L * 2 * N)), np.kron(np.eye(L), P33)]])
    return A, Pbar


def test_lemma3_lifting_and_why_the_identity_form_of_31_and_36_is_infeasible():
    """M' (A + Xi) M reproduces A(mu, muhat) of (22) at random memberships; and on the lifted
    subspace {u_0 = 0, sum_k u_k = 0} (dimension (M^2 - 1) 3N) the quadratic form of Pi_11 in (31)
    is exactly 0 for any P, K_i, G_i, Xi -- so (31) < 0, and (36) which implies it, is infeasible for
    M >= 2 when Xi satisfies Lemma 3's identity M' Xi M = 0."""
    from tsfuzzy.controllers.lmi.observer import tracking_condition  # noqa: F401  (same eq. (22) source)
    sm = _printed(4)
    N = sm.N
    rng = np.random.default_rng(2)
    K = [rng.normal(size=(5, N)) for _ in range(2)]
    G = [rng.normal(size=(N, 4)) for _ in range(2)]
    P11, P12, P33 = (np.diag(rng.uniform(1, 2, N)) for _ in range(3))
    P12 = 0.3 * P12
    A, Pbar = _lifted(sm, K, G, P11, P12, P33, rng)
    for _ in range(5):
        mu, mh = rng.uniform(size=N), rng.uniform(size=N)
        MU, MH = np.c_[mu, 1 - mu], np.c_[mh, 1 - mh]
        Mk = [np.diag(MU[:, i1] * MH[:, i2]) for i1, i2 in [(0, 0), (0, 1), (1, 0), (1, 1)]]
        M11 = np.vstack([np.eye(2 * N)] + [np.kron(np.eye(2), m) for m in Mk])
        M22 = np.vstack([np.eye(N)] + Mk)
        Mb = np.block([[M11, np.zeros((M11.shape[0], N))], [np.zeros((M22.shape[0], 2 * N)), M22]])
        Am, Ah = np.diag(MU @ sm.A_local), np.diag(MH @ sm.A_local)
        BK = sm.B @ sum(K[i] @ np.diag(MH[:, i]) for i in range(2))
        Gm = sum(np.diag(MH[:, i]) @ G[i] for i in range(2))
        Z = np.zeros((N, N))
        A22 = np.block([[sm.A_R, Z, Z], [-BK, Am + sm.T + BK, -BK], [Z, Am - Ah, Ah + sm.T + Gm @ sm.C]])
        assert np.allclose(Mb.T @ A @ Mb, A22, atol=1e-10)
        assert np.allclose(Pbar @ Mb, Mb @ np.block([[np.block([[P11, P12], [P12, P11]]), np.zeros((2 * N, N))],
                                                     [np.zeros((N, 2 * N)), P33]]))          # Lemma 4
    # the null subspace: zero first block, lifted blocks summing to zero, in (11) and (22) parts
    L = 5
    for _ in range(5):
        u11 = rng.normal(size=(L, 2 * N))
        u11[0] = 0
        u11[1:] -= u11[1:].mean(axis=0)
        u22 = rng.normal(size=(L, N))
        u22[0] = 0
        u22[1:] -= u22[1:].mean(axis=0)
        u = np.concatenate([u11.ravel(), u22.ravel()])
        Pi11 = Pbar @ A + A.T @ Pbar            # H' (...) H and P H' H P vanish there too (H u = 0)
        assert abs(u @ Pi11 @ u) < 1e-9 * (u @ u)
    # Appendix B as printed (-Xi_3 only in the diagonal blocks): not an identity
    A_p, _ = _lifted(sm, K, G, P11, P12, P33, np.random.default_rng(2), w3_diagonal_only=True)
    assert not np.allclose(Mb.T @ A_p @ Mb, A22, atol=1e-6)


@pytest.mark.slow
def test_theorem5_printed_form_is_feasible_on_a_coarse_grid_and_certifies_27():
    """(36) with Appendix B's printed Xi (He(Xi_3) >= 0, so (36) still implies (27)) on the printed
    model, N = 3, varsigma = 3: feasible; the gains satisfy (27) at random memberships (checked with
    observer.tracking_condition, eq. (22) built directly); rho above the lower bound (the identity
    form's infeasibility: the structural test above)."""
    from tsfuzzy.controllers.lmi.observer import tracking_condition
    from tsfuzzy.controllers.lmi.spatial_tracking import theorem5_lmi, tracking_lower_bound
    sm = _printed(3)
    d = theorem5_lmi(sm, varsigma=3.0, lemma3="printed")
    assert d["rho"] == pytest.approx(42.47, rel=2e-2)
    assert 0 < d["xi"] < 2 and 0 < d["xi2"] < 2                     # Remark 11
    assert d["rho"] > tracking_lower_bound(sm)["bound"]
    rng = np.random.default_rng(7)
    w = math.sqrt(sm.dx)                                             # (23)'s dx R_1 in _weights' sqrt(dx) form
    for _ in range(40):
        mu, mh = rng.uniform(size=3), rng.uniform(size=3)
        assert tracking_condition(sm, d["P"], d["K"], d["G"], d["xi"], d["rho2"], np.c_[mu, 1 - mu],
                                  np.c_[mh, 1 - mh], R1=w, R2=w) < 0
    # the identity form's infeasibility is structural (the lifted null subspace, shown in numpy by
    # test_lemma3_lifting_and_why_the_identity_form_of_31_and_36_is_infeasible); the engine's own
    # Farkas certificate of it at N = 3 does not reach the accepted backward error (3.6e-8 > 1e-9)
    # after 800 s of phase-1 refinements on a CI machine, so it is not asked for here
    with pytest.raises(ValueError, match="lemma3 must be"):
        theorem5_lmi(sm, lemma3="both")
