"""Saturation-tolerant two-degree-of-freedom PDC tracking with a model-matching feed-forward.

An addition to the thesis (its tracking laws have no feed-forward and assume no saturation), for
the physics the testbed runs: actuators with limits, a plant that is not the T-S model.

Law ``two_dof`` (``PDCPolicy``), memberships mu at the plant state x, e = x - x_r::

    u = sat(v),   v = sum_j mu_j K_j e + u_ff,   u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu)

(``TSModel.matching_input``; x_r' = A_r x_r + D_r r(t) from the reference model, observed by the
env with ``reference_rate=True``).  Thesis App. A's virtual desired state is the case x_r' = 0.
Where B_mu reaches x_r' - A_mu x_r - a0_mu (B invertible on the actuated rows, as for the
manipulator) the T-S error system is exactly

    e' = sum_i sum_j mu_i mu_j [(A_i + B_i K_j) e - B_i psi(v)] + B_mu delta + E_w w,

with psi(v) = v - sat(v) the dead-zone, delta the matched (torque-equivalent) mismatch between the
plant and the model -- ``delta = B_mu,act^-1 (x'_plant - A_mu x - B_mu u)`` on the actuated rows,
which also absorbs an input delay, a zero-order hold, disturbances and mass errors -- and w the part
of the reference the inputs cannot reach (rows ``E_w``; zero for the manipulator).

Generalized sector condition (Tarbouriech, Garcia, Gomes da Silva, Queinnec, *Stability and
stabilization of linear systems with saturating actuators*, Springer 2011, Lemma 1.6), shifted by
the feed-forward: with |u_ff,k| <= u_ff_max,k and u0_k = u_max,k - u_ff_max,k > 0, every e with
|((K_mu - G_mu) e)_k| <= u0_k satisfies psi(v)' T (psi(v) - G_mu e) <= 0 for every diagonal T > 0
(case v_k > u_max: psi_k = v_k - u_max,k and psi_k - (G e)_k = ((K - G) e)_k + u_ff,k - u_max,k <= 0).

LMIs (W = P^-1, Y_j = K_j W, Z_j = G_j W, S = T^-1 diagonal, Gamma = diag(gamma_c)), relaxed over
(i, j) like the thesis's double sums::

    Phi_ij = [[He(A_i W + B_i Y_j) + lam W,  -B_i S + Z_j',  [B_i E_w]],
              [*,                            -2 S,           0        ],
              [*,                            *,              -Gamma   ]] < 0
    [[u0_k^2, (Y_j - Z_j)_k], [*, W]] >= 0            (the ellipsoid E(P) = {e'Pe <= 1} in the sector region)
    W_ii <= rho_i^2                                    (x_r(t) + E(P) in the model's domain, |e_i| <= rho_i)
    [[1, e0'], [e0, W]] >= 0                           (e(0) in E(P), when x(0) is given)

with sum_c gamma_c dbar_c^2 <= lam over the disturbance channels of bounds dbar_c (gamma_c are
decision variables: the solver splits lam among the channels).  Proof: by
the S-procedure V = e'Pe satisfies V' + lam V - sum_c gamma_c d_c^2 <= 2 psi'T(psi - G e) <= 0 on
E(P), and sum_c gamma_c d_c^2 <= lam while |d_c| <= dbar_c, so V' <= -lam (V - 1): E(P) is
invariant and (comparison lemma, first-exit argument)

    V(e(t)) <= e^(-lam t) V(e(0)) + (1 - e^(-lam t))     on the horizon,

so |e_i(t)| <= sqrt(W_ii) in the domain, saturated or not.  The same LMIs give, for any d(t),
V' <= -lam V + d'Gamma d while e stays in E(P); a run therefore checks the sharper **funnel**

    V(e(t)) <= v(t) = e^(-lam t) V(e(0)) + int_0^t e^(-lam (t - s)) d(s)' Gamma d(s) ds,

with d the mismatch measured on the run (``controllers.funnel``, kind ``"funnel"``); its hypothesis
is v(t) <= 1 (the funnel inside E(P)): a brief mismatch above dbar is covered when its effect
on V is, a sustained one is not.  The other hypotheses, also measured: |u_ff,k(t)| <= u_ff_max,k
and the state in the model's domain (implied while the funnel holds).

u_ff_max is computed before the LMIs, along the reference on [0, t_final], over the memberships of
the states in the tube x_r(t) + [-rho, rho] on the premise states (a 5-point grid per premise
state: a computed bound, checked again on the run).  Objectives: ``"precision"`` minimizes
max_i W_ii over the tracked states (the certified ultimate error bound sqrt(W_ii)); ``"region"``
maximizes s with s e0 in E(P) (the largest certified region along e0 = x(0) - x_r(0)).
"""
from __future__ import annotations

