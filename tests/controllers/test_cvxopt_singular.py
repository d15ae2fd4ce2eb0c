"""CVXOPT's run ended by a singular Schur complement (``backends/cvxopt.py``, ``NEAR_OPTIMAL``).

The structured KKT step raises when the Schur complement is not positive definite; CVXOPT then
returns its current iterate.  Near the optimum (objective gap, complementarity and dual residual
below ``NEAR_OPTIMAL``) that iterate is the optimum (seed 003's K(24) stalled 70 iterations
there before); away from it the solve runs again with the minimal regularization, bit for bit
the run without the failure.  The failure is injected by a LAPACK ``dpotrf`` that reports a
singular matrix once, at a chosen call.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg.lapack as lapack
from scipy.linalg import solve_continuous_lyapunov

from tsfuzzy.controllers.lmi import LMIProblem
from tsfuzzy.controllers.lmi.backends import cvxopt as cvx

A = np.array([[-1.0, 2.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
#: min trace P s.t. A'P + PA + I <= 0: the Lyapunov solution of A'P + PA = -I
OPTIMUM = float(np.trace(solve_continuous_lyapunov(A.T, -np.eye(3))))


def _data():
    prob = LMIProblem("lyapunov")
    P = prob.sym("P", 3)
    prob.lmi("A'P + PA + I <= 0", "lyap", [[A.T @ P + P @ A + np.eye(3)]], sense="<=")
    prob.minimize(P[0, 0] + P[1, 1] + P[2, 2])
    blocks = prob._blocks()             # compiles the LMIs (the objective's variables then have offsets)
    c, _ = prob._objective_vector()
    return blocks, c


def _failing_potrf(monkeypatch, fail_at: int | None) -> list:
    """LAPACK's ``dpotrf`` reporting a singular matrix once, at call ``fail_at``; the call count."""
    real, count = lapack.dpotrf, [0]

    def potrf(a, *args, **kw):
        count[0] += 1
        L, info = real(a, *args, **kw)
        return (L, 1) if count[0] == fail_at else (L, info)
    monkeypatch.setattr(lapack, "dpotrf", potrf)
    return count


def _solve(monkeypatch, fail_at: int | None, **opts):
    """The backend's result with ``dpotrf`` failing once at call ``fail_at``, and the calls made."""
    real = lapack.dpotrf
    count = _failing_potrf(monkeypatch, fail_at)
    blocks, c = _data()
    res = cvx.solve_cvxopt(blocks, c, refinement=2, **opts)
    monkeypatch.setattr(lapack, "dpotrf", real)
    return res, count[0]


def test_singular_schur_near_the_optimum_ends_the_solve_with_the_optimum(monkeypatch):
    ref, calls = _solve(monkeypatch, None)
    assert ref.status == "optimal" and ref.raw_status == "optimal"
    assert ref.objective == pytest.approx(OPTIMUM, rel=1e-6)
    res, n = _solve(monkeypatch, calls)                 # the plain run's last factorization fails
    assert n == calls                                   # ended there: no second run
    assert res.status == "optimal" and res.raw_status.startswith("optimal (singular KKT, relative gap")
    assert res.objective == pytest.approx(OPTIMUM, rel=cvx.NEAR_OPTIMAL["relative gap"])


def test_singular_schur_far_from_the_optimum_runs_again_regularized(monkeypatch):
    ref, calls = _solve(monkeypatch, None)
    res, n = _solve(monkeypatch, 2)                     # the first iteration: far from the optimum
    assert n == 2 + calls                               # the stopped run's 2 calls, then the whole run
    assert res.status == "optimal" and res.raw_status == "optimal"
    np.testing.assert_array_equal(res.x, ref.x)         # the regularized run is the plain one


