"""Algorithm 4.1 / 4.2 (ILMI) and the designs of Thm 4.3 / 4.5 / 4.7 built on it (see the package
docstring)."""
from __future__ import annotations

import time

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from ..core import InfeasibleDesign, LMIError, NotVerified, SolverFailure
from ..result import DesignResult
from .conditions import (
    _EQS,
    PLFAnalysis,
    PLFSystem,
    check_plf,
    plf_analysis,
    plf_system,
    shrunk_model,
)

__all__ = ["ILMIFailed", "ilmi", "plf_hinf", "plf_hinf_tracking", "plf_stabilize"]


class ILMIFailed(LMIError):
    """Algorithm 4.1/4.2 found no gains that pass the PLF conditions; carries the history."""

    def __init__(self, theorem: str, history: list[dict]):
        self.theorem, self.history = theorem, history
        lines = "; ".join(f"factor {h['factor']:.2f}: fixed-LF {h['fixed_status']}"
                          + (f", PLF {h['plf_status']}" if h['plf_status'] else " (PLF step not reached)")
                          for h in history)
        super().__init__(f"{theorem}: ILMI did not converge in {len(history)} iterations "
                         f"(no gains passed the parametric-Lyapunov conditions): {lines}")


# ------------------------------------------------------------------ ILMI
def ilmi(fixed_design, sysd: PLFSystem, model: TSModel, *, sigma: float = 0.05, gamma2: float | None = None,
         mode: str = "first", solver: str = "auto", margin: float = 1e-6, theorem: str = "",
         gain_of=None) -> tuple[np.ndarray, PLFAnalysis, list[dict], DesignResult]:
    """Algorithm 4.1 / 4.2: iterate factor = 1 - c sigma (c = 0, 1, ... while factor > 0).

    Step 3: ``fixed_design(shrunk_model(model, factor))`` -> DesignResult with fixed-LF gains
    (InfeasibleDesign -> next factor).  Step 4: PLF conditions with those gains on the full box
    (``plf_analysis``).  ``mode="first"`` stops at the first factor whose gains pass Step 4
    (trying smaller factors past a Step-4 failure); ``mode="best"`` runs every factor and keeps
    the smallest gamma^2; ``mode="thesis"`` follows Steps 3-6 as printed: a passing Step 4 goes on
    to Step 5 (shrink, Step 3 again), the first Step-4 failure after that goes to Step 6, which
    keeps the gains of the latest pass (a Step-4 failure before any pass ends the run too).
    Returns (gains, analysis, history, fixed design); raises ILMIFailed with the history when
    no factor passes.
    """
    if not 0 < sigma < 1:
        raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
    if mode not in ("first", "best", "thesis"):
        raise ValueError(f"mode must be 'first', 'best' or 'thesis', got {mode!r}")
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
            if best is None or mode == "thesis" or (mode == "best" and an.gamma2 is not None
                                                   and an.gamma2 < best[1].gamma2):
                best = (K, an, fixed)
            if mode == "first":
                break
        elif mode == "thesis":
            break   # Step 4 infeasible -> Step 6
        c += 1
    if best is None:
        raise ILMIFailed(theorem or _EQS[sysd.kind][-1], history)
    return best[0], best[1], history, best[2]


