"""The wheel holds everything a user calls from Python (the testbed is importable after
``pip install``), and the package data it declares exists."""
from __future__ import annotations

import glob
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_declared_package_data_exists():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    for pkg, patterns in conf["package-data"].items():
        folder = conf["package-dir"][pkg]
        for pat in patterns:
            assert glob.glob(str(ROOT / folder / pat)), f"{folder}/{pat} matches no file"


def test_every_package_folder_is_declared():
    """Each folder with an __init__.py under the mapped top-level folders is an installed package."""
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = set()
    for pkg, folder in conf["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            found.add(".".join((pkg, *rel)))
    assert found == set(conf["packages"])


@pytest.mark.slow
def test_wheel_contains_the_testbed_and_imports_outside_the_checkout(tmp_path):
    src = tmp_path / "src"                      # a copy, so that setuptools' build/ stays out of the checkout
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for pkg in ("tsfuzzy", "models", "controllers", "envs", "reproduction", "scripts"):
        shutil.copytree(ROOT / pkg, src / pkg, ignore=shutil.ignore_patterns("__pycache__"))
    subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "-w", str(tmp_path), "--no-deps",
                    "-q"], check=True, capture_output=True, timeout=300)
    (whl,) = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    for f in ("envs/testbed.py", "envs/sweep.py", "envs/episode.py", "envs/config.py", "envs/grid.py",
              "envs/plots.py", "envs/rendering.py", "controllers/evaluation/__init__.py", "controllers/baselines.py",
              "controllers/certificate/__init__.py", "models/io.py", "models/mjcf/two_link.xml", "__init__.py",
              "models/printed/thesis_4.py", "reproduction/report.py", "reproduction/items/core.py",
              "reproduction/thesis_ch4_figs.py", "scripts/rollout.py"):
        assert "tsfuzzy/" + f in names, f
    assert all(n.startswith(("tsfuzzy/", "tsfuzzy_testbed-")) for n in names), sorted(names)[:5]
    site = tmp_path / "site"
    with zipfile.ZipFile(whl) as z:
        z.extractall(site)
    code = ("import tsfuzzy as ts; from tsfuzzy import envs, controllers; from tsfuzzy.envs import rollout, sweep, "
            "run_episode; from tsfuzzy.reproduction import items; "
            "assert items.__file__.startswith(%r), items.__file__; "
            "assert envs.__file__.startswith(%r), envs.__file__; ts.get_model('two_link_9rule'); "
            "ts.make_env('TSFuzzy/TwoLink-v0').close(); print('ok')" % (str(site), str(site)))
    out = subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {str(site)!r}); {code}"],
                         capture_output=True, text=True, timeout=120, cwd=str(tmp_path))
    assert out.stdout.strip() == "ok", out.stderr


def test_checkout_on_the_path_finds_the_reproduction_and_the_scripts(tmp_path):
    """Without installing (PYTHONPATH=<checkout>), tsfuzzy's __path__ fallback finds reproduction/ and
    scripts/ as tsfuzzy.reproduction and tsfuzzy.scripts, from a folder with its own scripts/."""
    (tmp_path / "scripts").mkdir()
    (tmp_path / "scripts" / "__init__.py").write_text("raise ImportError('the local folder was imported')\n")
    code = ("import tsfuzzy.reproduction.items as R, tsfuzzy.scripts.reproduce as s; "
            "print(R.__file__); print(s.__file__); print(len(R.ITEMS))")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=str(tmp_path), env=env)
    assert out.returncode == 0, out.stderr
    items, script, n = out.stdout.split()
    assert Path(items) == ROOT / "reproduction" / "items" / "__init__.py"
    assert Path(script) == ROOT / "scripts" / "reproduce.py" and int(n) >= 60
