"""Interval fuzzy identification by linear programming (thesis Sec. 2.3, eq. 2.5-2.24).

Notation (thesis Sec. 2.3.1): samples v_j (j = 1..N) of the consequent variables, normalized
memberships mu_ij = mu_i(z(v_j)), interval bounds g_lo(v_j) <= g(v_j, gamma) <= g_hi(v_j) of the
uncertain function (``models.interval``), theta_i the nominal consequent parameters and
delta-theta_i >= 0 their interval half-widths.  With vartheta_j = |v_j| (entrywise):

    lower model  psi_lo(v) = sum_i mu_i (theta_i' v - dtheta_i' |v|)          (2.6)
    upper model  psi_hi(v) = sum_i mu_i (theta_i' v + dtheta_i' |v|)          (2.7)

and the LP (2.17):  min lambda  subject to, for every j,

    g_lo_j - g_hi_j + 2 sum_i mu_ij dtheta_i' |v_j| <= lambda      (2.15: e_lo + e_hi <= lambda)
    psi_lo(v_j) - g_lo_j <= 0                                      (2.9)
    g_hi_j - psi_hi(v_j) <= 0                                      (2.10)
    -dtheta_ik <= 0                                                (r nv conditions)

i.e. 3N + r nv linear inequalities.  (The extracted text prints the first row as
"g(vj) - g(vj) + 2 sum ..."; with e_lo = g_lo - psi_lo (2.11) and e_hi = psi_hi - g_hi (2.12)
the sum e_lo + e_hi is g_lo - g_hi + (psi_hi - psi_lo), which is the row above.)  The affine form
(Table 2.3) appends the constant 1 to v (so |1| = 1 bounds the affine term).

Tie-breaking.  The optimum of (2.17) is a min-max: only the worst samples fix lambda, and the
optimal face is usually not a single point (SeDuMi's interior point returns a point inside it,
HiGHS a vertex).  ``identify_interval(..., refine="band")`` therefore solves a second LP on the
optimal face, lambda <= lambda* (1 + 1e-9) + 1e-12, minimizing the mean band width
(1/N) sum_j sum_i mu_ij dtheta_i'|v_j| (a tighter model everywhere, same lambda); ``refine=None``
returns the first vertex.

The Skrjanc et al. baseline (Sec. 2.3.2): separate lower and upper models without interval
parameters, psi_lo = sum mu theta_lo' v <= inf g, psi_hi = sum mu theta_hi' v >= sup g, with the
l1 objective (2.18)-(2.24) (per-sample slacks lambda_j, 6N conditions) or the l-infinity
objective of [1] (one slack per bound, 4N + 2 conditions).

All LPs are solved with HiGHS (``scipy.optimize.linprog(method="highs")``); sparse matrices,
since each sample activates only the rules whose sets overlap it.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy import sparse
from scipy.optimize import linprog

if TYPE_CHECKING:
    from ..ts_model import TSModel

__all__ = ["IntervalFit", "SkrjancFit", "regressors", "identify_interval", "skrjanc_interval",
           "fit_weighted_ls", "cover_residual", "identify_ts"]


def regressors(V, affine: bool = False) -> np.ndarray:
    """The consequent regressor v (N, nv), with a trailing column of ones for the affine form."""
    V = np.atleast_2d(np.asarray(V, dtype=float))
    if V.ndim != 2:
        raise ValueError(f"samples must be (N, nv), got shape {V.shape}")
    return np.hstack([V, np.ones((V.shape[0], 1))]) if affine else V


def _check(V, g_lo, g_hi, mu):
    V = np.atleast_2d(np.asarray(V, dtype=float))
    mu = np.atleast_2d(np.asarray(mu, dtype=float))
    g_lo = np.asarray(g_lo, dtype=float).reshape(-1)
    g_hi = np.asarray(g_hi, dtype=float).reshape(-1)
    N = V.shape[0]
    for name, a in (("g_lo", g_lo), ("g_hi", g_hi)):
        if a.shape != (N,):
            raise ValueError(f"{name} has {a.size} values for {N} samples")
        if not np.all(np.isfinite(a)):
            j = int(np.flatnonzero(~np.isfinite(a))[0])
            raise ValueError(f"{name} is not finite at sample {j} (v = {V[j].tolist()})")
    if mu.shape[0] != N:
        raise ValueError(f"memberships have {mu.shape[0]} rows for {N} samples")
    if not np.all(np.isfinite(V)):
        raise ValueError("samples have non-finite entries")
    if np.any(g_lo > g_hi):
        j = int(np.flatnonzero(g_lo > g_hi)[0])
        raise ValueError(f"g_lo > g_hi at sample {j}: [{g_lo[j]}, {g_hi[j]}]")
    if N == 0:
        raise ValueError("no samples")
    dead = np.flatnonzero(mu.sum(axis=0) <= 0)
    if dead.size:
        raise ValueError(f"degenerate premises: rule {int(dead[0]) + 1} fires on none of the {N} samples "
                         "(its parameters are undetermined); move the sets or sample its region")
    return V, g_lo, g_hi, mu


def _kron_rows(mu: np.ndarray, V: np.ndarray) -> sparse.csr_matrix:
    """Row j = mu_j (x) v_j (length r nv): sum_i mu_ij theta_i' v_j = row_j . vec(theta)."""
    N, r = mu.shape
    nv = V.shape[1]
    return sparse.csr_matrix((mu[:, :, None] * V[:, None, :]).reshape(N, r * nv))