def _result(method, law, gains, an: PLFAnalysis, sysd, history, fixed, model, params, bound_kind, n_samples):
    K = np.concatenate([gains["K1"], gains["K2"]], axis=2) if law == "tracking_e" else gains["K"]
    check = check_plf(sysd, K, an.P0, an.Pl, an.gamma2, n_samples=n_samples)
    lyap = {"P0": an.P0, "Pl": an.Pl}
    bound = {"kind": bound_kind, "value": float("nan") if an.gamma2 is None else an.gamma2,
             # a level is minimized only by the designs that have one (not plf_stabilize's "stable")
             "minimized": bound_kind != "stable" and params.get("gamma2", params.get("rho2")) is None}
    extras = {"ilmi": history, "sample_check": check,
              "ilmi_time_s": float(sum(h["fixed_time"] + h["plf_time"] for h in history)),
              "final_iteration_time_s": float(history[-1]["fixed_time"] + history[-1]["plf_time"]) if history else 0.0,
              "fixed_lf_bound": fixed.bound.get("value"), "fixed_lf_gains": {k: v for k, v in fixed.gains.items()}}
    return DesignResult(theorem=(_EQS[sysd.kind][-1] + " with Algorithm "
                                 + ("4.1" if sysd.kind == "stability" else "4.2")),
                        method=method, law=law, gains=gains, lyapunov=lyap, bound=bound, params=params,
                        info=an.info, report=an.report, model=model, extras=extras)


def _tuan(relaxation):
    if relaxation != "tuan":
        raise ValueError(f"the parametric-Lyapunov theorems are stated with the Lemma A.1 (Tuan) relaxation; "
                         f"relaxation={relaxation!r} is not implemented for them")


def plf_stabilize(model: TSModel, *, sigma: float = 0.05, relaxation: str = "tuan", gain_limits=None,
                  mode: str = "first", solver: str = "auto", margin: float = 1e-6,
                  n_samples: int = 500) -> DesignResult:
    """Theorem 4.3 (eq. 4.21-4.25) with Algorithm 4.1; fixed-LF step: Theorem 4.1.

    Stabilization with the parametric Lyapunov function V = x' P(theta) x, P(theta) = P0 +
    sum_l theta_l P_l (4.9): P(nu) > 0 (4.21), the relaxed Gamma_ij(nu, w) < 0 (4.22)-(4.23) and the
    multiconvexity conditions Pi_lij >= 0 (4.24)-(4.25) at the vertices of the parameter and rate
    boxes, for gains from Theorem 4.1 (``robust_stabilize``) on the box shrunk by 1 - c sigma
    (Algorithm 4.1, package docstring).

    Parameters
    ----------
    model : TSModel
        The T-S model with parametric uncertainty A_i(theta), B_i(theta), its parameter box (4.17)
        and rate box (4.18), and the norm-bounded form (eq. 4.3) the fixed-LF step uses.
    sigma : float, optional
        The shrink step of Algorithm 4.1: factors 1, 1 - sigma, 1 - 2 sigma, ... (default 0.05).
    relaxation : str, optional
        Only "tuan" (Lemma A.1), the relaxation the theorems are stated with.
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 for the fixed-LF step (Theorem 4.1).
    mode : {"first", "best", "thesis"}, optional
        "first" (default): stop at the first factor whose gains pass; "best": every factor (no
        level here: the first pass is kept); "thesis": Steps 3-6 as printed (``ilmi``).
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route of both steps.
    margin : float, optional
        Relative strictness margin of the PLF conditions.
    n_samples : int, optional
        Random points of the boxes and the membership simplex in ``extras["sample_check"]``
        (default 500; the vertices are always included).

    Returns
    -------
    DesignResult
        ``method="plf-stabilize"``, law ``"regulation"``, ``gains["K"]`` (r, m, n);
        ``lyapunov["P0"]`` (n, n) and ``lyapunov["Pl"]`` (L, n, n), P(theta) = P0 + sum_l theta_l
        P_l; ``bound`` of kind ``"stable"`` (``value`` nan); ``extras["ilmi"]`` the iteration history
        (factor, fixed-LF and PLF status, times),
        ``extras["sample_check"]`` the numpy check of the blended condition off the vertices
        (``check_plf``), ``extras["fixed_lf_gains"]`` and ``extras["fixed_lf_bound"]``.

    Raises
    ------
    ILMIFailed
        No factor 1 - c sigma > 0 gives gains that pass the PLF conditions; carries the history.
    ValueError
        A model without parametric uncertainty (eq. 4.7) or with an empty rate box, a relaxation
        other than "tuan", ``sigma`` outside (0, 1), or an unknown ``mode``.

    Examples
    --------
    The pendulum of eq. (4.81): three parameters, rates in [-4, 4]:

    >>> from tsfuzzy import get_model, plf_stabilize
    >>> d = plf_stabilize(get_model("pendulum_2rule"))
    >>> d.verified, d.extras["sample_check"]["passed"], d.bound["kind"]
    (True, True, 'stable')
    >>> d.gains["K"].shape, d.lyapunov["P0"].shape, d.lyapunov["Pl"].shape
    ((2, 1, 2), (2, 2), (3, 2, 2))
    """
    from ..robust import robust_stabilize
    _tuan(relaxation)
    sysd = plf_system(model, "stability")
    K, an, hist, fixed = ilmi(lambda m: robust_stabilize(m, gain_limits=gain_limits, solver=solver),
                              sysd, model, sigma=sigma, mode=mode, solver=solver, margin=margin)
    return _result("plf-stabilize", "regulation", {"K": K}, an, sysd, hist, fixed, model,
                   {"sigma": sigma, "gain_limits": gain_limits, "mode": mode}, "stable", n_samples)


