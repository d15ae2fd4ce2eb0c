"""Guaranteed-cost tracking: thesis Theorem 3.2 (eq. 3.23-3.26) and robust Theorem 3.4
(eq. 3.44-3.47).

Plant (3.8)/(3.2), reference model xr' = A_r xr + r(t) (3.4), control law
u = sum_j mu_j (K1_j x + K2_j xr) (3.10), cost J = int_0^tf e'Qe + u'Ru dt (3.6).  The
theorems minimize alpha + a^2 int_0^tf r'r dt subject to

    Phi_ij = [[H_ij, *, *], [W, -Q^-1, *], [X_j, 0, -R^-1]] (< 0, relaxed by Lemma A.1)
    H_ij = Y A_bar_i^T + X_j^T B_bar_i^T + (*) + I/a^2  (+ M_i eps_i M_i^T for Thm 3.4)
    [[-alpha, x_bar(0)^T], [x_bar(0), -Y]] < 0                                   (3.26)

and certify J <= J0 = x_bar(0)' P x_bar(0) + a^2 int r'r dt < alpha + a^2 int r'r dt (3.30).

The transcription here is the same feasible set, written so that it is well conditioned:
* error coordinates xi = (e, xr) = T x_bar (a congruence by T = [[I, -I], [0, I]]):
  A_xi = [[A, A - A_r], [0, A_r]], W = [I 0] Y_xi, x_bar(0) -> xi(0) = (e(0), xr(0));
* Schur blocks [Q^(1/2) W, -I] and [R^(1/2) X_j, -I] instead of -Q^-1, -R^-1;
* 1/a^2 as the variable g (so H_ij = He(...) + g T T^T, T T^T being the image of I under the
  congruence) and a^2 <= t through [[t, 1], [1, g]] >= 0: the objective alpha + t int r'r is
  linear and every Phi_ij stays (2n + n + m)-square as in the thesis;
* Q and R normalized by s = max(lambda_max(Q), lambda_max(R)) (the optimal gains do not
  change; alpha, a^2, P, J0 scale by s and are reported in the original units).

Input bounds (``u_max``; both forms are additions to the thesis, not its equations), so that
actuator limits are never reached and the certificate's hypotheses hold:

* ``u_bound="horizon"``: |u_k(t)| <= u_max_k for 0 <= t <= tf.  The LMIs give
  V' <= -e'Qe - u'Ru + a^2 r'r with V = xi' P xi (proof of Thm 3.2, eq. 3.13-3.17), hence for
  t <= tf  V(xi(t)) <= V(xi(0)) + a^2 int_0^tf r'r <= alpha + a^2 int_0^tf r'r =: level (the
  J0-type bound; (3.26) gives V(xi(0)) <= alpha).  On the ellipsoid xi' P xi <= L (L >= level)
  |u_k| = |sum_j mu_j K_jk xi| <= max_j sqrt(L K_jk P^-1 K_jk'), and with P = s Y^-1, K_j = X_j Y^-1
  and l = L / s this is <= u_max_k iff  [[u_max_k^2 / l, X_jk], [X_jk', Y]] >= 0  (X_jk the k-th
  row of X_j), imposed per rule j and input channel k together with alpha + t int r'r <= l.
  The product of l and (X, Y) is not jointly convex, so l is searched: ``u_level`` fixes L
  (original units); otherwise L runs over J0_free * 2^k (J0_free the bound without input
  limits, ``u_search`` steps) and the smallest feasible L is refined by bisection (5 steps).
  The bound assumes the trajectory stays in the model's domain (where the T-S model holds).
* ``u_bound="invariant"``: the standard invariant-ellipsoid bound, horizon-free: for every
  reference input with r(t)' r(t) <= ``r_peak`` (all t >= 0), with l = L / s, D_r = T [0; I] (the
  reference channel in xi coordinates) and lambda = ``inv_rate``,

      Psi_ij = [[He(A_xi_i Y + B_xi_i X_j) + lambda Y, D_r], [D_r', -(lambda l / r_peak) I]] < 0
               (relaxed over (i, j) like (3.24)-(3.25), same relaxation and pairs),
      [[l, xi(0)'], [xi(0), Y]] >= 0,
      [[u_max_k^2 / l, X_jk], [X_jk', Y]] > 0              (every rule j, input k),
      l c_i' Y c_i <= d_i^2                                (every bounded state |x_i| <= d_i),

  where c_i picks x_i = e_i + x_r,i and d_i = min(-lo_i, hi_i) of the model's domain box.  The
  first gives, for V_l = xi' Y^-1 xi (congruence by diag(Y^-1, I)),
  V_l' <= -lambda V_l + (lambda l / r_peak) r'r <= -lambda (V_l - l), so the ellipsoid
  E_l = {xi' Y^-1 xi <= l} = {xi' P xi <= L} is invariant; the second puts xi(0) in it; on E_l
  |u_k| = |sum_j mu_j K_jk xi| <= max_j sqrt(l K_jk Y K_jk') <= u_max_k and |x_i| <= sqrt(l c_i' Y c_i)
  <= d_i.  So for all t >= 0 the input never reaches its limits and the state never leaves the
  model's domain -- on the T-S model (the plant it is an approximation of needs margin; the
  testbed measures both).  The same (Y, X_j) carry the thesis's cost LMIs, so J <= J0 as in
  Theorem 3.2.  l and lambda enter products with the variables: lambda is fixed (``inv_rate``),
  l is searched as for "horizon" but from below (L = x0'Px0 of the unconstrained design x 2^k, then
  ``u_refine`` bisection steps) or fixed by ``u_level``.  Robust designs are refused in this form.

:func:`guaranteed_cost_tracking` runs in named steps: ``_setup`` (checks and the transcription's
constants), ``_build`` (the LMI problem at an input-bound level), ``_solve_levels`` (the level
search) and ``_result`` (the certificate in original units).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import quad

from tsfuzzy.models.ts_model import TSModel

from .blocks import (
    UncertainPhi,
    epsilon_names,
    epsilon_vars,
    gain_limit,
    hurwitz,
    model_terms,
    psd_sqrt,
    tracking_augmentation,
    uncertain_phi,
    uncertainty_terms,
    weight,
)
from .core import InfeasibleDesign, LMIError, LMIProblem, assemble, he, problem_scale
from .relax import UNCERTAINTY_PAIRS, add_double_sum
from .result import DesignResult, finish

__all__ = ["guaranteed_cost_tracking", "reference_energy", "guaranteed_cost_of_gains", "GainCostBound"]

#: Suggested ``center`` for designs that go to physics: the guaranteed-cost bound is flat in most
#: directions of the gains, so the exact optimum lies on a face whose gains can be fragile (on MuJoCo
#: the Sec. 3.5.1 loop under the 25/15 N m torque limits then leaves the model's domain by 1-3 mrad);
#: a central point certifying J0 within this fraction of the minimum does not
#: (``LMIProblem.solve(center=...)``, one more solve).  ``controllers.examples`` uses it.
CENTER = 1e-5


def reference_energy(r, tf: float, t0: float = 0.0) -> float:
    """int_t0^tf r(t)' r(t) dt for a callable r(t) -> vector (adaptive quadrature)."""
    if not tf > t0:
        raise ValueError(f"tf must exceed t0, got tf={tf!r}, t0={t0!r}")
    val, err = quad(lambda t: float(np.dot(np.ravel(r(t)), np.ravel(r(t)))), t0, tf, limit=500)
    return float(val)


