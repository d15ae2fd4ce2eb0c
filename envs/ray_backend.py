"""Sweeps on Ray: the tasks of :func:`envs.sweep.sweep` as Ray tasks (``backend="ray"``).

Same tasks, same per-task function (:func:`envs.sweep._run_task` after
:func:`envs.sweep._worker_init`), same result dicts in task order -- so results.csv is
byte-identical to the local backend for the same grid and seeds.  What differs:

* where it runs: a local Ray started here (``address=None``; ``num_cpus = workers``, no
  dashboard; shut down afterwards) or an existing cluster (``address="auto"`` on a cluster
  node, or ``"ray://HOST:10001"``; left running);
* failures are per task: an episode that raises, a worker that dies (after ``retries``
  re-runs by Ray) or an episode longer than ``task_timeout`` comes back as a *failed* result
  (``{"index", ..., "failed": reason}``, a row with the ``failed`` column), never a crash of
  the sweep;
* at most ``workers`` tasks are in flight (on a cluster: its CPU count by default), so the
  progress bar and the timeouts count from when a task really starts.

Ray is an optional extra: ``pip install -e .[cluster]`` (ray==2.61.0).  Without it
:func:`require_ray` raises :class:`RayUnavailable` (a ValueError, so the CLIs print one line)
naming the extra.
"""
from __future__ import annotations

import os
import sys
import time
import uuid
from typing import Any, Sequence

__all__ = ["RayUnavailable", "require_ray", "run_tasks_ray"]

EXTRA_HINT = "pip install -e '.[cluster]' (installs ray==2.61.0)"


class RayUnavailable(ValueError):
    """Ray is not installed (or too old): the message names the extra to install."""


def require_ray():
    """The ``ray`` module, or :class:`RayUnavailable` naming the extra to install."""
    try:
        import ray
    except ImportError as exc:
        raise RayUnavailable(f"the Ray backend needs Ray, which is not installed here ({exc}); install the "
                             f"optional extra: {EXTRA_HINT}") from None
    return ray


_TOKEN: dict[str, Any] = {}


def _ray_task(token: str, initargs_box: list, task) -> dict[str, Any]:
    """Body of one Ray task: initialize this worker for the sweep ``token`` once, run the task."""
    import importlib

    # the module (``from . import sweep`` may give envs.sweep, the lazily exported function)
    _sweep = importlib.import_module("tsfuzzy.envs.sweep")

    if _TOKEN.get("token") != token:
        import ray

        os.environ.setdefault("OMP_NUM_THREADS", "1")
        _sweep._worker_init(*ray.get(initargs_box[0]))
        _TOKEN["token"] = token
    return _sweep._run_task(task)


def _failed(task, reason: str) -> dict[str, Any]:
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "failed": " ".join(str(reason).split())[:500]}


def run_tasks_ray(tasks: Sequence[Any], workers: int | None, initargs: tuple, progress: bool = True, *,
                  address: str | None = None, task_timeout: float | None = None, retries: int = 1,
                  log=None) -> list[dict[str, Any]]:
    """Run the sweep's ``tasks`` on Ray (module docstring); results in task order."""
    ray = require_ray()
    if log is None:
        def log(msg):
            print(f"warning: {msg}", file=sys.stderr, flush=True)
    started = False
    if not ray.is_initialized():
        opts: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
        if address:
            ray.init(address=address, **opts)
        else:
            ray.init(num_cpus=max(1, int(workers or os.cpu_count() or 1)), **opts)
        started = True
    bar = None
    try:
        if workers is None or address:
            cpus = int(ray.cluster_resources().get("CPU", 1))
            workers = cpus if workers is None else int(workers)
        workers = max(1, min(int(workers), len(tasks) or 1))
        remote = ray.remote(num_cpus=1, max_retries=int(retries))(_ray_task)
        token = uuid.uuid4().hex
        box = [ray.put(initargs)]
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(tasks), desc="episodes (ray)", unit="ep", file=sys.stderr, dynamic_ncols=True)
        pending = list(reversed(tasks))
        inflight: dict[Any, tuple[Any, float]] = {}
        results: list[dict[str, Any]] = []

        def done(res):
            results.append(res)
            if bar is not None:
                bar.update(1)

        while pending or inflight:
            while pending and len(inflight) < workers:
                tk = pending.pop()
                inflight[remote.remote(token, box, tk)] = (tk, time.monotonic())
            timeout = None
            if task_timeout is not None:
                first = min(t0 for _, t0 in inflight.values())
                timeout = max(0.0, first + task_timeout - time.monotonic())
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=timeout)
            for ref in ready:
                tk, _ = inflight.pop(ref)
                try:
                    done(ray.get(ref))
                except ray.exceptions.RayTaskError as exc:
                    cause = getattr(exc, "cause", None) or exc
                    log(f"episode {tk.index} raised {type(cause).__name__}: {cause}; reported as failed")
                    done(_failed(tk, f"{type(cause).__name__}: {cause}"))
                except ray.exceptions.RayError as exc:   # worker died beyond the retries, ...
                    log(f"episode {tk.index}: {type(exc).__name__}; reported as failed")
                    done(_failed(tk, f"{type(exc).__name__}: {exc}"))
            if task_timeout is not None:
                now = time.monotonic()
                for ref, (tk, t0) in list(inflight.items()):
                    if now - t0 >= task_timeout:
                        ray.cancel(ref, force=True)
                        inflight.pop(ref)
                        log(f"episode {tk.index} ran longer than {task_timeout:g} s; cancelled, reported as failed")
                        done(_failed(tk, f"timed out after {task_timeout:g} s"))
        results.sort(key=lambda r: r["index"])
        return results
    finally:
        if bar is not None:
            bar.close()
        if started:
            ray.shutdown()