import math

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import hurwitz, model_terms
from .core import LMIProblem, assemble, he
from .relax import add_double_sum
from .result import finish

__all__ = ["saturated_tracking", "reference_trajectory", "feedforward_bound"]

#: points per premise state in the tube over which u_ff_max is taken
TUBE_POINTS = 5


def reference_trajectory(Ar, Dr, r, xr0, t_final: float, dt: float = 0.01):
    """(t, x_r, x_r'): the reference model x_r' = A_r x_r + D_r r(t) from x_r(0) on a grid of step
    ``dt`` over [0, t_final] (scipy DOP853, rtol 1e-10); ``r`` a callable of t (or None)."""
    from scipy.integrate import solve_ivp

    Ar = np.asarray(Ar, dtype=float)
    n = Ar.shape[0]
    Dr = np.eye(n) if Dr is None else np.asarray(Dr, dtype=float)
    xr0 = np.asarray(xr0, dtype=float).reshape(n)
    if not (t_final > 0 and math.isfinite(t_final)):
        raise ValueError(f"t_final must be a positive number of seconds, got {t_final!r}")
    if not (dt > 0 and math.isfinite(dt)):
        raise ValueError(f"dt must be a positive number of seconds, got {dt!r}")
    t = np.linspace(0.0, t_final, max(2, int(math.ceil(t_final / dt)) + 1))

    def rin(tt):
        return np.zeros(Dr.shape[1]) if r is None else np.asarray(r(tt), dtype=float).reshape(-1)

    sol = solve_ivp(lambda tt, x: Ar @ x + Dr @ rin(tt), (0.0, t_final), xr0, method="DOP853", t_eval=t,
                    rtol=1e-10, atol=1e-12)
    if not sol.success:
        raise ValueError(f"the reference model could not be integrated: {sol.message}")
    xr = sol.y.T
    xrd = xr @ Ar.T + np.array([Dr @ rin(tt) for tt in t])
    return t, xr, xrd


def _matching(model: TSModel, X: np.ndarray, XR: np.ndarray, XRD: np.ndarray):
    """(u_ff (N, m), unmatched residual (N, n)) at plant states X with references XR, XR' (batched
    :meth:`TSModel.matching_input`)."""
    mu = np.atleast_2d(model.rule_base.memberships(X))
    A = np.einsum("kr,rij->kij", mu, model.A)
    B = np.einsum("kr,rij->kij", mu, model.B)
    f = XRD - np.einsum("kij,kj->ki", A, XR)
    if model.a0 is not None:
        f = f - mu @ model.a0
    u = np.einsum("kij,kj->ki", np.linalg.pinv(B), f)
    return u, f - np.einsum("kij,kj->ki", B, u)


def feedforward_bound(model: TSModel, xr: np.ndarray, xrd: np.ndarray, tube: np.ndarray):
    """(max_t |u_ff,k| over the tube, max_t |unmatched residual_i|): the feed-forward the law may
    command along the reference samples ``xr``, ``xrd`` for plant states in x_r(t) + [-tube, tube]
    on the premise states (a grid of ``TUBE_POINTS`` per premise state)."""
    n = model.n_states
    prem = sorted({p.state for p in model.rule_base.premises})
    offs = [np.zeros(1) if i not in prem or tube[i] == 0 else np.linspace(-tube[i], tube[i], TUBE_POINTS)
            for i in range(n)]
    grid = np.stack(np.meshgrid(*offs, indexing="ij"), axis=-1).reshape(-1, n)
    uff = np.zeros(model.n_inputs)
    res = np.zeros(n)
    for k in range(0, len(xr), 200):               # blocks of samples: bounded memory
        XR = np.repeat(xr[k:k + 200], len(grid), axis=0)
        XRD = np.repeat(xrd[k:k + 200], len(grid), axis=0)
        X = XR + np.tile(grid, (len(xr[k:k + 200]), 1))
        u, w = _matching(model, X, XR, XRD)
        uff = np.maximum(uff, np.abs(u).max(axis=0))
        res = np.maximum(res, np.abs(w).max(axis=0))
    return uff, res


