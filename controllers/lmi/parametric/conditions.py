"""The conditions of Thm 4.3 / 4.5 / 4.7 for fixed gains (see the package docstring): parameter and
rate boxes (4.17)-(4.20), the closed-loop data, the vertex LMIs with the multiconvexity terms, and
the sampled numpy check."""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import numpy as np

from tsfuzzy.models.library import parametric_to_norm_bounded
from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import NormBounded, Parametric

from ..blocks import hurwitz, refuse_output_channel, refuse_state_channel, weight
from ..core import InfeasibleDesign, LMIError, LMIProblem, NotVerified, SolveInfo, SolverFailure, assemble, he

__all__ = [
    "PLFAnalysis",
    "PLFLevelCheck",
    "PLFSystem",
    "box_vertices",
    "check_plf",
    "plf_analysis",
    "plf_system",
    "shrink_box",
    "shrunk_model",
]


# ------------------------------------------------------------------ boxes
def box_vertices(box) -> np.ndarray:
    """The 2^L vertices of a box [[lo_1, hi_1], ...] (eq. 4.19/4.20), shape (2^L, L)."""
    b = np.asarray(box, dtype=float)
    if b.ndim != 2 or b.shape[1] != 2 or b.shape[0] == 0:
        raise ValueError(f"a box must have shape (L, 2) with L >= 1, got {b.shape}")
    if np.any(b[:, 0] > b[:, 1]):
        k = int(np.flatnonzero(b[:, 0] > b[:, 1])[0])
        raise ValueError(f"box row {k + 1} has lower bound {b[k, 0]} above upper bound {b[k, 1]}")
    return np.array(list(itertools.product(*[[lo] if lo == hi else [lo, hi] for lo, hi in b.tolist()])), dtype=float)


def shrink_box(box, factor: float) -> np.ndarray:
    """Algorithm 4.1 Step 5: bounds (lo, hi) -> ((1 - c sigma) lo, (1 - c sigma) hi)."""
    if not 0 < factor <= 1:
        raise ValueError(f"shrink factor must be in (0, 1], got {factor!r}")
    return np.asarray(box, dtype=float) * factor


def shrunk_model(model: TSModel, factor: float) -> TSModel:
    """The model of Algorithm 4.1 Step 5: parameter box scaled by ``factor`` and the norm-bounded
    form (eq. 4.3) that the fixed-Lyapunov theorems use shrunk with it: for a box symmetric about
    0 the model's own factors with N scaled by ``factor`` (exact); otherwise rebuilt by the exact
    rank factorization (``models.library.parametric_to_norm_bounded``), nominal at the centre."""
    par = _par(model)
    small = Parametric(par.A, par.B, shrink_box(par.theta_box, factor), par.rate_box)
    nb0 = model.norm_bounded
    if nb0 is not None and np.allclose(par.theta_box[:, 0], -par.theta_box[:, 1]):
        # box symmetric about 0: the model's own factorization scaled (keeps e.g. the thesis's
        # rank-one factor of (4.30), ``lee4_4rule(d1_factor="thesis")``)
        nb = NormBounded(nb0.M, tuple(factor * N for N in nb0.N1), tuple(factor * N for N in nb0.N2))
        return model.with_(parametric=small, norm_bounded=nb)
    An, Bn, nb = parametric_to_norm_bounded(model.A, model.B, small)
    return model.with_(A=An, B=Bn, parametric=small, norm_bounded=nb)


def _par(model: TSModel) -> Parametric:
    par = model.parametric
    if par is None:
        raise ValueError(f"parametric-Lyapunov design needs parametric uncertainty (eq. 4.7); "
                         f"model {model.name!r} has none")
    if par.rate_box.size == 0:
        raise ValueError(f"model {model.name!r}: the rate box (eq. 4.18) is empty")
    return par


# ------------------------------------------------------------ the system
@dataclass(frozen=True)
class PLFSystem:
    """Closed-loop data for the PLF conditions (all rules): A0 (r, N, N), Al (L, r, N, N),
    B0 (r, N, m), Bl (L, r, N, m), D (r, N, nw) or None, Qbar (r, N, N) or None, boxes."""

    A0: np.ndarray
    Al: np.ndarray
    B0: np.ndarray
    Bl: np.ndarray
    D: np.ndarray | None
    Qbar: np.ndarray | None
    theta_box: np.ndarray
    rate_box: np.ndarray
    kind: str   # "stability" | "hinf" | "tracking"

    @property
    def n(self) -> int:
        return self.A0.shape[1]

    @property
    def r(self) -> int:
        return self.A0.shape[0]

    @property
    def L(self) -> int:
        return self.Al.shape[0]

    def closed_loop(self, K: np.ndarray, theta) -> np.ndarray:
        """A_i(theta) + B_i(theta) K_j for all (i, j): (r, r, N, N)."""
        th = np.asarray(theta, dtype=float)
        A = self.A0 + np.tensordot(th, self.Al, axes=1)
        B = self.B0 + np.tensordot(th, self.Bl, axes=1)
        return A[:, None] + np.einsum("inm,jmk->ijnk", B, K)


