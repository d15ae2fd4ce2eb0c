"""The project's own primal-dual interior-point method for the engine's block data, batched over the
blocks of one shape: every per-block operation of an iteration is one numpy call on a stack of the
blocks of one (size, number of variables) group, so the Python work per iteration does not grow
with the number of blocks (CVXOPT's ``conelp`` loops over its cones in Python: on the Ch. 4 PLF
problems, 293 blocks of at most 6 rows, that loop is 90 % of its time).

The problem, as every back end sees it (``conic.Block``: F0 + sum_k x[idx_k] F_k <= -delta I):

    primal:  minimize c'x  s.t.  S_b = H_b - G_b(x) >= 0,   H_b = -delta_b I - F0_b,
             G_b(x) = sum_k x[idx_b[k]] F_b[k];
    dual:    maximize -sum_b <H_b, Z_b>  s.t.  c + sum_b G_b'(Z_b) = 0,  Z_b >= 0,
             G_b'(Z)_k = <F_b[k], Z>  (added into the entries idx_b).

The method (an infeasible-start primal-dual path-following method, as in SDPT3; Todd, Toh and
Tutuncu, "On the Nesterov-Todd direction in semidefinite programming", SIAM J. Optim. 8, 1998):

* Nesterov-Todd scaling of each block from Cholesky factors S = L1 L1', Z = L2 L2' and the SVD
  L2' L1 = U diag(lam) V':  Q = diag(lam)^-1/2 U' L2' (= R^-1 with R = L1 V diag(lam)^-1/2), so that
  Q S Q' = R' Z R = diag(lam) (the same scaling as CVXOPT's ``W['rti']`` = Q').
* The Newton system for (dx, dS, dZ) with residuals r_p = H - G(x) - S, r_d = c + G'(Z),
      G(dx) + dS = r_p,   G'(dZ) = -r_d,   Q dS Q' + R' dZ R = D,
  reduces to the Schur complement M dx = -r_d - sum_b T_b'(D_b - Q r_p Q'), with
  T_bk = Q F_bk Q' and M_ij = sum_b <T_bi, T_bj> (summed block by block into the variables idx_b,
  as in ``cvxopt.py``; one step of iterative refinement); then R' dZ R = sum_k dx_k T_k + D - Q r_p Q'
  and dS = r_p - G(dx) (the primal equation itself: no error grows in r_p).  Groups of large
  blocks with sparse F_bk (``SPARSE_MIN_SIZE``, ``SPARSE_MAX_DENSITY``) form the same M block by
  block from CSR data (F Q' in nnz s products, then Q (F Q') and the svec Gram matrix by BLAS),
  never store T, and apply it as <T_k, Y> = <F_k, Q' Y Q>, sum_k dx_k T_k = Q G(dx) Q'.  Where the F_bk
  have so few nonzeros that it costs less (``ipm_sparse.per_variable_pays``: seed 002's 174-row closed-loop LMI,
  about 24 nonzeros per F_bk; not Thm 5.8's 24-row ones), M is formed per variable instead
  (Fujisawa, Kojima and Nakata 1997): W F_k W with W = Q'Q from F_k's nonzeros, M_kl = <F_l, W F_k W>.
  D solves lam o D = rhs (o the symmetrized product): D_ij = 2 rhs_ij / (lam_i + lam_j).
* Mehrotra's predictor-corrector: the affine direction (rhs = -lam^2), sigma = (mu_aff / mu)^3, the
  corrector rhs = sigma mu I - lam^2 - dS_aff o dZ_aff on the same factorization; separate primal
  and dual steps, a fraction 0.9 + 0.09 min(alpha_p, alpha_d) (SDPT3's) of the way to the
  boundary (largest steps from batched ``eigvalsh``).
* SDPT3's start: x = 0, S_b = eta_b I, Z_b = xi_b I (sizes from the norms of F_bk, H_b and c).
* Stops (CVXOPT's option names; tighter defaults, ``IPM_OPTIONS``): optimal when
  ||r_p|| <= feastol max(1, ||H||), ||r_d|| <= feastol max(1, ||c||) and the gap <S, Z> <= abstol
  or <= reltol |objective|; with no objective (c = 0, a feasibility problem) once ||r_p|| <= feastol
  the steps are pure centring ones (sigma = 1: towards the analytic centre) until x itself meets
  every block with the margin of the engine's check (``_meets``; "failed" after ``CENTRING_STALL``
  such steps without it: a set with no interior at the margins, the next attempt's); infeasible
  when Z / (-<H, Z>) is a Farkas certificate to feastol (||G'(Z)|| <= feastol (-<H, Z>),
  <H, Z> < 0; returned as "failed" with ``extra["weak_certificate"]`` when its backward error, as
  ``certificate.py`` measures it, exceeds ``WEAK_CERTIFICATE``: the chain then leaves the claim to
  the next back end, CVXOPT, whose self-dual embedding finds the certificates of weakly infeasible
  problems); unbounded when x / (-c'x) is a recession direction to feastol.  A Schur
  complement that is not positive definite is regularized by 1e-12 (then 1e-9) of its own
  diagonal; once an iterate meets ``NEAR_OPTIMAL`` of ``cvxopt.py`` a singular Schur complement,
  a block that leaves its cone by rounding, or three steps below 1e-4 end the run with that
  iterate as the optimum (else "failed" with the last one).

Every point and certificate it returns is checked by the engine in numpy like any other back end's.
"""
from __future__ import annotations

