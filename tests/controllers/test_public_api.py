"""The packages' public names: every name in ``__all__`` resolves, imports stay light, and the
layering holds (envs never imports controllers, models imports neither)."""
from __future__ import annotations

import subprocess
import sys

import pytest

import controllers
import envs
import models


@pytest.mark.parametrize("pkg", [models, controllers, envs], ids=lambda p: p.__name__)
def test_every_exported_name_resolves(pkg):
    missing = [n for n in pkg.__all__ if getattr(pkg, n, None) is None]
    assert not missing and len(pkg.__all__) >= 10


def _modules_after(code: str) -> set[str]:
    out = subprocess.run([sys.executable, "-c", code + "\nimport sys; print(' '.join(sorted(sys.modules)))"],
                         capture_output=True, text=True, timeout=120, check=True).stdout
    return set(out.split())


def test_pdc_policy_import_does_not_load_cvxpy():
    mods = _modules_after("from controllers.pdc import PDCPolicy")
    assert "cvxpy" not in mods and "controllers" in mods


def test_importing_the_packages_is_lazy():
    mods = _modules_after("import controllers, models")
    assert not {"cvxpy", "controllers.pdc", "controllers.lmi", "mujoco", "gymnasium"} & mods


def test_layering_envs_never_import_controllers_models_import_neither():
    """Run a rollout, a sweep's grid parsing and the episode loop (envs) and build a model
    (models): no controllers module may appear; models alone loads no envs either."""
    mods = _modules_after("import envs, envs.testbed, envs.sweep, envs.grid, envs.episode, envs.video, envs.plots, "
                          "envs.benchmark, envs.cli")
    assert not any(m == "controllers" or m.startswith("controllers.") for m in mods)
    mods = _modules_after("import models.library, models.io; models.library.get_model('two_link_9rule')")
    assert not any(m.split(".")[0] in ("controllers", "envs") for m in mods)
