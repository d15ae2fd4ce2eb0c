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
from .guards import (check_grid_size, check_measure_options, check_memory, check_task_timeout, check_workers,
                     episode_bytes)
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


def _row(res: dict, sources, axes) -> dict[str, Any]:
    """One results.csv row: episode, design, grid values, seed, every scalar metric, certificate
    (a failed episode: the ``failed`` reason, no metrics)."""
    row: dict[str, Any] = {"episode": res["index"], "design": sources[res["source"]].label}
    for (name, _), v in zip(axes, res["point"]):
        row[name] = v
    row["seed"] = res["seed"]
    if "failed" in res:
        row["failed"] = res["failed"]
        return row
    met = res["metrics"]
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
    """summary.json's per-design content.  Failed episodes (a worker died twice, or timed out)
    count in ``episodes_failed`` / ``episodes_failed_at`` and nowhere else."""
    out = {}
    for si, src in enumerate(sources):
        every = [r for r in rows if r["design"] == src.label]
        lost = [r for r in every if r.get("failed")]
        mine = [r for r in every if not r.get("failed")]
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
            "episodes_failed": len(lost),
            "episodes_failed_at": [{**{a: r[a] for a, _ in axes}, "seed": r["seed"], "reason": r["failed"]}
                                   for r in lost],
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



class TaskError(RuntimeError):
    """An episode raised in a worker process (the original exception could not be re-raised)."""


def _describe_exit(code: int | None) -> str:
    import signal as _signal

    if code is None:
        return "still running"
    if code < 0:
        try:
            return f"killed by signal {_signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exited with status {code}"


def _worker_main(conn, initargs, parent_pid: int) -> None:
    """A sweep worker: tasks in, results out over ``conn`` until told to stop (None), the pipe
    closes or the parent is gone.  Ctrl-C reaches the whole process group: the parent handles
    it, workers ignore it."""
    import pickle
    import signal as _signal

    _signal.signal(_signal.SIGINT, _signal.SIG_IGN)
    _signal.signal(_signal.SIGTERM, _signal.SIG_DFL)
    if hasattr(_signal, "pthread_sigmask"):  # blocked by the parent around the start (see _Worker)
        _signal.pthread_sigmask(_signal.SIG_UNBLOCK, {_signal.SIGINT, _signal.SIGTERM})
    _worker_init(*initargs)
    while True:
        try:
            if not conn.poll(1.0):
                if os.getppid() != parent_pid:
                    return
                continue
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            out = ("ok", _run_task(task))
        except Exception as exc:  # noqa: BLE001 - re-raised in the parent
            try:
                pickle.dumps(exc)
                out = ("error", exc)
            except Exception:  # noqa: BLE001
                out = ("error", TaskError(f"{type(exc).__name__}: {exc}"))
        try:
            conn.send(out)
        except (BrokenPipeError, OSError):
            return


class _Worker:
    """One worker process of :func:`run_tasks`, its pipe and its task in flight."""

    def __init__(self, ctx, initargs):
        self.conn, child = ctx.Pipe(duplex=True)
        import signal as _signal
        import threading

        self.proc = ctx.Process(target=_worker_main, args=(child, initargs, os.getpid()), daemon=True)
        hold = hasattr(_signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
        # a Ctrl-C during the fork must not reach the child before it ignores SIGINT (a traceback)
        old = _signal.pthread_sigmask(_signal.SIG_BLOCK, {_signal.SIGINT, _signal.SIGTERM}) if hold else None
        try:
            self.proc.start()
        finally:
            if hold:
                _signal.pthread_sigmask(_signal.SIG_SETMASK, old)
        child.close()
        self.task: _Task | None = None
        self.deadline: float | None = None

    def give(self, task: _Task, timeout: float | None) -> None:
        self.task = task
        self.deadline = None if timeout is None else time.monotonic() + timeout
        self.conn.send(task)

    def stop(self, force: bool = False) -> None:
        if not force and self.proc.is_alive():
            try:
                self.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            self.proc.join(2.0)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(2.0)
        self.conn.close()


def _failed(task: _Task, reason: str) -> dict[str, Any]:
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "failed": reason}