def _positive_vector(name: str, v, size: int) -> np.ndarray:
    a = np.broadcast_to(np.asarray(v, dtype=float), (size,)).copy()
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ValueError(f"{name} must be {size} positive finite numbers, got {v!r}")
    return a


def saturated_tracking(model: TSModel, Ar=None, *, u_max, reference=None, Dr=None, xr0=None, x0=None,
                       t_final: float = 30.0, decay: float = 1.0, mismatch=0.0, tube=None,
                       objective: str = "precision", tracked=None, gains=None, relaxation: str = "tanaka_wang",
                       sample_dt: float = 0.01, robust: bool | None = None, solver: str = "auto",
                       margin: float = 1e-6):
    """Two-DOF PDC tracking under input saturation with a funnel certificate (module docstring).

    Parameters
    ----------
    model : T-S model (A_i, B_i, optional a0_i); its domain bounds the tube around the reference.
    Ar, Dr, reference, xr0 : the reference model x_r' = A_r x_r + D_r r(t) (A_r Hurwitz), r a
        callable of t, x_r(0); ``Ar=None`` is regulation (x_r = 0).
    u_max : (m,) input limits ``|u_k| <= u_max,k`` of the actuators (the law saturates there).
    x0 : the plant's x(0); e(0) = x(0) - x_r(0) must lie in the certified ellipsoid (objective
        "precision"), or gives the direction of the region to maximize ("region").  None: no
        containment (the funnel then starts wherever the run starts, checked on the run).
    t_final : horizon of the reference samples (s): the feed-forward bound and the domain margins
        hold on [0, t_final].
    decay : lam > 0, the rate of V in V' <= -lam (V - 1) (the error's envelope decays at lam / 2).
    mismatch : (m,) bound dbar on the torque-equivalent mismatch ``|delta_k|`` (0: none assumed).
    tube : (n,) half-widths of the tube around x_r(t) on the premise states over which u_ff is
        bounded and in which the funnel must stay (default: the domain margins rho).
    objective : "precision" or "region" (module docstring).
    tracked : states whose error bound "precision" minimizes (default: the premise states, or
        every state for a model without premises).
    gains : optional fixed (r, m, n) K_j (analysis: only W, G_j, S are sought).
    robust : None refuses a model with norm-bounded or parametric uncertainty (not used here: give its
        effect as ``mismatch``); False designs for the nominal model.
    sample_dt : step [s] of the reference samples on [0, t_final] (``reference_trajectory``) over which
        the feed-forward bound and the domain margins are taken (default 0.01).
    relaxation, solver, margin : as for the other theorems (Tanaka-Wang on the co-active pairs).

    Returns
    -------
    DesignResult with law ``"two_dof"``, gains ``K`` (error feedback) and ``G`` (sector gains),
    ``lyapunov["P"]`` = W^-1 and ``bound`` of kind ``"funnel"``: ``value`` = the certified
    error bound max_i sqrt(W_ii) over the tracked states, ``error_bound`` (n,), ``decay``,
    ``mismatch``, ``u_ff_max``, ``u0``, ``u_max``, ``rho``, ``V0`` (with x0), ``region_scale``
    (objective "region").

    Examples
    --------
    x' = x + sat(u) with u = -2 x (exact region of attraction ``|x| < 1``)::

        >>> from tsfuzzy import TSModel
        >>> from tsfuzzy.controllers.lmi.tracking import saturated_tracking
        >>> m = TSModel.linear([[1.0]], [[1.0]])
        >>> d = saturated_tracking(m, u_max=[1.0], x0=[1.0], gains=[[[-2.0]]], objective="region", decay=1e-3)
        >>> round(d.bound["region_scale"], 3)     # the certified region |x| <= 0.999...
        0.999
    """
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    theorem = ("Saturation-tolerant two-DOF PDC tracking (model-matching feed-forward, generalized sector "
               "condition, invariant ellipsoid with matched mismatch)")
    # norm-bounded terms are not used (the mismatch bound covers what the model leaves out): an
    # uncertain model needs robust=False; affine terms a0_i are in the feed-forward
    model_terms(model, theorem, robust=robust, can_robust=False, affine=True,
                operating_point=None if model.a0 is None else np.zeros(n))
    if objective not in ("precision", "region"):
        raise ValueError(f"objective must be 'precision' or 'region', got {objective!r}")
    if not (isinstance(decay, (int, float, np.floating)) and math.isfinite(decay) and decay > 0):
        raise ValueError(f"decay must be a positive number (1/s), got {decay!r}")
    lam = float(decay)
    umax = _positive_vector("u_max", u_max, m)
    dbar = np.broadcast_to(np.asarray(mismatch, dtype=float), (m,)).copy()
    if not np.all(np.isfinite(dbar)) or np.any(dbar < 0):
        raise ValueError(f"mismatch must be {m} non-negative finite numbers (N m or the input's unit), "
                         f"got {mismatch!r}")
    # ---- the reference and what the feed-forward needs along it
    if Ar is None:
        Ar_ = np.zeros((n, n))
        t_s = np.array([0.0, float(t_final)])
        xr_s = np.zeros((2, n))
        xrd_s = np.zeros((2, n))
    else:
        Ar_ = hurwitz("Ar", Ar, n)
        xr0_ = np.zeros(n) if xr0 is None else np.asarray(xr0, dtype=float).reshape(n)
        t_s, xr_s, xrd_s = reference_trajectory(Ar_, Dr, reference, xr0_, float(t_final), sample_dt)
    lo, hi = (np.array(model.domain.state, dtype=float).T if model.domain is not None and model.domain.state
              is not None else (np.full(n, -np.inf), np.full(n, np.inf)))
    rho = np.minimum(hi - xr_s, xr_s - lo).min(axis=0)
    if np.any(rho <= 0):
        i = int(np.argmin(rho))
        raise ValueError(f"the reference leaves the model's domain: x_r,{i + 1} reaches {xr_s[:, i].min():.4g} .. "
                         f"{xr_s[:, i].max():.4g}, the domain is [{lo[i]:.4g}, {hi[i]:.4g}]")
    tube_ = rho.copy() if tube is None else np.minimum(rho, np.broadcast_to(np.asarray(tube, dtype=float), (n,)))
    if np.any(~(tube_ > 0)):
        raise ValueError(f"tube must be positive half-widths, got {tube!r}")
    uff, unmatched = feedforward_bound(model, xr_s, xrd_s, np.where(np.isfinite(tube_), tube_, 0.0))
    u0 = umax - uff
    if np.any(u0 <= 0):
        k = int(np.argmin(u0))
        raise ValueError(f"the feed-forward along the reference needs up to {uff[k]:.4g} on input {k + 1}, "
                         f"at or beyond its limit {umax[k]:.4g}: no input is left for feedback")
    w_rows = [i for i in range(n) if unmatched[i] > 1e-9 * max(1.0, float(np.abs(xrd_s[:, i]).max()))]
    # ---- disturbance channels: matched mismatch per input, unmatched residual per row
    cols, bounds = [], []
    for k in range(m):
        if dbar[k] > 0:
            cols.append(("delta", k))
            bounds.append(dbar[k])
    for i in w_rows:
        cols.append(("w", i))
        bounds.append(unmatched[i])
    Nc = len(cols)
    x0_ = None if x0 is None else np.asarray(x0, dtype=float).reshape(n)
    e0 = None if x0_ is None else x0_ - (xr_s[0] if Ar is not None else np.zeros(n))
    if objective == "region" and (e0 is None or not np.any(e0 != 0)):
        raise ValueError("objective 'region' needs x0 with x(0) != x_r(0): the region is maximized along e(0)")
    prem = sorted({p.state for p in model.rule_base.premises})
    tracked_ = (prem or list(range(n))) if tracked is None else [int(i) for i in tracked]
    if not tracked_ or any(not 0 <= i < n for i in tracked_):
        raise ValueError(f"tracked must list states 0..{n - 1}, got {tracked!r}")
    Kfix = None if gains is None else np.asarray(gains, dtype=float).reshape(r, m, n)
    # ---- the LMIs, in scaled error coordinates e = D e~ (D = the tube half-widths; a state without a
    # finite tube gets the median of the others), so that W~ = D^-1 W D^-1 is O(1) for millimetre
    # funnels and the strict margins mean what they say
    fin = np.isfinite(tube_)
    dsc = np.where(fin, tube_, float(np.median(tube_[fin])) if fin.any() else 1.0)
    Di = 1.0 / dsc
    As = np.einsum("i,rij,j->rij", Di, model.A, dsc)
    Bs = np.einsum("i,rij->rij", Di, model.B)
    scale = max(1.0, max(float(np.linalg.norm(a, 2)) for a in As))     # core.problem_scale of the scaled data
    prob = LMIProblem(theorem, scale=scale, margin=margin)
    W = prob.sym("W", n)
    Y = ([prob.var(f"Y{j + 1}", (m, n)) for j in range(r)] if Kfix is None
         else [(Kfix[j] * dsc) @ W for j in range(r)])
    Z = [prob.var(f"Z{j + 1}", (m, n)) for j in range(r)]
    s = [prob.scalar(f"s{k + 1}") for k in range(m)]
    Ek = [np.outer(np.eye(m)[k], np.eye(m)[k]) for k in range(m)]
    S = sum(s[k] * Ek[k] for k in range(m))
    prob.lmi("W > 0", "W", W, sense=">")
    # the disturbance weights: sum_c gamma_c dbar_c^2 <= lam (then V' <= -lam (V - 1) while |d_c| <= dbar_c)
    gam = [prob.scalar(f"gamma{c + 1}") for c in range(Nc)]
    if Nc:
        prob.lmi("sum_c gamma_c dbar_c^2 <= lam", "gamma",
                 (lam - sum(g * (b * b) for g, b in zip(gam, bounds))) * np.ones((1, 1)), sense=">=")
    Gam = sum(g * np.outer(np.eye(max(Nc, 1))[c], np.eye(max(Nc, 1))[c]) for c, g in enumerate(gam)) if Nc else None
    for k in range(m):
        prob.lmi("s_k > 0 (S = T^-1 diagonal)", f"k={k + 1}", s[k] * np.ones((1, 1)), sense=">")

    def phi(i, j):
        A, B = As[i], Bs[i]
        D = np.zeros((n, Nc))
        for c, (kind, idx) in enumerate(cols):
            D[:, c] = B[:, idx] if kind == "delta" else np.eye(n)[:, idx]
        rows = [[he(A @ W + B @ Y[j]) + lam * W], [Z[j] - S @ B.T, -2.0 * S]]
        if Nc:
            rows.append([D.T, None, -1.0 * Gam])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="sector-invariance Phi_ii < 0",
                   eq_ij="sector-invariance pair condition", pairs=model.rule_base.coactive_pairs())
    for j in range(r):
        for k in range(m):
            row = (Y[j] - Z[j])[k:k + 1, :]
            prob.lmi("[[u0_k^2, (Y_j - Z_j)_k], [*, W]] >= 0 (E(P) in the sector region)", f"j={j + 1},k={k + 1}",
                     [[u0[k] ** 2 * np.ones((1, 1))], [row.T, W]], sense=">=")
    ei = np.eye(n)
    for i in range(n):
        if math.isfinite(tube_[i]):
            prob.lmi("W_ii <= rho_i^2 (x_r + E(P) in the domain / feed-forward tube)", f"i={i + 1}",
                     (tube_[i] * Di[i]) ** 2 * np.ones((1, 1)) - ei[i:i + 1] @ W @ ei[:, i:i + 1], sense=">=")
    e0s = None if e0 is None else Di * e0
    if objective == "region":
        sc = prob.scalar("region_scale")
        prob.lmi("[[1, s e0'], [s e0, W]] >= 0 (s e(0) in E(P))", "e0",
                 [[np.ones((1, 1))], [sc * e0s.reshape(n, 1), W]], sense=">=")
        prob.minimize(-1.0 * sc)
    else:
        if e0 is not None:
            prob.lmi("[[1, e0'], [e0, W]] >= 0 (e(0) in E(P))", "e0", [[np.ones((1, 1))], [e0s.reshape(n, 1), W]],
                     sense=">=")
        tb = prob.scalar("error_bound2")
        for i in tracked_:
            prob.lmi("W_ii <= t (certified error bound)", f"i={i + 1}",
                     tb * np.ones((1, 1)) - (dsc[i] ** 2 / dsc[tracked_[0]] ** 2) * (ei[i:i + 1] @ W @ ei[:, i:i + 1]),
                     sense=">=")
        prob.minimize(tb)
    sol = prob.solve(solver)
    Ws = 0.5 * (sol["W"] + sol["W"].T)             # scaled: W = D W~ D, K = K~ D^-1, G = G~ D^-1
    Wv = dsc[:, None] * Ws * dsc[None, :]
    P = np.linalg.inv(Wv)
    K = Kfix if Kfix is not None else np.stack([np.linalg.solve(Ws, sol[f"Y{j + 1}"].T).T * Di for j in range(r)])
    G = np.stack([np.linalg.solve(Ws, sol[f"Z{j + 1}"].T).T * Di for j in range(r)])
    eb = np.sqrt(np.diag(Wv))
    bound = {"kind": "funnel", "value": float(max(eb[i] for i in tracked_)), "level": 1.0, "decay": lam,
             "error_bound": eb.tolist(), "tracked": tracked_, "mismatch": dbar.tolist(),
             "u_ff_max": uff.tolist(), "u0": u0.tolist(), "u_max": umax.tolist(), "rho": rho.tolist(),
             "tube": tube_.tolist(), "unmatched": {str(i): float(unmatched[i]) for i in w_rows},
             "channels": [{"kind": kind, "index": int(idx), "bound": float(bd), "gamma": float(sol[f"gamma{c + 1}"])}
                          for c, ((kind, idx), bd) in enumerate(zip(cols, bounds))],
             "horizon": float(t_s[-1])}
    if e0 is not None:
        bound["V0"] = float(e0 @ P @ e0)
    if objective == "region":
        bound["region_scale"] = float(sol["region_scale"])
    params = {"Ar": None if Ar is None else Ar_, "Dr": None if Dr is None else np.asarray(Dr, dtype=float),
              "xr0": None if Ar is None else xr_s[0], "x0": x0_, "u_max": umax, "decay": lam, "mismatch": dbar,
              "objective": objective, "t_final": float(t_final), "relaxation": relaxation, "margin": margin,
              "fixed_gains": Kfix is not None}
    return finish(sol, model, theorem=theorem, method="saturated-tracking", law="two_dof", bound=bound,
                  params=params, gains={"K": K, "G": G}, Y=None, lyapunov={"P": P, "W": Wv},
                  extras={"state_scale": dsc.tolist()})


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import Theorem, register  # noqa: E402