import time

import numpy as np

from ..conic import Block, ConicResult, single_thread
from .ipm_sparse import per_variable_pays, per_variable_terms, variable_nonzeros

__all__ = ["solve_ipm", "IPM_OPTIONS"]

#: the options of ``solve_ipm`` and their defaults (CVXOPT's names; 10-100x tighter than CVXOPT's
#: defaults: without the embedding's extra accuracy, LQR's gains need them to 1e-4);
#: ``refinement`` and ``on_singular`` are CVXOPT's and accepted without effect (a caller's options
#: for the route "auto" go to every attempt of it)
IPM_OPTIONS = {"abstol": 1e-9, "reltol": 1e-8, "feastol": 1e-8, "maxiters": 100}
_CVXOPT_ONLY = ("refinement", "on_singular", "show_progress")
#: an infeasibility claim whose certificate has a larger backward error is returned as "failed"
#: (``extra["weak_certificate"]``): the engine's check accepts 1e-9 after its refinement
WEAK_CERTIFICATE = 1e-6
#: a feasibility run whose x meets no block's margin after this many centring steps stops ("failed"):
#: in the full seed report every run that ends at such an x needs 1-4 of them, and the 15 that never
#: get there spent 21-82 each (Step 4 of Algorithm 4.2 at levels on the edge of feasibility)
CENTRING_STALL = 10
#: a group of blocks of at least this size whose F_bk have at most this fraction of nonzeros takes
#: the sparse Schur path (``_Group``): Thm 5.8's vertex LMIs (24-28 rows, 256-260 variables) have
#: about 10 nonzeros per F_bk of 576-784 entries
SPARSE_MIN_SIZE = 16
SPARSE_MAX_DENSITY = 0.05