def run_tasks(tasks: Sequence[_Task], workers: int, initargs: tuple, progress: bool = True, *,
              task_timeout: float | None = None, retries: int = 1, log=None) -> list[dict[str, Any]]:
    """Run ``tasks`` with ``workers`` processes (1 without ``task_timeout``: in this process);
    results in task order.

    The one place where sweep workers are created, fed and joined (``fork`` where available,
    else ``spawn``; each worker gets ``initargs`` once through :func:`_worker_init`).  A small
    pool of its own, one task in flight per worker, so that nothing is lost:

    * a worker that dies (SIGKILL by the OOM killer, a segfault) is noticed at once (its
      process sentinel); its task runs again on a fresh worker, up to ``retries`` times, and
      then comes back as a *failed* result ``{"index", ..., "failed": reason}``;
    * a task running longer than ``task_timeout`` seconds gets its worker killed and comes back
      failed ("timed out"; not retried: the episodes are deterministic);
    * an exception inside an episode is re-raised here (the sweep stops; ValueError stays a
      ValueError);
    * on any exit (KeyboardInterrupt and SIGTERM included) every worker is killed.

    ``log(msg)`` reports deaths and retries (default: stderr).
    """
    import multiprocessing as mp
    from collections import deque
    from multiprocessing.connection import wait

    if log is None:
        def log(msg):
            print(f"warning: {msg}", file=sys.stderr, flush=True)

    results: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="episodes", unit="ep", file=sys.stderr, dynamic_ncols=True)
    pool: list[_Worker] = []
    try:
        if workers == 1 and task_timeout is None:
            _worker_init(*initargs)
            for tk in tasks:
                results.append(_run_task(tk))
                bar is not None and bar.update(1)
        else:
            ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
            pending = deque(tasks)
            tries: dict[int, int] = {}
            n = max(1, min(int(workers), len(tasks)))
            pool = [_Worker(ctx, initargs) for _ in range(n)]

            def finish(res):
                results.append(res)
                bar is not None and bar.update(1)

            while pending or any(w.task is not None for w in pool):
                for i, w in enumerate(pool):
                    if w.task is None and pending and not w.proc.is_alive():  # died while idle
                        w.stop(force=True)
                        pool[i] = w = _Worker(ctx, initargs)
                    if w.task is None and pending:
                        try:
                            w.give(pending.popleft(), task_timeout)
                        except (BrokenPipeError, OSError):
                            pending.appendleft(w.task)
                            w.task = None
                busy = [w for w in pool if w.task is not None]
                deadlines = [w.deadline for w in busy if w.deadline is not None]
                timeout = None if not deadlines else max(0.0, min(deadlines) - time.monotonic())
                ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in pool], timeout))
                replace = []
                for w in pool:
                    got = None
                    if w.task is not None and w.conn in ready:
                        try:
                            got = w.conn.recv()
                        except (EOFError, OSError):
                            got = None
                    if got is not None:
                        status, payload = got
                        w.task, w.deadline = None, None
                        if status == "error":
                            raise payload
                        finish(payload)
                        continue
                    if w.proc.sentinel in ready or (w.task is not None and not w.proc.is_alive()):
                        w.proc.join(1.0)
                        why = f"worker {w.proc.pid} {_describe_exit(w.proc.exitcode)}"
                        if w.task is not None:
                            tk = w.task
                            tries[tk.index] = tries.get(tk.index, 0) + 1
                            if tries[tk.index] <= retries:
                                log(f"{why} during episode {tk.index}; running it again on a fresh worker")
                                pending.appendleft(tk)
                            else:
                                log(f"{why} during episode {tk.index} again; reported as failed")
                                finish(_failed(tk, f"{why} ({tries[tk.index]} attempts)"))
                        replace.append(w)
                    elif w.task is not None and w.deadline is not None and time.monotonic() >= w.deadline:
                        tk = w.task
                        log(f"episode {tk.index} ran longer than {task_timeout:g} s; worker {w.proc.pid} killed, "
                            "reported as failed")
                        finish(_failed(tk, f"timed out after {task_timeout:g} s"))
                        w.task = None
                        w.stop(force=True)
                        replace.append(w)
                for w in replace:
                    i = pool.index(w)
                    w.task = None
                    w.stop(force=True)
                    if pending:
                        pool[i] = _Worker(ctx, initargs)
                    else:
                        pool.pop(i)
    finally:
        for w in pool:
            w.stop(force=w.task is not None)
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
            if k not in cols and k != "failed":
                cols.append(k)
    if any("failed" in r for r in rows):
        cols.append("failed")
    with open(path, "w", newline="") as fh:
        wr = csv.writer(fh, lineterminator="\n")
        wr.writerow(cols)
        for r in rows:
            wr.writerow([_fmt(r.get(c)) for c in cols])