def plf_hinf(model: TSModel, Q=1.0, *, gamma2: float | None = None, sigma: float = 0.05, relaxation: str = "tuan",
             gain_limits=None, mode: str | None = None, fixed_gamma2: float | None = None, solver: str = "auto",
             margin: float = 1e-6, n_samples: int = 500) -> DesignResult:
    """Theorem 4.5 (eq. 4.37-4.41) with Algorithm 4.2; fixed-LF step: Theorem 4.4.

    H-infinity stabilization with the parametric Lyapunov function P(theta) (4.9): the vertex
    conditions (4.37)-(4.41) with ``Gamma_ij = [[Lambda_ij, *], [D_i' P(nu), -gamma^2 I]]`` certify
    ``int y'Qy dt <= gamma^2 int w'w dt`` from x(0) = 0 (4.32) over the whole parameter and rate box,
    for gains from Theorem 4.4 (``hinf_stabilize``, robust) on the shrunk box (Algorithm 4.2).

    ``gamma2`` given: Step 3 designs at that level (``fixed_gamma2`` overrides it) and Step 4
    checks it; the loop stops at the first passing factor (``mode="first"``).  ``gamma2=None``:
    Step 3 minimizes the fixed-LF gamma^2 on the shrunk box, Step 4 minimizes the PLF gamma^2
    with those gains, over every factor (``mode="best"``).

    Parameters
    ----------
    model : TSModel
        The T-S model with parametric uncertainty (its boxes (4.17)-(4.18)) and its norm-bounded
        form, disturbance matrices D_i and output matrices C_i.
    Q : float or array_like, optional
        The output weight of (4.32), q x q positive definite (default 1: I); it enters Lambda_ij
        as C_i' Q C_i.
    gamma2 : float, optional
        A given level gamma^2 > 0 (both steps), or None (default) to minimize it.
    sigma : float, optional
        The shrink step of Algorithm 4.2 (default 0.05).
    relaxation : str, optional
        Only "tuan" (Lemma A.1).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 for the fixed-LF step (eq. 4.77-4.78).
    mode : {"first", "best", "thesis"}, optional
        The iteration's stopping rule (``ilmi``); default "first" with ``gamma2``, "best" without.
    fixed_gamma2 : float, optional
        The level of the fixed-LF step (Step 3) when it should differ from ``gamma2``.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route of both steps.
    margin : float, optional
        Relative strictness margin of the PLF conditions.
    n_samples : int, optional
        Random points of the off-vertex check ``extras["sample_check"]`` (default 500).

    Returns
    -------
    DesignResult
        ``method="plf-hinf"``, law ``"regulation"``, ``gains["K"]`` (r, m, n); ``lyapunov["P0"]``
        (n, n), ``lyapunov["Pl"]`` (L, n, n); ``bound`` of kind ``"gamma2"``: ``value`` (the PLF
        level) and ``minimized``; ``extras["ilmi"]`` the iteration history (factor, fixed-LF and PLF status, times),
        ``extras["sample_check"]`` the numpy check of the blended condition off the vertices
        (``check_plf``), ``extras["fixed_lf_gains"]`` and ``extras["fixed_lf_bound"]``.

    Raises
    ------
    ILMIFailed
        No factor 1 - c sigma > 0 gives gains that pass the PLF conditions; carries the history.
    ValueError
        A model without parametric uncertainty (eq. 4.7) or with an empty rate box, a relaxation
        other than "tuan", ``sigma`` outside (0, 1), or an unknown ``mode``.
        Also: a non-positive ``gamma2``, or a model without D_i or C_i.

    Examples
    --------
    >>> from tsfuzzy import get_model, plf_hinf
    >>> d = plf_hinf(get_model("pendulum_2rule"), gamma2=0.1)
    >>> d.verified, d.extras["sample_check"]["passed"], d.bound["kind"], d.bound["value"]
    (True, True, 'gamma2', 0.1)
    >>> d.theorem, d.extras["ilmi"][0]["factor"]
    ('Theorem 4.5 (eq. 4.37-4.41) with Algorithm 4.2', 1.0)
    """
    from ..hinf import hinf_stabilize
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