class _Group:
    """The blocks of one (size s, number of variables K) shape, stacked: F (g, K, s, s), H (g, s, s),
    idx (g, K), and the scatter positions of their variable pairs in the n x n Schur complement
    (or, for large sparse blocks, ``sparse``: the CSR data of ``_init_sparse``)."""

    def __init__(self, members: list[int], blocks: list[Block], n: int):
        b0 = blocks[members[0]]
        self.members = members
        self.s, self.K, self.g = b0.size, b0.idx.size, len(members)
        self.F = np.stack([blocks[i].F for i in members])
        self.Fm = self.F.reshape(self.g, self.K, self.s * self.s)
        self.H = np.stack([-blocks[i].delta * np.eye(self.s) - blocks[i].F0 for i in members])
        self.idx = np.stack([blocks[i].idx for i in members])
        self.Fnorm = np.sqrt(np.einsum("gkij,gkij->gk", self.F, self.F))        # ||F_bk||_F
        self.F0norm = np.array([np.linalg.norm(blocks[i].F0) for i in members])
        self.flat = self.idx.reshape(-1)
        r, q = np.tril_indices(self.s)
        self.tri, self.w = r * self.s + q, np.where(r == q, 1.0, np.sqrt(2.0))
        g, K, s = self.g, self.K, self.s
        self.sparse = bool(s >= SPARSE_MIN_SIZE and np.count_nonzero(self.F) <= SPARSE_MAX_DENSITY * self.F.size)
        if self.sparse:
            self._init_sparse(r, q, n)
            return
        self.hpos = (self.idx[:, :, None] * n + self.idx[:, None, :]).reshape(-1)
        # every block of the group on the same variables (the PLF vertex LMIs): one product for M
        self.shared = bool(np.all(self.idx == self.idx[0])) and np.unique(self.idx[0]).size == self.K
        self.ix = np.ix_(self.idx[0], self.idx[0])
        # work arrays of the Schur complement, reused every iteration (fresh megabyte arrays each
        # iteration cost page faults: 2-4x the products themselves)
        self.Fv = self.F.reshape(g, K * s, s)
        self.bX, self.bXt, self.bT = np.empty((g, K * s, s)), np.empty((g, K, s, s)), np.empty((g, K * s, s))
        self.bTv = np.empty((g, K, self.tri.size))
        self.bH = None if self.shared else np.empty((g, K, K))

    def _init_sparse(self, r, q, n):
        """The sparse path's data: per block the CSR matrix of rows (a, k) = row a of F_bk, so that
        F Q' = [F_b1 Q' ... F_bK Q'] as one (s, K s) matrix; G and G' of the whole group as one CSR
        matrix (g s s, n) and its transpose; the blocks grouped by their variable lists (the Schur
        terms of a list are summed before they go into M).  The dense F is dropped."""
        from scipy.sparse import coo_matrix, csr_matrix

        g, K, s = self.g, self.K, self.s
        # one scan of the group's data (a boolean mask's flat indices: 5x np.nonzero of the 3-d float
        # array, and the per-block dense-to-CSR scans it replaces), in row-major order: block, variable, entry
        flat = np.flatnonzero(self.Fm.reshape(-1) != 0)
        gi, rest = np.divmod(flat, K * s * s)
        ki, ei = np.divmod(rest, s * s)
        vals = self.Fm.reshape(-1)[flat]
        a, b = np.divmod(ei, s)
        cut = np.searchsorted(gi, np.arange(g + 1))
        # block j's rows (a, k) = row a of F_jk, each row's columns increasing (the CSR of the dense rows)
        self.Fp = [csr_matrix((vals[lo:hi], (a[lo:hi] * K + ki[lo:hi], b[lo:hi])), shape=(s * K, s))
                   for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist())]
        self.SG = coo_matrix((vals, (gi * (s * s) + ei, self.idx[gi, ki])),
                             shape=(g * s * s, n)).tocsr()     # (repeated variables: entries summed)
        self.SGt = self.SG.T.tocsr()
        self.F = self.Fm = None
        lists: dict[tuple, list[int]] = {}
        for j, row in enumerate(self.idx.tolist()):
            lists.setdefault(tuple(row), []).append(j)
        self.lists = [(js, np.ix_(np.array(key), np.array(key)), len(set(key)) == K) for key, js in lists.items()]
        self.r, self.q = r, q
        per_k = np.bincount(gi * K + ki, minlength=g * K).reshape(g, K)     # nonzeros of each F_jk
        self.nz = ([variable_nonzeros(ki[lo:hi], a[lo:hi], b[lo:hi], vals[lo:hi], K)
                    for lo, hi in zip(cut[:-1].tolist(), cut[1:].tolist())]
                   if per_variable_pays(per_k, s, K) else None)

    def schur_into(self, Q, M):
        """T_bk = Q F_bk Q' of the group's blocks (g, K, s*s; a work array) and their terms of M (n x n);
        on the sparse path the terms alone (None: ``_step`` then applies T through G and G')."""
        g, K, s = self.g, self.K, self.s
        if self.sparse:
            return self._schur_sparse(Q, M)
        Qt = np.swapaxes(Q, 1, 2)
        np.matmul(self.Fv, Qt, out=self.bX)                                      # F_k Q'
        np.copyto(self.bXt, np.swapaxes(self.bX.reshape(g, K, s, s), 2, 3))       # (F_k Q')' = Q F_k
        np.matmul(self.bXt.reshape(g, K * s, s), Qt, out=self.bT)                # Q F_k Q'
        T = self.bT.reshape(g, K, s * s)
        np.take(T, self.tri, axis=2, out=self.bTv)                               # svec: <A, B> = svec(A) svec(B)
        self.bTv *= self.w
        if self.shared:
            M[self.ix] += np.tensordot(self.bTv, self.bTv, axes=([0, 2], [0, 2]))
        else:
            np.matmul(self.bTv, np.swapaxes(self.bTv, 1, 2), out=self.bH)
            M += np.bincount(self.hpos, self.bH.reshape(-1), minlength=M.size).reshape(M.shape)
        return T

    def _schur_sparse(self, Q, M):
        """M_ij += sum_b <T_bi, T_bj> block by block: F Q' from the sparse F (nnz s products), then
        T = Q (F Q') as one (s, s) x (s, K s) product, its svec rows and their Gram matrix (syrk)."""
        K, s, r, q, w = self.K, self.s, self.r, self.q, self.w[:, None]
        for js, ix, unique in self.lists:
            acc = None
            for j in js:
                Qj = Q[j]
                if self.nz is not None:
                    H = per_variable_terms(self.nz[j], Qj.T @ Qj, K)
                else:
                    X = self.Fp[j] @ Qj.T                          # rows (a, k): (F_k Q')[a, :]
                    T = (Qj @ X.reshape(s, K * s)).reshape(s, K, s)   # T[:, k, :] = Q F_k Q'
                    A = T[r, :, q]                                 # (t, K): svec(T_k) in column k
                    A *= w
                    H = A.T @ A
                if acc is None:
                    acc = H
                else:
                    acc += H
            if unique:
                M[ix] += acc
            else:                                              # a variable twice in the list
                np.add.at(M, ix, acc)
        return None

    def G(self, x):
        """G_b(x) of every block of the group, (g, s, s)."""
        if self.sparse:
            return (self.SG @ x).reshape(self.g, self.s, self.s)
        return (x[self.idx][:, None, :] @ self.Fm).reshape(self.g, self.s, self.s)

    def Gt(self, Z, n):
        """sum over the group's blocks of G_b'(Z_b), an n-vector."""
        if self.sparse:
            return self.SGt @ Z.reshape(-1)
        v = self.Fm @ Z.reshape(self.g, self.s * self.s, 1)
        return np.bincount(self.flat, v.reshape(-1), minlength=n)