def _design_call(inp):
    model, ref, n = inp.model, inp.reference, inp.model.n_states
    kw = inp.kwargs("mismatch", "objective", decay_rate="decay")
    if inp.get("tube") is not None:
        prem = {p.state for p in model.rule_base.premises}
        kw["tube"] = [inp.get("tube") if i in prem else np.inf for i in range(n)]
    return saturated_tracking(model, ref.A_r, u_max=inp.get("u_max"), reference=ref.signal(), Dr=ref.D_r,
                              xr0=ref.initial(inp.get("xr0")), x0=inp.get("x0"), t_final=inp.get("tf"),
                              **inp.common(gain_limits=False), **kw)


register(Theorem(
    method="saturated-tracking", function=saturated_tracking, bound="funnel", law="two_dof",
    cite="addition: generalized sector condition (Tarbouriech et al. 2011, Lemma 1.6) with the model-matching "
         "feed-forward",
    summary="two-DOF PDC under input saturation with a funnel certificate (--u-max, --tf, --decay-rate, "
            "--mismatch, --tube, --objective precision|region)",
    flags=("u_max", "tf", "x0", "xr0", "decay_rate", "mismatch", "tube", "objective", "relaxation", "robust",
           "solver"),
    needs=("reference", "u_max", "tf"), call=_design_call))
