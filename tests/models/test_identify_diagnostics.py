"""Identification that guides (models.identify.diagnostics, controllers.guidance): on an MJCF
with a known linearization (an inverted point-mass pendulum, x2' = (m g l sin x1 + G u) / J),
the reported centre-rule error and coverage equal an independent computation; an infeasible
design names what carries it."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.models.identify import identify_mujoco
from tsfuzzy.models.identify.diagnostics import advice, identification_diagnostics
from tsfuzzy.models.identify.mujoco_system import MujocoSystem

M, L, IYY, GEAR, G = 2.0, 0.5, 0.01, 2.0, 9.81
J = M * L * L + IYY
PENDULUM = f"""<mujoco model="pend">
  <option timestep="0.002" gravity="0 0 -{G}" integrator="Euler"><flag contact="disable"/></option>
  <worldbody>
    <body name="arm">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0"/>
      <inertial pos="0 0 {L}" mass="{M}" diaginertia="{IYY} {IYY} {IYY}"/>
      <geom type="capsule" fromto="0 0 0 0 0 {L}" size="0.02" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor name="tau" joint="hinge" gear="{GEAR}" ctrlrange="-5 5"/></actuator>
</mujoco>
"""
DOMAIN = [[-0.6, 0.6], [-2.0, 2.0]]


def f_true(X, U):
    """The pendulum's equations (closed form)."""
    return np.c_[X[:, 1], (M * G * L * np.sin(X[:, 0]) + GEAR * U[:, 0]) / J]


@pytest.fixture(scope="module")
def xml(tmp_path_factory):
    p = tmp_path_factory.mktemp("pend") / "pend.xml"
    p.write_text(PENDULUM)
    return str(p)


