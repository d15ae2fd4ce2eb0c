"""A-posteriori verification of an LMI solution in numpy (see the ``core.py`` docstring,
"Verification"): the per-LMI check (``check``), its thresholds, the report, and the helpers that
move a flat solution vector in and out of the variables (``LMIProblem.verify`` calls them)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["LMICheck", "VerificationReport"]

EPS = float(np.finfo(float).eps)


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
    rounding: float = 0.0      # bound on the rounding of lambda_max (set when it decided the check)

    @property
    def margin(self) -> float:
        """-lambda_max: how far inside the cone the LMI is (>= delta/2 for a strict pass)."""
        return -self.lambda_max

    def to_dict(self) -> dict:
        d = {"family": self.family, "label": self.label, "size": self.size, "strict": self.strict,
             "delta": self.delta, "lambda_max": self.lambda_max, "threshold": self.threshold,
             "passed": self.passed}
        if self.rounding:
            d["rounding"] = self.rounding
        return d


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


def _term_size(b, x) -> float:
    """||F_0||_F + sum_k |x_k| ||F_k||_F: the size of the terms the check of one LMI sums.  A
    non-strict LMI passes with lambda_max <= tol * min(scale, max(1, this size)): never a
    tolerance larger than tol relative to the LMI's own terms when they exceed 1 (with
    ||A|| = 1e8, tol * scale = 10 let Y >= I pass with an indefinite Y), and never below tol."""
    size = float(np.linalg.norm(b.F0))
    if b.idx.size:
        if b._sparse is not None:
            norms = np.sqrt(np.asarray(b._sparse.multiply(b._sparse).sum(axis=1)).ravel())
        else:
            norms = np.sqrt(np.einsum("kij,kij->k", b.F, b.F))
        size += float(np.abs(x[b.idx]) @ norms)
    return size


def _violation(report: VerificationReport) -> float:
    return max((c.lambda_max - c.threshold for c in report.checks), default=np.inf)


def check(lmis, blocks, x: np.ndarray, tol: float, scale: float) -> VerificationReport:
    """Evaluate every LMI at the point x and check it in numpy (LMIs added with ``report=False``
    are checked too; a failing one is reported; ``shadow`` LMIs are left out)."""
    checks = []
    for L, b in zip(lmis, blocks):
        if L.shadow:
            continue
        F = b.value(x)
        lam = float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1])
        size = _term_size(b, x)
        thr = -0.5 * L.delta if L.strict else tol * min(scale, max(1.0, size))
        # the entries of F are sums of K + 1 terms: their rounding is bounded by (K + 1) eps size
        err = (b.idx.size + 1) * EPS * size
        ok = lam + err <= thr
        if L.report or not ok:
            checks.append(LMICheck(L.family, L.label, L.size, L.strict, L.delta, lam, thr, ok,
                                   err if (lam <= thr and not ok) else 0.0))
    return VerificationReport(tuple(checks))


def thresholds(lmis, blocks, tol: float, scale: float) -> list[float]:
    """theta_b of the numpy check per block (``check``): -delta/2 (strict), tol * scale
    (non-strict: the largest tolerance the check grants); for a block beyond the problem's
    LMIs (the level c'x - L <= 0 of a bisection or centring) the 1e-9 max(1, |L|) its probe allows."""
    th = [-0.5 * L.delta if L.strict else tol * scale for L in lmis]
    for b in blocks[len(th):]:
        th.append(0.0 if b is None else 1e-9 * max(1.0, float(np.abs(b.F0).max(initial=0.0))))
    return th[:len(blocks)]


def flat_point(variables, offsets: dict, nvar: int) -> np.ndarray:
    """The flat vector x of the variables' current values."""
    x = np.zeros(nvar)
    for v in variables:
        o = offsets[v]
        x[o:o + v.nfree] = v._flat_value()
    return x


def set_point(variables: dict, offsets: dict, x: np.ndarray) -> dict:
    """Set the variables (name -> Variable) from the flat vector x; returns their values."""
    vals = {}
    for name, v in variables.items():
        o = offsets[v]
        v.value = v._from_flat(x[o:o + v.nfree])
        vals[name] = np.array(v.value, dtype=float)
    return vals
