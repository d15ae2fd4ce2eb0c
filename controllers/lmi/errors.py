"""The LMI layer's errors (moved from ``core.py``; still importable from ``controllers.lmi.core``)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from .verify import VerificationReport

__all__ = ["LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified"]


class LMIError(Exception):
    """Base class of the LMI layer's errors."""


class InfeasibleDesign(LMIError):
    """The theorem's LMIs have no solution (the solver returned an infeasibility certificate)."""

    def __init__(self, theorem: str, status: str, families: Sequence[tuple[str, float]] = ()):
        self.theorem, self.status, self.families = theorem, status, list(families)
        where = "; ".join(f"{f} (weight {w:.2g})" for f, w in self.families[:4]) or "no certificate"
        super().__init__(f"{theorem}: LMIs infeasible (solver status {status!r}); "
                         f"conditions carrying the infeasibility certificate: {where}")


class SolverFailure(LMIError):
    """The solver failed, stopped inaccurate, or reported an unbounded problem."""

    def __init__(self, theorem: str, status: str, detail: str = ""):
        self.theorem, self.status = theorem, status
        super().__init__(f"{theorem}: solver failed (status {status!r}){': ' + detail if detail else ''}")


class NotVerified(SolverFailure):
    """The solvers returned points but at least one LMI fails the numpy check (the closest
    point's report is attached)."""

    def __init__(self, theorem: str, report: "VerificationReport", tried: str = ""):
        self.theorem, self.report, self.status = theorem, report, "not_verified"
        w = report.worst
        LMIError.__init__(self, f"{theorem}: solution not verified: {w.family} [{w.label}] has "
                          f"lambda_max = {w.lambda_max:.3e}, needs <= {w.threshold:.3e}"
                          + (f"; tried {tried}" if tried else ""))
