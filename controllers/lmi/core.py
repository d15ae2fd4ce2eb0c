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

Solving (``solve(solver="auto")``).  Route, in order, until one gives a verified point:
  1. CVXOPT's cone solver with a structured KKT step (``backends.solve_cvxopt``), with an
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
for a minimization a bisection on the objective level (see ``solve``).  ``add_completion``: a
relaxation may supply a short cut that solves a reduced problem and completes its own variables
in closed form (Liu-Zhang slacks, ``relax.py``), accepted only when verified and optimal by a
lower bound.  Every attempt is listed in ``SolveInfo.attempts`` as (route, status, seconds);
``solve_options(solver=..., active_set=...)`` overrides the route for whole theorems (benchmarks).
BLAS runs single-threaded during a solve.  Large assembled LMIs (more than 4e6 coefficient
entries, e.g. the Liu-Zhang slack matrix) are stored sparse.

Verification.  After the solver returns, every LMI is evaluated in numpy at the solution and
its extreme eigenvalue compared with the margin: a strict LMI passes if
lambda_max(F) <= -delta/2 (so it holds strictly, with half its margin to spare), a non-strict one
if lambda_max(F) <= tol * scale.  A design is *verified* only if every LMI passes; the report
names the worst LMI and its margin.  LMIs added with ``report=False`` (e.g. the epigraph of an
objective) are solved and checked but left out of the report.

Outcomes.  A verified solution; ``InfeasibleDesign`` (the theorem, the LMI families that carry
the solver's infeasibility certificate, weight = trace of the dual matrix, and the status);
``SolverFailure`` listing every attempt (``NotVerified``, a subclass, when the solvers returned
points that fail the numpy check).  A point that verifies although its solver stopped short of
optimality is returned with status "inaccurate" (the certificate holds; the objective may not
be minimal).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .affine import Affine, Parameter, Variable, as_affine, trace
from .backends import Block, ConicResult

__all__ = [
    "LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified",
    "LMIProblem", "LMICheck", "VerificationReport", "SolveInfo", "Solution", "he", "assemble", "trace",
    "Affine", "Variable", "Parameter", "problem_scale", "solve_options", "SOLVERS", "SOLVER_DEFAULTS", "DEFAULT_SOLVER",
]

DEFAULT_SOLVER = "auto"

#: Solver names accepted by ``LMIProblem.solve`` (case-insensitive).
SOLVERS = ("AUTO", "CVXOPT", "CLARABEL", "SCS", "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC")

#: Per-solver default options (a caller's explicit options win).  SCS is a first-order method:
#: tight tolerances are needed for the margins of strict LMIs to survive the numpy check.
SOLVER_DEFAULTS: dict[str, dict] = {
    "CVXOPT": {"refinement": 2},
    "CLARABEL": {},
    "CVXPY_CLARABEL": {},
    "CVXOPT_GENERIC": {},
    "SCS": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 200_000, "time_limit_secs": 300.0},
}


_OPTIONS: dict = {"active_set": None, "solver": None, "center": "param"}


class solve_options:
    """Context manager overriding, for every ``LMIProblem.solve`` inside it, the route (``solver``)
    and the active-set switch (``active_set``) -- for benchmarks and cross-checks that call whole
    theorems:  ``with solve_options(solver="CVXOPT", active_set=False): design = theorem(...)``."""

    _KEEP = object()

    def __init__(self, solver: str | None = None, active_set: bool | None = None, center=_KEEP):
        self.new = {"solver": solver, "active_set": active_set}
        self.center = center

    def __enter__(self):
        self.old = dict(_OPTIONS)
        _OPTIONS.update({k: v for k, v in self.new.items() if v is not None})
        if self.center is not solve_options._KEEP:
            _OPTIONS["center"] = self.center
        return self

    def __exit__(self, *exc):
        _OPTIONS.clear()
        _OPTIONS.update(self.old)
        return False


def problem_scale(model, *extra) -> float:
    """The data scale of a theorem's LMIs: max(1, max_i ||A_i||_2, ||M||_2 for M in extra).

    The LMIs are sums of terms like A_i Y + Y A_i' whose size grows with ||A_i|| for a
    normalized Lyapunov matrix, so the strictness margin delta = margin * scale is relative
    to that size (``extra``: further matrices of the same role, e.g. A_r of a reference model).
    """
    norms = [np.linalg.norm(np.asarray(a, dtype=float), 2) for a in np.asarray(model.A, dtype=float)]
    norms += [np.linalg.norm(np.atleast_2d(np.asarray(M, dtype=float)), 2) for M in extra if M is not None]
    return float(max([1.0] + norms))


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


@dataclass(frozen=True)
class LMICheck:
    """Result of checking one LMI at the solution (sense normalized to "F <= 0")."""

    family: str
    label: str
    size: int
    strict: bool
    delta: float
    lambda_max: float
    threshold: float
    passed: bool

    @property
    def margin(self) -> float:
        """-lambda_max: how far inside the cone the LMI is (>= delta/2 for a strict pass)."""
        return -self.lambda_max

    def to_dict(self) -> dict:
        return {"family": self.family, "label": self.label, "size": self.size, "strict": self.strict,
                "delta": self.delta, "lambda_max": self.lambda_max, "threshold": self.threshold,
                "passed": self.passed}


