"""The testbed picks or refuses the physics step a design's fastest closed-loop mode needs
(envs.physics_step.resolve_step, controllers.stepsize.step_requirement, rollout.py --allow-coarse-step).

The design: fixed-LF H-infinity tracking (Thm 4.6) for the pendulum (4.81) at rho^2 = 0.05 with
the gain limits of Sec. 4.5.2 -- the high-gain case of Table 4.2 (fixed-LF gains diverge at 1 ms).
"""
from __future__ import annotations

import re

import numpy as np
import pytest

from tsfuzzy.controllers.evaluation import DesignSource
from tsfuzzy.controllers.lmi import hinf_tracking
from tsfuzzy.controllers.stepsize import STEP_BOUNDS
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.physics_step import _steps, integrator_of, resolve_step
from tsfuzzy.envs.testbed import rollout
from tsfuzzy.models.library import get_model

AR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]])
DR_482 = np.array([[0.0], [1.0]])
ENV = "TSFuzzy/CartPole-v0"


def _cfg(env_id=ENV, t_final=None, physics_dt=None, control_dt=None, **kw):
    """An EpisodeConfig in seconds."""
    return EpisodeConfig(env_id, t_final=t_final, physics_dt=physics_dt, control_dt=control_dt, **kw)


@pytest.fixture(scope="module")
def fast_design():
    m = get_model("pendulum_2rule")
    return hinf_tracking(m, AR_482, 100 * np.eye(2), Dr=DR_482, rho2=0.05, gain_limits=(0.001, 10.0))


def _lambda_max(d) -> float:
    """Independent: max |eig(A_i(theta) + B_i(theta) K1_j)| over rules and the parameter box."""
    import itertools
    m = d.model
    best = 0.0
    for v in itertools.product(*m.parametric.theta_box.tolist()):
        A, B = m.parametric.at(m.A, m.B, v)
        for i in range(m.n_rules):
            for j in range(m.n_rules):
                best = max(best, np.abs(np.linalg.eigvals(A[i] + B[i] @ d.gains["K1"][j])).max())
    return float(best)


def test_unset_step_is_refined_to_a_divisor_of_the_default(fast_design):
    lam = _lambda_max(fast_design)
    assert lam > 1.5e3                       # a 1 ms explicit step cannot resolve it (h |lambda| > 1.5)
    assert integrator_of(ENV) == "semi_implicit_euler"
    src = DesignSource(fast_design, "fixed_lf")
    cfg0 = _cfg(scenario="thesis_4.5.2", t_final=0.05)
    cfg, rec = resolve_step(cfg0, src)
    need = STEP_BOUNDS["semi_implicit_euler"] / lam
    assert rec["required_max_step"] == pytest.approx(need, rel=1e-9)
    k = int(np.ceil(1e-3 / need))            # the rule: 1 ms / k, k the smallest integer that resolves it
    assert _steps(cfg)[0] == pytest.approx(1e-3 / k) and _steps(cfg)[1] == pytest.approx(1e-3 / k)
    assert (1e-3 / k) * lam <= 1.5 < (1e-3 / (k - 1)) * lam
    res = rollout(cfg0, src, plot=False)      # the rollout applies the same rule itself
    doc = res["metrics"]
    assert doc["run"]["physics_dt"] == pytest.approx(1e-3 / k) and doc["run"]["control_dt"] == pytest.approx(1e-3 / k)
    assert doc["physics_step"]["decision"].startswith("physics step 0.001 s -> ")
    assert not any("does not resolve" in r for r in doc["certificate"]["reasons"])


def test_explicit_control_period_stays_a_whole_number_of_steps(fast_design):
    src = DesignSource(fast_design, "fixed_lf")
    cfg, rec = resolve_step(_cfg(t_final=0.05, control_dt=1e-3), src)
    h, hold = _steps(cfg)
    assert hold == 1e-3 and h < 1e-3 and hold / h == pytest.approx(round(hold / h))
    with pytest.raises(ValueError, match="not a whole number"):
        resolve_step(_cfg(t_final=0.05, control_dt=0.7e-3), src)


def test_forced_coarse_step_is_refused_or_reported(fast_design):
    src = DesignSource(fast_design, "fixed_lf")
    cfg = _cfg(scenario="thesis_4.5.2", t_final=0.02, physics_dt=1e-3)
    need = STEP_BOUNDS["semi_implicit_euler"] / _lambda_max(fast_design)      # below 1 ms: refused
    assert need < 1e-3
    with pytest.raises(ValueError, match=rf"fixed_lf needs a physics step of at most {re.escape(f'{need:.4g}')} s.*"
                                         r"physics step is 0.001 s \(set by the set-up's physics step\).*"
                                         r"--allow-coarse-step"):
        rollout(cfg, src, plot=False)
    res = rollout(cfg, src, plot=False, allow_coarse_step=True)
    doc = res["metrics"]
    assert doc["run"]["physics_dt"] == pytest.approx(1e-3)
    assert "allow_coarse_step" in doc["physics_step"]["decision"]
    cert = doc["certificate"]
    assert cert["applies"] is False
    assert any("physics step 1 ms does not resolve the fastest closed-loop mode" in r for r in cert["reasons"])


