"""The LMI layer's errors (moved from ``core.py``; still importable from ``controllers.lmi.core``)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from .certificate import Certificate
    from .verify import VerificationReport

__all__ = ["LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified"]


class LMIError(Exception):
    """Base class of the LMI layer's errors."""


class InfeasibleDesign(LMIError):
    """The theorem's LMIs have no solution.  From ``LMIProblem.solve`` it carries the Farkas
    certificate checked in numpy (``certificate``, ``certificate.py``): no point within its radius
    (beyond the precision horizon of double precision) passes the numpy check of ``verify``."""

    def __init__(self, theorem: str, status: str, families: Sequence[tuple[str, float]] = (),
                 certificate: "Certificate | None" = None):
        self.theorem, self.status, self.families = theorem, status, list(families)
        self.certificate = certificate
        where = "; ".join(f"{f} (weight {w:.2g})" for f, w in self.families[:4]) or "no certificate"
        cert = f"; {certificate.summary()}" if certificate is not None else ""
        super().__init__(f"{theorem}: LMIs infeasible (solver status {status!r}); "
                         f"conditions carrying the infeasibility certificate: {where}{cert}")


def _not_certified(certificate) -> str:
    if certificate is None:
        return ""
    return f"; infeasibility not certified either: {certificate.summary()}"


class SolverFailure(LMIError):
    """The solver failed, stopped inaccurate, or reported an unbounded problem: neither a
    verified point nor a verified infeasibility certificate (``certificate``: the best one tried,
    not verified, or None)."""

    def __init__(self, theorem: str, status: str, detail: str = "", certificate: "Certificate | None" = None):
        self.theorem, self.status, self.certificate = theorem, status, certificate
        super().__init__(f"{theorem}: solver failed (status {status!r}){': ' + detail if detail else ''}"
                         + _not_certified(certificate))


class NotVerified(SolverFailure):
    """The solvers returned points but at least one LMI fails the numpy check (the closest
    point's report is attached), and no infeasibility certificate passed its check either: the
    honest outcome "not verifiable at this precision" (``certificate``: the best one tried)."""

    def __init__(self, theorem: str, report: "VerificationReport", tried: str = "",
                 certificate: "Certificate | None" = None):
        self.theorem, self.report, self.status, self.certificate = theorem, report, "not_verified", certificate
        w = report.worst
        LMIError.__init__(self, f"{theorem}: solution not verified: {w.family} [{w.label}] has "
                          f"lambda_max = {w.lambda_max:.3e}, needs <= {w.threshold:.3e}"
                          + (f"; tried {tried}" if tried else "") + _not_certified(certificate))