@dataclass(frozen=True)
class VerificationReport:
    checks: tuple[LMICheck, ...]

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def worst(self) -> LMICheck:
        """The LMI closest to (or furthest past) its threshold, relative to its margin."""
        def slack(c: LMICheck) -> float:
            return (c.threshold - c.lambda_max) / max(c.delta, 1e-300) if c.strict else c.threshold - c.lambda_max
        failing = [c for c in self.checks if not c.passed]
        pool = failing or list(self.checks)
        return min(pool, key=slack)

    @property
    def worst_margin(self) -> float:
        """Smallest -lambda_max over the strict LMIs."""
        strict = [c.margin for c in self.checks if c.strict]
        return min(strict) if strict else float("nan")

    def summary(self) -> str:
        w = self.worst
        state = "verified" if self.passed else "NOT verified"
        return (f"{state}: {len(self.checks)} LMIs, worst {w.family} [{w.label}] "
                f"lambda_max = {w.lambda_max:.3e} (threshold {w.threshold:.3e})")

    def to_dict(self) -> dict:
        w = self.worst
        return {"passed": self.passed, "n_lmis": len(self.checks), "worst_margin": self.worst_margin,
                "worst": w.to_dict(), "checks": [c.to_dict() for c in self.checks]}

    @classmethod
    def from_dict(cls, d) -> "VerificationReport":
        return cls(tuple(LMICheck(**c) for c in d["checks"]))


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


@dataclass
class _LMI:
    family: str
    label: str
    expr: Affine
    sign: float        # +1 for "F <= 0" constraints, -1 for "F >= 0"
    strict: bool
    delta: float
    size: int
    lazy: bool = False
    report: bool = True
    group: str | None = None     # LMIs a completion can stand in for
    shadow: bool = False         # only in the completion's reduced problem


