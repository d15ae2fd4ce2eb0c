"""identify -> design -> evaluate on gymnasium's InvertedPendulum-v5 through the CLIs (issue 18,
the README's worked example on a smaller grid): every episode of 5 seeds x 1000 steps survives on
the unmodified gymnasium env, and every sweep cell whose certificate applies holds."""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, OPENBLAS_NUM_THREADS="1", MUJOCO_GL="osmesa")


def _run(script, *args, cwd):
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / script), *map(str, args)], capture_output=True,
                       text=True, env=ENV, cwd=cwd, timeout=600)
    assert r.returncode == 0, r.stderr
    return r


@pytest.mark.slow
def test_identify_design_evaluate_on_inverted_pendulum_v5(tmp_path):
    r = _run("identify.py", "InvertedPendulum-v5", "--domain=-0.9:0.9,-0.2:0.2,-2:2,-2:2", "--about-equilibrium",
             "--mass", "pole=4:6", "--mass", "cart=9:12", "--method", "ls", "--inflate", "0.2", "--samples", "1024",
             "--validation-samples", "512", "--no-advice", "--out", "pend.json", cwd=tmp_path)
    spec = json.loads((tmp_path / "pend.plant.json").read_text())
    assert spec["control_dt"] == pytest.approx(0.04) and spec["state"] == ["q:slider", "q:hinge", "v:slider", "v:hinge"]
    assert spec["operating_point"]["x"][1] == pytest.approx(-1.6666651e-3, rel=1e-6)
    r = _run("design.py", "pend.json", "robust", "--decay-rate", "0.05", "--out", "d.json", cwd=tmp_path)
    assert "certified by the sampled-data LKF" in r.stdout and "certificate: stable under the 40 ms" in r.stdout
    design = json.loads((tmp_path / "d.json").read_text())
    assert design["bound"]["kind"] == "stable" and design["bound"]["sampled_data"]["certified_period"] > 0.04
    r = _run("evaluate.py", "InvertedPendulum-v5", "--design", "d.json", "--grid", "mass=0.9,1.1",
             "--grid", "delay=0,0.02", "--episodes", "5", "--init-noise", "0.01", "--workers", "1", "--no-progress",
             "--out", "sweep", cwd=tmp_path)
    rows = list(csv.DictReader(open(tmp_path / "sweep" / "results.csv")))
    assert len(rows) == 20 and sorted({r["seed"] for r in rows}) == ["0", "1", "2", "3", "4"]
    for row in rows:           # 1000 steps of 40 ms: gymnasium's full episode, never terminated
        assert float(row["duration"]) == pytest.approx(40.0) and row["completed"] == "true", row
        assert row["diverged"] == "false" and row["divergence_reason"] == ""
    applied = [row for row in rows if row["certificate_applies"] == "true"]
    assert len(applied) == 20 and all(row["certificate_holds"] == "true" for row in applied)
    summary = json.loads((tmp_path / "sweep" / "summary.json").read_text())
    counts = summary["designs"]["d"]["counts"]
    assert counts["applied_and_held"] == 20 and counts["applied_and_failed"] == 0 and counts["diverged"] == 0
