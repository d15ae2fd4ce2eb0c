"""Worst case over a box of env parameters (:func:`worst_case`; the method is described in the
module docstring of :mod:`envs.margins`, from where every name here is importable too)."""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from tsfuzzy.models.io import to_jsonable

from .criteria import performance as _performance

__all__ = ["WorstCaseResult", "worst_case", "WORST_CASE_METHODS"]


@dataclass
class WorstCaseResult:
    performance: str
    box: dict
    worst: dict                 # the worst point found
    worst_value: float
    nominal_value: float | None
    points: list = field(default_factory=list)    # [(point, value)] every point evaluated, in order
    levels: int = 0
    episodes: int = 0
    method: str = "subdivision"

    def to_dict(self) -> dict:
        return to_jsonable({"performance": self.performance, "method": self.method,
                            "box": {k: list(v) for k, v in self.box.items()},
                            "worst": self.worst, "worst_value": self.worst_value, "nominal_value": self.nominal_value,
                            "levels": self.levels, "episodes": self.episodes,
                            "points": [{"point": p, "value": v} for p, v in self.points]})


#: refinement methods of :func:`worst_case` after the coarse mesh
WORST_CASE_METHODS = ("subdivision", "nelder-mead", "l-bfgs-b", "direct", "differential_evolution")

#: what the scipy optimizers see for a diverged (+inf) point: a large finite value (recorded as inf)
_INF_STANDIN = 1e30


def worst_case(probe: Callable[[Sequence[Mapping[str, float]]], list], box: Mapping[str, Sequence[float]], *,
               performance: Any = "J_ratio", mesh: int = 3, levels: int = 3, top_k: int = 2,
               nominal: Mapping[str, float] | None = None, steps: Mapping[str, float] | None = None,
               method: str = "subdivision", max_evals: int = 60, seed: int = 0) -> WorstCaseResult:
    """Worst (largest) performance over ``box`` = ``{field: (lo, hi)}`` (module docstring).

    Level 0 evaluates the ``mesh``-point grid per axis (corners included).  Then, by ``method``:

    * ``"subdivision"`` -- each further level (``levels``) takes the ``top_k`` worst points so
      far and evaluates the 3^d neighbours at half the last spacing;
    * ``"nelder-mead"`` / ``"l-bfgs-b"`` -- ``scipy.optimize.minimize`` of -performance with
      the box as bounds, from each of the ``top_k`` worst mesh points (L-BFGS-B differentiates
      by finite steps: for smooth measures on continuous axes only);
    * ``"direct"`` / ``"differential_evolution"`` -- the global searches of ``scipy.optimize``
      over the whole box (DE with ``seed``, Sobol initialization, no polishing);

    at most ``max_evals`` further evaluations for the scipy methods (``levels`` is theirs
    unused).  Every point is clipped to the box and delays are snapped to ``steps[field]``
    (default one physics step for ``delay``, s); repeated points are evaluated once.  A diverged
    point (+inf) is seen by the optimizers as -1e30 and recorded as inf.  Deterministic for a
    seed: the points depend only on the box, the settings and the values found.  ``nominal``
    (a point) is evaluated too, for the ratio worst / nominal.
    """
    pname, perf = _performance(performance)
    if method not in WORST_CASE_METHODS:
        raise ValueError(f"unknown worst-case method {method!r}; methods: {', '.join(WORST_CASE_METHODS)}")
    if int(max_evals) < 1:
        raise ValueError(f"max_evals must be >= 1, got {max_evals!r}")
    axes = _box_axes(box)
    if int(mesh) < 2:
        raise ValueError(f"mesh must be >= 2 points per axis, got {mesh!r}")
    snap = _snapper(axes, steps, getattr(probe, "physics_dt", None))
    seen: dict[tuple, float] = {}
    order: list = []
    n0 = getattr(probe, "episodes", 0)

    def evaluate(pts: list[tuple]) -> None:
        new = [p for p in dict.fromkeys(pts) if p not in seen]
        if not new:
            return
        mets = probe([dict(zip([a for a, _, _ in axes], p)) for p in new])
        for p, m in zip(new, mets):
            v = float(perf(m))
            seen[p] = v
            order.append((p, v))

    spacing = []
    grid_axes = []
    for name, lo, hi in axes:
        vals = [snap(name, x, lo, hi) for x in np.linspace(lo, hi, int(mesh))]
        grid_axes.append(sorted(set(vals)))
        spacing.append((hi - lo) / (int(mesh) - 1))
    evaluate(list(itertools.product(*grid_axes)))
    nominal_value = None
    if nominal is not None:
        npt = tuple(snap(a, float(nominal[a]), lo, hi) for a, lo, hi in axes)
        evaluate([npt])
        nominal_value = seen[npt]

    def rank(item):  # worst first; ties broken by the point (deterministic)
        p, v = item
        return (-v if not math.isnan(v) else math.inf, p)

    if method != "subdivision":
        _scipy_refine(method, axes, snap, evaluate, seen, rank, int(top_k), int(max_evals), int(seed))
    else:
        _subdivide(axes, spacing, snap, evaluate, seen, rank, int(levels), int(top_k))
    wp, wv = sorted(seen.items(), key=rank)[0]
    return WorstCaseResult(pname, {a: (lo, hi) for a, lo, hi in axes}, dict(zip([a for a, _, _ in axes], wp)), wv,
                           nominal_value, [(dict(zip([a for a, _, _ in axes], p)), v) for p, v in order],
                           int(levels) if method == "subdivision" else 0, getattr(probe, "episodes", 0) - n0,
                           method)