@dataclass
class _Compiled:
    idx: np.ndarray
    F: np.ndarray
    F0: np.ndarray
    pterms: list       # [(Parameter, F_p (K, s, s), F0_p (s, s))]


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
        if not (np.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a positive number, got {scale!r}")
        if not (np.isfinite(margin) and margin >= 0):
            raise ValueError(f"margin must be a non-negative number, got {margin!r}")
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

    @property
    def n_lmis(self) -> int:
        return len(self._lmis)

    @property
    def n_scalar_variables(self) -> int:
        return sum(v.nfree for v in self._vars.values())

    # ------------------------------------------------------------- compile
    def _compile(self):
        """Coefficient data of every LMI (incremental: LMIs added since the last call)."""
        if len(self._offsets) != len(self._vars):
            off = 0
            self._offsets = {}
            for v in self._vars.values():
                self._offsets[v] = off
                off += v.nfree
            self._nvar = off
            self._compiled = []
        for L in self._lmis[len(self._compiled):]:
            self._compiled.append(self._compile_one(L.expr, L.sign, f"{L.family} [{L.label}]"))

    def _compile_one(self, expr: Affine, sign: float, where: str) -> _Compiled:
        s = expr.shape[0] if expr.shape else 1
        if isinstance(expr, _SparseAffine):
            return self._compile_sparse(expr, sign, where)
        varkeys = []
        for (p, v) in expr.terms:
            if v is not None and v not in varkeys:
                if v not in self._offsets:
                    raise ValueError(f"{self.theorem}: {where} uses variable {v.name()!r} of another problem")
                varkeys.append(v)
        varkeys.sort(key=lambda v: self._offsets[v])
        pos, idx, k = {}, [], 0
        for v in varkeys:
            pos[v] = k
            idx.append(np.arange(self._offsets[v], self._offsets[v] + v.nfree))
            k += v.nfree
        idx = np.concatenate(idx) if idx else np.zeros(0, dtype=int)
        F = np.zeros((k, s, s))
        F0 = np.zeros((s, s))
        pt: dict = {}
        for (p, v), C in expr.terms.items():
            C = sign * np.asarray(C, dtype=float).reshape(C.shape[0], s, s)
            if p is None:
                if v is None:
                    F0 += C[0]
                else:
                    F[pos[v]:pos[v] + v.nfree] += C
            else:
                Fp, F0p = pt.setdefault(p, [np.zeros((k, s, s)), np.zeros((s, s))])
                if v is None:
                    F0p += C[0]
                else:
                    Fp[pos[v]:pos[v] + v.nfree] += C
        arrays = [F, F0[None]] + [a for Fp, F0p in pt.values() for a in (Fp, F0p[None])]
        for A in arrays:
            asym = np.abs(A - np.swapaxes(A, 1, 2)).max() if A.size else 0.0
            if asym > 1e-9 * max(1.0, np.abs(A).max()):
                raise ValueError(f"{self.theorem}: {where} is not symmetric (asymmetry {asym:.3g})")
        sym = lambda A: 0.5 * (A + np.swapaxes(A, -1, -2))
        return _Compiled(idx, sym(F), sym(F0), [(p, sym(Fp), sym(F0p)) for p, (Fp, F0p) in pt.items()])

    def _compile_sparse(self, expr, sign, where) -> _Compiled:
        import scipy.sparse as sp

        s = expr.shape[0]
        varkeys = sorted({v for (_, v) in expr.terms if v is not None}, key=lambda v: self._offsets[v])
        if any(p is not None for (p, _) in expr.terms):
            raise ValueError(f"{self.theorem}: {where}: parameters are not supported in large LMIs")
        for v in varkeys:
            if v not in self._offsets:
                raise ValueError(f"{self.theorem}: {where} uses variable {v.name()!r} of another problem")
        mats = [sign * expr.terms[(None, v)] for v in varkeys]
        idx = np.concatenate([np.arange(self._offsets[v], self._offsets[v] + v.nfree) for v in varkeys]) \
            if varkeys else np.zeros(0, dtype=int)
        F = sp.vstack(mats).tocsr() if mats else sp.csr_matrix((0, s * s))
        F0 = sign * np.asarray(expr.terms[(None, None)].toarray()).reshape(s, s) if (None, None) in expr.terms \
            else np.zeros((s, s))
        return _Compiled(idx, F, 0.5 * (F0 + F0.T), [])

    def _blocks(self) -> list[Block]:
        self._compile()
        out = []
        for L, C in zip(self._lmis, self._compiled):
            F, F0 = C.F, C.F0
            if C.pterms:
                F, F0 = F.copy(), F0.copy()
                for p, Fp, F0p in C.pterms:
                    F += p._get() * Fp
                    F0 += p._get() * F0p
            out.append(Block(C.idx, F, F0, L.delta))      # F may be sparse (large LMIs)
        return out

    def _objective_vector(self):
        c = np.zeros(self._nvar)
        c0 = 0.0
        if self._objective is None:
            return c, c0
        for (p, v), C in self._objective.terms.items():
            w = 1.0 if p is None else p._get()
            if v is None:
                c0 += w * float(C[0])
            else:
                if v not in self._offsets:
                    raise ValueError(f"{self.theorem}: the objective uses variable {v.name()!r} of another problem")
                o = self._offsets[v]
                c[o:o + v.nfree] += w * np.asarray(C, dtype=float).reshape(-1)
        return c, c0

    # ---------------------------------------------------------------- solve
    def solve(self, solver: str = DEFAULT_SOLVER, *, verify: bool = True, raise_on_fail: bool = True,
              active_set: bool | None = None, fallback: bool = True, center: float | None = None,
              **solver_opts) -> Solution:
        """Solve (route of the module docstring), check every LMI in numpy, and return values,
        solver info (with every attempt) and the report.

        ``active_set``: None (default) = on for the CVXOPT routes when lazy LMIs exist.
        ``fallback`` (default True): when no attempt gives a verified point, (1) a phase-1
        problem min t s.t. F_b(x) <= (t - delta_b) I decides: t* > 0 is an infeasibility
        certificate (``InfeasibleDesign``), a point with t* <= delta/2 is a verified feasible
        point; (2) with an objective, the minimum is then bracketed by bisection on the level
        L of c'x <= L over feasibility problems (status "bisection": verified, within
        ``level_rel_tol`` = 1e-3 of the best level the solvers could certify).
        ``center`` (e.g. 1e-5): after the optimum J*, return instead a central point of
        {LMIs, c'x <= J* + center |J*|} (a feasibility solve: the interior-point method ends
        near that set's analytic centre).  For objectives that are flat in most variables (the
        guaranteed-cost bound barely depends on the gains) the exact optimum sits on a face
        with fragile gains; the central point certifies a bound within ``center`` of J*.
        ``raise_on_fail=False`` returns a Solution whatever the outcome (status "infeasible",
        "unbounded", "solver_error", or "not_verified"), for searches that probe many levels.
        """
        solver = _OPTIONS["solver"] or solver
        if active_set is None:
            active_set = _OPTIONS["active_set"]
        key = solver.upper()
        if key not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}; choose one of {[s.lower() if s == 'AUTO' else s for s in SOLVERS]}")
        t_start = time.perf_counter()
        blocks = self._blocks()
        c, c0 = self._objective_vector()
        setup = (t_start - self._t0 if self._solves == 0 else 0.0) + (time.perf_counter() - t_start)
        self._solves += 1
        lazy = np.array([L.lazy for L in self._lmis], dtype=bool)
        use_active = lazy.any() and (active_set is True or (active_set is None and key in ("AUTO", "CVXOPT")))
        plan = _PLANS[key]
        st = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": setup}
        if self._completions and verify and key in ("AUTO", "CVXOPT", "CLARABEL") and active_set is not False:
            done = self._try_completions(plan, blocks, c, c0, lazy, solver_opts, st)
            if done is not None:
                return done
        blocks = [None if L.shadow else b for L, b in zip(self._lmis, blocks)]
        out = self._chain(plan, blocks, c, lazy if use_active else None, verify, solver_opts, st)
        if _OPTIONS["center"] != "param":
            center = _OPTIONS["center"]
        if center and out["final"] is not None and out["final"][0] == "optimal" and np.any(c):
            self._center(plan, blocks, c, out, solver_opts, st, float(center),
                         lazy if use_active else None)
        if out["final"] is None and out["infeasible"] is None and out["unbounded"] is None and fallback \
                and verify and key not in ("SCS", "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC"):
            self._fallback(plan, blocks, c, c0, solver_opts, st, out)
        return self._finish(out, st, c, c0, raise_on_fail)

    def _try_completions(self, plan, blocks, c, c0, lazy, solver_opts, st):
        groups = {g for g, _, _ in self._completions}
        sub = [b if (L.group is None or L.shadow) and (L.group in groups or L.group is None) else None
               for L, b in zip(self._lmis, blocks)]
        route, backend, opts = plan[0]
        opts = {**_defaults(backend), **opts, **solver_opts}
        equil = opts.pop("equilibrate", False)
        t1 = time.perf_counter()
        res, note = self._run(backend, opts, sub, c, lazy)
        dt = time.perf_counter() - t1
        st["solve_time"] += res.solve_time or dt
        st["iters"] += int(res.iterations or 0)
        label = f"{route} (completion of {', '.join(sorted(groups))}; {note})"
        if res.status != "optimal":
            st["attempts"].append((label, f"{res.status}; whole problem next", round(dt, 4)))
            return None
        self._set_values(res.x)
        for _, complete, names in self._completions:
            vals = complete()
            for nm in names:
                self._vars[nm].value = vals[nm]
        report = self.verify()
        obj = float(c @ res.x)           # the group's variables do not enter the objective
        lb = res.extra.get("lower_bound")
        gap_ok = lb is not None and obj - lb <= 1e-6 * max(1.0, abs(obj))
        if not (report.passed and gap_ok and not np.any(c[self._group_var_index()])):
            why = "not verified" if not report.passed else f"objective {obj:.7g} above the lower bound {lb}"
            st["attempts"].append((label, f"{why}; whole problem next", round(dt, 4)))
            return None
        st["attempts"].append((label, f"optimal, verified (lower bound {lb:.7g})", round(dt, 4)))
        values = {k: np.array(v.value, dtype=float) for k, v in self._vars.items()}
        return self._finish({"final": ("optimal", values, report, self._current_x(), route)}, st, c, c0, True)

    def _group_var_index(self):
        idx = []
        for _, _, names in self._completions:
            for nm in names:
                v = self._vars[nm]
                idx.extend(range(self._offsets[v], self._offsets[v] + v.nfree))
        return np.array(idx, dtype=int)

    def _current_x(self):
        x = np.zeros(self._nvar)
        for v in self._vars.values():
            o = self._offsets[v]
            x[o:o + v.nfree] = v._flat_value()
        return x

    def _chain(self, plan, blocks, c, lazy, verify, solver_opts, st, extra_ok=None, start=()):
        """Run the attempts of ``plan`` until one gives a verified optimal point."""
        out = {"final": None, "infeasible": None, "unbounded": None, "unverified": None, "fallback": None,
               "estimate": None}
        for n_try, (route, backend, opts) in enumerate(plan):
            opts = {**_defaults(backend), **opts, **solver_opts}
            t1 = time.perf_counter()
            res, note = self._run(backend, opts, blocks, c, lazy if n_try == 0 else None, start)
            dt = time.perf_counter() - t1
            st["last_active"] = res.extra.get("active", ())
            st["solve_time"] += res.solve_time if res.solve_time else dt
            st["setup"] += float(res.extra.get("setup", 0.0))
            st["iters"] += int(res.iterations or 0)
            label = route + (f" ({note})" if note else "")
            if res.status == "infeasible":
                st["attempts"].append((label, "infeasible", round(dt, 4)))
                out["infeasible"] = res
                return out
            if res.status == "unbounded":
                st["attempts"].append((label, "unbounded", round(dt, 4)))
                out["unbounded"] = res
                return out
            if res.x is None:
                st["attempts"].append((label, f"failed: {res.raw_status}", round(dt, 4)))
                continue
            if out["estimate"] is None:
                out["estimate"] = float(c @ res.x)
            values = self._set_values(res.x)
            report = self.verify() if verify else VerificationReport(())
            ok = (not verify or report.passed) and (extra_ok is None or extra_ok(res.x))
            if ok:
                if res.status == "optimal":
                    st["attempts"].append((label, "optimal, verified" if verify else "optimal", round(dt, 4)))
                    out["final"] = ("optimal", values, report, res.x, label)
                    return out
                st["attempts"].append((label, f"{res.raw_status}, verified", round(dt, 4)))
                obj = float(c @ res.x)
                if out["fallback"] is None or obj < out["fallback"][0]:
                    out["fallback"] = (obj, values, report, res.x, label)
                continue
            st["attempts"].append((label, f"{res.raw_status or res.status}, NOT verified", round(dt, 4)))
            if out["unverified"] is None or _violation(report) < _violation(out["unverified"][0]):
                out["unverified"] = (report, values, res.x)
        if out["fallback"] is not None:
            obj, values, report, x, label = out["fallback"]
            self._set_values_from(values)
            out["final"] = ("inaccurate", values, report, x, label)
        return out

    def _center(self, plan, blocks, c, out, solver_opts, st, rel, lazy=None):
        """Replace the optimal point by a central point of {LMIs, c'x <= J* + rel |J*|}: a
        feasibility solve from the interior-point method's start lands near that set's
        analytic centre, away from the optimal face (larger margins, same bound within rel)."""
        x = out["final"][3]
        J = float(c @ x)
        level = J + rel * max(abs(J), 1e-12)
        cnz = np.flatnonzero(c)
        lb = Block(cnz, c[cnz][:, None, None], np.array([[-level]]), 0.0)
        sub = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": 0.0}
        lz = None if lazy is None else np.append(lazy, False)
        # a feasibility problem: any verified point will do, so the duality gap needs no accuracy
        copts = {**solver_opts, **({"abstol": 1e-3, "reltol": 1e-3} if plan[0][1] == "CVXOPT" else {})}
        o = self._chain(plan[:1], blocks + [lb], np.zeros(c.size), lz, True, copts, sub,
                        extra_ok=lambda y: float(c @ y) <= level + 1e-9 * max(1.0, abs(level)),
                        start=st.get("last_active", ()))
        st["solve_time"] += sub["solve_time"]
        st["iters"] += sub["iters"]
        if o["final"] is not None:
            st["attempts"].append((f"centring within {rel:g} of the optimum", "verified",
                                   sub["attempts"][-1][2] if sub["attempts"] else 0.0))
            out["final"] = ("optimal",) + tuple(o["final"][1:4]) + (out["final"][4],)
        else:
            self._set_values_from(out["final"][1])

    def _fallback(self, plan, blocks, c, c0, solver_opts, st, out):
        """Phase 1 (infeasibility certificate or a feasible point), then bisection on the
        objective level (see ``solve``)."""
        n = self._nvar
        # ---- phase 1: min t  s.t.  F_b(x) - t I <= -delta_b I,  t >= -1
        pb = [None if b is None else Block(np.append(b.idx, n), np.concatenate([b.F, -np.eye(b.size)[None]]),
                                           b.F0, b.delta) for b in blocks]
        pb.append(Block(np.array([n]), -np.ones((1, 1, 1)), -np.ones((1, 1)), 0.0))
        cp1 = np.zeros(n + 1)
        cp1[n] = 1.0
        p1 = None
        for route, backend, opts in plan:
            opts = {**_defaults(backend), **opts, **solver_opts}
            equil = opts.pop("equilibrate", False)
            t1 = time.perf_counter()
            res = self._call(backend, opts, pb, cp1, equil)
            dt = time.perf_counter() - t1
            st["solve_time"] += res.solve_time or dt
            st["iters"] += int(res.iterations or 0)
            tval = None if res.x is None else float(res.x[n])
            st["attempts"].append((f"phase 1 via {route}", f"{res.status}" + ("" if tval is None else f", t* = {tval:.3g}"),
                                   round(dt, 4)))
            if res.status == "optimal":
                p1 = res
                break
        if p1 is None:
            return
        tval = float(p1.x[n])
        delta_min = min([b.delta for b in blocks if b is not None and b.delta > 0] or [self.margin * self.scale])
        if tval > 0.5 * delta_min and p1.duals is not None:
            # the dual of phase 1 is a certificate: no x satisfies the LMIs with their margins
            cert = ConicResult("infeasible", None, duals=p1.duals[:len(blocks)],
                               raw_status=f"phase-1 optimum t* = {tval:.3g} > 0")
            out["infeasible"] = cert
            return
        x1 = p1.x[:n]
        values = self._set_values(x1)
        report = self.verify()
        if not report.passed:
            return
        best = ("feasible (phase 1)", values, report, x1, "phase 1")
        if not np.any(c):
            out["final"] = best
            return
        # ---- bisection on the objective level over feasibility problems
        from .search import bisect_min

        cnz = np.flatnonzero(c)
        zero = np.zeros(n)
        known_level = float(c @ x1)
        est = out["estimate"] if out["estimate"] is not None else known_level
        lo = min(est, known_level) - 1e-3 * max(abs(known_level), 1e-12)
        fplan = [p for p in plan if "equilibrated" not in p[0]] or plan

        def probe(level):
            lb = Block(cnz, c[cnz][:, None, None], np.array([[-level]]), 0.0)      # c'x - level <= 0
            sub = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": 0.0}
            o = self._chain(fplan, blocks + [lb], zero, None, True, solver_opts, sub,
                            extra_ok=lambda x: float(c @ x) <= level + 1e-9 * max(1.0, abs(level)))
            st["solve_time"] += sub["solve_time"]
            st["iters"] += sub["iters"]
            if o["final"] is not None:
                return True, o["final"], f"level {level:.6g}: verified"
            what = "infeasible" if o["infeasible"] is not None else "not certified"
            return False, None, f"level {level:.6g}: {what}"

        t1 = time.perf_counter()
        res = bisect_min(probe, lo, known_level, rel_tol=1e-3, known=(known_level, ("known",) + tuple(best[1:])))
        f = res.solution
        st["attempts"].append((f"bisection on the objective level, {len(res.probes)} probes",
                               f"best verified level {res.value:.6g}, not certified at {res.bracket[1]:.6g}",
                               round(time.perf_counter() - t1, 4)))
        self._set_values_from(f[1])
        out["final"] = ("bisection",) + tuple(f[1:4]) + ("level bisection",)
        out["level_bracket"] = res.bracket

    def _finish(self, out, st, c, c0, raise_on_fail) -> Solution:
        attempts = tuple(st["attempts"])
        tried = "; ".join(f"{a[0]}: {a[1]} ({a[2]:.2f} s)" for a in attempts)
        t2 = time.perf_counter()
        if out["final"] is not None:
            status, values, report, x, label = out["final"]
            for k, v in self._vars.items():
                v.value = values[k]
            info = SolveInfo(_route_solver(label), status, st["iters"], st["setup"], st["solve_time"],
                             time.perf_counter() - t2, float(c @ x + c0), attempts)
            return Solution(values, info, report)
        last = attempts[-1][0] if attempts else "none"
        if out["infeasible"] is not None:
            res = out["infeasible"]
            info = SolveInfo(_route_solver(last), "infeasible", st["iters"], st["setup"], st["solve_time"], 0.0,
                             None, attempts)
            weights = []
            for L, Z in zip(self._lmis, res.duals or []):
                w = float(np.trace(Z)) if Z is not None else 0.0
                weights.append((f"{L.family} [{L.label}]", abs(w)))
            total = sum(w for _, w in weights) or 1.0
            weights = sorted(((f, w / total) for f, w in weights if w > 0), key=lambda t: -t[1])
            for v in self._vars.values():
                v.value = None
            if raise_on_fail:
                raise InfeasibleDesign(self.theorem, f"infeasible ({res.raw_status})", _group(weights))
            return Solution({k: None for k in self._vars}, info, VerificationReport(()))
        status = "unbounded" if out["unbounded"] is not None else \
            "not_verified" if out["unverified"] is not None else "solver_error"
        info = SolveInfo(_route_solver(last), status, st["iters"], st["setup"], st["solve_time"], 0.0, None, attempts)
        if status == "not_verified":
            report, values, _ = out["unverified"]
            self._set_values_from(values)
            if raise_on_fail:
                raise NotVerified(self.theorem, report, tried)
            return Solution(values, info, report)
        for v in self._vars.values():
            v.value = None
        if raise_on_fail:
            raise SolverFailure(self.theorem, status, f"tried {tried}")
        return Solution({k: None for k in self._vars}, info, VerificationReport(()))

    # ------------------------------------------------------------- helpers
    def _set_values(self, x: np.ndarray) -> dict:
        vals = {}
        for name, v in self._vars.items():
            o = self._offsets[v]
            v.value = v._from_flat(x[o:o + v.nfree])
            vals[name] = np.array(v.value, dtype=float)
        return vals

    def _set_values_from(self, values: dict):
        for name, v in self._vars.items():
            v.value = values[name]

    def _run(self, backend: str, opts: dict, blocks: list[Block], c: np.ndarray, lazy, start=()):
        """One attempt: optional equilibration, the active set, the back end."""
        opts = dict(opts)
        equil = opts.pop("equilibrate", False)
        if lazy is None or not lazy.any():
            return self._call(backend, opts, blocks, c, equil), ""
        first = None
        start = set(start)
        active = [i for i in range(len(blocks)) if blocks[i] is not None and (not lazy[i] or i in start)]
        pending = [i for i in range(len(blocks)) if blocks[i] is not None and lazy[i] and i not in start]
        total, iters = 0.0, 0
        for rnd in range(1, 11):
            res = self._call(backend, opts, [blocks[i] for i in active], c, equil)
            if rnd == 1 and res.status == "optimal":
                first = float(c @ res.x)     # the problem without the lazy LMIs: a lower bound
            total += res.solve_time
            iters += int(res.iterations or 0)
            if res.status == "infeasible":     # a subset is infeasible: so is the whole problem
                duals = [None] * len(blocks)
                for i, Z in zip(active, res.duals):
                    duals[i] = Z
                res.duals, res.solve_time, res.iterations = duals, total, iters
                return res, f"active set, round {rnd}, {len(active)}/{len(blocks)} LMIs"
            if res.status != "optimal":
                break
            viol = []
            for i in pending:
                b = blocks[i]
                lam = np.linalg.eigvalsh(b.value(res.x))[-1]
                thr = -0.9 * b.delta if b.delta > 0 else 0.1 * self.tol * self.scale
                if lam > thr:
                    viol.append(i)
            if not viol:
                res.solve_time, res.iterations = total, iters
                res.extra["lower_bound"] = first if not start else None
                res.extra["active"] = list(active)
                return res, f"active set, {rnd} rounds, {len(active)}/{len(blocks)} LMIs"
            active += viol
            pending = [i for i in pending if i not in set(viol)]
        res = self._call(backend, opts, blocks, c, equil)
        res.solve_time += total
        res.iterations = int(res.iterations or 0) + iters
        return res, "active set abandoned, whole problem"

    def _call(self, backend: str, opts: dict, blocks: list[Block], c: np.ndarray, equil: bool) -> ConicResult:
        """Drop constant LMIs (checked here) and unused variables, equilibrate, call the back end."""
        from . import backends as be

        n = c.size
        keep, const_bad = [], []
        for i, b in enumerate(blocks):
            if b is None:
                continue
            if not b.has_variables():
                lam = np.linalg.eigvalsh(b.F0)[-1]
                if lam > -0.5 * b.delta + (0 if b.delta > 0 else self.tol * self.scale):
                    const_bad.append(i)
            else:
                keep.append(i)
        if const_bad:
            duals = [None] * len(blocks)
            for i in const_bad:
                duals[i] = np.eye(blocks[i].size)
            return ConicResult("infeasible", None, duals=duals, raw_status="constant LMI violated")
        used = np.zeros(n, dtype=bool)
        for i in keep:
            used[blocks[i].idx] = True
        if np.any(c[~used] != 0):
            return ConicResult("unbounded", None, raw_status="objective variable in no LMI")
        if not keep:
            return ConicResult("optimal", np.zeros(n), iterations=0, raw_status="no LMI", objective=0.0)
        cmap = -np.ones(n, dtype=int)
        cmap[used] = np.arange(int(used.sum()))
        sub = [Block(cmap[blocks[i].idx], blocks[i].raw_F, blocks[i].F0, blocks[i].delta) for i in keep]
        cc = c[used]
        colscale = None
        rowscale = None
        if equil:
            sq = np.zeros(cc.size)
            for b in sub:
                sq[b.idx] += np.einsum("kij,kij->k", b.F, b.F)
            colscale = 1.0 / np.sqrt(np.maximum(sq, 1e-300))
            rowscale = []
            sub2 = []
            for b in sub:
                Fs = b.F * colscale[b.idx][:, None, None]
                r = 1.0 / max(np.sqrt(np.einsum("kij,kij->k", Fs, Fs).max()), np.linalg.norm(b.F0), b.delta, 1e-300)
                rowscale.append(r)
                sub2.append(Block(b.idx, Fs * r, b.F0 * r, b.delta * r))
            sub = sub2
            cc = cc * colscale
            cn = np.abs(cc).max()
            if cn > 0:
                cc = cc / cn
        name, _, variant = backend.partition(":")
        if name == "CVXOPT":
            res = be.solve_cvxopt(sub, cc, structured=variant != "generic", **opts)
        elif name == "CLARABEL":
            res = be.solve_clarabel(sub, cc, **opts)
        elif name == "SCS":
            res = be.solve_scs(sub, cc, **opts)
        elif name == "CVXPY":
            res = be.solve_cvxpy(sub, cc, solver=variant, **opts)
        else:       # pragma: no cover - the plans only name the above
            raise ValueError(f"unknown back end {backend!r}")
        if res.x is not None:
            y = res.x * colscale if colscale is not None else res.x
            x = np.zeros(n)
            x[used] = y
            res.x = x
        if res.duals is not None:
            duals = [None] * len(blocks)
            for j, (i, Z) in enumerate(zip(keep, res.duals)):
                duals[i] = Z * (rowscale[j] if rowscale is not None else 1.0)
            res.duals = duals
        return res

    def verify(self) -> VerificationReport:
        """Evaluate every LMI at the current variable values and check it in numpy (LMIs added
        with ``report=False`` are checked too; a failing one is reported)."""
        if any(v.value is None for v in self._vars.values()):
            return VerificationReport(())
        self._compile()
        x = np.zeros(self._nvar)
        for v in self._vars.values():
            o = self._offsets[v]
            x[o:o + v.nfree] = v._flat_value()
        checks = []
        for L, b in zip(self._lmis, self._blocks()):
            if L.shadow:
                continue
            F = b.value(x)
            lam = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
            thr = -0.5 * L.delta if L.strict else self.tol * self.scale
            ok = lam <= thr
            if L.report or not ok:
                checks.append(LMICheck(L.family, L.label, L.size, L.strict, L.delta, lam, thr, ok))
        return VerificationReport(tuple(checks))


