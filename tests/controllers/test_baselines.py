"""Baselines (controllers.baselines, controllers.evaluation): the LQR baseline's linearization
against the plants' analytic Jacobians, and the mass check of robust designs."""
from __future__ import annotations

import numpy as np

from tsfuzzy.controllers.baselines import lqr_gain
from tsfuzzy.controllers.evaluation import mass_issue
from tsfuzzy.envs.config import make_env


def test_lqr_baseline_linearizes_the_analytic_plants():
    """Two-link at upright: A = [[0,1,0,0],[2g,0,-g,0],[0,0,0,1],[-2g,0,2g,0]], B = [0; M(0)^-1]
    (M(0) = [[2, 1], [1, 1]]).  B equals the 9-rule model's B5; A differs from its A5
    (a21 = 11.13 vs 2g = 19.62): the Tseng et al. local models are not Jacobians."""
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.plants.cartpole import CartPole
    from tsfuzzy.models.plants.two_link import TwoLink

    g = 9.81
    K, lin = lqr_gain(TwoLink(), np.eye(4), np.eye(2))
    A = np.array([[0, 1, 0, 0], [2 * g, 0, -g, 0], [0, 0, 0, 1], [-2 * g, 0, 2 * g, 0]])
    np.testing.assert_allclose(lin["A"], A, atol=1e-6)
    np.testing.assert_allclose(lin["B"], get_model("two_link_9rule").B[4], atol=1e-9)
    assert np.all(np.linalg.eigvals(lin["A"] + lin["B"] @ K).real < 0)
    # cart-pole: x2' = (g x1 - a u) / (4l/3 - a m l) at the origin, a = 1/(m + M)
    K, lin = lqr_gain(CartPole(), np.eye(2), np.eye(1))
    a, m, l = 1 / 11.5, 2.5, 0.5
    den = 4 * l / 3 - a * m * l
    np.testing.assert_allclose(lin["A"], [[0, 1], [9.8 / den, 0]], rtol=1e-7)
    np.testing.assert_allclose(lin["B"], [[0], [-a / den]], rtol=1e-7)


def test_mass_issue_uses_the_model_ranges_for_robust_designs(cartpole_design):
    env = make_env("TSFuzzy/CartPole-v0", {})
    d = cartpole_design
    names = ("cart", "pole")
    u = env.unwrapped
    assert mass_issue(u.plant, u.nominal_values(), d, np.array([[8.0, 2.0], [10.0, 3.0]]), names) == ""
    msg = mass_issue(u.plant, u.nominal_values(), d, np.array([[9.0, 2.5], [9.0, 3.5]]), names)
    assert "pole mass gives m = 3.5, outside the model's range [2, 3]" in msg
    env.close()


# ------------------------------------------------------------------ computed torque and lqr-ff
def _two_link_env(**kw):
    """The thesis Sec. 3.5.1 set-up (reference eq. 3.54/3.55) observing x_r' (what the testbed builds
    for the feed-forward baselines): observation [x, x_r, x_r']."""
    return make_env("TSFuzzy/TwoLink-v0", {"scenario": "thesis_3.5.1", "control_dt": 0.001, "reference_rate": True,
                                           **kw})


