"""The one path every theorem takes: assemble block LMIs, solve, verify in numpy.

Assembly.  An ``LMIProblem`` collects decision variables (``sym``, ``var``, ``scalar``: light
numpy affine expressions from ``affine.py``, no cvxpy), parameters (``parameter``: scalars a
loop sets between solves, e.g. the decay rate of a bisection) and symmetric block LMIs given by
their lower-triangular blocks.  Each LMI belongs to a *family* named after the seed equation it
comes from (e.g. "(3.24) phi_ii < 0").  Every LMI is compiled once into coefficient data
F(x) = F0 + sum_k x_k F_k over the scalar variables it touches (``backends.Block``); a re-solve
after changing parameters only re-evaluates the parameter terms.

Strictness.  A strict LMI F < 0 is imposed as F <= -delta I with delta = margin * scale, where
``scale`` is the size of the problem's data: ``problem_scale(model)`` (the largest spectral
norm of the model's A_i, at least 1) when the theorem passes ``model=``, else what it passes
(default 1 for data normalized to O(1)).  Non-strict LMIs get delta = 0.

Solving (``solve(solver="auto")``).  Route, in order, until one gives a verified point
(``plan.py`` has the measurements):
  1. CVXOPT's cone solver with a structured KKT step (``backends.solve_cvxopt``; a run that its
     Schur complement's singularity ends near the optimum gives that optimum, ``NEAR_OPTIMAL``), with an
     *active set* over the LMIs marked ``lazy`` (the pair conditions of the double-sum
     relaxations): solve without them, add every lazy LMI the point violates (lambda_max above
     -0.9 delta), re-solve, until none is violated -- then the point satisfies every LMI, so it
     is optimal for the whole problem; anything odd (failure, unbounded subproblem, more than
     10 rounds) falls back to the whole problem;
  2. CVXOPT on the equilibrated data (variables and blocks scaled to unit size), whole problem;
  3. Clarabel (its own API, PSD triangle cones).
``solver="CVXOPT"`` runs 1-2, ``"CLARABEL"`` Clarabel then Clarabel on equilibrated data,
``"SCS"`` is SCS through its own API, ``"CVXPY_CLARABEL"`` / ``"CVXPY_SCS"`` go through cvxpy
(imported only then), ``"CVXOPT_GENERIC"`` is CVXOPT with its own KKT solver (benchmarks).
When no attempt verifies: a phase-1 problem (infeasibility certificate or a feasible point), then
for a minimization a bisection on the objective level (see ``solve``).  No solver's "infeasible" is
taken on trust: a claim (a solver status, a phase-1 dual) becomes a verdict only with a Farkas
certificate that passes the numpy check of ``certificate.py`` (scale-invariant: relative value,
backward error <= 1e-9); otherwise the chain goes on to the next attempt.  ``add_completion``: a
relaxation may supply a short cut that solves a reduced problem and completes its own variables
in closed form (Liu-Zhang slacks, ``relax.py``), accepted only when verified and optimal by a
lower bound.  Every attempt is listed in ``SolveInfo.attempts`` as (route, status, seconds);
``solve_options(solver=..., active_set=...)`` overrides the route for whole theorems (benchmarks).
BLAS runs single-threaded during a solve.  Large assembled LMIs (more than 4e6 coefficient
entries, e.g. the Liu-Zhang slack matrix) are stored sparse.

Verification.  After the solver returns, every LMI is evaluated in numpy at the solution and
its extreme eigenvalue compared with the margin: a strict LMI passes if
lambda_max(F) <= -delta/2 (so it holds strictly, with half its margin to spare), a non-strict one
if lambda_max(F) <= tol * min(scale, max(1, ||F_0|| + sum_k |x_k| ||F_k||)) (never more than tol
relative to the LMI's own terms when they exceed 1), both with lambda_max raised by the rounding
bound (K + 1) eps (||F_0|| + sum_k |x_k| ||F_k||) of the K-term sums (a point of size 1e21 cannot pass
by rounding).  A design is *verified* only if every LMI passes; the report
names the worst LMI and its margin.  LMIs added with ``report=False`` (e.g. the epigraph of an
objective) are solved and checked but left out of the report.

Outcomes.  A verified solution; ``InfeasibleDesign`` (the theorem, the LMI families that carry
the checked infeasibility certificate, weight = trace of its matrix, the status, and the
``certificate``); ``SolverFailure`` listing every attempt (``NotVerified``, a subclass, when the
solvers returned points that fail the numpy check), with the best certificate tried, not verified:
neither a verified point nor a verified certificate -- "not verifiable at this precision".
A point that verifies although its solver stopped short of
optimality is returned with status "inaccurate" (the certificate holds; the objective may not
be minimal) -- except in a feasibility problem (no objective), where any verified point is a
solution: it ends the chain with status "optimal".

Modules (the pipeline; no module imports one above it, ``tests/controllers/test_engine_structure.py``).
This file holds ``LMIProblem``'s building API and ``problem_scale``; every name below stays
importable from here.  Build: ``affine.py`` (expressions), ``assemble.py`` (``he``, ``assemble``,
sparse assembly); compile: ``compiled.py`` (coefficient data, ``conic.Block``); check: ``verify.py``
(``LMICheck``, ``VerificationReport``, ``verify``, the check's thresholds), ``certificate.py``
(Farkas certificates checked in numpy); solve: ``solve.py`` (the pipeline: route, completions,
chain, centring, fallback, outcome), ``plan.py`` (``Route`` and its plan of ``Attempt``; ``SOLVERS``),
``options.py`` (``SolveOptions``, ``solve_options``), ``backends/`` (the ``Backend`` registry, one
module per solver, ``SOLVER_DEFAULTS``), ``attempts.py`` (one back-end call, the active set),
``chain.py`` (the attempts of a plan until one verifies), ``phase1.py`` (phase 1, ``certify_claim``),
``search.py`` (bisection); outcomes: ``outcome.py`` (``Point``, ``Outcome``, ``Trace``, ``SolveInfo``,
``Solution``), ``errors.py`` (``LMIError`` and its subclasses).
"""
from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from tsfuzzy.models.validate import nonnegative, positive

