"""Feasibility maps: which model parameters admit a design by a given theorem (thesis Fig. 4.1).

``feasibility_map(check, grid)`` evaluates ``check(**point)`` on every point of a rectangular
grid of model parameters, in parallel (``concurrent.futures.ProcessPoolExecutor``; ``workers=1``
runs in-process), and returns a ``FeasibilityMap`` with a boolean array, the per-point outcome
(feasible / the error class and message) and the times.  ``check`` must be picklable (a
module-level function or a ``functools.partial`` of one) and return True/False or raise an
``LMIError`` for an infeasible point.

``design_check(model, method, **kw)`` builds such a check for any library model and any method
of ``controllers.lmi.METHODS`` (e.g. ``design_check("lee4_4rule", "plf-stabilize")`` and
``design_check("lee4_4rule", "robust")`` for Fig. 4.1 (a) and (b) over (a_d1, a_d2)).
``plot_feasibility_map`` draws 'o' for feasible and 'x' for infeasible points (matplotlib Agg).
"""
from __future__ import annotations

import itertools
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

__all__ = ["FeasibilityMap", "feasibility_map", "design_check", "plot_feasibility_map"]


@dataclass
class FeasibilityMap:
    names: tuple[str, ...]
    axes: tuple[np.ndarray, ...]
    feasible: np.ndarray            # bool, shape = tuple(len(a) for a in axes)
    outcome: np.ndarray             # object array of strings: "feasible" or "<Error>: message"
    seconds: np.ndarray             # per-point wall time
    wall_time: float
    workers: int
    meta: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"names": list(self.names), "axes": [a.tolist() for a in self.axes],
                "feasible": self.feasible.tolist(), "outcome": self.outcome.tolist(),
                "seconds": self.seconds.tolist(), "wall_time": self.wall_time, "workers": self.workers,
                "meta": self.meta}


def _run_point(check, point: dict):
    from .core import LMIError
    t0 = time.perf_counter()
    try:
        ok = bool(check(**point))
        out = "feasible" if ok else "infeasible"
    except LMIError as exc:
        ok, out = False, f"{type(exc).__name__}: {str(exc)[:300]}"
    return ok, out, time.perf_counter() - t0


def feasibility_map(check, grid: dict, *, workers: int = 1, meta: dict | None = None) -> FeasibilityMap:
    """Evaluate ``check`` on the grid {name: values}; ``workers`` > 1 runs points in parallel."""
    if not grid:
        raise ValueError("the grid needs at least one parameter axis")
    names = tuple(grid)
    axes = tuple(np.asarray(grid[k], dtype=float).reshape(-1) for k in names)
    for k, a in zip(names, axes):
        if a.size == 0:
            raise ValueError(f"grid axis {k!r} is empty")
    if not (isinstance(workers, int) and workers >= 1):
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    points = [dict(zip(names, map(float, p))) for p in itertools.product(*axes)]
    t0 = time.perf_counter()
    if workers == 1:
        results = [_run_point(check, p) for p in points]
    else:
        with ProcessPoolExecutor(max_workers=workers) as ex:
            results = list(ex.map(_run_point, [check] * len(points), points))
    shape = tuple(a.size for a in axes)
    feas = np.array([r[0] for r in results], dtype=bool).reshape(shape)
    outc = np.empty(len(results), dtype=object)
    outc[:] = [r[1] for r in results]
    secs = np.array([r[2] for r in results]).reshape(shape)
    return FeasibilityMap(names, axes, feas, outc.reshape(shape), secs, time.perf_counter() - t0, workers,
                          dict(meta or {}))


def _design_point(model: str, method: str, model_kwargs: dict, method_kwargs: dict, **point) -> bool:
    from tsfuzzy.models.library import get_model

    from . import METHODS
    m = get_model(model, **{**model_kwargs, **point})
    res = METHODS[method](m, **method_kwargs)
    return bool(res.verified)


def design_check(model: str, method: str, *, model_kwargs: dict | None = None, **method_kwargs):
    """A picklable check: build library ``model`` with the grid point as keyword arguments, run
    ``METHODS[method]`` with ``method_kwargs``; feasible iff the design is verified."""
    from tsfuzzy.models.library import MODELS

    from . import METHODS
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}; the library has {sorted(MODELS)}")
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; choose one of {sorted(METHODS)}")
    return partial(_design_point, model, method, dict(model_kwargs or {}), method_kwargs)


def plot_feasibility_map(fmap: FeasibilityMap, path: str | Path, *, title: str = "") -> Path:
    """Two-parameter map: 'o' feasible, 'x' infeasible (as in thesis Fig. 4.1)."""
    if len(fmap.axes) != 2:
        raise ValueError(f"plotting needs a two-parameter grid, got {len(fmap.axes)} axes")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    X, Y = np.meshgrid(*fmap.axes, indexing="ij")
    fig, ax = plt.subplots(figsize=(4.5, 4))
    f = fmap.feasible
    ax.plot(X[f], Y[f], "o", mfc="none", color="tab:blue", label="feasible")
    ax.plot(X[~f], Y[~f], "x", color="tab:red", label="infeasible")
    ax.set_xlabel(fmap.names[0])
    ax.set_ylabel(fmap.names[1])
    ax.set_title(title, fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