def _box_axes(box: Mapping[str, Sequence[float]]) -> list[tuple[str, float, float]]:
    """``box`` as ``[(field, lo, hi)]``, each checked (finite, lo <= hi)."""
    if not box:
        raise ValueError("empty perturbation box: give at least one field with (lo, hi)")
    axes = []
    for name, b in box.items():
        try:
            lo, hi = (float(v) for v in b)
        except (TypeError, ValueError):
            raise ValueError(f"box field {name!r}: give (lo, hi), got {b!r}") from None
        if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
            raise ValueError(f"box field {name!r}: need finite lo <= hi, got ({lo!r}, {hi!r})")
        axes.append((name, lo, hi))
    return axes


def _snapper(axes, steps: Mapping[str, float] | None, h: float | None) -> Callable:
    """``snap(name, v, lo, hi)``: v clipped to [lo, hi], and on a field with a step (``steps``;
    a delay defaults to the physics step ``h``, s) rounded to the
    multiples of the step inside the box."""
    steps = dict(steps or {})
    for name, _, _ in axes:
        if name == "delay" and name not in steps and h:
            steps[name] = h

    def snap(name, v, lo, hi):
        v = min(max(v, lo), hi)
        s = steps.get(name)
        if s:
            v = min(max(round(v / s) * s, math.ceil(lo / s - 1e-9) * s), math.floor(hi / s + 1e-9) * s)
        return float(round(v, 12))
    return snap


def _subdivide(axes, spacing, snap, evaluate, seen, rank, levels: int, top_k: int) -> None:
    """The ``"subdivision"`` levels of :func:`worst_case`: per level, the 3^d neighbours of the
    ``top_k`` worst points so far at half the last spacing."""
    for _ in range(levels):
        spacing = [s / 2 for s in spacing]
        worst = sorted(seen.items(), key=rank)[:top_k]
        pts = []
        for p, _ in worst:
            nbrs = [sorted({snap(a, c + d * s, lo, hi) for d in (-1, 0, 1)})
                    for (a, lo, hi), c, s in zip(axes, p, spacing)]
            pts.extend(itertools.product(*nbrs))
        evaluate(pts)


class _Budget(Exception):
    pass


def _scipy_refine(method, axes, snap, evaluate, seen, rank, top_k, max_evals, seed) -> None:
    """The scipy refinements of :func:`worst_case` (its docstring), in the unit cube of the
    box's non-degenerate axes, at most ``max_evals`` new points."""
    from scipy import optimize

    free = [k for k, (_, lo, hi) in enumerate(axes) if hi > lo]
    if not free:
        return
    start = len(seen)
    fixed = [lo for _, lo, _ in axes]

    def point(u) -> tuple:
        x = list(fixed)
        for k, uk in zip(free, np.clip(np.asarray(u, dtype=float), 0.0, 1.0)):
            name, lo, hi = axes[k]
            x[k] = lo + float(uk) * (hi - lo)
        return tuple(snap(name, v, lo, hi) for (name, lo, hi), v in zip(axes, x))

    def f(u) -> float:
        p = point(u)
        if p not in seen:
            if len(seen) - start >= max_evals:
                raise _Budget
            evaluate([p])
        v = seen[p]
        if math.isnan(v):
            return _INF_STANDIN          # an unmeasurable point is not a worst case
        return -min(v, _INF_STANDIN)

    def unit(p) -> np.ndarray:
        return np.array([(p[k] - axes[k][1]) / (axes[k][2] - axes[k][1]) for k in free])

    bounds = [(0.0, 1.0)] * len(free)
    try:
        if method in ("nelder-mead", "l-bfgs-b"):
            for p, _ in sorted(seen.items(), key=rank)[:top_k]:
                opts = {"maxfev": max_evals, "xatol": 1e-4, "fatol": 1e-6} if method == "nelder-mead" else \
                    {"maxfun": max_evals}
                optimize.minimize(f, unit(p), method="Nelder-Mead" if method == "nelder-mead" else "L-BFGS-B",
                                  bounds=bounds, options=opts)
        elif method == "direct":
            optimize.direct(f, bounds, maxfun=max_evals, locally_biased=True)
        else:
            optimize.differential_evolution(f, bounds, seed=seed, maxiter=max(1, max_evals // (15 * len(free))),
                                            popsize=15, init="sobol", polish=False, tol=0.0)
    except _Budget:
        pass
