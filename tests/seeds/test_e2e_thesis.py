"""Thesis Sec. 3.5.1 (9-rule manipulator, guaranteed-cost tracking, Theorem 3.2) and Sec. 3.5.2
(cart-pole, robust guaranteed cost, Theorem 3.4) on MuJoCo, certificate against measurement.

The J0 certificate (eq. 3.15/3.30) holds for any initial state: J(T) <= x_bar(0)' P x_bar(0)
+ a^2 int_0^T r'r dt; the testbed recomputes it for the run.  1 ms physics and control.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.envs.config import EpisodeConfig

UNSATURATED = {"u1_max": 1e6, "u2_max": 1e6}


@pytest.fixture
def _gc(gc_design, episode):
    def run(**kw):
        cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", **kw)
        return episode(cfg, gc_design)
    return run


def test_sec_3_5_1_tracking_error_after_transient_and_certificate_holds(_gc, gc_design):
    """Reference eq. 3.54/3.55 from x(0) = [0.5, 0, -0.5, 0], x_r(0) = [-0.5, 0, 0.5, 0], 30 s, the
    env's torque limits 25/15 N m.  Measured: max |e_i| for t >= 7.5 s = [0.0029 rad, 0.0063 rad/s,
    0.0055 rad, 0.0095 rad/s] (reference amplitude 1.13 rad); J = 2.53e5 <= J0 = 9.74e7.  The
    limits clip the command in 4.5% of the steps, so the certificate holds without applying."""
    traj, met = _gc()
    assert traj["termination"] == "" and met["completed"] and met["converged"]
    assert met["transient"] == pytest.approx(7.5)
    late = met["error_after_transient_per_state"]
    assert late[0] < 0.005 and late[2] < 0.008            # joint angles, rad
    assert late[1] < 0.01 and late[3] < 0.015             # rates, rad/s
    assert np.abs(traj["x_r"][:, 0]).max() > 1.1          # a real excursion, not a near-zero reference
    c = met["certificate"]
    assert c["kind"] == "J0" and c["holds"] is True
    assert c["measured"] == pytest.approx(met["cost_J"])  # J with the design's Q = 25e3 I, R = 0.5 I
    assert 1e5 < c["measured"] < 1e6 and c["bound"] > 50 * c["measured"]
    assert not c["applies"] and any("saturation" in r for r in c["reasons"])
    # from the design's own x(0), x_r(0) and horizon the recomputed bound is the design's J0
    d = gc_design
    assert c["r_energy"] == pytest.approx(1920.0, rel=1e-9)          # int_0^30 64 dt
    assert c["bound"] == pytest.approx(d.bound["J0_tight"], rel=1e-9)
    assert c["bound"] <= d.bound["value"]


def test_sec_3_5_1_unsaturated_certificate_applies_and_holds(_gc):
    """Without torque limits (the thesis's Sec. 3.5.1 states none) every hypothesis holds:
    measured J = 3.91e5 <= J0 = 9.74e7, peak torques 1899 / 835 N m."""
    traj, met = _gc(params=UNSATURATED)
    c = met["certificate"]
    assert c["applies"], c["reasons"]
    assert c["holds"] and c["measured"] < 0.01 * c["bound"]
    assert met["saturated_steps"] == 0 and met["max_abs_u"] > 500
    assert met["error_after_transient"] < 0.015


def test_certificate_is_recomputed_for_another_initial_state_and_horizon(_gc, gc_design):
    """x(0) = [0.3, 0, 0.2, 0], 12 s: bound = x_bar(0)' P x_bar(0) + a^2 * 64 * 12, checked by hand."""
    traj, met = _gc(x0=[0.3, 0.0, 0.2, 0.0], t_final=12.0, params=UNSATURATED)
    d = gc_design
    c = met["certificate"]
    xb = np.concatenate([[0.3, 0.0, 0.2, 0.0], [-0.5, 0.0, 0.5, 0.0]])
    expect = float(xb @ d.lyapunov["P"] @ xb) + d.bound["a2"] * 64.0 * 12.0
    assert c["bound"] == pytest.approx(expect, rel=1e-9)
    assert c["applies"] and c["holds"]


@pytest.mark.parametrize("control_dt, ok", [(0.001, True), (0.005, True), (0.020, False)])
def test_control_period_sampled_data_limit(control_dt, ok, _gc):
    """Why the testbed holds the input for one 1 ms physics step by default: the gains are of
    order 1e3.  Measured (unsaturated): 1 and 5 ms track alike (late error 0.0095), 20 ms
    diverges (leaves the domain at 10.8 s) and J = 1.19e8 exceeds the bound 3.57e7 of that run
    -- reported as not applicable (a 20 ms hold is not the continuous-time loop)."""
    traj, met = _gc(control_dt=control_dt, params=UNSATURATED)
    c = met["certificate"]
    if ok:
        assert met["converged"] and met["error_after_transient"] < 0.015
        assert c["holds"]
        assert c["applies"] == (control_dt == 0.001)
    else:
        assert met["diverged"] and traj["termination"].startswith("domain")
        # the sampled-data check (controllers.sampled) of the 20 ms hold: not certified for these gains
        assert not c["applies"] and any(r.startswith("control period 20 ms") for r in c["reasons"]), c["reasons"]
        assert c["holds"] is False


def test_mass_perturbation_is_covered_by_the_certified_mass_margin_not_by_the_nominal_theorem(_gc):
    """m2 x 1.1: the nominal Theorem 3.2 design no longer covers the plant, but the certified
    link2 mass margin of its gains (Thm 4.1 over the box, 3.758; controllers.coverage) does, so the
    masses are no broken hypothesis; the torque limits still are.  The loop still tracks (15 s:
    measured late error 0.0094, J = 2.49e5 below the run's J0 = 4.91e7)."""
    traj, met = _gc(mass_scale={"link2": 1.1}, t_final=15.0)
    c = met["certificate"]
    assert not any("m2 = 1.1" in r for r in c["reasons"]) and any("saturation" in r for r in c["reasons"])
    cov = [r for r in c["covered_by"] if r.startswith("link2 mass scale 1.1 within the certified [1, ")]
    assert len(cov) == 1 and 3.0 < float(cov[0].split("[1, ")[1].split("]")[0]) < 4.0, c["covered_by"]
    assert met["converged"] and met["error_after_transient"] < 0.015 and c["holds"]


def test_sec_3_5_2_cartpole_robust_design_tracks_eq_3_59_under_mass_schedule(cartpole_design, episode):
    """Theorem 3.4 (Table 3.1 weights Q = 1e5 I, R = 1), m(t) = 2.5 + 0.5 sin^2 5t,
    M(t) = 9 + sin 4t, x(0) = [pi/3, 0], eq. (3.59), 20 s.  Measured for t >= 5 s:
    |e1| <= 0.0711 rad, |e2| <= 0.0957 rad/s, against a reference of amplitude 1.18 rad.

    The seed's set-up cannot stay inside the model's domain |x1| <= pi/3, |x2| <= 4: the
    reference itself swings to +-1.18 rad (|H(j1)| 5 = 5/|3 + 3j|), and the transient from
    pi/3 reaches x2 = -4.8 rad/s.  With the model's domain as termination the episode ends at
    68 ms (asserted below), so the scenario terminates only when the pole falls (|x1| > pi/2);
    the certificate (J = 8.4e5 <= J0 =
    5.26e7) then holds but does not apply (domain, 64 saturated steps at |u| = 1000 N).  The
    scheduled masses stay in the model's ranges m in [2, 3], M in [8, 10]: no mass reason."""
    d = cartpole_design
    assert d.theorem.startswith("Theorem 3.4")
    cfg = EpisodeConfig("TSFuzzy/CartPole-v0", scenario="thesis_3.5.2")
    traj, met = episode(cfg, d, transient=5.0)
    assert traj["termination"] == "" and met["completed"]
    late = met["error_after_transient_per_state"]
    assert late[0] < 0.08 and late[1] < 0.11
    assert np.abs(traj["x_r"][:, 0]).max() == pytest.approx(5 / math.hypot(3, 3), rel=0.01)
    assert met["converged"] and not met["diverged"]
    m = traj["masses"]
    names = list(traj["mass_names"])
    pole, cart = m[:, names.index("pole")], m[:, names.index("cart")]
    assert pole.min() == pytest.approx(2.5, abs=1e-3) and pole.max() == pytest.approx(3.0, abs=1e-3)
    assert cart.min() == pytest.approx(8.0, abs=1e-3) and cart.max() == pytest.approx(10.0, abs=1e-3)
    c = met["certificate"]
    assert c["holds"] and c["measured"] < 0.05 * c["bound"]
    assert not c["applies"]
    assert any("domain" in r for r in c["reasons"]) and not any("mass" in r for r in c["reasons"])
    # with the model's operating domain (Sec. 2.5.1) as termination, the run ends in the first transient
    model_domain = [[-math.pi / 3, math.pi / 3], [-4.0, 4.0]]
    traj2, met2 = episode(EpisodeConfig("TSFuzzy/CartPole-v0", scenario="thesis_3.5.2",
                                                extra={"domain": model_domain}), d)
    assert traj2["termination"].startswith("domain: x2") and traj2["t"][-1] < 0.1
    assert met2["diverged"] and met2["divergence_reason"].startswith("domain")


@pytest.mark.long
def test_fig_3_7_reference_3_56_tracks_on_mujoco(episode):
    """Fig. 3.7: Theorem 3.2 (Q = 25e3 I, R = diag(0.5, 0.5)) designed for the reference model (3.56)/(3.57)
    (preset eq3.56, x_r(0) of Sec. 3.5.1), on MuJoCo under the 25/15 N m limits, 30 s at 1 ms: the angles
    track within 10 % of the reference amplitude after 7.5 s (measured 0.054 / 0.068 rad against amplitudes
    1.25 / 0.80) and the measured cost stays below J0 (6.0e4 against 6.2e6).  About 3 min (the design)."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, reference_energy
    from tsfuzzy.controllers.lmi.cost import CENTER
    from tsfuzzy.envs.presets import REFERENCES
    from tsfuzzy.models.library import get_model
    ref = REFERENCES["eq3.56"].spec
    d = guaranteed_cost_tracking(get_model("two_link_9rule"), 25e3 * np.eye(4), np.diag([0.5, 0.5]), ref.A_r,
                                 [0.5, 0.0, -0.5, 0.0], list(ref.x0), reference_energy(ref.r, 30.0), center=CENTER)
    assert d.verified
    traj, metrics = episode(EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1_eq3.56"), load_source(d))
    assert traj["termination"] == ""
    late = np.asarray(metrics["error_after_transient_per_state"])
    amp = np.abs(traj["x_r"]).max(axis=0)
    assert late[0] < 0.1 * amp[0] and late[2] < 0.1 * amp[2]
    c = metrics["certificate"]
    assert c["measured"] <= c["bound"]
