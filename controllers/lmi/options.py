"""The options of one solve (``SolveOptions``), passed explicitly down the pipeline, and
``solve_options``: a context manager that sets the default for every ``LMIProblem.solve`` inside
it (benchmarks and cross-checks that call whole theorems:
``with solve_options(solver="CVXOPT", active_set=False): design = theorem(...)``)."""
from __future__ import annotations

from dataclasses import dataclass, replace

__all__ = ["SolveOptions", "solve_options", "default_options"]

#: ``center`` of a ``SolveOptions`` that leaves the caller's ``center=`` argument in force.
FROM_CALL = "param"


@dataclass(frozen=True)
class SolveOptions:
    """Overrides of ``LMIProblem.solve``'s arguments: ``solver`` (None: the caller's), ``active_set``
    (None: the caller's, then the route's default), ``center`` (``FROM_CALL``: the caller's; None or
    a relative level otherwise)."""

    solver: str | None = None
    active_set: bool | None = None
    center: object = FROM_CALL

    def resolve(self, solver: str, active_set: bool | None, center):
        """(solver, active_set, center) of one call under these overrides."""
        return (self.solver or solver, self.active_set if active_set is None else active_set,
                center if self.center == FROM_CALL else self.center)


_DEFAULT = [SolveOptions()]


def default_options() -> SolveOptions:
    """The options in force (set by ``solve_options``)."""
    return _DEFAULT[0]


class solve_options:
    """Context manager overriding, for every ``LMIProblem.solve`` inside it, the route (``solver``)
    and the active-set switch (``active_set``) -- for benchmarks and cross-checks that call whole
    theorems:  ``with solve_options(solver="CVXOPT", active_set=False): design = theorem(...)``."""

    _KEEP = object()

    def __init__(self, solver: str | None = None, active_set: bool | None = None, center=_KEEP):
        self.solver, self.active_set, self.center = solver, active_set, center

    def __enter__(self):
        self.old = _DEFAULT[0]
        new = {k: v for k, v in (("solver", self.solver), ("active_set", self.active_set)) if v is not None}
        if self.center is not solve_options._KEEP:
            new["center"] = self.center
        _DEFAULT[0] = replace(self.old, **new)
        return self

    def __exit__(self, *exc):
        _DEFAULT[0] = self.old
        return False
