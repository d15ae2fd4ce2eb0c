"""Measured margins and worst cases on the physics (issue 12, section 1).

Two searches over env parameters, for any policy source (the :class:`envs.testbed.Source`
protocol; ``envs`` never imports ``controllers``):

* :func:`margin` -- the largest delay, mass scale (all bodies or one) or disturbance gain at
  which a stated criterion still holds, by bisection on a lattice of stated resolution from a
  ``start`` value (where the criterion is expected to hold) towards a ``limit``.  The result
  carries the bracket ``(last value that held, first value that failed)``; a criterion that
  holds at both ends, or fails at ``start``, returns at once with a message (never a loop).
  With ``points_per_round > 1`` each round evaluates that many interior lattice points at
  once (a k-section; the vector env of :mod:`envs.vector` runs them in lockstep).
* :func:`worst_case` -- the worst performance over a box of parameters (masses x delay x
  disturbance gain ...): a coarse mesh, then adaptive subdivision around the worst cells
  (``top_k`` cells, halving the spacing ``levels`` times), or a ``scipy.optimize`` refinement
  (``method=``: bounded Nelder-Mead / L-BFGS-B from the worst mesh points, or DIRECT /
  differential evolution over the box, with an evaluation budget).  Deterministic: the points
  depend only on the box, the settings (the seed) and the values found, and every episode uses
  the same seed.

Criteria (``criterion=``): ``"converged"`` (the metric of :mod:`envs.metrics`),
``"error<=B"`` (error after the transient at most B), ``"certificate"`` (the source's
certificate holds), ``"energy<=B"`` (the run completed, not ended early, and the H-infinity
certificate's measured output / error energy, int z'Qz dt, is at most B -- the quantity
:func:`controllers.margins.certified_disturbance_margin` certifies), ``"decaying"`` (the peak of
max_i |e_i| over the last quarter of the run is below that over the second quarter: the loop is asymptotically stable however slowly, the
criterion a closed-form stability margin refers to), ``"not_diverged"``, or a callable
``metrics -> bool``.  Performance measures (``performance=``): ``"J_ratio"`` (the certificate's
measured value over its bound: J/J0 for a guaranteed-cost design, the H-infinity ratio over
gamma^2), any scalar metric name, or a callable ``metrics -> float`` (larger = worse).

A *probe* evaluates a list of parameter points (dicts ``{field: value}``, fields of
:mod:`envs.grid`) and returns their metrics; :class:`EnvProbe` builds the envs from an
:class:`envs.config.EpisodeConfig` and a source, :class:`FactoryProbe` from a callable (custom
envs, e.g. a test plant).  Both add ``envelope_ratio`` (for ``"decaying"``) to the metrics.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from models.io import to_jsonable

from .config import EpisodeConfig, env_kwargs, make_env, plant_info
from .episode import run_episode
from .grid import apply_field

__all__ = ["MarginResult", "WorstCaseResult", "EnvProbe", "FactoryProbe", "criterion", "performance", "margin",
           "worst_case", "envelope_ratio", "WORST_CASE_METHODS"]


# ----------------------------------------------------------------------------- criteria
def envelope_ratio(t: np.ndarray, e: np.ndarray) -> float:
    """peak of max_i |e_i| over the last quarter of the run / peak over the second quarter
    (< 1: decaying; inf if the second quarter is exactly zero and the last is not)."""
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(e, dtype=float)).reshape(len(t), -1).max(axis=1)
    T0, T1 = t[0], t[-1]
    q2 = a[(t >= T0 + 0.25 * (T1 - T0)) & (t < T0 + 0.5 * (T1 - T0))]
    q4 = a[t >= T0 + 0.75 * (T1 - T0)]
    if q2.size == 0 or q4.size == 0:
        return math.inf
    p2, p4 = float(q2.max()), float(q4.max())
    if not (math.isfinite(p2) and math.isfinite(p4)):
        return math.inf
    if p2 == 0.0:
        return 0.0 if p4 == 0.0 else math.inf
    return p4 / p2


def criterion(spec: Any) -> tuple[str, Callable[[Mapping[str, Any]], bool]]:
    """(name, metrics -> bool) of a criterion (module docstring)."""
    if callable(spec):
        return getattr(spec, "__name__", "custom"), spec
    if not isinstance(spec, str):
        raise ValueError(f"criterion must be a name or a callable, got {spec!r}")
    s = spec.replace(" ", "")
    if s == "converged":
        return s, lambda m: bool(m["converged"]) and not m["diverged"]
    if s == "not_diverged":
        return s, lambda m: not m["diverged"]
    if s == "decaying":
        return s, lambda m: (not m["diverged"]) and m["envelope_ratio"] < 1.0
    if s == "certificate":
        def cert(m):
            c = m.get("certificate") or {}
            if c.get("kind", "none") == "none":
                raise ValueError("criterion 'certificate': the source has no certificate")
            return c.get("holds") is True
        return s, cert
    if s.startswith("error<="):
        try:
            bound = float(s[len("error<="):])
        except ValueError:
            raise ValueError(f"criterion {spec!r}: use error<=B with a number B") from None
        if not (bound > 0 and math.isfinite(bound)):
            raise ValueError(f"criterion {spec!r}: the bound must be a positive number")
        return s, lambda m: (not m["diverged"]) and m["error_after_transient"] is not None \
            and m["error_after_transient"] <= bound
    if s.startswith("energy<="):
        try:
            bound = float(s[len("energy<="):])
        except ValueError:
            raise ValueError(f"criterion {spec!r}: use energy<=B with a number B") from None
        if not (bound > 0 and math.isfinite(bound)):
            raise ValueError(f"criterion {spec!r}: the bound must be a positive number")

        def energy(m):
            c = m.get("certificate") or {}
            e = c.get("output_energy", c.get("error_energy"))
            if c.get("kind") not in ("gamma2", "rho2"):
                raise ValueError(f"criterion {spec!r} needs an H-infinity certificate (gamma2 / rho2), got "
                                 f"{c.get('kind')!r}")
            return bool(m.get("completed", True)) and e is not None and math.isfinite(e) and e <= bound
        return s, energy
    raise ValueError(f"unknown criterion {spec!r}; criteria: converged, not_diverged, decaying, certificate, "
                     "error<=B, energy<=B, or a callable metrics -> bool")


def performance(spec: Any) -> tuple[str, Callable[[Mapping[str, Any]], float]]:
    """(name, metrics -> float, larger = worse) of a performance measure (module docstring).
    A diverged episode scores +inf."""
    if callable(spec):
        return getattr(spec, "__name__", "custom"), spec
    if spec == "J_ratio":
        def ratio(m):
            if m["diverged"]:
                return math.inf
            c = m.get("certificate") or {}
            if c.get("measured") is None or not c.get("bound"):
                raise ValueError("performance 'J_ratio' needs a certificate with a measured value and a bound "
                                 f"(got kind {c.get('kind')!r}, reasons {c.get('reasons')})")
            return float(c["measured"]) / float(c["bound"])
        return spec, ratio
    if isinstance(spec, str):
        def metric(m):
            if m["diverged"]:
                return math.inf
            if spec not in m:
                raise ValueError(f"unknown performance metric {spec!r}")
            v = m[spec]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"performance metric {spec!r} is not a number ({v!r})")
            return float(v)
        return spec, metric
    raise ValueError(f"performance must be 'J_ratio', a metric name or a callable, got {spec!r}")


# ----------------------------------------------------------------------------- probes
def _finish_metrics(met: dict, traj: Mapping[str, Any], n_x: int) -> dict:
    e = traj["x"][:, :n_x] - traj["x_r"]
    met["envelope_ratio"] = envelope_ratio(traj["t"], e)
    return met


class EnvProbe:
    """Episodes of ``source`` on ``cfg`` with grid fields set per point (one seed, ``cfg.seed``).

    ``vector=True`` runs a list of points in lockstep on :class:`envs.vector.TSFuzzyVectorEnv`
    (same trajectories as the single env; faster for many points); otherwise one env each.
    """

    def __init__(self, cfg: EpisodeConfig, source: Any, *, transient: float | None = None,
                 converge_tol: float = 0.1, vector: bool = False):
        from .testbed import _as_source

        self.cfg, self.source = cfg, _as_source(source)
        self.plant = plant_info(cfg.env_id)
        self.base_kw = env_kwargs(cfg, defaults=self.source.defaults(self.plant["n_x"]), plant=self.plant)
        self.transient, self.converge_tol, self.vector = transient, converge_tol, vector
        self.physics_dt = float(self.base_kw.get("physics_dt", self.plant["physics_dt"]))
        self.episodes = 0

    def kwargs_at(self, point: Mapping[str, float]) -> dict:
        kw = self.base_kw
        for name, v in point.items():
            kw = apply_field(kw, name, v, self.plant)
        return kw

    def __call__(self, points: Sequence[Mapping[str, float]]) -> list[dict]:
        from .testbed import measure

        kws = [self.kwargs_at(p) for p in points]
        self.episodes += len(kws)
        if self.vector and len(kws) > 1:
            from .vector import run_episodes

            envs_, trajs = run_episodes(self.cfg.env_id, kws, self.source, seeds=[self.cfg.seed] * len(kws))
            out = [_finish_metrics(measure(tr, env, self.source, transient=self.transient,
                                           converge_tol=self.converge_tol), tr, self.plant["n_x"])
                   for env, tr in zip(envs_, trajs)]
            for env in envs_:
                env.close()
            return out
        out = []
        for kw in kws:
            env = make_env(self.cfg.env_id, kw)
            try:
                policy, _ = self.source.policy_for(env)
                traj = run_episode(env, policy, seed=self.cfg.seed)
                met = measure(traj, env, self.source, transient=self.transient, converge_tol=self.converge_tol)
                out.append(_finish_metrics(met, traj, self.plant["n_x"]))
            finally:
                env.close()
        return out


class FactoryProbe:
    """Episodes on envs built by ``make(point) -> env`` driven by ``policy`` (or a source),
    seed ``seed``.  For plants outside the registry (tests, user models)."""

    def __init__(self, make: Callable[[Mapping[str, float]], Any], policy: Any, *, seed: int = 0,
                 transient: float | None = None, converge_tol: float = 0.1, physics_dt: float | None = None):
        from .testbed import _as_source

        self.make, self.source, self.seed = make, _as_source(policy), seed
        self.transient, self.converge_tol = transient, converge_tol
        self.physics_dt = physics_dt
        self.episodes = 0

    def __call__(self, points: Sequence[Mapping[str, float]]) -> list[dict]:
        from .testbed import measure

        out = []
        for p in points:
            env = self.make(p)
            self.episodes += 1
            try:
                if self.physics_dt is None:
                    self.physics_dt = env.unwrapped.physics_dt
                policy, _ = self.source.policy_for(env)
                traj = run_episode(env, policy, seed=self.seed)
                met = measure(traj, env, self.source, transient=self.transient, converge_tol=self.converge_tol)
                out.append(_finish_metrics(met, traj, env.unwrapped.n_x))
            finally:
                env.close()
        return out


# ----------------------------------------------------------------------------- margin
@dataclass
class MarginResult:
    """A measured margin: ``value`` the last lattice value at which the criterion held (None if
    it failed at ``start``), ``bracket`` = (held, failed) with None for a side never met."""

    parameter: str
    criterion: str
    start: float
    limit: float
    resolution: float
    value: float | None
    bracket: tuple[float | None, float | None]
    message: str
    probes: list = field(default_factory=list)   # [(value, held, short metrics)] in the order tried
    episodes: int = 0

    def to_dict(self) -> dict:
        return to_jsonable({"parameter": self.parameter, "criterion": self.criterion, "start": self.start,
                            "limit": self.limit, "resolution": self.resolution, "value": self.value,
                            "bracket": list(self.bracket), "message": self.message, "episodes": self.episodes,
                            "probes": [{"value": v, "holds": h, **s} for v, h, s in self.probes]})


def _short(m: Mapping[str, Any]) -> dict:
    c = m.get("certificate") or {}
    return {"converged": m.get("converged"), "diverged": m.get("diverged"),
            "error_after_transient": m.get("error_after_transient"), "envelope_ratio": m.get("envelope_ratio"),
            "cost_J": m.get("cost_J"), "certificate_holds": c.get("holds"), "termination": m.get("divergence_reason")}


def _lattice(parameter: str, start: float, limit: float, resolution: float | None, physics_dt: float | None):
    """(resolution, number of steps K, value(k)) of the search lattice start + k res (k = 0..K),
    the last point clamped to ``limit``.  Delays live on multiples of the physics step."""
    for name, v in (("start", start), ("limit", limit)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"margin {name} must be a finite number, got {v!r}")
    if start == limit:
        raise ValueError(f"empty search interval: start = limit = {start!r}")
    is_delay = parameter in ("delay_ms", "delay", "delay.tau")
    unit = None
    if is_delay and physics_dt:
        unit = physics_dt * (1e3 if parameter == "delay_ms" else 1.0)
    if resolution is None:
        resolution = unit if unit is not None else 1e-3 * abs(limit - start)
    if not (resolution > 0 and math.isfinite(resolution)):
        raise ValueError(f"resolution must be a positive number, got {resolution!r}")
    if unit is not None:
        for name, v in (("resolution", resolution), ("start", start)):
            q = v / unit
            if abs(q - round(q)) > 1e-9 * max(1.0, abs(q)):
                raise ValueError(f"delay {name}={v!r} must be a multiple of the physics step "
                                 f"({unit:g} {'ms' if parameter == 'delay_ms' else 's'})")
    if is_delay and min(start, limit) < 0:
        raise ValueError(f"delays are >= 0, got the interval [{start!r}, {limit!r}]")
    span = abs(limit - start)
    K = max(1, math.ceil(span / resolution - 1e-9))
    sign = 1.0 if limit > start else -1.0

    def value(k: int) -> float:
        if k >= K:
            v = limit
            if unit is not None:  # the limit itself snapped onto the physics lattice, inward
                v = start + sign * math.floor(span / unit + 1e-9) * unit
            return float(v)
        return float(start + sign * k * resolution)

    return float(resolution), K, value


def margin(probe: Callable[[Sequence[Mapping[str, float]]], list], parameter: str, start: float, limit: float, *,
           criterion: Any = "converged", resolution: float | None = None, points_per_round: int = 1,
           fixed: Mapping[str, float] | None = None, max_rounds: int = 64) -> MarginResult:
    """The furthest value from ``start`` towards ``limit`` at which ``criterion`` holds, on the
    lattice ``start + k * resolution`` (module docstring).

    ``probe(points) -> metrics`` (an :class:`EnvProbe` / :class:`FactoryProbe`); ``parameter`` a
    grid field (``delay`` in s, ``mass``, ``mass.<body>``, ``disturbance_gain``, ...); ``fixed``
    other fields held at a value.  The criterion is assumed to switch once (hold up to the
    margin, fail beyond); the bracket is exact for that assumption and the probes are returned
    so it can be checked.  ``resolution`` defaults to one physics step for delays, else 1e-3 of
    the interval.
    """
    cname, ok = globals()["criterion"](criterion)
    if int(points_per_round) < 1:
        raise ValueError(f"points_per_round must be >= 1, got {points_per_round!r}")
    res, K, val = _lattice(parameter, float(start), float(limit), resolution, getattr(probe, "physics_dt", None))
    fixed = dict(fixed or {})
    if parameter in fixed:
        raise ValueError(f"{parameter!r} is both the searched parameter and a fixed one")
    probes: list = []
    n0 = getattr(probe, "episodes", 0)

    def run(ks: Sequence[int]) -> list[bool]:
        mets = probe([{**fixed, parameter: val(k)} for k in ks])
        held = [bool(ok(m)) for m in mets]
        probes.extend((val(k), h, _short(m)) for k, h, m in zip(ks, held, mets))
        return held

    def result(value, bracket, message):
        return MarginResult(parameter, cname, float(start), float(limit), res, value, bracket, message, probes,
                            getattr(probe, "episodes", 0) - n0)

    h0, hK = run([0, K])
    if not h0:
        return result(None, (None, val(0)), f"criterion {cname!r} fails already at start {parameter}={val(0):g}: "
                      f"the margin is below it (no value of [{start:g}, {limit:g}] holds at the start side)")
    if hK:
        return result(val(K), (val(K), None), f"criterion {cname!r} holds at both ends: margin >= {val(K):g} "
                      f"(the limit); widen the interval to find where it breaks")
    lo, hi = 0, K  # lo holds, hi fails
    rounds = 0
    while hi - lo > 1 and rounds < max_rounds:
        rounds += 1
        n = min(int(points_per_round), hi - lo - 1)
        ks = sorted({lo + round((hi - lo) * (j + 1) / (n + 1)) for j in range(n)} - {lo, hi})
        held = run(ks)
        for k, h in zip(ks, held):
            if h:
                lo = k
            else:
                hi = k
                break
    msg = (f"criterion {cname!r} holds at {parameter}={val(lo):g} and fails at {val(hi):g} "
           f"(resolution {res:g})")
    non_monotone = [v for v, h, _ in probes if h and (v - val(hi)) * (val(hi) - val(lo)) > 0]
    if non_monotone:
        msg += f"; note: it also held beyond the bracket at {non_monotone} (not monotone)"
    return result(val(lo), (val(lo), val(hi)), msg)


# ----------------------------------------------------------------------------- worst case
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
    (default one physics step for ``delay``, s, or ``delay_ms``); repeated points are evaluated once.  A diverged
    point (+inf) is seen by the optimizers as -1e30 and recorded as inf.  Deterministic for a
    seed: the points depend only on the box, the settings and the values found.  ``nominal``
    (a point) is evaluated too, for the ratio worst / nominal.
    """
    pname, perf = globals()["performance"](performance)
    if method not in WORST_CASE_METHODS:
        raise ValueError(f"unknown worst-case method {method!r}; methods: {', '.join(WORST_CASE_METHODS)}")
    if int(max_evals) < 1:
        raise ValueError(f"max_evals must be >= 1, got {max_evals!r}")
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
    if int(mesh) < 2:
        raise ValueError(f"mesh must be >= 2 points per axis, got {mesh!r}")
    steps = dict(steps or {})
    h = getattr(probe, "physics_dt", None)
    for name, _, _ in axes:
        if name in ("delay", "delay_ms") and name not in steps and h:
            steps[name] = h * (1e3 if name == "delay_ms" else 1.0)
    seen: dict[tuple, float] = {}
    order: list = []
    n0 = getattr(probe, "episodes", 0)

    def snap(name, v, lo, hi):
        v = min(max(v, lo), hi)
        s = steps.get(name)
        if s:
            v = min(max(round(v / s) * s, math.ceil(lo / s - 1e-9) * s), math.floor(hi / s + 1e-9) * s)
        return float(round(v, 12))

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
    for _ in range(int(levels) if method == "subdivision" else 0):
        spacing = [s / 2 for s in spacing]
        worst = sorted(seen.items(), key=rank)[: int(top_k)]
        pts = []
        for p, _ in worst:
            nbrs = [sorted({snap(a, c + d * s, lo, hi) for d in (-1, 0, 1)})
                    for (a, lo, hi), c, s in zip(axes, p, spacing)]
            pts.extend(itertools.product(*nbrs))
        evaluate(pts)
    wp, wv = sorted(seen.items(), key=rank)[0]
    return WorstCaseResult(pname, {a: (lo, hi) for a, lo, hi in axes}, dict(zip([a for a, _, _ in axes], wp)), wv,
                           nominal_value, [(dict(zip([a for a, _, _ in axes], p)), v) for p, v in order],
                           int(levels) if method == "subdivision" else 0, getattr(probe, "episodes", 0) - n0,
                           method)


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
