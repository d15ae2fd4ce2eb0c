"""The Ray backend of the sweep (envs.ray_backend): same results.csv as the local backend,
per-task failures as failed rows, a clear error without Ray.  Local Ray with 2 CPUs, no
dashboard, shut down afterwards (about 10-20 s here, mostly Ray's start)."""
from __future__ import annotations

import builtins

import pytest

from tsfuzzy.controllers.baselines import regulation_policy
from tsfuzzy.controllers.evaluation import load_source
from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.sweep import sweep
from tsfuzzy.models.printed.seed003 import K23

GRID = ["mass=0.9,1.1", "delay=0,0.024"]


class Fragile:
    """K(23), but raises inside the episode when the mass scale is 1.1 (a per-cell failure)."""

    def __init__(self):
        self.inner = regulation_policy(K23)
        self.label, self.kind, self.path = "fragile", "policy", None

    def defaults(self, n_x):
        return {}

    def cost_weights(self, n_x, n_u):
        return None, None

    def policy_for(self, env):
        if env.unwrapped.specs["perturbation"].scale.get("link1") == 1.1:
            raise RuntimeError("boom at mass 1.1")
        return self.inner, {"label": self.label}

    def assess(self, traj, conditions):
        return {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False, "reasons": []}


@pytest.fixture(scope="module")
def ray_local():
    """A Ray of this test process (the caller's Ray: the backend runs its driver in here), with
    its session folder in a temporary folder, removed afterwards (not in /tmp/ray)."""
    import shutil
    import tempfile

    ray = pytest.importorskip("ray", reason="the Ray extra is not installed: pip install -e '.[cluster]'")
    temp = tempfile.mkdtemp(prefix="tsfz-ray-", dir="/tmp")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False, _temp_dir=temp)
    yield ray
    ray.shutdown()
    shutil.rmtree(temp, ignore_errors=True)


@pytest.mark.slow
def test_ray_sweep_is_byte_identical_to_the_local_one(tmp_path, ray_local):
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", t_final=1.0)
    srcs = [load_source(regulation_policy(K23), "k23"), load_source("zero")]
    loc = sweep(cfg, srcs, GRID, out_dir=tmp_path / "local", workers=1, progress=False)
    ray_ = sweep(cfg, srcs, GRID, out_dir=tmp_path / "ray", workers=2, progress=False, backend="ray")
    a = (tmp_path / "local" / "results.csv").read_bytes()
    b = (tmp_path / "ray" / "results.csv").read_bytes()
    assert a == b and len(a.decode().splitlines()) == 1 + 2 * 4
    assert ray_["summary"]["timing"]["backend"] == "ray" and loc["summary"]["timing"]["backend"] == "local"
    assert ray_local.is_initialized()        # a Ray it did not start is left running


def test_a_failing_episode_is_a_failed_row_not_a_crash(tmp_path, ray_local):
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", t_final=0.5)
    res = sweep(cfg, [Fragile()], ["mass=1.0,1.1"], out_dir=tmp_path / "r", workers=2, progress=False,
                backend="ray")
    failed = res["failed"]
    assert len(failed) == 1 and failed[0]["mass"] == 1.1 and "boom at mass 1.1" in failed[0]["failed"]
    ok = [r for r in res["rows"] if not r.get("failed")]
    assert len(ok) == 1 and ok[0]["mass"] == 1.0 and ok[0]["converged"] is not None
    assert res["summary"]["timing"]["episodes_failed"] == 1


def test_without_ray_the_error_names_the_extra(tmp_path, monkeypatch):
    real = builtins.__import__

    def no_ray(name, *a, **k):
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", t_final=0.1)
    with pytest.raises(ValueError, match=r"\.\[cluster\]"):
        sweep(cfg, [load_source("zero")], ["mass=1.0"], out_dir=tmp_path / "x", backend="ray", progress=False)
    assert not (tmp_path / "x").exists()
    with pytest.raises(ValueError, match="backend must be"):
        sweep(cfg, [load_source("zero")], ["mass=1.0"], out_dir=tmp_path / "x", backend="dask", progress=False)

