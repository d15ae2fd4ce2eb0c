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
search) -- these three in :mod:`controllers.lmi.cost_transcription` -- and ``_result`` (the
certificate in original units).  The fixed-gain analysis :func:`guaranteed_cost_of_gains` is
:mod:`controllers.lmi.cost_of_gains` (re-exported here).
"""
from __future__ import annotations

import numpy as np
from scipy.integrate import quad

from tsfuzzy.models.ts_model import TSModel

from .blocks import epsilon_names
from .cost_of_gains import GainCostBound, guaranteed_cost_of_gains
from .cost_transcription import _Setup, _setup, _solve_levels
from .relax import UNCERTAINTY_PAIRS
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
    reference : callable t -> r(t) (n,), optional
        The reference input D_r r(t) of eq. (3.4) in state coordinates; used only with ``feedforward``
        (the feed-forward u_ff(t) = B^+ (x_r' - A x_r) is evaluated along it).
    t_final : float, optional
        Horizon [s] over which the feed-forward budget is computed (``feedforward`` only).
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route; "auto" is CVXOPT with Clarabel as fallback.
    margin : float, optional
        Relative strictness margin: F < 0 is imposed as F <= -margin * scale I (``LMIProblem``).

    Returns
    -------
    DesignResult
        ``method`` "guaranteed-cost", law ``tracking_x`` (eq. 3.10: u = sum mu_j (K1_j x + K2_j x_r);
        ``two_dof`` with ``feedforward``); gains ``K1``, ``K2`` (r, m, n) (``K`` (r, m, n) on e with
        ``feedforward``); ``lyapunov["P"]`` (2n, 2n) on x_bar = (x, x_r) (n x n on e); ``bound`` of
        kind ``"J0"`` with ``value`` = J0 = alpha + a^2 r_energy (eq. 3.30), ``alpha``, ``a2`` and
        ``x0_P_x0``; input-bound keys (``u_level``, ``u_bound``) when ``u_max`` is given.

    Raises
    ------
    InfeasibleDesign
        The LMIs (3.23)-(3.26) (or (3.44)-(3.47)) have no solution, with a checked certificate.
    NotVerified
        The solver's point fails the numpy check and infeasibility is not certified either.
    ValueError
        Shapes, a non-Hurwitz ``Ar``, unknown ``relaxation`` / ``reference_channel`` /
        ``uncertainty_pairs`` / ``u_bound``, a model with affine terms, ``initial_vertices`` with
        ``feedforward``.

    Examples
    --------
    The thesis's 9-rule example is ``controllers.examples.design_manipulator_gc``; a small one:

    >>> import numpy as np
    >>> from tsfuzzy.models.library import get_model
    >>> from tsfuzzy.controllers.lmi import guaranteed_cost_tracking
    >>> d = guaranteed_cost_tracking(get_model("pendulum_2rule"), np.eye(2), np.eye(1),
    ...                              np.array([[0.0, 1.0], [-4.0, -3.0]]), x0=[0.2, 0.0], xr0=[0.0, 0.0],
    ...                              r_energy=1.0)
    >>> d.law, sorted(d.gains), d.bound["kind"], d.report.passed
    ('tracking_x', ['K1', 'K2'], 'J0', True)
    >>> bool(d.bound["value"] >= d.bound["x0_P_x0"])
    True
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
