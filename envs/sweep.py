"""Sweeps: every source x grid point x episode, in parallel worker processes, written as
results.csv, summary.json and one heat map per source -- all or nothing.

Episode k of a grid point uses seed ``cfg.seed + k`` for every source (common random
numbers).  Rows are ordered by (source, grid point in axis order, episode) and floats are
written with ``repr``: results.csv is byte-identical for any worker count.  The worker pool is
managed in one place, :func:`run_tasks`; files are written through :class:`models.io.StagingDir`.
"""
from __future__ import annotations

import csv
import itertools
import json
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from models.io import StagingDir, to_jsonable

from . import metrics as _metrics
from .config import EpisodeConfig, env_kwargs, make_env, plant_info
from .episode import run_episode
from .grid import apply_field, parse_grid, validate_grid
from .testbed import _as_source, measure

__all__ = ["sweep", "summarize", "run_tasks"]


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


def _row(res: dict, sources, axes) -> dict[str, Any]:
    """One results.csv row: episode, design, grid values, seed, every scalar metric, certificate."""
    met = res["metrics"]
    row: dict[str, Any] = {"episode": res["index"], "design": sources[res["source"]].label}
    for (name, _), v in zip(axes, res["point"]):
        row[name] = v
    row["seed"] = res["seed"]
    for k, v in met.items():
        if k == "certificate":
            continue
        if isinstance(v, list):
            for i, x in enumerate(v):
                row[f"{k}[{i}]"] = x
        else:
            row[k] = v
    c = met["certificate"]
    for k in ("kind", "bound", "measured", "holds", "applies"):
        row[f"certificate_{k}"] = c.get(k)
    row["certificate_reasons"] = "; ".join(c.get("reasons") or [])
    return row


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _status(rows: list[dict]) -> str:
    """Grid-point status of one design over its episodes."""
    applies = [r["certificate_applies"] for r in rows]
    holds = [r["certificate_holds"] for r in rows]
    if any(a and h is False for a, h in zip(applies, holds)):
        return "certificate failed"
    if all(r["diverged"] for r in rows):
        return "diverged"
    if all(a for a in applies) and all(h for h in holds):
        return "certificate held"
    if all(r["converged"] for r in rows):
        return "stable, certificate not applicable"
    if any(r["diverged"] for r in rows):
        return "diverged in some episodes"
    return "bounded, not converged"


def summarize(rows: list[dict], sources, axes, metric: str) -> dict[str, Any]:
    """summary.json's per-design content."""
    out = {}
    for si, src in enumerate(sources):
        mine = [r for r in rows if r["design"] == src.label]
        pts: dict[tuple, list] = {}
        for r in mine:
            pts.setdefault(tuple(r[a] for a, _ in axes), []).append(r)
        points = []
        lists = {"certificate held": [], "certificate failed": [], "stable, certificate not applicable": [],
                 "diverged": [], "diverged in some episodes": [], "bounded, not converged": []}
        for key, rs in pts.items():
            grid = {a: v for (a, _), v in zip(axes, key)}
            st = _status(rs)
            vals = [r.get(metric) for r in rs if isinstance(r.get(metric), (int, float))]
            reasons = sorted({x for r in rs for x in (r["certificate_reasons"].split("; ") if r["certificate_reasons"] else [])})
            points.append({"grid": grid, "episodes": len(rs), "status": st,
                           "applies": sum(bool(r["certificate_applies"]) for r in rs),
                           "holds": sum(r["certificate_holds"] is True for r in rs),
                           "converged": sum(bool(r["converged"]) for r in rs),
                           "diverged": sum(bool(r["diverged"]) for r in rs),
                           metric: float(np.mean(vals)) if vals else None,
                           "reasons_not_applicable": reasons})
            lists[st].append(grid)
        kind = mine[0]["certificate_kind"] if mine else None
        n_app = sum(bool(r["certificate_applies"]) for r in mine)
        out[src.label] = {
            "source": getattr(src, "path", None) or src.kind, "certificate_kind": kind, "episodes": len(mine),
            "counts": {
                "certificate_applied": n_app,
                "applied_and_held": sum(bool(r["certificate_applies"]) and r["certificate_holds"] is True for r in mine),
                "applied_and_failed": sum(bool(r["certificate_applies"]) and r["certificate_holds"] is False for r in mine),
                "not_applicable_but_held": sum((not r["certificate_applies"]) and r["certificate_holds"] is True for r in mine),
                "not_applicable_but_stable": sum((not r["certificate_applies"]) and bool(r["converged"]) for r in mine),
                "converged": sum(bool(r["converged"]) for r in mine),
                "diverged": sum(bool(r["diverged"]) for r in mine),
            },
            "held_at": lists["certificate held"], "failed_at": lists["certificate failed"],
            "stable_without_certificate_at": lists["stable, certificate not applicable"],
            "diverged_at": lists["diverged"] + lists["diverged in some episodes"],
            "bounded_not_converged_at": lists["bounded, not converged"],
            "points": points,
        }
    return out