def _ip(A, B) -> float:
    return float(np.einsum("gij,gij->", A, B))


def _sym(A):
    return 0.5 * (A + np.swapaxes(A, 1, 2))


def _min_eig(A) -> float:
    """The smallest eigenvalue over a stack of symmetric matrices."""
    if A.shape[1] == 1:
        return float(A.min())
    return float(np.linalg.eigvalsh(A)[:, 0].min())


def _max_step(lam_isqrt, dX) -> float:
    """The largest alpha with diag(lam) + alpha dX >= 0 for every block (inf if none limits it)."""
    w = lam_isqrt[:, :, None] * dX * lam_isqrt[:, None, :]
    if not np.all(np.isfinite(w)):
        raise np.linalg.LinAlgError("step direction not finite")
    e = _min_eig(w)
    return np.inf if e >= 0 else -1.0 / e


def _cholesky(M):
    """Cholesky factor of the Schur complement (LAPACK potrf), regularized when it is not
    positive definite; returns (factor, regularization used)."""
    from scipy.linalg.lapack import dpotrf
    L, info = dpotrf(M, lower=1, overwrite_a=0, clean=0)
    if info == 0:
        return L, 0.0
    # relative to each variable's own diagonal entry (their sizes span many decades: a shift scaled
    # by the largest entry swamps the small ones, and the dual residual then grows)
    d = np.diag(M)
    d = np.maximum(d, 1e-14 * max(float(d.max()), 1e-300))
    for reg in (1e-12, 1e-9):
        L, info = dpotrf(M + np.diag(reg * d), lower=1, overwrite_a=0, clean=0)
        if info == 0:
            return L, reg
    raise np.linalg.LinAlgError("Schur complement not positive definite even regularized")


