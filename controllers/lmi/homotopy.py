"""Structured (partial-state) PDC feedback by the homotopy method of seed 001 (Liu, Sun, Sun, Li).

Problem.  Find gains K_i with a prescribed zero pattern (seed 001 eq. (12): K_i = [Kbar_i, 0], only
the measured states fed back; here any ``mask`` of allowed entries) and a common P > 0 with the
Tanaka-Wang conditions (6)-(7) of u = sum_j mu_j K_j x:

    F_ii = He(P (A_i + B_i K_i)) < 0,   F_ij = He(P (A_i + B_i K_j + A_j + B_j K_i)) < 0 (i < j),

a BMI in (K, P).  The relaxation is selectable (``relax.add_double_sum``); seed 001 uses
"tanaka_wang".

Full-state start (Algorithm 1, Step 1; LMIs (10)-(11)).  With X = P^-1 and M_i = K_i X the
conditions become He(A_i X + B_i M_i) < 0 and He((A_i + A_j) X + B_i M_j + B_j M_i) < 0.  The
seed prints "A_i^T X + X A_i" and "(A_i^T + A_j^T) X + X (A_i^T + A_j^T)", which is not the
congruence of (6) by X = P^-1; the code uses the congruence (A_i X + X A_i^T).  min trace(V)
s.t. [[V, I], [I, X]] > 0 (so V > X^-1 = P) minimizes trace(P).  The LMIs are homogeneous in
(X, M_i): without a normalization trace(P) has infimum 0 (X -> c X, c -> inf).  The code fixes
the scale by X <= I (P >= I); the scale of P is irrelevant to (6)-(7).

Homotopy (eq. (13)-(16)).  L(K, P, lambda) = F((1 - lambda) K* + lambda K, P), K* the full-state
gains, K the structured unknowns; lambda_k = k / N.  At each lambda_k (Algorithm 1, Step 3):
  (a) "K-step": P = P_(k-1) fixed, solve L(K, P_(k-1), lambda_k) < 0 for K (an LMI in K);
  (b) if infeasible, "P-step": K = K_(k-1) fixed, solve L(K_(k-1), P, lambda_k) < 0 for P;
  (c) if both fail, N = 2 N.
Both steps maximize the margin t (L <= t I, accepted if t < 0) instead of returning an arbitrary
feasible point, which keeps the path away from the boundary; the P-step is normalized by
trace(P) = n and P >= p_min I, the K-step bounds the gains by ``gain_bound`` (so each step is a
bounded SDP).  On a doubling the seed's Step 3 jumps to "Step 4" with k unchanged, i.e. back to
lambda = k / (2N), earlier on the path; the code keeps the last accepted lambda instead
(k := 2 (k - 1) on the new grid), which is the evident intent (the refined grid contains every
lambda already reached).  The run ends with a solution at lambda = 1 or, when N exceeds N_max,
with ``HomotopyNotConverged`` carrying the history and the last feasible point.

The final point is verified in numpy: every condition of the chosen relaxation at lambda = 1 with
the structured gains is checked strictly negative (lambda_max < -margin * scale * ||P||).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .core import InfeasibleDesign, LMIError, LMIProblem, SolveInfo, he
from .homotopy_structure import _conditions, _scale, _structured, _value, check_structured, structure_mask
from .relax import RELAXATIONS, add_double_sum
from .result import DesignResult

__all__ = ["full_state_min_trace", "structure_mask", "partial_state_homotopy", "homotopy_path",
           "HomotopyRun", "HomotopyStep", "HomotopyNotConverged", "check_structured"]

THEOREM = "Seed 001 Algorithm 1 (homotopy, eq. (12)-(16))"


# ---------------------------------------------------------------- Step 1: full state
def full_state_min_trace(model: TSModel, *, relaxation: str = "tanaka_wang", solver: str = "auto",
                         margin: float = 1e-6) -> DesignResult:
    """Algorithm 1, Step 1: LMIs (10)-(11) with min trace(V), [[V, I], [I, X]] > 0, X <= I.

    Returns the full-state gains K*_i = M_i X^-1 and P = X^-1 (see the module docstring for the
    congruence and the normalization).  trace(P) determines X but not the M_i; among the points within
    1e-3 of the minimal trace a second LMI takes the smallest gain bound max_j ||M_j||."""
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    if relaxation not in RELAXATIONS:
        raise ValueError(f"unknown relaxation {relaxation!r}; choose one of {RELAXATIONS}")
    theorem = "Seed 001 Step 1: LMIs (10)-(11), min trace(P)"
    prob = LMIProblem(theorem, scale=_scale(model), margin=margin)
    X = prob.sym("X", n)
    V = prob.sym("V", n)
    M = [prob.var(f"M{j + 1}", (m, n)) for j in range(r)]
    I = np.eye(n)
    prob.lmi("X > 0", "X", X, sense=">")
    prob.lmi("X <= I (normalization, P >= I)", "X", I - X, sense=">=")
    prob.lmi("[[V, I], [I, X]] > 0 (V > P)", "V", [[V], [I, X]], sense=">")
    add_double_sum(prob, r, lambda i, j: he(model.A[i] @ X + model.B[i] @ M[j]), relaxation=relaxation,
                   eq_ii="(10) He(A_i X + B_i M_i) < 0", eq_ij="(11) He(A_i X + B_i M_j) pair condition",
                   pairs=model.rule_base.coactive_pairs())
    trV = sum(I[:, k:k + 1].T @ V @ I[:, k:k + 1] for k in range(n))
    prob.minimize(trV)
    sol = prob.solve(solver)
    # trace(P) fixes X but not the M_i (any M feasible at the optimal X will do): a second stage
    # picks, among the min-trace points, the one with the smallest gain bound ||M_j|| <= t, so
    # the result does not depend on which interior point a solver returns
    tau = float(np.trace(sol["V"]))
    prob2 = LMIProblem(theorem + " (stage 2: min ||M_j|| at min trace)", scale=_scale(model), margin=margin)
    X = prob2.sym("X", n)
    V = prob2.sym("V", n)
    M = [prob2.var(f"M{j + 1}", (m, n)) for j in range(r)]
    t = prob2.scalar("t")
    prob2.lmi("X > 0", "X", X, sense=">")
    prob2.lmi("X <= I (normalization, P >= I)", "X", I - X, sense=">=")
    prob2.lmi("[[V, I], [I, X]] > 0 (V > P)", "V", [[V], [I, X]], sense=">")
    add_double_sum(prob2, r, lambda i, j: he(model.A[i] @ X + model.B[i] @ M[j]), relaxation=relaxation,
                   eq_ii="(10) He(A_i X + B_i M_i) < 0", eq_ij="(11) He(A_i X + B_i M_j) pair condition",
                   pairs=model.rule_base.coactive_pairs())
    trV2 = sum(I[:, k:k + 1].T @ V @ I[:, k:k + 1] for k in range(n))
    prob2.lmi("trace(V) <= (1 + 1e-3) min trace(V)", "trace", [[(1 + 1e-3) * tau - trV2]], sense=">=")
    for j in range(r):
        prob2.lmi("||M_j|| <= t", f"j={j + 1}", [[t * np.eye(m)], [M[j].T, t * np.eye(n)]], sense=">=")
    prob2.minimize(t)
    sol = prob2.solve(solver)
    Xv = 0.5 * (sol["X"] + sol["X"].T)
    K = np.stack([np.linalg.solve(Xv, sol[f"M{j + 1}"].T).T for j in range(r)])
    P = np.linalg.inv(Xv)
    return DesignResult(theorem=theorem, method="full-state-min-trace", law="regulation", gains={"K": K},
                        lyapunov={"P": P}, bound={"kind": "stable", "value": float("nan"),
                                                  "trace_P": float(np.trace(P))},
                        params={"relaxation": relaxation, "margin": margin}, info=sol.info,
                        report=sol.report, model=model)


# ------------------------------------------------------------------- Steps 2-4: homotopy
@dataclass(frozen=True)
class HomotopyStep:
    """One attempt of Algorithm 1: at ``lam`` on the grid of ``N`` points, a "K" or "P" step."""

    k: int
    N: int
    lam: float
    kind: str            # "K" (LMI in K, P fixed) or "P" (LMI in P, K fixed)
    feasible: bool
    t: float             # the achieved margin max eig of L (< 0 means accepted)
    status: str
    K: np.ndarray | None = None   # the structured gains after this step (accepted steps)

    def to_dict(self) -> dict:
        return {"k": self.k, "N": self.N, "lambda": self.lam, "kind": self.kind, "feasible": self.feasible,
                "t": self.t, "status": self.status, "K": None if self.K is None else self.K.tolist()}


@dataclass
class HomotopyRun:
    """The whole path: every attempt, the accepted points, and where it ended."""

    K_full: np.ndarray
    P0: np.ndarray
    mask: np.ndarray
    N0: int
    N_max: int
    steps: list = field(default_factory=list)
    converged: bool = False
    lam: float = 0.0                 # last lambda reached (accepted)
    K: np.ndarray | None = None      # structured gains at lam
    P: np.ndarray | None = None      # P at lam
    N: int = 0                       # grid size at the end
    last_info: SolveInfo | None = None
    solve_time: float = 0.0

    @property
    def accepted(self) -> list:
        return [s for s in self.steps if s.feasible]

    @property
    def iterations(self) -> int:
        """Number of lambda points reached (accepted steps), the "k" of the seed's Table I."""
        return len(self.accepted)

    @property
    def lambdas(self) -> list:
        return [s.lam for s in self.accepted]

    def table(self) -> str:
        lines = ["  k    N   lambda  step  t (max eig L)   K (structured gains per rule)"]
        for s in self.steps:
            ks = "" if s.K is None else "  ".join(np.array2string(Ki.ravel(), precision=4, suppress_small=True)
                                                  for Ki in s.K)
            lines.append(f"{s.k:3d} {s.N:4d}  {s.lam:6.4f}   {s.kind}    {s.t:+.3e} "
                         f"{'ok ' if s.feasible else 'no '} {ks}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {"converged": self.converged, "lambda_reached": self.lam, "N_final": self.N, "N0": self.N0,
                "N_max": self.N_max, "iterations": self.iterations, "steps": [s.to_dict() for s in self.steps]}