def _u_max(u_max, m: int):
    if u_max is None:
        return None
    u = np.atleast_1d(np.asarray(u_max, dtype=float)).reshape(-1)
    if u.size == 1 and m > 1:
        u = np.repeat(u, m)
    if u.size != m or not np.all(np.isfinite(u)) or not np.all(u > 0):
        raise ValueError(f"u_max must be {m} positive finite bounds (one per input), got {np.ravel(u_max).tolist()}")
    return u


def _domain_rows(model: TSModel) -> list:
    """(i, c_i (1, 2n), d_i) for every state the model's domain bounds: x_i = c_i xi with xi = (e, x_r),
    |x_i| <= d_i = min(-lo_i, hi_i) (a centred ellipsoid fits only the symmetric part of the box)."""
    dom = model.domain
    if dom is None or dom.state is None:
        return []
    n = model.n_states
    rows = []
    for i, (lo, hi) in enumerate(dom.state):
        d = min(-float(lo), float(hi))
        if not np.isfinite(d):
            continue
        if d <= 0:
            raise ValueError(f"model {model.name!r}: the domain of x{i + 1} [{lo}, {hi}] does not contain 0; "
                             "the invariant input bound needs the origin inside the domain")
        c = np.zeros((1, 2 * n))
        c[0, i] = c[0, n + i] = 1.0
        rows.append((i, c, d))
    return rows


