"""Conic back ends of the LMI engine.

Every back end solves the same data: minimize c'x subject to, for each block b,

    F0_b + sum_k x[idx_b[k]] F_b[k]  <=  -delta_b I          (s_b x s_b, symmetric)

(``Block``), and returns a ``ConicResult`` with status "optimal", "infeasible" (with the dual
matrices Z_b >= 0 of the infeasibility certificate), "unbounded" or "failed".

* ``cvxopt`` -- CVXOPT's cone solver (``solvers.conelp``) with a structured KKT step: the
  Schur complement H = G' W^-1 W^-T G is summed block by block (block b touches only the
  variables idx_b, so its contribution is a dense |idx_b| x |idx_b| update), then factored by
  Cholesky; G is applied block-wise too.  With ``structured=False`` CVXOPT's generic
  Cholesky KKT solver on a sparse G (a cross-check and benchmark route).
* ``clarabel`` -- Clarabel through its own API (PSD triangle cones), no cvxpy.
* ``cvxpy`` -- the data as a cvxpy problem (``cp.Variable(n)``), for Clarabel or SCS through
  cvxpy; cvxpy is imported only here, on first use.

BLAS threads are limited to one during a solve (threadpoolctl): the blocks are small and two
threads fighting over two cores make a 183 x 183 Cholesky a hundred times slower.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Block", "ConicResult", "solve_cvxopt", "solve_clarabel", "solve_cvxpy", "single_thread"]


class Block:
    """One LMI  F0 + sum_k x[idx[k]] F[k] <= -delta I.  ``F`` is dense (K, s, s) or a scipy
    sparse (K, s*s) matrix (large assembled LMIs); ``.F`` always gives the dense array (made on
    first use), ``value`` works on either."""

    def __init__(self, idx, F, F0, delta):
        self.idx, self.F0, self.delta = np.asarray(idx, dtype=int), F0, float(delta)
        self._sparse = None if isinstance(F, np.ndarray) else F
        self._dense = F if isinstance(F, np.ndarray) else None

    @property
    def F(self) -> np.ndarray:
        if self._dense is None:
            s = self.F0.shape[0]
            self._dense = self._sparse.toarray().reshape(-1, s, s)
        return self._dense

    @property
    def raw_F(self):
        return self._sparse if self._sparse is not None else self._dense

    @property
    def size(self) -> int:
        return self.F0.shape[0]

    def has_variables(self) -> bool:
        if self.idx.size == 0:
            return False
        return bool(self._sparse.nnz) if self._sparse is not None else bool(np.any(self._dense))

    def value(self, x: np.ndarray) -> np.ndarray:
        """F0 + sum_k x[idx[k]] F[k] at a full variable vector x."""
        if self.idx.size == 0:
            return self.F0.copy()
        if self._sparse is not None:
            s = self.size
            return self.F0 + (self._sparse.T @ x[self.idx]).reshape(s, s)
        return self.F0 + np.tensordot(x[self.idx], self._dense, axes=(0, 0))


@dataclass
class ConicResult:
    status: str                       # optimal | infeasible | unbounded | failed
    x: np.ndarray | None
    duals: list | None = None         # per block Z_b (s_b, s_b), infeasibility certificate
    iterations: int | None = None
    solve_time: float = 0.0
    raw_status: str = ""
    objective: float | None = None
    detail: str = ""
    extra: dict = field(default_factory=dict)


def single_thread():
    """Context manager limiting BLAS/OpenMP pools to one thread (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:      # pragma: no cover - pinned dependency
        import contextlib
        return contextlib.nullcontext()
    return threadpool_limits(limits=1)


# --------------------------------------------------------------------------- CVXOPT
def solve_cvxopt(blocks: list[Block], c: np.ndarray, *, structured: bool = True, **opts) -> ConicResult:
    """CVXOPT conelp; ``opts``: abstol, reltol, feastol, maxiters, refinement (CVXOPT's defaults).

    The structured route orders the blocks by (size, number of variables) and does every
    per-block operation batched over the blocks of one such group.  Longer than 80 lines on
    purpose: the KKT solver is a closure over the batched block data (CVXOPT's ``kktsolver`` API
    calls it with the scaling of each iteration), and the groups' index arrays are shared by it."""
    import cvxopt
    from cvxopt import solvers

    n = c.size
    order = sorted(range(len(blocks)), key=lambda i: (blocks[i].size, blocks[i].idx.size))
    bl = [blocks[i] for i in order]
    sizes = [b.size for b in bl]
    offs = np.concatenate([[0], np.cumsum([s * s for s in sizes])]).astype(int)
    h = np.concatenate([(-b.delta * np.eye(b.size) - b.F0).reshape(-1, order="F") for b in bl])
    dims = {"l": 0, "q": [], "s": sizes}
    options = {"show_progress": False}
    options.update(opts)

    if structured:
        groups = []      # (first block, last block + 1, s, offset, idx (g, K), Fm (g, K, s*s), F (g, K, s, s))
        i0 = 0
        while i0 < len(bl):
            i1 = i0
            key = (bl[i0].size, bl[i0].idx.size)
            while i1 < len(bl) and (bl[i1].size, bl[i1].idx.size) == key:
                i1 += 1
            s = key[0]
            F = np.stack([b.F for b in bl[i0:i1]])
            groups.append((i0, i1, s, int(offs[i0]), np.stack([b.idx for b in bl[i0:i1]]),
                           F.reshape(i1 - i0, key[1], s * s), F))
            i0 = i1
        masks = {s: (np.triu(np.ones((s, s))), np.triu(np.ones((s, s)), 1)) for s in set(sizes)}
        svecs = {}
        for s in set(sizes):
            r_, c_ = np.tril_indices(s)
            svecs[s] = (r_, c_, np.where(r_ == c_, 1.0, np.sqrt(2.0)))

        def symz(zv, g):
            """The group's blocks of a vector in V as symmetric matrices (from the 'L' storage)."""
            i0, i1, s, o, *_ = g
            A = zv[o:o + (i1 - i0) * s * s].reshape(i1 - i0, s, s)    # C-order view = transposes
            Mu, Mu1 = masks[s]
            return A * Mu + np.swapaxes(A * Mu1, 1, 2)

        def G(x, y, trans="N", alpha=1.0, beta=0.0):
            xv, yv = np.asarray(x)[:, 0], np.asarray(y)[:, 0]
            if trans == "N":
                out = np.empty(offs[-1])
                for g in groups:
                    i0, i1, s, o, idx, Fm, _ = g
                    out[o:o + (i1 - i0) * s * s] = (xv[idx][:, None, :] @ Fm).reshape(-1)
            else:
                out = np.zeros(n)
                for g in groups:
                    i0, i1, s, o, idx, Fm, _ = g
                    Z = symz(xv, g).reshape(i1 - i0, s * s, 1)
                    out += np.bincount(idx.reshape(-1), (Fm @ Z).reshape(-1), minlength=n)
            if beta:
                yv *= beta
                yv += alpha * out
            else:
                yv[:] = alpha * out

        def kktsolver(W):
            import scipy.linalg as sl
            H = np.zeros(n * n)
            Ts, Rs = [], []
            for g in groups:
                i0, i1, s, o, idx, Fm, F = g
                nb, K = idx.shape
                R = np.stack([np.asarray(W["rti"][b]) for b in range(i0, i1)])
                RT = np.swapaxes(R, 1, 2)
                # T_k = R' F_k R as two tall batched products: (F_k R)' R, F_k symmetric
                X = (F.reshape(nb, K * s, s) @ R).reshape(nb, K, s, s)
                T = (np.swapaxes(X, 2, 3).reshape(nb, K * s, s) @ R).reshape(nb, K, s * s)
                rows, cols, w = svecs[s]
                Tsv = T.reshape(nb, K, s, s)[:, :, rows, cols] * w            # <A, B> = svec(A).svec(B)
                HH = Tsv @ np.swapaxes(Tsv, 1, 2)
                H += np.bincount((idx[:, :, None] * n + idx[:, None, :]).reshape(-1), HH.reshape(-1),
                                 minlength=n * n)
                Ts.append(T)
                Rs.append((R, RT))
            H = H.reshape(n, n)
            try:
                L = sl.cho_factor(H, lower=True, check_finite=False)
            except (np.linalg.LinAlgError, sl.LinAlgError):
                # rank-deficient Schur complement (a variable the blocks barely touch): regularize
                # minimally rather than abandon the solve
                L = sl.cho_factor(H + 1e-12 * max(1.0, np.abs(H).max()) * np.eye(n), lower=True)

            def solve(x, y, z):
                xv, zv = np.asarray(x)[:, 0], np.asarray(z)[:, 0]
                rhs = xv.copy()
                Vs = []
                for g, T, (R, RT) in zip(groups, Ts, Rs):
                    i0, i1, s, o, idx, *_ = g
                    V = (RT @ symz(zv, g) @ R).reshape(i1 - i0, s * s)        # W^-T bz
                    Vs.append(V)
                    rhs += np.bincount(idx.reshape(-1), (T @ V[:, :, None]).reshape(-1), minlength=n)
                u = sl.cho_solve(L, rhs, check_finite=False)
                xv[:] = u
                for g, T, V in zip(groups, Ts, Vs):
                    i0, i1, s, o, idx, *_ = g
                    zv[o:o + (i1 - i0) * s * s] = ((u[idx][:, None, :] @ T)[:, 0] - V).reshape(-1)
            return solve

        Garg, kkt = G, kktsolver
    else:
        rows, cols, vals = [], [], []
        for b, o0 in zip(bl, offs[:-1]):
            Fm = b.F.reshape(b.F.shape[0], -1)
            for k, var in enumerate(b.idx):
                nz = np.flatnonzero(Fm[k])
                rows.append(o0 + nz)
                cols.append(np.full(nz.size, var))
                vals.append(Fm[k][nz])
        rows, cols, vals = (np.concatenate(a) if a else np.zeros(0) for a in (rows, cols, vals))
        Garg = cvxopt.spmatrix(vals.tolist(), rows.astype(int).tolist(), cols.astype(int).tolist(), (int(offs[-1]), n))
        kkt = None
    t0 = time.perf_counter()
    old = dict(solvers.options)
    try:
        solvers.options.clear()
        solvers.options.update(options)
        with single_thread():
            if kkt is not None:
                sol = solvers.conelp(cvxopt.matrix(c.astype(float)), Garg, cvxopt.matrix(h), dims, kktsolver=kkt)
            else:
                sol = solvers.conelp(cvxopt.matrix(c.astype(float)), Garg, cvxopt.matrix(h), dims)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return ConicResult("failed", None, solve_time=time.perf_counter() - t0, raw_status="error",
                           detail=f"{type(exc).__name__}: {exc}")
    finally:
        solvers.options.clear()
        solvers.options.update(old)
    dt = time.perf_counter() - t0
    st = sol["status"]
    it = sol.get("iterations")
    def duals_of(z):
        z = np.array(z).reshape(-1)
        duals = [None] * len(blocks)
        for k, (s, o0, o1) in enumerate(zip(sizes, offs[:-1], offs[1:])):
            duals[order[k]] = _sym_lower(z[o0:o1].reshape(s, s, order="F"))
        return duals

    if st == "optimal":
        x = np.array(sol["x"]).reshape(-1)
        return ConicResult("optimal", x, duals=duals_of(sol["z"]), iterations=it, solve_time=dt, raw_status=st,
                           objective=float(c @ x))
    if st == "primal infeasible":
        return ConicResult("infeasible", None, duals=duals_of(sol["z"]), iterations=it, solve_time=dt, raw_status=st)
    if st == "dual infeasible":
        return ConicResult("unbounded", None, iterations=it, solve_time=dt, raw_status=st)
    x = None if sol.get("x") is None else np.array(sol["x"]).reshape(-1)
    z = None if sol.get("z") is None else duals_of(sol["z"])     # the last dual iterate: a candidate certificate
    return ConicResult("failed", x, duals=z, iterations=it, solve_time=dt, raw_status=st,
                       detail=f"primal infeasibility {sol.get('primal infeasibility')}, "
                              f"dual infeasibility {sol.get('dual infeasibility')}, gap {sol.get('gap')}")


def _sym_lower(M: np.ndarray) -> np.ndarray:
    """Symmetric matrix from the lower triangle of M (BLAS 'L' storage)."""
    L = np.tril(M)
    return L + np.tril(M, -1).T


# --------------------------------------------------------------------------- Clarabel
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


# --------------------------------------------------------------------------- SCS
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


# --------------------------------------------------------------------------- cvxpy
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
            duals.append(np.zeros((b.size, b.size)) if dv is None else np.atleast_2d(np.asarray(dv, float)).reshape(b.size, b.size))
        return ConicResult("infeasible", None, duals=duals, iterations=it, solve_time=solve_time, raw_status=st,
                           extra=extra)
    if st in (cp.UNBOUNDED, cp.UNBOUNDED_INACCURATE):
        return ConicResult("unbounded", None, iterations=it, solve_time=solve_time, raw_status=st, extra=extra)
    xv = None if x.value is None else np.array(x.value)
    return ConicResult("failed", xv, iterations=it, solve_time=solve_time, raw_status=st, extra=extra)
