"""CVXOPT's cone solver with a structured KKT step (or its generic one); see the package docstring."""
from __future__ import annotations

import time

import numpy as np

from ..conic import Block, ConicResult, single_thread

__all__ = ["solve_cvxopt"]


def solve_cvxopt(blocks: list[Block], c: np.ndarray, *, structured: bool = True, **opts) -> ConicResult:
    """CVXOPT conelp; ``opts``: abstol, reltol, feastol, maxiters, refinement (CVXOPT's defaults),
    and ``on_singular`` (ours): what a singular Schur complement that ends the run away from the
    optimum (``NEAR_OPTIMAL``) leads to -- "rerun" (default: the run again with the minimal
    regularization), "return" (the iterate, status "failed", ``extra["singular_stop"]``: phase 1
    checks its dual as a certificate first) or "regularize" (regularized from the start: that rerun).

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
    on_singular = opts.pop("on_singular", "rerun")
    if on_singular not in ("rerun", "return", "regularize"):
        raise ValueError(f"on_singular must be 'rerun', 'return' or 'regularize', got {on_singular!r}")
    options = {"show_progress": False}
    options.update(opts)

    # singular Schur complements met; regularize them (from the start with on_singular="regularize")
    singular, regularize = [0], [on_singular == "regularize"]
    stalled = False             # a singular Schur complement ended the run away from the optimum
    if structured:
        groups = []      # (first block, last block + 1, s, offset, idx (g, K), Fm (g, K, s*s), F (g, K, s, s))
        scatter = []     # per group: (idx flattened, its pairs' flat positions in H)
        i0 = 0
        while i0 < len(bl):
            i1 = i0
            key = (bl[i0].size, bl[i0].idx.size)
            while i1 < len(bl) and (bl[i1].size, bl[i1].idx.size) == key:
                i1 += 1
            s = key[0]
            F = np.stack([b.F for b in bl[i0:i1]])
            idx = np.stack([b.idx for b in bl[i0:i1]])
            groups.append((i0, i1, s, int(offs[i0]), idx, F.reshape(i1 - i0, key[1], s * s), F))
            # the scatter indices of the group's variables into x and into H (n x n), made once
            scatter.append((idx.reshape(-1), (idx[:, :, None] * n + idx[:, None, :]).reshape(-1)))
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
                for g, (flat, _) in zip(groups, scatter):
                    i0, i1, s, o, idx, Fm, _ = g
                    Z = symz(xv, g).reshape(i1 - i0, s * s, 1)
                    out += np.bincount(flat, (Fm @ Z).reshape(-1), minlength=n)
            if beta:
                yv *= beta
                yv += alpha * out
            else:
                yv[:] = alpha * out

        def kktsolver(W):
            H = np.zeros(n * n)
            Ts, Rs = [], []
            for g, (_, hpos) in zip(groups, scatter):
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
                H += np.bincount(hpos, HH.reshape(-1), minlength=n * n)
                Ts.append(T)
                Rs.append((R, RT))
            H = H.reshape(n, n)
            # LAPACK's potrf / potrs called directly: what scipy's cho_factor / cho_solve call, less
            # their per-call checks (hundreds of calls a solve)
            L, info = potrf(H, lower=1, overwrite_a=0, clean=0)
            if info != 0:
                singular[0] += 1
                if not regularize[0]:
                    # CVXOPT ends the solve and returns the current iterate ("singular KKT matrix")
                    raise ArithmeticError(f"Schur complement not positive definite (potrf info {info})")
                # rank-deficient Schur complement (a variable the blocks barely touch): regularize
                # minimally rather than abandon the solve
                L, info = potrf(H + 1e-12 * max(1.0, np.abs(H).max()) * np.eye(n), lower=1, overwrite_a=0, clean=0)
                if info != 0:
                    raise ArithmeticError(f"Schur complement not positive definite (potrf info {info})")

            def solve(x, y, z):
                xv, zv = np.asarray(x)[:, 0], np.asarray(z)[:, 0]
                rhs = xv.copy()
                Vs = []
                for g, T, (R, RT), (flat, _) in zip(groups, Ts, Rs, scatter):
                    i0, i1, s, o, idx, *_ = g
                    V = (RT @ symz(zv, g) @ R).reshape(i1 - i0, s * s)        # W^-T bz
                    Vs.append(V)
                    rhs += np.bincount(flat, (T @ V[:, :, None]).reshape(-1), minlength=n)
                u, info = potrs(L, rhs, lower=1, overwrite_b=0)
                if info != 0:
                    raise ValueError(f"illegal value in argument {-info} of potrs")
                xv[:] = u
                for g, T, V in zip(groups, Ts, Vs):
                    i0, i1, s, o, idx, *_ = g
                    zv[o:o + (i1 - i0) * s * s] = ((u[idx][:, None, :] @ T)[:, 0] - V).reshape(-1)
            return solve

        from scipy.linalg.lapack import dpotrf as potrf
        from scipy.linalg.lapack import dpotrs as potrs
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
            while True:
                try:
                    if kkt is not None:
                        sol = solvers.conelp(cvxopt.matrix(c.astype(float)), Garg, cvxopt.matrix(h), dims,
                                             kktsolver=kkt)
                    else:
                        sol = solvers.conelp(cvxopt.matrix(c.astype(float)), Garg, cvxopt.matrix(h), dims)
                except (ValueError, ArithmeticError):
                    if not singular[0] or regularize[0]:
                        raise
                    regularize[0] = True        # singular at CVXOPT's starting point: no iterate, the rerun
                    continue
                if not singular[0] or regularize[0] or _near_optimal(sol):
                    break
                if on_singular == "return":     # the caller checks the iterate (a phase-1 dual) first
                    stalled = True
                    break
                # a singular Schur complement ended the run away from the optimum: run again, regularized
                regularize[0] = True
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return ConicResult("failed", None, solve_time=time.perf_counter() - t0, raw_status="error",
                           detail=f"{type(exc).__name__}: {exc}")
    finally:
        solvers.options.clear()
        solvers.options.update(old)
    dt = time.perf_counter() - t0
    st = sol["status"]
    if st == "unknown" and singular[0] and not regularize[0] and not stalled:     # ended near the optimum
        st = "optimal"
        sol["status"] = "optimal (singular KKT, relative gap %.1e)" % _relative_gap(sol)
    it = sol.get("iterations")
    def duals_of(z):
        z = np.array(z).reshape(-1)
        duals = [None] * len(blocks)
        for k, (s, o0, o1) in enumerate(zip(sizes, offs[:-1], offs[1:])):
            duals[order[k]] = _sym_lower(z[o0:o1].reshape(s, s, order="F"))
        return duals

    if st == "optimal":
        x = np.array(sol["x"]).reshape(-1)
        return ConicResult("optimal", x, duals=duals_of(sol["z"]), iterations=it, solve_time=dt,
                           raw_status=sol["status"],
                           objective=float(c @ x))
    if st == "primal infeasible":
        return ConicResult("infeasible", None, duals=duals_of(sol["z"]), iterations=it, solve_time=dt, raw_status=st)
    if st == "dual infeasible":
        return ConicResult("unbounded", None, iterations=it, solve_time=dt, raw_status=st)
    x = None if sol.get("x") is None else np.array(sol["x"]).reshape(-1)
    z = None if sol.get("z") is None else duals_of(sol["z"])     # the last dual iterate: a candidate certificate
    return ConicResult("failed", x, duals=z, iterations=it, solve_time=dt,
                       raw_status=st + (" (singular KKT)" if stalled else ""), extra={"singular_stop": stalled},
                       detail=f"primal infeasibility {sol.get('primal infeasibility')}, "
                              f"dual infeasibility {sol.get('dual infeasibility')}, gap {sol.get('gap')}")


#: when a singular Schur complement ends CVXOPT's iterations ("singular KKT matrix"), the iterate
#: is accepted as the optimum if the difference of the primal and dual objectives and the
#: complementarity s'z are both at most ``relative gap`` * |dual objective| and the dual residual
#: is at most ``dual infeasibility`` (the engine states optima to 1e-4 relative).  Its primal
#: point x is verified in numpy like every other, so CVXOPT's primal residual (of its slack s,
#: not of x) is not asked for.
NEAR_OPTIMAL = {"relative gap": 5e-5, "dual infeasibility": 1e-5}


def _relative_gap(sol: dict) -> float:
    """max(|primal - dual objective|, s'z) / |dual objective| of CVXOPT's result (inf if undefined)."""
    p, d, gap = sol.get("primal objective"), sol.get("dual objective"), sol.get("gap")
    if p is None or d is None or gap is None or not np.isfinite(p - d) or not np.isfinite(gap):
        return float("inf")
    num = max(abs(p - d), abs(gap))
    return num / abs(d) if d != 0 else (0.0 if num == 0 else float("inf"))


def _near_optimal(sol: dict) -> bool:
    """Whether CVXOPT's result ``sol`` (status "unknown") meets ``NEAR_OPTIMAL``."""
    dres = sol.get("dual infeasibility")
    return (sol.get("x") is not None and dres is not None and dres <= NEAR_OPTIMAL["dual infeasibility"]
            and _relative_gap(sol) <= NEAR_OPTIMAL["relative gap"])


def _sym_lower(M: np.ndarray) -> np.ndarray:
    """Symmetric matrix from the lower triangle of M (BLAS 'L' storage)."""
    L = np.tril(M)
    return L + np.tril(M, -1).T