def test_computed_torque_is_the_analytic_inverse_dynamics_with_a_critically_damped_pd():
    """u = M_mj(q) q''_d + h(q, q') with q''_d = q''_r + 2w (q'_r - q') + w^2 (q_r - q), computed here
    from the analytic equations of models.plants.two_link in absolute angles (the PD commutes with
    the constant map q_abs = T q_mj because its gains are scalars): h = -M(q) a0 with a0 the
    accelerations of ``dynamics(x, 0)``, and MuJoCo's mass matrix is M(q) plus the MJCF's point
    inertias 1e-9 kg m^2 per kg (POINT_INERTIA_PER_KG) on the absolute angles.  Agreement to 1e-9
    N m at random states and references (measured 4e-15); the policy's model is the nominal one
    even where the env's masses are perturbed."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.models.plants.common import POINT_INERTIA_PER_KG
    from tsfuzzy.models.plants.two_link import TwoLinkParams, dynamics, mass_matrix

    env = _two_link_env(perturbation={"scale": {"link2": 1.5}})
    pol, desc = load_source("computed-torque", ct_bandwidth=7.0).policy_for(env)
    assert (desc["Kp"], desc["Kd"]) == (49.0, 14.0)
    env.reset(seed=0)
    assert env.unwrapped.model.body_mass[2] == 1.5 and pol.model.body_mass[2] == 1.0  # nominal model
    p = TwoLinkParams()
    w = 7.0
    rng = np.random.default_rng(3)
    for _ in range(5):
        x, xr, xr_dot = rng.uniform(-1.2, 1.2, 4), rng.uniform(-1.2, 1.2, 4), rng.uniform(-3, 3, 4)
        qdd = xr_dot[[1, 3]] + 2 * w * (xr[[1, 3]] - x[[1, 3]]) + w * w * (xr[[0, 2]] - x[[0, 2]])
        M = mass_matrix(x[[0, 2]], p)
        a0 = dynamics(x, np.zeros(2), p)[[1, 3]]
        tau = (M + POINT_INERTIA_PER_KG * np.diag([p.m1, p.m2])) @ qdd - M @ a0
        np.testing.assert_allclose(pol(np.concatenate([x, xr, xr_dot])), tau, rtol=0, atol=1e-9)
    env.close()


def test_computed_torque_tracks_the_thesis_reference_on_the_nominal_two_link():
    """Sec. 3.5.1 set-up (x(0) = [0.5, 0, -0.5, 0], x_r(0) = [-0.5, 0, 0.5, 0], 1 ms control), 5 s,
    omega = 10 rad/s: the torques saturate only in the first 0.15 s (measured: the last clipped
    step at 0.146 s), then max_i |e_i| for t >= 3 s is 5.5e-4 (angles 1.1e-4 rad; the residual of
    the 1 ms zero-order hold); asserted < 2e-3.  Without a reference the law regulates to the
    origin (no x_r' requested: the env keyword applies only with a reference): |x(2 s)| < 1e-5
    (measured 2.2e-7)."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout

    res = rollout(EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", control_dt=0.001, t_final=5.0),
                  load_source("computed-torque"), plot=False)
    tr, met = res["traj"], res["metrics"]
    assert res["env_kwargs"]["reference_rate"] is True and tr["termination"] == ""
    t = tr["t"]
    e = tr["x"][:, :4] - tr["x_r"]
    assert np.abs(e[t >= 3.0]).max() < 2e-3
    assert 0 < met["saturated_steps"] and t[tr["saturated"]].max() < 0.2
    assert met["max_abs_u_per_input"] == [25.0, 15.0]
    res = rollout(EpisodeConfig("TSFuzzy/TwoLink-v0", x0=[0.3, 0.0, -0.2, 0.0], t_final=2.0),
                  load_source("computed-torque"), plot=False)
    assert "reference_rate" not in res["env_kwargs"]
    assert np.abs(res["traj"]["x"][-1]).max() < 1e-5


def test_lqr_ff_is_the_lqr_gain_plus_the_models_matching_input():
    """lqr-ff's u = u_ff + K (x - x_r): K is the lqr baseline's gain (the env's Q, R), u_ff is
    TSModel.matching_input(x_r, x_r', mu(x)) of the library model two_link_9rule along an episode's
    observations; a model with an operating point is evaluated in deviations (x - x_eq,
    x_r - x_eq, + u_eq), as PDCPolicy evaluates it."""
    import dataclasses

    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.models.library import get_model

    env = _two_link_env()
    u = env.unwrapped
    pol, desc = load_source("lqr-ff").policy_for(env)
    lqr, _ = load_source("lqr").policy_for(env)
    assert desc["feedforward_model"] == "two_link_9rule" and "library" in desc["feedforward_model_from"]
    model = get_model("two_link_9rule")
    sx, sr, sd = u.obs_slices["x"], u.obs_slices["x_r"], u.obs_slices["xr_dot"]
    obs, _ = env.reset(seed=0)
    for k in range(300):
        if k % 60 == 0:
            x, xr, xd = obs[sx], obs[sr], obs[sd]
            ff = model.matching_input(xr, xd, model.memberships(x))
            np.testing.assert_allclose(pol.feedforward(obs), ff, rtol=0, atol=1e-12)
            np.testing.assert_allclose(pol(obs), ff + lqr(obs), rtol=0, atol=1e-9)
            assert np.abs(ff).max() > 0.1
        obs, *_ = env.step(pol(obs))
    xe, ue = np.array([0.1, 0.0, -0.05, 0.0]), np.array([0.3, -0.2])
    shifted = dataclasses.replace(model, x_eq=xe, u_eq=ue)
    pol2, desc2 = load_source("lqr-ff", ff_model=shifted, ff_model_from="test").policy_for(env)
    ff = ue + model.matching_input(obs[sr] - xe, obs[sd], model.memberships(obs[sx] - xe))
    np.testing.assert_allclose(pol2.feedforward(obs), ff, rtol=0, atol=1e-12)
    assert desc2["feedforward_model_from"] == "test"
    env.close()


def test_lqr_ff_uses_the_first_designs_model(gc_design, saved):
    """--design d.json --baseline lqr-ff: the feed-forward model is the design's (the certified design
    it is compared with), named in the policy description."""
    import argparse

    from tsfuzzy.controllers.cli import sources_from_args

    path = saved(gc_design, "gc.json")
    srcs = sources_from_args(argparse.Namespace(design=[str(path)], baseline=["lqr-ff", "computed-torque"],
                                                trust_design=False, ct_bandwidth=12.0))
    assert [s.kind for s in srcs] == ["design", "baseline:lqr-ff", "baseline:computed-torque"]
    assert srcs[1].model is srcs[0].design.model and srcs[1].model_from == "the model of design 'gc'"
    assert srcs[2].bandwidth == 12.0


def test_computed_torque_refuses_plants_it_cannot_drive():
    """Underactuated MuJoCo plants (one actuator for two dofs) and ODE plants are refused with one
    clear line; so is a reference env that does not observe x_r', and a bad bandwidth."""
    import pytest

    from tsfuzzy.controllers.evaluation import load_source

    for env_id in ("TSFuzzy/CartPole-v0", "TSFuzzy/TORA-v0", "TSFuzzy/FlexJoint-v0"):
        env = make_env(env_id, {})
        with pytest.raises(ValueError, match=r"computed torque needs full actuation: \w+ has 1 actuator\(s\) for 2 "
                                             r"degrees of freedom \(underactuated"):
            load_source("computed-torque").policy_for(env)
        env.close()
    env = make_env("TSFuzzy/Lee4-v0", {})
    with pytest.raises(ValueError, match="computed torque needs a MuJoCo plant"):
        load_source("computed-torque").policy_for(env)
    env.close()
    env = make_env("TSFuzzy/TwoLink-v0", {"scenario": "thesis_3.5.1"})
    for name in ("computed-torque", "lqr-ff"):
        with pytest.raises(ValueError, match="reference_rate=True"):
            load_source(name).policy_for(env)
    env.close()
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="bandwidth must be a positive number"):
            load_source("computed-torque", ct_bandwidth=bad)