def _solve(c, A_ub, b_ub, bounds, what: str):
    t0 = time.perf_counter()
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
    dt = time.perf_counter() - t0
    if res.status != 0:
        kind = {2: "infeasible", 3: "unbounded"}.get(res.status, "not solved")
        raise ValueError(f"{what}: the LP is {kind} (HiGHS status {res.status}: {res.message})")
    return res, dt


@dataclass(frozen=True)
class IntervalFit:
    """Result of the LP (2.17) for one uncertain function.

    theta, dtheta : (r, nv) nominal parameters and interval half-widths (nv includes the affine
    constant when ``affine``); lam : the optimal lambda (max over samples of e_lo + e_hi);
    n_constraints : 3N + r nv (thesis Sec. 2.3.2, "Comparison of computational complexity");
    solve_time : HiGHS wall time [s] of all stages; status : HiGHS message.
    """

    theta: np.ndarray
    dtheta: np.ndarray
    lam: float
    n_constraints: int
    n_samples: int
    affine: bool
    solve_time: float
    status: str
    mean_band: float
    info: dict = field(default_factory=dict)

    def lower(self, V, mu) -> np.ndarray:
        """psi_lo(v) of eq. (2.6) at samples V with memberships mu."""
        X = regressors(V, self.affine)
        return np.einsum("jr,jr->j", np.atleast_2d(mu), X @ self.theta.T - np.abs(X) @ self.dtheta.T)

    def upper(self, V, mu) -> np.ndarray:
        """psi_hi(v) of eq. (2.7)."""
        X = regressors(V, self.affine)
        return np.einsum("jr,jr->j", np.atleast_2d(mu), X @ self.theta.T + np.abs(X) @ self.dtheta.T)


