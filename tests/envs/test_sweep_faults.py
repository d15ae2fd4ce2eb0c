"""The sweep's worker pool under faults (issue 13 item 1) and the sweep's up-front checks
(items 3, 11): dead workers are retried once then failed, time-outs fail, nothing hangs, results
stay byte-identical for any worker count."""
from __future__ import annotations

import importlib
import json
import os
import signal
import time

import pytest

from tsfuzzy.envs.config import EpisodeConfig
from tsfuzzy.envs.guards import MAX_EPISODES, check_memory

sw = importlib.import_module("tsfuzzy.envs.sweep")   # envs.sweep is also the name of the function in envs

FAST = EpisodeConfig("TSFuzzy/Lee4-v0", t_final=0.3)
DUMMY_INIT = (None,) * 7


def _tasks(n):
    return [sw._Task(i, 0, (), i) for i in range(n)]


@pytest.fixture
def fake_task(monkeypatch):
    """Replace the episode by ``behave(task)`` (the forked workers inherit the patch)."""
    def install(behave):
        monkeypatch.setattr(sw, "_worker_init", lambda *a: None)
        monkeypatch.setattr(sw, "_run_task", behave)
    return install


def _ok(task):
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "metrics": {"v": task.index}, "wall_s": 0.0}


def test_a_worker_killed_every_time_is_retried_once_then_a_failed_cell(fake_task):
    def behave(task):
        if task.index == 2:
            os.kill(os.getpid(), signal.SIGKILL)
        return _ok(task)
    fake_task(behave)
    logs = []
    t0 = time.monotonic()
    res = sw.run_tasks(_tasks(6), 2, DUMMY_INIT, progress=False, log=logs.append)
    assert time.monotonic() - t0 < 20
    assert [r["index"] for r in res] == list(range(6))
    assert [r["metrics"]["v"] for r in res if "failed" not in r] == [0, 1, 3, 4, 5]
    assert "killed by signal SIGKILL (2 attempts)" in res[2]["failed"]
    assert len(logs) == 2 and "running it again" in logs[0] and "reported as failed" in logs[1]


def test_a_worker_killed_once_is_replaced_and_its_episode_rerun(fake_task, tmp_path):
    flag = tmp_path / "died"

    def behave(task):
        if task.index == 1 and not flag.exists():
            flag.write_text("x")
            os._exit(139)          # like a segfault's exit
        return _ok(task)
    fake_task(behave)
    logs = []
    res = sw.run_tasks(_tasks(4), 2, DUMMY_INIT, progress=False, log=logs.append)
    assert [r.get("failed") for r in res] == [None] * 4 and res[1]["metrics"]["v"] == 1
    assert len(logs) == 1 and "exited with status 139 during episode 1" in logs[0]


def test_a_task_over_the_timeout_is_killed_and_failed_also_with_one_worker(fake_task):
    def behave(task):
        if task.index == 0:
            time.sleep(120)
        return _ok(task)
    fake_task(behave)
    t0 = time.monotonic()
    res = sw.run_tasks(_tasks(3), 1, DUMMY_INIT, progress=False, task_timeout=1.0, log=lambda m: None)
    assert time.monotonic() - t0 < 15
    assert res[0]["failed"] == "timed out after 1 s" and [r["metrics"]["v"] for r in res[1:]] == [1, 2]


def test_an_exception_in_an_episode_stops_the_sweep_with_that_exception(fake_task):
    def behave(task):
        if task.index == 1:
            raise ValueError("grid field mass=7: bad value")
        return _ok(task)
    fake_task(behave)
    with pytest.raises(ValueError, match="mass=7: bad value"):
        sw.run_tasks(_tasks(4), 2, DUMMY_INIT, progress=False)


def test_failed_cells_in_results_csv_and_summary(tmp_path, monkeypatch):
    from tsfuzzy.controllers.evaluation import load_source

    real = sw._run_task

    def behave(task):
        if task.index == 1:
            os.kill(os.getpid(), signal.SIGKILL)
        return real(task)
    monkeypatch.setattr(sw, "_run_task", behave)
    out = tmp_path / "sw"
    res = sw.sweep(FAST, [load_source("zero")], ["x0.0=0.1,0.2,0.3"], out_dir=out, workers=2, progress=False)
    lines = (out / "results.csv").read_text().splitlines()
    head = lines[0].split(",")
    assert head[-1] == "failed" and len(lines) == 4
    row = dict(zip(head, lines[2].split(",")))
    assert row["episode"] == "1" and row["x0.0"] == "0.2" and row["ise"] == ""
    assert "killed by signal SIGKILL (2 attempts)" in row["failed"]
    s = json.loads((out / "summary.json").read_text())
    d = s["designs"]["zero"]
    assert d["episodes"] == 2 and d["episodes_failed"] == 1
    assert d["episodes_failed_at"][0]["x0.0"] == 0.2 and s["timing"]["episodes_failed"] == 1
    assert len(res["failed"]) == 1
    assert sorted(p.name for p in out.iterdir()) == ["heatmap_zero.png", "results.csv", "summary.json"]