def guaranteed_cost_tracking(model: TSModel, Q, R, Ar, x0, xr0, r_energy: float, *,
                             robust: bool | None = None, relaxation: str = "tuan",
                             reference_channel: str = "thesis", gain_limits: tuple[float, float] | None = None,
                             u_max=None, u_level: float | None = None, u_search: int = 12,
                             u_bound: str = "horizon", r_peak: float | None = None, inv_rate: float = 3.0,
                             u_refine: int = 5, center: float | None = None, solver: str = "auto",
                             margin: float = 1e-6, uncertainty_pairs: str = "sound", feedforward: bool = False,
                             reference=None, t_final: float | None = None,
                             initial_vertices=None) -> DesignResult:
    """Theorem 3.2 (nominal) or 3.4 (robust, norm-bounded uncertainty) guaranteed-cost tracking.

    Parameters
    ----------
    model : T-S model (n states, m inputs); for ``robust`` it needs ``norm_bounded``.  Models with
        affine terms a0 or descriptor matrices E are refused (ValueError).
    Q, R : weights of the cost (3.6), n x n and m x m (scalars are multiples of I).
    Ar : reference-model matrix (Hurwitz), eq. (3.4).
    x0, xr0 : initial plant and reference states (the bound depends on them, Remark 3.1).
    r_energy : int_0^tf r'r dt of the reference input over the horizon (see ``reference_energy``).
    robust : Theorem 3.4 if True; default True when the model carries norm-bounded uncertainty;
        ``robust=False`` designs for the nominal model of an uncertain one (recorded in ``params``).
    relaxation : double-sum relaxation (see ``relax``); the thesis uses Lemma A.1 ("tuan").
    reference_channel : "thesis" keeps the I/a^2 of eq. (3.13) on all 2n augmented states;
        "reference" uses only the reference-input channel [0; I] (tighter, same proof).
    gain_limits : optional (a1, a2) of Remark 4.1.
    u_max : optional input bounds (m,) [input units], an addition to the thesis: ``|u_k| <= u_max_k``
        over the horizon or on an invariant set (module docstring, "Input bounds").
    u_bound : "horizon" (``|u_k| <= u_max_k`` for 0 <= t <= tf) or "invariant" (for all t >= 0, and the
        state inside the model's domain box), both in the module docstring.
    r_peak : sup_t r(t)' r(t) of the reference input (needed by ``u_bound="invariant"``; 64 for eq. 3.55).
    inv_rate : lambda of the invariance condition (``u_bound="invariant"``), > 0.
    u_search : doubling steps of the level search (L = start * 2^k, k < u_search).
    u_refine : bisection steps of the level search (default 5).
    u_level : the level L of the input-bound ellipsoid (original units of J0), skipping the search.
    center : None (default) returns the minimizer of the thesis's objective alpha + a^2 int r'r;
        a fraction (e.g. ``CENTER`` = 1e-5) returns instead a central point of {LMIs, J0 <= J0_min
        (1 + center)} -- an addition to the thesis, one more solve, recorded in ``params`` -- whose gains
        are less fragile on physics (see ``CENTER``).
    uncertainty_pairs : "sound" (default) or the printed pair form "thesis" of the robust pair
        conditions (``relax.add_double_sum``; Theorem 3.4 only).
    initial_vertices : optional (k, 2n) array of further initial pairs x_bar(0) = (x(0), x_r(0)).  Remark 3.1:
        the design depends on the initial state through alpha >= x_bar0' P x_bar0 (3.26); imposing (3.26) at
        every vertex makes alpha (hence J0) hold for every initial state in the convex hull of the vertices and
        (x0, xr0) -- the quadratic is convex, so its maximum over the hull is at a vertex -- one design for an
        unknown initial state in a polytope (an addition to the thesis; ``bound["x0_P_x0"]`` is then the max).
    feedforward : the two-DOF law u = sum mu_j K_j e + u_ff with the model-matching feed-forward (an
        addition, ``lmi.feedforward``): the theorem on the error system, J = int e'Qe + v'Rv <=
        e(0)'P e(0) for the feedback part v (``r_energy`` unused); ``reference`` r(t) and ``t_final``
        give the feed-forward budget along the reference (``bound["u_ff_max"]``, ``u_fb_max``).

    Returns
    -------
    DesignResult: law ``tracking_x`` (eq. 3.10; ``two_dof`` with ``feedforward``), gains K1, K2 (K),
    ``lyapunov["P"]`` on (x, x_r) (on e), bound of kind ``"J0"``.

    Examples
    --------
    The thesis's 9-rule example: ``controllers.examples.design_manipulator_gc``.
    """
    if feedforward:
        if initial_vertices is not None:
            raise ValueError("initial_vertices (Remark 3.1) are not part of the feed-forward form: its bound is "
                             "e(0)'P e(0) for the one e(0) = x0 - xr0")
        return _with_feedforward(model, Q, R, Ar, x0, xr0, robust=robust, relaxation=relaxation,
                                 gain_limits=gain_limits, u_max=u_max, solver=solver, margin=margin,
                                 reference=reference, t_final=t_final)
    st = _setup(model, Q, R, Ar, x0, xr0, r_energy, robust=robust, relaxation=relaxation,
                reference_channel=reference_channel, gain_limits=gain_limits, u_max=u_max, u_level=u_level,
                u_search=u_search, u_bound=u_bound, r_peak=r_peak, inv_rate=inv_rate, u_refine=u_refine,
                margin=margin)
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    st.uncertainty_pairs = uncertainty_pairs
    if initial_vertices is not None:
        V = np.atleast_2d(np.asarray(initial_vertices, dtype=float))
        if V.ndim != 2 or V.shape[1] != 2 * model.n_states or not np.all(np.isfinite(V)):
            raise ValueError(f"initial_vertices must be a finite (k, {2 * model.n_states}) array of (x(0), x_r(0)) "
                             f"pairs, got shape {V.shape}")
        st.xbar0_extra = V
        st.xi0_extra = V @ st.T.T
    if st.robust and uncertainty_pairs == "thesis":
        st.theorem += ", printed pair form"
    sol, level, search = _solve_levels(st, solver, center, u_level, u_search, u_refine)
    return _result(st, sol, level, search, center)


@dataclass
class _Setup:
    """The checked inputs of :func:`guaranteed_cost_tracking` and the constants of its transcription
    (module docstring): xi = (e, x_r) coordinates, the cost normalization s and the Schur factors."""
    model: TSModel
    Q: np.ndarray
    R: np.ndarray
    Ar: np.ndarray
    x0: np.ndarray
    xr0: np.ndarray
    r_energy: float
    robust: bool
    relaxation: str
    reference_channel: str
    gain_limits: tuple | None
    umax: np.ndarray | None
    u_bound: str
    invariant: bool
    r_peak: float | None
    inv_rate: float
    margin: float
    theorem: str
    eqs: tuple                # (eq_ii, eq_ij, eq_x0) labels
    s: float                  # cost normalization max(lambda_max(Q), lambda_max(R))
    Sq: np.ndarray
    Sr: np.ndarray
    Ax: np.ndarray
    Bx: np.ndarray
    T: np.ndarray
    D: np.ndarray             # the I/a^2 channel (all of xi, or the reference input's)
    xi0: np.ndarray
    Dr: np.ndarray            # r enters xi' = A_xi xi + B_xi u + D_r r
    dom_rows: list
    uncertainty_pairs: str = "sound"  # relax.add_double_sum (Theorem 3.4)
    xi0_extra: np.ndarray | None = None      # Remark 3.1: further initial vertices (xi coordinates)
    xbar0_extra: np.ndarray | None = None    # the same in x_bar = (x, x_r) coordinates

    def xi0_all(self) -> list:
        """xi(0) and the further initial vertices (Remark 3.1)."""
        return [self.xi0] + ([] if self.xi0_extra is None else list(self.xi0_extra))