def identify_interval(V, g_lo, g_hi, mu, *, affine: bool = False, refine: str | None = "band",
                      fixed=None) -> IntervalFit:
    """The interval fuzzy identification LP of thesis eq. (2.17).

    V : (N, nv) samples of the consequent variables; g_lo, g_hi : (N,) bounds of the uncertain
    function there; mu : (N, r) normalized memberships.  ``fixed`` (optional): a mapping
    ``{("theta" | "delta", rule, column): value}`` holding entries of the nominal parameters or of
    their half-widths at given values (columns in the order of ``regressors``: v, then 1 if affine)
    -- e.g. a printed table's entries, to test whether they lie on the optimal face (the least
    lambda with them equals the free optimum's).  Returns ``IntervalFit``.  Raises
    ValueError for a degenerate premise (a rule that fires on no sample), for condition (2.31)
    violated by the homogeneous form (g_lo(0) > 0 or g_hi(0) < 0 at a sample with v = 0: no
    homogeneous model can pass through it), for a bad ``fixed`` entry and for an LP that HiGHS
    reports infeasible.
    """
    V, g_lo, g_hi, mu = _check(V, g_lo, g_hi, mu)
    X = regressors(V, affine)
    N, nv = X.shape
    r = mu.shape[1]
    pinned = {}
    for key, value in dict(fixed or {}).items():
        try:
            kind, i, k = key
            i, k, value = int(i), int(k), float(value)
        except (TypeError, ValueError):
            raise ValueError(f"fixed entries are (kind, rule, column) -> value, got {key!r}: {value!r}") from None
        if kind not in ("theta", "delta") or not (0 <= i < r and 0 <= k < nv) or not np.isfinite(value) \
                or (kind == "delta" and value < 0):
            raise ValueError(f"bad fixed entry {key!r} = {value!r} (kind theta/delta, rule < {r}, column < {nv}, "
                             "a half-width >= 0)")
        pinned[(0 if kind == "theta" else r * nv) + i * nv + k] = value
    A = np.abs(X)
    zero = ~np.any(A > 0, axis=1)
    bad = zero & ((g_lo > 0) | (g_hi < 0))
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise ValueError(f"infeasible: at sample {j} v = 0 but the function's bounds are [{g_lo[j]}, {g_hi[j]}]; "
                         "a homogeneous model needs g(0) = 0 (thesis eq. 2.31): use affine=True")
    Phi = _kron_rows(mu, X)
    The = _kron_rows(mu, A)
    nz = r * nv
    Z = sparse.csr_matrix((N, nz))
    one = sparse.csr_matrix(np.ones((N, 1)))
    A_ub = sparse.vstack([
        sparse.hstack([Z, 2 * The, -one]),                        # (2.15)
        sparse.hstack([Phi, -The, sparse.csr_matrix((N, 1))]),    # (2.9)
        sparse.hstack([-Phi, -The, sparse.csr_matrix((N, 1))]),   # (2.10)
    ]).tocsr()
    b_ub = np.concatenate([g_hi - g_lo, g_lo, -g_hi])
    bounds = [(None, None)] * nz + [(0, None)] * nz + [(None, None)]
    for j, value in pinned.items():
        bounds[j] = (value, value)
    c = np.zeros(2 * nz + 1)
    c[-1] = 1.0
    res, dt = _solve(c, A_ub, b_ub, bounds, "interval identification (eq. 2.17)")
    lam = float(res.x[-1])
    z = res.x
    info = {"lambda_stage1": lam}
    if refine == "band":
        c2 = np.zeros(2 * nz + 1)
        c2[nz:2 * nz] = np.asarray(The.sum(axis=0)).ravel() / N
        bounds2 = bounds[:-1] + [(None, lam * (1 + 1e-9) + 1e-12)]
        res2, dt2 = _solve(c2, A_ub, b_ub, bounds2, "interval identification (eq. 2.17), band refinement")
        z, dt = res2.x, dt + dt2
    elif refine is not None:
        raise ValueError(f"refine must be 'band' or None, got {refine!r}")
    theta = z[:nz].reshape(r, nv)
    dtheta = np.maximum(z[nz:2 * nz].reshape(r, nv), 0.0)
    band = np.einsum("jr,jr->j", mu, A @ dtheta.T)
    return IntervalFit(theta=theta, dtheta=dtheta, lam=lam, n_constraints=3 * N + r * nv, n_samples=N,
                       affine=affine, solve_time=dt, status=res.message, mean_band=float(band.mean()), info=info)


@dataclass(frozen=True)
class SkrjancFit:
    """Skrjanc et al. interval model (thesis Sec. 2.3.2): separate lower/upper fuzzy models."""

    theta_lo: np.ndarray
    theta_hi: np.ndarray
    objective: float
    n_constraints: int
    norm: str
    affine: bool
    solve_time: float
    status: str

    def lower(self, V, mu) -> np.ndarray:
        X = regressors(V, self.affine)
        return np.einsum("jr,jr->j", np.atleast_2d(mu), X @ self.theta_lo.T)

    def upper(self, V, mu) -> np.ndarray:
        X = regressors(V, self.affine)
        return np.einsum("jr,jr->j", np.atleast_2d(mu), X @ self.theta_hi.T)