def test_computed_torque_step_requirement_is_the_held_loops_stability_limit():
    """The semi-implicit Euler loop of one PD dof, q+ = q + h v+, v+ = v - h (w^2 q + 2 w v), has
    spectral radius < 1 iff h w < 2 sqrt(2) - 2 (Jury; checked here on the 2x2 map); the source asks
    for three quarters of it.  omega = 900 rad/s: 1 ms (h w = 0.9) is refused when forced and, run
    anyway, oscillates at the torque limits; the testbed's refined 0.5 ms decays to 1e-12."""
    import pytest

    from tsfuzzy.controllers.baselines import ct_step_limit
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout

    lim = ct_step_limit("semi_implicit_euler")
    for a, stable in ((lim - 1e-6, True), (lim + 1e-6, False)):
        M = np.array([[1 - a * a, 1 - 2 * a], [-a * a, 1 - 2 * a]])  # (q, h v) per step, h w = a
        assert (np.abs(np.linalg.eigvals(M)).max() < 1) == stable
    src = load_source("computed-torque", ct_bandwidth=900.0)
    req = src.step_requirement("semi_implicit_euler")
    assert req["max_step"] == pytest.approx(0.75 * lim / 900.0, rel=1e-12)
    assert load_source("lqr").step_requirement() is None
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", x0=[1e-3, 0.0, 0.0, 0.0], t_final=0.5)
    res = rollout(cfg, src, plot=False)
    assert res["metrics"]["physics_step"]["physics_dt"] == 5e-4 and res["metrics"]["final_error"] < 1e-12
    forced = EpisodeConfig("TSFuzzy/TwoLink-v0", x0=[1e-3, 0.0, 0.0, 0.0], t_final=0.5, physics_dt=1e-3)
    with pytest.raises(ValueError, match="computed-torque needs a physics step of at most 0.00069"):
        rollout(forced, src, plot=False)
    coarse = rollout(forced, src, plot=False, allow_coarse_step=True)["metrics"]
    assert coarse["final_error"] > 1e-3 and coarse["saturated_steps"] > 400
