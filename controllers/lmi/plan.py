"""Routes and their plans of attempts: what ``LMIProblem.solve(solver=...)`` tries, in order.

A *route* (``Route``) is what a ``solver=`` string names: its plan (a list of ``Attempt``: label,
back end of ``backends.BACKENDS``, options over the back end's defaults) and the stages of the
pipeline it takes part in (the active set, completions, the phase-1/bisection fallback).  The
default route "auto": the project's IPM (``backends/ipm.py``), the IPM on equilibrated data,
CVXOPT with a structured KKT step (with the active set too: it then sees the IPM's subproblems),
CVXOPT on equilibrated data, then Clarabel.  A new route is one record in ``ROUTES``.

The order, measured side by side on the benchmark cases (``scripts/bench_lmi.py``, 2 shared
cores; the IPM's figures are in docs/lmi.md):

* the IPM first: its iteration does the same Schur complement as CVXOPT's structured step but
  no per-block Python, and it needs fewer iterations on the Ch. 4 PLF problems (35 against 91
  for a Thm 4.5 minimum, 293 blocks <= 6): 0.4 s against 2.9 s; the 9-rule GC design 1.2 s against
  1.6 s; an infeasibility proof 0.3 s against 0.7 s.  Its optima agree with CVXOPT's to 1e-6.  Its
  infeasibility certificates are those of an infeasible-start method (no self-dual embedding):
  where one does not pass the numpy check, CVXOPT follows on the same active set; a claim whose
  backward error is far above the check's (``ipm.WEAK_CERTIFICATE``: weakly infeasible problems,
  e.g. Thm 4.1 over most of Fig. 4.1's map) is returned as a failure and the chain skips the other
  IPM attempts (``chain.py``): the check's search for a better certificate cost about 1 s a claim.
* the IPM on equilibrated data second: Thm 5.8's step of Algorithm 5.1 (220 blocks <= 28, 297
  variables, a feasibility problem) ends at a point that does not pass the check on the
  unscaled data (15 s) and at one that does on the equilibrated data (22 s); CVXOPT needs 100
  iterations there (70-137 s).
* seed 003 common delay gain K(24): 13 blocks, nine 42 x 42, 253 variables.  CVXOPT reaches the
  optimum in 29 iterations, where its Schur complement turns singular; the run ends there with
  the optimum (``backends/cvxopt.py``, ``NEAR_OPTIMAL``): 4-6 s.  Clarabel: 28-47 s, the same
  optimum.
* seed 003 K1..K9 (9-rule PDC, the same 42 x 42 blocks, 45 of them, the pair conditions lazy):
  gains 2.4-9.3 % from the printed ones (tests/seeds/test_lmi_seed_numbers.py); Clarabel on the
  whole problem stops "AlmostSolved" (135 s, verified) with gains 17 % from them.
* a Ch. 4 PLF minimum: CVXOPT reaches gamma^2 = 0.09630, Clarabel stops early at 0.09790.

Solutions that are not unique (a feasibility problem, a fixed gamma^2 level, a degenerate optimum)
depend on the route: the IPM and CVXOPT end at different verified points of the same LMIs.
"""
from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Attempt", "Route", "ROUTES", "SOLVERS", "DEFAULT_SOLVER", "get_route"]

DEFAULT_SOLVER = "auto"


@dataclass(frozen=True)
class Attempt:
    """One solve of a plan: ``label`` (as listed in ``SolveInfo.attempts``), ``backend`` (a key of
    ``backends.BACKENDS``) and ``options`` over the back end's defaults (``equilibrate``: scale
    variables and blocks to unit size first).  The active set over lazy LMIs runs on a plan's first
    attempt and on those with ``active_set`` (a later one that should see the same subproblems)."""

    label: str
    backend: str
    options: dict = field(default_factory=dict)
    active_set: bool = False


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


_IPM = Attempt("IPM", "IPM")
_IPM_EQ = Attempt("IPM equilibrated", "IPM", {"equilibrate": True})
_CVXOPT = Attempt("CVXOPT", "CVXOPT", active_set=True)
_CVXOPT_EQ = Attempt("CVXOPT equilibrated", "CVXOPT", {"equilibrate": True, "refinement": 3})
_CLARABEL = Attempt("CLARABEL", "CLARABEL")

#: Solver names accepted by ``LMIProblem.solve`` (case-insensitive), in this order.
ROUTES: dict[str, Route] = {r.name: r for r in (
    Route("AUTO", (_IPM, _IPM_EQ, _CVXOPT, _CVXOPT_EQ, _CLARABEL), active_set_default=True, completions=True,
          fallback=True),
    Route("IPM", (_IPM, _IPM_EQ), active_set_default=True, completions=True, fallback=True),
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
