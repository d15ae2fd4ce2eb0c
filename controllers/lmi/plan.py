"""Routes and their plans of attempts: what ``LMIProblem.solve(solver=...)`` tries, in order.

A *route* (``Route``) is what a ``solver=`` string names: its plan (a list of ``Attempt``: label,
back end of ``backends.BACKENDS``, options over the back end's defaults) and the stages of the
pipeline it takes part in (the active set, completions, the phase-1/bisection fallback).  The
default route "auto" is CVXOPT with a structured KKT step, CVXOPT on equilibrated data, then
Clarabel (see the ``core.py`` docstring, "Solving").  A new route is one record in ``ROUTES``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Attempt", "Route", "ROUTES", "SOLVERS", "DEFAULT_SOLVER", "get_route"]

DEFAULT_SOLVER = "auto"


@dataclass(frozen=True)
class Attempt:
    """One solve of a plan: ``label`` (as listed in ``SolveInfo.attempts``), ``backend`` (a key of
    ``backends.BACKENDS``) and ``options`` over the back end's defaults (``equilibrate``: scale
    variables and blocks to unit size first)."""

    label: str
    backend: str
    options: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Route:
    """A ``solver=`` choice: its plan and the pipeline stages it takes part in.

    active_set_default : the active set over lazy LMIs is on unless ``active_set=False``.
    completions : a relaxation's completion short cut (``add_completion``) is tried first.
    fallback : phase 1 and the level bisection run when no attempt gives a verified point.
    """

    name: str
    plan: tuple[Attempt, ...]
    active_set_default: bool = False
    completions: bool = False
    fallback: bool = False


_CVXOPT = Attempt("CVXOPT", "CVXOPT")
_CVXOPT_EQ = Attempt("CVXOPT equilibrated", "CVXOPT", {"equilibrate": True, "refinement": 3})

#: Solver names accepted by ``LMIProblem.solve`` (case-insensitive), in this order.
ROUTES: dict[str, Route] = {r.name: r for r in (
    Route("AUTO", (_CVXOPT, _CVXOPT_EQ, Attempt("CLARABEL", "CLARABEL")),
          active_set_default=True, completions=True, fallback=True),
    Route("CVXOPT", (_CVXOPT, _CVXOPT_EQ), active_set_default=True, completions=True, fallback=True),
    Route("CLARABEL", (Attempt("CLARABEL", "CLARABEL"), Attempt("CLARABEL equilibrated", "CLARABEL",
                                                                 {"equilibrate": True})),
          completions=True, fallback=True),
    Route("SCS", (Attempt("SCS", "SCS"),)),
    Route("CVXPY_CLARABEL", (Attempt("CVXPY_CLARABEL", "CVXPY:CLARABEL"),)),
    Route("CVXPY_SCS", (Attempt("CVXPY_SCS", "CVXPY:SCS"),)),
    Route("CVXOPT_GENERIC", (Attempt("CVXOPT_GENERIC", "CVXOPT:generic", {"refinement": 1}),)),
)}

SOLVERS = tuple(ROUTES)


def get_route(solver: str) -> Route:
    """The route of a ``solver=`` string (case-insensitive); ValueError naming it otherwise."""
    key = solver.upper()
    if key not in ROUTES:
        names = [s.lower() if s == "AUTO" else s for s in SOLVERS]
        raise ValueError(f"unknown solver {solver!r}; choose one of {names}")
    return ROUTES[key]


def route_solver(label: str) -> str:
    """The solver named by an attempt label ("CVXOPT equilibrated" -> "CVXOPT")."""
    return label.split(" ")[0]
