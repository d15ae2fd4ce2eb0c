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

Faults of Ray itself (issue 21).  Ray's core ends its driver process when the driver's own node
dies (a killed raylet or ``ray::DashboardAgent``: ``exit(1)`` from C++, no Python clean-up, raw
log lines on stderr).  So, unless this process already runs Ray (``ray.init`` by the caller,
whose faults are the caller's), the Ray driver is a forked child process in its own session
with its stdout/stderr in a log file; this process keeps the staging folder, the progress bar
and the warnings, and turns what can go wrong into a :class:`RayFailure` (a ValueError: one
line, exit status 2, nothing written):

* nothing listens at ``address`` (``HOST:PORT``): at once, "connection refused"; no cluster
  answers within ``connect_timeout`` (:data:`CONNECT_TIMEOUT`, s): the child is stopped;
* the driver dies (its node died): the reason from its log ("node ... marked dead");
* a worker node of a cluster that dies is Ray's own business: its tasks run again elsewhere
  (``retries``) and the sweep goes on (tests/envs/test_ray_cluster.py).

A local Ray keeps its session folder (logs, sockets) in a temporary folder that is removed
afterwards, not in ``/tmp/ray``; its processes (the child's process group) are stopped.
"""
from __future__ import annotations

import multiprocessing as mp
import os
import shutil
import signal
import socket
import sys
import tempfile
import time
import uuid
from typing import Any, Callable, Sequence

__all__ = ["RayUnavailable", "RayFailure", "require_ray", "run_tasks_ray", "CONNECT_TIMEOUT"]

EXTRA_HINT = "pip install -e '.[cluster]' (installs ray==2.61.0)"

#: seconds to wait for a Ray cluster (or a local Ray) to answer before giving up
CONNECT_TIMEOUT = 60.0


class RayUnavailable(ValueError):
    """Ray is not installed (or too old): the message names the extra to install."""


class RayFailure(ValueError):
    """Ray could not run the sweep (no cluster at the address, the driver's node died, ...):
    one line naming the address and the reason."""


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


def _check_reachable(address: str | None, timeout: float) -> None:
    """RayFailure at once if nothing listens at ``address`` ("HOST:PORT" or "ray://HOST:PORT";
    "auto" and None are not probed): Ray itself retries such an address for minutes."""
    if not address or address == "auto":
        return
    hostport = address.split("://", 1)[-1]
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        raise RayFailure(f"--address {address!r}: use HOST:PORT (the head's GCS port, e.g. 127.0.0.1:6379), "
                         "ray://HOST:10001 or auto")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=min(timeout, 10.0)):
            pass
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        raise RayFailure(f"no Ray cluster at --address {address}: {why} (is `ray start --head` running there, "
                         "and is this its GCS port?)") from None


def _drive(ray, tasks, workers, initargs, *, address, temp_dir, task_timeout, retries,
           emit: Callable[[str, Any], None]) -> list[dict[str, Any]]:
    """Run the tasks on Ray (starting a local Ray, or connecting to ``address``, if this process
    has none); ``emit(kind, value)`` reports "connected" (the CPU count), "progress" (one task
    done) and "log" (a warning).  Results in task order."""
    started = False
    if not ray.is_initialized():
        opts: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False, "configure_logging": False}
        if address:
            ray.init(address=address, **opts)
        else:
            ray.init(num_cpus=max(1, int(workers or 1)), _temp_dir=temp_dir, **opts)
        started = True
    try:
        cpus = max(1, int(ray.cluster_resources().get("CPU", 1)))
        emit("connected", cpus)
        if workers is None or address:      # a cluster: at most its CPU count in flight
            workers = cpus if workers is None else min(int(workers), cpus)
        workers = max(1, min(int(workers), len(tasks) or 1))
        remote = ray.remote(num_cpus=1, max_retries=int(retries))(_ray_task)
        token = uuid.uuid4().hex
        box = [ray.put(initargs)]
        pending = list(reversed(tasks))
        inflight: dict[Any, tuple[Any, float]] = {}
        results: list[dict[str, Any]] = []

        def done(res):
            results.append(res)
            emit("progress", 1)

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
                    emit("log", f"episode {tk.index} raised {type(cause).__name__}: {cause}; reported as failed")
                    done(_failed(tk, f"{type(cause).__name__}: {cause}"))
                except ray.exceptions.RayError as exc:   # worker died beyond the retries, ...
                    emit("log", f"episode {tk.index}: {type(exc).__name__}; reported as failed")
                    done(_failed(tk, f"{type(exc).__name__}: {exc}"))
            if task_timeout is not None:
                now = time.monotonic()
                for ref, (tk, t0) in list(inflight.items()):
                    if now - t0 >= task_timeout:
                        ray.cancel(ref, force=True)
                        inflight.pop(ref)
                        emit("log", f"episode {tk.index} ran longer than {task_timeout:g} s; cancelled, reported "
                                    "as failed")
                        done(_failed(tk, f"timed out after {task_timeout:g} s"))
        results.sort(key=lambda r: r["index"])
        return results
    finally:
        if started:
            ray.shutdown()


def _child_main(conn, log_path: str, args: tuple, kw: dict) -> None:
    """The forked Ray driver: its own session (a Ctrl-C of the terminal reaches the parent only,
    which stops it), its output in ``log_path``, every outcome sent through ``conn``."""
    try:
        os.setsid()
        fd = os.open(log_path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.close(fd)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        ray = require_ray()
        res = _drive(ray, *args, emit=lambda kind, value: conn.send((kind, value)), **kw)
        conn.send(("result", res))
    except BaseException as exc:  # noqa: BLE001 - everything goes back to the parent as one line
        try:
            conn.send(("error", f"{type(exc).__name__}: {' '.join(str(exc).split())}"))
        except Exception:  # noqa: BLE001
            pass
    finally:
        conn.close()
        os._exit(0)


def _log_reason(log_path: str) -> str:
    """The telling line of the driver's log (Ray's own lines, without their time/file prefix):
    a node marked dead, else the last error line, else ""."""
    import re

    try:
        with open(log_path, errors="replace") as fh:
            lines = [re.sub(r"\x1b\[[0-9;]*m", "", ln).strip() for ln in fh]
    except OSError:
        return ""
    lines = [ln for ln in lines if ln]
    pick = next((ln for ln in lines if "marked dead" in ln), None)
    if pick is None:
        errs = [ln for ln in lines if re.match(r"\[[^]]* [EF] \d+ \d+\]", ln) or "Error" in ln] \
            or [ln for ln in lines if "Failed" in ln or "failed" in ln]
        pick = errs[-1] if errs else ""
    pick = re.sub(r"^\[[^]]*\]\s*(\S+\.(cc|h|py):\d+:\s*)?", "", pick)   # "[time E pid tid] file.cc:609: "
    pick = re.sub(r"^\(raylet\)\s*", "", pick).split(" This can happen")[0]
    return " ".join(pick.split())[:300]


def _stop_group(pid: int, grace: float = 5.0) -> None:
    """SIGTERM, then SIGKILL, the process group ``pid`` leads (the child and a local Ray's
    processes: GCS, raylet, agents)."""
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 0.0)):
        try:
            os.killpg(pid, sig)
        except (ProcessLookupError, PermissionError):
            return
        t0 = time.monotonic()
        while time.monotonic() - t0 < wait:
            try:
                os.killpg(pid, 0)
            except (ProcessLookupError, PermissionError):
                return
            time.sleep(0.1)


def _temp_root() -> str:
    """A short folder for a local Ray's session (its socket paths must stay under 107 bytes)."""
    base = tempfile.gettempdir()
    if len(base) > 40 and os.path.isdir("/tmp"):
        base = "/tmp"
    return tempfile.mkdtemp(prefix="tsfuzzy-ray-", dir=base)


def run_tasks_ray(tasks: Sequence[Any], workers: int | None, initargs: tuple, progress: bool = True, *,
                  address: str | None = None, task_timeout: float | None = None, retries: int = 1,
                  log=None, connect_timeout: float | None = None) -> list[dict[str, Any]]:
    """Run the sweep's ``tasks`` on Ray (module docstring); results in task order.
    ``connect_timeout``: s to wait for Ray to answer (None: :data:`CONNECT_TIMEOUT`)."""
    ray = require_ray()
    connect_timeout = CONNECT_TIMEOUT if connect_timeout is None else float(connect_timeout)
    if log is None:
        def log(msg):
            print(f"warning: {msg}", file=sys.stderr, flush=True)
    _check_reachable(address, connect_timeout)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="episodes (ray)", unit="ep", file=sys.stderr, dynamic_ncols=True)

    def emit(kind, value):
        if kind == "progress" and bar is not None:
            bar.update(value)
        elif kind == "log":
            log(value)

    try:
        if ray.is_initialized() or "fork" not in mp.get_all_start_methods():   # the caller's Ray: in here
            return _drive(ray, tasks, workers, initargs, address=address, temp_dir=None,
                          task_timeout=task_timeout, retries=retries, emit=emit)
        return _run_in_child(tasks, workers, initargs, address=address, task_timeout=task_timeout,
                             retries=retries, emit=emit, connect_timeout=connect_timeout)
    finally:
        if bar is not None:
            bar.close()


def _run_in_child(tasks, workers, initargs, *, address, task_timeout, retries, emit, connect_timeout):
    """:func:`_drive` in a forked child (module docstring); RayFailure on every way it can fail."""
    temp_dir = _temp_root()
    log_path = os.path.join(temp_dir, "driver.log")
    where = f"the Ray cluster at {address}" if address else "a local Ray"
    ctx = mp.get_context("fork")
    parent, child = ctx.Pipe(duplex=False)
    kw = {"address": address, "temp_dir": None if address else temp_dir, "task_timeout": task_timeout,
          "retries": retries}
    proc = ctx.Process(target=_child_main, args=(child, log_path, (tasks, workers, initargs), kw), daemon=False)
    proc.start()
    child.close()
    connected, result, error = False, None, None
    deadline = time.monotonic() + float(connect_timeout)
    try:
        while result is None and error is None:
            if parent.poll(0.2):
                try:
                    kind, value = parent.recv()
                except (EOFError, OSError):
                    break
                if kind == "connected":
                    connected = True
                elif kind == "result":
                    result = value
                elif kind == "error":
                    error = value
                else:
                    emit(kind, value)
            elif not proc.is_alive() and not parent.poll(0):
                break
            elif not connected and time.monotonic() > deadline:
                raise RayFailure(f"{where} did not answer within {connect_timeout:g} s"
                                 + (f" ({_log_reason(log_path)})" if _log_reason(log_path) else "")
                                 + "; nothing written")
        proc.join(timeout=30)
        if result is not None:
            return result
        reason = _log_reason(log_path)
        if error is not None:
            raise RayFailure(f"{where} failed: {error}" + (f" ({reason})" if reason and reason not in error else "")
                             + "; nothing written")
        code = proc.exitcode
        how = f"exit status {code}" if code is None or code >= 0 else f"signal {signal.Signals(-code).name}"
        raise RayFailure(f"the Ray driver of {where} died ({how}) during the sweep"
                         + (f": {reason}" if reason else "") + "; nothing written")
    finally:
        parent.close()
        if proc.pid is not None:
            _stop_group(proc.pid, grace=0.0 if result is not None else 5.0)
        proc.join(timeout=5)
        shutil.rmtree(temp_dir, ignore_errors=True)
