"""Routes and their plans of attempts: what ``LMIProblem.solve(solver=...)`` tries, in order.

A *route* (``Route``) is what a ``solver=`` string names: its plan (a list of ``Attempt``: label,
back end of ``backends.BACKENDS``, options over the back end's defaults) and the stages of the
pipeline it takes part in (the active set, completions, the phase-1/bisection fallback).  The
default route "auto" picks its order from the problem's shape (``Route.plan_for``): CVXOPT with a
structured KKT step, CVXOPT on equilibrated data, then Clarabel; Clarabel first when the largest
LMI block has ``LARGE_BLOCK`` rows or more and no active set over lazy LMIs runs (see the
``core.py`` docstring, "Solving").  A new route is one record in ``ROUTES``.

The shape rule, measured side by side on the benchmark cases (``scripts/bench_lmi.py``, 2 shared
cores, seconds of the whole theorem):

* seed 003 common delay gain K(24): 13 blocks, nine 42 x 42, 253 variables.  CVXOPT stops at its
  100-iteration limit ("unknown") on the plain and on the equilibrated data (0.6 s an iteration),
  Clarabel solves it in 29 iterations: CVXOPT-first 80-220 s, Clarabel alone 30-47 s, the same
  point (Clarabel's, which the CVXOPT-first chain returned last).
* seed 003 K1..K9 (9-rule PDC, the same 42 x 42 blocks, 45 of them, the pair conditions lazy):
  the CVXOPT-first chain (active set over the pairs) gives gains 2.4-6.5 % from the printed ones
  (tests/seeds/test_lmi_seed_numbers.py); Clarabel on the whole problem stops "AlmostSolved"
  (135 s, verified) with gains 17 % from them.  An active set keeps CVXOPT first.
* the 9-rule guaranteed-cost design (blocks <= 14, 183 variables): CVXOPT 3 s, Clarabel 61 s.
* a Ch. 4 PLF minimum (293 blocks <= 6, 31 variables): CVXOPT reaches gamma^2 = 0.09630 (its
  iteration limit, verified), Clarabel stops early at 0.09790: CVXOPT first keeps the lower one.
* the (4.30) H-infinity design (blocks <= 19) and a Ch. 4 infeasibility proof (blocks <= 6): CVXOPT
  first, 0.4-0.7 s and 2-4 s.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Attempt", "Route", "ROUTES", "SOLVERS", "DEFAULT_SOLVER", "LARGE_BLOCK", "get_route"]

DEFAULT_SOLVER = "auto"

#: Rows of the largest LMI block from which a route's ``large_plan`` is used (module docstring:
#: CVXOPT stalls on the 42 x 42 blocks of the common-gain delay theorem, wins up to 19 x 19).
LARGE_BLOCK = 32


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
    large_plan : the plan for problems whose largest block has ``LARGE_BLOCK`` rows or more
        (None: ``plan`` for every shape).
    """

    name: str
    plan: tuple[Attempt, ...]
    active_set_default: bool = False
    completions: bool = False
    fallback: bool = False
    large_plan: tuple[Attempt, ...] | None = None

    def plan_for(self, blocks, active_set: bool = False) -> tuple[Attempt, ...]:
        """The attempts for the problem of ``blocks`` (``conic.Block`` or None, as ``solve`` holds
        them): ``large_plan`` when one block has ``LARGE_BLOCK`` rows or more and no active set
        over lazy LMIs runs (``active_set``: it would on the first attempt), else ``plan``."""
        if (self.large_plan is not None and not active_set
                and max((b.size for b in blocks if b is not None), default=0) >= LARGE_BLOCK):
            return self.large_plan
        return self.plan


_CVXOPT = Attempt("CVXOPT", "CVXOPT")
_CVXOPT_EQ = Attempt("CVXOPT equilibrated", "CVXOPT", {"equilibrate": True, "refinement": 3})
_CLARABEL = Attempt("CLARABEL", "CLARABEL")

#: Solver names accepted by ``LMIProblem.solve`` (case-insensitive), in this order.
ROUTES: dict[str, Route] = {r.name: r for r in (
    Route("AUTO", (_CVXOPT, _CVXOPT_EQ, _CLARABEL), active_set_default=True, completions=True, fallback=True,
          large_plan=(_CLARABEL, _CVXOPT, _CVXOPT_EQ)),
    Route("CVXOPT", (_CVXOPT, _CVXOPT_EQ), active_set_default=True, completions=True, fallback=True),
    Route("CLARABEL", (_CLARABEL, Attempt("CLARABEL equilibrated", "CLARABEL", {"equilibrate": True})),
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