def test_results_csv_byte_identical_for_one_and_three_workers_with_the_own_pool(tmp_path):
    from tsfuzzy.controllers.evaluation import load_source

    csv = []
    for w in (1, 3):
        sw.sweep(FAST, [load_source("zero"), load_source("lqr")], ["x0.0=0.1,0.3", "init_noise=0,0.01"],
                 episodes=2, out_dir=tmp_path / f"w{w}", workers=w, progress=False)
        csv.append((tmp_path / f"w{w}" / "results.csv").read_bytes())
    assert csv[0] == csv[1] and csv[0].count(b"\n") == 1 + 2 * 4 * 2 and b"failed" not in csv[0]


@pytest.mark.parametrize("kw, pattern", [
    ({"workers": 0}, "--workers must be a positive integer, got 0"),
    ({"workers": -3}, "--workers must be a positive integer, got -3"),
    ({"converge_tol": -1.0}, "--converge-tol must be > 0, got -1.0"),
    ({"transient": float("nan")}, "--transient must be finite, got nan"),
    ({"transient": 100.0}, r"--transient 100 s is not within the episode \(duration 0.3 s\)"),
    ({"task_timeout": 0.0}, "--task-timeout must be > 0 s"),
    ({"episodes": 0}, "--episodes must be a positive integer, got 0"),
])
def test_bad_sweep_options_are_refused_before_any_episode(tmp_path, kw, pattern):
    from tsfuzzy.controllers.evaluation import load_source

    with pytest.raises(ValueError, match=pattern):
        sw.sweep(FAST, [load_source("zero")], ["x0.0=0.1,0.2"], out_dir=tmp_path / "o", progress=False, **kw)
    assert list(tmp_path.iterdir()) == []


def test_a_transient_beyond_a_duration_axis_value_is_refused(tmp_path):
    from tsfuzzy.controllers.evaluation import load_source

    with pytest.raises(ValueError, match=r"--transient 0.5 s is not within the episode \(duration 0.2 s\)"):
        sw.sweep(FAST, [load_source("zero")], ["t_final=0.2,1"], transient=0.5, out_dir=tmp_path / "o",
                 progress=False)


def test_huge_grids_are_refused_at_once_without_yes(tmp_path):
    from tsfuzzy.controllers.evaluation import load_source

    t0 = time.monotonic()
    msg = r"has 1000000 grid point\(s\) x 1 design\(s\) x 1 episode\(s\) = 1000000 episodes"
    with pytest.raises(ValueError, match=msg):
        sw.sweep(FAST, [load_source("zero")], ["x0.0=0:1:1000", "x0.1=0:1:1000"], out_dir=tmp_path / "o",
                 progress=False)
    assert time.monotonic() - t0 < 2 and MAX_EPISODES == 100_000


def test_a_long_axis_validates_in_bounded_time(tmp_path, monkeypatch):
    from tsfuzzy.envs import grid

    built = []
    real = grid.make_env
    monkeypatch.setattr(grid, "make_env", lambda *a, **k: built.append(1) or real(*a, **k))
    grid.validate_grid("TSFuzzy/Lee4-v0", {}, [("x0.0", [i / 5000 for i in range(5000)])],
                       {"n_x": 4, "perturbable": (), "params_fields": ()})
    assert len(built) == grid.VALIDATE_PER_AXIS


def test_memory_need_is_estimated_and_refused_with_the_figure(tmp_path):
    from tsfuzzy.controllers.evaluation import load_source

    cfg = EpisodeConfig("TSFuzzy/Lee4-v0", t_final=1e9)
    t0 = time.monotonic()
    # 2 workers, or 1 on a 1-CPU machine (--workers is capped at the CPU count)
    with pytest.raises(ValueError, match=r"the sweep needs about [\d.]+ [PT]B of memory \([12] worker\(s\) x 1e\+09 s "
                                         r"at 1 ms: 1000000000001 steps"):
        sw.sweep(cfg, [load_source("zero")], ["x0.0=0.1,0.2"], out_dir=tmp_path / "o", workers=2, progress=False)
    assert time.monotonic() - t0 < 5 and list(tmp_path.iterdir()) == []
    with pytest.raises(ValueError, match=r"needs about 2 GB of memory \(x\), but only 1 GB is available"):
        check_memory(2e9, "x", what="the run", available=10**9)