def plf_system(model: TSModel, kind: str = "stability", *, Q=None, Ar=None, Dr=None) -> PLFSystem:
    """Build the data of Thm 4.3 (``kind="stability"``), Thm 4.5 (``"hinf"``, weight Q on y = C x)
    or Thm 4.7 (``"tracking"``, augmented system (4.67) with reference A_r, D_r, weight Q on e)."""
    refuse_state_channel(model, "Theorems 4.3/4.5/4.7 (PLF)")
    par = _par(model)
    n, r, m = model.n_states, model.n_rules, model.n_inputs
    if kind == "stability":
        return PLFSystem(model.A, par.A, model.B, par.B, None, None, par.theta_box, par.rate_box, kind)
    if model.D is None:
        raise ValueError(f"H-infinity design needs disturbance matrices D_i; model {model.name!r} has none")
    if kind == "hinf":
        if model.C is None:
            raise ValueError(f"H-infinity design needs output matrices C_i; model {model.name!r} has none")
        refuse_output_channel(model, "Theorem 4.5 (PLF H-infinity)")
        q = model.C.shape[1]
        Qw = weight("Q", 1.0 if Q is None else Q, q)
        Qbar = np.einsum("iqn,qp,ipk->ink", model.C, Qw, model.C)
        return PLFSystem(model.A, par.A, model.B, par.B, model.D, Qbar, par.theta_box, par.rate_box, kind)
    if kind != "tracking":
        raise ValueError(f"kind must be 'stability', 'hinf' or 'tracking', got {kind!r}")
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    if Dr.shape[0] != n:
        raise ValueError(f"D_r must have {n} rows, got shape {Dr.shape}")
    Qw = weight("Q", Q, n)
    N, L, nw, nr = 2 * n, par.n_params, model.n_disturbances, Dr.shape[1]
    A0 = np.zeros((r, N, N))
    A0[:, :n, :n] = model.A
    A0[:, :n, n:] = model.A - Ar
    A0[:, n:, n:] = Ar
    Al = np.zeros((L, r, N, N))
    Al[:, :, :n, :n] = par.A
    Al[:, :, :n, n:] = par.A
    B0 = np.zeros((r, N, m))
    B0[:, :n] = model.B
    Bl = np.zeros((L, r, N, m))
    Bl[:, :, :n] = par.B
    D = np.zeros((r, N, nw + nr))
    D[:, :n, :nw] = model.D
    D[:, :n, nw:] = -Dr
    D[:, n:, nw:] = Dr
    Qbar = np.zeros((r, N, N))
    Qbar[:, :n, :n] = Qw
    return PLFSystem(A0, Al, B0, Bl, D, Qbar, par.theta_box, par.rate_box, kind)


def _gamma_block(sysd: PLFSystem, Acl, P_nu, dP, i, g2):
    """Gamma_ij(nu, w) of (4.22) / (4.38) / (4.69) for a given closed-loop matrix."""
    lam = he(Acl.T @ P_nu) + dP
    if sysd.Qbar is not None:
        lam = lam + sysd.Qbar[i]
    if sysd.D is None:
        return [[lam]]
    return [[lam], [sysd.D[i].T @ P_nu, -g2 * np.eye(sysd.D.shape[2])]]


@dataclass
class PLFAnalysis:
    """Outcome of the PLF conditions for fixed gains: P0, P_l (L, N, N), gamma^2 (or None)."""

    P0: np.ndarray
    Pl: np.ndarray
    gamma2: float | None
    info: SolveInfo
    report: object
    n_lmis: int
    build_time: float


_EQS = {"stability": ("(4.21)", "(4.22)", "(4.23)", "(4.24)", "(4.25)", "Theorem 4.3 (eq. 4.21-4.25)"),
        "hinf": ("(4.37)", "(4.38)", "(4.39)", "(4.40)", "(4.41)", "Theorem 4.5 (eq. 4.37-4.41)"),
        "tracking": ("(4.68)", "(4.69)", "(4.70)", "(4.71)", "(4.72)", "Theorem 4.7 (eq. 4.68-4.72)")}