def skrjanc_interval(V, g_lo, g_hi, mu, *, affine: bool = False, norm: str = "l1") -> SkrjancFit:
    """The comparison method of Skrjanc et al. [1] as the thesis states it (Sec. 2.3.2).

    ``norm="l1"``: eq. (2.18)-(2.24), min sum_j (lambda_lo_j + lambda_hi_j) with
    0 <= inf g_j - psi_lo(v_j) <= lambda_lo_j, 0 <= psi_hi(v_j) - sup g_j <= lambda_hi_j,
    lambda >= 0 (6N conditions).  ``norm="linf"``: one slack per bound, min lambda_lo + lambda_hi
    (4N + 2 conditions, the count the thesis gives for [1]).  Infeasibility (e.g. the
    homogeneous cart-pole model, Sec. 2.5.1) raises ValueError.
    """
    V, g_lo, g_hi, mu = _check(V, g_lo, g_hi, mu)
    if norm not in ("l1", "linf"):
        raise ValueError(f"norm must be 'l1' or 'linf', got {norm!r}")
    X = regressors(V, affine)
    N, nv = X.shape
    r = mu.shape[1]
    nz = r * nv
    Phi = _kron_rows(mu, X)
    if norm == "l1":
        ns = N
        S = sparse.identity(N, format="csr")
        n_cons = 6 * N
    else:
        ns = 1
        S = sparse.csr_matrix(np.ones((N, 1)))
        n_cons = 4 * N + 2
    Zs = sparse.csr_matrix((N, ns))
    Zp = sparse.csr_matrix((N, nz))
    # variables [theta_lo, theta_hi, slack_lo, slack_hi]
    A_ub = sparse.vstack([
        sparse.hstack([-Phi, Zp, -S, Zs]),      # inf g - psi_lo <= lambda_lo        (2.19)
        sparse.hstack([Phi, Zp, Zs, Zs]),       # psi_lo - inf g <= 0                (2.20)
        sparse.hstack([Zp, Phi, Zs, -S]),       # psi_hi - sup g <= lambda_hi        (2.22)
        sparse.hstack([Zp, -Phi, Zs, Zs]),      # sup g - psi_hi <= 0                (2.23)
    ]).tocsr()
    b_ub = np.concatenate([-g_lo, g_lo, g_hi, -g_hi])
    bounds = [(None, None)] * (2 * nz) + [(0, None)] * (2 * ns)   # (2.21), (2.24)
    c = np.concatenate([np.zeros(2 * nz), np.ones(2 * ns)])
    res, dt = _solve(c, A_ub, b_ub, bounds, f"Skrjanc et al. identification ({norm})")
    return SkrjancFit(theta_lo=res.x[:nz].reshape(r, nv), theta_hi=res.x[nz:2 * nz].reshape(r, nv),
                      objective=float(res.fun), n_constraints=n_cons, norm=norm, affine=affine,
                      solve_time=dt, status=res.message)


def fit_weighted_ls(V, f, mu, *, affine: bool = False, mode: str = "global", ridge: float = 1e-10) -> np.ndarray:
    """Nominal consequents by membership-weighted least squares.  Returns (r, nv).

    ``mode="global"``: min sum_j (f_j - sum_i mu_ij theta_i' v_j)^2, the regressors weighted by
    the memberships (the blended model's best fit: least RMS error of x').  ``mode="local"``:
    one fit per rule, theta_i = argmin sum_j mu_ij (f_j - theta' v_j)^2 (interpretable local
    models, worse blended fit).
    """
    X = regressors(V, affine)
    f = np.asarray(f, dtype=float).reshape(-1)
    mu = np.atleast_2d(np.asarray(mu, dtype=float))
    if f.shape[0] != X.shape[0] or mu.shape[0] != X.shape[0]:
        raise ValueError("samples, values and memberships must have the same number of rows")
    r, nv = mu.shape[1], X.shape[1]
    dead = np.flatnonzero(mu.sum(axis=0) <= 0)
    if dead.size:
        raise ValueError(f"degenerate premises: rule {int(dead[0]) + 1} fires on no sample")
    if mode == "global":
        Phi = (mu[:, :, None] * X[:, None, :]).reshape(X.shape[0], r * nv)
        G = Phi.T @ Phi
        scale = max(np.trace(G) / (r * nv), 1e-300)
        return np.linalg.solve(G + ridge * scale * np.eye(r * nv), Phi.T @ f).reshape(r, nv)
    if mode != "local":
        raise ValueError(f"mode must be 'global' or 'local', got {mode!r}")
    theta = np.zeros((r, nv))
    for i in range(r):
        w = mu[:, i]
        G = (X * w[:, None]).T @ X
        scale = max(np.trace(G) / nv, 1e-300)
        theta[i] = np.linalg.solve(G + ridge * scale * np.eye(nv), (X * w[:, None]).T @ f)
    return theta


