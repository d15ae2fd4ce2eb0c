"""Sweeps: every source x grid point x episode, in parallel worker processes, written as
results.csv, summary.json and one heat map per source -- all or nothing.

Episode k of a grid point uses seed ``cfg.seed + k`` for every source (common random
numbers).  Rows are ordered by (source, grid point in axis order, episode) and floats are
written with ``repr``: results.csv is byte-identical for any worker count.  The worker pool is
managed in one place, :func:`envs.pool.run_pool` (here: :func:`run_tasks`); rows and summary:
:mod:`envs.results`; files are written through :class:`models.io.StagingDir`.
"""
from __future__ import annotations

import itertools
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from tsfuzzy.models.io import StagingDir, to_jsonable
from tsfuzzy.models.resources import resident_bytes

from . import metrics as _metrics
from .config import EpisodeConfig, env_kwargs, make_env, plant_info
from .episode import run_episode
from .grid import apply_field, parse_grid, validate_grid
from .guards import (
    cap_workers,
    check_grid_size,
    check_measure_options,
    check_memory,
    check_task_timeout,
    check_workers,
    episode_bytes,
    fmt_bytes,
)
from .pool import TaskError, run_pool
from .results import _row, _write_csv, summarize
from .testbed import _as_source, measure

__all__ = ["sweep", "summarize", "run_tasks", "TaskError"]


@dataclass
class _Task:
    index: int
    source: int
    point: tuple
    seed: int


_WORKER: dict[str, Any] = {}


def _worker_init(env_id, sources, base_kw, axes, plant, transient, converge_tol) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER.update(env_id=env_id, sources=sources, base_kw=base_kw, axes=axes, plant=plant,
                   transient=transient, converge_tol=converge_tol)


def _run_task(task: _Task) -> dict[str, Any]:
    W = _WORKER
    src = W["sources"][task.source]
    kw = W["base_kw"]
    for (name, _), v in zip(W["axes"], task.point):
        kw = apply_field(kw, name, v, W["plant"])
    env = make_env(W["env_id"], kw)
    try:
        policy, _ = src.policy_for(env)
        traj = run_episode(env, policy, seed=task.seed)
        met = measure(traj, env, src, transient=W["transient"], converge_tol=W["converge_tol"])
    finally:
        env.close()
    met = to_jsonable(met)
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "metrics": met, "wall_s": traj["wall_s"]}


def run_tasks(tasks: Sequence[_Task], workers: int, initargs: tuple, progress: bool = True, *,
              task_timeout: float | None = None, retries: int = 1, log=None) -> list[dict[str, Any]]:
    """The sweep's tasks on :func:`envs.pool.run_pool` (its docstring: workers, retries, time-outs),
    each worker set up by :func:`_worker_init` and running :func:`_run_task` (both looked up
    here at call time)."""
    return run_pool(tasks, workers, initargs, progress, init=_worker_init, run=_run_task,
                    task_timeout=task_timeout, retries=retries, log=log)


def _unique_labels(srcs) -> None:
    labels = [s.label for s in srcs]
    for i, lab in enumerate(labels):
        if labels.count(lab) > 1:
            srcs[i].label = f"{lab}#{labels[:i + 1].count(lab)}"


def _shared_defaults(srcs, n_x: int) -> dict[str, Any]:
    """The env keywords every source's episodes share: the first design's suggestions (its x(0)),
    and ``reference_rate=True`` if any source asks for it (it only appends x_r' to the
    observation; the other sources read their slices and do not see it)."""
    first = next((s for s in srcs if s.kind == "design"), None)
    out = {} if first is None else dict(first.defaults(n_x))
    if any(s.defaults(n_x).get("reference_rate") for s in srcs):
        out["reference_rate"] = True
    return out


def _check_setup(cfg: EpisodeConfig, srcs, axes, plant, base_kw, metric, heatmap_axes) -> None:
    """Everything that can be wrong, before any episode runs: plant compatibility of every
    source, every grid value, the metric and the heat-map axes."""
    env = make_env(cfg.env_id, base_kw)
    try:
        for s in srcs:
            if s.kind == "design" or s.kind.startswith("baseline:"):
                s.policy_for(env)
    finally:
        env.close()
    validate_grid(cfg.env_id, base_kw, axes, plant)
    if metric not in _metrics.METRIC_DOC or metric == "divergence_reason":
        raise ValueError(f"unknown metric {metric!r}; metrics: {', '.join(_metrics.METRIC_DOC)}")
    if heatmap_axes is not None:
        for a in heatmap_axes:
            if a not in [n for n, _ in axes]:
                raise ValueError(f"heat-map axis {a!r} is not a grid field ({', '.join(n for n, _ in axes)})")


