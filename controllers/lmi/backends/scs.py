"""SCS through its own API (PSD cones: lower triangle by columns)."""
from __future__ import annotations

import time

import numpy as np

from ..conic import Block, ConicResult, single_thread

__all__ = ["solve_scs"]


def solve_scs(blocks: list[Block], c: np.ndarray, **opts) -> ConicResult:
    """SCS through its own API (PSD cones: lower triangle by columns, off-diagonals x sqrt 2)."""
    import scipy.sparse as sp
    import scs

    n = c.size
    data_r, data_c, data_v, bvec, sizes, meta = [], [], [], [], [], []
    off = 0
    for b in blocks:
        s = b.size
        cols, rows = np.triu_indices(s)              # lower triangle by columns
        w = np.where(rows == cols, 1.0, np.sqrt(2.0))
        meta.append((off, rows, cols, w))
        Fv = b.F[:, rows, cols] * w
        kk, ii = np.nonzero(Fv)
        data_r.append(off + ii)
        data_c.append(b.idx[kk])
        data_v.append(Fv[kk, ii])
        bvec.append(((-b.delta * np.eye(s) - b.F0)[rows, cols]) * w)
        sizes.append(s)
        off += rows.size
    A = sp.csc_matrix((np.concatenate(data_v), (np.concatenate(data_r), np.concatenate(data_c))), shape=(off, n))
    settings = {"verbose": False, **opts}
    t0 = time.perf_counter()
    with single_thread():
        solver = scs.SCS({"A": A, "b": np.concatenate(bvec), "c": c.astype(float)}, {"s": sizes}, **settings)
        sol = solver.solve()
    dt = time.perf_counter() - t0
    info = sol["info"]
    st = info["status"]
    it = int(info["iter"])
    if st == "solved":
        x = np.array(sol["x"])
        return ConicResult("optimal", x, iterations=it, solve_time=dt, raw_status=st, objective=float(c @ x))
    if st.startswith("infeasible"):
        y = np.array(sol["y"]) if sol.get("y") is not None else None
        duals = None
        if y is not None and y.size == off:          # the certificate y >= 0, A'y = 0, b'y < 0
            duals = []
            for (o, rows, cols, w), b in zip(meta, blocks):
                Z = np.zeros((b.size, b.size))
                Z[rows, cols] = y[o:o + rows.size] / w
                duals.append(Z + np.tril(Z, -1).T)
        return ConicResult("infeasible", None, duals=duals, iterations=it, solve_time=dt, raw_status=st)
    if st.startswith("unbounded"):
        return ConicResult("unbounded", None, iterations=it, solve_time=dt, raw_status=st)
    x = np.array(sol["x"]) if sol.get("x") is not None else None
    return ConicResult("failed", x, iterations=it, solve_time=dt, raw_status=st)