def cover_residual(V, f_lo, f_hi, mu, theta, *, affine: bool = False) -> tuple[np.ndarray, float]:
    """Interval half-widths dtheta >= 0 (r, nv) that make the fixed nominal model ``theta`` an
    interval model covering every sample: psi_lo(v_j) <= f_lo_j and f_hi_j <= psi_hi(v_j), with the
    least mean band width (an LP in dtheta only).  Returns (dtheta, solve time)."""
    X = regressors(V, affine)
    mu = np.atleast_2d(np.asarray(mu, dtype=float))
    f_lo = np.asarray(f_lo, dtype=float).reshape(-1)
    f_hi = np.asarray(f_hi, dtype=float).reshape(-1)
    nominal = np.einsum("jr,jr->j", mu, X @ np.asarray(theta).T)
    need = np.maximum(nominal - f_lo, f_hi - nominal)          # required half band at each sample
    A = np.abs(X)
    The = _kron_rows(mu, A)
    need_pos = np.maximum(need, 0.0)
    zero = ~np.any(A > 0, axis=1) & (need_pos > 1e-12 * (1 + np.abs(f_hi)))
    if zero.any():
        j = int(np.flatnonzero(zero)[0])
        raise ValueError(f"infeasible: at sample {j} v = 0 but the function is {f_lo[j]}..{f_hi[j]}, not 0 "
                         "(thesis eq. 2.31); use the affine form")
    r, nv = mu.shape[1], X.shape[1]
    c = np.asarray(The.sum(axis=0)).ravel() / X.shape[0]
    res, dt = _solve(c, -The, -need_pos, [(0, None)] * (r * nv), "residual covering")
    dtheta = np.maximum(res.x.reshape(r, nv), 0.0)
    # remove the LP's feasibility slack (~1e-9): scale up so that every sample is covered exactly
    band = The @ dtheta.ravel()
    pos = band > 0
    if pos.any():
        dtheta *= max(1.0, float(np.max(need_pos[pos] / band[pos])))
    return dtheta, dt


