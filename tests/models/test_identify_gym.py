"""End to end on an MJCF this project did not write: gymnasium's InvertedPendulum
(gymnasium/envs/mujoco/assets/inverted_pendulum.xml, env "InvertedPendulum-v5").

identify (MuJoCo, about the equilibrium the model really has: hinge = -1.67 mrad) -> design
(controllers.lmi) -> run the PDC policy in gymnasium's own env, which terminates when
|hinge| > 0.2 rad; pass = every seed runs its full 1000-step episode.  The policy acts on
deviations from the stored operating point; no hand-written feed-forward.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

from tsfuzzy.controllers.lmi import quadratic_cost_regulation, robust_stabilize  # noqa: E402
from tsfuzzy.controllers.pdc import PDCPolicy, load_policy  # noqa: E402
from tsfuzzy.models.identify import identify_mujoco, linearize  # noqa: E402

XML = os.path.join(os.path.dirname(gymnasium.__file__), "envs/mujoco/assets/inverted_pendulum.xml")
STATE = ["q:slider", "q:hinge", "v:slider", "v:hinge"]     # = the env's observation [qpos, qvel]
ROOT = Path(__file__).resolve().parents[2]
SEEDS = range(5)


def run_episodes(policy, seeds=SEEDS):
    """(steps survived, terminated, final hinge, final slider) per seed in InvertedPendulum-v5
    (1000 steps = the full episode)."""
    out = []
    for seed in seeds:
        env = gymnasium.make("InvertedPendulum-v5")
        obs, _ = env.reset(seed=seed)
        steps = 0
        while True:
            obs, _, terminated, truncated, _ = env.step(policy(obs))
            steps += 1
            if terminated or truncated:
                break
        env.close()
        out.append((steps, terminated, float(obs[1]), float(obs[0])))
    return out


def test_linearized_lqr_design_stays_up_every_seed():
    model = linearize(XML, STATE, ["slide"])
    design = quadratic_cost_regulation(model, np.diag([1.0, 10.0, 1.0, 1.0]), np.eye(1))
    assert design.verified
    policy = PDCPolicy.from_design(design, saturation=(-3.0, 3.0))
    assert np.allclose(policy.x_eq, model.x_eq)
    res = run_episodes(policy)
    print("\nlinearized + quadratic-cost:", res)
    assert all(steps == 1000 and not term for steps, term, *_ in res)
    # it settles on the true equilibrium (hinge -1.67 mrad, cart at 0)
    assert all(abs(h - model.x_eq[1]) < 1e-6 and abs(s) < 1e-6 for *_, h, s in res)
    # the same gains about an assumed x_eq = 0 balance the pole too, but K x = 0 then holds with
    # the cart parked off centre at s = -K_2 x_eq2 / K_1 (~19 mm): the offset the issue had to
    # cancel by a hand-written feed-forward
    K = design.gains["K"][0, 0]
    naive = PDCPolicy(model.rule_base, "regulation", K=design.gains["K"], saturation=(-3.0, 3.0))
    (_, _, h, s), = run_episodes(naive, seeds=[0])
    assert s == pytest.approx(-K[1] * model.x_eq[1] / K[0], rel=1e-3) and abs(s) > 0.01


def test_identified_three_rule_robust_design_stays_up_every_seed():
    """Three rules on the hinge, interval LP (2.17) about the equilibrium, uncertainty widened by
    20 %, robust PDC by Theorem 4.1 with the identified norm-bounded form."""
    model = identify_mujoco(XML, state=STATE, inputs=["slide"], domain=[[-0.9, 0.9], [-0.2, 0.2], [-2, 2], [-2, 2]],
                            premises=["q:hinge:3"], about_equilibrium=True, samples=1024, inflate=0.2,
                            validation_samples=256)
    assert model.n_rules == 3 and model.norm_bounded is not None
    design = robust_stabilize(model)
    assert design.verified
    res = run_episodes(PDCPolicy.from_design(design, saturation=(-3.0, 3.0)))
    print("\n3-rule identified + Thm 4.1:", res)
    assert all(steps == 1000 and not term for steps, term, *_ in res)


def test_cli_identify_design_run(tmp_path):
    """The README example: scripts/identify.py -> scripts/design.py (model file as MODEL) -> env."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    model_path, design_path = tmp_path / "pend.json", tmp_path / "pend_design.json"
    r = subprocess.run([sys.executable, str(ROOT / "scripts/identify.py"), XML, "--state", ",".join(STATE),
                        "--inputs", "slide", "--linearize", "--out", str(model_path)],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "operating point" in r.stdout
    saved = json.loads(model_path.read_text())
    assert saved["operating_point"]["x"][1] == pytest.approx(-1.6666651e-3, rel=1e-6)
    r = subprocess.run([sys.executable, str(ROOT / "scripts/design.py"), str(model_path), "quadratic-cost",
                        "--Q", "1,10,1,1", "--R", "1", "--out", str(design_path)],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    policy = load_policy(design_path, saturation=(-3.0, 3.0))
    assert np.array_equal(policy.x_eq, np.array(saved["operating_point"]["x"]))   # via the design file
    res = run_episodes(policy, seeds=range(3))
    assert all(steps == 1000 and abs(s) < 1e-6 for steps, _, _, s in res)


def _cli_in_process(argv, capsys):
    """scripts/identify.py's main under its own error wrapper, in this process (fast)."""
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.scripts import identify as mod
    with pytest.raises(SystemExit) as exc:
        mod.run_main(lambda: mod.main(argv), user_errors())
    return exc.value.code, capsys.readouterr()


@pytest.mark.parametrize("args, match", [
    (["--state", "q:slider,q:hnge", "--inputs", "slide", "--linearize"], "unknown joint 'hnge'"),
    (["--state", ",".join(STATE), "--inputs", "motor", "--linearize"], "unknown actuator 'motor'"),
    (["--state", ",".join(STATE), "--inputs", "slide", "--domain=-2:2,-0.2:0.2,-1:1,-1:1"],
     "joint 'slider' positions [-2, 2] outside its range [-1, 1]"),
    (["--state", ",".join(STATE), "--inputs", "slide", "--domain=-0.5:0.5,-0.2:0.2"], "needs 4 lo:hi pairs"),
    (["--state", ",".join(STATE), "--inputs", "slide"], "--domain"),
    (["--state", ",".join(STATE), "--inputs", "slide", "--domain=-0.5:0.5,-0.2:0.2,-1:1,-1:1",
      "--premise", "q:hinge:1"], "degenerate premise"),
    (["--state", ",".join(STATE), "--inputs", "slide", "--domain=-0.5:0.5,-0.2:0.2,-1:1,-1:1",
      "--sampler", "grid", "--grid", "3,3,3,3,3"], "infeasible"),
    (["--state", ",".join(STATE), "--inputs", "slide", "--linearize", "--mass", "pole=1"], "BODY=lo:hi"),
])
def test_cli_bad_input_one_line_nothing_written(tmp_path, capsys, args, match):
    out = tmp_path / "m.json"
    code, cap = _cli_in_process([XML, *args, "--out", str(out)], capsys)
    assert code == 2
    lines = cap.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and match in lines[0], cap.err
    assert not out.exists() and list(tmp_path.iterdir()) == []