from .affine import Affine, Parameter, Variable, as_affine, trace
from .assemble import assemble, he
from .backends import SOLVER_DEFAULTS
from .compiled import _LMI, _Compiled, blocks_of, compile_lmi, layout, objective_vector
from .errors import InfeasibleDesign, LMIError, NotVerified, SolverFailure
from .options import SolveOptions, default_options, solve_options
from .outcome import Solution, SolveInfo
from .plan import DEFAULT_SOLVER, SOLVERS
from .solve import solve as _solve
from .verify import LMICheck, VerificationReport, check, flat_point, set_point, thresholds

__all__ = [
    "LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified",
    "LMIProblem", "LMICheck", "VerificationReport", "SolveInfo", "Solution", "he", "assemble", "trace",
    "Affine", "Variable", "Parameter", "problem_scale", "solve_options", "SOLVERS", "SOLVER_DEFAULTS", "DEFAULT_SOLVER",
]


def problem_scale(model, *extra) -> float:
    """The data scale of a theorem's LMIs: max(1, max_i ||A_i||_2, ||M||_2 for M in extra).

    The LMIs are sums of terms like A_i Y + Y A_i' whose size grows with ||A_i|| for a
    normalized Lyapunov matrix, so the strictness margin delta = margin * scale is relative
    to that size (``extra``: further matrices of the same role, e.g. A_r of a reference model).
    """
    norms = [np.linalg.norm(np.asarray(a, dtype=float), 2) for a in np.asarray(model.A, dtype=float)]
    norms += [np.linalg.norm(np.atleast_2d(np.asarray(M, dtype=float)), 2) for M in extra if M is not None]
    return float(max([1.0] + norms))