def plf_hinf_tracking(model: TSModel, Ar, Q, *, Dr=None, rho2: float | None = None, sigma: float = 0.05,
                      relaxation: str = "tuan", gain_limits=None, mode: str | None = None,
                      fixed_rho2: float | None = None, solver: str = "auto", margin: float = 1e-6,
                      n_samples: int = 500) -> DesignResult:
    """Theorem 4.7 (eq. 4.67-4.72) with the Algorithm 4.2 iteration; fixed-LF step: Theorem 4.6.

    H-infinity tracking with the parametric Lyapunov function P(theta) on the augmented system
    (4.67) in x~ = (e, x_r), w~ = (w, r), for the reference model x_r' = A_r x_r + D_r r (4.48) and
    u = sum mu_j (K1_j e + K2_j x_r) (4.52): the vertex conditions (4.68)-(4.72) certify
    ``int e'Qe dt <= rho^2 int (w'w + r'r) dt`` from zero initial state (4.50) over the whole box,
    for gains from Theorem 4.6 (``hinf_tracking``, robust) on the shrunk box.

    Parameters
    ----------
    model : TSModel
        The T-S model with parametric uncertainty (boxes (4.17)-(4.18)), its norm-bounded form and
        disturbance matrices D_i.
    Ar : array_like
        The reference-model matrix A_r (n, n) of (4.48), Hurwitz.
    Q : float or array_like
        The tracking-error weight of (4.50), n x n positive definite (scalar: a multiple of I).
    Dr : array_like, optional
        D_r (n, n_r): the channels of r in (4.48) (default I_n).
    rho2 : float, optional
        A given level rho^2 > 0, or None (default) to minimize it.
    sigma : float, optional
        The shrink step of the iteration (default 0.05).
    relaxation : str, optional
        Only "tuan" (Lemma A.1).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 for the fixed-LF step (eq. 4.79-4.80).
    mode : {"first", "best", "thesis"}, optional
        The iteration's stopping rule (``ilmi``); default "first" with ``rho2``, "best" without.
    fixed_rho2 : float, optional
        The level of the fixed-LF step when it should differ from ``rho2``.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route of both steps.
    margin : float, optional
        Relative strictness margin of the PLF conditions.
    n_samples : int, optional
        Random points of the off-vertex check ``extras["sample_check"]`` (default 500).

    Returns
    -------
    DesignResult
        ``method="plf-hinf-tracking"``, law ``"tracking_e"``: ``gains["K1"]`` (r, m, n) on e,
        ``gains["K2"]`` (r, m, n) on x_r; ``lyapunov["P0"]`` (2n, 2n), ``lyapunov["Pl"]``
        (L, 2n, 2n) on (e, x_r); ``bound`` of kind ``"rho2"``: ``value`` and ``minimized``;
        ``extras["ilmi"]`` the iteration history (factor, fixed-LF and PLF status, times),
        ``extras["sample_check"]`` the numpy check of the blended condition off the vertices
        (``check_plf``), ``extras["fixed_lf_gains"]`` and ``extras["fixed_lf_bound"]``.

    Raises
    ------
    ILMIFailed
        No factor 1 - c sigma > 0 gives gains that pass the PLF conditions; carries the history.
    ValueError
        A model without parametric uncertainty (eq. 4.7) or with an empty rate box, a relaxation
        other than "tuan", ``sigma`` outside (0, 1), or an unknown ``mode``.
        Also: a non-positive ``rho2``, a model without D_i, A_r not Hurwitz, D_r without n rows.

    Examples
    --------
    Table 4.2's level on the pendulum (4.81) with the reference of eq. (4.82), Sec. 4.5.2:

    >>> import numpy as np
    >>> from tsfuzzy import get_model, plf_hinf_tracking
    >>> Ar, Dr = np.array([[0.0, 1.0], [-4.0, -3.0]]), np.array([[0.0], [1.0]])
    >>> d = plf_hinf_tracking(get_model("pendulum_2rule"), Ar, 100.0, Dr=Dr, rho2=0.05, gain_limits=(0.001, 10))
    >>> d.verified, d.extras["sample_check"]["passed"], d.bound["kind"], d.bound["value"]
    (True, True, 'rho2', 0.05)
    >>> d.gains["K1"].shape, d.lyapunov["P0"].shape, d.lyapunov["Pl"].shape
    ((2, 1, 2), (4, 4), (3, 4, 4))
    """
    from ..hinf import hinf_tracking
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