def _with_feedforward(model, Q, R, Ar, x0, xr0, *, robust, relaxation, gain_limits, u_max, solver, margin,
                      reference, t_final):
    """Theorem 3.2 / 3.4 with the feed-forward: quadratic-cost regulation of e from e(0) = x0 - xr0."""
    from .feedforward import check_matched, with_feedforward
    from .stability import quadratic_cost_regulation

    theorem = "guaranteed-cost tracking with the feed-forward"
    if u_max is not None:
        raise ValueError(f"{theorem}: input bounds with the feed-forward are the saturated_tracking theorem's "
                         "(it also allows saturation)")
    check_matched(model, Ar, None, theorem)
    n = model.n_states
    x0_ = np.asarray(x0, dtype=float).reshape(n)
    xr0_ = np.asarray(xr0, dtype=float).reshape(n)
    base = quadratic_cost_regulation(model, Q, R, x0_ - xr0_, robust=robust, relaxation=relaxation,
                                     gain_limits=gain_limits, solver=solver, margin=margin)
    d = with_feedforward(base, model, Ar, reference=reference, xr0=xr0_, x0=x0_, t_final=t_final)
    d.method = "guaranteed-cost"
    return d


def _setup(model, Q, R, Ar, x0, xr0, r_energy, *, robust, relaxation, reference_channel, gain_limits, u_max,
           u_level, u_search, u_bound, r_peak, inv_rate, u_refine, margin) -> _Setup:
    """Check the arguments of :func:`guaranteed_cost_tracking` (ValueError naming the value) and
    compute the constants of the transcription."""
    n, m = model.n_states, model.n_inputs
    if robust is None and model.norm_bounded is None and model.parametric is not None:
        raise ValueError(f"Theorem 3.4 needs norm-bounded uncertainty; model {model.name!r} has only parametric "
                         "uncertainty (convert it with parametric_to_norm_bounded, or pass robust=False)")
    robust = model_terms(model, "Theorem 3.2/3.4 guaranteed-cost tracking", robust=robust)
    Q = weight("Q", Q, n)
    R = weight("R", R, m)
    Ar = hurwitz("A_r", Ar, n)
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    xr0 = np.asarray(xr0, dtype=float).reshape(-1)
    if x0.size != n or xr0.size != n:
        raise ValueError(f"x0 and xr0 must have {n} entries, got {x0.size} and {xr0.size}")
    if not (np.isfinite(r_energy) and r_energy >= 0):
        raise ValueError(f"r_energy must be a non-negative number, got {r_energy!r}")
    if reference_channel not in ("thesis", "reference"):
        raise ValueError(f"reference_channel must be 'thesis' or 'reference', got {reference_channel!r}")
    umax = _u_max(u_max, m)
    if u_level is not None and (umax is None or not (np.isfinite(u_level) and u_level > 0)):
        raise ValueError(f"u_level needs u_max and must be a positive number, got {u_level!r}")
    if not (isinstance(u_search, int) and u_search >= 1):
        raise ValueError(f"u_search must be a positive integer, got {u_search!r}")
    if not (isinstance(u_refine, int) and u_refine >= 0):
        raise ValueError(f"u_refine must be a non-negative integer, got {u_refine!r}")
    if u_bound not in ("horizon", "invariant"):
        raise ValueError(f"u_bound must be 'horizon' or 'invariant', got {u_bound!r}")
    invariant = umax is not None and u_bound == "invariant"
    if invariant:
        if r_peak is None or not (np.isfinite(r_peak) and r_peak > 0):
            raise ValueError(f"u_bound='invariant' needs r_peak = sup r(t)'r(t) > 0, got {r_peak!r}")
        if not (np.isfinite(inv_rate) and inv_rate > 0):
            raise ValueError(f"inv_rate must be a positive number, got {inv_rate!r}")
        if robust:
            raise ValueError("u_bound='invariant' is for the nominal Theorem 3.2 (pass robust=False)")
    theorem = "Theorem 3.4 (eq. 3.44-3.47)" if robust else "Theorem 3.2 (eq. 3.23-3.26)"
    eqs = (("(3.45) phi_ii < 0", "(3.46) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", "(3.47)")
           if robust else ("(3.24) phi_ii < 0", "(3.25) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", "(3.26)"))

    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))
    Sq, Sr = psd_sqrt(Q / s), psd_sqrt(R / s)
    Ax, Bx, T = tracking_augmentation(model, Ar)
    D = T if reference_channel == "thesis" else T @ np.vstack([np.zeros((n, n)), np.eye(n)])
    xi0 = T @ np.concatenate([x0, xr0])
    Dr = T @ np.vstack([np.zeros((n, n)), np.eye(n)])
    dom_rows = _domain_rows(model) if invariant else []
    return _Setup(model, Q, R, Ar, x0, xr0, r_energy, robust, relaxation, reference_channel, gain_limits, umax,
                  u_bound, invariant, r_peak, inv_rate, margin, theorem, eqs, s, Sq, Sr, Ax, Bx, T, D, xi0, Dr,
                  dom_rows)