class HomotopyNotConverged(LMIError):
    """Algorithm 1 ended without a solution at lambda = 1 (N exceeded N_max)."""

    def __init__(self, run: HomotopyRun):
        self.run = run
        self.history = run.steps
        self.lambda_reached = run.lam
        self.last_feasible = {"lambda": run.lam, "K": run.K, "P": run.P}
        super().__init__(
            f"{THEOREM}: no structured solution: the path stopped at lambda = {run.lam:.6g} "
            f"(grid N = {run.N} > N_max = {run.N_max} after {len(run.steps)} attempts, "
            f"{run.iterations} accepted); the last feasible point (lambda, K, P) is in .last_feasible, "
            f"every attempt in .history")


def _k_step(model, Kfull, P, lam, mask, relaxation, gain_bound, solver, margin):
    r, m, n = model.n_rules, model.n_inputs, model.n_states
    prob = LMIProblem(f"{THEOREM}: LMI in K at lambda = {lam:.6g}", scale=_scale(model), margin=margin)
    t = prob.scalar("t")
    Ks, rows = [], []
    for j in range(r):
        Kj, rw = _structured(prob, mask[j], f"K{j + 1}")
        Ks.append(Kj)
        rows.append(rw)
        prob.lmi("gain bound ||K_j|| <= gain_bound", f"j={j + 1}",
                 [[gain_bound * np.eye(m)], [Kj.T, gain_bound * np.eye(n)]], sense=">=")
    I = np.eye(n)

    def phi(i, j):
        Kij = (1 - lam) * Kfull[j] + lam * Ks[j]
        return he(P @ model.A[i] + P @ model.B[i] @ Kij)

    add_double_sum(prob, r, lambda i, j: phi(i, j) - (t * I) * (0.5 if i != j else 1.0),
                   relaxation=relaxation, eq_ii="(16) L_ii(K, P_(k-1), lambda_k) <= t I",
                   eq_ij="(16) L_ij(K, P_(k-1), lambda_k) <= t I", pairs=model.rule_base.coactive_pairs())
    prob.minimize(t)
    sol = prob.solve(solver, raise_on_fail=False)
    if any(v is None for v in sol.values.values()):
        return None, np.inf, sol
    K = np.stack([_value(sol, m, n, rows[j]) for j in range(r)])
    return K, float(sol["t"]), sol


