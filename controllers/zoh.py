"""The necessary side of the control-period check: a continuous-time PDC design under a zero-order hold,
loop by frozen loop, discretized exactly.

A testbed (or a real controller) samples the state every h seconds, computes u_k = sum_j mu_j K_j x
from the sample and holds it until the next sample; an actuator delay tau shifts the held input:

    u(t) = sum_j mu_j(x(t_k - tau)) K_j x(t_k - tau),   t in [t_k, t_{k+1}),  t_{k+1} - t_k <= h.

The sufficient side (the sampled-data certificate) and the design-level check of a control period
are :mod:`controllers.sampled`, which re-exports the names of this module.

Necessary (:func:`zoh_check`, :func:`zoh_max_period`, :func:`zoh_max_delay`).  Every *frozen* loop
x' = A x + B K x(t_k - tau) -- plant rule i with controller rule j, for every ordered pair (i, j),
at every realization of the model's uncertainty listed below -- discretized exactly (a linear
time-invariant sampled loop has an exact discretization: ``zoh_discretization``), stable iff the
spectral radius of its lifted matrix is below 1.  With tau = d h + theta (d = floor(tau / h),
0 <= theta < h) the input over [kh, (k+1)h) is u_{k-d-1} on the first theta seconds and u_{k-d}
after, so

    x_{k+1} = Phi x_k + Gamma0 u_{k-d} + Gamma1 u_{k-d-1},   u_k = K x_k,
    Phi = e^{A h},  Gamma0 = int_0^{h-theta} e^{A s} ds B,  Gamma1 = e^{A (h-theta)} int_0^theta e^{A s} ds B

(samples x_k = x(kh), inputs applied tau later; the same loop as above up to a shift of time), and
the lifted state z_k = (x_k, u_{k-1}, ..., u_{k-d-1}) gives z_{k+1} = F z_k (``zoh_loop_matrix``).
The diagonal pairs (i, i) are the loops of frozen memberships (mu_i = 1 at rule i's centre):
unstable there, the fuzzy loop is unstable for states that rest there.  The off-diagonal pairs are
what the all-pairs certificate below must cover (a feasible LMI for the pair (i, j) alone proves
that loop stable), so an unstable frozen pair bounds the certified period from above.  The largest
stable period is the first crossing of the spectral radius through 1 found on a geometric grid of
periods (factor ``1.05``) from a scan start far below the closed loop's time scale, refined by
bisection to a relative 1e-10: every period in (0, max_period) was stable on the grid, and just
above it a frozen loop is unstable (a window of stability beyond the crossing is not a certified
period of anything, so it is not looked for).

Uncertainty in the necessary check: a parametric model (eq. 4.7) at every vertex of its
parameter box (A_i(theta), B_i(theta) affine in theta); a model that carries both forms has its
norm-bounded one as a cover of the same parameter box (``models.library.parametric_to_norm_bounded``,
lee4, pendulum), so the vertices alone are used, here and in the certificate.  Norm-bounded
uncertainty alone (eq. 4.3) is checked at the constant realizations Delta_il = 0 and Delta_il = s_l I
for every sign vector s when the model has at most 6 terms (2^L vertices; beyond that the two
uniform signs only) -- each is an admissible time-invariant Delta, so an unstable one is a genuine
counterexample; for a model built by ``NormBounded.from_interval_bounds`` (scalar terms, e.g. the
cart-pole) the sign vectors are exactly the vertices of the interval box.  ``robust=False`` checks
the nominal matrices only.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from tsfuzzy.models.validate import nonnegative, positive

from .lmi.backends import single_thread

#: Norm-bounded models with at most this many terms are checked at all 2^L sign vertices.
SIGN_VERTEX_LIMIT = 6
#: Growth factor of the grid on which the first unstable period is looked for.
GRID_FACTOR = 1.05
#: Relative tolerance of the bisection that refines a crossing of the spectral radius through 1.
CROSSING_RTOL = 1e-10


# --------------------------------------------------------------------------- exact discretization
def zoh_discretization(A, B, h: float, tau: float = 0.0):
    """Exact discretization of x' = A x + B u under a zero-order hold of period h and delay tau.

    Returns (Phi, Gamma0, Gamma1, d): x_{k+1} = Phi x_k + Gamma0 u_{k-d} + Gamma1 u_{k-d-1} with
    d = floor(tau / h), theta = tau - d h (module docstring).  ``A`` (..., n, n) and ``B`` (..., n, m)
    may be stacks (leading dimensions broadcast).  The integrals come from one matrix exponential,
    expm([[A, B], [0, 0]] s) = [[e^{As}, int_0^s e^{Ar} dr B], [0, I]], so a singular A needs no
    special case."""
    positive("h", h, "a positive period [s]")
    nonnegative("tau", tau, "a non-negative delay [s]")
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float)
    n, m = A.shape[-1], B.shape[-1]
    d = int(math.floor(tau / h))
    theta = tau - d * h
    if theta >= h:          # floating point at an exact multiple
        d, theta = d + 1, 0.0
    shape = np.broadcast_shapes(A.shape[:-2], B.shape[:-2])
    Mz = np.zeros(shape + (n + m, n + m))
    Mz[..., :n, :n] = A
    Mz[..., :n, n:] = B

    def ex(s):   # one expm per matrix: scipy's stacked expm is ~10x slower than the loop (scipy 1.17)
        flat = (Mz * s).reshape(-1, n + m, n + m)
        return np.array([expm(x) for x in flat]).reshape(Mz.shape)

    if theta == 0.0:
        E_h = E_a = ex(h)
        E_t = np.broadcast_to(np.eye(n + m), Mz.shape)
    else:                                    # e^{M h} = e^{M (h - theta)} e^{M theta}
        E_a, E_t = ex(h - theta), ex(theta)
        E_h = E_a @ E_t
    Phi = E_h[..., :n, :n]
    Gamma0 = E_a[..., :n, n:]
    Gamma1 = E_a[..., :n, :n] @ E_t[..., :n, n:]
    return Phi, Gamma0, Gamma1, d


def zoh_loop_matrix(A, B, K, h: float, tau: float = 0.0) -> np.ndarray:
    """Lifted matrix F of the sampled loop u_k = K x_k (z_{k+1} = F z_k, z_k = (x_k, u_{k-1}, ..., u_{k-d-1}),
    size n + m (d + 1)); stacks of A, B, K broadcast.  Stable iff max |eig F| < 1."""
    A, B, K = np.asarray(A, dtype=float), np.asarray(B, dtype=float), np.asarray(K, dtype=float)
    return _lift(*zoh_discretization(A, B, h, tau), K)


def _lift(Phi, G0, G1, d: int, K) -> np.ndarray:
    """F of ``zoh_loop_matrix`` from the discretization (Phi, Gamma0, Gamma1, d) and the gain."""
    n, m = Phi.shape[-1], G0.shape[-1]
    shape = np.broadcast_shapes(Phi.shape[:-2], K.shape[:-2])
    N = n + m * (d + 1)
    F = np.zeros(shape + (N, N))
    Kb = np.broadcast_to(K, shape + K.shape[-2:])

    def slot(s):   # slot s holds u_{k-s}, s = 1..d+1
        return slice(n + m * (s - 1), n + m * s)

    if d == 0:
        F[..., :n, :n] = Phi + G0 @ Kb
    else:
        F[..., :n, :n] = Phi
        F[..., :n, slot(d)] = G0
    F[..., :n, slot(d + 1)] += G1
    F[..., slot(1), :n] = Kb
    for s in range(2, d + 2):
        F[..., slot(s), slot(s - 1)] = np.eye(m)
    return F


# ------------------------------------------------------------------------------ frozen loops
def _feedback_gain(model, gains, law: str) -> np.ndarray:
    """The state (or error) feedback that sets the loop's stability: K, or K1 for tracking laws."""
    if law in ("regulation", "operating_point"):
        key = "K"
    elif law in ("tracking_x", "tracking_e"):
        key = "K1"
    else:
        raise ValueError(f"unknown control law {law!r}; expected regulation, operating_point, tracking_x or tracking_e")
    if not isinstance(gains, dict) or key not in gains:
        raise ValueError(f"a {law} design needs gains[{key!r}]")
    K = np.asarray(gains[key], dtype=float)
    want = (model.n_rules, model.n_inputs, model.n_states)
    if K.shape != want:
        raise ValueError(f"gains[{key!r}] must have shape {want} (rules, inputs, states), got {K.shape}")
    if not np.all(np.isfinite(K)):
        raise ValueError(f"gains[{key!r}] has non-finite entries")
    return K


