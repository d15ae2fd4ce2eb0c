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
certificate holds), ``"certified"`` (it applies -- the design's theorem or the margin
certificates of its gains cover the run, :mod:`controllers.coverage` -- and holds: the verdict
"certified"), ``"energy<=B"`` (the run completed, not ended early, and the H-infinity
certificate's measured output / error energy, int z'Qz dt, is at most B -- the quantity
:func:`controllers.margins.certified_disturbance_margin` certifies), ``"decaying"`` (the peak of
max_i |e_i| over the last quarter of the run is below that over the second quarter: the loop is
asymptotically stable however slowly, the criterion a closed-form stability margin refers to),
``"not_diverged"``, or a callable ``metrics -> bool``.  Performance measures (``performance=``):
``"J_ratio"`` (the certificate's measured value over its bound: J/J0 for a guaranteed-cost design,
the H-infinity ratio over gamma^2), any scalar metric name, or a callable ``metrics -> float`` (larger = worse).

A *probe* evaluates a list of parameter points (dicts ``{field: value}``, fields of
:mod:`envs.grid`) and returns their metrics; :class:`EnvProbe` builds the envs from an
:class:`envs.config.EpisodeConfig` and a source, :class:`FactoryProbe` from a callable (custom
envs, e.g. a test plant).  Both add ``envelope_ratio`` (for ``"decaying"``) to the metrics.

The parts: criteria and performance measures in :mod:`envs.criteria`, the worst case in
:mod:`envs.worst_case`, the probes and the bisection here; every name is importable from here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

from tsfuzzy.models.io import to_jsonable

from .config import EpisodeConfig, env_kwargs, make_env, plant_info
from .criteria import criterion, envelope_ratio, performance
from .episode import run_episode
from .grid import apply_field
from .worst_case import WORST_CASE_METHODS, WorstCaseResult, worst_case

__all__ = ["MarginResult", "WorstCaseResult", "EnvProbe", "FactoryProbe", "criterion", "performance", "margin",
           "worst_case", "envelope_ratio", "WORST_CASE_METHODS"]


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
            "cost_J": m.get("cost_J"), "certificate_holds": c.get("holds"), "certificate_verdict": c.get("verdict"),
            "termination": m.get("divergence_reason")}


def _lattice(parameter: str, start: float, limit: float, resolution: float | None, physics_dt: float | None):
    """(resolution, number of steps K, value(k)) of the search lattice start + k res (k = 0..K),
    the last point clamped to ``limit``.  Delays live on multiples of the physics step."""
    for name, v in (("start", start), ("limit", limit)):
        if not (isinstance(v, (int, float)) and math.isfinite(v)):
            raise ValueError(f"margin {name} must be a finite number, got {v!r}")
    if start == limit:
        raise ValueError(f"empty search interval: start = limit = {start!r}")
    is_delay = parameter in ("delay", "delay.tau")
    unit = physics_dt if is_delay and physics_dt else None
    if resolution is None:
        resolution = unit if unit is not None else 1e-3 * abs(limit - start)
    if not (resolution > 0 and math.isfinite(resolution)):
        raise ValueError(f"resolution must be a positive number, got {resolution!r}")
    if unit is not None:
        for name, v in (("resolution", resolution), ("start", start)):
            q = v / unit
            if abs(q - round(q)) > 1e-9 * max(1.0, abs(q)):
                raise ValueError(f"delay {name}={v!r} must be a multiple of the physics step "
                                 f"({unit:g} s)")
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
