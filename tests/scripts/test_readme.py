"""The README's Python examples run as written (in a scratch folder, in order, one namespace).

A block that reads a file the README makes with shell commands (``runs/<name>.json``) gets the
indented shell block right before it run first, as a reader would."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def _blocks() -> list[tuple[str, str]]:
    """(code, the indented shell lines just before the block) for every ```python block."""
    out = []
    for m in re.finditer(r"```python\n(.*?)```", README, flags=re.S):
        before = README[:m.start()].rstrip("\n").split("\n\n")[-1]
        shell = before if all(ln.startswith("    ") for ln in before.splitlines() if ln.strip()) else ""
        out.append((m.group(1), shell))
    return out


def _run_shell(shell: str, cwd: Path) -> None:
    script = "\n".join(ln[4:] for ln in shell.splitlines())
    script = re.sub(r"\\\n\s*", " ", script)
    subprocess.run(["bash", "-e", "-c", script], cwd=cwd, check=True, capture_output=True, timeout=600)


def _exec(code: str, shell: str, ns: dict, cwd: Path) -> None:
    needs = re.findall(r'"(runs/[^"]+\.json)"', code)
    if any(not (cwd / p).exists() for p in needs) and shell:
        _run_shell(shell, cwd)
    exec(compile(code, "README.md", "exec"), ns)


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    (tmp_path / "runs").mkdir()
    os.symlink(ROOT / "scripts", tmp_path / "scripts")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_readme_has_an_architecture_section_with_a_runnable_example(scratch):
    code = next(c for c, _ in _blocks() if "from tsfuzzy.envs import" in c and "sweep(" in c)
    ns: dict = {}
    _exec(code, "", ns, scratch)
    assert ns["res"]["metrics"]["converged"] and (scratch / "runs/readme_sweep/results.csv").exists()
    assert "## Architecture" in README and "Where to add things" in README


@pytest.mark.slow
def test_every_readme_python_block_runs(scratch):
    """About a minute: the tour designs the 9-rule controller (Lemma A.1 relaxation)."""
    blocks = _blocks()
    assert len(blocks) >= 3
    ns: dict = {}
    for code, shell in blocks:
        _exec(code, shell, ns, scratch)
