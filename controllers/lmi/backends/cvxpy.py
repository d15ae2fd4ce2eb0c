"""The data as a cvxpy problem (Clarabel or SCS through cvxpy); cvxpy is imported only on first use."""
from __future__ import annotations

import time

import numpy as np

from ..conic import Block, ConicResult, single_thread

__all__ = ["solve_cvxpy"]


def solve_cvxpy(blocks: list[Block], c: np.ndarray, solver: str = "CLARABEL", **opts) -> ConicResult:
    """The data as a cvxpy problem; returns setup (cvxpy compilation) in ``extra['setup']``."""
    import warnings

    import cvxpy as cp

    t0 = time.perf_counter()
    n = c.size
    x = cp.Variable(n)
    cons = []
    for b in blocks:
        s = b.size
        S = -b.delta * np.eye(s) - b.F0 - cp.reshape(b.F.reshape(b.idx.size, -1).T @ x[b.idx], (s, s), order="F")
        cons.append(S >> 0 if s > 1 else S[0, 0] >= 0)
    prob = cp.Problem(cp.Minimize(c @ x), cons)
    t1 = time.perf_counter()
    try:
        with warnings.catch_warnings(), single_thread():
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=getattr(cp, solver), **opts)
    except cp.error.SolverError as exc:
        return ConicResult("failed", None, solve_time=time.perf_counter() - t1, raw_status="solver_error",
                           detail=str(exc), extra={"setup": t1 - t0})
    wall = time.perf_counter() - t1
    stats = prob.solver_stats
    solve_time = float(stats.solve_time) if stats.solve_time is not None else wall
    extra = {"setup": (t1 - t0) + max(wall - solve_time, 0.0)}
    st = prob.status
    it = stats.num_iters
    if st == cp.OPTIMAL:
        xv = np.array(x.value)
        return ConicResult("optimal", xv, iterations=it, solve_time=solve_time, raw_status=st,
                           objective=float(c @ xv), extra=extra)
    if st in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        duals = []
        for con, b in zip(cons, blocks):
            dv = con.dual_value
            duals.append(np.zeros((b.size, b.size)) if dv is None
                         else np.atleast_2d(np.asarray(dv, float)).reshape(b.size, b.size))
        return ConicResult("infeasible", None, duals=duals, iterations=it, solve_time=solve_time, raw_status=st,
                           extra=extra)
    if st in (cp.UNBOUNDED, cp.UNBOUNDED_INACCURATE):
        return ConicResult("unbounded", None, iterations=it, solve_time=solve_time, raw_status=st, extra=extra)
    xv = None if x.value is None else np.array(x.value)
    return ConicResult("failed", xv, iterations=it, solve_time=solve_time, raw_status=st, extra=extra)