def _p_step(model, Kmix, lam, relaxation, p_min, solver, margin):
    n, r = model.n_states, model.n_rules
    prob = LMIProblem(f"{THEOREM}: LMI in P at lambda = {lam:.6g}", scale=_scale(model), margin=margin)
    t = prob.scalar("t")
    P = prob.sym("P", n)
    I = np.eye(n)
    prob.lmi("P >= p_min I", "P", P - p_min * I, sense=">=")
    tr = sum(I[:, k:k + 1].T @ P @ I[:, k:k + 1] for k in range(n))
    prob.lmi("trace(P) <= n (normalization)", "trace", n - tr, sense=">=")
    G = model.A[:, None] + np.einsum("inm,jmk->ijnk", model.B, Kmix)
    add_double_sum(prob, r, lambda i, j: he(G[i, j].T @ P) - (t * I) * (0.5 if i != j else 1.0),
                   relaxation=relaxation, eq_ii="(16) L_ii(K_(k-1), P, lambda_k) <= t I",
                   eq_ij="(16) L_ij(K_(k-1), P, lambda_k) <= t I", pairs=model.rule_base.coactive_pairs())
    prob.minimize(t)
    sol = prob.solve(solver, raise_on_fail=False)
    if sol.values.get("P") is None:
        return None, np.inf, sol
    Pv = 0.5 * (sol["P"] + sol["P"].T)
    return Pv, float(sol["t"]), sol


