"""The scripts: files written by rollout.py / evaluate.py / quickstart, every flag documented,
and bad input -> one-line error, exit status 2, nothing written."""
from __future__ import annotations

import argparse
import json

import numpy as np
import pytest

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.controllers.evaluation import load_source
from tsfuzzy.envs.cli import run_main as _envs_run_main
from tsfuzzy.scripts import evaluate, rollout, video
from tsfuzzy.scripts import quickstart as quickstart_cli


def run_main(fn):
    _envs_run_main(fn, user_errors())


def _run_main(capsys, fn, argv):
    with pytest.raises(SystemExit) as ex:
        run_main(lambda: fn(argv))
    out, err = capsys.readouterr()
    return ex.value.code, out, err


@pytest.mark.parametrize("mod", [rollout, evaluate, video])
def test_every_flag_is_documented(mod):
    p = mod.build_parser()
    for a in p._actions:
        if isinstance(a, argparse._HelpAction):
            continue
        assert a.help and len(a.help) > 8, a.option_strings or a.dest
    text = p.format_help()
    for flag in ("--design", "--mass-scale", "--mass-schedule", "--delay", "--disturbance", "--reference",
                 "--noise", "--t-final", "--seed", "--control-dt", "--physics-dt", "--scenario"):
        assert flag in text
    assert ("--grid" in text and "--workers" in text and "--episodes" in text) == (mod is evaluate)


def test_rollout_cli_writes_metrics_trajectory_plot(tmp_path, capsys, saved, gc_design):
    design = saved(gc_design, "gc.json")
    out = tmp_path / "run"
    code, stdout, err = _run_main(capsys, rollout.main, [
        "TSFuzzy/TwoLink-v0", "--design", str(design), "--reference", "eq3.54", "--t-final", "3",
        "--out", str(out)])
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["metrics.json", "trajectory.npz", "trajectory.png"]
    m = json.loads((out / "metrics.json").read_text())
    assert set(m["certificate"]) >= {"kind", "bound", "measured", "holds", "applies", "reasons"}
    assert m["certificate"]["kind"] == "J0" and m["certificate"]["holds"] is True
    for k in ("ise", "iae", "control_energy", "cost_J", "max_abs_u", "final_error", "diverged",
              "divergence_reason", "error_after_transient"):
        assert k in m
    # x(0) came from the design file, the torque limits of the env clip the start
    assert m["run"]["x0"] == [0.5, 0.0, -0.5, 0.0] and m["saturated_steps"] > 0
    z = np.load(out / "trajectory.npz")
    assert z["t"].shape == (3001,) and z["x"].shape == (3001, 4) and z["u"].shape == (3001, 2)
    assert z["masses"].shape == (3001, 2) and list(z["mass_names"]) == ["link1", "link2"]
    assert "certificate J0" in stdout and "holds" in stdout


def test_lqr_and_zero_baselines_on_the_cartpole(tmp_path, capsys):
    """Baselines a user would pick instead of a fuzzy design, on the cart-pole from x(0) = [pi/3, 0]
    (8 s, no domain termination, no rail: the 2-state linearization has no cart, which runs off the
    env's +-2.4 m rail), LQR with Q = 1e5 I, R = 1 on the analytic linearization at the
    origin.  Measured: the LQR regulates the pole (late |e1| = 0.145 rad) but loses the eq. 3.59
    reference, whose +-1.18 rad swing is far outside its linear region (it falls: error 60 rad);
    the zero input lets the pole fall (it then swings about the hanging position).  The robust
    guaranteed-cost design tracks the same reference within 0.071 rad (test_e2e_thesis)."""
    def run(name, *argv):
        out = tmp_path / name
        code, _, err = _run_main(capsys, rollout.main, ["TSFuzzy/CartPole-v0", *argv, "--no-domain", "--no-rail",
                                                        "--t-final", "8",
                                                        "--out", str(out), "--no-plot"])
        assert code == 0, err
        return json.loads((out / "metrics.json").read_text())

    x0 = ["--x0", "1.0471975511965976,0"]
    lqr_reg = run("lqr_reg", "--baseline", "lqr", "--lqr-Q", "1e5", "--lqr-R", "1", *x0)
    lqr_trk = run("lqr_trk", "--baseline", "lqr", "--scenario", "thesis_3.5.2")
    zero = run("zero", "--baseline", "zero", *x0)
    assert lqr_reg["certificate"]["kind"] == "none" and lqr_reg["certificate"]["holds"] is None
    assert lqr_reg["converged"] and lqr_reg["error_after_transient_per_state"][0] < 0.2
    K = np.array(lqr_reg["policy"]["K"])
    assert K.shape == (1, 2) and K[0, 0] > 0                      # pushes the cart under the falling pole
    assert lqr_trk["policy"]["K"] == lqr_reg["policy"]["K"]       # the scenario's weights are the same
    assert lqr_trk["diverged"] and "error grew" in lqr_trk["divergence_reason"]
    # without domain termination the zero-input pole swings about the hanging position: bounded
    assert not zero["converged"] and zero["error_after_transient_per_state"][0] > 2.0


