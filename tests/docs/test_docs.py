"""The documentation site builds with warnings as errors, and its worked examples run."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "docs" / "examples").glob("*.py"))


def test_docs_build_without_warnings(tmp_path):
    """``python -m sphinx -W -E -b html docs OUT`` (the theorem reference generated from the
    registry on the way)."""
    pytest.importorskip("sphinx")
    out = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-E", "-q", "-b", "html", str(ROOT / "docs"),
                          str(tmp_path / "html")], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert (tmp_path / "html" / "_generated" / "theorems.html").exists()
    page = (tmp_path / "html" / "_generated" / "theorems.html").read_text()
    from tsfuzzy.controllers.lmi import REGISTRY

    for m in REGISTRY:
        assert m in page


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_worked_example_runs(path, tmp_path):
    """Each docs/examples/*.py runs as a user would run it (a fresh process, its own asserts)."""
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "osmesa"))
    out = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=600, cwd=tmp_path,
                         env=env)
    assert out.returncode == 0, out.stderr[-3000:]