def identify_ts(name: str, rule_base, X, U, f_lo, f_hi, *, affine: bool = False, method: str = "interval",
                rows=None, auto_linear: bool = True, refine: str | None = "band", state_names=(), input_names=(),
                domain=None, source: str = "", meta=None):
    """A ``TSModel`` from samples of xdot: each row l of xdot = g_l(x, u) is one uncertain
    function (eq. 2.30-2.34) identified with the consequent variables v = [x, u] (and 1 if
    affine) and the memberships of ``rule_base`` at x.

    f_lo, f_hi : (N, n) bounds of xdot at the samples (equal for a certain system).
    method : "interval" (LP 2.17 per row), "ls" (membership-weighted least squares, the
    residual covered by ``cover_residual``) or "skrjanc" (the baseline of [1], eq. 2.18-2.24:
    nominal = mean of its lower and upper models, half-widths = half their difference).
    rows : optional dict {row: (n + m [+1],) vector}
    of rows known exactly (Remark 2.3, e.g. x1' = x2); they are not identified.  With
    ``auto_linear`` a row whose samples are certain (f_lo = f_hi) and exactly linear in v (least
    squares residual below 1e-10 of its scale, e.g. q' = v of a MuJoCo state) is written
    directly too (Remark 2.3), the same in every rule.
    The interval half-widths become M, N by eq. (2.35)-(2.40) (``NormBounded.from_interval_bounds``);
    affine half-widths (no slot in the norm-bounded form) are kept in ``meta["delta_a0"]``.

    Longer than 80 lines: the input checks, the loop over rows (one LP or fit per row) and the
    assembly of eq. (2.34)-(2.40) share the sample arrays; split, each part would take them all.
    """
    from ..ts_model import TSModel
    from ..uncertainty import NormBounded
    X = np.atleast_2d(np.asarray(X, dtype=float))
    U = np.atleast_2d(np.asarray(U, dtype=float))
    f_lo = np.atleast_2d(np.asarray(f_lo, dtype=float))
    f_hi = np.atleast_2d(np.asarray(f_hi, dtype=float))
    N, n = X.shape
    m = U.shape[1]
    if U.shape[0] != N or f_lo.shape != (N, n) or f_hi.shape != (N, n):
        raise ValueError(f"X {X.shape}, U {U.shape}, f_lo {f_lo.shape}, f_hi {f_hi.shape} do not agree")
    mu = rule_base.memberships(X)
    mu = np.atleast_2d(mu)
    r = mu.shape[1]
    V = np.hstack([X, U])
    nv = n + m + (1 if affine else 0)
    theta = np.zeros((n, r, nv))
    dtheta = np.zeros((n, r, nv))
    lam = [0.0] * n
    n_cons, t_solve = 0, 0.0
    rows = dict(rows or {})
    auto = []
    if auto_linear:
        Xr = regressors(V, affine)
        for l in range(n):
            if l in rows or not np.array_equal(f_lo[:, l], f_hi[:, l]):
                continue
            coef, *_ = np.linalg.lstsq(Xr, f_lo[:, l], rcond=None)
            scale = 1.0 + np.abs(f_lo[:, l]).max()
            if np.abs(Xr @ coef - f_lo[:, l]).max() <= 1e-10 * scale:
                rows[l] = np.where(np.abs(coef) <= 1e-12 * scale, 0.0, coef)
                auto.append(l)
    for l in range(n):
        if l in rows:
            vec = np.asarray(rows[l], dtype=float).reshape(-1)
            if vec.size == n + m and affine:
                vec = np.append(vec, 0.0)
            if vec.size != nv:
                raise ValueError(f"known row {l} needs {nv} coefficients, got {vec.size}")
            theta[l] = vec
            continue
        if method == "interval":
            fit = identify_interval(V, f_lo[:, l], f_hi[:, l], mu, affine=affine, refine=refine)
            theta[l], dtheta[l], lam[l] = fit.theta, fit.dtheta, fit.lam
            n_cons += fit.n_constraints
            t_solve += fit.solve_time
        elif method == "ls":
            theta[l] = fit_weighted_ls(V, 0.5 * (f_lo[:, l] + f_hi[:, l]), mu, affine=affine)
            dtheta[l], dt = cover_residual(V, f_lo[:, l], f_hi[:, l], mu, theta[l], affine=affine)
            t_solve += dt
            Xr = regressors(V, affine)
            band = np.einsum("jr,jr->j", mu, np.abs(Xr) @ dtheta[l].T)
            lam[l] = float(np.max(2 * band - (f_hi[:, l] - f_lo[:, l])))
        elif method == "skrjanc":
            sk = skrjanc_interval(V, f_lo[:, l], f_hi[:, l], mu, affine=affine, norm="l1")
            theta[l] = 0.5 * (sk.theta_lo + sk.theta_hi)
            # |(theta_hi - theta_lo)/2 . v| <= |theta_hi - theta_lo|/2 . |v|: the interval form contains
            # the lower/upper pair of [1] (conservatively where the difference changes sign in v)
            dtheta[l] = 0.5 * np.abs(sk.theta_hi - sk.theta_lo)
            n_cons += sk.n_constraints
            t_solve += sk.solve_time
            band = np.einsum("jr,jr->j", mu, np.abs(regressors(V, affine)) @ dtheta[l].T)
            lam[l] = float(np.max(2 * band - (f_hi[:, l] - f_lo[:, l])))
        else:
            raise ValueError(f"method must be 'interval', 'ls' or 'skrjanc', got {method!r}")
    # (2.34): theta_li = row l of [A_i B_i (a0_i)]
    A = np.transpose(theta[:, :, :n], (1, 0, 2))
    B = np.transpose(theta[:, :, n:n + m], (1, 0, 2))
    dA = np.transpose(dtheta[:, :, :n], (1, 0, 2))
    dB = np.transpose(dtheta[:, :, n:n + m], (1, 0, 2))
    a0 = theta[:, :, -1].T.copy() if affine else None
    nb = None
    if (dA > 0).any() or (dB > 0).any():
        nb = NormBounded.from_interval_bounds(dA, dB)
    info = dict(meta or {})
    info["identification"] = {
        "method": method, "affine": affine, "n_samples": int(N), "lambda": lam,
        "n_constraints": int(n_cons), "solve_time_s": t_solve, "linear_rows": sorted(rows),
        "delta_A": dA.tolist(), "delta_B": dB.tolist()}
    if affine:
        info["delta_a0"] = dtheta[:, :, -1].T.tolist()
    return TSModel(name=name, rule_base=rule_base, A=A, B=B, a0=a0, norm_bounded=nb, domain=domain,
                   state_names=tuple(state_names), input_names=tuple(input_names), source=source, meta=info)