def test_computed_torque_and_lqr_ff_baselines_in_rollout_and_sweep(tmp_path, capsys):
    """rollout.py --baseline computed-torque and evaluate.py --baseline computed-torque --baseline
    lqr-ff on the Sec. 3.5.1 set-up: the sources reach worker processes (--workers 2), every episode is
    a row, the baselines' laws are in metrics.json; an underactuated plant is one line, exit 2."""
    import csv

    out = tmp_path / "ct"
    code, _, err = _run_main(capsys, rollout.main, ["TSFuzzy/TwoLink-v0", "--baseline", "computed-torque",
                                                    "--scenario", "thesis_3.5.1", "--t-final", "1", "--ct-bandwidth",
                                                    "8", "--out", str(out), "--no-plot"])
    assert code == 0, err
    m = json.loads((out / "metrics.json").read_text())
    assert m["policy"]["kind"] == "baseline:computed-torque" and m["policy"]["Kp"] == 64.0
    assert m["saturated_steps"] > 0 and m["max_abs_u_per_input"] == [25.0, 15.0]
    sw = tmp_path / "sweep"
    code, _, err = _run_main(capsys, evaluate.main, ["TSFuzzy/TwoLink-v0", "--baseline", "computed-torque",
                                                     "--baseline", "lqr-ff", "--scenario", "thesis_3.5.1",
                                                     "--t-final", "1", "--grid", "mass=1.0,1.2", "--workers", "2",
                                                     "--no-progress", "--out", str(sw)])
    assert code == 0, err
    with open(sw / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["design"], r["mass"]) for r in rows] == [("computed-torque", "1.0"), ("computed-torque", "1.2"),
                                                        ("lqr-ff", "1.0"), ("lqr-ff", "1.2")]
    assert all(not r.get("failed") and r["completed"] == "true" for r in rows)
    code, _, err = _run_main(capsys, rollout.main, ["TSFuzzy/CartPole-v0", "--baseline", "computed-torque",
                                                    "--t-final", "0.1", "--out", str(tmp_path / "cp")])
    _assert_clean_error(code, None, err, "computed torque needs full actuation")
    assert not (tmp_path / "cp").exists()


def test_quickstart_writes_design_metrics_plot_and_video(tmp_path, capsys):
    out = tmp_path / "qs"
    code, stdout, err = _run_main(capsys, quickstart_cli.main, [
        "--out", str(out), "--no-comparison", "--t-final", "2", "--fps", "10", "--width", "160", "--height", "160"])
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names == ["design.json", "metrics.json", "trajectory.npz", "trajectory.png", "video.mp4"]
    m = json.loads((out / "metrics.json").read_text())
    assert m["env_id"] == "TSFuzzy/TwoLink-v0" and m["run"]["reference"] == "eq3.54"
    assert m["video"]["frames"] == 21 and m["certificate"]["kind"] == "funnel"
    assert m["certificate"]["holds"] is True and m["certificate"]["applies"] is True
    assert m["verdict"]["applies"] and m["verdict"]["broken"] == []
    assert load_source(str(out / "design.json")).design.verified


def _assert_clean_error(code, out, err, pattern):
    assert code == 2
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and pattern in lines[0], err


