"""What a solve ends in: ``Point`` (a solution vector with its values and numpy report), ``Outcome``
(the verified point, or the checked infeasibility, the unbounded claim, or the closest unverified
point, with the best certificate tried), ``Trace`` (the attempts and timings of one solve), and
``finish``: an ``Outcome`` made into the public ``Solution`` / ``SolveInfo`` or raised as the errors
of ``errors.py`` (see the ``core.py`` docstring, "Outcomes")."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .conic import ConicResult
from .errors import InfeasibleDesign, NotVerified, SolverFailure
from .plan import route_solver
from .verify import VerificationReport

__all__ = ["Point", "Outcome", "Trace", "SolveInfo", "Solution", "finish"]


@dataclass(frozen=True)
class Point:
    """A solution vector ``x`` of one attempt: ``status`` ("optimal", "inaccurate", "bisection",
    "feasible (phase 1)", or the solver's status of an unverified point), ``values`` per variable,
    the numpy ``report`` and the attempt's ``label``."""

    status: str
    values: dict
    report: VerificationReport
    x: np.ndarray
    label: str


@dataclass
class Outcome:
    """The state of a chain of attempts; at most one of ``final`` / ``infeasible`` / ``unbounded``
    ends it.  ``infeasible`` holds the result whose certificate passed (``extra["certificate"]``);
    ``unverified`` the point closest to passing; ``fallback`` the best verified point of a solver
    that stopped short of optimality (objective ``fallback_objective``); ``estimate`` the first
    objective value a solver returned; ``certificate`` the best certificate tried that did not pass."""

    final: Point | None = None
    infeasible: ConicResult | None = None
    unbounded: ConicResult | None = None
    unverified: Point | None = None
    fallback: Point | None = None
    fallback_objective: float | None = None
    estimate: float | None = None
    certificate: object = None
    level_bracket: tuple | None = None

    @property
    def kind(self) -> str:
        """"final", "infeasible", "unbounded", "unverified" or "failed"."""
        for k in ("final", "infeasible", "unbounded", "unverified"):
            if getattr(self, k) is not None:
                return k
        return "failed"

    @property
    def decided(self) -> bool:
        """Whether the chain ended in a verdict (a verified point, checked infeasibility, unbounded)."""
        return self.final is not None or self.infeasible is not None or self.unbounded is not None


@dataclass
class Trace:
    """Attempts ``(label, status, seconds)`` and accumulated times of one solve (or sub-solve)."""

    attempts: list = field(default_factory=list)
    solve_time: float = 0.0
    iters: int = 0
    setup: float = 0.0
    phase1_done: dict = field(default_factory=dict)    # route label -> feasible phase-1 result or None
    last_active: object = ()                           # the active set of the last attempt

    def add(self, label: str, status: str, seconds: float):
        self.attempts.append((label, status, round(seconds, 4)))


@dataclass(frozen=True)
class SolveInfo:
    solver: str
    status: str
    iterations: int | None
    setup_time: float   # building the LMIs and their coefficient data [s]
    solve_time: float   # the solvers' own time, all attempts [s]
    verify_time: float
    objective: float | None
    attempts: tuple = ()   # ((route, status, seconds), ...) in the order tried

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["attempts"] = [list(a) for a in self.attempts]
        return d

    @classmethod
    def from_dict(cls, d) -> "SolveInfo":
        """Design files written before ``attempts`` existed load with an empty list."""
        d = dict(d)
        d["attempts"] = tuple(tuple(a) for a in d.get("attempts", ()))
        return cls(**d)


@dataclass
class Solution:
    values: dict[str, np.ndarray]
    info: SolveInfo
    report: VerificationReport

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


def _group(weights: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """Sum certificate weights per family ("(3.24) phi_ii < 0 [i=3]" -> "(3.24) phi_ii < 0")."""
    out: dict[str, float] = {}
    for name, w in weights:
        fam = name.rsplit(" [", 1)[0]
        out[fam] = out.get(fam, 0.0) + w
    return sorted(out.items(), key=lambda t: -t[1])


def _clear(prob) -> Solution | None:
    for v in prob._vars.values():
        v.value = None


def finish(prob, out: Outcome, tr: Trace, c, c0, raise_on_fail: bool) -> Solution:
    """The public result of ``out``: the verified point's ``Solution`` (variables set), else
    ``InfeasibleDesign`` / ``NotVerified`` / ``SolverFailure`` (or, with ``raise_on_fail=False``,
    a ``Solution`` whose ``info.status`` says which)."""
    attempts = tuple(tr.attempts)
    tried = "; ".join(f"{a[0]}: {a[1]} ({a[2]:.2f} s)" for a in attempts)
    t2 = time.perf_counter()
    if out.final is not None:
        p = out.final
        for k, v in prob._vars.items():
            v.value = p.values[k]
        info = SolveInfo(route_solver(p.label), p.status, tr.iters, tr.setup, tr.solve_time,
                         time.perf_counter() - t2, float(c @ p.x + c0), attempts)
        return Solution(p.values, info, p.report)
    last = attempts[-1][0] if attempts else "none"
    if out.infeasible is not None:
        res = out.infeasible
        info = SolveInfo(route_solver(last), "infeasible", tr.iters, tr.setup, tr.solve_time, 0.0, None, attempts)
        cert = res.extra["certificate"]
        weights = [(f"{L.family} [{L.label}]", w) for L, w in zip(prob._lmis, cert.weights)]
        total = sum(w for _, w in weights) or 1.0
        weights = sorted(((f, w / total) for f, w in weights if w > 0), key=lambda t: -t[1])
        _clear(prob)
        if raise_on_fail:
            raise InfeasibleDesign(prob.theorem, f"infeasible ({res.raw_status})", _group(weights), cert)
        return Solution({k: None for k in prob._vars}, info, VerificationReport(()))
    status = "unbounded" if out.unbounded is not None else \
        "not_verified" if out.unverified is not None else "solver_error"
    info = SolveInfo(route_solver(last), status, tr.iters, tr.setup, tr.solve_time, 0.0, None, attempts)
    if status == "not_verified":
        report, values = out.unverified.report, out.unverified.values
        prob._set_values_from(values)
        if raise_on_fail:
            raise NotVerified(prob.theorem, report, tried, out.certificate)
        return Solution(values, info, report)
    _clear(prob)
    if raise_on_fail:
        raise SolverFailure(prob.theorem, status, f"tried {tried}", out.certificate)
    return Solution({k: None for k in prob._vars}, info, VerificationReport(()))
