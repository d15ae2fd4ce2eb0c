"""ruff (pinned in the test extra, configured in pyproject.toml) passes on the whole tree."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_passes_on_the_whole_tree():
    exe = shutil.which("ruff")
    if exe is None:
        pytest.importorskip("ruff")
        cmd = [sys.executable, "-m", "ruff"]
    else:
        cmd = [exe]
    out = subprocess.run([*cmd, "check", "--no-cache", "--output-format", "concise", str(ROOT)], cwd=ROOT,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