def test_bad_input_one_line_error_nothing_written(tmp_path, capsys, saved, gc_design, cartpole_design):
    good = saved(gc_design, "gc.json")
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text(good.read_text()[:500])
    tampered = tmp_path / "tampered.json"
    d = json.loads(good.read_text())
    d["model"]["A"][0][1][0] += 1.0
    tampered.write_text(json.dumps(d))
    cart = saved(cartpole_design, "cart.json")
    out = tmp_path / "out"
    cases = [
        (rollout.main, ["TSFuzzy/Nope-v0", "--design", str(good)], "unknown env id 'TSFuzzy/Nope-v0'"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(tmp_path / "missing.json")], "does not exist"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(corrupt)], "not valid JSON"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(tampered)], "corrupt"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(cart)], "is for model 'cartpole_5rule'"),
        (rollout.main, ["TSFuzzy/CartPole-v0", "--design", str(good)], "2 states"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--mass-scale", "foot=2"],
         "no perturbable 'foot'"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--param", "nope=1"], "no parameter 'nope'"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--reference", "eq9.99"],
         "unknown reference preset"),
        (rollout.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--delay", "0.0005"], "multiple of physics_dt"),
        (video.main, ["TSFuzzy/Buck-v0", "--baseline", "zero", "--out", str(out / "v.mp4")], "no renderer"),
        (evaluate.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--grid", "bogus=1:2:3"],
         "unknown grid field 'bogus'"),
        (evaluate.main, ["TSFuzzy/TwoLink-v0", "--design", str(cart), "--grid", "mass=1,2"], "cartpole_5rule"),
        (evaluate.main, ["TSFuzzy/TwoLink-v0", "--design", str(good), "--grid", "mass.arm=1,2"],
         "no perturbable 'arm'"),
    ]
    for fn, argv, pattern in cases:
        if "--out" not in argv:
            argv = argv + ["--out", str(out)]
        code, stdout, err = _run_main(capsys, fn, argv)
        _assert_clean_error(code, stdout, err, pattern)
        assert not out.exists(), argv
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cart.json", "corrupt.json", "gc.json", "tampered.json"]


def test_cli_exit_status_in_a_real_process(tmp_path, run_cli):
    r = run_cli("evaluate.py", "TSFuzzy/TwoLink-v0", "--baseline", "zero", "--grid", "speed=1,2", "--out",
                tmp_path / "o")
    assert r.returncode == 2 and r.stderr.strip().count("\n") == 0
    assert r.stderr.startswith("error: unknown grid field 'speed'")
    assert not (tmp_path / "o").exists()
    r = run_cli("rollout.py", "TSFuzzy/TORA-v0", "--baseline", "zero", "--t-final", "0.2", "--out", tmp_path / "t")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "t" / "metrics.json").exists()


@pytest.mark.slow
def test_quickstart_main_job_numbers(tmp_path, capsys):
    """Issue 17 item 6 on the metrics the main job writes (30 s, the thesis's task on MuJoCo):
    the certified design tracks (joint-angle error after 7.5 s <= 0.01 rad; measured 0.0041),
    its certificate applies and holds with no broken hypothesis and no saturation; with the
    link-2 mass x 1.2 and a 10 ms delay it still tracks (0.0056) and the funnel holds, but the
    measured mismatch (up to 5.5 / 2.5 N m) exceeds what the certificate absorbs, and it says so;
    the thesis's design saturates (1091 steps) and its certificate does not apply."""
    out = tmp_path / "qs"
    code, stdout, err = _run_main(capsys, quickstart_cli.main, [
        "--out", str(out), "--fps", "2", "--width", "64", "--height", "64"])
    assert code == 0, err
    m = json.loads((out / "metrics.json").read_text())
    v = m["verdict"]
    assert v["tracks"] and v["angle_error"] <= 0.01 and v["transient"] == 7.5
    assert v["applies"] and v["holds"] and v["broken"] == [] and v["saturated_steps"] == 0
    assert 0 < m["region_scale"] < 0.05               # the thesis's e(0) is far outside the certified region
    rows = m["comparison"]
    pert = rows["certified, link-2 mass x1.2, 10 ms delay"]
    assert pert["tracks"] and pert["holds"] and not pert["applies"]
    assert any("model mismatch above what the certificate absorbs" in r for r in pert["broken"])
    thesis = rows["thesis Thm 3.2 (from the thesis's x(0))"]
    assert thesis["saturated_steps"] > 1000 and not thesis["applies"]
    assert rows["baseline computed-torque"]["tracks"] and rows["baseline lqr-ff"]["certificate"]["kind"] == "none"
    assert "tracks (joint-angle error after 7.5 s" in stdout