#: Attempt plans: (route label, back end, options).  Documented in the module docstring.
_PLANS = {
    "AUTO": [("CVXOPT", "CVXOPT", {}),
             ("CVXOPT equilibrated", "CVXOPT", {"equilibrate": True, "refinement": 3}),
             ("CLARABEL", "CLARABEL", {})],
    "CVXOPT": [("CVXOPT", "CVXOPT", {}),
               ("CVXOPT equilibrated", "CVXOPT", {"equilibrate": True, "refinement": 3})],
    "CLARABEL": [("CLARABEL", "CLARABEL", {}),
                 ("CLARABEL equilibrated", "CLARABEL", {"equilibrate": True})],
    "CVXOPT_GENERIC": [("CVXOPT_GENERIC", "CVXOPT:generic", {"refinement": 1})],
    "CVXPY_CLARABEL": [("CVXPY_CLARABEL", "CVXPY:CLARABEL", {})],
    "SCS": [("SCS", "SCS", {})],
    "CVXPY_SCS": [("CVXPY_SCS", "CVXPY:SCS", {})],
}


def _defaults(backend: str) -> dict:
    name, _, variant = backend.partition(":")
    return dict(SOLVER_DEFAULTS.get(variant if name == "CVXPY" else name, {}))


def _route_solver(route: str) -> str:
    return route.split(" ")[0]


def _violation(report: VerificationReport) -> float:
    return max((c.lambda_max - c.threshold for c in report.checks), default=np.inf)


def _group(weights: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """Sum certificate weights per family ("(3.24) phi_ii < 0 [i=3]" -> "(3.24) phi_ii < 0")."""
    out: dict[str, float] = {}
    for name, w in weights:
        fam = name.rsplit(" [", 1)[0]
        out[fam] = out.get(fam, 0.0) + w
    return sorted(out.items(), key=lambda t: -t[1])


def he(M):
    """He(M) = M + M^T (the thesis's "M + (*)")."""
    return M + M.T


def _block(b) -> Affine | np.ndarray | None:
    if b is None:
        return None
    if isinstance(b, Affine):
        return b.reshape((1, 1)) if b.ndim == 0 else (b.reshape((b.shape[0], 1)) if b.ndim == 1 else b)
    a = np.asarray(b, dtype=float)
    return a.reshape(1, 1) if a.ndim == 0 else (a.reshape(-1, 1) if a.ndim == 1 else a)


def assemble(blocks) -> Affine:
    """Symmetric block matrix from its lower triangle (upper blocks are transposes)."""
    if not isinstance(blocks, (list, tuple)):
        return as_affine(_block(blocks))
    k = len(blocks)
    if any(len(row) < i + 1 for i, row in enumerate(blocks)):
        raise ValueError("blocks must be lower-triangular: row i needs i + 1 entries")
    B = [[_block(blocks[i][j]) for j in range(i + 1)] for i in range(k)]
    sizes = []
    for i in range(k):
        s = None if B[i][i] is None else B[i][i].shape
        if s is None or s[0] != s[1]:
            raise ValueError(f"diagonal block {i} must be square and given, got shape {s}")
        sizes.append(s[0])
    for i in range(k):
        for j in range(i + 1):
            if B[i][j] is not None and B[i][j].shape != (sizes[i], sizes[j]):
                raise ValueError(f"block {(i, j)} has shape {B[i][j].shape}, expected {(sizes[i], sizes[j])}")
    offs = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    S = int(offs[-1])
    nterm = sum(C.shape[0] for i in range(k) for j in range(i + 1) if B[i][j] is not None
                for C in as_affine(B[i][j]).terms.values())
    if S * S * nterm > _DENSE_LIMIT:
        return _assemble_sparse(B, offs)
    terms: dict = {}
    for i in range(k):
        for j in range(i + 1):
            b = B[i][j]
            if b is None:
                continue
            for key, C in as_affine(b).terms.items():
                if key not in terms:
                    terms[key] = np.zeros((C.shape[0], S, S))
                T = terms[key]
                T[:, offs[i]:offs[i + 1], offs[j]:offs[j + 1]] += C
                if i != j:
                    T[:, offs[j]:offs[j + 1], offs[i]:offs[i + 1]] += np.swapaxes(C, 1, 2)
    return Affine((S, S), terms)


#: Above this many coefficient entries an assembled LMI is stored sparse (e.g. Liu-Zhang's
#: [X_ij] over all slack matrices).
_DENSE_LIMIT = 4_000_000


class _SparseAffine(Affine):
    """An assembled LMI kept as scipy sparse coefficient rows (k, S*S) per term; it supports
    ``.value`` and ``.shape`` (it is only compiled and evaluated, not combined further)."""

    @property
    def value(self):
        S = self.shape[0]
        out = np.zeros(S * S)
        for (p, v), C in self.terms.items():
            if v is None:
                out += np.asarray(C.toarray()).reshape(-1)
            else:
                x = v._flat_value()
                if x is None:
                    return None
                out += C.T @ x
        return out.reshape(S, S)

    def _unsupported(self, *a, **k):
        raise TypeError("a large assembled LMI (stored sparse) cannot be combined further; "
                        "combine the blocks before assembling")

    __add__ = __radd__ = __sub__ = __rsub__ = __mul__ = __rmul__ = __matmul__ = __rmatmul__ = _unsupported
    __getitem__ = _unsupported


def _assemble_sparse(B, offs) -> _SparseAffine:
    import scipy.sparse as sp

    S = int(offs[-1])
    parts: dict = {}
    k = len(B)
    for i in range(k):
        for j in range(i + 1):
            b = B[i][j]
            if b is None:
                continue
            for key, C in as_affine(b).terms.items():
                if any(p is not None for p in key[:1]):
                    raise ValueError("parameters are not supported in large LMIs")
                kk, r, c = np.nonzero(C)
                vals = C[kk, r, c]
                rr, cc = r + offs[i], c + offs[j]
                lst = parts.setdefault(key, ([], [], [], C.shape[0]))
                lst[0].append(kk)
                lst[1].append(rr * S + cc)
                lst[2].append(vals)
                if i != j:
                    lst[0].append(kk)
                    lst[1].append(cc * S + rr)
                    lst[2].append(vals)
    terms = {}
    for key, (ks, pos, vals, nk) in parts.items():
        terms[key] = sp.csr_matrix((np.concatenate(vals), (np.concatenate(ks), np.concatenate(pos))), shape=(nk, S * S))
    return _SparseAffine((S, S), terms)