@pytest.mark.parametrize("method", ["interval", "ls"])
def test_centre_rule_error_and_coverage_equal_an_independent_computation(xml, method):
    from scipy.stats import qmc

    model = identify_mujoco(xml, state=["q:hinge", "v:hinge"], inputs=["tau"], domain=DOMAIN, premises=["q:hinge:3"],
                            method=method, samples=256, validation_samples=512, seed=3)
    system = MujocoSystem(xml, ["q:hinge", "v:hinge"], ["tau"])
    d = identification_diagnostics(model, system)
    # the centre rule is the middle triangle; the true linearization at the upright rest
    A = np.array([[0.0, 1.0], [M * G * L / J, 0.0]])
    B = np.array([[0.0], [GEAR / J]])
    assert d["centre_rule"] == 1 and d["operating_point"]["x"] == pytest.approx([0.0, 0.0], abs=1e-12)
    np.testing.assert_allclose(d["linearization"]["A"], A, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(d["linearization"]["B"], B, rtol=1e-7)
    assert d["centre_error_A"] == pytest.approx(np.abs(model.A[1] - A).max(), rel=1e-6, abs=1e-6)
    assert d["centre_error_B"] == pytest.approx(np.abs(model.B[1] - B).max(), rel=1e-6, abs=1e-6)
    assert d["centre_error_A_rel"] == pytest.approx(d["centre_error_A"] / (M * G * L / J), rel=1e-6)
    # coverage on the same fresh samples, from the closed form and the bands' own half-widths
    box = np.array(DOMAIN + [[-5.0, 5.0]])
    P = qmc.scale(qmc.Sobol(3, scramble=True, seed=3 + 7919).random(512), box[:, 0], box[:, 1])
    X, U = P[:, :2], P[:, 2:]
    mu = model.memberships(X)
    nom = np.einsum("jr,rik,jk->ji", mu, model.A, X) + np.einsum("jr,rik,jk->ji", mu, model.B, U)
    dA = np.asarray(model.meta["identification"]["delta_A"])
    dB = np.asarray(model.meta["identification"]["delta_B"])
    half = np.einsum("jr,rik,jk->ji", mu, dA, np.abs(X)) + np.einsum("jr,rik,jk->ji", mu, dB, np.abs(U))
    f = f_true(X, U)
    outside = np.any(np.abs(f - nom) - half > 1e-7 * (1 + np.abs(f)), axis=1)
    assert d["n_validation"] == 512 and d["n_outside_validation"] == int(outside.sum())
    assert d["coverage_validation"] == pytest.approx(1 - outside.mean(), abs=0)
    # the worst band half-width per row: worst rule at the domain's corner
    want = ((dA * np.array([0.6, 2.0])).sum(axis=2) + (dB * 5.0).sum(axis=2)).max(axis=0)
    np.testing.assert_allclose(d["band_half_width"], want, rtol=1e-12)
    assert (d["coverage_validation"] < 1) == any("validation coverage" in w for w in d["warnings"])


def test_coverage_below_one_is_a_warning_and_the_advice_names_a_method(xml):
    """Few training samples (16): fresh samples fall outside the interval model's bands."""
    kw = dict(state=["q:hinge", "v:hinge"], inputs=["tau"], domain=DOMAIN, premises=["q:hinge:3"], samples=16,
              validation_samples=512)
    system = MujocoSystem(xml, ["q:hinge", "v:hinge"], ["tau"])
    d = {m: identification_diagnostics(identify_mujoco(xml, method=m, **kw), system) for m in ("interval", "ls")}
    assert d["interval"]["coverage_validation"] < 1
    assert any(w.startswith("validation coverage") for w in d["interval"]["warnings"])
    text = advice(d)
    best = text.split("method advice: ")[1].split(" ")[0]
    assert best in ("interval", "ls") and "fits control design" in text
    cov = {m: d[m]["coverage_validation"] for m in d}
    if (cov["interval"] >= 1) != (cov["ls"] >= 1):         # coverage decides first
        assert best == max(cov, key=cov.get)


def _uncertain_model(scale):
    """x' = A x + B u with a band of half-width ``scale`` on the unstable entry: robust
    stabilization with decay rate alpha is feasible for small bands only."""
    from tsfuzzy.models.ts_model import Domain, TSModel
    from tsfuzzy.models.uncertainty import NormBounded

    A = np.array([[0.0, 1.0], [20.0, 0.0]])
    B = np.array([[0.0], [1.0]])
    dA = np.zeros((1, 2, 2))
    dA[0, 1, 0] = scale
    dB = np.zeros((1, 2, 1))
    dB[0, 1, 0] = 0.9
    meta = {"identification": {"method": "interval", "delta_A": dA.tolist(), "delta_B": dB.tolist(), "inflate": 0.2,
                               "command": ["scripts/identify.py", "m.xml", "--domain=-0.5:0.5,-2:2", "--inflate", "0.2",
                                           "--out", "m.json"]}}
    return TSModel.linear(A, B, name="band", norm_bounded=NormBounded.from_interval_bounds(dA, dB),
                          domain=Domain(state=((-0.5, 0.5), (-2.0, 2.0)), input=((-5.0, 5.0),)),
                          state_names=("q:hinge", "v:hinge"), input_names=("tau",), meta=meta)


def test_an_infeasible_robust_design_names_the_bands_and_the_next_command():
    from tsfuzzy.controllers.guidance import band_model, diagnose_infeasible, next_identify_command
    from tsfuzzy.controllers.lmi import InfeasibleDesign, robust_stabilize, stabilize

    model = _uncertain_model(5.0)
    alpha = 0.5
    with pytest.raises(InfeasibleDesign):
        robust_stabilize(model, decay_rate=alpha, gain_limits=(1e-3, 1000.0))

    def solve(m):
        try:
            (robust_stabilize if m.norm_bounded is not None else stabilize)(m, decay_rate=alpha,
                                                                            gain_limits=(1e-3, 1000.0))
            return True
        except (InfeasibleDesign, ValueError):
            return False

    d = diagnose_infeasible(model, solve)
    assert d["cause"] == "bands" and d["rows"] == ["v:hinge"] and 0 < d["band_scale"] < 1
    assert solve(band_model(model, d["band_scale"])) and not solve(band_model(model, 1.0))
    assert "--inflate 0.2 -> 0" in d["text"] and d["change"]["inflate"] == 0.0
    nxt = next_identify_command(model, d["change"])
    assert nxt.startswith("python scripts/identify.py m.xml") and "--inflate 0 " in nxt + " "
    assert "--domain=-0.5:0.5,-2:2" not in nxt and "--domain=" in nxt        # the culprit state's range shrunk