def test_the_step_requirement_is_computed_once_for_the_step_and_the_certificate(fast_design, monkeypatch):
    """The testbed's choice of step and the certificate's step hypothesis read one requirement:
    the design source computes it once (for the integrator in force) and the certificate uses it."""
    from tsfuzzy.controllers import stepsize

    calls = []
    real = stepsize.design_step_requirement

    def counted(design, integrator):
        calls.append(integrator)
        return real(design, integrator)

    monkeypatch.setattr(stepsize, "design_step_requirement", counted)
    src = DesignSource(fast_design, "fixed_lf")
    res = rollout(_cfg(scenario="thesis_4.5.2", t_final=0.02, physics_dt=1e-3), src, plot=False,
                  allow_coarse_step=True)
    assert calls == ["semi_implicit_euler"]
    req = src.step_requirement("semi_implicit_euler")
    assert res["metrics"]["physics_step"]["required_max_step"] == req["max_step"]
    assert any(f"a step of at most {req['max_step'] * 1e3:.3g} ms is needed" in r
               for r in res["metrics"]["certificate"]["reasons"])


def test_resolved_step_changes_nothing(gc_design):
    """The Sec. 3.5.1 design's fastest mode (|lambda| ~ 7e2 1/s) is resolved at 1 ms: config as given."""
    cfg0 = _cfg("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1")
    cfg, rec = resolve_step(cfg0, DesignSource(gc_design))
    assert cfg is cfg0 and rec["decision"] == "resolved" and rec["required_max_step"] > 1e-3


def test_rollout_cli_refuses_a_coarse_step(fast_design, tmp_path, capsys):
    path = tmp_path / "fast.json"
    fast_design.save(path)
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main
    from tsfuzzy.scripts import rollout as mod

    out = tmp_path / "run"
    argv = [ENV, "--design", str(path), "--t-final", "0.02", "--physics-dt", "0.001", "--out", str(out), "--no-plot"]
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: mod.main(argv), user_errors())
    assert ex.value.code == 2 and not out.exists()
    assert "needs a physics step of at most" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: mod.main(argv + ["--allow-coarse-step"]), user_errors())
    assert ex.value.code == 0 and (out / "metrics.json").exists()


def test_evaluate_cli_refines_or_refuses_the_step(fast_design, tmp_path, capsys):
    path = tmp_path / "fast.json"
    fast_design.save(path)
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main
    from tsfuzzy.scripts import evaluate as mod

    base = [ENV, "--design", str(path), "--t-final", "0.02", "--grid", "mass=1.0", "--workers", "1", "--no-progress"]
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: mod.main(base + ["--physics-dt", "0.001", "--out", str(tmp_path / "a")]), user_errors())
    assert ex.value.code == 2 and "needs a physics step of at most" in capsys.readouterr().err
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: mod.main(base + ["--out", str(tmp_path / "b")]), user_errors())
    out = capsys.readouterr().out
    k = int(np.ceil(1e-3 * _lambda_max(fast_design) / STEP_BOUNDS["semi_implicit_euler"]))
    assert ex.value.code == 0 and f"physics step: physics step 0.001 s -> {1e-3 / k:.4g} s (= 0.001 s / {k})" in out


def test_descriptor_design_step_uses_the_descriptor_loops():
    """A Ch. 5 design as DesignResult: the step requirement (testbed and certificate) is that of
    E_k^-1 (A_i + B_i K1_jk), computed here independently, not that of the plant's A_i + B_i K_j."""
    from tsfuzzy.controllers.certificate import check_certificate
    from tsfuzzy.controllers.lmi.descriptor import descriptor_hinf_tracking
    from tsfuzzy.controllers.lmi.descriptor.methods import descriptor_design_result
    from tsfuzzy.controllers.stepsize import design_step_requirement
    from tsfuzzy.models.descriptor import descriptor_1dof

    m = descriptor_1dof()
    dd = descriptor_hinf_tracking(m, np.array([[0.0, 1.0], [-2.0, -3.0]]), 0.1 * np.eye(2), Dr=DR_482, rho2=0.01)
    d = descriptor_design_result(dd, "descriptor-hinf-tracking")
    assert m.plant.parametric is None and m.E_param is None   # constant E_k, no parameter box
    lam = max(np.abs(np.linalg.eigvals(np.linalg.solve(m.E[k], m.plant.A[i] + m.plant.B[i] @ dd.K1[j, k]))).max()
              for i in range(m.n_rules) for j in range(m.n_rules) for k in range(m.n_e_rules))
    req = design_step_requirement(d)
    assert req["descriptor"] and req["lambda_max"] == pytest.approx(lam, rel=1e-12)
    assert DesignSource(d).step_requirement("semi_implicit_euler")["max_step"] == pytest.approx(1.5 / lam)
    n = d.model.n_states
    t = np.linspace(0, 0.01, 3)
    traj = {"t": t, "x": np.zeros((3, n)), "x_r": np.zeros((3, n)), "u": np.zeros((3, d.model.n_inputs))}
    too_coarse = check_certificate(d, traj, {"physics_dt": 2 * req["max_step"]})
    fine = check_certificate(d, traj, {"physics_dt": 0.5 * req["max_step"]})
    assert any("does not resolve" in r for r in too_coarse["reasons"])
    assert not any("does not resolve" in r for r in fine["reasons"])