class LMIProblem:
    """Collects variables and block LMIs of one theorem, then solves and verifies them.

    Parameters
    ----------
    theorem : name used in results and error messages, e.g. "Theorem 3.2".
    scale : size of the problem data; strictness margins are ``margin * scale``.  Default:
        ``problem_scale(model)`` if ``model`` is given, else 1.
    margin : relative strictness margin.
    tol : relative tolerance for non-strict LMIs in verification.
    model : the T-S model the LMIs are built from (only used for the default scale).
    """

    def __init__(self, theorem: str, scale: float | None = None, margin: float = 1e-6, tol: float = 1e-7,
                 model=None):
        if scale is None:
            scale = problem_scale(model) if model is not None else 1.0
        positive("scale", scale, "a positive number")
        nonnegative("margin", margin, "a non-negative number")
        self.theorem, self.scale, self.margin, self.tol = theorem, float(scale), float(margin), float(tol)
        self._vars: dict[str, Variable] = {}
        self._params: dict[str, Parameter] = {}
        self._lmis: list[_LMI] = []
        self._objective = None
        self._completions: list = []
        self._compiled: list[_Compiled] = []
        self._offsets: dict = {}
        self._nvar = 0
        self._solves = 0
        self._t0 = time.perf_counter()

    # ------------------------------------------------------------ variables
    def sym(self, name: str, n: int) -> Variable:
        """Symmetric n x n variable (n(n+1)/2 scalars)."""
        return self._add_var(Variable(name, (n, n), symmetric=True))

    def var(self, name: str, shape: tuple[int, int]) -> Variable:
        """Full matrix variable."""
        return self._add_var(Variable(name, tuple(shape)))

    def scalar(self, name: str) -> Variable:
        """Scalar variable (shape ()); use ``[[s]]`` or ``s * np.eye(k)`` inside blocks."""
        return self._add_var(Variable(name, ()))

    def parameter(self, name: str, value: float | None = None) -> Parameter:
        """A scalar parameter: enters the LMIs as ``p * (constant or variable)``; set
        ``p.value`` before each ``solve`` (the LMI data are built once and re-used)."""
        if name in self._params or name in self._vars:
            raise ValueError(f"{self.theorem}: name {name!r} defined twice")
        p = Parameter(name, value)
        self._params[name] = p
        return p

    def _add_var(self, v: Variable) -> Variable:
        if v.name() in self._vars or v.name() in self._params:
            raise ValueError(f"{self.theorem}: variable {v.name()!r} defined twice")
        self._vars[v.name()] = v
        return v

    # ----------------------------------------------------------------- LMIs
    def lmi(self, family: str, label: str, blocks, *, sense: str = "<", strict: bool | None = None,
            lazy: bool = False, report: bool = True, group: str | None = None, shadow: bool = False) -> Affine:
        """Add the symmetric block LMI given by its lower-triangular ``blocks``.

        ``blocks[i][j]`` for j <= i is a numpy array, an affine expression, a scalar, or None
        (zero).  ``sense`` is "<" / "<=" (negative (semi)definite) or ">" / ">=".
        A single matrix may be passed instead of a nested list.  ``lazy=True`` marks a
        candidate of the active set (imposed only once a solution violates it; the final
        point is checked against every LMI).  ``report=False``: a plain constraint (e.g. an
        objective's epigraph), solved and checked but not part of the theorem's report.
        ``group``/``shadow``: see ``add_completion``.
        """
        if sense not in ("<", "<=", ">", ">="):
            raise ValueError(f"sense must be one of <, <=, >, >=; got {sense!r}")
        strict = sense in ("<", ">") if strict is None else strict
        expr = assemble(blocks)
        if expr.ndim != 2 or expr.shape[0] != expr.shape[1]:
            raise ValueError(f"{family} [{label}]: an LMI needs a square matrix, got shape {expr.shape}")
        sign = 1.0 if sense.startswith("<") else -1.0
        delta = self.margin * self.scale if strict else 0.0
        self._lmis.append(_LMI(family, label, expr, sign, strict, delta, expr.shape[0], lazy, report, group, shadow))
        return expr

    def add_completion(self, group: str, complete, variables: Sequence[str]):
        """A short cut for the LMIs of ``group``: solve the problem with them replaced by the
        ``shadow`` LMIs of that group, then call ``complete()`` (the variables hold the reduced
        solution) which returns values for ``variables`` (the group's own variables, e.g. slack
        matrices).  The completed point is checked against every non-shadow LMI.  It is accepted
        as *optimal* only when its objective meets a lower bound: the first active-set round
        (the problem without the lazy shadow LMIs), which must be a relaxation of the group
        (the caller's responsibility: its non-lazy shadow LMIs must be implied by the group's
        LMIs).  Otherwise the whole problem is solved as usual."""
        self._completions.append((group, complete, tuple(variables)))

    def constraint_lmi(self, family: str, label: str, blocks, *, sense: str = ">=") -> Affine:
        """A plain (non-reported) LMI constraint, e.g. ``[[t, 1], [1, g]] >= 0``."""
        return self.lmi(family, label, blocks, sense=sense, report=False)

    def constraint(self, c):
        raise TypeError("LMIProblem.constraint(cvxpy constraint) is gone with the numpy engine: use "
                        "prob.constraint_lmi(family, label, blocks, sense=...) or prob.lmi(..., report=False)")

    def minimize(self, expr):
        """Linear objective (a scalar expression or number)."""
        e = as_affine(expr)
        if e.size != 1:
            raise ValueError(f"the objective must be a scalar, got shape {e.shape}")
        self._objective = e.reshape(())

    # ------------------------------------------------------ compile and check
    def _compile(self):
        """Coefficient data of every LMI (incremental: LMIs added since the last call)."""
        if len(self._offsets) != len(self._vars):
            self._offsets, self._nvar = layout(self._vars.values())
            self._compiled = []
        for L in self._lmis[len(self._compiled):]:
            self._compiled.append(compile_lmi(L.expr, L.sign, self._offsets, f"{L.family} [{L.label}]", self.theorem))

    def _blocks(self) -> list:
        """Every LMI as a ``conic.Block`` at the parameters' current values."""
        self._compile()
        return blocks_of(self._lmis, self._compiled)

    def _objective_vector(self):
        return objective_vector(self._objective, self._offsets, self._nvar, self.theorem)

    def verify(self) -> VerificationReport:
        """Evaluate every LMI at the current variable values and check it in numpy (LMIs added
        with ``report=False`` are checked too; a failing one is reported)."""
        if any(v.value is None for v in self._vars.values()):
            return VerificationReport(())
        self._compile()
        x = flat_point(self._vars.values(), self._offsets, self._nvar)
        return check(self._lmis, self._blocks(), x, self.tol, self.scale)

    def _thresholds(self, blocks) -> list[float]:
        """theta_b of the numpy check per block (``verify.thresholds``)."""
        return thresholds(self._lmis, blocks, self.tol, self.scale)

    def _current_x(self):
        return flat_point(self._vars.values(), self._offsets, self._nvar)

    def _set_values(self, x) -> dict:
        return set_point(self._vars, self._offsets, x)

    def _set_values_from(self, values: dict):
        for name, v in self._vars.items():
            v.value = values[name]

    # ---------------------------------------------------------------- solve
    def solve(self, solver: str = DEFAULT_SOLVER, *, verify: bool = True, raise_on_fail: bool = True,
              active_set: bool | None = None, fallback: bool = True, center: float | None = None,
              options: SolveOptions | None = None, **solver_opts) -> Solution:
        """Solve (route of the module docstring), check every LMI in numpy, and return values,
        solver info (with every attempt) and the report.

        ``solver``: a route of ``plan.ROUTES`` ("auto", "IPM", "CVXOPT", "CLARABEL", "SCS",
        "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC"; case-insensitive); ``solver_opts`` go to
        every back-end call over its defaults.  ``options`` (``options.SolveOptions``): overrides
        of these arguments, passed down the pipeline explicitly; default: those of an enclosing
        ``solve_options`` (none outside one).
        ``active_set``: None (default) = on for the IPM and CVXOPT routes when lazy LMIs exist.
        ``fallback`` (default True): when no attempt gives a verified point, (1) a phase-1
        problem min t s.t. F_b(x) <= (t - delta_b) I: its dual is checked as an infeasibility
        certificate (``InfeasibleDesign`` only if it passes ``certificate.certify``), a point with
        t* <= delta/2 as a feasible point (``verify``); a CVXOPT run stopped by a singular Schur
        complement has its iterate's dual checked before the regularized rerun; (2) with an
        objective, the minimum is then bracketed by bisection on the level L of c'x <= L over
        feasibility problems (status "bisection": verified, within ``level_rel_tol`` = 1e-3 of the
        best level the solvers could certify; the bracket is [J_est - 1e-3 |J_est|, phase 1's
        level], J_est the first attempt's own unverified objective, and its first probe
        J_est + 1e-3 |J_est|, which mostly ends it in two more probes).
        ``center`` (e.g. 1e-5): after the optimum J*, return instead a central point of
        {LMIs, c'x <= J* + center |J*|} (a feasibility solve: the interior-point method ends
        near that set's analytic centre).  For objectives that are flat in most variables (the
        guaranteed-cost bound barely depends on the gains) the exact optimum sits on a face
        with fragile gains; the central point certifies a bound within ``center`` of J*.
        ``raise_on_fail=False`` returns a Solution whatever the outcome (status "infeasible",
        "unbounded", "solver_error", or "not_verified"), for searches that probe many levels.
        """
        return _solve(self, solver, verify=verify, raise_on_fail=raise_on_fail, active_set=active_set,
                      fallback=fallback, center=center,
                      options=default_options() if options is None else options, **solver_opts)

    @property
    def n_lmis(self) -> int:
        return len(self._lmis)

    @property
    def n_scalar_variables(self) -> int:
        return sum(v.nfree for v in self._vars.values())
