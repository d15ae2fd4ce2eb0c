"""The packages' public names: every name in ``__all__`` resolves, imports stay light, and the
layering holds (envs never imports controllers, models imports neither)."""
from __future__ import annotations

import subprocess
import sys

import pytest

import tsfuzzy
from tsfuzzy import controllers, envs, models


@pytest.mark.parametrize("pkg", [tsfuzzy, models, controllers, envs], ids=lambda p: p.__name__)
def test_every_exported_name_resolves(pkg):
    missing = [n for n in pkg.__all__ if getattr(pkg, n, None) is None]
    assert not missing and len(pkg.__all__) >= 10


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys; print(' '.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    return set(out.split())


def test_pdc_policy_import_does_not_load_cvxpy():
    mods = _modules_after("from tsfuzzy.controllers.pdc import PDCPolicy")
    assert "cvxpy" not in mods and "tsfuzzy.controllers.pdc" in mods


def test_importing_the_packages_is_lazy():
    mods = _modules_after("import tsfuzzy, tsfuzzy.controllers, tsfuzzy.models")
    assert not {"cvxpy", "tsfuzzy.controllers.pdc", "tsfuzzy.controllers.lmi", "mujoco", "gymnasium"} & mods


def test_layering_envs_never_import_controllers_models_import_neither():
    """Run a rollout, a sweep's grid parsing and the episode loop (envs) and build a model
    (models): no controllers module may appear; models alone loads no envs either."""
    mods = _modules_after("import tsfuzzy.envs, tsfuzzy.envs.testbed, tsfuzzy.envs.sweep, tsfuzzy.envs.grid, "
                          "tsfuzzy.envs.episode, tsfuzzy.envs.video, tsfuzzy.envs.plots, tsfuzzy.envs.benchmark, "
                          "tsfuzzy.envs.cli")
    assert "tsfuzzy.envs.testbed" in mods
    assert not any(m == "tsfuzzy.controllers" or m.startswith("tsfuzzy.controllers.") for m in mods)
    mods = _modules_after("import tsfuzzy.models.library, tsfuzzy.models.io; "
                          "tsfuzzy.models.library.get_model('two_link_9rule')")
    assert "tsfuzzy.models.library" in mods
    assert not any(m.split(".")[:2] in (["tsfuzzy", "controllers"], ["tsfuzzy", "envs"]) for m in mods)


def test_a_users_own_envs_models_controllers_folders_shadow_nothing(tmp_path):
    """In a project with its own ``envs/``, ``models/`` and ``controllers/`` (common in RL code),
    ``import tsfuzzy`` still finds its own layers and every env id makes an env."""
    for name in ("envs", "models", "controllers"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text(f"raise ImportError('the user\\'s own {name} package')\n")
    code = ("import sys; sys.path.insert(0, '.'); import gymnasium as gym; import tsfuzzy as ts\n"
            "for env_id in sorted(ts.ENV_IDS):\n"
            "    env = gym.make(env_id); env.reset(seed=0); env.close()\n"
            "print(len(ts.ENV_IDS), ts.get_model('cartpole_5rule').n_rules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(len(envs.ENV_IDS)), "5"] == ["9", "5"]