def _build(sysd: PLFSystem, K, level, margin: float, scale: float, pairs):
    """The LMIProblem of Thm 4.3 / 4.5 / 4.7 for fixed gains; ``level``: None (minimize gamma^2),
    a number, or the string "parameter" (gamma^2 as a parameter set before each solve)."""
    K = np.asarray(K, dtype=float)
    r, N, L = sysd.r, sysd.n, sysd.L
    if K.ndim != 3 or K.shape[0] != r or K.shape[2] != N:
        raise ValueError(f"gains must be (rules={r}, m, {N}), got {K.shape}")
    e_pos, e_ii, e_ij, e_pii, e_pij, theorem = _EQS[sysd.kind]
    prob = LMIProblem(theorem, scale=scale, margin=margin)
    P0 = prob.sym("P0", N)
    Pl = [prob.sym(f"P{l + 1}", N) for l in range(L)]
    g2 = None
    if sysd.D is not None:
        g2 = (prob.scalar("gamma2") if level is None else
              prob.parameter("gamma2_level") if isinstance(level, str) else float(level))
    V = box_vertices(sysd.theta_box)
    W = box_vertices(sysd.rate_box)
    for v in V:
        prob.lmi(f"{e_pos} P(nu) > 0", f"nu={v.round(4).tolist()}", P0 + sum(v[l] * Pl[l] for l in range(L)), sense=">")
    for v in V:
        Pv = P0 + sum(v[l] * Pl[l] for l in range(L))
        Acl = sysd.closed_loop(K, v)
        for w in W:
            dP = sum(w[l] * Pl[l] for l in range(L))
            G = {}
            for i in range(r):
                for j in range(r):
                    G[(i, j)] = assemble(_gamma_block(sysd, Acl[i, j], Pv, dP, i, g2))
            tag = f"nu={v.round(4).tolist()},w={w.round(4).tolist()}"
            for i in range(r):
                prob.lmi(f"{e_ii} Gamma_ii(nu,w) < 0", f"i={i + 1},{tag}", G[(i, i)], sense="<")
            for i in range(r):
                for j in range(r):
                    if i != j and (pairs is None or (min(i, j), max(i, j)) in pairs):
                        prob.lmi(f"{e_ij} Gamma_ii/(r-1) + (Gamma_ij + Gamma_ji)/2 < 0", f"i={i + 1},j={j + 1},{tag}",
                                 G[(i, i)] * (1.0 / (r - 1)) + 0.5 * (G[(i, j)] + G[(j, i)]), sense="<")
    # multiconvexity (4.24)-(4.25): curvature of Gamma along theta_l
    for l in range(L):
        Acl_l = sysd.Al[l][:, None] + np.einsum("inm,jmk->ijnk", sysd.Bl[l], K)
        if not np.any(Acl_l):
            continue   # Gamma is affine in theta_l: no curvature condition
        Pi = {(i, j): he(Acl_l[i, j].T @ Pl[l]) for i in range(r) for j in range(r)}
        for i in range(r):
            prob.lmi(f"{e_pii} Pi_lii >= 0", f"l={l + 1},i={i + 1}", Pi[(i, i)], sense=">=")
        for i in range(r):
            for j in range(r):
                if i != j and (pairs is None or (min(i, j), max(i, j)) in pairs):
                    prob.lmi(f"{e_pij} Pi_lii/(r-1) + (Pi_lij + Pi_lji)/2 >= 0", f"l={l + 1},i={i + 1},j={j + 1}",
                             Pi[(i, i)] * (1.0 / (r - 1)) + 0.5 * (Pi[(i, j)] + Pi[(j, i)]), sense=">=")
    if g2 is not None and level is None:
        prob.lmi("gamma^2 > 0", "gamma2", [[g2]], sense=">")
        prob.minimize(g2)
    return prob, g2


def _analysis(sysd, prob, sol, g2v, build) -> PLFAnalysis:
    return PLFAnalysis(P0=sol["P0"], Pl=np.stack([sol[f"P{l + 1}"] for l in range(sysd.L)]), gamma2=g2v,
                       info=sol.info, report=sol.report, n_lmis=prob.n_lmis, build_time=build)


def plf_analysis(sysd: PLFSystem, K, *, gamma2: float | None = None, solver: str = "auto",
                 margin: float = 1e-6, scale: float = 1.0, pairs=None) -> PLFAnalysis:
    """Solve the PLF conditions of Thm 4.3 / 4.5 / 4.7 for fixed gains K (r, m, N).

    For the H-infinity kinds, ``gamma2=None`` minimizes gamma^2 (the "min gamma^2 subject to
    (4.37)-(4.41)" after Thm 4.7); otherwise gamma^2 is the given level.  Raises
    InfeasibleDesign / SolverFailure / NotVerified from the LMI layer.
    """
    t0 = time.perf_counter()
    prob, _ = _build(sysd, K, gamma2, margin, scale, pairs)
    build = time.perf_counter() - t0
    sol = prob.solve(solver)
    g2v = None if sysd.D is None else (float(sol["gamma2"]) if gamma2 is None else float(gamma2))
    return _analysis(sysd, prob, sol, g2v, build)


