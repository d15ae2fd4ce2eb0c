"""The transcription of Theorems 3.2 / 3.4 that :func:`controllers.lmi.cost.guaranteed_cost_tracking`
solves (that module's docstring has the equations): ``_setup`` (checks and the transcription's
constants, :class:`_Setup`), ``_build`` (the LMI problem at an input-bound level) and
``_solve_levels`` (the level search)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import (
    epsilon_vars,
    gain_limit,
    hurwitz,
    model_terms,
    psd_sqrt,
    tracking_augmentation,
    uncertain_phi,
    weight,
)
from .core import InfeasibleDesign, LMIError, LMIProblem, assemble, he, problem_scale
from .relax import add_double_sum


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
