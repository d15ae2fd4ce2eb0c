"""Input-delay H-infinity tracking with a Lyapunov-Krasovskii functional: seed
``003_656c0142f3d89a8c.txt`` ("T-S fuzzy H-infinity tracking control of input delayed robotic
manipulators"), eq. (8)-(22).

System (3)-(8): xdot = sum_i h_i (A_i x + B_i u(t - tau) + E w), reference xr' = A_r xr + r,
u = sum_j h_j (K1_j x + K2_j xr) = sum_j h_j K_j x_bar, e = C_bar x_bar, 0 <= tau <= tau_bar,
with A_bar_i = diag(A_i, A_r), B_hat_i = [B_i; 0], E_bar = diag(E, I), v_bar = (w, r).  With the
LKF (11), Lemma 1 (10), the free-weighting equality (13)-(14), T2 = d2 T1, T3 = d3 T1,
Q = T1^-1 and the congruence diag(Q, Q, Q, Q, I), the condition Sigma_ij < 0 of (16) becomes
(17) and, by a Schur complement on Q C_bar^T C_bar Q^T, Xi_ij < 0 of (18):

  Xi_ij = [[t^2 S11 - S22 + A Q^T + Q A^T,  *,  *,  *,  *,  *],
           [S22 + d2 A Q^T + Kb_j^T B^T,   -S22 + d2 He(B Kb_j),  *,  *,  *,  *],
           [-S12,                           S12,  -S11,  *,  *,  *],
           [P + t^2 S12^T - Q + d3 A Q^T,   -d2 Q + d3 B Kb_j,  0,  t^2 S22 - d3 He(Q),  *,  *],
           [E^T + d4 A Q^T,                 d2 E^T + d4 B Kb_j,  0,  d3 E^T - d4 Q^T,  d4 He(E) - g^2 I,  *],
           [C Q^T,                          0,  0,  0,  0,  -I]]

(A = A_bar_i, B = B_hat_i, E = E_bar, C = C_bar, t = tau_bar, bars on S, P dropped).  The
extracted (17)/(18) lost the "-d2 Q^T" of block (2,4); it follows from the "-T_2" of (16) and is
restored here.  LMIs (19) Xi_ii < 0, (20) Xi_ij + Xi_ji < 0, (21) [[S11, S12], [*, S22]] >= 0,
with P, S11, S22 > 0; gains K_j = Kb_j (Q^T)^-1 (22).

Premises.  The closed loop (8) weights Xi_ij by h_i(t) h_j(t - tau): the two sums use different
membership values, so the symmetric pairing of (19)-(20) ("tanaka_wang", as printed) is not
implied by the proof; ``relaxation="all_pairs"`` imposes Xi_ij < 0 for every ordered pair, which
is.  ``gains="common"`` designs one gain for all rules (the "one-rule robust" controller of the
seed's Sec. 4, the 9-rule model as a polytope): then Xi_i < 0 at every vertex suffices.
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import hurwitz, model_terms
from .core import LMIProblem, assemble, he, problem_scale
from .relax import add_double_sum
from .result import DesignResult, finish

__all__ = ["delay_hinf_tracking"]


def delay_hinf_tracking(model: TSModel, Ar, C_bar, tau_bar: float, d2: float, d3: float, d4: float, *,
                        E=None, gamma2: float | None = None, gains: str = "pdc", relaxation: str = "tanaka_wang",
                        gain_limits: tuple[float, float] | None = None, robust: bool | None = None,
                        solver: str = "auto", margin: float = 1e-6) -> DesignResult:
    """Seed 003 eq. (17)-(22): delay-dependent H-infinity tracking design.

    For x' = sum_i h_i (A_i x + B_i u(t - tau) + E w), 0 <= tau <= tau_bar, the reference model
    x_r' = A_r x_r + r (5) and the law u = sum_j h_j (K1_j x + K2_j x_r) (7), the conditions
    Xi_ii < 0 (19), Xi_ij + Xi_ji < 0 (20) and (21) (module docstring) on the Lyapunov-Krasovskii
    functional (11) certify ``||e||_2 < gamma ||v_bar||_2`` (9) under zero initial conditions,
    e = C_bar x_bar, v_bar = (w, r), for every delay in [0, tau_bar]; the gains are
    K_j = Kb_j (Q^T)^-1 (22).

    Longer than 80 lines on purpose: the body is the seed's conditions (17)-(22) written out block by
    block in the printed order, so that each block can be checked against the paper side by side.

    Parameters
    ----------
    model : TSModel
        The T-S model (A_i, B_i), n states, m inputs, r rules; its rule base gives h_i.  Models
        with uncertainty need ``robust=False``; affine terms and descriptor matrices are refused.
    Ar : array_like
        The reference-model matrix A_r (n, n) of (5), Hurwitz.
    C_bar : array_like
        The tracking-error output e = C_bar x_bar, shape (ne, 2n) on x_bar = (x, x_r) (seed: rows
        [10 e_1, -10 e_1] and [10 e_3, -10 e_3]); it enters the last block row of (18).
    tau_bar : float
        The upper bound of the input delay [s], > 0 (seed: 0.030); t^2 in (18).
    d2 : float
        The free scalar of T2 = d2 T1 in (13)-(14) (seed: 0.1).
    d3 : float
        The free scalar of T3 = d3 T1 (seed: 0.1).
    d4 : float
        The free scalar of the weighting d4 I on v_bar in (13) (seed: 0.1).
    E : array_like, optional
        The disturbance matrix of (3), n x n (default I_n, w on every state as in (2)).
    gamma2 : float, optional
        A given H-infinity level gamma^2 > 0, or None (default) to minimize it.
    gains : {"pdc", "common"}, optional
        "pdc" (default): one gain per rule; "common": one gain for all rules, Xi_i < 0 at every
        vertex of the polytope (the seed's "one-rule robust" controller).
    relaxation : {"tanaka_wang", "all_pairs"}, optional
        "tanaka_wang" (default): eq. (19)-(20) as printed; "all_pairs": Xi_ij < 0 for every
        ordered pair, which the proof needs when h_i(t) and h_j(t - tau) differ.
    gain_limits : tuple of float, optional
        (a1, a2): He(Q) >= 2 a1 I (so sigma_min(Q) >= a1) and ``||Kb_j||^2 < a2``, hence
        ``||K_j|| < sqrt(a2)/a1`` (the analogue of Remark 4.1 for the non-symmetric Q).
    robust : bool, optional
        The seed's conditions have no uncertainty terms: a model with norm-bounded or parametric
        uncertainty is refused unless ``robust=False`` (design for the nominal model).
    solver : {"auto", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.

    Returns
    -------
    DesignResult
        ``method="delay-hinf-tracking"``, law ``"tracking_x"`` (u = sum_j h_j (K1_j x + K2_j x_r),
        eq. 3.10 form): ``gains["K1"]`` (r, m, n), ``gains["K2"]`` (r, m, n); ``lyapunov`` holds
        the LKF matrices ``"P_bar"``, ``"S11"``, ``"S12"``, ``"S22"`` (2n, 2n) and the
        non-symmetric ``"Q"`` = T1^-1 (2n, 2n); ``bound`` of kind ``"gamma2"``: ``value``,
        ``minimized`` and ``tau_bar``.

    Raises
    ------
    InfeasibleDesign
        No LKF certifies the delay bound (or the given ``gamma2``), with the checked Farkas
        certificate.
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        A non-positive ``tau_bar`` or ``gamma2``, non-finite d2, d3, d4, C_bar without 2n columns,
        E not n x n, an unknown ``gains`` or ``relaxation``, bad ``gain_limits``, an uncertain
        model without ``robust=False``, or an affine or descriptor model.

    Examples
    --------
    The nominal 2-rule pendulum tracking x_r' = -x_r + r with a 10 ms input delay, e = x - x_r:

    >>> import numpy as np
    >>> from tsfuzzy import get_model, delay_hinf_tracking
    >>> C_bar = np.hstack([np.eye(2), -np.eye(2)])
    >>> d = delay_hinf_tracking(get_model("pendulum_2rule"), -np.eye(2), C_bar, 0.01, 0.1, 0.1, 0.1,
    ...                         robust=False)
    >>> d.verified, d.law, d.gains["K1"].shape, sorted(d.lyapunov)
    (True, 'tracking_x', (2, 1, 2), ['P_bar', 'Q', 'S11', 'S12', 'S22'])
    >>> d.bound["kind"], d.bound["tau_bar"], round(d.bound["value"], 1)
    ('gamma2', 0.01, 2.0)
    """
    model_terms(model, "Seed 003 delay-dependent H-inf tracking (eq. 17-22)", robust=robust, can_robust=False)
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Ar = hurwitz("A_r", Ar, n)
    N = 2 * n
    Cb = np.atleast_2d(np.asarray(C_bar, dtype=float))
    if Cb.shape[1] != N:
        raise ValueError(f"C_bar must have {N} columns (x and x_r), got shape {Cb.shape}")
    E = np.eye(n) if E is None else np.atleast_2d(np.asarray(E, dtype=float))
    if E.shape != (n, n):
        # the free weighting d4 I of (13) multiplies v_bar against x_bar-sized blocks, so the
        # seed's conditions only exist for v_bar of the size of x_bar, i.e. E square
        raise ValueError(f"E must be {n}x{n} (seed 003 eq. 13 needs v_bar and x_bar of equal size), got {E.shape}")
    if not tau_bar > 0:
        raise ValueError(f"tau_bar must be positive, got {tau_bar!r}")
    for name, d in (("d2", d2), ("d3", d3), ("d4", d4)):
        if not np.isfinite(d):
            raise ValueError(f"{name} must be a finite number, got {d!r}")
    if gains not in ("pdc", "common"):
        raise ValueError(f"gains must be 'pdc' or 'common', got {gains!r}")
    if relaxation not in ("tanaka_wang", "all_pairs"):
        raise ValueError(f"relaxation must be 'tanaka_wang' (eq. 19-20) or 'all_pairs', got {relaxation!r}")
    if gamma2 is not None and not gamma2 > 0:
        raise ValueError(f"gamma2 must be positive, got {gamma2!r}")
    ne = Cb.shape[0]
    Eb = np.zeros((N, N))
    Eb[:n, :n] = E
    Eb[n:, n:] = np.eye(n)
    Ab = np.zeros((r, N, N))
    Ab[:, :n, :n] = model.A
    Ab[:, n:, n:] = Ar
    Bh = np.zeros((r, N, m))
    Bh[:, :n, :] = model.B
    t2 = float(tau_bar) ** 2

    theorem = "Seed 003 delay-dependent H-inf tracking (eq. 17-22)"
    prob = LMIProblem(theorem, scale=problem_scale(model, Ar), margin=margin)
    Qv = prob.var("Q", (N, N))
    P = prob.sym("P", N)
    S11 = prob.sym("S11", N)
    S22 = prob.sym("S22", N)
    S12 = prob.var("S12", (N, N))
    Kb = [prob.var(f"Kb{j + 1}", (m, N)) for j in range(1 if gains == "common" else r)]
    g2 = prob.scalar("gamma2") if gamma2 is None else gamma2
    for name, M in (("P", P), ("S11", S11), ("S22", S22)):
        prob.lmi(f"{name} > 0", name, M, sense=">")
    prob.lmi("(21) [[S11, S12], [*, S22]] >= 0", "S", [[S11], [S12.T, S22]], sense=">=")
    Z = np.zeros((N, N))

    def xi(i, j):
        A, B, K = Ab[i], Bh[i], Kb[0 if gains == "common" else j]
        AQ = A @ Qv.T
        BK = B @ K
        return assemble([
            [t2 * S11 - S22 + he(AQ)],
            [S22 + d2 * AQ + BK.T, -S22 + d2 * he(BK)],
            [-S12, S12, -S11],
            [P + t2 * S12.T - Qv + d3 * AQ, -d2 * Qv + d3 * BK, Z, t2 * S22 - d3 * he(Qv)],
            [Eb.T + d4 * AQ, d2 * Eb.T + d4 * BK, Z, d3 * Eb.T - d4 * Qv.T, d4 * (Eb + Eb.T) - g2 * np.eye(N)],
            [Cb @ Qv.T, None, None, None, None, -np.eye(ne)],
        ])

    if gains == "common":
        for i in range(r):
            prob.lmi("(19) Xi_i < 0 (vertex, common gain)", f"i={i + 1}", xi(i, i), sense="<")
    else:
        add_double_sum(prob, r, xi, relaxation=relaxation, eq_ii="(19) Xi_ii < 0", eq_ij="(20) Xi_ij + Xi_ji < 0")
    if gain_limits is not None:
        a1, a2 = gain_limits
        if not (a1 > 0 and a2 > 0):
            raise ValueError(f"gain limits need a1 > 0 and a2 > 0, got {gain_limits!r}")
        prob.lmi("He(Q) >= 2 a1 I", "Q", he(Qv) - 2 * a1 * np.eye(N), sense=">=")
        for j, K in enumerate(Kb):
            prob.lmi("||Kb_j||^2 < a2", f"j={j + 1}", [[-a2 * np.eye(m)], [K.T, -np.eye(N)]], sense="<")
    if gamma2 is None:
        prob.minimize(g2)
    sol = prob.solve(solver)
    QT = sol["Q"].T
    Ks = np.stack([np.linalg.solve(QT.T, sol[f"Kb{j + 1}"].T).T for j in range(len(Kb))])  # Kb (Q^T)^-1
    if gains == "common":
        Ks = np.repeat(Ks, r, axis=0)
    g2v = float(sol["gamma2"]) if gamma2 is None else float(gamma2)
    return finish(
        sol, model, theorem=theorem, method="delay-hinf-tracking", law="tracking_x", Y=None,
        gains={"K1": Ks[:, :, :n], "K2": Ks[:, :, n:]},
        lyapunov={"P_bar": sol["P"], "Q": sol["Q"], "S11": sol["S11"], "S12": sol["S12"], "S22": sol["S22"]},
        bound={"kind": "gamma2", "value": g2v, "minimized": gamma2 is None, "tau_bar": float(tau_bar)},
        params={"Ar": Ar, "C_bar": Cb, "E": E, "tau_bar": tau_bar, "d2": d2, "d3": d3, "d4": d4, "gamma2": gamma2,
                "gains": gains, "relaxation": relaxation, "gain_limits": gain_limits})


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import Theorem, register  # noqa: E402


def _design_call(inp):
    n = inp.model.n_states
    cbar = inp.get("cbar")
    if cbar is None:
        if n != 4:
            raise ValueError("the default --cbar is seed 003's (4 states); give --cbar for this model")
        cbar = np.zeros((2, 2 * n))
        cbar[0, 0], cbar[0, 4], cbar[1, 2], cbar[1, 6] = 10, -10, 10, -10
    return delay_hinf_tracking(inp.model, inp.reference.A_r, cbar, inp.get("tau_bar"), *inp.get("d"),
                               gains=inp.get("gains"), **inp.common(robust=False), **inp.kwargs("gamma2"))


register(Theorem(
    method="delay-hinf-tracking", function=delay_hinf_tracking, bound="gamma2", law="tracking_x",
    cite="seed 003 eq. (17)-(22)", summary="input-delay H-infinity tracking (Lyapunov-Krasovskii), min gamma^2",
    flags=("tau_bar", "d", "cbar", "gains", "gamma2", "relaxation", "gain_limits", "solver"),
    needs=("reference", "tau_bar"), call=_design_call))