def _build(st: _Setup, level) -> LMIProblem:
    """The LMI problem of :func:`guaranteed_cost_tracking`: the thesis's conditions, and at an
    input-bound ``level`` L (None: none) the horizon or invariant-set input bounds (module docstring)."""
    model, r_energy, umax, invariant = st.model, st.r_energy, st.umax, st.invariant
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    N = 2 * n
    Ax, Bx, s, Dr = st.Ax, st.Bx, st.s, st.Dr
    eq_ii, eq_ij, eq_x0 = st.eqs
    Ie = np.hstack([np.eye(n), np.zeros((n, n))])
    DDt = st.D @ st.D.T
    Em = np.eye(m)
    theorem = st.theorem
    name = theorem if level is None else theorem + (" with input bounds |u_k| <= u_max_k on an invariant set "
                                                    "(addition)" if invariant else
                                                    " with input bounds |u_k| <= u_max_k (addition)")
    prob = LMIProblem(name, scale=problem_scale(model, st.Ar), margin=st.margin)
    Y = prob.sym("Y", N)
    X = [prob.var(f"X{j + 1}", (m, N)) for j in range(r)]
    g = prob.scalar("inv_a2")      # 1/a^2
    t = prob.scalar("a2_bound")    # t >= a^2
    alpha = prob.scalar("alpha")
    prob.lmi("Y > 0", "Y", Y, sense=">")
    # epigraph of the objective (t >= a^2 = 1/g), strict so that it passes the numpy check; the
    # certificate uses a^2 = 1/g itself
    prob.lmi("[[t, 1], [1, 1/a^2]] > 0 (objective epigraph t >= a^2)", "t", [[t], [1.0, g]], sense=">")
    prob.lmi("1/a^2 > 0", "inv_a2", [[g]], sense=">")
    robust = st.robust
    eps = epsilon_vars(prob, model, per_rule=True, eq="(3.45)") if robust else None

    def phi(i, j):
        H = he(Ax[i] @ Y + Bx[i] @ X[j]) + g * DDt
        rows = [[H], [st.Sq @ Ie @ Y, -np.eye(n)], [st.Sr @ X[j], None, -np.eye(m)]]
        if robust:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            return uncertain_phi(rows, model, i, eps[i], Y, X[j], n_aug=N, repeat_n1=True)
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=st.relaxation, eq_ii=eq_ii, eq_ij=eq_ij,
                   pairs=model.rule_base.coactive_pairs(), uncertainty_pairs=st.uncertainty_pairs)
    for k, v0 in enumerate(st.xi0_all()):
        prob.lmi(f"{eq_x0} [[-alpha, x0'], [x0, -Y]] < 0", "x0" if k == 0 else f"x0 vertex {k}",
                 [[-alpha * np.ones((1, 1))], [v0.reshape(-1, 1), -Y]], sense="<")
    if st.gain_limits is not None:
        gain_limit(prob, Y, X, *st.gain_limits, eq="(4.79)-(4.80)")
    if level is not None and invariant:
        lv = level / s
        qd = Dr.shape[1]
        inv_rate, r_peak = st.inv_rate, st.r_peak

        def psi(i, j):
            return assemble([[he(Ax[i] @ Y + Bx[i] @ X[j]) + inv_rate * Y],
                             [Dr.T, -(inv_rate * lv / r_peak) * np.eye(qd)]])

        add_double_sum(prob, r, psi, relaxation=st.relaxation, eq_ii="Psi_ii < 0 (invariant level set, addition)",
                       eq_ij="Psi_ii/(r-1) + (Psi_ij + Psi_ji)/2 < 0 (invariant level set, addition)",
                       pairs=model.rule_base.coactive_pairs())
        for k, v0 in enumerate(st.xi0_all()):
            prob.lmi("[[L/s, xi0'], [xi0, Y]] >= 0 (xi(0) in the invariant set)", "x0" if k == 0 else f"x0 vertex {k}",
                     [[lv * np.ones((1, 1))], [v0.reshape(-1, 1), Y]], sense=">=")
        for i, c_i, d_i in st.dom_rows:
            prob.lmi("L/s c_i'Y c_i <= d_i^2 (invariant set inside the domain)", f"x{i + 1}",
                     [[d_i ** 2 / lv - c_i @ Y @ c_i.T]], sense=">=")
    elif level is not None:
        lv = level / s
        prob.lmi("alpha + t int r'r <= L/s (input-bound level)", "level",
                 [[lv - alpha - t * r_energy]], sense=">=")
    if level is not None:
        for j in range(r):
            for k in range(m):
                prob.lmi("[[u_max_k^2 s/L, X_jk], [X_jk', Y]] > 0 (|u_k| <= u_max_k)", f"j={j + 1},k={k + 1}",
                         [[umax[k] ** 2 / lv * np.ones((1, 1))], [(Em[k:k + 1] @ X[j]).T, Y]], sense=">")
    prob.minimize(alpha + t * r_energy)
    return prob


