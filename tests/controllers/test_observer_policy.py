"""Stateful observer-based PDC (controllers/observer_policy.py, controllers/lmi/observer.py) in a plain
loop over env.step, with the env's measurement (noise spec with an output map: position-only outputs + noise)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from tsfuzzy.controllers.lmi import DesignResult
from tsfuzzy.controllers.lmi.homotopy import full_state_min_trace
from tsfuzzy.controllers.lmi.observer import observer_gains, observer_pdc, output_matrix
from tsfuzzy.controllers.observer_policy import ObserverPDCPolicy
from tsfuzzy.models.library import get_model
from tsfuzzy.models.plants.flexjoint import FlexJointParams
from tsfuzzy.models.printed.seed003 import K24  # seed 003 eq. (24): u = K [x; x_r] (one gain for all rules)

DT = 1e-3
NOISE = 1e-3


@pytest.fixture(scope="module")
def flex():
    m = get_model("flexjoint_2rule")
    d = observer_pdc(m, measured=[0, 2], controller=full_state_min_trace(m, solver="CLARABEL"), alpha=2.0,
                     solver="CLARABEL")
    return m, d


def test_observer_lmis_hold_in_numpy(flex):
    m, d = flex
    L, Po = d.gains["L"], d.lyapunov["P_o"]
    C = output_matrix(m, measured=[0, 2])
    a = d.bound["observer_decay_rate"]
    def F(i, j):
        return Po @ (m.A[i] - L[j] @ C[i])

    for i in range(2):
        assert np.linalg.eigvalsh(F(i, i) + F(i, i).T + 2 * a * Po)[-1] < 0
    S = F(0, 1) + F(1, 0)
    assert np.linalg.eigvalsh(S + S.T + 4 * a * Po)[-1] < 0
    # so every frozen error dynamics decays at least at rate alpha
    for i in range(2):
        assert np.linalg.eigvals(m.A[i] - L[i] @ C[i]).real.max() < -a + 1e-9


def _episode(design, seed=0, t_final=10.0, x_hat0=None):
    from tsfuzzy.envs import make_env
    env = make_env("TSFuzzy/FlexJoint-v0", scenario="seed001", control_dt=DT, t_final=t_final,
                   params=FlexJointParams(u_max=200.0), noise={"std": NOISE, "output": [0, 2]})
    pol = ObserverPDCPolicy.from_design(design, dt=DT, measured_index=[0, 1])   # the measured y
    obs, _ = env.reset(seed=seed)
    assert obs.shape == (2,)                  # the policy sees x1 and x3 (+ noise) only
    pol.reset(x_hat0)
    X, E = [], []
    while True:
        u = pol(obs)
        obs, _, term, trunc, info = env.step(u)
        X.append(info["x"][:4])
        E.append(info["x"][:4] - pol.estimate_next)    # estimate_next is at the time of info["x"]
        if term or trunc:
            break
    return np.array(X), np.array(E), term, pol


def test_estimation_error_converges_on_mujoco_within_the_noise_bound(flex):
    m, d = flex
    X, E, term, pol = _episode(d)
    assert not term
    assert np.abs(E[0]).max() > 0.9                 # xhat(0) = 0, x(0) = [1, 0, 0, 0]
    # bound after the transient t0 = 3 s, two parts.  (i) The deterministic decay certified by the
    # LMIs: ||e(t)|| <= sqrt(cond P_o) e^(-alpha t) ||e(0)||.  (ii) The noise: near upright (mu1 ~ 1)
    # e' = (A1 - L1 C) e - L1 n with n white, held over dt; its stationary covariance S solves
    # (A1 - L1 C) S + S (A1 - L1 C)' + L1 W L1' = 0, W = NOISE^2 dt I, and over 7000 samples the
    # largest deviation stays below 6 standard deviations.
    t0, a = 3.0, d.bound["observer_decay_rate"]
    Po = d.lyapunov["P_o"]
    transient = np.sqrt(np.linalg.cond(Po)) * np.exp(-a * t0) * np.linalg.norm(E[0])
    C = output_matrix(m, measured=[0, 2])[0]
    F = m.A[0] - d.gains["L"][0] @ C
    S = solve_continuous_lyapunov(F, -d.gains["L"][0] @ (NOISE ** 2 * DT * np.eye(2)) @ d.gains["L"][0].T)
    bound = 6 * np.sqrt(np.diag(S)) + transient
    late = np.abs(E[int(t0 / DT):]).max(axis=0)
    assert np.all(late < bound), (late, bound)
    assert np.all(late < 0.05)
    # the observer-based loop brings the pendulum up (the min-trace full-state K settles in ~6 s)
    assert np.abs(X[-1000:, 0]).max() < 0.01 and np.abs(X[-1000:]).max() < 0.05
    # reset() starts a new episode from the given estimate
    pol.reset([1.0, 0, 0, 0])
    assert np.array_equal(pol.estimate, [1.0, 0, 0, 0]) and pol.n_calls == 0
    pol(np.array([1.0, 0.0]))                          # estimate: the one u came from (wrapper layout)
    assert np.array_equal(pol.estimate, [1.0, 0, 0, 0]) and not np.array_equal(pol.estimate_next, pol.estimate)


def test_design_file_round_trip_and_policy_errors(flex, tmp_path):
    m, d = flex
    p = d.save(tmp_path / "obs.json")
    d2 = DesignResult.load(p)
    assert np.allclose(d2.gains["L"], d.gains["L"]) and d2.method == "observer-pdc"
    pol = ObserverPDCPolicy.from_design(d2, dt=DT)
    assert pol.measured_index.tolist() == [0, 2]          # entries of a full-state observation
    u = pol(np.array([0.1, 0.0, 0.0, 0.0]))
    assert u.shape == (1,) and np.isfinite(u).all()
    with pytest.raises(ValueError, match="no observer gains"):
        ObserverPDCPolicy.from_design(full_state_min_trace(m, solver="CLARABEL"), dt=DT)
    with pytest.raises(ValueError, match="dt"):
        ObserverPDCPolicy.from_design(d, dt=0.0)
    with pytest.raises(ValueError, match="multiple of the control period"):
        ObserverPDCPolicy(m.rule_base, m.A, m.B, d.extras["C"], d.gains["K"], d.gains["L"], dt=DT,
                          Ad=np.zeros((2, 4, 4)), tau=0.0015)
    with pytest.raises(ValueError, match="shape"):
        ObserverPDCPolicy(m.rule_base, m.A, m.B, d.extras["C"], d.gains["K"], d.gains["L"][:, :, :1], dt=DT)
    with pytest.raises(ValueError, match="measured states"):
        output_matrix(m, measured=[0, 7])
    # a design without its own C falls back to the model's, but not past an output feed-through
    C = d.extras["C"]
    bare = dataclasses.replace(d, extras={k: v for k, v in d.extras.items() if k != "C"}, model=m.with_(C=C))
    assert np.array_equal(ObserverPDCPolicy.from_design(bare, dt=DT).C, C)      # (r, q, n), as the design's
    fed = dataclasses.replace(bare, model=m.with_(C=C, Du=np.zeros((2, 2, 1))))
    with pytest.raises(ValueError, match=r"output channel beyond y = C_i x \(Du\)"):
        ObserverPDCPolicy.from_design(fed, dt=DT)


def test_undetectable_outputs_are_an_infeasible_observer_design():
    # the lee4 example: x4 enters nothing but its own derivative, so (x1, x3) cannot estimate it
    from tsfuzzy.controllers.lmi import InfeasibleDesign
    m = get_model("lee4_4rule")
    with pytest.raises(InfeasibleDesign, match="observer"):
        observer_gains(m, output_matrix(m, measured=[0, 2]), alpha=0.1)


@pytest.mark.slow
def test_design_cli_observer_methods(run_cli, tmp_path):
    import json

    from tsfuzzy.controllers.lmi.observer import SpatialDesign
    from tsfuzzy.controllers.observer_policy import SpatialObserverPolicy
    out = tmp_path / "op.json"
    r = run_cli("design.py", "flexjoint_2rule", "observer-pdc", "--measured", "0,2", "--alpha", "2",
                "--solver", "CLARABEL", "--out", out)
    assert r.returncode == 0, r.stderr
    d = DesignResult.load(out)
    assert d.gains["L"].shape == (2, 4, 2) and d.method == "observer-pdc"
    out2 = tmp_path / "sd.json"
    r = run_cli("design.py", "nerve_hh", "observer-hinf-tracking", "--grid", "3", "--iterations", "0",
                "--solver", "CLARABEL", "--out", out2)
    assert r.returncode == 0, r.stderr
    sd = SpatialDesign.from_dict(json.loads(out2.read_text()))
    assert sd["K"].shape == (2, 5, 3) and sd["G"].shape == (2, 3, 4) and np.isfinite(sd["rho"])
    pol = SpatialObserverPolicy.from_design(sd, dt=0.01)
    assert pol(np.zeros(4 + 3)).shape == (5,)
    r = run_cli("design.py", "flexjoint_2rule", "observer-hinf-tracking", "--out", tmp_path / "bad.json")
    assert r.returncode == 2 and "nerve_hh" in r.stderr and not (tmp_path / "bad.json").exists()


def test_episode_loop_resets_the_observer_and_records_x_hat(flex):
    """envs.run_episode (full-state observation with the env's measurement noise): the observer
    reads obs[[0, 2]] only; x_hat[k] sits beside x[k]."""
    from tsfuzzy.envs import make_env, run_episode
    m, d = flex
    env = make_env("TSFuzzy/FlexJoint-v0", scenario="seed001", control_dt=DT, t_final=6.0, noise=NOISE,
                   params=FlexJointParams(u_max=200.0))
    pol = ObserverPDCPolicy.from_design(d, dt=DT)
    pol.estimate_next = np.ones(4)          # a stale estimate from an earlier episode: reset() clears it
    out = run_episode(env, pol, seed=1)
    assert out["termination"] == "" and out["x_hat"].shape == out["x"][:, :4].shape
    assert np.array_equal(out["x_hat"][0], np.zeros(4))
    err = np.abs(out["x"][:, :4] - out["x_hat"])
    assert err[0].max() > 0.9 and err[-1000:].max() < 0.05


def _l1_norm_delayed_loop(A, B, K1, tau_steps, dt, T=20.0):
    """Peak-to-peak gain max_i sum_j int |h_ij| of delta_u -> x for x' = A x + B (K1 x + delta_u)(t - tau)
    (Euler at dt, the env's step), i.e. ||x_ob - x_sf||_inf <= this * ||K1 eps||_inf for the linear loop."""
    n, m = A.shape[0], B.shape[1]
    H = np.zeros((n, m))
    for j in range(m):
        x = np.zeros(n)
        hist = [np.zeros(m)] * tau_steps
        for k in range(int(T / dt)):
            du = np.eye(m)[j] / dt if k == 0 else np.zeros(m)
            hist.append(K1 @ x + du)
            x = x + dt * (A @ x + B @ hist.pop(0))
            H[:, j] += np.abs(x) * dt
    return H.sum(axis=1)          # per state: sum over inputs


@pytest.mark.slow
def test_manipulator_joint_angles_only_with_noise_and_30ms_delay_vs_state_feedback():
    """Beyond the seeds: seed 003's tracking set-up (30 ms input delay, its disturbances and
    reference, x0 = [0.5, 0, -0.5, 0]) on MuJoCo with gain (24), once with the full (noisy) state
    and once through a T-S observer that reads the two joint angles only (noise std 1e-3 rad) and
    knows the input delay.  Bound: the observer loop is the state-feedback loop plus the input
    disturbance delta_u = -K1 eps (eps = x - xhat) through the delay, so on the linearization at the
    rule-5 centre |e_ob - e_sf|_inf <= G |K1 eps|_inf with G the loop's peak-to-peak gain
    (``_l1_norm_delayed_loop``); after the transient (t >= 10 s) the test asserts
    max |e_ob| <= max |e_sf| + G max |K1 eps| per state."""
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.envs import make_env, run_episode
    m = get_model("two_link_9rule")
    C = output_matrix(m)
    L, Po, _ = observer_gains(m, C, alpha=10.0, solver="CLARABEL")
    K1, K2 = np.tile(K24[:, :4], (9, 1, 1)), np.tile(K24[:, 4:], (9, 1, 1))
    runs = {}
    for name in ("state", "observer"):
        env = make_env("TSFuzzy/TwoLink-v0", scenario="seed003_tracking", control_dt=DT, noise=NOISE)
        if name == "state":
            pol = PDCPolicy(m.rule_base, "tracking_x", K1=K1, K2=K2)
        else:
            pol = ObserverPDCPolicy(m.rule_base, m.A, m.B, C, K1, L, dt=DT, measured_index=[0, 2],
                                    reference_index=[4, 5, 6, 7], K2=K2, law="tracking_x", input_delay=0.030)
        out = run_episode(env, pol, seed=0)
        assert out["termination"] == "", (name, out["termination"])
        runs[name] = out
    late = runs["state"]["t"] >= 10.0
    e_sf = np.abs(runs["state"]["x"][:, :4] - runs["state"]["x_r"])[late].max(axis=0)
    ob = runs["observer"]
    e_ob = np.abs(ob["x"][:, :4] - ob["x_r"])[late].max(axis=0)
    eps = (ob["x"][:, :4] - ob["x_hat"])[late]
    Keps = np.abs(eps @ K24[:, :4].T).max()
    G = _l1_norm_delayed_loop(m.A[4], m.B[4], K24[:, :4], 30, DT)
    bound = e_sf + G * Keps
    print(f"\nmanipulator, t >= 10 s: max|e| state feedback {np.round(e_sf, 4)}, observer {np.round(e_ob, 4)}, "
          f"bound {np.round(bound, 4)} (G = {np.round(G, 4)}, max|K1 eps| = {Keps:.3f})")
    assert np.all(e_ob <= bound), (e_ob, bound)
    assert np.all(e_ob >= 0.5 * e_sf)                 # the comparison is not vacuous: same order
    assert np.abs(eps[:, [0, 2]]).max() < 0.05        # the measured angles are estimated closely