def _max_eig(model, K, P, relaxation) -> float:
    return max(float(np.linalg.eigvalsh(0.5 * (F + F.T))[-1]) for _, _, F in _conditions(model, K, P, relaxation))


def homotopy_path(model: TSModel, mask, K_full, P0, *, N: int = 8, N_max: int = 256,
                  relaxation: str = "tanaka_wang", gain_bound: float | None = None, p_min: float = 1e-4,
                  solver: str = "auto", margin: float = 1e-6) -> HomotopyRun:
    """Algorithm 1, Steps 2-4, from the full-state point (K_full, P0); never raises on divergence.

    ``mask`` (r, m, n) boolean (``structure_mask``); ``K_full`` (r, m, n); ``P0`` (n, n) > 0.
    ``gain_bound`` bounds ||Kbar_j||_2 in the K-steps (default 100 max(1, ||K_full||)).
    A step is accepted when its margin t is below -margin * scale * ||P|| and the numpy check of
    L(K, P, lambda) confirms it with the threshold of ``check_structured`` (lambda_max <=
    -margin * scale * ||P|| / 2), so every accepted point passes that check.
    """
    r, m, n = model.n_rules, model.n_inputs, model.n_states
    if relaxation not in ("tanaka_wang", "tuan", "all_pairs"):
        raise ValueError(f"relaxation {relaxation!r} is not available for the homotopy; use tanaka_wang, tuan "
                         "or all_pairs")
    if not (isinstance(N, (int, np.integer)) and N >= 1):
        raise ValueError(f"N must be a positive integer, got {N!r}")
    if not (isinstance(N_max, (int, np.integer)) and N_max >= N):
        raise ValueError(f"N_max must be an integer >= N = {N}, got {N_max!r}")
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != (r, m, n):
        raise ValueError(f"mask must have shape {(r, m, n)}, got {mask.shape}")
    Kf = np.asarray(K_full, dtype=float)
    if Kf.shape != (r, m, n) or not np.all(np.isfinite(Kf)):
        raise ValueError(f"K_full must be finite with shape {(r, m, n)}, got {Kf.shape}")
    P = np.asarray(P0, dtype=float)
    P = 0.5 * (P + P.T)
    if P.shape != (n, n) or np.linalg.eigvalsh(P)[0] <= 0:
        raise ValueError("P0 must be a symmetric positive-definite n x n matrix")
    P = P * (n / np.trace(P))                       # trace(P) = n, as in the P-steps
    scale = _scale(model)
    if gain_bound is None:
        gain_bound = 100.0 * max(1.0, float(np.max(np.linalg.norm(Kf, 2, axis=(1, 2)))))
    if _max_eig(model, Kf, P, relaxation) >= 0:
        raise InfeasibleDesign(THEOREM, "start point infeasible",
                               [("(15) F(K*, P*) < 0 fails at lambda = 0 for the given K_full, P0", 1.0)])
    run = HomotopyRun(K_full=Kf, P0=P.copy(), mask=mask, N0=int(N), N_max=int(N_max))
    K = np.where(mask, 0.0, 0.0)                    # Step 2: K_0 = 0 (any value: it enters with lambda_0 = 0)
    k, Ncur, lam_prev = 0, int(N), 0.0
    while True:
        k += 1
        lam = k / Ncur
        thr = -margin * scale
        Kn, t, sol = _k_step(model, Kf, P, lam, mask, relaxation, gain_bound, solver, margin)
        run.solve_time += sol.info.solve_time
        ok = Kn is not None and t < thr * float(np.linalg.norm(P, 2)) and \
            _max_eig(model, (1 - lam) * Kf + lam * Kn, P, relaxation) <= 0.5 * thr * float(np.linalg.norm(P, 2))
        run.steps.append(HomotopyStep(k, Ncur, lam, "K", bool(ok), t, sol.info.status, Kn if ok else None))
        if ok:
            K = Kn
            run.last_info = sol.info
        else:
            Kmix = (1 - lam) * Kf + lam * K
            Pn, t, sol = _p_step(model, Kmix, lam, relaxation, p_min, solver, margin)
            run.solve_time += sol.info.solve_time
            ok = Pn is not None and t < thr and \
                _max_eig(model, Kmix, Pn, relaxation) <= 0.5 * thr * float(np.linalg.norm(Pn, 2))
            run.steps.append(HomotopyStep(k, Ncur, lam, "P", bool(ok), t, sol.info.status, K.copy() if ok else None))
            if ok:
                P = Pn
                run.last_info = sol.info
        if ok:
            lam_prev = lam
            run.lam, run.K, run.P, run.N = lam, K.copy(), P.copy(), Ncur
            if k == Ncur:
                run.converged = True
                return run
            continue
        # neither step: refine the grid, keep the last accepted lambda (= (k - 1) / N)
        Ncur *= 2
        k = 2 * (k - 1)
        run.N = Ncur
        if Ncur > N_max:
            run.lam = lam_prev
            if run.K is None:
                run.K, run.P = K.copy(), P.copy()
            return run


