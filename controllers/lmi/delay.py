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

With the feed-forward (``feedforward=True``, an addition; ``lmi.feedforward``).  The two-DOF law
u(t) = sum_j h_j K_j e + u_ff(t), e = x - x_r, u_ff(t) = B_h^+ (x_r' - A_h x_r) (memberships h at the
plant state x(t), :meth:`TSModel.matching_input`; B_h u_ff = x_r' - A_h x_r exactly when the model
is matched, ``feedforward.check_matched``).  The actuator applies u(t - tau), so the feed-forward
arrives late too:

  e' = x' - x_r' = A_h x + B_h u(t - tau) + E w - x_r'
     = A_h e + B_h sum_j h_j(t - tau) K_j e(t - tau) + B_h (u_ff(t - tau) - u_ff(t)) + E w
     = sum_i sum_j h_i h_j(t - tau) (A_i e + B_i K_j e(t - tau)) + E v,   v = w + E^-1 B_h delta,

with the lag delta(t) = u_ff(t - tau) - u_ff(t) (u_ff held at u_ff(0) before t = 0), an unknown
signal (along the reference, |delta_k| <= tau_bar max |u_ff,k'|).  This is system (8) on the n-dimensional e, so the
same conditions (18)-(21) with A_bar_i = A_i, B_hat_i = B_i, E_bar = E (square and invertible),
C_bar = C on e certify ||C e||_2 < gamma ||v||_2 from e = 0 on [-tau_bar, 0], for every constant
delay in [0, tau_bar]; the reference input r no longer enters, only the lag does.  The lag is
bounded along the reference (``feedforward_lag_bound``: ``ff_lag_max``, and ``ff_lag_energy`` >=
int delta'delta, ``lag_gain`` = max_i ||E^-1 B_i||).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import hurwitz, model_terms
from .core import LMIProblem, assemble, he, problem_scale
from .relax import add_double_sum
from .result import DesignResult, finish

__all__ = ["delay_hinf_tracking", "feedforward_lag_bound"]


def delay_hinf_tracking(model: TSModel, Ar, C_bar, tau_bar: float, d2: float, d3: float, d4: float, *,
                        E=None, gamma2: float | None = None, gains: str = "pdc", relaxation: str = "tanaka_wang",
                        gain_limits: tuple[float, float] | None = None, robust: bool | None = None,
                        solver: str = "auto", margin: float = 1e-6, feedforward: bool = False, reference=None,
                        xr0=None, t_final: float | None = None) -> DesignResult:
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
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.
    feedforward : bool, optional
        False (default): the seed's law on x_bar = (x, x_r).  True: the two-DOF law
        u = sum_j h_j K_j e + u_ff with the model-matching feed-forward (an addition, module
        docstring "With the feed-forward"): (18)-(21) on the error system e = x - x_r with the
        feed-forward lag as disturbance, ``||C e||_2 < gamma ||w + E^-1 B_h delta||_2``.  Needs a
        matched model (``feedforward.check_matched``), E invertible, ``reference`` and ``t_final``;
        ``C_bar`` is then C on e, (ne, n), or the seed's (ne, 2n) form [C, -C].
    reference : callable, optional
        t -> r(t) (n,) of the reference model x_r' = A_r x_r + r(t) (5) (``feedforward`` only): the
        feed-forward budget and the lag bound are computed along it.
    xr0 : array_like, optional
        x_r(0) (n,) of the reference trajectory (``feedforward`` only; default 0).
    t_final : float, optional
        The horizon [s] of the feed-forward budget and the lag bound (``feedforward`` only).

    Returns
    -------
    DesignResult
        ``method="delay-hinf-tracking"``, law ``"tracking_x"`` (u = sum_j h_j (K1_j x + K2_j x_r),
        eq. 3.10 form): ``gains["K1"]`` (r, m, n), ``gains["K2"]`` (r, m, n); ``lyapunov`` holds
        the LKF matrices ``"P_bar"``, ``"S11"``, ``"S12"``, ``"S22"`` (2n, 2n) and the
        non-symmetric ``"Q"`` = T1^-1 (2n, 2n); ``bound`` of kind ``"gamma2"``: ``value``,
        ``minimized`` and ``tau_bar``.  With ``feedforward``: law ``"two_dof"``, ``gains["K"]`` (r, m, n)
        on e, the LKF matrices n x n, and in ``bound`` also ``feedforward``, ``u_ff_max``, ``horizon``
        (``lmi.feedforward``) and ``ff_rate_max``, ``ff_lag_max``, ``ff_lag_energy``, ``lag_gain``
        (:func:`feedforward_lag_bound`).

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
        model without ``robust=False``, or an affine or descriptor model.  With ``feedforward``: an
        unmatched model (a rule's B without full column rank on the actuated rows, or a reference
        that moves unactuated states differently from the model), a missing ``reference`` or
        ``t_final``, a singular E, or C_bar without n columns (or 2n as [C, -C]).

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

    The two-DOF form on the error system, x_r' = A_r x_r + (0, 2 sin t), tau_bar = 30 ms:

    >>> Ar = np.array([[0.0, 1.0], [-4.0, -3.0]])
    >>> d = delay_hinf_tracking(get_model("pendulum_2rule"), Ar, np.eye(2), 0.03, 0.1, 0.1, 0.1, robust=False,
    ...                         gains="common", feedforward=True, reference=lambda t: [0.0, 2 * np.sin(t)],
    ...                         t_final=10.0)
    >>> d.verified, d.law, d.gains["K"].shape, round(d.bound["value"], 2), round(d.bound["ff_lag_max"][0], 4)
    (True, 'two_dof', (2, 1, 2), 1.67, 0.0015)
    """
    model_terms(model, "Seed 003 delay-dependent H-inf tracking (eq. 17-22)", robust=robust, can_robust=False)
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Ar = hurwitz("A_r", Ar, n)
    N = 2 * n
    Cb = np.atleast_2d(np.asarray(C_bar, dtype=float))
    if feedforward:
        Cb = _error_output(Cb, n)
    elif Cb.shape[1] != N:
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
    lkf = dict(gamma2=gamma2, gains=gains, relaxation=relaxation, gain_limits=gain_limits, solver=solver,
               margin=margin, scale=problem_scale(model, Ar))
    if feedforward:
        return _error_system_design(model, Ar, Cb, E, tau_bar, d2, d3, d4, reference=reference, xr0=xr0,
                                    t_final=t_final, **lkf)
    Eb = np.zeros((N, N))
    Eb[:n, :n] = E
    Eb[n:, n:] = np.eye(n)
    Ab = np.zeros((r, N, N))
    Ab[:, :n, :n] = model.A
    Ab[:, n:, n:] = Ar
    Bh = np.zeros((r, N, m))
    Bh[:, :n, :] = model.B
    theorem = "Seed 003 delay-dependent H-inf tracking (eq. 17-22)"
    sol, Ks = _lkf_design(theorem, Ab, Bh, Eb, Cb, tau_bar, d2, d3, d4, **lkf)
    g2v = float(sol["gamma2"]) if gamma2 is None else float(gamma2)
    return finish(
        sol, model, theorem=theorem, method="delay-hinf-tracking", law="tracking_x", Y=None,
        gains={"K1": Ks[:, :, :n], "K2": Ks[:, :, n:]},
        lyapunov={"P_bar": sol["P"], "Q": sol["Q"], "S11": sol["S11"], "S12": sol["S12"], "S22": sol["S22"]},
        bound={"kind": "gamma2", "value": g2v, "minimized": gamma2 is None, "tau_bar": float(tau_bar)},
        params={"Ar": Ar, "C_bar": Cb, "E": E, "tau_bar": tau_bar, "d2": d2, "d3": d3, "d4": d4, "gamma2": gamma2,
                "gains": gains, "relaxation": relaxation, "gain_limits": gain_limits})


def _lkf_design(theorem: str, Ab, Bh, Eb, Cb, tau_bar: float, d2: float, d3: float, d4: float, *, gamma2, gains: str,
                relaxation: str, gain_limits, solver: str, margin: float, scale):
    """Seed 003 LMIs (18)-(21) for a delayed T-S system z' = sum_i sum_j h_i h_j(t - tau) (A_i z +
    B_i K_j z(t - tau)) + E_bar v, output C_bar z: the one block layout of Xi_ij (module docstring)
    for given ``Ab`` (r, N, N) = A_bar_i, ``Bh`` (r, N, m) = B_hat_i, ``Eb`` (N, N) = E_bar and
    ``Cb`` (ne, N) = C_bar.  Returns (the solution, the gains K_j = Kb_j (Q^T)^-1 of (22), (r, m, N))."""
    r, N, m = Bh.shape
    ne = Cb.shape[0]
    if gain_limits is not None and not (gain_limits[0] > 0 and gain_limits[1] > 0):
        raise ValueError(f"gain limits need a1 > 0 and a2 > 0, got {gain_limits!r}")
    t2 = float(tau_bar) ** 2
    prob = LMIProblem(theorem, scale=scale, margin=margin)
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
    return sol, Ks


def _error_output(Cb: np.ndarray, n: int) -> np.ndarray:
    """C_bar of the error system: (ne, n) on e, or the seed's (ne, 2n) form [C, -C] on x_bar, read as C."""
    if Cb.shape[1] == n:
        return Cb
    if Cb.shape[1] == 2 * n and np.array_equal(Cb[:, n:], -Cb[:, :n]):
        return Cb[:, :n].copy()
    raise ValueError(f"C_bar of the feed-forward form is the output C e on e = x - x_r: {n} columns, or {2 * n} "
                     f"columns [C, -C] on (x, x_r); got shape {Cb.shape}")


def _error_system_design(model: TSModel, Ar, Ce, E, tau_bar, d2, d3, d4, *, reference, xr0, t_final,
                         **lkf) -> DesignResult:
    """The two-DOF form of :func:`delay_hinf_tracking`: seed 003's (18)-(22) on the error system (module
    docstring, "With the feed-forward"), then the feed-forward budget and the lag bound."""
    from .feedforward import check_matched, with_feedforward

    theorem = "Seed 003 delay-dependent H-inf tracking (eq. 17-22)"
    n = model.n_states
    check_matched(model, Ar, None, theorem + " with the feed-forward")
    if reference is None or not callable(reference):
        raise ValueError(f"{theorem} with the feed-forward needs reference= (t -> r(t), n values: x_r' = A_r x_r + "
                         f"r(t)), got {reference!r}")
    if t_final is None:
        raise ValueError(f"{theorem} with the feed-forward needs t_final= (design.py --tf: the horizon [s] of "
                         "the feed-forward budget and lag bound)")
    if np.linalg.matrix_rank(E) < n:
        raise ValueError(f"{theorem} with the feed-forward: the lag B_mu (u_ff(t - tau) - u_ff(t)) enters through "
                         f"E, which must be invertible; got rank {np.linalg.matrix_rank(E)} < {n}")
    A = np.asarray(model.A, dtype=float)
    B = np.asarray(model.B, dtype=float)
    sol, Ks = _lkf_design(theorem, A, B, E, Ce, tau_bar, d2, d3, d4, **lkf)
    gamma2 = lkf["gamma2"]
    g2v = float(sol["gamma2"]) if gamma2 is None else float(gamma2)
    base = finish(
        sol, model, theorem=theorem, method="delay-hinf-tracking", law="regulation", Y=None, gains={"K": Ks},
        lyapunov={"P_bar": sol["P"], "Q": sol["Q"], "S11": sol["S11"], "S12": sol["S12"], "S22": sol["S22"]},
        bound={"kind": "gamma2", "value": g2v, "minimized": gamma2 is None, "tau_bar": float(tau_bar)},
        params={"C_bar": Ce, "E": E, "tau_bar": tau_bar, "d2": d2, "d3": d3, "d4": d4, "gamma2": gamma2,
                "gains": lkf["gains"], "relaxation": lkf["relaxation"], "gain_limits": lkf["gain_limits"]})
    d = with_feedforward(base, model, Ar, reference=reference, xr0=xr0, t_final=t_final)
    d.method = "delay-hinf-tracking"
    d.bound.update(feedforward_lag_bound(model, Ar, reference, d.params["xr0"], float(t_final), float(tau_bar), E))
    return d


def feedforward_lag_bound(model: TSModel, Ar, reference, xr0, t_final: float, tau_bar: float, E=None) -> dict:
    """The feed-forward lag delta(t) = u_ff(t - tau) - u_ff(t) along the reference (e = 0, memberships
    at x_r) for every delay tau in [0, tau_bar], from the reference model x_r' = A_r x_r + r(t) on
    [0, t_final] (u_ff held at u_ff(0) before t = 0):

    * ``ff_rate_max`` = max_t |u_ff,k'| (central differences on a grid of step <= tau_bar / 4);
    * ``ff_lag_max`` = tau_bar ``ff_rate_max`` >= |delta_k(t)|;
    * ``ff_lag_energy`` = tau_bar^2 int_0^T |u_ff'|^2 dt >= int_0^T |delta|^2 dt (Cauchy-Schwarz:
      |delta(t)|^2 <= tau int_(t-tau)^t |u_ff'|^2);
    * ``lag_gain`` = max_i ||E^-1 B_i||_2, so the disturbance v = E^-1 B_mu delta of the error system
      has int v'v <= lag_gain^2 ``ff_lag_energy``.
    """
    from .tracking import reference_trajectory

    n = model.n_states
    E = np.eye(n) if E is None else np.asarray(E, dtype=float)
    t, xr, xrd = reference_trajectory(Ar, None, reference, xr0, t_final, dt=min(0.01, tau_bar / 4))
    uff = np.atleast_2d(model.matching_input(xr, xrd, np.atleast_2d(model.rule_base.memberships(xr))))
    rate = np.gradient(uff, t, axis=0)
    sq = np.sum(rate ** 2, axis=1)
    energy = float(np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(t)))
    gain = max(float(np.linalg.norm(np.linalg.solve(E, Bi), 2)) for Bi in model.B)
    peak = np.abs(rate).max(axis=0)
    return {"ff_rate_max": peak.tolist(), "ff_lag_max": (tau_bar * peak).tolist(),
            "ff_lag_energy": tau_bar ** 2 * energy, "lag_gain": gain}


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
    kw = {}
    if inp.get("feedforward"):
        ref = inp.reference
        Drm = np.eye(n) if ref.D_r is None else ref.D_r
        r = ref.signal()
        kw = dict(feedforward=True, reference=(lambda t: np.zeros(n)) if r is None else (lambda t: Drm @ r(t)),
                  xr0=ref.initial(inp.get("xr0")), t_final=inp.get("tf"))
    return delay_hinf_tracking(inp.model, inp.reference.A_r, cbar, inp.get("tau_bar"), *inp.get("d"),
                               gains=inp.get("gains"), **inp.common(robust=False), **inp.kwargs("gamma2"), **kw)


register(Theorem(
    method="delay-hinf-tracking", function=delay_hinf_tracking, bound="gamma2", law="tracking_x",
    cite="seed 003 eq. (17)-(22); the feed-forward form: an addition",
    summary="input-delay H-infinity tracking (Lyapunov-Krasovskii), min gamma^2 (--feedforward two-DOF law)",
    flags=("tau_bar", "d", "cbar", "gains", "gamma2", "feedforward", "xr0", "tf", "relaxation", "gain_limits",
           "solver"),
    needs=("reference", "tau_bar"), call=_design_call))
