"""Robust H-infinity design with a fixed (common) Lyapunov function.

* ``hinf_stabilize`` -- thesis Theorem 4.4 (eq. 4.34-4.35), for (4.33)
  xdot = sum mu_i ((A_i + dA_i) x + (B_i + dB_i) u + D_i w), y = sum mu_i C_i x, certifying
  int y'Qy <= gamma^2 int w'w from x(0) = 0 (4.32):

      Phi_ij = [[He(A_i Y + B_i W_j) + sum_l eps_l M_il M_il^T, *, *, *],
                [D_i^T,                  -gamma^2 I, *, *],
                [Q^(1/2) C_i Y,          0, -I, *],
                [N_i1l Y + N_i2l W_j,    0, 0, -eps_l I]]

  (the thesis's -Q^-1 block is written as Q^(1/2) C_i Y with -I; the eps_l M^T rows are
  Schur-complemented into the (1,1) block, and the printed "N_i11^T + W_j^T N_i21^T" is read
  as N_i11 Y + N_i21 W_j, the only form the proof in Appendix A gives).

  With the output channel of eq. (1.1)/(2.4), y = (C_i + dC_i) x + (Du_i + dDu_i) u + (Dw_i + dDw_i) w,
  [dC_i dDu_i dDw_i] = M_yi F_yi [N_y1i N_y2i N_y3i] (``TSModel`` Du, Dw, ``output_uncertainty``), the
  y row becomes [Q^(1/2) (C_i Y + Du_i W_j), Q^(1/2) Dw_i, -I + sum_l eps_yl Q^(1/2) M_yil M_yil^T Q^(1/2)]
  with one more S-procedure row [N_y1il Y + N_y2il W_j, N_y3il] over -eps_yl I per output term.
  The thesis states no theorem with these terms (Thm 2.1 / 4.4 have y = C_i x); this is derived
  here: the bounded-real lemma of Thm 4.4 in Y coordinates with the closed-loop output matrices
  C_i + Du_i K_j, Dw_i, and Petersen's lemma He(E F N) <= eps E E^T + N^T N / eps (Appendix A,
  eq. A.14) applied to the output term E = [0; 0; Q^(1/2) M_yil], N = [N_y1il Y + N_y2il W_j, N_y3il, 0]
  as to the state terms, one multiplier eps_yl per output term shared over the rules as Thm 4.4
  shares eps_l.  The state equation's dB_w (``TSModel.state_channel_uncertainty``,
  [dA_i dB_i dB_wi] = M_si F_si [N_s1i N_s2i N_s3i]) likewise: eps_sl M_sil M_sil^T in block (1,1) and
  the row [N_s1il Y + N_s2il W_j, N_s3il] over -eps_sl I (E = [M_sil; 0; 0], N = [N_s1il Y + N_s2il W_j,
  N_s3il, 0]: dA Y + dB W_j in block (1,1), dB_w in block (1,2)).
* ``hinf_tracking`` -- thesis Theorem 4.6 (eq. 4.55-4.56) for the reference model
  xr' = A_r xr + D_r r (4.48) and u = sum mu_j (K1_j e + K2_j xr) (4.52), certifying
  int e'Qe <= rho^2 int (w'w + r'r) from zero initial state (4.50).  In x_tilde = (e, xr),
  w_tilde = (w, r): A_tilde_i = [[A_i, A_i - A_r], [0, A_r]], B_tilde_i = [B_i; 0],
  D_tilde_i = [[D_i, -D_r], [0, D_r]], dA_tilde_i = [[dA_i, dA_i], [0, 0]] (eq. 4.54), and

      Phi_ij = [[He(A_tilde_i Y + B_tilde_i X_j) + sum_l eps_il M_bar M_bar^T, *, *, *],
                [D_tilde_i^T, -rho^2 I, *, *], [Q^(1/2) [I 0] Y, 0, -I, *],
                [N1_il [Y11 + Y21, Y21^T + Y22] + N2_il X_j, 0, 0, -eps_il I]],

  the printed A11_ij/A21_ij/A31_ij blocks with X_j = [X1_j, X2_j].

Both minimize gamma^2 (rho^2) unless a value is given, and take the gain limits of
Remark 4.1 (eq. 4.77-4.78 / 4.79-4.80), which the thesis uses with a1 = 0.001, a2 = 100
(Sec. 4.5.1) and a1 = 0.001, a2 = 10 (Sec. 4.5.2).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import (
    UncertainPhi,
    epsilon_names,
    epsilon_vars,
    gain_limit,
    hurwitz,
    model_terms,
    output_epsilon_vars,
    output_uncertainty_rows,
    psd_sqrt,
    state_channel_epsilon_vars,
    state_channel_rows,
    tracking_augmentation,
    uncertain_phi,
    weight,
)
from .core import LMIProblem, assemble, he, problem_scale
from .relax import UNCERTAINTY_PAIRS, add_double_sum
from .result import DesignResult, finish

__all__ = ["hinf_stabilize", "hinf_tracking"]


def _with_gain_norm(res):
    """Adds max_j ||K_j||_2 (K_j = [K1_j, K2_j] for tracking) to the bound: a minimum level that
    needs unbounded gain (the singular problems, where the engine brackets the infimum by
    bisection on the level, status "bisection") is reached with a large gain, reported beside
    the level."""
    K = res.gains["K"] if "K" in res.gains else np.concatenate([res.gains["K1"], res.gains["K2"]], axis=2)
    res.bound["gain_norm"] = float(max(np.linalg.norm(k, 2) for k in K))
    return res


def _pairs_arg(value) -> None:
    if value not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {value!r}")


def _pairs_param(robust: bool, value: str) -> dict:
    """``params`` entry of the pair form, for robust designs only (nominal design files unchanged)."""
    return {"uncertainty_pairs": value} if robust else {}


def _level(name, value):
    if value is None:
        return None
    v = float(value)
    if not v > 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return v


def hinf_stabilize(model: TSModel, Q=1.0, *, gamma2: float | None = None, robust: bool | None = None,
                   relaxation: str = "tuan", gain_limits=None, solver: str = "auto",
                   margin: float = 1e-6, uncertainty_pairs: str = "sound") -> DesignResult:
    """Theorem 4.4: robust H-infinity stabilization, minimum gamma^2 unless ``gamma2`` is given.

    Thesis Theorem 4.4 (eq. 4.34-4.35, module docstring) for the system (4.33) with the PDC law
    u = sum mu_j K_j x: Phi_ii < 0 (4.34) and the pair conditions (4.35) in Y = P^-1, W_j = K_j Y
    certify ``int y'Qy dt <= gamma^2 int w'w dt`` from x(0) = 0 (4.32) for every admissible
    norm-bounded uncertainty, and V = x' P x decreasing for w = 0.

    A model with the output channel of eq. (1.1)/(2.4) (feed-through ``Du``, ``Dw``; output
    uncertainty ``output_uncertainty`` = M_y F_y N_y) has it in the performance output,
    y = (C_i + dC_i) x + (Du_i + dDu_i) u + (Dw_i + dDw_i) w, with one more multiplier eps_y_l per output
    term (module docstring: derived here, the thesis prints no theorem with these terms; the result
    names it ``"... with the output channel of eq. 1.1/2.4"``).  The state equation's uncertainty with
    the dB_w column (``state_channel_uncertainty``, [dA dB dB_w] = M_s F_s N_s) adds one eps_s_l per term
    the same way.  Without them the conditions are exactly Thm 4.4's.

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules) with disturbance matrices D_i (n, n_w) and output
        matrices C_i (q, n); optional norm-bounded uncertainty [dA_i dB_i] = M Delta [N1 N2] (4.33).
        Affine terms and descriptor matrices are refused.
    Q : float or array_like, optional
        The output weight of (4.32), q x q positive definite (scalar: a multiple of I; default 1);
        it enters as the Schur row Q^(1/2) C_i Y against -I.
    gamma2 : float, optional
        A given level gamma^2 > 0 to certify; default None minimizes gamma^2.
    robust : bool, optional
        None (default): the eps_l rows of (4.34) when the model has norm-bounded uncertainty
        (shared eps_l over the rules), and the eps_y_l rows when it has output uncertainty; False: the
        nominal model (feed-through Du, Dw kept); True: require one of the two.
    relaxation : str, optional
        Double-sum relaxation; default "tuan" (Lemma A.1, the form of eq. 4.35).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 (eq. 4.77-4.78): Y > a1 I, ``||W_j||^2 < a2``, so ``||K_j|| < sqrt(a2)/a1``
        (the thesis uses a1 = 0.001, a2 = 100 or 10, Sec. 4.5).  Without them the minimum
        gamma^2 of a singular problem is approached with unbounded gains.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.
    uncertainty_pairs : {"sound", "thesis"}, optional
        "sound" (default) keeps the S-procedure rows of (i, j) and (j, i) apart; "thesis" sums
        them as printed in (4.35) (``relax.add_double_sum``; not sufficient in general).

    Returns
    -------
    DesignResult
        ``method="hinf"``, law ``"regulation"``, ``gains["K"]`` (r, m, n); ``lyapunov["P"]``
        (n, n) = Y^-1 and ``lyapunov["eps"]`` (the multipliers eps_l, empty for a nominal design);
        ``bound`` of kind ``"gamma2"``: ``value`` (the minimum or the given gamma^2),
        ``minimized``, ``search`` (the solver status; "bisection" when the infimum is bracketed)
        and ``gain_norm`` = max_j ``||K_j||_2``.  With output uncertainty ``lyapunov["eps_y"]``
        holds the eps_y_l; with state-channel uncertainty (dB_w) ``lyapunov["eps_s"]`` the eps_s_l.

    Raises
    ------
    InfeasibleDesign
        No design reaches the given ``gamma2`` (or none exists), with the checked Farkas certificate.
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        A model without D_i or C_i, a non-positive ``gamma2``, a bad Q, an unknown
        ``uncertainty_pairs``, or an affine or descriptor model.

    Examples
    --------
    The uncertain 2-rule pendulum of eq. (4.81) with the gain limits of Sec. 4.5.2:

    >>> from tsfuzzy import get_model, hinf_stabilize
    >>> d = hinf_stabilize(get_model("pendulum_2rule"), gain_limits=(0.001, 10))
    >>> d.verified, d.bound["kind"], d.bound["minimized"], round(d.bound["value"], 3)
    (True, 'gamma2', True, 0.005)
    >>> bool(d.bound["gain_norm"] < 10 ** 0.5 / 0.001)       # ||K_j|| < sqrt(a2) / a1
    True
    >>> hinf_stabilize(get_model("pendulum_2rule"), gamma2=0.1).bound["value"]
    0.1

    The output channel of eq. (1.1)/(2.4): y = (1 + f) x with f in [-0.5, 0.5] on x' = -x + w (no input
    acting, b = 0) has the L2 gain max (1 + f) / 1 = 1.5, which the eps_y row reaches:

    >>> import numpy as np
    >>> from tsfuzzy.models import TSModel
    >>> from tsfuzzy.models.uncertainty import ChannelNormBounded
    >>> s = np.sqrt(0.5)
    >>> dy = ChannelNormBounded((np.full((1, 1, 1), s),), (np.array([[[s, 0.0, 0.0]]]),), (1, 1, 1))
    >>> m = TSModel.linear([[-1.0]], [[0.0]], C=[[1.0]], D=[[1.0]], output_uncertainty=dy)
    >>> d = hinf_stabilize(m)
    >>> d.theorem, round(d.bound["value"] ** 0.5, 4)
    ('Theorem 4.4 (eq. 4.34-4.35) with the output channel of eq. 1.1/2.4', 1.5)
    """
    _pairs_arg(uncertainty_pairs)
    if model.D is None:
        raise ValueError(f"H-infinity design needs disturbance matrices D_i; model {model.name!r} has none")
    if model.C is None:
        raise ValueError(f"H-infinity design needs output matrices C_i; model {model.name!r} has none")
    gamma2 = _level("gamma2", gamma2)
    robust = model_terms(model, "Theorem 4.4 (eq. 4.34-4.35)", robust=robust, output_channel=True)
    n, m, r, nw, q = model.n_states, model.n_inputs, model.n_rules, model.n_disturbances, model.C.shape[1]
    Q = weight("Q", Q, q)
    Sq = psd_sqrt(Q)
    robust_x = robust and model.norm_bounded is not None          # [dA dB] = M F [N1 N2] (4.33)
    robust_y = robust and model.output_uncertainty is not None    # [dC dDu dDw] = M_y F_y N_y (2.4)
    robust_s = robust and model.state_channel_uncertainty is not None   # [dA dB dB_w] = M_s F_s N_s (2.4)
    theorem = "Theorem 4.4 (eq. 4.34-4.35)"
    if model.has_output_channel:
        theorem += " with the output channel of eq. 1.1/2.4"
    if model.state_channel_uncertainty is not None:
        theorem += (" and" if model.has_output_channel else " with") + " the dB_w channel of eq. 1.1/2.4"
    if robust and uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    prob = LMIProblem(theorem, scale=problem_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    W = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    g2 = prob.scalar("gamma2") if gamma2 is None else gamma2
    eps = epsilon_vars(prob, model, per_rule=False, eq="(4.34)") if robust_x else []
    eps_y = output_epsilon_vars(prob, model, eq="(4.34) output channel") if robust_y else []
    eps_s = state_channel_epsilon_vars(prob, model, eq="(4.34) state channel") if robust_s else []

    def phi(i, j):
        H = he(model.A[i] @ Y + model.B[i] @ W[j])
        extra = []
        if robust_s:
            add_s, extra = state_channel_rows(model, i, eps_s, Y, W[j])
            H = H + add_s
        Cz = model.C[i] @ Y if model.Du is None else model.C[i] @ Y + model.Du[i] @ W[j]
        Dz = None if model.Dw is None else Sq @ model.Dw[i]
        Zz = -np.eye(q)
        if robust_y:
            add, rows_y = output_uncertainty_rows(model, i, eps_y, Y, W[j], Sq)
            Zz = Zz + add
            extra = extra + rows_y
        rows = [[H], [model.D[i].T, -g2 * np.eye(nw)], [Sq @ Cz, Dz, Zz]]
        if robust_x:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            v = uncertain_phi(rows, model, i, eps, Y, W[j])
        elif robust_y or robust_s:
            v = UncertainPhi([list(rw) for rw in rows], [])
        else:
            return assemble(rows)
        v.rows.extend(extra)
        return v

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="(4.34) phi_ii < 0",
                   eq_ij="(4.35) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", pairs=model.rule_base.coactive_pairs(),
                   uncertainty_pairs=uncertainty_pairs)
    if gain_limits is not None:
        gain_limit(prob, Y, W, *gain_limits, eq="(4.77)-(4.78)")
    if gamma2 is None:
        prob.lmi("gamma^2 > 0", "gamma2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    g2v = float(sol["gamma2"]) if gamma2 is None else gamma2
    lyap = {}
    if robust_y:
        lyap["eps_y"] = np.array([float(sol[f"eps_y_{l + 1}"]) for l in range(len(eps_y))])
    if robust_s:
        lyap["eps_s"] = np.array([float(sol[f"eps_s_{l + 1}"]) for l in range(len(eps_s))])
    return _with_gain_norm(finish(sol, model, theorem=theorem, method="hinf",
                  bound={"kind": "gamma2", "value": g2v, "minimized": gamma2 is None, "search": sol.info.status},
                  params={"Q": Q, "gamma2": gamma2, "robust": robust, "relaxation": relaxation,
                          "gain_limits": gain_limits, **_pairs_param(robust, uncertainty_pairs)},
                  eps=epsilon_names(model, False) if robust_x else [], lyapunov=lyap or None))


def hinf_tracking(model: TSModel, Ar, Q, *, Dr=None, rho2: float | None = None, robust: bool | None = None,
                  relaxation: str = "tuan", gain_limits=None, solver: str = "auto",
                  margin: float = 1e-6, uncertainty_pairs: str = "sound", feedforward: bool = False,
                  reference=None, xr0=None, t_final: float | None = None) -> DesignResult:
    """Theorem 4.6: robust H-infinity tracking (fixed Lyapunov), minimum rho^2 unless given.

    Thesis Theorem 4.6 (eq. 4.55-4.56, module docstring): for the reference model
    x_r' = A_r x_r + D_r r (4.48) and the law u = sum mu_j (K1_j e + K2_j x_r), e = x - x_r (4.52),
    the conditions on the augmented system x_tilde = (e, x_r) (4.54) certify
    ``int e'Qe dt <= rho^2 int (w'w + r'r) dt`` from zero initial state (4.50).

    ``feedforward``: the two-DOF law u = sum mu_j K_j e + u_ff with the model-matching feed-forward
    (an addition, ``lmi.feedforward``): Theorem 4.4 on the error system, ``int e'Qe <= rho^2 int w'w``
    from e(0) = 0 (r is cancelled); ``reference``, ``xr0``, ``t_final`` give the feed-forward budget.

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules) with disturbance matrices D_i; optional
        norm-bounded uncertainty (4.33).  Affine terms and descriptor matrices are refused.
    Ar : array_like
        The reference-model matrix A_r (n, n) of (4.48), Hurwitz.
    Q : float or array_like
        The tracking-error weight of (4.50), n x n positive definite (scalar: a multiple of I);
        it enters as the Schur row Q^(1/2) [I 0] Y.
    Dr : array_like, optional
        D_r (n, n_r) of (4.48): the channels through which r drives x_r (default I_n).  Only the
        channels that carry r belong here: a zero channel counts as a disturbance and raises rho^2.
    rho2 : float, optional
        A given level rho^2 > 0; default None minimizes rho^2.
    robust : bool, optional
        None (default): the eps_il rows of (4.55) (one eps per rule) when the model has norm-bounded
        uncertainty; False: the nominal model.
    relaxation : str, optional
        Double-sum relaxation; default "tuan" (Lemma A.1, eq. 4.56).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1 (eq. 4.79-4.80) on Y and X_j = [X1_j, X2_j].
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    margin : float, optional
        Relative strictness margin of the strict LMIs.
    uncertainty_pairs : {"sound", "thesis"}, optional
        Pair form of the S-procedure rows (as in ``hinf_stabilize``).
    feedforward : bool, optional
        False (default): Theorem 4.6.  True: the two-DOF form above (needs B_i-matched reference
        dynamics, ``feedforward.check_matched``).
    reference : callable, optional
        t -> r(t) for the feed-forward budget (``feedforward=True`` only).
    xr0 : array_like, optional
        x_r(0) (n,) of the reference trajectory for the feed-forward budget (default 0).
    t_final : float, optional
        The horizon [s] over which the feed-forward bound is sampled.

    Returns
    -------
    DesignResult
        ``method="hinf-tracking"``, law ``"tracking_e"`` (eq. 4.52): ``gains["K1"]`` (r, m, n) on
        e and ``gains["K2"]`` (r, m, n) on x_r; ``lyapunov["P"]`` (2n, 2n) on (e, x_r) and
        ``lyapunov["eps"]`` (r, number of uncertainty terms) when robust; ``bound`` of kind
        ``"rho2"``: ``value``, ``minimized``, ``search``, ``gain_norm`` = max_j
        ``||[K1_j, K2_j]||_2``.  With ``feedforward``: law ``"two_dof"``, ``gains["K"]`` and the
        feed-forward bounds in ``bound`` (``lmi.feedforward``).

    Raises
    ------
    InfeasibleDesign
        No design reaches the given ``rho2`` (with the checked Farkas certificate).
    NotVerified
        The returned point fails the numpy check and no infeasibility certificate passed.
    ValueError
        A model without D_i, A_r not Hurwitz or of the wrong size, D_r without n rows, a bad Q,
        a non-positive ``rho2``, or an affine or descriptor model.

    Examples
    --------
    The pendulum of eq. (4.81) tracking the reference model of eq. (4.82), r on x_r,2:

    >>> import numpy as np
    >>> from tsfuzzy import get_model, hinf_tracking
    >>> Ar, Dr = np.array([[0.0, 1.0], [-4.0, -3.0]]), np.array([[0.0], [1.0]])
    >>> d = hinf_tracking(get_model("pendulum_2rule"), Ar, 100.0, Dr=Dr, gain_limits=(0.001, 10))
    >>> d.verified, d.law, d.gains["K1"].shape, d.gains["K2"].shape, d.lyapunov["P"].shape
    (True, 'tracking_e', (2, 1, 2), (2, 1, 2), (4, 4))
    >>> d.bound["kind"], round(d.bound["value"], 3)
    ('rho2', 0.029)
    """
    _pairs_arg(uncertainty_pairs)
    if feedforward:
        from .feedforward import check_matched, error_output_model, with_feedforward

        check_matched(model, Ar, Dr, "Theorem 4.6 with the feed-forward")
        if model.D is None:
            raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {model.name!r} has none")
        base = hinf_stabilize(error_output_model(model), Q, gamma2=rho2, robust=robust, relaxation=relaxation,
                              gain_limits=gain_limits, solver=solver, margin=margin,
                              uncertainty_pairs=uncertainty_pairs)
        base.bound["kind"] = "rho2"
        d = with_feedforward(base, model, Ar, reference=reference, Dr=Dr, xr0=xr0, t_final=t_final)
        d.method = "hinf-tracking"
        return d
    if model.D is None:
        raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {model.name!r} has none")
    rho2 = _level("rho2", rho2)
    robust = model_terms(model, "Theorem 4.6 (eq. 4.55-4.56)", robust=robust)
    n, m, r, nw = model.n_states, model.n_inputs, model.n_rules, model.n_disturbances
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    if Dr.shape[0] != n:
        raise ValueError(f"D_r must have {n} rows, got shape {Dr.shape}")
    nr = Dr.shape[1]
    Q = weight("Q", Q, n)
    Sq = psd_sqrt(Q)
    Ax, Bx, _ = tracking_augmentation(model, Ar)
    N = 2 * n
    Dx = np.zeros((r, N, nw + nr))
    Dx[:, :n, :nw] = model.D
    Dx[:, :n, nw:] = -Dr
    Dx[:, n:, nw:] = Dr
    theorem = "Theorem 4.6 (eq. 4.55-4.56)"
    if robust and uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    prob = LMIProblem(theorem, scale=problem_scale(model, Ar), margin=margin)
    Y = prob.sym("Y", N)
    X = [prob.var(f"X{j + 1}", (m, N)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    p2 = prob.scalar("rho2") if rho2 is None else rho2
    eps = epsilon_vars(prob, model, per_rule=True, eq="(4.55)") if robust else None
    Ie = np.hstack([np.eye(n), np.zeros((n, n))])

    def phi(i, j):
        H = he(Ax[i] @ Y + Bx[i] @ X[j])
        rows = [[H], [Dx[i].T, -p2 * np.eye(nw + nr)], [Sq @ Ie @ Y, None, -np.eye(n)]]
        if robust:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            return uncertain_phi(rows, model, i, eps[i], Y, X[j], n_aug=N, repeat_n1=True)
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="(4.55) phi_ii < 0",
                   eq_ij="(4.56) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", pairs=model.rule_base.coactive_pairs(),
                   uncertainty_pairs=uncertainty_pairs)
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits, eq="(4.79)-(4.80)")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[p2]], sense=">")
        prob.minimize(p2)
    sol = prob.solve(solver)
    p2v = float(sol["rho2"]) if rho2 is None else rho2
    return _with_gain_norm(finish(sol, model, theorem=theorem, method="hinf-tracking", law="tracking_e",
                  coords="e_xr", bound={"kind": "rho2", "value": p2v, "minimized": rho2 is None,
                                        "search": sol.info.status},
                  params={"Q": Q, "Ar": Ar, "Dr": Dr, "rho2": rho2, "robust": robust,
                          "relaxation": relaxation, "gain_limits": gain_limits,
                          **_pairs_param(robust, uncertainty_pairs)},
                  eps=epsilon_names(model, True) if robust else None))


# ------------------------------------------------------------------ design records (lmi.registry)
from .registry import COMMON, Theorem, register  # noqa: E402


def _q_weight(inp):
    return 1.0 if inp.get("Q") is None else inp.get("Q")


def _tracking_call(inp):
    ref, n = inp.reference, inp.model.n_states
    kw = {**inp.common(), **inp.kwargs("rho2")}
    if inp.get("feedforward"):
        Dr = ref.input_matrix()
        r = ref.signal()
        kw.update(feedforward=True, reference=None if r is None else (lambda t: r(t)), xr0=ref.initial(inp.get("xr0")),
                  t_final=inp.get("tf"))
        return hinf_tracking(inp.model, ref.A_r, np.eye(n) if inp.get("Q") is None else inp.get("Q"),
                             Dr=None if ref.D_r is None else Dr, **kw)
    return hinf_tracking(inp.model, ref.A_r, np.eye(n) if inp.get("Q") is None else inp.get("Q"),
                         Dr=ref.input_matrix(), **kw)


register(Theorem(
    method="hinf", function=hinf_stabilize, bound="gamma2", law="regulation",
    cite="thesis Thm 4.4 (eq. 4.34-4.35); with the output channel of eq. (1.1)/(2.4) (Du, Dw, M_y F_y N_y): "
         "derived here (S-procedure, one eps_y per output term)",
    summary="robust H-infinity stabilization, min gamma^2 (or --gamma2); y with feed-through and output uncertainty",
    flags=("Q", "gamma2", *COMMON), output_sized=("Q",),
    call=lambda inp: hinf_stabilize(inp.model, _q_weight(inp), **inp.common(), **inp.kwargs("gamma2"))))
register(Theorem(
    method="hinf-tracking", function=hinf_tracking, bound="rho2", law="tracking_e",
    cite="thesis Thm 4.6 (eq. 4.55-4.56); the feed-forward form: an addition",
    summary="robust H-infinity tracking, min rho^2 (or --rho2); D_r from the preset's non-zero channels",
    flags=("Q", "rho2", "feedforward", "xr0", "tf", *COMMON), needs=("reference",), call=_tracking_call))