def _solve_levels(st: _Setup, solver, center, u_level, u_search: int, u_refine: int):
    """(solution, level L or None, search record or None): one solve without input bounds or at
    ``u_level``, otherwise the level search of the module docstring (doubling from J0_free --
    horizon form -- or from x0'P x0 of the free design -- invariant form --, then bisection)."""
    s, r_energy, umax, invariant = st.s, st.r_energy, st.umax, st.invariant
    if umax is None:
        return _build(st, None).solve(solver, center=center), None, None
    if u_level is not None:
        level = float(u_level)
        return _build(st, level).solve(solver, center=center), level, None
    free = _build(st, None).solve(solver, center=center)
    J0_free = s * (float(free["alpha"]) + float(free["a2_bound"]) * r_energy)
    Yf = 0.5 * (free["Y"] + free["Y"].T)
    # horizon form: L >= J0 >= J0_free; invariant form: L >= xi0'P xi0, from the free design's value up
    start = max(s * float(v @ np.linalg.solve(Yf, v)) for v in st.xi0_all()) if invariant else J0_free
    probe_center = None if invariant else center     # invariant form: centre the chosen level only
    tried, sol, level, lo = [], None, None, None

    def probe(L):
        """The design at level L, or None when it fails (outcome recorded in ``tried``)."""
        try:
            cand = _build(st, L).solve(solver, center=probe_center)
        except LMIError as exc:
            tried.append((L, type(exc).__name__))
            return None
        tried.append((L, "feasible"))
        return cand

    for k in range(u_search):
        L = start * 2.0 ** k
        cand = probe(L)
        if cand is None:
            lo = L
            continue
        sol, level = cand, L
        break
    if sol is None:
        form = "invariant set" if invariant else "level set"
        raise InfeasibleDesign(st.theorem + " with input bounds", "infeasible",
                               [(f"|u_k| <= {umax.tolist()} on the {form} L in [{start:.4g}, "
                                 f"{start * 2.0 ** (u_search - 1):.4g}] ({'x0_P_x0' if invariant else 'J0_free'}"
                                 f" * 2^k; outcomes {sorted(set(o for _, o in tried))})", 1.0)])
    if lo is not None:
        hi = level
        for _ in range(u_refine):
            mid = float(np.sqrt(lo * hi))
            cand = probe(mid)
            if cand is None:
                lo = mid
                continue
            sol, level, hi = cand, mid, mid
    if invariant and center is not None:
        sol = _build(st, level).solve(solver, center=center)
    search = {"J0_free": J0_free, "start": start, "levels_tried": [[float(L), o] for L, o in tried]}
    return sol, level, search


def _result(st: _Setup, sol, level, search, center) -> DesignResult:
    """The :class:`DesignResult` of :func:`guaranteed_cost_tracking`: J0 = alpha + a^2 int r'r (3.30)
    in original units and, with input bounds, the certified |u_k| (and |x_i|) bounds a posteriori."""
    model, s, r_energy, umax, invariant = st.model, st.s, st.r_energy, st.umax, st.invariant
    r, m = model.n_rules, model.n_inputs
    a2 = s / float(sol["inv_a2"])
    alpha_v = s * float(sol["alpha"])
    xb0 = np.concatenate([st.x0, st.xr0])
    suffix = (" with invariant-set input and domain bounds (addition)" if invariant
              else " with input bounds (addition)")
    res = finish(sol, model, theorem=st.theorem if umax is None else st.theorem + suffix,
                 method="guaranteed-cost", law="tracking_x", coords="e_xr->x", P_scale=s, T=st.T,
                 lyapunov={"Y_xi": sol["Y"]}, eps=epsilon_names(model, True) if st.robust else None,
                 bound={}, params={})
    quad0 = float(xb0 @ res.lyapunov["P"] @ xb0)
    if st.xbar0_extra is not None:     # Remark 3.1: the largest over the initial vertices
        quad0 = max([quad0] + [float(v @ res.lyapunov["P"] @ v) for v in st.xbar0_extra])
    res.bound.update({"kind": "J0", "value": alpha_v + a2 * r_energy, "alpha": alpha_v, "a2": a2,
                      "a": float(np.sqrt(a2)), "x0_P_x0": quad0, "J0_tight": quad0 + a2 * r_energy,
                      "r_energy": float(r_energy)})
    if umax is not None:
        # a posteriori: the certified input bound max_j sqrt(L K_jk P_xi^-1 K_jk') per channel
        Yv = 0.5 * (sol["Y"] + sol["Y"].T)
        Kxi = np.concatenate([res.gains["K1"], res.gains["K1"] + res.gains["K2"]], axis=2)
        ub = [max(float(np.sqrt(level / s * Kxi[j, k] @ Yv @ Kxi[j, k])) for j in range(r)) for k in range(m)]
        res.bound.update({"u_max": umax.tolist(), "u_level": float(level), "u_bound": ub, "u_form": st.u_bound})
        if invariant:
            res.bound.update({"r_peak": float(st.r_peak), "inv_rate": float(st.inv_rate),
                              "state_bound": {f"x{i + 1}": float(np.sqrt(level / s * c_i @ Yv @ c_i.T).item())
                                              for i, c_i, _ in st.dom_rows}})
        if search is not None:
            res.extras["u_level_search"] = search
    res.params.update({"Q": st.Q, "R": st.R, "Ar": st.Ar, "x0": st.x0, "xr0": st.xr0, "relaxation": st.relaxation,
                       "robust": st.robust, "reference_channel": st.reference_channel,
                       **({"uncertainty_pairs": st.uncertainty_pairs} if st.robust else {}),
                       "gain_limits": st.gain_limits, "cost_scale": s,
                       "margin": st.margin, "center": center, "u_max": None if umax is None else umax.tolist(),
                       "u_level": None if level is None else float(level),
                       "u_bound": None if umax is None else st.u_bound,
                       "r_peak": None if not invariant else float(st.r_peak),
                       "inv_rate": None if not invariant else st.inv_rate,
                       **({} if st.xbar0_extra is None else {"initial_vertices": st.xbar0_extra})})
    return res


