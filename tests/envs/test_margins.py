"""Measured margins and worst cases (envs.margins) against closed forms and seed 003.

Closed form.  x' = a x + b u(t - tau), u = -k x: the characteristic equation
s - a + b k e^{-s tau} = 0 has a root s = j w on the imaginary axis when
-a + b k cos(w tau) = 0 and w = b k sin(w tau), i.e. w = sqrt((b k)^2 - a^2) and
tau* = arccos(a / (b k)) / w; the loop is stable for 0 <= tau < tau* (b k > a), unstable just
beyond (the root crosses with d Re s / d tau = Re[s (a - s) / (1 - tau (a - s))] > 0 there).
The env samples the state every physics step h = 1 ms and holds u over the step (a
zero-order hold, h/2 of extra delay on average), so the measured margin is tau* - h/2 to within
the 1 ms lattice.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tsfuzzy.envs.margins import FactoryProbe, criterion, margin, performance, worst_case
from tsfuzzy.envs.ode import OdePlantEnv
from tsfuzzy.models.plants.common import OdePlant
from tsfuzzy.models.printed.seed003 import K23 as SEED003_K23

A, B, K = 1.0, 1.0, 20.0
TAU_STAR = math.acos(A / (B * K)) / math.sqrt((B * K) ** 2 - A ** 2)   # 0.076134 s


@dataclasses.dataclass(frozen=True)
class ScalarParams:
    a: float = A
    b: float = B
    u_max: float = 1e9


class ScalarPlant(OdePlant):
    name = "scalar_linear"
    state_labels = ("x",)
    state_units = ("-",)
    input_labels = ("u",)
    input_units = ("-",)
    params_type = ScalarParams
    perturbable = ("b",)
    default_t_final = 4.0

    @property
    def domain(self):
        return np.array([[-np.inf, np.inf]])

    def dynamics(self, x, u, t=0.0):
        return np.array([self.params.a * x[0] + self.params.b * float(np.asarray(u).reshape(-1)[0])])


def _make(point):
    return OdePlantEnv(ScalarPlant(), x0=[1.0], init_noise=0.0, control_dt=1e-3, physics_dt=1e-3,
                       delay={"tau": point.get("delay", 0.0)},
                       perturbation={"scale": {"b": point.get("b_scale", 1.0)}})


def _policy(obs):
    return np.array([-K * obs[0]])


def test_delay_margin_of_a_scalar_loop_matches_the_closed_form():
    probe = FactoryProbe(_make, _policy, physics_dt=1e-3)
    res = margin(probe, "delay", 0.0, 0.150, criterion="decaying", resolution=0.001)
    lo, hi = (v * 1e3 for v in res.bracket)                       # ms
    print(f"\nclosed form tau* = {TAU_STAR * 1e3:.3f} ms (minus h/2: {TAU_STAR * 1e3 - 0.5:.3f}); "
          f"measured bracket [{lo}, {hi}] ms after {res.episodes} episodes")
    assert hi - lo == pytest.approx(1.0)
    assert lo <= TAU_STAR * 1e3 - 0.5 + 1.0 and hi >= TAU_STAR * 1e3 - 0.5 - 1.0
    assert res.value == res.bracket[0] and res.episodes <= 12
    # every probe agrees with the closed form where the decay rate is not tiny (|tau - tau*| > 2 ms)
    for v, held, _ in res.probes:
        if abs(v - TAU_STAR) > 0.002:
            assert held == (v < TAU_STAR), v
    # a k-section (3 points per round, what the vector env runs in lockstep) gives the same bracket
    r3 = margin(FactoryProbe(_make, _policy, physics_dt=1e-3), "delay", 0.0, 0.150, criterion="decaying",
                resolution=0.001, points_per_round=3)
    assert r3.bracket == res.bracket


def test_gain_margin_in_b_scale_matches_the_closed_form():
    """At tau = 50 ms the delay margin as a function of the loop gain g = b k s:
    stable while arccos(a/g)/sqrt(g^2 - a^2) > tau + h/2; solve for the largest scale s."""
    from scipy.optimize import brentq

    tau = 0.050 + 0.0005
    g = brentq(lambda g: math.acos(A / g) / math.sqrt(g * g - A * A) - tau, 1.5, 100.0)
    s_star = g / (B * K)
    probe = FactoryProbe(lambda p: _make({"delay": 0.050, **p}), _policy, physics_dt=1e-3)
    res = margin(probe, "b_scale", 1.0, 3.0, criterion="decaying", resolution=0.01)
    lo, hi = res.bracket
    print(f"\ngain margin: closed form {s_star:.4f}, measured [{lo:.3f}, {hi:.3f}]")
    assert lo - 0.02 <= s_star <= hi + 0.02 and hi - lo == pytest.approx(0.01)


def test_criteria_that_hold_everywhere_or_nowhere_return_the_bracket_with_a_message():
    probe = FactoryProbe(_make, _policy, physics_dt=1e-3)
    r = margin(probe, "delay", 0.0, 0.040, criterion="decaying")
    assert r.value == 0.040 and r.bracket == (0.040, None) and "holds at both ends" in r.message
    assert r.episodes == 2
    r = margin(probe, "delay", 0.100, 0.150, criterion="decaying")
    assert r.value is None and r.bracket == (None, 0.100) and "fails already at start" in r.message
    with pytest.raises(ValueError, match="empty search interval"):
        margin(probe, "delay", 0.010, 0.010)
    with pytest.raises(ValueError, match="multiple of the physics step"):
        margin(probe, "delay", 0.0, 0.010, resolution=0.0005)
    with pytest.raises(ValueError, match="unknown criterion"):
        margin(probe, "delay", 0.0, 0.010, criterion="fast")
    with pytest.raises(ValueError, match="positive number"):
        criterion("error<=-1")


def test_worst_case_finds_the_analytic_worst_corner_and_an_interior_maximum():
    calls = []

    def probe(points):
        calls.append(len(points))
        return [{"diverged": False, "f": 3 * p["x"] - 2 * p["y"], "g": -((p["x"] - 0.3) ** 2) - (p["y"] + 0.7) ** 2}
                for p in points]

    r = worst_case(probe, {"x": (-1, 1), "y": (-1, 1)}, performance="f", mesh=3, levels=2)
    assert r.worst == {"x": 1.0, "y": -1.0} and r.worst_value == pytest.approx(5.0)
    r = worst_case(probe, {"x": (-1, 1), "y": (-1, 1)}, performance="g", mesh=3, levels=6, top_k=1)
    assert abs(r.worst["x"] - 0.3) <= 2 / 2 ** 7 and abs(r.worst["y"] + 0.7) <= 2 / 2 ** 7
    r2 = worst_case(probe, {"x": (-1, 1), "y": (-1, 1)}, performance="g", mesh=3, levels=6, top_k=1)
    assert r2.points == r.points                       # deterministic
    with pytest.raises(ValueError, match="empty perturbation box"):
        worst_case(probe, {})
    with pytest.raises(ValueError, match="lo <= hi"):
        worst_case(probe, {"x": (1, -1)})
    _, ratio = performance("J_ratio")
    assert ratio({"diverged": True}) == math.inf


def test_worst_case_on_the_physics_is_the_largest_delay_and_gain_corner():
    """Quadratic cost of the scalar loop over delay x b-scale: for this stable box the cost
    grows with the delay and with the loop gain's distance from its optimum; the worst corner
    is the largest delay with the largest gain (both push the root pair towards the axis)."""
    probe = FactoryProbe(_make, _policy, physics_dt=1e-3)
    r = worst_case(probe, {"delay": (0.0, 0.040), "b_scale": (0.8, 1.2)}, performance="cost_J", mesh=3,
                   levels=1, top_k=1)
    assert r.worst == {"delay": 0.040, "b_scale": 1.2}


#: measured here (10 s episodes, 1 ms physics and control): held at 21 ms, not at 22 ms (s)
MEASURED_K23_BRACKET = (0.021, 0.022)


def test_measured_delay_margin_of_seed003_gain_23_is_below_24ms():
    """Seed 003 Fig. 3: K(23) does not converge with 24 ms on both torques (a limit cycle).
    The measured margin (criterion: converged, 10 s, the env's torque limits) lies below it."""
    from tsfuzzy.controllers.baselines import regulation_policy
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.margins import EnvProbe

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization")
    probe = EnvProbe(cfg, regulation_policy(SEED003_K23))
    res = margin(probe, "delay", 0.0, 0.024, criterion="converged", resolution=0.001)
    print(f"\nK(23) measured delay margin: bracket {res.bracket} s ({res.episodes} episodes)")
    lo, hi = res.bracket
    assert hi is not None and hi <= 0.024 and hi - lo == pytest.approx(0.001)
    assert (lo, hi) == pytest.approx(MEASURED_K23_BRACKET, rel=1e-12)


def test_env_probe_on_the_vector_env_gives_the_single_env_metrics():
    """EnvProbe(vector=True) runs a round's points in lockstep (envs.vector, batched PDC): the same
    metrics as one env per point, to rounding."""
    from tsfuzzy.controllers.baselines import regulation_policy
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.margins import EnvProbe

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", t_final=1.0)
    pts = [{"delay": 0.0, "mass": 1.0}, {"delay": 0.012, "mass": 1.2}, {"delay": 0.024, "mass": 0.8}]
    a = EnvProbe(cfg, regulation_policy(SEED003_K23))(pts)
    b = EnvProbe(cfg, regulation_policy(SEED003_K23), vector=True)(pts)
    for ma, mb in zip(a, b):
        for k in ("cost_J", "error_after_transient", "final_error", "envelope_ratio"):
            assert mb[k] == pytest.approx(ma[k], rel=1e-9, abs=1e-12), k
        assert ma["converged"] == mb["converged"] and ma["diverged"] == mb["diverged"]
