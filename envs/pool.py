"""The sweep's worker pool (moved from ``envs/sweep.py``): worker processes created, fed and
joined in one place, :func:`run_pool`, so that no episode is lost when a worker dies or hangs.
:func:`envs.sweep.run_tasks` runs the sweep's tasks on it."""
from __future__ import annotations

import os
import sys
import time
from typing import Any, Callable, Sequence

__all__ = ["run_pool", "TaskError"]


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


def _worker_main(conn, spec: tuple, parent_pid: int) -> None:
    """A sweep worker: tasks in, results out over ``conn`` until told to stop (None), the pipe
    closes or the parent is gone.  Ctrl-C reaches the whole process group: the parent handles
    it, workers ignore it.  ``spec``: (init, run, initargs) of :func:`run_pool`."""
    import pickle
    import signal as _signal

    _signal.signal(_signal.SIGINT, _signal.SIG_IGN)
    _signal.signal(_signal.SIGTERM, _signal.SIG_DFL)
    if hasattr(_signal, "pthread_sigmask"):  # blocked by the parent around the start (see _Worker)
        _signal.pthread_sigmask(_signal.SIG_UNBLOCK, {_signal.SIGINT, _signal.SIGTERM})
    init, run, initargs = spec
    init(*initargs)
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
            out = ("ok", run(task))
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
    """One worker process of :func:`run_pool`, its pipe and its task in flight."""

    def __init__(self, ctx, spec: tuple):
        self.conn, child = ctx.Pipe(duplex=True)
        import signal as _signal
        import threading

        self.proc = ctx.Process(target=_worker_main, args=(child, spec, os.getpid()), daemon=True)
        hold = hasattr(_signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread()
        # a Ctrl-C during the fork must not reach the child before it ignores SIGINT (a traceback)
        old = _signal.pthread_sigmask(_signal.SIG_BLOCK, {_signal.SIGINT, _signal.SIGTERM}) if hold else None
        try:
            self.proc.start()
        finally:
            if hold:
                _signal.pthread_sigmask(_signal.SIG_SETMASK, old)
        child.close()
        self.task: Any = None
        self.deadline: float | None = None

    def give(self, task, timeout: float | None) -> None:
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


def _failed(task, reason: str) -> dict[str, Any]:
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "failed": reason}


def run_pool(tasks: Sequence[Any], workers: int, initargs: tuple, progress: bool = True, *,
             init: Callable[..., None], run: Callable[[Any], dict[str, Any]], task_timeout: float | None = None,
             retries: int = 1, log=None) -> list[dict[str, Any]]:
    """Run ``tasks`` with ``workers`` processes (1 without ``task_timeout``: in this process);
    results in task order.

    The one place where sweep workers are created, fed and joined (``fork`` where available,
    else ``spawn``; each worker calls ``init(*initargs)`` once, then ``run(task)`` for each of
    its tasks; a task has ``index``, ``source``, ``point`` and ``seed``).  A small pool of its
    own, one task in flight per worker, so that nothing is lost:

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
    if log is None:
        def log(msg):
            print(f"warning: {msg}", file=sys.stderr, flush=True)

    results: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(tasks), desc="episodes", unit="ep", file=sys.stderr, dynamic_ncols=True)
    pool: list[_Worker] = []

    def finish(res):
        results.append(res)
        bar is not None and bar.update(1)

    try:
        if workers == 1 and task_timeout is None:
            init(*initargs)
            for tk in tasks:
                finish(run(tk))
        else:
            _serve(pool, tasks, workers, (init, run, initargs), finish, task_timeout, retries, log)
    finally:
        for w in pool:
            w.stop(force=w.task is not None)
        if bar is not None:
            bar.close()
    results.sort(key=lambda r: r["index"])
    return results


def _serve(pool: list, tasks, workers: int, spec: tuple, finish, task_timeout, retries: int, log) -> None:
    """The multi-process loop of :func:`run_pool` (``pool`` is filled and replaced in place, so
    that the caller's ``finally`` stops every worker).  One loop of about 70 lines on purpose:
    giving tasks, waiting on pipes and process sentinels, and replacing dead or timed-out
    workers share the same state and must happen in one pass per wake-up."""
    import multiprocessing as mp
    from collections import deque
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    pending = deque(tasks)
    tries: dict[int, int] = {}
    n = max(1, min(int(workers), len(tasks)))
    pool.extend(_Worker(ctx, spec) for _ in range(n))
    while pending or any(w.task is not None for w in pool):
        for i, w in enumerate(pool):
            if w.task is None and pending and not w.proc.is_alive():  # died while idle
                w.stop(force=True)
                pool[i] = w = _Worker(ctx, spec)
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
                pool[i] = _Worker(ctx, spec)
            else:
                pool.pop(i)