# ------------------------------------------------------------------ design records (lmi.registry)
from ..registry import Theorem, register  # noqa: E402

_PLF = ("sigma", "relaxation", "gain_limits", "solver")

register(Theorem(
    method="plf-stabilize", function=plf_stabilize, bound="stable", law="regulation",
    cite="thesis Thm 4.3 (eq. 4.21-4.25) with Algorithm 4.1",
    summary="parametric Lyapunov function stabilization (ILMI)",
    flags=_PLF, call=lambda inp: plf_stabilize(inp.model, sigma=inp.get("sigma"), **inp.common(robust=False))))
register(Theorem(
    method="plf-hinf", function=plf_hinf, bound="gamma2", law="regulation",
    cite="thesis Thm 4.5 (eq. 4.37-4.41) with Algorithm 4.2", summary="PLF H-infinity, min gamma^2 (or --gamma2)",
    flags=("Q", "gamma2", *_PLF), output_sized=("Q",),
    call=lambda inp: plf_hinf(inp.model, 1.0 if inp.get("Q") is None else inp.get("Q"), sigma=inp.get("sigma"),
                              **inp.common(robust=False), **inp.kwargs("gamma2"))))
register(Theorem(
    method="plf-hinf-tracking", function=plf_hinf_tracking, bound="rho2", law="tracking_e",
    cite="thesis Thm 4.7 (eq. 4.67-4.72) with Algorithm 4.2", summary="PLF H-infinity tracking, min rho^2 (or --rho2)",
    flags=("Q", "rho2", *_PLF), needs=("reference",),
    call=lambda inp: plf_hinf_tracking(inp.model, inp.reference.A_r,
                                       np.eye(inp.model.n_states) if inp.get("Q") is None else inp.get("Q"),
                                       Dr=inp.reference.input_matrix(), sigma=inp.get("sigma"),
                                       **inp.common(robust=False), **inp.kwargs("rho2"))))