# ----------------------------------------------------------------- fixed-gain analysis (Thm 3.1 / 3.3)
@dataclass
class GainCostBound:
    """What :func:`guaranteed_cost_of_gains` certifies for given gains (original units of J).

    ``J0 = alpha + a2 * r_energy`` (eq. 3.30) with ``alpha >= x_bar0' P x_bar0``; ``P`` in
    x_bar = (x, x_r) coordinates; ``feasible`` False (and J0 = inf) when no P, a^2 exist;
    ``conditions`` names what was imposed ("relaxation tuan", or "vertices 1, 5, 9" -- a necessary
    condition, so a lower bound of what any completion of the gains certifies)."""
    J0: float
    alpha: float
    a2: float
    P: np.ndarray | None
    feasible: bool
    status: str
    conditions: str
    details: dict = field(default_factory=dict)


def guaranteed_cost_of_gains(model: TSModel, K1, K2, Q, R, Ar, x0, xr0, r_energy: float, *,
                             robust: bool | None = None, relaxation: str = "tuan", rules=None,
                             alpha: float | None = None, uncertainty_pairs: str = "sound",
                             solver: str = "auto", margin: float = 1e-9) -> GainCostBound:
    """Fixed-gain analysis of Theorem 3.1 (nominal) / 3.3 (robust): the smallest guaranteed-cost bound
    J0 = alpha + a^2 int r'r (eq. 3.30) that the *given* gains u = sum_j mu_j (K1_j x + K2_j x_r) (3.10)
    certify, P, a^2 (and eps) free.

    With K fixed, eq. (3.13) (resp. its robust form (3.33)) is linear in P, a^2 and eps in the
    coordinates x_bar = (x, x_r) of eq. (3.12):

        Phi_ij = [[He(P (A_bar_i + B_bar_i K_j)) + Q_bar + K_j' R K_j (+ sum_l eps_il N_ijl' N_ijl), *],
                  [P, -a^2 I]  (+ one S-procedure row M_bar_il' P over -eps_il I per term)] <= 0,
        Q_bar = [[Q, -Q], [-Q, Q]], K_j = [K1_j, K2_j], N_ijl = [N1_il + N2_il K1_j, N2_il K2_j],

    relaxed over the rules by ``relaxation`` (Lemma A.1, "tuan", as the thesis), and
    alpha >= x_bar0' P x_bar0 (3.26); minimized: alpha + a^2 r_energy (or a^2 alone when ``alpha`` is
    given, e.g. a printed value: the smallest J0 with that alpha).  The I/a^2 channel on all 2n
    augmented states is eq. (3.13)'s (``reference_channel="thesis"`` of
    :func:`guaranteed_cost_tracking`).  Any design of that function has J0 >= this bound for its own gains.

    Parameters
    ----------
    K1, K2 : (r, m, n) gains on x and x_r (K2_j = -K1_j for the law u = K_j (x - x_r) of [92]).
    rules : optional rule indices (0-based).  Then only the vertex conditions Phi_ii <= 0 of those
        rules are imposed and K1, K2 hold their gains only, ``(len(rules), m, n)``: at mu = e_i the
        double sum is Phi_ii, so every relaxation implies them -- the result is a *lower bound* of what
        any completion of the gains (e.g. the rules a text does not print) can certify.
    alpha : optional fixed alpha (> 0): minimize a^2 subject to x_bar0' P x_bar0 <= alpha.
    uncertainty_pairs : "sound" (each pair term keeps its S-procedure row) or the printed "thesis" form.

    Returns
    -------
    GainCostBound: a certified bound (its P passed the engine's numpy check of every LMI), the minimum to
    the engine's accuracy (within 1e-3 when it falls back to level bisection); J0 = inf and ``feasible``
    False when the LMIs are infeasible or no point passes the check.
    """
    if uncertainty_pairs not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {uncertainty_pairs!r}")
    robust = model_terms(model, "Theorem 3.1/3.3 fixed-gain analysis", robust=robust)
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Q, R, Ar = weight("Q", Q, n), weight("R", R, m), hurwitz("A_r", Ar, n)
    idx = list(range(r)) if rules is None else [int(i) for i in rules]
    if rules is not None and (len(idx) == 0 or len(set(idx)) != len(idx) or min(idx) < 0 or max(idx) >= r):
        raise ValueError(f"rules must be distinct indices in 0..{r - 1}, got {rules!r}")
    K1, K2 = (np.asarray(K, dtype=float) for K in (K1, K2))
    for name, K in (("K1", K1), ("K2", K2)):
        if K.shape != (len(idx), m, n) or not np.all(np.isfinite(K)):
            raise ValueError(f"{name} must be finite of shape {(len(idx), m, n)}, got {K.shape}")
    x0, xr0 = (np.asarray(v, dtype=float).reshape(-1) for v in (x0, xr0))
    if x0.size != n or xr0.size != n:
        raise ValueError(f"x0 and xr0 must have {n} entries, got {x0.size} and {xr0.size}")
    if not (np.isfinite(r_energy) and r_energy >= 0):
        raise ValueError(f"r_energy must be a non-negative number, got {r_energy!r}")
    if alpha is not None and not (np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha must be a positive number, got {alpha!r}")
    N = 2 * n
    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))   # P, a^2, J0 scale by s
    Qs, Rs = Q / s, R / s
    theorem = f"{'Theorem 3.3' if robust else 'Theorem 3.1'} fixed-gain guaranteed-cost analysis"
    prob = LMIProblem(theorem, margin=margin)
    P = prob.sym("P", N)
    a2 = prob.scalar("a2")
    prob.lmi("P > 0", "P", P, sense=">")
    xb = np.concatenate([x0, xr0]).reshape(-1, 1)
    al = prob.scalar("alpha") if alpha is None else alpha / s
    prob.lmi("(3.26) alpha >= x_bar0' P x_bar0", "x0", [[al - xb.T @ P @ xb]], sense=">=")
    Qb = np.block([[Qs, -Qs], [-Qs, Qs]])
    L = model.norm_bounded.n_terms if robust else 0
    eps = [[prob.scalar(f"eps_{i + 1}_{l + 1}") for l in range(L)] for i in range(r)]
    for i in idx:
        for l in range(L):
            prob.lmi("eps > 0", f"{i + 1},{l + 1}", [[eps[i][l]]], sense=">")
    pos = {i: k for k, i in enumerate(idx)}

    def phi(i, j):
        Kb = np.hstack([K1[pos[j]], K2[pos[j]]])
        Ab = np.block([[model.A[i], np.zeros((n, n))], [np.zeros((n, n)), Ar]])
        Bb = np.vstack([model.B[i], np.zeros((n, m))])
        F = he(P @ (Ab + Bb @ Kb)) + Qb + Kb.T @ Rs @ Kb
        rows = []
        for l, (M, N1, N2) in enumerate(uncertainty_terms(model, i) if robust else []):
            Nl = np.hstack([N1 + N2 @ K1[pos[j]], N2 @ K2[pos[j]]])
            F = F + eps[i][l] * (Nl.T @ Nl)
            rows.append((None, np.vstack([M, np.zeros((n, M.shape[1]))]).T @ P, eps[i][l], M.shape[1]))
        head = [[F], [P, -a2 * np.eye(N)]]
        return UncertainPhi(head, rows) if robust else assemble(head)

    if rules is None:
        add_double_sum(prob, r, phi, relaxation=relaxation, pairs=model.rule_base.coactive_pairs(),
                       uncertainty_pairs=uncertainty_pairs)
        conditions = f"relaxation {relaxation}"
    else:
        for i in idx:
            c = phi(i, i)
            prob.lmi("Phi_ii <= 0 (vertex)", f"i={i + 1}", c.matrix() if robust else c, sense="<=")
        conditions = "vertices " + ", ".join(str(i + 1) for i in idx)
    prob.minimize(al + a2 * r_energy if alpha is None else a2)
    sol = prob.solve(solver, raise_on_fail=False)
    if sol["a2"] is None or not sol.report.passed:      # infeasible, or no point passing the numpy check
        return GainCostBound(np.inf, np.nan, np.nan, None, False, sol.info.status, conditions)
    alpha_v = s * (float(sol["alpha"]) if alpha is None else alpha / s)
    a2_v = s * float(sol["a2"])
    Pv = s * np.asarray(sol["P"])
    return GainCostBound(alpha_v + a2_v * r_energy, alpha_v, a2_v, Pv, True, sol.info.status, conditions,
                         {"x0_P_x0": float((xb.T @ Pv @ xb).item()), "cost_scale": s})


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import COMMON, Theorem, register  # noqa: E402