def run_tasks(tasks: Sequence[_Task], workers: int, initargs: tuple, progress: bool = True) -> list[dict[str, Any]]:
    """Run ``tasks`` with ``workers`` processes (1: in this process); results in task order.

    The one place where sweep workers are created, fed and joined (``fork`` where available,
    else ``spawn``; each worker gets ``initargs`` once through :func:`_worker_init`).
    """
    import multiprocessing as mp

    results = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="episodes", unit="ep", file=sys.stderr, dynamic_ncols=True)
    try:
        if workers == 1:
            _worker_init(*initargs)
            for tk in tasks:
                results.append(_run_task(tk))
                bar is not None and bar.update(1)
        else:
            ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
            with ctx.Pool(workers, initializer=_worker_init, initargs=initargs) as pool:
                for res in pool.imap_unordered(_run_task, tasks, chunksize=1):
                    results.append(res)
                    bar is not None and bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    results.sort(key=lambda r: r["index"])
    return results


def _unique_labels(srcs) -> None:
    labels = [s.label for s in srcs]
    for i, lab in enumerate(labels):
        if labels.count(lab) > 1:
            srcs[i].label = f"{lab}#{labels[:i + 1].count(lab)}"


def _check_setup(cfg: EpisodeConfig, srcs, axes, plant, base_kw, metric, heatmap_axes) -> None:
    """Everything that can be wrong, before any episode runs: plant compatibility of every
    source, every grid value, the metric and the heat-map axes."""
    env = make_env(cfg.env_id, base_kw)
    try:
        for s in srcs:
            if s.kind == "design" or s.kind == "baseline:lqr":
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


def _write_csv(path: Path, rows: list[dict]) -> None:
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    with open(path, "w", newline="") as fh:
        wr = csv.writer(fh, lineterminator="\n")
        wr.writerow(cols)
        for r in rows:
            wr.writerow([_fmt(r.get(c)) for c in cols])


def sweep(cfg: EpisodeConfig, sources: Sequence[Any], grid: Sequence[str] | Sequence[tuple], *, out_dir: str | Path,
          episodes: int = 1, workers: int | None = None, metric: str = "error_after_transient",
          heatmap_axes: Sequence[str] | None = None, transient: float | None = None, converge_tol: float = 0.1,
          progress: bool = True, log_color: bool | None = None) -> dict[str, Any]:
    """Every source x grid point x episode; write results.csv, summary.json, heatmap_<label>.png
    into ``out_dir`` (module docstring).  ``sources``: :class:`envs.testbed.Source` objects
    (``controllers.evaluation.load_source``); ``grid``: ``["mass=0.8:1.2:5", ...]`` or
    ``[(field, values), ...]`` (:mod:`envs.grid`).

    Returns ``{"rows", "summary", "files", "wall_s", "run_s"}``.
    """
    srcs = [_as_source(s) for s in sources]
    if not srcs:
        raise ValueError("nothing to evaluate: give at least one --design (or --baseline)")
    _unique_labels(srcs)
    axes = parse_grid(grid) if grid and isinstance(grid[0], str) else [(a, list(v)) for a, v in grid]
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    plant = plant_info(cfg.env_id)
    first = next((s for s in srcs if s.kind == "design"), None)
    base_kw = env_kwargs(cfg, defaults=None if first is None else first.defaults(plant["n_x"]), plant=plant)
    _check_setup(cfg, srcs, axes, plant, base_kw, metric, heatmap_axes)
    points = list(itertools.product(*[v for _, v in axes])) if axes else [()]
    tasks = [_Task(i, si, p, cfg.seed + e) for i, (si, p, e) in
             enumerate(itertools.product(range(len(srcs)), points, range(episodes)))]
    workers = max(1, min(int(workers or os.cpu_count() or 1), len(tasks)))
    t0 = time.perf_counter()
    with StagingDir(out_dir) as stage:
        initargs = (cfg.env_id, srcs, base_kw, axes, plant, transient, converge_tol)
        t_run = time.perf_counter()
        results = run_tasks(tasks, workers, initargs, progress)
        run_s = time.perf_counter() - t_run
        rows = [_row(r, srcs, axes) for r in results]
        _write_csv(stage.path("results.csv"), rows)
        summ = {
            "env_id": cfg.env_id, "config": cfg.to_dict(), "grid": {a: v for a, v in axes},
            "episodes_per_point": episodes, "seeds": [cfg.seed + e for e in range(episodes)],
            "metric": metric, "designs": summarize(rows, srcs, axes, metric),
            "timing": {"workers": workers, "episodes": len(tasks), "episodes_s": run_s,
                       "episodes_per_s": len(tasks) / run_s if run_s > 0 else None,
                       "episode_wall_s_mean": float(np.mean([r["wall_s"] for r in results]))},
        }
        with open(stage.path("summary.json"), "w") as fh:
            json.dump(to_jsonable(summ), fh, indent=1)
        if axes:
            from .plots import plot_heatmap

            hx = list(heatmap_axes) if heatmap_axes else [a for a, _ in axes[:2]]
            for src in srcs:
                mine = [r for r in rows if r["design"] == src.label]
                plot_heatmap(mine, hx, metric, stage.path(f"heatmap_{_safe(src.label)}.png"),
                             title=f"{cfg.env_id} - {src.label}", log=log_color)
    return {"rows": rows, "summary": summ, "files": [str(f) for f in stage.files],
            "wall_s": time.perf_counter() - t0, "run_s": run_s}


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)
