"""scripts/design.py: a thin CLI over the theorems; one-line errors, nothing half-written."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(*args):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "design.py"), *args],
                          capture_output=True, text=True, timeout=300)


def test_design_cli_writes_a_verified_design(tmp_path):
    out = tmp_path / "d.json"
    p = run("lee4_4rule", "hinf", "--gain-limits", "0.001", "100", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert "Theorem 4.4" in p.stdout and "verified" in p.stdout
    d = json.loads(out.read_text())
    assert d["verification"]["passed"] and d["bound"]["kind"] == "gamma2"
    assert 0.01 < d["bound"]["value"] < 1.0


@pytest.mark.parametrize("args, msg", [
    (("nope", "stabilize"), "unknown model 'nope'"),
    (("two_link_9rule", "guaranteed-cost", "--Q", "25e3", "--R", "0.5", "--x0", "0.5,0,-0.5,0", "--tf", "30"),
     "needs --reference"),
    (("two_link_9rule", "guaranteed-cost", "--reference", "eq3.59", "--Q", "1", "--R", "1", "--x0", "0,0,0,0",
      "--tf", "3"), "has 2 states, the model has 4"),
    (("two_link_9rule", "quadratic-cost", "--Q", "1,2", "--R", "1"), "diag|must be 4x4"),
    (("two_link_9rule", "guaranteed-cost", "--reference", "eq3.54", "--Q", "-1", "--R", "1", "--x0", "0,0,0,0",
      "--tf", "3"), "Q must be positive definite"),
])
def test_design_cli_bad_input_is_one_line_and_writes_nothing(tmp_path, args, msg):
    out = tmp_path / "d.json"
    p = run(*args, "--out", str(out))
    assert p.returncode == 2
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ")
    import re
    assert re.search(msg, lines[0]), lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []
