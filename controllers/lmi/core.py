"""The one path every theorem takes: assemble block LMIs, solve, verify in numpy.

An ``LMIProblem`` collects decision variables and symmetric block LMIs given by their
lower-triangular blocks (numeric numpy blocks and cvxpy affine expressions).  Each LMI belongs
to a *family* named after the seed equation it comes from (e.g. "(3.24) phi_ii < 0").

Strictness.  A strict LMI F < 0 is imposed as F <= -delta I with
delta = margin * scale, where ``scale`` is the size of the problem's data (each theorem passes
one; the default is 1 for data normalized to O(1)).  Non-strict LMIs get delta = 0.

Verification.  After the solver returns, every LMI is evaluated in numpy at the solution and
its extreme eigenvalue compared with the margin: a strict LMI passes if
lambda_max(F) <= -delta/2 (so it holds strictly, with half its margin to spare), a non-strict one
if lambda_max(F) <= tol * scale.  A design is *verified* only if every LMI passes; the report
names the worst LMI and its margin.

Errors.  ``InfeasibleDesign`` names the theorem, the LMI families that carry the solver's
infeasibility certificate (weight = trace of the dual matrix) and the solver status;
``SolverFailure`` covers solver errors and inaccurate or unbounded results; ``NotVerified``
carries the failing verification report.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field
from typing import Sequence

import cvxpy as cp
import numpy as np

__all__ = [
    "LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified",
    "LMIProblem", "LMICheck", "VerificationReport", "SolveInfo", "Solution", "he", "SOLVERS", "SOLVER_DEFAULTS",
]

SOLVERS = {"CLARABEL": cp.CLARABEL, "SCS": cp.SCS}

#: Per-solver default options (a caller's explicit options win).  SCS is a first-order method:
#: tight tolerances are needed for the margins of strict LMIs to survive the numpy check.
SOLVER_DEFAULTS: dict[str, dict] = {
    "CLARABEL": {},
    "SCS": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 200_000, "time_limit_secs": 300.0},
}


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


class NotVerified(LMIError):
    """The solver returned a solution but at least one LMI fails the numpy check."""

    def __init__(self, theorem: str, report: "VerificationReport"):
        self.theorem, self.report = theorem, report
        w = report.worst
        super().__init__(f"{theorem}: solution not verified: {w.family} [{w.label}] has "
                         f"lambda_max = {w.lambda_max:.3e}, needs <= {w.threshold:.3e}")


def he(M):
    """He(M) = M + M^T (the thesis's "M + (*)")."""
    return M + M.T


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
    setup_time: float   # building the cvxpy problem and compiling it for the solver [s]
    solve_time: float   # solver's own time [s]
    verify_time: float
    objective: float | None

    def to_dict(self) -> dict:
        return dict(self.__dict__)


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
    expr: cp.Expression
    sign: float        # +1 for "F <= 0" constraints, -1 for "F >= 0"
    strict: bool
    delta: float
    size: int


@dataclass
class LMIProblem:
    """Collects variables and block LMIs of one theorem, then solves and verifies them.

    Parameters
    ----------
    theorem : name used in results and error messages, e.g. "Theorem 3.2".
    scale : size of the problem data; strictness margins are ``margin * scale``.
    margin : relative strictness margin.
    tol : relative tolerance for non-strict LMIs in verification.
    """

    theorem: str
    scale: float = 1.0
    margin: float = 1e-6
    tol: float = 1e-7
    _vars: dict = field(default_factory=dict)
    _lmis: list = field(default_factory=list)
    _extra: list = field(default_factory=list)
    _objective: object = None
    _problem: object = None
    _cons: list = field(default_factory=list)
    _t0: float = field(default_factory=time.perf_counter)

    # ------------------------------------------------------------ variables
    def sym(self, name: str, n: int) -> cp.Variable:
        return self._add_var(name, cp.Variable((n, n), symmetric=True, name=name))

    def var(self, name: str, shape: tuple[int, int]) -> cp.Variable:
        return self._add_var(name, cp.Variable(shape, name=name))

    def scalar(self, name: str) -> cp.Variable:
        return self._add_var(name, cp.Variable(name=name))

    def _add_var(self, name, v):
        if name in self._vars:
            raise ValueError(f"{self.theorem}: variable {name!r} defined twice")
        self._vars[name] = v
        return v

    # ----------------------------------------------------------------- LMIs
    def lmi(self, family: str, label: str, blocks, *, sense: str = "<", strict: bool | None = None):
        """Add the symmetric block LMI given by its lower-triangular ``blocks``.

        ``blocks[i][j]`` for j <= i is a numpy array, a cvxpy expression, a scalar, or None
        (zero).  ``sense`` is "<" / "<=" (negative (semi)definite) or ">" / ">=".
        A single matrix may be passed instead of a nested list.
        """
        if sense not in ("<", "<=", ">", ">="):
            raise ValueError(f"sense must be one of <, <=, >, >=; got {sense!r}")
        strict = sense in ("<", ">") if strict is None else strict
        expr = assemble(blocks)
        size = expr.shape[0]
        sign = 1.0 if sense.startswith("<") else -1.0
        delta = self.margin * self.scale if strict else 0.0
        self._lmis.append(_LMI(family, label, expr, sign, strict, delta, size))
        return expr

    def constraint(self, c):
        """A plain cvxpy constraint (e.g. a scalar bound), solved but not part of the LMI report."""
        self._extra.append(c)

    def minimize(self, expr):
        self._objective = expr

    @property
    def n_lmis(self) -> int:
        return len(self._lmis)

    # ---------------------------------------------------------------- solve
    def solve(self, solver: str = "CLARABEL", *, verify: bool = True, raise_on_fail: bool = True,
              **solver_opts) -> Solution:
        """Solve, check every LMI in numpy, and return values, solver info and the report."""
        key = solver.upper()
        if key not in SOLVERS:
            raise ValueError(f"unknown solver {solver!r}; choose one of {sorted(SOLVERS)}")
        if getattr(self, "_problem", None) is None:
            cons = []
            for L in self._lmis:
                F = L.sign * L.expr
                cons.append(F << -L.delta * np.eye(L.size) if L.delta > 0 else F << 0)
            obj = cp.Minimize(0 if self._objective is None else self._objective)
            self._problem = cp.Problem(obj, cons + self._extra)
            self._cons = cons
            build_time = time.perf_counter() - self._t0
        else:  # re-solve of a compiled (parametrized) problem, e.g. in a bisection
            build_time = 0.0
        prob, cons = self._problem, self._cons
        opts = {**SOLVER_DEFAULTS.get(key, {}), **solver_opts}
        t1 = time.perf_counter()
        try:
            with warnings.catch_warnings():
                # an inaccurate solve is reported through the status and the numpy check
                warnings.filterwarnings("ignore", message="Solution may be inaccurate")
                prob.solve(solver=SOLVERS[key], **opts)
        except cp.error.SolverError as exc:
            raise SolverFailure(self.theorem, "solver_error", str(exc)) from None
        wall = time.perf_counter() - t1
        stats = prob.solver_stats
        solve_time = float(stats.solve_time) if stats.solve_time is not None else wall
        # set-up = building the LMIs + cvxpy's compilation (the rest of solve()'s wall time)
        setup_time = build_time + max(wall - solve_time, 0.0)
        status = prob.status
        if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            weights = []
            for L, c in zip(self._lmis, cons):
                dv = c.dual_value
                w = float(np.trace(np.atleast_2d(dv))) if dv is not None else 0.0
                weights.append((f"{L.family} [{L.label}]", abs(w)))
            total = sum(w for _, w in weights) or 1.0
            weights = sorted(((f, w / total) for f, w in weights if w > 0), key=lambda t: -t[1])
            if raise_on_fail:
                raise InfeasibleDesign(self.theorem, status, _group(weights))
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE, cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
            if raise_on_fail:
                raise SolverFailure(self.theorem, status)
        values = {k: (None if v.value is None else np.array(v.value, dtype=float)) for k, v in self._vars.items()}
        t2 = time.perf_counter()
        report = self.verify() if (verify and all(v is not None for v in values.values())) else VerificationReport(())
        info = SolveInfo(solver=key, status=status, iterations=stats.num_iters, setup_time=setup_time,
                         solve_time=solve_time, verify_time=time.perf_counter() - t2,
                         objective=None if prob.value is None else float(prob.value))
        if verify and raise_on_fail and status == cp.OPTIMAL_INACCURATE and not report.passed:
            raise SolverFailure(self.theorem, status, report.summary())
        if verify and raise_on_fail and not report.passed:
            raise NotVerified(self.theorem, report)
        return Solution(values, info, report)

    def verify(self) -> VerificationReport:
        """Evaluate every LMI at the current variable values and check it in numpy."""
        checks = []
        for L in self._lmis:
            F = L.sign * np.asarray(L.expr.value, dtype=float).reshape(L.size, L.size)
            F = 0.5 * (F + F.T)
            lam = float(np.linalg.eigvalsh(F)[-1])
            thr = -0.5 * L.delta if L.strict else self.tol * self.scale
            checks.append(LMICheck(L.family, L.label, L.size, L.strict, L.delta, lam, thr, lam <= thr))
        return VerificationReport(tuple(checks))


def _group(weights: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """Sum certificate weights per family ("(3.24) phi_ii < 0 [i=3]" -> "(3.24) phi_ii < 0")."""
    out: dict[str, float] = {}
    for name, w in weights:
        fam = name.rsplit(" [", 1)[0]
        out[fam] = out.get(fam, 0.0) + w
    return sorted(out.items(), key=lambda t: -t[1])


def _shape(b) -> tuple[int, int] | None:
    if b is None:
        return None
    if isinstance(b, (int, float)):
        return (1, 1)
    s = b.shape
    if len(s) == 0:
        return (1, 1)
    if len(s) == 1:
        return (s[0], 1)
    return tuple(s)


def assemble(blocks) -> cp.Expression:
    """Symmetric block matrix from its lower triangle (upper blocks are transposes)."""
    if not isinstance(blocks, (list, tuple)):
        expr = blocks if isinstance(blocks, cp.Expression) else cp.Constant(np.atleast_2d(blocks))
        return expr
    k = len(blocks)
    if any(len(row) < i + 1 for i, row in enumerate(blocks)):
        raise ValueError("blocks must be lower-triangular: row i needs i + 1 entries")
    sizes = []
    for i in range(k):
        s = _shape(blocks[i][i])
        if s is None or s[0] != s[1]:
            raise ValueError(f"diagonal block {i} must be square and given, got shape {s}")
        sizes.append(s[0])
    rows = []
    for i in range(k):
        row = []
        for j in range(k):
            b = blocks[i][j] if j <= i else blocks[j][i]
            if b is None:
                row.append(np.zeros((sizes[i], sizes[j])))
                continue
            if isinstance(b, (int, float)):
                b = np.array([[float(b)]])
            lo = (max(i, j), min(i, j))       # the lower-triangular block the caller gave
            s = _shape(b)
            if s != (sizes[lo[0]], sizes[lo[1]]):
                raise ValueError(f"block {lo} has shape {s}, expected {(sizes[lo[0]], sizes[lo[1]])}")
            if j > i:
                b = b.T
            if isinstance(b, cp.Expression) and len(b.shape) < 2:
                b = cp.reshape(b, (sizes[i], sizes[j]), order="F")
            row.append(b)
        rows.append(row)
    return cp.bmat(rows)