def _uses_uncertainty(model, robust) -> bool:
    if robust is not None and not isinstance(robust, bool):
        raise ValueError(f"robust must be None, True or False, got {robust!r}")
    has = model.norm_bounded is not None or model.parametric is not None
    if robust and not has:
        raise ValueError(f"robust=True: model {model.name!r} has no uncertainty")
    return has if robust is None else robust


def _realizations(model, robust) -> list:
    """[(label, A (r, n, n), B (r, n, m))]: nominal, or the parameter-box vertices times the
    norm-bounded constant realizations (module docstring)."""
    if model.E is not None:
        raise ValueError(f"model {model.name!r} is a descriptor model (E_i given); the sampled-data checks "
                         "are for x' = A x + B u")
    if not _uses_uncertainty(model, robust):
        return [("nominal", model.A, model.B)]
    base = [("nominal", model.A, model.B)]
    par = model.parametric
    if par is not None:
        base = [(f"theta={tuple(float(t) for t in v)}", *par.at(model.A, model.B, v))
                for v in itertools.product(*par.theta_box.tolist())]
    nb = model.norm_bounded
    if nb is None or par is not None:     # with a parameter box, nb is its cover (parametric_to_norm_bounded)
        return base
    L = nb.n_terms
    signs = list(itertools.product((1.0, -1.0), repeat=L)) if L <= SIGN_VERTEX_LIMIT else [(1.0,) * L, (-1.0,) * L]
    out = [("Delta=0", model.A, model.B)]
    for s in signs:
        dA, dB = nb.delta_matrices([sl * np.eye(Ml.shape[2]) for sl, Ml in zip(s, nb.M)])
        out.append(("Delta=(" + ",".join("+" if sl > 0 else "-" for sl in s) + ")", model.A + dA, model.B + dB))
    return out