def test_near_optimal_reads_objectives_complementarity_and_dual_residual():
    ok = {"x": 1, "primal objective": 1.0 + 1e-6, "dual objective": 1.0, "gap": 1e-6, "dual infeasibility": 1e-7}
    assert cvx._near_optimal(ok)
    assert not cvx._near_optimal({**ok, "primal objective": 1.001})
    assert not cvx._near_optimal({**ok, "gap": 2.27})     # CVXOPT's start: equal objectives, s'z large
    assert not cvx._near_optimal({**ok, "dual infeasibility": 1e-3})
    assert not cvx._near_optimal({**ok, "x": None})
    assert not cvx._near_optimal({**ok, "dual objective": None})
    assert cvx._relative_gap({"primal objective": 0.0, "dual objective": 0.0, "gap": 0.0}) == 0.0


def test_on_singular_return_gives_the_stalled_iterate_and_regularize_the_rerun(monkeypatch):
    """``on_singular="return"`` (phase 1: the stalled iterate's dual is checked first) ends with the
    iterate, status "failed", ``extra["singular_stop"]``; ``"regularize"`` is the rerun alone."""
    ref, calls = _solve(monkeypatch, None)
    res, n = _solve(monkeypatch, 2, on_singular="return")
    assert n == 2 and res.status == "failed" and res.extra["singular_stop"]
    assert res.raw_status == "unknown (singular KKT)" and res.x is not None and len(res.duals) == 1
    reg, m = _solve(monkeypatch, None, on_singular="regularize")
    assert m == calls and not reg.extra.get("singular_stop")
    np.testing.assert_array_equal(reg.x, ref.x)         # regularized from the start = the rerun above
    with pytest.raises(ValueError, match="on_singular must be 'rerun', 'return' or 'regularize', got 'x'"):
        cvx.solve_cvxopt(*_data(), on_singular="x")


def test_phase1_checks_the_stalled_dual_then_reruns_regularized(monkeypatch):
    """Phase 1 on an infeasible pair P >= I, P <= I/2: a singular Schur complement at the second
    factorization stops the run with an iterate whose dual certifies (one run); at the first (CVXOPT's
    starting point: no iterate, CVXOPT raises) the run is repeated regularized, whose dual certifies."""
    from tsfuzzy.controllers.lmi.outcome import Outcome, Trace
    from tsfuzzy.controllers.lmi.phase1 import phase1
    from tsfuzzy.controllers.lmi.plan import Attempt

    def run(fail_at):
        prob = LMIProblem("infeasible pair")
        P = prob.sym("P", 2)
        prob.lmi("P >= I", "lo", [[P - np.eye(2)]], sense=">=")
        prob.lmi("P <= I/2", "hi", [[0.5 * np.eye(2) - P]], sense=">=")
        blocks = prob._blocks()
        real = lapack.dpotrf
        _failing_potrf(monkeypatch, fail_at)
        tr, out = Trace(), Outcome()
        phase1(prob, [Attempt("CVXOPT", "CVXOPT")], blocks, {}, tr, out)
        monkeypatch.setattr(lapack, "dpotrf", real)
        return tr.attempts, out

    att, out = run(None)
    assert [a[0] for a in att] == ["phase 1 via CVXOPT"] and out.infeasible is not None
    att, out = run(2)
    assert [a[0] for a in att] == ["phase 1 via CVXOPT (singular KKT iterate)"] and "certificate verified" in att[0][1]
    assert out.infeasible is not None and out.infeasible.extra["certificate"].passed
    att, out = run(1)
    assert [a[0] for a in att] == ["phase 1 via CVXOPT"] and "certificate verified" in att[0][1]
    assert out.infeasible is not None and out.infeasible.extra["certificate"].passed


def test_a_singular_start_runs_regularized(monkeypatch):
    """The first factorization (CVXOPT's starting point) singular: CVXOPT raises, and the solve is the
    regularized run, bit for bit the plain one (it failed with "Rank(A) < p" before)."""
    ref, calls = _solve(monkeypatch, None)
    res, n = _solve(monkeypatch, 1)
    assert n == 1 + calls and res.status == "optimal"
    np.testing.assert_array_equal(res.x, ref.x)