def sweep(cfg: EpisodeConfig, sources: Sequence[Any], grid: Sequence[str] | Sequence[tuple], *, out_dir: str | Path,
          episodes: int = 1, workers: int | None = None, metric: str = "error_after_transient",
          heatmap_axes: Sequence[str] | None = None, transient: float | None = None, converge_tol: float = 0.1,
          progress: bool = True, log_color: bool | None = None, task_timeout: float | None = None,
          retries: int = 1, yes: bool = False, backend: str = "local", address: str | None = None) -> dict[str, Any]:
    """Every source x grid point x episode; write results.csv, summary.json, heatmap_<label>.png
    into ``out_dir`` (module docstring).  ``sources``: :class:`envs.testbed.Source` objects
    (``controllers.evaluation.load_source``); ``grid``: ``["mass=0.8:1.2:5", ...]`` or
    ``[(field, values), ...]`` (:mod:`envs.grid`).

    ``workers``: a positive integer (None: the CPU count; more than the CPU count is capped at
    it, :func:`envs.guards.cap_workers`, noted in ``timing.workers_note``; on a Ray cluster the
    cluster's CPU count caps it instead).  A worker that dies has its episode
    re-run ``retries`` times on a fresh one, then the episode is a failed row (``failed``
    column of results.csv, ``episodes_failed`` in summary.json); ``task_timeout`` (s) kills
    and fails an episode that runs longer (:func:`run_tasks`).  Before any episode runs:
    the options (``transient`` within every episode, ``converge_tol`` > 0), the size (more than
    :data:`envs.guards.MAX_EPISODES` episodes need ``yes=True``) and the memory the
    episodes need against what is free (:func:`envs.guards.check_memory`).  ``out_dir`` holds
    exactly this run afterwards (:class:`models.io.StagingDir`).

    ``backend="ray"`` runs the same tasks on Ray (:mod:`envs.ray_backend`; ``address`` None:
    a local Ray with ``workers`` CPUs, ``"auto"``: the cluster this node belongs to);
    ``backend="vector"`` runs them in lockstep batches on the vector env in this process
    (:func:`envs.vector.run_tasks_vector`).  results.csv is byte-identical to the local backend's.

    Returns ``{"rows", "summary", "files", "wall_s", "run_s", "failed"}``.  (Over 80 lines with this
    docstring, which documents every argument; the code is about 65 lines.)
    """
    if backend not in ("local", "ray", "vector"):
        raise ValueError(f"backend must be 'local', 'ray' or 'vector', got {backend!r}")
    if address is not None and backend != "ray":
        raise ValueError("--address needs --backend ray")
    if backend == "ray":
        from .ray_backend import require_ray

        require_ray()  # a missing extra is an error before any episode runs
    srcs = [_as_source(s) for s in sources]
    if not srcs:
        raise ValueError("nothing to evaluate: give at least one --design (or --baseline)")
    _unique_labels(srcs)
    axes = parse_grid(grid) if grid and isinstance(grid[0], str) else [(a, list(v)) for a, v in grid]
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"--episodes must be a positive integer, got {episodes!r}")
    check_workers(workers)
    task_timeout = check_task_timeout(task_timeout)
    n_points = 1
    for _, v in axes:
        n_points *= len(v)
    check_grid_size(n_points, len(srcs), episodes, yes=yes)
    plant = plant_info(cfg.env_id)
    base_kw = env_kwargs(cfg, defaults=_shared_defaults(srcs, plant["n_x"]), plant=plant)
    n_tasks = n_points * len(srcs) * episodes
    requested = workers
    if backend == "ray" and address:   # a cluster: its CPU count caps the tasks in flight (envs.ray_backend)
        workers, workers_note = (None if workers is None else min(workers, n_tasks)), ""
    else:   # at most the CPU count here: more processes add memory (an interpreter and an episode each)
        workers, workers_note = cap_workers(workers, n_tasks)
    _check_setup(cfg, srcs, axes, plant, base_kw, metric, heatmap_axes)
    _check_run(cfg, base_kw, axes, transient, converge_tol, workers or 1)
    t_margins = time.perf_counter()
    _prepare_margins(cfg, srcs, axes, plant, base_kw)
    t_margins = time.perf_counter() - t_margins
    stage = StagingDir(out_dir)  # refuses a bad --out before any episode runs
    try:
        points = list(itertools.product(*[v for _, v in axes])) if axes else [()]
        tasks = [_Task(i, si, p, cfg.seed + e) for i, (si, p, e) in
                 enumerate(itertools.product(range(len(srcs)), points, range(episodes)))]
        t0 = time.perf_counter()
        initargs = (cfg.env_id, srcs, base_kw, axes, plant, transient, converge_tol)
        t_run = time.perf_counter()
        results = _run_on(backend, tasks, workers, initargs, progress, address=address,
                          task_timeout=task_timeout, retries=retries)
        run_s = time.perf_counter() - t_run
        rows = [_row(r, srcs, axes) for r in results]
        done = [r for r in results if "failed" not in r]
        with stage.naming("results.csv"):
            _write_csv(stage.path("results.csv"), rows)
        summ = {
            "env_id": cfg.env_id, "config": cfg.to_dict(), "grid": {a: v for a, v in axes},
            "episodes_per_point": episodes, "seeds": [cfg.seed + e for e in range(episodes)],
            "metric": metric, "designs": summarize(rows, srcs, axes, metric),
            "timing": {"backend": backend, "workers": workers, "workers_requested": requested,
                       "workers_note": workers_note, "episodes": len(tasks), "episodes_s": run_s,
                       "episodes_per_s": len(tasks) / run_s if run_s > 0 else None,
                       "episode_wall_s_mean": float(np.mean([r["wall_s"] for r in done])) if done else None,
                       "task_timeout_s": task_timeout, "episodes_failed": len(results) - len(done),
                       "margins_s": t_margins},
        }
        for src in srcs:   # the certified margins the grid was judged against (computed before the run)
            margins = getattr(src, "margins", None)
            if margins is not None and margins.to_dict():
                summ["designs"][src.label]["margins"] = margins.to_dict()
        stage.write_json("summary.json", to_jsonable(summ))
        if axes:
            _heatmaps(stage, cfg.env_id, srcs, axes, rows, metric, heatmap_axes, log_color)
        stage.commit()
    except BaseException:
        stage.abort()
        raise
    return {"rows": rows, "summary": summ, "files": [str(f) for f in stage.files],
            "wall_s": time.perf_counter() - t0, "run_s": run_s, "failed": [r for r in rows if r.get("failed")]}