def identify_channel(rule_base, X, U, W, g_lo, g_hi) -> dict:
    """The other half of eq. (2.29)-(2.34): a channel whose rows depend on v = [x, u, w] -- the outputs
    y = g_y(x, u, w, gamma), giving [C_i Du_i Dw_i] and [dC_i dDu_i dDw_i] (eq. 2.34's theta_y), or state rows
    with a disturbance column.  Each row l is one LP (2.17) (homogeneous: condition 2.31 g_l(0) = 0) on the
    samples v_j = [x_j, u_j, w_j] with the memberships of ``rule_base`` at x_j; the half-widths become the
    norm-bounded form of eq. (2.35)-(2.40) (``ChannelNormBounded.from_interval_bounds``).

    X (N, n), U (N, m), W (N, nw) (nw may be 0), g_lo, g_hi (N, k).  Returns {"C": (r, k, n), "Du": (r, k, m),
    "Dw": (r, k, nw), "uncertainty": ChannelNormBounded or None (no uncertainty), "lam": per-row lambda}."""
    from ..uncertainty import ChannelNormBounded
    X, U, W = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (X, U, W))
    g_lo, g_hi = (np.asarray(a, dtype=float).reshape(len(X), -1) for a in (g_lo, g_hi))
    if not (len(X) == len(U) == len(W) == len(g_lo) == len(g_hi)):
        raise ValueError(f"X, U, W, g_lo, g_hi need one row per sample, got {len(X)}, {len(U)}, {len(W)}, "
                         f"{len(g_lo)}, {len(g_hi)}")
    n, m, nw = X.shape[1], U.shape[1], W.shape[1]
    V = np.hstack([X, U, W])
    mu = rule_base.memberships(X)
    fits = [identify_interval(V, g_lo[:, l], g_hi[:, l], mu) for l in range(g_lo.shape[1])]
    theta = np.stack([f.theta for f in fits], axis=1)          # (r, k, n + m + nw)
    dtheta = np.stack([f.dtheta for f in fits], axis=1)
    unc = ChannelNormBounded.from_interval_bounds(dtheta, (n, m, nw)) if np.any(dtheta > 0) else None
    return {"C": theta[:, :, :n], "Du": theta[:, :, n:n + m], "Dw": theta[:, :, n + m:], "uncertainty": unc,
            "lam": [f.lam for f in fits]}


def identify_output(model: TSModel, X, U, W, g_lo, g_hi) -> TSModel:
    """Algorithm 2.1 Steps 3-5 for the outputs (eq. 2.29-2.40): ``identify_channel`` on the model's own rule
    base, its [C_i Du_i Dw_i] and M_y F_y N_y put into the model (``TSModel`` fields C, Du, Dw and
    ``output_uncertainty``), so that the output channel goes into ``hinf_stabilize``.

    ``W`` has one column per disturbance of the model (``model.D``'s columns; (N, 0) for a model without
    w, and then Dw stays None).  The LP's lambda per output row is kept in
    ``meta["output_identification"]``."""
    X, U, W = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (X, U, W))
    if X.shape[1] != model.n_states or U.shape[1] != model.n_inputs:
        raise ValueError(f"X must have {model.n_states} and U {model.n_inputs} columns for model {model.name!r}, "
                         f"got {X.shape[1]} and {U.shape[1]}")
    if W.shape[1] != model.n_disturbances:
        raise ValueError(f"W must have {model.n_disturbances} columns (the disturbances of model {model.name!r}), "
                         f"got {W.shape[1]}")
    out = identify_channel(model.rule_base, X, U, W, g_lo, g_hi)
    meta = dict(model.meta)
    meta["output_identification"] = {"n_samples": int(len(X)), "lambda": [float(v) for v in out["lam"]]}
    return model.with_(C=out["C"], Du=out["Du"], Dw=out["Dw"] if W.shape[1] else None,
                       output_uncertainty=out["uncertainty"], meta=meta)