def _cho_solve(L, b):
    from scipy.linalg.lapack import dpotrs
    u, info = dpotrs(L, b, lower=1, overwrite_b=0)
    if info != 0:
        raise ValueError(f"illegal value in argument {-info} of potrs")
    return u


def _groups(blocks: list[Block], n: int) -> list[_Group]:
    keys: dict[tuple, list[int]] = {}
    for i, b in enumerate(blocks):
        keys.setdefault((b.size, b.idx.size), []).append(i)
    return [_Group(m, blocks, n) for _, m in sorted(keys.items())]


def solve_ipm(blocks: list[Block], c: np.ndarray, **opts) -> ConicResult:
    """Solve the block LMI problem (module docstring); ``opts``: ``IPM_OPTIONS``."""
    unknown = set(opts) - set(IPM_OPTIONS) - set(_CVXOPT_ONLY)
    if unknown:
        raise ValueError(f"unknown option(s) of the IPM back end: {sorted(unknown)}; "
                         f"it takes {sorted(IPM_OPTIONS)}")
    o = {**IPM_OPTIONS, **{k: v for k, v in opts.items() if k in IPM_OPTIONS}}
    t0 = time.perf_counter()
    # a diverging run overflows before it is stopped (below): the iterates are checked, not warned about
    with single_thread(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        res = _run(blocks, np.asarray(c, dtype=float), float(o["abstol"]), float(o["reltol"]),
                   float(o["feastol"]), int(o["maxiters"]))
    res.solve_time = time.perf_counter() - t0
    return res


def _run(blocks, c, abstol, reltol, feastol, maxiters) -> ConicResult:
    n = c.size
    groups = _groups(blocks, n)
    N = sum(g.s * g.g for g in groups)
    hnorm = max(1.0, np.sqrt(sum(_ip(g.H, g.H) for g in groups)))
    cnorm = max(1.0, float(np.linalg.norm(c)))
    feasibility = not np.any(c)

    def schur(Qs):
        """T_bk = Q F_bk Q' per group (g, K, s*s) and the Schur complement M_ij = sum <T_bi, T_bj>."""
        M = np.zeros((n, n))
        return M, [g.schur_into(Q, M) for g, Q in zip(groups, Qs)]

    # SDPT3's start (Toh, Todd, Tutuncu 1999): x = 0, S_b = eta_b I, Z_b = xi_b I, with
    # eta_b = max(10, sqrt(s), max_k ||F_bk||, ||H_b||), xi_b = max(10, sqrt(s), s max_k (1 + |c_k|) / (1 + ||F_bk||))
    x = np.zeros(n)
    S, Z = [], []
    for g in groups:
        fn = g.Fnorm
        floor = max(10.0, np.sqrt(g.s))
        xi = np.maximum(floor, g.s * ((1.0 + np.abs(c[g.idx])) / (1.0 + fn)).max(axis=1))
        eta = np.maximum(floor, np.maximum(fn.max(axis=1), np.sqrt(np.einsum("gij,gij->g", g.H, g.H))))
        S.append(eta[:, None, None] * np.eye(g.s))
        Z.append(xi[:, None, None] * np.eye(g.s))

    status, it, detail, reg_used = "failed", 0, "", 0.0
    n_centring = 0
    info, best, slow = {}, None, 0
    for it in range(maxiters + 1):
        rp = [g.H - g.G(x) - A for g, A in zip(groups, S)]
        gtz = sum(g.Gt(B, n) for g, B in zip(groups, Z))      # G'(Z)
        rd = c + gtz
        gap = sum(_ip(A, B) for A, B in zip(S, Z))
        pcost = float(c @ x)
        hz = sum(_ip(g.H, B) for g, B in zip(groups, Z))
        pres = np.sqrt(sum(_ip(A, A) for A in rp)) / hnorm
        dres = float(np.linalg.norm(rd)) / cnorm
        relgap = gap / -pcost if pcost < 0 else (gap / -hz if hz < 0 else np.inf)
        info = {"primal objective": pcost, "dual objective": -hz, "gap": gap, "relative gap": relgap,
                "primal infeasibility": pres, "dual infeasibility": dres, "iteration": it}
        centring = feasibility and pres <= feastol
        if pres <= feastol and (dres <= feastol and (gap <= abstol or relgap <= reltol)
                                or centring and _meets(groups, x)):
            status = "optimal"         # with no objective: the first iterate x that meets every block
            break
        if _near_optimal(info):
            best = (x.copy(), [B.copy() for B in Z], dict(info))
        if hz < 0 and float(np.linalg.norm(gtz)) <= feastol * -hz:
            status = "infeasible"
            Z = [B / -hz for B in Z]
            break
        if pcost < 0 and float(np.abs(x).max()) > 1e8 and _recedes(groups, x, feastol * -pcost):
            status = "unbounded"
            break
        n_centring += centring          # (a certificate or a recession direction above wins)
        if n_centring > CENTRING_STALL:
            detail = (f"centring stalled: no iterate meets every block after {CENTRING_STALL} centring steps "
                      f"(iteration {it}; a feasible set without interior at the blocks' margins)")
            break
        if it == maxiters:
            detail = "iteration limit"
            break
        if not (np.isfinite(gap) and np.isfinite(hz) and np.isfinite(pres) and np.isfinite(dres)) \
                or max(abs(gap), abs(hz), float(np.abs(x).max(initial=0.0))) > 1e30:
            detail = f"diverged at iteration {it}"
            break
        try:
            out = _step(groups, n, N, schur, x, S, Z, rp, rd, gap, best is not None, centring)
        except (np.linalg.LinAlgError, FloatingPointError, ValueError) as exc:
            detail = f"{type(exc).__name__} at iteration {it}: {exc}"
            break
        if out is None:
            detail = f"singular Schur complement at iteration {it}"
            break
        x, S, Z, ap, ad, reg = out
        reg_used = max(reg_used, reg)
        slow = slow + 1 if max(ap, ad) < 1e-4 else 0
        if slow >= 3:
            detail = f"no progress (steps below 1e-4) at iteration {it}"
            break

    def duals(Zs):
        out = [None] * len(blocks)
        for g, B in zip(groups, Zs):
            for j, i in enumerate(g.members):
                out[i] = np.array(B[j])
        return out

    raw = status if not reg_used else f"{status} (regularized Schur complement, {reg_used:g})"
    if status == "failed" and best is not None:
        x, Z, info = best
        status = "optimal"
        raw = f"optimal ({detail or 'stopped'}; iterate {info['iteration']}, relative gap {info['relative gap']:.1e})"
    common = dict(iterations=it, extra={"ipm": info})
    if status == "optimal":
        return ConicResult("optimal", x, duals=duals(Z), objective=float(c @ x), raw_status=raw, **common)
    if status == "infeasible":
        be = _backward_error(groups, Z, n)
        if be > WEAK_CERTIFICATE:
            # the engine refines a certificate by orders of magnitude at most: this one would fail its
            # check (and the search for a better one costs more than the next solver's own claim)
            return ConicResult("failed", None, duals=duals(Z), raw_status=f"weak infeasibility certificate "
                               f"(backward error {be:.1e})", extra={**common["extra"], "weak_certificate": True},
                               iterations=it)
        return ConicResult("infeasible", None, duals=duals(Z), raw_status=raw, **common)
    if status == "unbounded":
        return ConicResult("unbounded", None, raw_status=raw, **common)
    return ConicResult("failed", x, duals=duals(Z), raw_status=detail or raw, detail=detail or raw, **common)



def _step(groups, n, N, schur, x, S, Z, rp, rd, gap, stop_if_singular, centring=False):
    """One predictor-corrector step from (x, S, Z): the new iterate and the steps taken,
    (x, S, Z, alpha_p, alpha_d, regularization), or None when the Schur complement is singular
    and ``stop_if_singular`` (a near-optimal iterate is kept).  LinAlgError when a block left its
    cone or a direction is not finite."""
    # Nesterov-Todd scaling of every block: Q S Q' = R' Z R = diag(lam)
    Qs, lams = [], []
    for A, B in zip(S, Z):
        L1, L2 = np.linalg.cholesky(A), np.linalg.cholesky(B)
        L2t = np.swapaxes(L2, 1, 2)
        U, lam, _ = np.linalg.svd(L2t @ L1)
        Qs.append((1.0 / np.sqrt(lam))[:, :, None] * (np.swapaxes(U, 1, 2) @ L2t))
        lams.append(lam)
    M, Ts = schur(Qs)
    Lm, reg = _cholesky(M)
    if reg and stop_if_singular:
        return None
    Qrp = [Q @ r @ np.swapaxes(Q, 1, 2) for Q, r in zip(Qs, rp)]
    isqs = [1.0 / np.sqrt(lam) for lam in lams]
    Ls = [lam[:, :, None] * np.eye(lam.shape[1]) for lam in lams]           # diag(lam) per block

    def direction(Ds):
        """(dx, dS, Q dS Q', R' dZ R, the largest primal and dual steps) for the scaled rhs D."""
        # <T_k, Y> = <F_k, Q' Y Q> and sum_k dx_k T_k = Q G(dx) Q' where T was not formed (sparse path)
        rhs = -rd - sum(np.bincount(g.flat, (T @ (D - q).reshape(g.g, -1, 1)).reshape(-1), minlength=n)
                        if T is not None else g.Gt(np.swapaxes(Q, 1, 2) @ (D - q) @ Q, n)
                        for g, T, D, q, Q in zip(groups, Ts, Ds, Qrp, Qs))
        dx = _cho_solve(Lm, rhs)
        dx += _cho_solve(Lm, rhs - M @ dx)          # one step of iterative refinement
        if not np.all(np.isfinite(dx)):
            raise np.linalg.LinAlgError("direction not finite")
        dZt = [((dx[g.idx][:, None, :] @ T).reshape(g.g, g.s, g.s) if T is not None
                else Q @ g.G(dx) @ np.swapaxes(Q, 1, 2)) + D - q
               for g, T, D, q, Q in zip(groups, Ts, Ds, Qrp, Qs)]
        # dS from the primal equation itself (G(dx) + dS = r_p to rounding), then scaled
        dS = [r - g.G(dx) for g, r in zip(groups, rp)]
        dSt = [Q @ A @ np.swapaxes(Q, 1, 2) for Q, A in zip(Qs, dS)]
        ap = min(_max_step(i, _sym(A)) for i, A in zip(isqs, dSt))
        ad = min(_max_step(i, _sym(B)) for i, B in zip(isqs, dZt))
        return dx, dS, dSt, dZt, ap, ad

    mu = gap / N
    if centring:
        # a pure centring step (sigma = 1): lam o D = mu I - lam^2
        rhs = [(mu - lam ** 2)[:, :, None] / lam[:, :, None] * np.eye(lam.shape[1]) for lam in lams]
    else:
        # predictor (affine) direction: lam o D = -lam^2, D = -diag(lam)
        _, _, dSt, dZt, ap, ad = direction([-L for L in Ls])
        ap, ad = min(1.0, ap), min(1.0, ad)
        mu_aff = sum(_ip(L + ap * A, L + ad * B) for L, A, B in zip(Ls, dSt, dZt)) / N
        sigma = min(1.0, max(0.0, mu_aff / mu)) ** 3 if mu > 0 else 0.0
        # corrector: lam o D = sigma mu I - lam^2 - dS_aff o dZ_aff, on the same factorization
        rhs = []
        for L, lam, A, B in zip(Ls, lams, dSt, dZt):
            AB = A @ B
            r = sigma * mu * np.eye(lam.shape[1]) - L * lam[:, :, None] - 0.5 * (AB + np.swapaxes(AB, 1, 2))
            rhs.append(2.0 * r / (lam[:, :, None] + lam[:, None, :]))
    dx, dS, _, dZt, ap, ad = direction(rhs)
    gam = 0.9 + 0.09 * min(ap, ad, 1.0)            # SDPT3's step-length factor
    ap, ad = min(1.0, gam * ap), min(1.0, gam * ad)
    x = x + ap * dx
    S = [_sym(A + ap * dA) for A, dA in zip(S, dS)]
    Z = [_sym(B + ad * (np.swapaxes(Q, 1, 2) @ dB @ Q)) for B, Q, dB in zip(Z, Qs, dZt)]
    return x, S, Z, ap, ad, reg

def _near_optimal(info: dict) -> bool:
    """``cvxopt.NEAR_OPTIMAL`` on an iterate (``info`` has CVXOPT's result keys), its primal
    residual within the same 1e-5 too."""
    from .cvxopt import NEAR_OPTIMAL, _relative_gap
    return (info["dual infeasibility"] <= NEAR_OPTIMAL["dual infeasibility"]
            and info["primal infeasibility"] <= NEAR_OPTIMAL["dual infeasibility"]
            and _relative_gap(info) <= NEAR_OPTIMAL["relative gap"])


def _backward_error(groups, Z, n) -> float:
    """The backward error of a candidate Farkas certificate Z as the engine measures it
    (``certificate.py``): max_k |sum_b <F_bk, Z_b>| / sum_b ||F_bk|| ||Z_b||."""
    r = np.zeros(n)
    scale = np.zeros(n)
    for g, B in zip(groups, Z):
        r += g.Gt(B, n)
        zn = np.sqrt(np.einsum("gij,gij->g", B, B))
        scale += np.bincount(g.flat, (g.Fnorm * zn[:, None]).reshape(-1), minlength=n)
    used = scale > 0
    return float(np.max(np.abs(r[used]) / scale[used], initial=0.0))


def _meets(groups, x) -> bool:
    """Whether x itself meets every block with the margin the engine's numpy check asks for,
    lambda_min(H_b - G_b(x)) >= (K + 1) eps size_b, size_b = ||F0_b|| + sum_k |x_k| ||F_bk||
    (``verify.check``: the rounding bound of F_b(x)'s entries; the margins delta_b are in H_b)."""
    eps = float(np.finfo(float).eps)
    for g in groups:
        size = g.F0norm + (np.abs(x[g.idx]) * g.Fnorm).sum(axis=1)
        if not np.all(np.linalg.eigvalsh(_sym(g.H - g.G(x)))[:, 0] >= (g.K + 1) * eps * size):
            return False
    return True


def _recedes(groups, x, tol) -> bool:
    """Whether G(x) <= tol I in every block (x, with c'x < 0, is then a direction of unboundedness)."""
    return all((float(A.max()) if g.s == 1 else float(np.linalg.eigvalsh(_sym(A))[:, -1].max())) <= tol
               for g, A in ((g, g.G(x)) for g in groups))
