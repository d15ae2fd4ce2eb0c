"""Clarabel through its own API (PSD triangle cones), no cvxpy."""
from __future__ import annotations

import time

import numpy as np

from ..conic import Block, ConicResult, single_thread

__all__ = ["solve_clarabel"]


def _svec_index(s: int):
    """Clarabel's PSD triangle: upper triangle by columns, off-diagonals times sqrt(2)."""
    rows, cols = np.triu_indices(s)
    order = np.lexsort((rows, cols))
    rows, cols = rows[order], cols[order]
    w = np.where(rows == cols, 1.0, np.sqrt(2.0))
    return rows, cols, w


def solve_clarabel(blocks: list[Block], c: np.ndarray, **opts) -> ConicResult:
    import clarabel
    import scipy.sparse as sp

    n = c.size
    data_r, data_c, data_v, bvec, cones = [], [], [], [], []
    off = 0
    meta = []
    for b in blocks:
        s = b.size
        rows, cols, w = _svec_index(s)
        m = rows.size
        if b.idx.size:
            Fv = b.F[:, rows, cols] * w                 # (K, m)
            kk, ii = np.nonzero(Fv)
            data_r.append(off + ii)
            data_c.append(b.idx[kk])
            data_v.append(Fv[kk, ii])
        bvec.append(((-b.delta * np.eye(s) - b.F0)[rows, cols]) * w)
        cones.append(clarabel.PSDTriangleConeT(s) if s > 1 else clarabel.NonnegativeConeT(1))
        meta.append((off, rows, cols, w))
        off += m
    A = sp.csc_matrix((np.concatenate(data_v) if data_v else [], (np.concatenate(data_r) if data_r else [],
                                                                  np.concatenate(data_c) if data_c else [])),
                      shape=(off, n))
    P = sp.csc_matrix((n, n))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    for k, v in opts.items():
        setattr(settings, k, v)
    t0 = time.perf_counter()
    with single_thread():
        solver = clarabel.DefaultSolver(P, c.astype(float), A, np.concatenate(bvec), cones, settings)
        sol = solver.solve()
    dt = time.perf_counter() - t0
    st = str(sol.status)
    it = int(sol.iterations)
    def duals_of(z):
        z = np.array(z)
        duals = []
        for (o, rows, cols, w), b in zip(meta, blocks):
            Z = np.zeros((b.size, b.size))
            Z[rows, cols] = z[o:o + rows.size] / w
            duals.append(Z + np.triu(Z, 1).T)
        return duals

    if st == "Solved":
        x = np.array(sol.x)
        return ConicResult("optimal", x, duals=duals_of(sol.z), iterations=it, solve_time=dt, raw_status=st,
                           objective=float(c @ x))
    if st in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return ConicResult("infeasible", None, duals=duals_of(sol.z), iterations=it, solve_time=dt, raw_status=st)
    if st in ("DualInfeasible", "AlmostDualInfeasible"):
        return ConicResult("unbounded", None, iterations=it, solve_time=dt, raw_status=st)
    x = np.array(sol.x) if sol.x is not None and len(sol.x) == n else None
    z = duals_of(sol.z) if sol.z is not None and len(sol.z) == off else None
    return ConicResult("failed", x, duals=z, iterations=it, solve_time=dt, raw_status=st)