def _design_call(inp):
    """design.py guaranteed-cost: int r'r over --tf from the reference (D_r r), or the feed-forward form."""
    ref, n = inp.reference, inp.model.n_states
    Drm = np.eye(n) if ref.D_r is None else ref.D_r
    r = ref.signal()
    rin = None if r is None else (lambda t: Drm @ r(t))
    kw = {**inp.common(), **inp.kwargs("u_max", "reference_channel")}
    if inp.get("feedforward"):
        kw.update(feedforward=True, reference=rin, t_final=inp.get("tf"))
        energy = 0.0
    else:
        energy = 0.0 if rin is None else reference_energy(rin, inp.get("tf"))
    return guaranteed_cost_tracking(inp.model, inp.get("Q"), inp.get("R"), ref.A_r, inp.get("x0"),
                                    ref.initial(inp.get("xr0")), energy, **kw)


register(Theorem(
    method="guaranteed-cost", function=guaranteed_cost_tracking, bound="J0", law="tracking_x",
    cite="thesis Thm 3.2 (eq. 3.23-3.26), Thm 3.4 (eq. 3.44-3.47); input bounds and the feed-forward: additions",
    summary="guaranteed-cost tracking (--u-max input bounds, --feedforward two-DOF law)",
    flags=("Q", "R", "x0", "xr0", "tf", "u_max", "reference_channel", "feedforward", *COMMON),
    needs=("Q", "R", "reference", "x0", "tf"), call=_design_call))