def sweep(cfg: EpisodeConfig, sources: Sequence[Any], grid: Sequence[str] | Sequence[tuple], *, out_dir: str | Path,
          episodes: int = 1, workers: int | None = None, metric: str = "error_after_transient",
          heatmap_axes: Sequence[str] | None = None, transient: float | None = None, converge_tol: float = 0.1,
          progress: bool = True, log_color: bool | None = None, task_timeout: float | None = None,
          retries: int = 1, yes: bool = False, backend: str = "local", address: str | None = None) -> dict[str, Any]:
    """Every source x grid point x episode; write results.csv, summary.json, heatmap_<label>.png
    into ``out_dir`` (module docstring).  ``sources``: :class:`envs.testbed.Source` objects
    (``controllers.evaluation.load_source``); ``grid``: ``["mass=0.8:1.2:5", ...]`` or
    ``[(field, values), ...]`` (:mod:`envs.grid`).

    ``workers``: a positive integer (None: the CPU count).  A worker that dies has its episode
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

    Returns ``{"rows", "summary", "files", "wall_s", "run_s", "failed"}``.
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
    first = next((s for s in srcs if s.kind == "design"), None)
    base_kw = env_kwargs(cfg, defaults=None if first is None else first.defaults(plant["n_x"]), plant=plant)
    n_tasks = n_points * len(srcs) * episodes
    workers = max(1, min(int(workers or os.cpu_count() or 1), n_tasks))
    _check_setup(cfg, srcs, axes, plant, base_kw, metric, heatmap_axes)
    _check_run(cfg, base_kw, axes, transient, converge_tol, workers)
    stage = StagingDir(out_dir)  # refuses a bad --out before any episode runs
    try:
        points = list(itertools.product(*[v for _, v in axes])) if axes else [()]
        tasks = [_Task(i, si, p, cfg.seed + e) for i, (si, p, e) in
                 enumerate(itertools.product(range(len(srcs)), points, range(episodes)))]
        t0 = time.perf_counter()
        initargs = (cfg.env_id, srcs, base_kw, axes, plant, transient, converge_tol)
        t_run = time.perf_counter()
        if backend == "ray":  # the same tasks on Ray (envs.ray_backend): per-task failures, same rows
            from .ray_backend import run_tasks_ray

            results = run_tasks_ray(tasks, workers, initargs, progress, address=address,
                                    task_timeout=task_timeout, retries=retries)
        elif backend == "vector":  # lockstep batches on the vector env in this process (envs.vector)
            from .vector import run_tasks_vector

            results = run_tasks_vector(tasks, initargs, progress)
        else:
            results = run_tasks(tasks, workers, initargs, progress, task_timeout=task_timeout, retries=retries)
        run_s = time.perf_counter() - t_run
        rows = [_row(r, srcs, axes) for r in results]
        done = [r for r in results if "failed" not in r]
        with stage.naming("results.csv"):
            _write_csv(stage.path("results.csv"), rows)
        summ = {
            "env_id": cfg.env_id, "config": cfg.to_dict(), "grid": {a: v for a, v in axes},
            "episodes_per_point": episodes, "seeds": [cfg.seed + e for e in range(episodes)],
            "metric": metric, "designs": summarize(rows, srcs, axes, metric),
            "timing": {"backend": backend, "workers": workers, "episodes": len(tasks), "episodes_s": run_s,
                       "episodes_per_s": len(tasks) / run_s if run_s > 0 else None,
                       "episode_wall_s_mean": float(np.mean([r["wall_s"] for r in done])) if done else None,
                       "task_timeout_s": task_timeout, "episodes_failed": len(results) - len(done)},
        }
        stage.write_json("summary.json", to_jsonable(summ))
        if axes:
            from .plots import plot_heatmap

            hx = list(heatmap_axes) if heatmap_axes else [a for a, _ in axes[:2]]
            for src in srcs:
                mine = [r for r in rows if r["design"] == src.label and not r.get("failed")]
                if mine:
                    with stage.naming(f"heatmap_{_safe(src.label)}.png"):
                        plot_heatmap(mine, hx, metric, stage.path(f"heatmap_{_safe(src.label)}.png"),
                                     title=f"{cfg.env_id} - {src.label}", log=log_color)
        stage.commit()
    except BaseException:
        stage.abort()
        raise
    return {"rows": rows, "summary": summ, "files": [str(f) for f in stage.files],
            "wall_s": time.perf_counter() - t0, "run_s": run_s, "failed": [r for r in rows if r.get("failed")]}


def _check_run(cfg: EpisodeConfig, base_kw, axes, transient, converge_tol, workers: int) -> None:
    """The metric options against every episode length, and the memory of ``workers``
    episodes in flight (the longest, finest-period grid point) against what is free."""
    env = make_env(cfg.env_id, base_kw)
    try:
        u = env.unwrapped
        durations = [u.t_final] + [v for a, vals in axes if a in ("duration", "t_final") for v in vals]
        check_measure_options(transient, converge_tol, durations)
        periods = [u.control_dt] + [v / 1e3 for a, vals in axes if a == "control_dt_ms" for v in vals]
        need, how = episode_bytes(env, t_final=max(durations), control_dt=min(p for p in periods if p > 0))
    finally:
        env.close()
    check_memory(need * workers, f"{workers} worker(s) x {how}", what="the sweep")


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)
