"""What a computation may still allocate, and the up-front refusal of one that would not fit.

Every layer that allocates in proportion to its input -- identification samples
(:func:`models.identify.mujoco.identify_mujoco`), vector envs (:mod:`envs.vector`), sweeps and
episodes (:mod:`envs.guards`) -- estimates its peak in bytes before it starts and calls
:func:`check_memory`, which raises a ValueError with the figure (the CLIs print it as one line,
exit status 2) instead of letting the kernel kill the process with no message.  Standard
library only.
"""
from __future__ import annotations

import os

__all__ = ["available_memory", "check_memory", "fmt_bytes", "resident_bytes", "cpu_count"]


def fmt_bytes(b: float) -> str:
    """``2.4e10`` -> ``"24 GB"`` (SI units, three significant digits)."""
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if abs(b) < 1000 or unit == "PB":
            return f"{b:.3g} {unit}"
        b /= 1000.0
    return f"{b:.3g} PB"  # pragma: no cover


def _read_int(path: str) -> int | None:
    try:
        with open(path) as fh:
            s = fh.read().strip()
    except OSError:
        return None
    return int(s) if s.isdigit() else None


def available_memory() -> int | None:
    """Bytes this process may still allocate: MemAvailable, the cgroup's limit and RLIMIT_AS
    (the smallest; None if none is known)."""
    cands = []
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    cands.append(int(line.split()[1]) * 1024)
    except OSError:
        pass
    lim, cur = _read_int("/sys/fs/cgroup/memory.max"), _read_int("/sys/fs/cgroup/memory.current")
    if lim is not None and cur is not None:
        cands.append(max(lim - cur, 0))
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY:
            cands.append(soft)
    except (ImportError, ValueError, OSError):
        pass
    return min(cands) if cands else None


def resident_bytes() -> int | None:
    """This process's resident set size in bytes (``/proc/self/statm``; None where unknown)."""
    try:
        with open("/proc/self/statm") as fh:
            return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return None


def cpu_count() -> int:
    """The CPUs this process may run on (its affinity mask where the platform has one)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def check_memory(need: float, how: str, what: str, hint: str, available: int | None = None) -> None:
    """ValueError ``"<what> needs about <need> of memory (<how>), but only <free> is available:
    <hint>"`` if ``need`` bytes exceed what is free (``available``: measured if None)."""
    free = available_memory() if available is None else available
    if free is not None and need > free:
        raise ValueError(f"{what} needs about {fmt_bytes(need)} of memory ({how}), but only {fmt_bytes(free)} "
                         f"is available: {hint}")
