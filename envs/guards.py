"""Checks a run passes before it starts: the metric options, the worker count (capped at the
CPU count), the grid's size and the memory the episodes need (:mod:`models.resources`).  Each
raises ValueError naming the offending value (the CLIs report it as one line, exit status 2).
"""
from __future__ import annotations

import math

from tsfuzzy.models.resources import available_memory, cpu_count, fmt_bytes
from tsfuzzy.models.resources import check_memory as _check_memory

__all__ = ["check_measure_options", "check_workers", "cap_workers", "check_task_timeout", "check_grid_size",
           "MAX_EPISODES", "episode_bytes", "available_memory", "check_memory", "fmt_bytes"]

#: Sweeps with more episodes than this need ``yes=True`` (CLI ``--yes``).
MAX_EPISODES = 100_000

#: Arrays an episode holds at its peak, as a multiple of the recorded trajectory (the trajectory
#: itself, the metrics' error and cost arrays, the compressed copy written to trajectory.npz).
_PEAK_FACTOR = 4


def _finite(name: str, v) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {v!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{name} must be finite, got {v!r}")
    return f


def check_measure_options(transient, converge_tol, durations) -> None:
    """``transient`` (s, optional) in [0, the shortest episode duration); ``converge_tol`` > 0.

    ``durations``: the episode length(s) of the run, s (a sweep's duration axis gives several).
    """
    tol = _finite("--converge-tol", converge_tol)
    if tol <= 0:
        raise ValueError(f"--converge-tol must be > 0, got {converge_tol!r}")
    if transient is None:
        return
    tr = _finite("--transient", transient)
    if tr < 0:
        raise ValueError(f"--transient must be >= 0 s, got {transient!r}")
    ds = [float(d) for d in durations if d is not None]
    if ds and tr >= min(ds):
        raise ValueError(f"--transient {tr:g} s is not within the episode (duration {min(ds):g} s): "
                         "nothing would be measured after it")


def check_workers(workers) -> int | None:
    """``workers`` as given (None: the CPU count) if it is a positive integer."""
    if workers is None:
        return None
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be a positive integer, got {workers!r}")
    return workers


def cap_workers(workers: int | None, n_tasks: int, *, cpus: int | None = None) -> tuple[int, str]:
    """(processes to start, note): ``workers`` (None: the CPU count) at most the CPU count
    ``cpus`` (default: the CPUs this process may use, :func:`models.resources.cpu_count`) -- more
    processes than CPUs only add memory (each worker holds its own interpreter, MuJoCo and
    episode) -- and at most ``n_tasks``; ``note`` says why fewer than requested run ("" if not)."""
    cpus = cpu_count() if cpus is None else max(1, int(cpus))
    w = cpus if workers is None else int(workers)
    note = ""
    if w > cpus:
        note = f"--workers {w} capped at the CPU count ({cpus})"
        w = cpus
    return max(1, min(w, int(n_tasks) or 1)), note


def check_task_timeout(timeout) -> float | None:
    if timeout is None:
        return None
    t = _finite("--task-timeout", timeout)
    if t <= 0:
        raise ValueError(f"--task-timeout must be > 0 s, got {timeout!r}")
    return t


def check_grid_size(n_points: int, n_sources: int, episodes: int, *, yes: bool = False,
                    limit: int = MAX_EPISODES) -> int:
    """The sweep's episode count; ValueError above ``limit`` unless ``yes``."""
    n = int(n_points) * int(n_sources) * int(episodes)
    if n > limit and not yes:
        raise ValueError(f"the sweep has {n_points} grid point(s) x {n_sources} design(s) x {episodes} episode(s) "
                         f"= {n} episodes, more than {limit}; pass --yes (yes=True) to run it")
    return n


def episode_bytes(env, t_final: float | None = None, control_dt: float | None = None) -> tuple[int, str]:
    """(bytes, how) an episode of ``env`` needs at its peak (estimate: recorded arrays x
    :data:`_PEAK_FACTOR`); ``t_final`` / ``control_dt`` (s) another horizon / period than the env's."""
    u = env.unwrapped
    dt = float(u.control_dt if control_dt is None else control_dt)
    T = float(u.t_final if t_final is None else t_final)
    steps = math.floor(T / dt + 1e-9) + 1
    cols = 1 + u.n_state + u.n_x + 3 * u.n_u + u.n_x + 1 + len(getattr(u, "perturbable", ()) or ()) + 1
    need = steps * cols * 8 * _PEAK_FACTOR
    return need, f"{T:g} s at {dt * 1e3:g} ms: {steps} steps x {cols} values x 8 bytes x {_PEAK_FACTOR}"


def check_memory(need: int, how: str, what: str = "the episode", available: int | None = None) -> None:
    """ValueError if ``need`` bytes exceed what is free (``available``: measured if None;
    :func:`models.resources.check_memory`)."""
    _check_memory(need, how, what, "shorten --t-final, lengthen --control-dt or use fewer --workers",
                  available_memory() if available is None else available)
