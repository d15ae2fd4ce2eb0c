"""The smallest H-infinity level that Algorithm 4.2 reaches (thesis Sec. 4.4, 4.5.1, 4.5.2).

The thesis reports "the minimum value of gamma^2 (rho^2) for which the H-infinity controller
exists" with the parametric Lyapunov function: 0.076 for example (4.30) and 0.01 for the
pendulum (4.81).  Algorithm 4.2 is stated for a *given* level: Step 3 designs fixed-Lyapunov
gains (Thm 4.4 / 4.6) at that level on the parameter box shrunk by (1 - c sigma), Step 4 checks
those gains with Thm 4.5 / 4.7 at the same level on the full box, Step 6 stops at the first
Step-4 failure.  Read that way, the minimum is over the level of a pass/fail run of the
algorithm, which is what ``ilmi_level_probe`` and ``ilmi_min_level`` compute:

    probe(level):  c = 0, 1, ...: Step 3 at ``level`` on the box (1 - c sigma) until feasible;
                   then Step 4 at ``level`` with those gains; pass iff Step 4 is feasible.
    min level:     bisection of probe(level) between a lower bound and a passing level.

A lower bound comes for free: Step 3 gets easier as the box shrinks (the norm-bounded terms
scale with the factor), so below the fixed-LF minimum on the smallest box (factor sigma) Step 3
fails at every factor and no level below it can pass.  For the pendulum that bound is 0.0108
(thesis 0.01); for (4.30) it is 0.0143.

This differs from ``plf_hinf(gamma2=None)`` / ``plf_hinf_tracking(rho2=None)``, which minimize
the level *of Step 4* for the gains of the fixed-LF *minimum-level* designs: those gains sit
on the gain limit (Remark 4.1) and the free P(theta) of Step 4 certifies levels far below the
one the gains were designed for (8.8e-5 for the pendulum).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core import InfeasibleDesign, LMIError, NotVerified, SolverFailure
from .conditions import PLFAnalysis, PLFSystem, plf_analysis, shrunk_model

__all__ = ["LevelProbe", "LevelSearch", "ilmi_level_probe", "ilmi_min_level", "step3_lower_bound"]


@dataclass
class LevelProbe:
    """One pass/fail run of Algorithm 4.2 at a given level."""

    level: float
    passed: bool
    factor: float | None               # the box factor whose Step 3 was feasible (None: none was)
    steps: list = field(default_factory=list)    # [(factor, "feasible" | error class)] of Step 3
    plf_status: str = ""
    K: np.ndarray | None = None
    analysis: PLFAnalysis | None = None
    seconds: float = 0.0

    def outcome(self) -> str:
        if self.passed:
            return f"passed (factor {self.factor:.2f})"
        if self.factor is None:
            return "infeasible: Step 3 infeasible at every factor"
        return f"infeasible: Step 4 {self.plf_status} with the gains of factor {self.factor:.2f}"

    def to_dict(self) -> dict:
        return {"level": self.level, "passed": self.passed, "factor": self.factor, "step3": self.steps,
                "plf_status": self.plf_status, "seconds": self.seconds}


def ilmi_level_probe(fixed_at_level, sysd: PLFSystem, model, level: float, *, sigma: float = 0.05,
                     gain_of=None, solver: str = "auto", margin: float = 1e-6) -> LevelProbe:
    """Algorithm 4.2 at ``level``: ``fixed_at_level(shrunk_model, level)`` -> DesignResult
    (Step 3, factors 1, 1 - sigma, ... until feasible), then ``plf_analysis`` at ``level``
    (Step 4).  Never raises for an infeasible level; returns the probe."""
    if not level > 0:
        raise ValueError(f"level must be positive, got {level!r}")
    if not 0 < sigma < 1:
        raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
    gain_of = gain_of or (lambda d: d.gains["K"])
    t0 = time.perf_counter()
    pr = LevelProbe(level=float(level), passed=False, factor=None)
    c = 0
    while 1.0 - c * sigma > 1e-12:
        f = round(1.0 - c * sigma, 12)
        try:
            fixed = fixed_at_level(shrunk_model(model, f), level)
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            pr.steps.append((f, type(exc).__name__))
            c += 1
            continue
        pr.steps.append((f, "feasible"))
        pr.factor, pr.K = f, gain_of(fixed)
        try:
            pr.analysis = plf_analysis(sysd, pr.K, gamma2=level, solver=solver, margin=margin)
            pr.passed, pr.plf_status = True, "feasible"
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            pr.plf_status = type(exc).__name__
        break
    pr.seconds = time.perf_counter() - t0
    return pr


def step3_lower_bound(fixed_min, model, sigma: float = 0.05) -> float:
    """The fixed-LF minimum level on the smallest box of the iteration (factor 1 - c sigma
    closest to 0): no level below it passes Step 3 at any factor.  ``fixed_min(model)`` ->
    DesignResult of the minimum-level fixed-LF design."""
    c = int(np.floor((1.0 - 1e-12) / sigma))
    f = round(1.0 - c * sigma, 12)
    if f <= 1e-12:
        f = round(1.0 - (c - 1) * sigma, 12)
    return float(fixed_min(shrunk_model(model, f)).bound["value"])


@dataclass
class LevelSearch:
    value: float                    # smallest passing level found
    bracket: tuple[float, float]    # (passing, not passing)
    lower_bound: float              # step3_lower_bound
    best: LevelProbe
    probes: list
    seconds: float

    def to_dict(self) -> dict:
        return {"value": self.value, "bracket": list(self.bracket), "lower_bound": self.lower_bound,
                "factor": self.best.factor, "probes": [p.to_dict() for p in self.probes], "seconds": self.seconds}


def ilmi_min_level(fixed_at_level, fixed_min, sysd: PLFSystem, model, *, hi: float, sigma: float = 0.05,
                   rel_tol: float = 0.02, gain_of=None, solver: str = "auto", margin: float = 1e-6,
                   max_probes: int = 30) -> LevelSearch:
    """Bisection of ``ilmi_level_probe`` on (lower bound, ``hi``]; ``hi`` must pass (it is
    doubled up to 4 times otherwise).  Stops when the bracket is within ``rel_tol``."""
    t0 = time.perf_counter()
    lo = step3_lower_bound(fixed_min, model, sigma)
    probes = []

    def run(level):
        p = ilmi_level_probe(fixed_at_level, sysd, model, level, sigma=sigma, gain_of=gain_of, solver=solver,
                             margin=margin)
        probes.append(p)
        return p

    best = None
    for _ in range(5):
        p = run(hi)
        if p.passed:
            best = p
            break
        lo, hi = hi, 2 * hi
    if best is None:
        raise LMIError(f"Algorithm 4.2 passes no level up to {hi / 2:g}: "
                       + "; ".join(f"{q.level:g}: {q.outcome()}" for q in probes))
    bad = lo
    while best.level - bad > rel_tol * best.level and len(probes) < max_probes:
        mid = 0.5 * (bad + best.level)
        p = run(mid)
        if p.passed:
            best = p
        else:
            bad = mid
    return LevelSearch(best.level, (best.level, bad), lo, best, probes, time.perf_counter() - t0)