def _prepare_margins(cfg: EpisodeConfig, srcs, axes, plant, base_kw) -> None:
    """Sources that judge runs by certificates computed from their gains (a design's certified
    delay and mass margins, ``source.prepare_margins``) compute what the grid needs here, once,
    before the tasks go to the workers (each gets the source with its cache: forked, pickled for
    Ray, the same object on the vector backend)."""
    srcs = [s for s in srcs if hasattr(s, "prepare_margins")]
    if not srcs:
        return
    from .testbed import planned_run

    runs = []
    for point in (itertools.product(*[v for _, v in axes]) if axes else [()]):
        kw = base_kw
        for (name, _), v in zip(axes, point):
            kw = apply_field(kw, name, v, plant)
        env = make_env(cfg.env_id, kw)
        try:
            run = planned_run(env)
        finally:
            env.close()
        if run is not None:
            runs.append(run)
    for s in srcs:
        s.prepare_margins(runs)


def _run_on(backend: str, tasks, workers: int, initargs: tuple, progress: bool, *, address, task_timeout,
            retries: int) -> list[dict[str, Any]]:
    """The tasks' results, in task order, from the chosen backend."""
    if backend == "ray":  # the same tasks on Ray (envs.ray_backend): per-task failures, same rows
        from .ray_backend import run_tasks_ray

        return run_tasks_ray(tasks, workers, initargs, progress, address=address,
                             task_timeout=task_timeout, retries=retries)
    if backend == "vector":  # lockstep batches on the vector env in this process (envs.vector)
        from .vector import run_tasks_vector

        return run_tasks_vector(tasks, initargs, progress)
    return run_tasks(tasks, workers, initargs, progress, task_timeout=task_timeout, retries=retries)


def _heatmaps(stage: StagingDir, env_id: str, srcs, axes, rows, metric: str, heatmap_axes, log_color) -> None:
    """heatmap_<label>.png of ``metric`` over two grid axes, one per source with episodes."""
    from .plots import plot_heatmap

    hx = list(heatmap_axes) if heatmap_axes else [a for a, _ in axes[:2]]
    for src in srcs:
        mine = [r for r in rows if r["design"] == src.label and not r.get("failed")]
        if mine:
            with stage.naming(f"heatmap_{_safe(src.label)}.png"):
                plot_heatmap(mine, hx, metric, stage.path(f"heatmap_{_safe(src.label)}.png"),
                             title=f"{env_id} - {src.label}", log=log_color)


def _check_run(cfg: EpisodeConfig, base_kw, axes, transient, converge_tol, workers: int) -> None:
    """The metric options against every episode length, and the memory of ``workers``
    episodes in flight (the longest, finest-period grid point) against what is free."""
    env = make_env(cfg.env_id, base_kw)
    try:
        u = env.unwrapped
        durations = [u.t_final] + [v for a, vals in axes if a == "t_final" for v in vals]
        check_measure_options(transient, converge_tol, durations)
        periods = [u.control_dt] + [v for a, vals in axes if a == "control_dt" for v in vals]
        need, how = episode_bytes(env, t_final=max(durations), control_dt=min(p for p in periods if p > 0))
    finally:
        env.close()
    base = resident_bytes() or 0   # a forked worker's own copy of this process, at most
    check_memory((need + base) * workers, f"{workers} worker(s) x {how} + {fmt_bytes(base)} per worker process",
                 what="the sweep")


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)
