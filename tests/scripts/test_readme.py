"""The README (the front page) and the documentation pages: their Python examples run as written
(in a scratch folder, page by page in the site's order, one namespace), and the front page stays a
front page (<= 200 lines, the two set-up commands, links that resolve).

A block that reads a file a page makes with shell commands (``runs/<name>.json``) gets the
indented shell block right before it run first, as a reader would."""
from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()
#: the documentation pages with examples, in the order of the site's table of contents
PAGES = ["guide", "certified_tracking", "lmi", "identification", "envs", "architecture", "seeds"]


def _texts() -> list[tuple[str, str]]:
    return [("README.md", README)] + [(f"docs/{p}.md", (ROOT / "docs" / f"{p}.md").read_text()) for p in PAGES]


def _blocks(text: str) -> list[tuple[str, str]]:
    """(code, the indented shell lines just before the block) for every ```python block."""
    out = []
    for m in re.finditer(r"```python\n(.*?)```", text, flags=re.S):
        before = text[:m.start()].rstrip("\n").split("\n\n")[-1]
        shell = before if all(ln.startswith("    ") for ln in before.splitlines() if ln.strip()) else ""
        out.append((m.group(1), shell))
    return out


def _run_shell(shell: str, cwd: Path) -> None:
    script = "\n".join(ln[4:] for ln in shell.splitlines())
    script = re.sub(r"\\\n\s*", " ", script)
    subprocess.run(["bash", "-e", "-c", script], cwd=cwd, check=True, capture_output=True, timeout=600)


def _exec(code: str, shell: str, ns: dict, cwd: Path, name: str) -> None:
    needs = re.findall(r'"(runs/[^"]+\.json)"', code)
    if any(not (cwd / p).exists() for p in needs) and shell:
        _run_shell(shell, cwd)
    exec(compile(code, name, "exec"), ns)


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    (tmp_path / "runs").mkdir()
    os.symlink(ROOT / "scripts", tmp_path / "scripts")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_readme_is_a_front_page():
    """<= 200 lines; the two set-up commands of a fresh machine (the ones .ci/run and the guide
    name); every relative link names a file of the repository; the tour is on the flat API."""
    lines = README.splitlines()
    assert len(lines) <= 200, len(lines)
    assert "    bash scripts/setup.sh && python scripts/quickstart.py" in lines
    assert "    bash scripts/setup.sh --test && python -m pytest -q tests" in lines
    links = re.findall(r"\]\(([^)#]+)\)", README)
    assert links and all((ROOT / ln).exists() for ln in links if "://" not in ln), links
    tour = _blocks(README)
    assert len(tour) == 1 and "import tsfuzzy as ts" in tour[0][0]
    assert not re.search(r"^from tsfuzzy\.(models|envs)", tour[0][0], flags=re.M)


def test_architecture_page_has_a_runnable_example(scratch):
    page = (ROOT / "docs" / "architecture.md").read_text()
    assert "## Architecture" in page and "Where to add things" in page
    code = next(c for t in _texts() for c, _ in _blocks(t[1]) if "from tsfuzzy.envs import" in c and "sweep(" in c)
    ns: dict = {}
    _exec(code, "", ns, scratch, "sweep example")
    assert ns["res"]["metrics"]["converged"] and (scratch / "runs/readme_sweep/results.csv").exists()


@pytest.mark.slow
def test_every_python_block_of_the_readme_and_the_pages_runs(scratch):
    """About two minutes: the front page's tour (a certified design and a 30 s MuJoCo run), the
    guide's 9-rule design (Lemma A.1 relaxation), the pages' examples."""
    n = 0
    ns: dict = {}
    for name, text in _texts():
        for code, shell in _blocks(text):
            _exec(code, shell, ns, scratch, name)
            n += 1
        if name == "README.md":       # the tour: tracks, never saturates, certified on the run
            met = ns["met"]
            assert met["error_after_transient"] < 0.01 and met["saturated_steps"] == 0
            assert met["certificate"]["applies"] and met["certificate"]["holds"]
    assert n >= 4