def partial_state_homotopy(model: TSModel, *, measured=None, mask=None, N: int = 8, N_max: int = 256,
                           relaxation: str = "tanaka_wang", start: DesignResult | None = None,
                           gain_bound: float | None = None, solver: str = "auto",
                           margin: float = 1e-6) -> DesignResult:
    """Seed 001 Algorithm 1: structured PDC gains (only ``measured`` states, or a general ``mask``)
    with a common P, by homotopy from the min-trace(P) full-state design (LMIs (10)-(11)).

    The BMI of seed 001 eq. (6)-(7) with the zero pattern of eq. (12) (K_i = [Kbar_i, 0]) is
    followed along L(K, P, lambda) = F((1 - lambda) K* + lambda K, P), lambda_k = k / N
    (eq. 13-16): at each step a K-step (P fixed) or else a P-step (K fixed), each an LMI, and the
    grid doubles when both fail (module docstring).  The final point is checked in numpy at
    lambda = 1 with the structured gains.

    Parameters
    ----------
    model : TSModel
        The nominal T-S model (A_i, B_i), n states, m inputs, r rules.
    measured : sequence of int, optional
        Indices (0-based) of the states that may be fed back, e.g. ``[0, 1]`` for seed 001's
        K_i = [Kbar_i, 0] (eq. 12).  Exactly one of ``measured`` and ``mask``.
    mask : array_like, optional
        The allowed-entry pattern of the gains, (m, n) for every rule or (r, m, n); 1/True = free
        entry, 0/False = structural zero (``structure_mask``).
    N : int, optional
        The initial grid lambda_k = k / N (default 8).
    N_max : int, optional
        The largest grid before giving up (default 256); the run fails when N doubles past it.
    relaxation : {"tanaka_wang", "tuan", "all_pairs"}, optional
        The pair conditions; default "tanaka_wang" (seed 001 eq. 6-7).
    start : DesignResult, optional
        The full-state start point (gains K* and P of Step 1); default ``full_state_min_trace``
        (LMIs (10)-(11), min trace(P) with P >= I).
    gain_bound : float, optional
        Bound on ``||Kbar_j||_2`` in the K-steps (default 100 max(1, ``||K*||``)).
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route of every step.
    margin : float, optional
        Relative strictness margin: a step is accepted when its margin t < -margin * scale ``||P||``.

    Returns
    -------
    DesignResult
        ``method="partial-state"``, law ``"regulation"``: ``gains["K"]`` (r, m, n) with the zero
        pattern and ``gains["K_full"]`` (r, m, n), the full-state start gains K*;
        ``lyapunov["P"]`` (n, n); ``bound`` of kind ``"stable"`` (``value`` nan, ``lambda`` = 1,
        ``iterations`` accepted steps, ``N_final`` the last grid); ``params`` hold ``measured``
        (the fed-back states) and ``mask``; ``extras["homotopy"]`` the whole history.

    Raises
    ------
    HomotopyNotConverged
        The grid exceeded ``N_max`` before lambda = 1; carries the history, the lambda reached and
        the last feasible point (``last_feasible``).
    InfeasibleDesign
        The full-state start (Step 1) is infeasible (with the checked Farkas certificate).
    ValueError
        Neither or both of ``measured`` and ``mask``, indices outside 0..n-1, a mask of the wrong
        shape or without any free entry, a bad ``N``, ``N_max`` or ``relaxation``.

    Examples
    --------
    Seed 001's flexible-joint pendulum (eq. 19-22) with only x1 and x2 fed back:

    >>> import numpy as np
    >>> from tsfuzzy import get_model
    >>> from tsfuzzy.controllers.lmi import partial_state_homotopy
    >>> m = get_model("flexjoint_2rule")
    >>> d = partial_state_homotopy(m, measured=[0, 1], N=4)
    >>> d.verified, d.bound["lambda"], d.gains["K"].shape, d.params["measured"]
    (True, 1.0, (2, 1, 4), [0, 1])
    >>> bool(np.all(d.gains["K"][:, :, 2:] == 0))          # x3, x4 not fed back
    True
    >>> K, P = d.gains["K"], d.lyapunov["P"]
    >>> G = m.A[0] + m.B[0] @ K[0]                          # eq. (6), rule 1, checked in numpy
    >>> bool(np.linalg.eigvalsh(G.T @ P + P @ G).max() < 0)
    True
    """
    M = structure_mask(model, mask, measured=measured)
    if start is None:
        start = full_state_min_trace(model, relaxation=relaxation, solver=solver, margin=margin)
    Kf, P0 = start.gains["K"], start.lyapunov["P"]
    run = homotopy_path(model, M, Kf, P0, N=N, N_max=N_max, relaxation=relaxation, gain_bound=gain_bound,
                        solver=solver, margin=margin)
    if not run.converged:
        raise HomotopyNotConverged(run)
    K, P = run.K, run.P
    report = check_structured(model, K, P, relaxation=relaxation, margin=margin, mask=M)
    info = run.last_info
    info = SolveInfo(solver=info.solver, status=info.status, iterations=len(run.steps), setup_time=info.setup_time,
                     solve_time=run.solve_time, verify_time=info.verify_time, objective=info.objective)
    meas = sorted(set(int(c) for c in np.flatnonzero(M.any(axis=(0, 1)))))
    return DesignResult(
        theorem=THEOREM, method="partial-state", law="regulation", gains={"K": K, "K_full": Kf},
        lyapunov={"P": P}, bound={"kind": "stable", "value": float("nan"), "lambda": 1.0,
                                  "iterations": run.iterations, "N_final": run.N},
        params={"measured": meas, "mask": M.astype(int), "N0": int(N), "N_max": int(N_max),
                "relaxation": relaxation, "margin": margin},
        info=info, report=report, model=model, extras={"homotopy": run.to_dict()})


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import Theorem, register  # noqa: E402

register(Theorem(
    method="partial-state", function=partial_state_homotopy, bound="stable", law="regulation",
    cite="seed 001 Algorithm 1", summary="gains on the --measured states only, by homotopy (--N, --N-max)",
    flags=("measured", "N", "N_max", "relaxation", "solver"), needs=("measured",),
    call=lambda inp: partial_state_homotopy(inp.model, measured=inp.get("measured"), N=inp.get("N"),
                                            N_max=inp.get("N_max"), **inp.common(robust=False, gain_limits=False))))
