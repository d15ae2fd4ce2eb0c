"""Infeasibility certificates checked in numpy (the dual side of ``verify.py``).

For LMIs  F_b(x) = F_b0 + sum_k x_k F_bk  whose numpy check (``verify``) asks
lambda_max(F_b(x)) <= theta_b  (theta_b = -delta_b/2 for a strict LMI, +tol*scale for a non-strict
one), a *Farkas certificate* is a set of matrices Z_b >= 0 (normalized: sum_b tr Z_b = 1) with

    value     v   = sum_b <F_b0 - theta_b I, Z_b>  >  0,
    residual  r_k = sum_b <F_bk, Z_b>              =  0   for every scalar variable x_k.

Then for every x, sum_b <F_b(x) - theta_b I, Z_b> = v + r'x > 0, while a point that passed the check
would make the left side <= 0: no point passes it.  In double precision r is never exactly 0, so a
certificate is accepted when

* Z_b >= 0 (eigenvalues; after the refinement below only rounding-level negatives are clipped),
* v >= VALUE_REL * sum_b ||F_b0 - theta_b I||_2 tr Z_b (a relative margin, far above rounding),
* its *backward error* max_k |r_k| / c_k, c_k = sum_b ||F_bk||_F ||Z_b||_F, is at most
  RESIDUAL_REL = 1e-9: then Z is an exact certificate for coefficient matrices F_bk moved by at
  most that fraction of their norms (subtract r_k ||F_bk|| ||Z_b|| / c_k * Z_b / ||Z_b||^2 from
  each), i.e. the LMIs are infeasible up to a perturbation of the data 100 times below the
  tolerance (tol = 1e-7 relative) with which the numpy check accepts non-strict LMIs.  Refined
  certificates of the tests reach 1e-16 to 1e-12; the false claims of badly scaled problems have
  backward errors of 0.5 to 1.

Both tests are invariant under any scaling of the variables and of the LMIs, so the verdict does
not depend on the units of the data.  The certificate also bounds the solutions of the given data:
a passing point x has sum_k |r_k x_k| >= v, so some variable's terms |x_k| c_k exceed
R * (v / v_relative) with the *radius* R = v_relative / sum_k |r_k| / c_k -- any solution would
need terms R times the size of the data (reported: 1e8 to 1e15 for the certificates of the tests).
The verdict is a backward one, as it must be in double
precision: a problem whose only solutions need, e.g., a Lyapunov matrix of condition number 1e16
is within rounding of an infeasible one, and may get a certificate in this sense (the data moved
by <= 1e-9 of their norms are infeasible; its radius, below, tells how large any solution of the
given data would have to be); what it never gets is a false verified design.

Solvers return certificates (or, when they stall, dual iterates) that satisfy r = 0 only to their
tolerance, so ``certify`` first *refines* them: with R_b = Z_b^(1/2) it finds the least-norm E
with sum_b <R_b F_bk R_b, E_b> = -r_k (a least-squares solve with the Schur matrix
H_kl = sum_b tr(F_bk Z_b F_bl Z_b), the one an interior-point step uses) and replaces Z_b by
R_b (I + a E_b) R_b, which stays >= 0 for a <= 1 / max(-lambda_min(E_b)).  When that stalls
(singular problems, whose certificates lie on a face of the cone that a direction of the
variables -- an unbounded gain -- makes the dual nearly blind to), the best certificate on the
same support (at most 600 matrix entries) is solved for over an exact null-space basis of
{r = 0} (SVD): within the face of the dual, then on the whole cones, then with a small slack
that gives the interior-point method an interior (the project's IPM, ``backends/ipm.py``; CVXOPT
where the IPM returns no finite point); each result is refined once more.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .conic import Block

__all__ = ["Certificate", "certify", "better_certificate", "VALUE_REL", "RESIDUAL_REL", "EPS"]

EPS = float(np.finfo(float).eps)
#: Relative value margin of an accepted certificate.
VALUE_REL = 1e-9
#: Largest accepted backward error of a certificate (module docstring): 100 x below the check's tol.
RESIDUAL_REL = 1e-9
#: A backward error at rounding level: the refinements stop there.
STRONG = 1e4 * EPS
#: The kernel solve's cone slack (Z_b >= -SLACK I, sum tr Z_b <= 1): an interior for the
#: interior-point method even when every certificate is singular; the clip to Z_b >= 0 then
#: moves the residual by about SLACK.
SLACK = 1e-15


@dataclass(frozen=True)
class Certificate:
    """A Farkas certificate checked in numpy (see the module docstring)."""

    passed: bool
    value: float                 # v = sum <F_b0 - theta_b I, Z_b>, sum tr Z_b = 1
    value_relative: float        # v / sum ||F_b0 - theta_b I||_2 tr Z_b
    value_nonstrict: float       # sum <F_b0, Z_b>: > 0 proves infeasibility without any margin
    backward_error: float        # max_k |r_k| / c_k
    radius: float                # value_relative / sum_k |r_k| / c_k (module docstring)
    min_eig: float               # min_b lambda_min(Z_b) before the final clip
    weights: tuple = ()          # tr Z_b per block (0 for blocks without a dual)
    reason: str = ""
    duals: tuple = ()            # the checked Z_b (None where a block carries none)

    def summary(self) -> str:
        state = "verified" if self.passed else f"NOT verified ({self.reason})"
        return (f"certificate {state}: value {self.value:.3g} (relative {self.value_relative:.2g}), "
                f"backward error {self.backward_error:.2g} (accepted <= {RESIDUAL_REL:.2g}), "
                f"radius {self.radius:.2g}" + (" (a solution of these data, if any, needs terms that many "
                                               "times the data)" if self.passed else ""))

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("passed", "value", "value_relative", "value_nonstrict",
                                              "backward_error", "radius", "min_eig", "reason")}


def _fail(reason, n_blocks=0, **kw) -> Certificate:
    base = dict(passed=False, value=float("nan"), value_relative=float("nan"), value_nonstrict=float("nan"),
                backward_error=float("inf"), radius=0.0, min_eig=float("nan"))
    base.update(kw)
    return Certificate(reason=reason, weights=(0.0,) * n_blocks, **base)


def _sym(Z):
    Z = np.asarray(Z, dtype=float)
    return 0.5 * (Z + Z.T)


def _psd_clip(Z):
    w, V = np.linalg.eigh(Z)
    return (V * np.maximum(w, 0.0)) @ V.T, float(w[0])


def _residual(blocks, Z, n):
    r = np.zeros(n)
    for b, Zb in zip(blocks, Z):
        if b is None or Zb is None or b.idx.size == 0:
            continue
        r += np.bincount(b.idx, np.einsum("kij,ij->k", b.F, Zb), minlength=n)
    return r


def _normalize(Z):
    tot = sum(float(np.trace(Zb)) for Zb in Z if Zb is not None)
    if not tot > 0 or not np.isfinite(tot):
        return None
    return [None if Zb is None else Zb / tot for Zb in Z]


def _schur(blocks, Z, n):
    """R_b = Z_b^(1/2), T_bk = R_b F_bk R_b and H_kl = sum_b <T_bk, T_bl> (the interior-point Schur matrix)."""
    Rs, Ts = [], []
    H = np.zeros((n, n))
    for b, Zb in zip(blocks, Z):
        if b is None or Zb is None or b.idx.size == 0:
            Rs.append(None)
            Ts.append(None)
            continue
        w, V = np.linalg.eigh(Zb)
        R = (V * np.sqrt(np.maximum(w, 0.0))) @ V.T
        T = R @ b.F @ R
        Tm = T.reshape(T.shape[0], -1)
        H[np.ix_(b.idx, b.idx)] += Tm @ Tm.T
        Rs.append(R)
        Ts.append(T)
    return H, Rs, Ts


def _refine(blocks, Z, n, steps=30):
    """Weighted projections of Z onto {r = 0} that keep every Z_b >= 0 (module docstring); the
    step is damped to keep Z_b inside the cone (a <= 0.9 / max(-lambda_min(E_b))), and the iterate
    with the smallest backward error is returned."""
    best, best_b = Z, _backward(blocks, Z, n)
    for _ in range(steps):
        if best_b <= 4 * EPS:
            break
        r = _residual(blocks, Z, n)
        H, Rs, Ts = _schur(blocks, Z, n)
        d = np.sqrt(np.maximum(np.diag(H), 1e-300))
        w, V = np.linalg.eigh(H / d[:, None] / d[None, :])
        keep = w > 1e-14 * max(w[-1], 1e-300)
        lam = (V[:, keep] / w[keep]) @ (V[:, keep].T @ (r / d)) / d
        Es = []
        emin = 0.0
        for b, T in zip(blocks, Ts):
            if T is None:
                Es.append(None)
                continue
            E = _sym(-np.tensordot(lam[b.idx], T, axes=(0, 0)))
            Es.append(E)
            emin = min(emin, float(np.linalg.eigvalsh(E)[0]))
        a = 1.0 if emin >= -0.9 else 0.9 / -emin
        newZ = []
        for Zb, R, E in zip(Z, Rs, Es):
            newZ.append(Zb if E is None else _sym(R @ (np.eye(R.shape[0]) + a * E) @ R))
        Z = _normalize(newZ)
        if Z is None:
            break
        bz = _backward(blocks, Z, n)
        if bz < best_b:
            best, best_b = Z, bz
    return best


def _svec_basis(s: int):
    """Orthonormal basis of the symmetric s x s matrices: (rows, cols, weights) of svec."""
    r, c = np.triu_indices(s)
    return r, c, np.where(r == c, 1.0, np.sqrt(2.0))


def _face_blocks(blocks, Z, supp, face_rel):
    """Blocks restricted to the face of Z: F_bk -> U_b' F_bk U_b with U_b the eigenvectors of
    Z_b above face_rel * max eigenvalue (all of them for face_rel None)."""
    lam_top = max(np.linalg.eigvalsh(Z[i])[-1] for i in supp)
    out, Us = [], []
    for i in supp:
        b = blocks[i]
        if face_rel is None:
            U = np.eye(b.size)
        else:
            w, V = np.linalg.eigh(Z[i])
            U = V[:, w > face_rel * lam_top]
        if U.shape[1] == 0:
            out.append(None)
            Us.append(None)
            continue
        F = np.einsum("ia,kij,jb->kab", U, b.F, U) if b.idx.size else np.zeros((0, U.shape[1], U.shape[1]))
        out.append(Block(b.idx, F, U.T @ b.F0 @ U, b.delta))
        Us.append(U)
    return out, Us


def _kernel_certificate(blocks, Z, thresholds, n, face_rel=None, slack=0.0, max_entries=600):
    """The best certificate on the support of ``Z`` (its blocks carrying weight; within the face
    of Z's eigenvectors above ``face_rel`` of its top eigenvalue, or the whole cones for None),
    solved over an exact basis of {r = 0}: Z_b(y) = U_b smat(N_b y) U_b' with N a null-space
    basis (SVD) of the map Z -> r, then max v(y) s.t. Z_b(y) >= -slack I, sum tr Z_b(y) <= 1.
    Returns the list of Z_b, or None (support too large, no null space, no point returned)."""
    from .backends.cvxopt import solve_cvxopt
    from .backends.ipm import solve_ipm

    wmax = max((float(np.trace(Zb)) for Zb in Z if Zb is not None), default=0.0)
    supp = [i for i, (b, Zb) in enumerate(zip(blocks, Z))
            if b is not None and Zb is not None and np.trace(Zb) > 1e-9 * wmax]
    if not supp:
        return None
    red, Us = _face_blocks(blocks, Z, supp, face_rel)
    keep = [j for j, rb in enumerate(red) if rb is not None]
    bases = {red[j].size: _svec_basis(red[j].size) for j in keep}
    m = sum(bases[red[j].size][0].size for j in keep)
    if m > max_entries or not keep:
        return None
    cols, offs = [], [0]
    for j in keep:
        b = red[j]
        rr, cc, w = bases[b.size]
        Ai = np.zeros((n, rr.size))
        if b.idx.size:
            np.add.at(Ai, b.idx, b.F[:, rr, cc] * w)
        cols.append(Ai)
        offs.append(offs[-1] + rr.size)
    A = np.hstack(cols)
    rn = np.linalg.norm(A, axis=1)
    A = A[rn > 0] / rn[rn > 0, None]                       # rows: variables the support touches
    _, sv, Vt = np.linalg.svd(A, full_matrices=True)
    tol = max(A.shape) * EPS * (sv[0] if sv.size else 1.0)
    N = Vt[int(np.sum(sv > tol)):].T                       # (m, p), A N = 0 to rounding
    p = N.shape[1]
    if p == 0:
        return None
    yb, c, tr = [], np.zeros(p), np.zeros(p)
    for q, j in enumerate(keep):
        b = red[j]
        rr, cc, w = bases[b.size]
        Nb = N[offs[q]:offs[q + 1]] / w[:, None]           # smat coefficients of S_b per y
        Mats = np.zeros((p, b.size, b.size))
        Mats[:, rr, cc] = Nb.T
        Mats[:, cc, rr] = Nb.T
        yb.append(Block(np.arange(p), -Mats, np.zeros((b.size, b.size)), -slack))     # S_b(y) >= -slack I
        c -= np.einsum("kij,ij->k", Mats, b.F0 - thresholds[supp[j]] * np.eye(b.size))
        tr += np.trace(Mats, axis1=1, axis2=2)
    yb.append(Block(np.arange(p), tr[:, None, None], -np.ones((1, 1)), 0.0))            # sum tr <= 1
    # the project's IPM (3-5x faster on these small blocks; a stalled run's iterate is a candidate like an
    # optimum's: the check and the refinement below decide), CVXOPT where it returns no finite point
    res = solve_ipm(yb, c, maxiters=60)
    if res.x is None or not np.all(np.isfinite(res.x)):
        res = solve_cvxopt(yb, c, refinement=2, maxiters=60)
    if res.x is None or not np.all(np.isfinite(res.x)):
        return None
    out = [None] * len(blocks)
    for q, j in enumerate(keep):
        U = Us[j]
        out[supp[j]] = _sym(U @ (-yb[q].value(res.x)) @ U.T)
    return out


def _backward(blocks, Z, n, total=False):
    """max_k |r_k| / c_k with c_k = sum_b ||F_bk||_F ||Z_b||_F (module docstring); the sum over k
    with ``total``."""
    if n == 0:
        return 0.0
    r = _residual(blocks, Z, n)
    c = np.zeros(n)
    for b, Zb in zip(blocks, Z):
        if b is None or Zb is None or b.idx.size == 0:
            continue
        c += np.bincount(b.idx, np.sqrt(np.einsum("kij,kij->k", b.F, b.F)) * np.linalg.norm(Zb), minlength=n)
    used = c > 0
    if np.any(np.abs(r[~used]) > 0):
        return float("inf")
    if not used.any():
        return 0.0
    q = np.abs(r[used]) / c[used]
    return float(q.sum() if total else q.max())


def certify(blocks, duals, thresholds, n: int, *, refine: bool = True) -> Certificate:
    """Check (after refining) the dual matrices ``duals`` as an infeasibility certificate of
    ``blocks`` (``conic.Block``, None for LMIs left out) against the check thresholds
    ``thresholds`` (theta_b per block); ``n`` = number of scalar variables."""
    nb = len(blocks)
    if duals is None:
        return _fail("no dual matrices", nb)
    Z = []
    for b, Zb in zip(blocks, list(duals) + [None] * (nb - len(duals))):
        if b is None or Zb is None:
            Z.append(None)
            continue
        Zb = _sym(Zb)
        if Zb.shape != (b.size, b.size) or not np.all(np.isfinite(Zb)):
            return _fail("dual matrix of the wrong shape or not finite", nb)
        Z.append(_psd_clip(Zb)[0])
    Z = _normalize(Z)
    if Z is None:
        return _fail("zero dual", nb)
    # work on the support (blocks with a dual, the variables they touch): blocks without weight
    # add nothing to the value or the residual
    supp = [i for i, Zb in enumerate(Z) if Zb is not None and np.trace(Zb) > 0]
    used = np.unique(np.concatenate([blocks[i].idx for i in supp])).astype(int)
    pos = np.zeros(max(n, 1), dtype=int)
    pos[used] = np.arange(used.size)
    sub = [Block(pos[blocks[i].idx], blocks[i].F, blocks[i].F0, blocks[i].delta) for i in supp]
    cert = _certify_support(sub, [Z[i] for i in supp], [thresholds[i] for i in supp], int(used.size), refine)
    full = [None] * nb
    weights = [0.0] * nb
    for j, i in enumerate(supp):
        if cert.duals:
            full[i] = cert.duals[j]
        if cert.weights:
            weights[i] = cert.weights[j]
    return replace(cert, duals=tuple(full), weights=tuple(weights))


def _certify_support(blocks, Z, thresholds, n, refine) -> Certificate:
    """``certify`` on the support: the check, then the refinements of the module docstring, until
    a certificate passes with a backward error at rounding level (STRONG); the best one otherwise
    (which passes if its backward error is within RESIDUAL_REL)."""
    best = _check(blocks, Z, thresholds, n)
    if not refine or (best.passed and best.backward_error <= STRONG):
        return best
    Zr = _refine(blocks, Z, n)
    if Zr is not None:
        cert = _check(blocks, Zr, thresholds, n)
        best = better_certificate(best, cert)
        if cert.backward_error <= STRONG:
            return best      # exact to rounding: it passed, or its value is no margin (no certificate)
    # the refinement stalled (a singular problem): solve for the certificate over an exact basis
    # of {r = 0}, within the face of the dual, on the whole cones, then with a slack (module docstring)
    base = Zr if Zr is not None else Z
    for face_rel, slack in ((1e-10, 0.0), (None, 0.0), (None, SLACK)):
        Zk = _kernel_certificate(blocks, base, thresholds, n, face_rel=face_rel, slack=slack)
        Zk = None if Zk is None else _normalize(Zk)
        if Zk is None:
            continue
        cert = _check(blocks, Zk, thresholds, n)
        # the interior-point iterate is feasible only to the solver's tolerance (and the slack
        # lets it below 0): the clip to >= 0 leaves a residual, which the refinement removes
        Zf = _refine(blocks, list(cert.duals), n) if cert.duals else None
        if Zf is not None:
            cert = better_certificate(cert, _check(blocks, Zf, thresholds, n))
        best = better_certificate(best, cert)
        if best.passed and best.backward_error <= STRONG:
            return best
    return best


def better_certificate(a: Certificate, b: Certificate) -> Certificate:
    """The more convincing of two certificates: passed first, then a positive value with its
    margin, then the smaller backward error."""
    ka = (a.passed, a.value > 0 and a.value_relative >= VALUE_REL, -a.backward_error)
    kb = (b.passed, b.value > 0 and b.value_relative >= VALUE_REL, -b.backward_error)
    return b if kb > ka else a


def _check(blocks, Z, thresholds, n) -> Certificate:
    """The acceptance test of the module docstring on given Z_b (clipped to >= 0 first)."""
    nb = len(blocks)
    min_eig = 0.0
    out = []
    for Zb in Z:
        if Zb is None:
            out.append(None)
            continue
        Zc, lo = _psd_clip(Zb)
        min_eig = min(min_eig, lo)
        out.append(Zc)
    Z = _normalize(out)
    if Z is None:
        return _fail("zero dual after clipping", nb)
    bwd = _backward(blocks, Z, n)
    v = v0 = denom = 0.0
    for b, Zb, th in zip(blocks, Z, thresholds):
        if b is None or Zb is None:
            continue
        M = b.F0 - th * np.eye(b.size)
        v += float(np.sum(M * Zb))
        v0 += float(np.sum(b.F0 * Zb))
        denom += float(np.abs(np.linalg.eigvalsh(M)).max()) * float(np.trace(Zb))
    rel = v / denom if denom > 0 else (np.inf if v > 0 else 0.0)
    bsum = _backward(blocks, Z, n, total=True)
    radius = rel / bsum if bsum > 0 else np.inf
    weights = tuple(0.0 if Zb is None else float(np.trace(Zb)) for Zb in Z)
    reason = ""
    if not v > 0:
        reason = "value <= 0"
    elif rel < VALUE_REL:
        reason = f"relative value {rel:.2g} < {VALUE_REL:g}"
    elif not bwd <= RESIDUAL_REL:
        reason = f"backward error {bwd:.2g} > {RESIDUAL_REL:.2g}"
    return Certificate(not reason, float(v), float(rel), float(v0), bwd, float(radius), float(min_eig), weights,
                       reason, tuple(Z))