class PLFLevelCheck:
    """The conditions of Thm 4.5 / 4.7 for fixed gains K, compiled once with gamma^2 (rho^2) as a
    parameter: ``check(level)`` re-solves the compiled problem at that level (PLFAnalysis, or
    InfeasibleDesign / SolverFailure / NotVerified); ``passes(level)`` -> bool;
    ``bracket(lo, hi, rel_tol)`` bisects the smallest passing level (``hi`` must pass, ``lo`` not)
    with feasibility solves only -- on ill-conditioned gains (Table 4.1) much cheaper than the
    minimization, whose solvers stop at 'inaccurate' points."""

    def __init__(self, sysd: PLFSystem, K, *, solver: str = "auto", margin: float = 1e-6, scale: float = 1.0,
                 pairs=None):
        if sysd.D is None:
            raise ValueError("a level check needs an H-infinity system (kind 'hinf' or 'tracking')")
        t0 = time.perf_counter()
        self.sysd, self.solver = sysd, solver
        self.prob, self.param = _build(sysd, K, "parameter", margin, scale, pairs)
        self.build_time = time.perf_counter() - t0
        self.history: list[tuple[float, str]] = []

    def check(self, level: float) -> PLFAnalysis:
        if not (np.isfinite(level) and level > 0):
            raise ValueError(f"level must be a positive number, got {level!r}")
        self.param.value = float(level)
        try:
            sol = self.prob.solve(self.solver)
        except LMIError as exc:
            self.history.append((float(level), type(exc).__name__))
            raise
        self.history.append((float(level), "feasible"))
        return _analysis(self.sysd, self.prob, sol, float(level), self.build_time)

    def passes(self, level: float) -> bool:
        try:
            self.check(level)
            return True
        except (InfeasibleDesign, SolverFailure, NotVerified):
            return False

    def bracket(self, lo: float, hi: float, rel_tol: float = 0.01) -> tuple[float, float]:
        """(not passing, passing) with (hi - lo) <= rel_tol * hi; ValueError if ``hi`` does not
        pass or ``lo`` does."""
        if not self.passes(hi):
            raise ValueError(f"the upper level {hi!r} does not pass")
        if self.passes(lo):
            raise ValueError(f"the lower level {lo!r} passes")
        while hi - lo > rel_tol * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if self.passes(mid) else (mid, hi)
        return lo, hi


def check_plf(sysd: PLFSystem, K, P0, Pl, gamma2: float | None = None, *, n_samples: int = 2000,
              seed: int = 0) -> dict:
    """Numpy check of the PLF certificate off the vertices.

    Samples theta uniformly in the parameter box, the rate uniformly in the rate box and the
    memberships uniformly on the simplex, and evaluates lambda_max of the blended condition
    sum_ij mu_i mu_j Gamma_ij(theta, w) (must be < 0) and lambda_min of P(theta) (> 0); the
    vertices of both boxes are included.  Returns the worst values and whether both hold.
    """
    K = np.asarray(K, dtype=float)
    rng = np.random.default_rng(seed)
    lo, hi = sysd.theta_box.T
    vlo, vhi = sysd.rate_box.T
    thetas = np.vstack([box_vertices(sysd.theta_box), lo + (hi - lo) * rng.random((n_samples, sysd.L))])
    rates = np.vstack([box_vertices(sysd.rate_box), vlo + (vhi - vlo) * rng.random((n_samples, sysd.L))])
    r = sysd.r
    worst_gamma, worst_P = -np.inf, np.inf
    for k in range(max(len(thetas), len(rates))):
        th = thetas[k % len(thetas)]
        w = rates[k % len(rates)]
        mu = rng.dirichlet(np.ones(r)) if k >= 2 ** sysd.L else np.eye(r)[k % r]
        P = P0 + np.tensordot(th, Pl, axes=1)
        dP = np.tensordot(w, Pl, axes=1)
        Acl = np.einsum("i,j,ijnk->nk", mu, mu, sysd.closed_loop(K, th))
        lam = Acl.T @ P + P @ Acl + dP
        if sysd.Qbar is not None:
            lam = lam + np.einsum("i,ink->nk", mu, sysd.Qbar)
        if sysd.D is not None:
            Dm = np.einsum("i,ink->nk", mu, sysd.D)
            nw = Dm.shape[1]
            G = np.block([[lam, P @ Dm], [Dm.T @ P, -gamma2 * np.eye(nw)]])
        else:
            G = lam
        worst_gamma = max(worst_gamma, float(np.linalg.eigvalsh(0.5 * (G + G.T))[-1]))
        worst_P = min(worst_P, float(np.linalg.eigvalsh(0.5 * (P + P.T))[0]))
    return {"n_samples": int(max(len(thetas), len(rates))), "max_eig_condition": worst_gamma,
            "min_eig_P": worst_P, "passed": bool(worst_gamma < 0 and worst_P > 0)}


