"""Certified disturbance-gain margins of H-infinity designs (controllers.margins.certified_disturbance_margin)
against a closed form, a simulation, and the measured margin on the Lee4 env.

Closed form.  x' = -a x + d w, z = x, Q = 1: the H-infinity norm of d/(s + a) is d/a, so
Thm 4.4's minimum gamma^2 is (d/a)^2 and its Lyapunov P -> 1/a (the Riccati equation
a^2 p^2 - 2 a p + 1 = 0 has the double root 1/a).  With w = g w0, E_w = int w0^2:
* energy bound B on int z^2: g_E = sqrt(B / (gamma^2 E_w)) = (a / d) sqrt(B / E_w);
* domain |x| <= xbar: the level set x^2 P <= gamma^2 g^2 E_w stays inside while
  g <= g_D = xbar / sqrt(gamma^2 E_w / P) = xbar sqrt(a / E_w) / d.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import hinf_stabilize
from tsfuzzy.controllers.margins import certified_disturbance_margin
from tsfuzzy.models.ts_model import Domain, TSModel

A_, D_, XBAR = 2.0, 1.0, 1.0


def _design():
    m = TSModel.linear([[-A_]], np.zeros((1, 1)), C=[[1.0]], D=[[D_]], domain=Domain(state=((-XBAR, XBAR),)))
    return hinf_stabilize(m, 1.0)


def test_scalar_hinf_disturbance_margin_matches_the_closed_form_and_a_simulation():
    d = _design()
    g2 = d.bound["value"]
    assert g2 == pytest.approx((D_ / A_) ** 2, rel=1e-3)
    T = 4.0
    Ew = T                                         # w0 = 1 on [0, T]
    B = 0.05
    c = certified_disturbance_margin(d, Ew, energy_bound=B)
    gE, gD = (A_ / D_) * math.sqrt(B / Ew), XBAR * math.sqrt(A_ / Ew) / D_
    print(f"\nscalar: g_E = {c.settings['g_energy']:.5f} (closed form {gE:.5f}), "
          f"g_D = {c.settings['g_domain']:.5f} ({gD:.5f}); margin {c.value:.5f}")
    assert c.settings["g_energy"] == pytest.approx(gE, rel=2e-3)
    assert c.settings["g_domain"] == pytest.approx(gD, rel=2e-2)
    assert c.value == min(c.settings["g_energy"], c.settings["g_domain"]) and "energy bound" in c.message
    # a simulation at the certified gain stays within both certified bounds
    g = c.value
    t = np.linspace(0.0, T, 40001)
    x = g * D_ / A_ * (1 - np.exp(-A_ * t))        # x' = -a x + d g, x(0) = 0
    energy = np.trapezoid(x * x, t)
    assert energy <= B and np.abs(x).max() <= XBAR
    # without the energy bound the domain limits it
    assert certified_disturbance_margin(d, Ew).value == pytest.approx(gD, rel=2e-2)
    # x(0) inside: V(0) = P x0^2 uses up part of the budget
    c0 = certified_disturbance_margin(d, Ew, energy_bound=B, x0=[0.1])
    V0 = c0.settings["V0"]
    assert V0 == pytest.approx(0.01 / A_, rel=2e-2)
    assert c0.settings["g_energy"] == pytest.approx(math.sqrt((B - V0) / (g2 * Ew)), rel=1e-9)


def test_disturbance_margin_bad_input():
    d = _design()
    with pytest.raises(ValueError, match="w_energy"):
        certified_disturbance_margin(d, 0.0, energy_bound=1.0)
    with pytest.raises(ValueError, match="energy_bound"):
        certified_disturbance_margin(d, 1.0, energy_bound=-1.0)
    with pytest.raises(ValueError, match="x0 must have 1"):
        certified_disturbance_margin(d, 1.0, energy_bound=1.0, x0=[0.0, 0.0])
    r = certified_disturbance_margin(d, 1.0, energy_bound=1e-9, x0=[0.5])     # V(0) alone exceeds B
    assert r.value is None and "not certified even without disturbance" in r.message
    from tsfuzzy.controllers.lmi import stabilize
    m = TSModel.linear([[1.0]], [[1.0]])
    with pytest.raises(ValueError, match="H-infinity bound"):
        certified_disturbance_margin(stabilize(m), 1.0, energy_bound=1.0)


def test_lee4_hinf_certified_disturbance_margin_is_below_the_measured_one():
    """Thm 4.4 on eq. (4.30) (gain limits a1 = 0.001, a2 = 100, gamma^2 = 0.1555), the square wave
    of Sec. 4.5.1 (E_w = 10 over the 15 s run): certified for int z'z <= 0.1 up to g = 0.191
    (the domain |x1| <= 0.8, |x3| <= 0.6 limits it; the energy alone would allow 0.254); on the
    Lee4 env the bound holds up to g = 3 and fails at 3.5 (the state leaves the domain)."""
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.margins import EnvProbe, margin
    from tsfuzzy.envs.presets import DISTURBANCES
    from tsfuzzy.models.library import get_model

    d = hinf_stabilize(get_model("lee4_4rule"), 1.0, gain_limits=(0.001, 100.0))
    t = np.arange(0.0, 15.0 + 5e-4, 1e-3)
    w = DISTURBANCES["thesis_4.5.1"].spec.signal(t)
    Ew = float(np.trapezoid((w * w).sum(axis=1), t))
    assert Ew == pytest.approx(10.0, rel=1e-3)
    c = certified_disturbance_margin(d, Ew, energy_bound=0.1)
    assert c.settings["g_energy"] == pytest.approx(0.2536, rel=0.01)
    assert c.value == pytest.approx(0.1911, rel=0.01) and c.value == c.settings["g_domain"]
    probe = EnvProbe(EpisodeConfig("TSFuzzy/Lee4-v0", scenario="thesis_4.5.1"), load_source(d, "hinf"))
    r = margin(probe, "disturbance_gain", 1.0, 10.0, criterion="energy<=0.1", resolution=0.5)
    print(f"\nLee4 Thm 4.4: certified {c.value:.4f}, measured bracket {r.bracket} ({r.episodes} episodes)")
    assert r.bracket == (3.0, 3.5) and c.value < r.bracket[0]
    assert any("domain" in (p[2]["termination"] or "") for p in r.probes if not p[1])
