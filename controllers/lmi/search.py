"""Bisection over a scalar level (decay rate, gamma^2, rho^2, margins), robust to failed probes.

A *probe* solves the LMIs at one level and says whether that level is certified (the solve ended
in a verified point).  A probe that raises an ``LMIError`` (infeasible, solver failure, not
verified) is "not certified" -- the search goes on; it never aborts because one level gave a
numerical failure, and after a failure that proves nothing (anything but an infeasibility
certificate) it probes once beyond it before narrowing the bracket.  The result is the best
certified level, its solution, and the bracket
[certified, not certified] around the true threshold.

    from tsfuzzy.controllers.lmi.search import bisect_max, bisect_min
    res = bisect_max(lambda a: prob_at(a), lo=0.0, hi=1.0, rel_tol=1e-3)
    res.value, res.solution, res.bracket, res.probes
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from .errors import LMIError

__all__ = ["SearchResult", "bisect_max", "bisect_min", "probe_solution"]


@dataclass
class SearchResult:
    value: float                   # best certified level
    solution: Any                  # what the probe returned there
    bracket: tuple[float, float]   # (certified side, not-certified side); inf/0 when never met
    probes: list = field(default_factory=list)   # [(level, outcome)] in the order tried

    def to_dict(self) -> dict:
        return {"value": self.value, "bracket": list(self.bracket),
                "probes": [[float(a), str(o)] for a, o in self.probes]}


def probe_solution(solve: Callable[[], Any]):
    """Run ``solve()`` (raising ``LMIError`` on any non-verified outcome) as a probe:
    returns (certified, solution or None, outcome text)."""
    try:
        sol = solve()
    except LMIError as exc:
        return False, None, f"{type(exc).__name__}: {' '.join(str(exc).split())[:160]}"
    report = getattr(sol, "report", None)
    if report is not None and not report.passed:
        return False, None, "not verified"
    status = getattr(getattr(sol, "info", None), "status", "certified")
    return True, sol, status


def _unknown(outcome: str) -> bool:
    """A probe outcome that proves nothing (a solver failure, not an infeasibility certificate)."""
    o = str(outcome)
    return not (o.startswith("InfeasibleDesign") or "infeasible" in o.lower() and "not" not in o.lower())


def _run(probe, level, probes):
    out = probe(level)
    if not isinstance(out, tuple):
        out = probe_solution(lambda: out)
    ok, sol, what = out
    probes.append((level, what))
    return ok, sol


def bisect_max(probe: Callable[[float], tuple], lo: float, hi: float, *, rel_tol: float = 1e-3,
               abs_tol: float = 0.0, grow: float = 2.0, max_hi: float = math.inf, max_probes: int = 200):
    """Largest certified level: ``lo`` must be certified; ``hi`` grows by ``grow`` while certified.

    ``probe(level)`` returns (certified, solution, outcome) -- ``probe_solution`` makes one from a
    solve call.  Raises ``LMIError`` from the probe at ``lo`` if that level is not certified
    (``NotCertifiedAtStart``), and ``ValueError`` if the level is certified beyond ``max_hi``.
    """
    probes: list = []
    ok, sol = _run(probe, lo, probes)
    if not ok:
        raise NotCertifiedAtStart(lo, probes)
    best = (lo, sol)
    while True:
        ok, s2 = _run(probe, hi, probes)
        if not ok:
            break
        best = (hi, s2)
        lo, hi = hi, hi * grow if hi > 0 else 1.0
        if hi > max_hi:
            raise Unbounded(lo, probes)
    while hi - lo > max(rel_tol * max(abs(hi), 1e-12), abs_tol) and len(probes) < max_probes:
        mid = 0.5 * (lo + hi)
        ok, s2 = _run(probe, mid, probes)
        if ok:
            lo, best = mid, (mid, s2)
            continue
        if _unknown(probes[-1][1]):
            # a numerical failure proves nothing: look past it once before narrowing the bracket
            up = 0.5 * (mid + hi)
            ok, s3 = _run(probe, up, probes)
            if ok:
                lo, best = up, (up, s3)
                continue
        hi = mid
    return SearchResult(best[0], best[1], (best[0], hi), probes)


def bisect_min(probe: Callable[[float], tuple], lo: float, hi: float, *, rel_tol: float = 1e-3,
               abs_tol: float = 0.0, grow: float = 2.0, max_hi: float = 1e12, max_probes: int = 200,
               known: tuple | None = None):
    """Smallest certified level in (lo, ...]: ``lo`` is taken as not certified (e.g. a lower
    bound); ``hi`` grows by ``grow`` until certified (up to ``max_hi``).  ``known`` = (level,
    solution) of an already certified level to start from."""
    probes: list = []
    if known is not None:
        best = known
        hi = known[0]
    else:
        while True:
            ok, s2 = _run(probe, hi, probes)
            if ok:
                best = (hi, s2)
                break
            lo, hi = hi, hi * grow
            if hi > max_hi:
                raise NotCertifiedAtStart(hi, probes)
    while best[0] - lo > max(rel_tol * max(abs(best[0]), 1e-12), abs_tol) and len(probes) < max_probes:
        mid = 0.5 * (lo + best[0])
        ok, s2 = _run(probe, mid, probes)
        if ok:
            best = (mid, s2)
            continue
        if _unknown(probes[-1][1]):
            down = 0.5 * (lo + mid)       # look past a numerical failure once
            ok, s3 = _run(probe, down, probes)
            if ok:
                best = (down, s3)
                continue
        lo = mid
    return SearchResult(best[0], best[1], (best[0], lo), probes)


class NotCertifiedAtStart(LMIError):
    """The starting level of a search is not certified (so no level is)."""

    def __init__(self, level, probes):
        self.level, self.probes = level, probes
        last = probes[-1][1] if probes else ""
        super().__init__(f"search: level {level:.6g} is not certified ({last})")


class Unbounded(LMIError):
    """Every level up to the search's limit was certified."""

    def __init__(self, level, probes):
        self.level, self.probes = level, probes
        super().__init__(f"search: certified at least up to {level:.6g}, no upper limit found")