@dataclass(frozen=True)
class _LoopSet:
    """The frozen loops: distinct plants A (P, n, n), B (P, n, m) (a realization's rule), and per
    loop the plant index, the gain K (N, m, n) and the label (the discretization depends on the
    plant only, so it is computed P times, not N = P r times)."""

    A: np.ndarray
    B: np.ndarray
    plant: np.ndarray
    K: np.ndarray
    labels: list

    def subset(self, keep) -> "_LoopSet":
        keep = list(keep)
        return _LoopSet(self.A, self.B, self.plant[keep], self.K[keep], [self.labels[k] for k in keep])


def _loop_set(model, gains, law, robust) -> _LoopSet:
    K = _feedback_gain(model, gains, law)
    r = model.n_rules
    As, Bs, plant, Ks, labels = [], [], [], [], []
    for lab, A, B in _realizations(model, robust):
        for i in range(r):
            As.append(A[i])
            Bs.append(B[i])
            for j in range(r):
                plant.append(len(As) - 1)
                Ks.append(K[j])
                labels.append({"rules": (i + 1, j + 1), "realization": lab})
    return _LoopSet(np.array(As), np.array(Bs), np.array(plant), np.array(Ks), labels)


def frozen_loops(model, gains, law: str = "regulation", *, robust: bool | None = None):
    """Every frozen loop: stacks A (N, n, n), B (N, n, m), K (N, m, n) and a label per loop
    ({"rules": (i, j) 1-based, plant rule i and controller rule j, "realization": str})."""
    L = _loop_set(model, gains, law, robust)
    return L.A[L.plant], L.B[L.plant], L.K, L.labels


def _radii(loops: _LoopSet, h: float, tau: float) -> np.ndarray:
    Phi, G0, G1, d = zoh_discretization(loops.A, loops.B, h, tau)
    p = loops.plant
    F = _lift(Phi[p], G0[p], G1[p], d, loops.K)
    return np.abs(np.linalg.eigvals(F)).max(axis=-1)


def zoh_spectral_radius(model, gains, law: str, h: float, tau: float = 0.0, *, robust: bool | None = None,
                        pairs: str = "all") -> dict:
    """Spectral radius of every frozen sampled loop at (h, tau); the worst loop."""
    loops = _select(_loop_set(model, gains, law, robust), pairs)
    with single_thread():      # BLAS threads make a 3 x 3 expm ~20x slower
        rad = _radii(loops, h, tau)
    k = int(np.argmax(rad))
    return {"spectral_radius": float(rad[k]), "worst": dict(loops.labels[k]), "radii": rad, "n_loops": len(rad)}


def _select(loops: _LoopSet, pairs: str) -> _LoopSet:
    if pairs == "all":
        return loops
    if pairs != "diagonal":
        raise ValueError(f"pairs must be 'all' or 'diagonal', got {pairs!r}")
    return loops.subset(k for k, lab in enumerate(loops.labels) if lab["rules"][0] == lab["rules"][1])


def _continuous_rate(loops: _LoopSet) -> float:
    """max |eig(A + B K)| over the loops: the fastest continuous-time closed-loop mode."""
    p = loops.plant
    return float(np.abs(np.linalg.eigvals(loops.A[p] + loops.B[p] @ loops.K)).max())


def _first_crossing(rho, grid):
    """First level of the increasing ``grid`` where rho(level) >= 1, refined by bisection to a
    relative CROSSING_RTOL: (last stable level, (stable, unstable) bracket); (grid[0], None) when
    rho(grid[0]) >= 1 already (nothing stable) and (inf, None) when the whole grid is stable."""
    levels = iter(grid)
    lo = next(levels)
    if rho(lo) >= 1.0:
        return lo, None
    for hi in levels:
        if rho(hi) >= 1.0:
            while hi - lo > CROSSING_RTOL * hi:
                mid = 0.5 * (lo + hi)
                if rho(mid) >= 1.0:
                    hi = mid
                else:
                    lo = mid
            return lo, (lo, hi)
        lo = hi
    return math.inf, None


