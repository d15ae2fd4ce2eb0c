"""Parametric Lyapunov functions: thesis Chapter 4, Sec. 4.3-4.4.

Model (4.7)/(4.8)/(4.36): xdot = sum_i mu_i (A_i(theta) x + B_i(theta) u + D_i w) with
A_i(theta) = A_i0 + sum_l theta_l A_il, B_i(theta) likewise (``models.uncertainty.Parametric``),
theta in the parameter box (4.17) and dtheta/dt in the rate box (4.18); V and W are their 2^L
vertex sets (4.19)-(4.20).  Lyapunov function V = x' P(theta) x, P(theta) = P0 + sum_l theta_l P_l
(4.9).

For fixed PDC gains K_j the conditions of the theorems are LMIs in (P0, P_l, gamma^2):

* Theorem 4.3 (stabilization, eq. 4.21-4.25):
      P(nu) > 0 for nu in V                                              (4.21)
      Gamma_ij(nu, w) = He((A_i(nu) + B_i(nu) K_j)' P(nu)) + (P(w) - P0),  Tuan relaxation
      of Gamma at every (nu, w) in V x W                                  (4.22)-(4.23)
      Pi_lij = He((A_il + B_il K_j)' P_l) >= 0, Tuan relaxation           (4.24)-(4.25)
  (P(w) - P0 = sum_l w_l P_l is dP/dt at the rate vertex w; the Pi conditions make the condition
  multiconvex in theta, so the vertices suffice).
* Theorem 4.5 (H-infinity, eq. 4.37-4.41): Gamma_ij = [[Lambda_ij, *], [D_i' P(nu), -gamma^2 I]]
  with Lambda_ij = He((A_i(nu) + B_i(nu) K_j)' P(nu)) + (P(w) - P0) + C_i' Q C_i; certifies
  int y'Qy <= gamma^2 int w'w from x(0) = 0 (4.32), (4.42)-(4.47).
* Theorem 4.7 (H-infinity tracking, eq. 4.67-4.72) on the augmented system (4.67) in
  x~ = (e, x_r), w~ = (w, r): A~_0i = [[A_0i, A_0i - A_r], [0, A_r]], A~_li = [[A_li, A_li], [0, 0]],
  B~ = [B; 0], D~_i = [[D_i, -D_r], [0, D_r]], Q~ = diag(Q, 0), K~_j = [K1_j, K2_j].  The printed
  Lambda of Thm 4.7 has "- (P(w) - P0)"; the proof (4.74) has "+ dP/dt", which is what is
  implemented (the minus sign is a typo: with it the rate term would have the wrong sign in
  dV/dt).

The bilinear coupling of K_j and P(theta) is broken by Algorithm 4.1/4.2 (ILMI, ``ilmi``):
gains from the fixed-Lyapunov theorem (Thm 4.1 / 4.4 / 4.6) on the parameter box shrunk by
(1 - c sigma), then the PLF conditions above on the full box, for c = 0, 1, 2, ... while
1 - c sigma > 0.  The iteration history (factor, fixed-LF status, PLF status, gamma^2, times)
is kept in ``DesignResult.extras["ilmi"]``.

Verification: every vertex LMI is checked in numpy by the LMI layer, and ``check_plf`` checks
the blended condition sum_ij mu_i mu_j Gamma_ij(theta, w) < 0 and P(theta) > 0 on a random
sample of the theta box, the rate box and the membership simplex (the multiconvexity argument
says the vertex LMIs imply it; the sample is an independent check of that argument and of the
assembly).
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np

from models.library import parametric_to_norm_bounded
from models.ts_model import TSModel
from models.uncertainty import NormBounded, Parametric

from .blocks import hurwitz, weight
from .core import InfeasibleDesign, LMIError, LMIProblem, NotVerified, SolveInfo, SolverFailure, assemble, he
from .result import DesignResult

__all__ = ["box_vertices", "shrink_box", "shrunk_model", "PLFSystem", "plf_system", "plf_analysis",
           "PLFAnalysis", "check_plf", "ilmi", "ILMIFailed", "plf_stabilize", "plf_hinf",
           "plf_hinf_tracking"]


class ILMIFailed(LMIError):
    """Algorithm 4.1/4.2 found no gains that pass the PLF conditions; carries the history."""

    def __init__(self, theorem: str, history: list[dict]):
        self.theorem, self.history = theorem, history
        lines = "; ".join(f"factor {h['factor']:.2f}: fixed-LF {h['fixed_status']}"
                          + (f", PLF {h['plf_status']}" if h['plf_status'] else " (PLF step not reached)")
                          for h in history)
        super().__init__(f"{theorem}: ILMI did not converge in {len(history)} iterations "
                         f"(no gains passed the parametric-Lyapunov conditions): {lines}")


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
    par = _par(model)
    n, r, m = model.n_states, model.n_rules, model.n_inputs
    if kind == "stability":
        return PLFSystem(model.A, par.A, model.B, par.B, None, None, par.theta_box, par.rate_box, kind)
    if model.D is None:
        raise ValueError(f"H-infinity design needs disturbance matrices D_i; model {model.name!r} has none")
    if kind == "hinf":
        if model.C is None:
            raise ValueError(f"H-infinity design needs output matrices C_i; model {model.name!r} has none")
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


def plf_analysis(sysd: PLFSystem, K, *, gamma2: float | None = None, solver: str = "auto",
                 margin: float = 1e-6, scale: float = 1.0, pairs=None) -> PLFAnalysis:
    """Solve the PLF conditions of Thm 4.3 / 4.5 / 4.7 for fixed gains K (r, m, N).

    For the H-infinity kinds, ``gamma2=None`` minimizes gamma^2 (the "min gamma^2 subject to
    (4.37)-(4.41)" after Thm 4.7); otherwise gamma^2 is the given level.  Raises
    InfeasibleDesign / SolverFailure / NotVerified from the LMI layer.
    """
    K = np.asarray(K, dtype=float)
    r, N, L = sysd.r, sysd.n, sysd.L
    if K.shape[0] != r or K.shape[2] != N:
        raise ValueError(f"gains must be (rules={r}, m, {N}), got {K.shape}")
    e_pos, e_ii, e_ij, e_pii, e_pij, theorem = _EQS[sysd.kind]
    t0 = time.perf_counter()
    prob = LMIProblem(theorem, scale=scale, margin=margin)
    P0 = prob.sym("P0", N)
    Pl = [prob.sym(f"P{l + 1}", N) for l in range(L)]
    g2 = None
    if sysd.D is not None:
        g2 = prob.scalar("gamma2") if gamma2 is None else float(gamma2)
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
    if g2 is not None and gamma2 is None:
        prob.lmi("gamma^2 > 0", "gamma2", [[g2]], sense=">")
        prob.minimize(g2)
    build = time.perf_counter() - t0
    sol = prob.solve(solver)
    g2v = None if sysd.D is None else (float(sol["gamma2"]) if gamma2 is None else float(gamma2))
    return PLFAnalysis(P0=sol["P0"], Pl=np.stack([sol[f"P{l + 1}"] for l in range(L)]), gamma2=g2v,
                       info=sol.info, report=sol.report, n_lmis=prob.n_lmis, build_time=build)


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
    r, N = sysd.r, sysd.n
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


# ------------------------------------------------------------------ ILMI
def ilmi(fixed_design, sysd: PLFSystem, model: TSModel, *, sigma: float = 0.05, gamma2: float | None = None,
         mode: str = "first", solver: str = "auto", margin: float = 1e-6, theorem: str = "",
         gain_of=None) -> tuple[np.ndarray, PLFAnalysis, list[dict], DesignResult]:
    """Algorithm 4.1 / 4.2: iterate factor = 1 - c sigma (c = 0, 1, ... while factor > 0).

    Step 3: ``fixed_design(shrunk_model(model, factor))`` -> DesignResult with fixed-LF gains
    (InfeasibleDesign -> next factor).  Step 4: PLF conditions with those gains on the full box
    (``plf_analysis``).  ``mode="first"`` stops at the first factor whose gains pass Step 4 (the
    reading under which the thesis's "feasible with c sigma = 0.9" is the outcome of the loop);
    ``mode="best"`` runs every factor and keeps the smallest gamma^2 (the minimum-gamma^2
    problem).  Returns (gains, analysis, history, fixed design); raises ILMIFailed with the
    history when no factor passes.
    """
    if not 0 < sigma < 1:
        raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
    if mode not in ("first", "best"):
        raise ValueError(f"mode must be 'first' or 'best', got {mode!r}")
    gain_of = gain_of or (lambda d: d.gains["K"])
    history, best = [], None
    c = 0
    while True:
        factor = 1.0 - c * sigma
        if factor <= 1e-12:
            break
        h = {"c": c, "factor": round(factor, 12), "fixed_status": "", "plf_status": "", "gamma2": None,
             "fixed_bound": None, "fixed_time": 0.0, "plf_time": 0.0, "plf_build_time": 0.0, "K_norm": None}
        t0 = time.perf_counter()
        try:
            fixed = fixed_design(shrunk_model(model, factor))
            h["fixed_status"] = "feasible"
            h["fixed_bound"] = fixed.bound.get("value")
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            h["fixed_status"] = f"{type(exc).__name__}"
            h["fixed_time"] = time.perf_counter() - t0
            history.append(h)
            c += 1
            continue
        h["fixed_time"] = time.perf_counter() - t0
        K = gain_of(fixed)
        h["K_norm"] = float(np.max(np.abs(K)))
        t1 = time.perf_counter()
        try:
            an = plf_analysis(sysd, K, gamma2=gamma2, solver=solver, margin=margin)
            h["plf_status"] = "feasible"
            h["gamma2"] = an.gamma2
            h["plf_build_time"] = an.build_time
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            an = None
            h["plf_status"] = f"{type(exc).__name__}"
        h["plf_time"] = time.perf_counter() - t1
        history.append(h)
        if an is not None:
            if best is None or (mode == "best" and an.gamma2 is not None and an.gamma2 < best[1].gamma2):
                best = (K, an, fixed)
            if mode == "first":
                break
        c += 1
    if best is None:
        raise ILMIFailed(theorem or _EQS[sysd.kind][-1], history)
    return best[0], best[1], history, best[2]


def _result(method, law, gains, an: PLFAnalysis, sysd, history, fixed, model, params, bound_kind, n_samples):
    K = np.concatenate([gains["K1"], gains["K2"]], axis=2) if law == "tracking_e" else gains["K"]
    check = check_plf(sysd, K, an.P0, an.Pl, an.gamma2, n_samples=n_samples)
    lyap = {"P0": an.P0, "Pl": an.Pl}
    bound = {"kind": bound_kind, "value": float("nan") if an.gamma2 is None else an.gamma2,
             "minimized": params.get("gamma2", params.get("rho2")) is None}
    extras = {"ilmi": history, "sample_check": check,
              "ilmi_time_s": float(sum(h["fixed_time"] + h["plf_time"] for h in history)),
              "final_iteration_time_s": float(history[-1]["fixed_time"] + history[-1]["plf_time"]) if history else 0.0,
              "fixed_lf_bound": fixed.bound.get("value"), "fixed_lf_gains": {k: v for k, v in fixed.gains.items()}}
    return DesignResult(theorem=_EQS[sysd.kind][-1] + " with Algorithm " + ("4.1" if sysd.kind == "stability" else "4.2"),
                        method=method, law=law, gains=gains, lyapunov=lyap, bound=bound, params=params,
                        info=an.info, report=an.report, model=model, extras=extras)


def _tuan(relaxation):
    if relaxation != "tuan":
        raise ValueError(f"the parametric-Lyapunov theorems are stated with the Lemma A.1 (Tuan) relaxation; "
                         f"relaxation={relaxation!r} is not implemented for them")


def plf_stabilize(model: TSModel, *, sigma: float = 0.05, relaxation: str = "tuan", gain_limits=None, mode: str = "first",
                  solver: str = "auto", margin: float = 1e-6, n_samples: int = 500) -> DesignResult:
    """Theorem 4.3 (eq. 4.21-4.25) with Algorithm 4.1; fixed-LF step: Theorem 4.1."""
    from .robust import robust_stabilize
    _tuan(relaxation)
    sysd = plf_system(model, "stability")
    K, an, hist, fixed = ilmi(lambda m: robust_stabilize(m, gain_limits=gain_limits, solver=solver),
                              sysd, model, sigma=sigma, mode=mode, solver=solver, margin=margin)
    return _result("plf-stabilize", "regulation", {"K": K}, an, sysd, hist, fixed, model,
                   {"sigma": sigma, "gain_limits": gain_limits, "mode": mode}, "stable", n_samples)


def plf_hinf(model: TSModel, Q=1.0, *, gamma2: float | None = None, sigma: float = 0.05, relaxation: str = "tuan", gain_limits=None,
             mode: str | None = None, fixed_gamma2: float | None = None, solver: str = "auto",
             margin: float = 1e-6, n_samples: int = 500) -> DesignResult:
    """Theorem 4.5 (eq. 4.37-4.41) with Algorithm 4.2; fixed-LF step: Theorem 4.4.

    ``gamma2`` given: Step 3 designs at that level (``fixed_gamma2`` overrides it) and Step 4
    checks it; the loop stops at the first passing factor (``mode="first"``).  ``gamma2=None``:
    Step 3 minimizes the fixed-LF gamma^2 on the shrunk box, Step 4 minimizes the PLF gamma^2
    with those gains, over every factor (``mode="best"``)."""
    from .hinf import hinf_stabilize
    _tuan(relaxation)
    if gamma2 is not None and not gamma2 > 0:
        raise ValueError(f"gamma2 must be positive, got {gamma2!r}")
    mode = mode or ("best" if gamma2 is None else "first")
    fg2 = fixed_gamma2 if fixed_gamma2 is not None else gamma2
    sysd = plf_system(model, "hinf", Q=Q)
    K, an, hist, fixed = ilmi(lambda m: hinf_stabilize(m, Q, gamma2=fg2, robust=True, gain_limits=gain_limits,
                                                        solver=solver),
                              sysd, model, sigma=sigma, gamma2=gamma2, mode=mode, solver=solver, margin=margin)
    return _result("plf-hinf", "regulation", {"K": K}, an, sysd, hist, fixed, model,
                   {"Q": Q, "gamma2": gamma2, "sigma": sigma, "gain_limits": gain_limits, "mode": mode,
                    "fixed_gamma2": fg2}, "gamma2", n_samples)


def plf_hinf_tracking(model: TSModel, Ar, Q, *, Dr=None, rho2: float | None = None, sigma: float = 0.05, relaxation: str = "tuan",
                      gain_limits=None, mode: str | None = None, fixed_rho2: float | None = None,
                      solver: str = "auto", margin: float = 1e-6, n_samples: int = 500) -> DesignResult:
    """Theorem 4.7 (eq. 4.67-4.72) with the Algorithm 4.2 iteration; fixed-LF step: Theorem 4.6."""
    from .hinf import hinf_tracking
    _tuan(relaxation)
    if rho2 is not None and not rho2 > 0:
        raise ValueError(f"rho2 must be positive, got {rho2!r}")
    mode = mode or ("best" if rho2 is None else "first")
    fr2 = fixed_rho2 if fixed_rho2 is not None else rho2
    sysd = plf_system(model, "tracking", Q=Q, Ar=Ar, Dr=Dr)
    n = model.n_states
    K, an, hist, fixed = ilmi(lambda m: hinf_tracking(m, Ar, Q, Dr=Dr, rho2=fr2, robust=True, gain_limits=gain_limits,
                                                       solver=solver),
                              sysd, model, sigma=sigma, gamma2=rho2, mode=mode, solver=solver, margin=margin,
                              gain_of=lambda d: np.concatenate([d.gains["K1"], d.gains["K2"]], axis=2))
    return _result("plf-hinf-tracking", "tracking_e", {"K1": K[:, :, :n], "K2": K[:, :, n:]}, an, sysd, hist,
                   fixed, model, {"Q": Q, "Ar": np.asarray(Ar, float), "Dr": Dr, "rho2": rho2, "sigma": sigma,
                                  "gain_limits": gain_limits, "mode": mode, "fixed_rho2": fr2}, "rho2", n_samples)