def _geometric(start: float, stop: float):
    h = start
    while h < stop:
        yield h
        h *= GRID_FACTOR
    yield stop


def zoh_max_period(model, gains, law: str = "regulation", tau: float = 0.0, *, robust: bool | None = None,
                   pairs: str = "all", h_max: float = 1e3) -> dict:
    """Largest stable period of the frozen sampled loops for delay ``tau`` (a necessary bound).

    The grid starts at h_start = 1e-3 / max|eig(A + B K)| (where the sampled loop is its
    continuous-time limit), at least tau / 16 (so that the lifted state stays small, n + 17 m at
    most at the start); ``max_period`` is 0 when a frozen loop is already unstable there (the
    continuous-time or delayed loop itself is unstable) and inf when every period up to ``h_max``
    is stable.  Returns {"max_period", "bracket", "h_start", "worst" (the loop that crosses),
    "pairs", "n_loops"}."""
    nonnegative("tau", tau, "a non-negative delay [s]")
    positive("h_max", h_max, "a positive period [s]")
    loops = _select(_loop_set(model, gains, law, robust), pairs)
    lam = _continuous_rate(loops)
    start = max(1e-3 / lam if lam > 0 else 1e-6, tau / 16.0)
    start = min(start, h_max)
    with single_thread():      # BLAS threads make a 3 x 3 expm ~20x slower
        hmax, bracket = _first_crossing(lambda h: float(_radii(loops, h, tau).max()), _geometric(start, h_max))
        at = bracket[1] if bracket is not None else start if hmax == start else None
        worst = None if at is None else dict(loops.labels[int(np.argmax(_radii(loops, at, tau)))])
    if bracket is None and hmax == start:
        hmax = 0.0
    return {"max_period": hmax, "bracket": bracket, "h_start": start, "tau": float(tau), "worst": worst,
            "pairs": pairs, "n_loops": len(loops.labels)}


def zoh_max_delay(model, gains, law: str, h: float, *, robust: bool | None = None, pairs: str = "all",
                  tau_max_periods: int = 64) -> dict:
    """Largest stable delay of the frozen sampled loops for period ``h`` (a necessary bound): the
    first tau on the grid h / 8, 2 h / 8, ... (up to ``tau_max_periods`` periods) where a frozen loop
    is unstable, refined by bisection.  0 when the loop is unstable at tau = 0 already; inf when
    stable up to tau_max_periods * h."""
    positive("h", h, "a positive period [s]")
    loops = _select(_loop_set(model, gains, law, robust), pairs)

    with single_thread():      # BLAS threads make a 3 x 3 expm ~20x slower
        def rho(t):
            return float(_radii(loops, h, t).max())

        grid = ((k / 8.0) * h for k in range(8 * tau_max_periods + 1))
        tmax, bracket = _first_crossing(rho, grid)
        at = bracket[1] if bracket is not None else 0.0 if tmax == 0.0 else None
        worst = None if at is None else dict(loops.labels[int(np.argmax(_radii(loops, h, at)))])
    return {"max_delay": tmax, "bracket": bracket, "h": float(h), "worst": worst, "pairs": pairs}


def zoh_check(model, gains, law: str, h: float, tau: float = 0.0, *, robust: bool | None = None,
              search: bool = True) -> dict:
    """Necessary condition for a control period h and delay tau: every frozen sampled loop stable.

    Returns {"stable", "spectral_radius", "worst" (rules (i, j), realization), "diagonal_radius",
    "diagonal_worst", "max_period" (all pairs, :func:`zoh_max_period`), "max_period_diagonal",
    "h", "tau", "n_loops", "realizations"}; ``search=False`` skips the two period searches.
    Above ``max_period`` some frozen loop is unstable, so no all-pairs certificate exists; above
    ``max_period_diagonal`` a frozen-membership loop of the design itself is unstable."""
    allp = zoh_spectral_radius(model, gains, law, h, tau, robust=robust)
    diag = zoh_spectral_radius(model, gains, law, h, tau, robust=robust, pairs="diagonal")
    rep = {"h": float(h), "tau": float(tau), "stable": allp["spectral_radius"] < 1.0,
           "spectral_radius": allp["spectral_radius"], "worst": allp["worst"],
           "diagonal_stable": diag["spectral_radius"] < 1.0, "diagonal_radius": diag["spectral_radius"],
           "diagonal_worst": diag["worst"], "n_loops": allp["n_loops"],
           "realizations": len(_realizations(model, robust))}
    if search:
        rep["max_period"] = zoh_max_period(model, gains, law, tau, robust=robust)["max_period"]
        rep["max_period_diagonal"] = zoh_max_period(model, gains, law, tau, robust=robust,
                                                    pairs="diagonal")["max_period"]
    return rep
