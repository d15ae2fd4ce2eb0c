"""Certified margins of given gains: bisection on LMIs (the design side of issue 12, section 1).

Beside the measured margins of :mod:`envs.margins` (bisection on the physics), the largest
delay and mass scale at which a *theorem* still certifies the closed loop of a T-S model with
given PDC gains, by :func:`controllers.lmi.search.bisect_max` on the LMIs (a failed probe is
"not certified", the search never aborts on one numerical failure).

Delay (:func:`delay_stability`, :func:`certified_delay_margin`).  Seed 003 eq. (18) with the
gains fixed: Kb_j = K_j Q^T (the change of variables of eq. (22) read backwards) makes Xi_ij
linear in (Q, P, S11, S12, S22).  With w = r = 0 and no performance output the proof of (16)
needs only the leading four block rows of Xi_ij (the rows of x, x(t - tau), the integral term
and xdot of the LKF (11)); those are imposed, with (21) and P, S11, S22 > 0.  The closed loop
weights Xi_ij by h_i(t) h_j(t - tau), so every ordered pair (i, j) is imposed (no symmetric
pairing; a common gain needs the vertices i only).  For a tracking design (u = K1 x + K2 x_r)
the reference model is autonomous and Hurwitz, so the loop is stable iff the x-loop with K1
is: the analysis uses K1 on the plant's states.  d2, d3 are the seed's free scalars (0.1 in
its Sec. 4); ``d_grid`` tries several and keeps the best.

Mass scale (:func:`mass_scale_stability`, :func:`certified_mass_margin`).  For a rigid-body
plant whose only non-input forces are inertial and gravitational (two-link manipulator,
cart-pole), scaling every mass and inertia by s scales M(q), C(q, qdot) and G(q) by s, so
qddot = M^-1 (tau/s - C qdot - G): the T-S model at scale s has the same A_i and B_i / s --
exact, from the plant's equations.  With theta = 1/s in [1/s_hi, 1/s_lo] the closed loop
sum h_i h_j (A_i + theta B_i K_j) is affine in theta, so a common P with
He(P (A_i + theta B_i K_j)) < 0 at both theta vertices (thesis eq. 2.45's PDC with the
Tanaka-Wang pairing G_ii < 0, G_ij + G_ji < 0 for i < j) certifies the whole mass box, for
the T-S model.  Combined: :func:`delay_stability` accepts ``theta_box`` (the delay LMIs at
both theta vertices with common variables).

Mass box as norm-bounded uncertainty (:func:`mass_scaled_matrices`, :func:`mass_box_model`,
:func:`certified_mass_margin` with ``theorem="robust"``): the model of the box from the plant's
equations is in :mod:`controllers.mass_box` (its module docstring has the equations); the robust
theorem with the gains fixed (:func:`controllers.lmi.robust.robust_stability_of_gains`, Thm 4.1)
then certifies the whole box; :func:`certified_mass_margin` bisects its upper (or lower) end.

Disturbance gain (:func:`certified_disturbance_margin`): closed form from an H-infinity
design's dissipation inequality (Thm 4.4 eq. 4.32, Thm 4.6 eq. 4.50) -- the gain at which a
stated bound on the output energy, and the model's state domain, are still certified (the
function's docstring has the equations).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .lmi.core import LMIProblem, assemble, he
from .lmi.search import NotCertifiedAtStart, Unbounded, bisect_max, probe_solution
from .mass_box import (  # noqa: F401
    _BODIES,
    RIGID_BODY_PLANTS,
    _cartpole_map,
    _rule_centres,
    _scales,
    _two_link_map,
    mass_bodies,
    mass_box_model,
    mass_scaled_matrices,
)

__all__ = ["CertifiedMargin", "gains_of", "delay_stability", "certified_delay_margin", "mass_scale_stability",
           "certified_mass_margin", "RIGID_BODY_PLANTS", "mass_bodies", "mass_scaled_matrices", "mass_box_model",
           "mass_box_stability", "certified_disturbance_margin"]


@dataclass
class CertifiedMargin:
    parameter: str
    theorem: str
    value: float | None
    bracket: tuple
    message: str
    probes: list = field(default_factory=list)
    settings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {"parameter": self.parameter, "theorem": self.theorem, "value": self.value,
                "bracket": [None if b is None or (isinstance(b, float) and not math.isfinite(b)) else float(b)
                            for b in self.bracket],
                "message": self.message, "probes": [[float(a), str(o)] for a, o in self.probes],
                "settings": self.settings}


def gains_of(model: TSModel, K) -> np.ndarray:
    """Per-rule feedback gains (r, m, n) on the plant's states from a common (m, n) gain, per-rule
    (r, m, n) gains, or a design (its K, or K1 of a tracking law -- module docstring)."""
    if hasattr(K, "gains") and hasattr(K, "law"):
        g = K.gains
        K = g["K"] if K.law == "regulation" else g["K1"]
    K = np.asarray(K, dtype=float)
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    if K.ndim == 2:
        K = np.repeat(K[None], r, axis=0)
    if K.shape != (r, m, n) or not np.all(np.isfinite(K)):
        raise ValueError(f"gains must be finite, ({m}, {n}) or ({r}, {m}, {n}) for {model.name}, got {K.shape}")
    return K


def _common(K: np.ndarray) -> bool:
    return bool(np.all(K == K[0]))


def delay_stability(model: TSModel, K, tau_bar: float, *, d2: float = 0.1, d3: float = 0.1,
                    theta_box: tuple[float, float] = (1.0, 1.0), margin: float = 1e-7, solver: str = "auto",
                    uncertainty: bool = False):
    """Solve seed 003 eq. (18), leading four block rows, (21) for fixed gains K at delay bound
    ``tau_bar`` (module docstring); B_i scaled by each theta of ``theta_box``.  Returns the
    verified Solution; raises the engine's LMIError when not certified.

    ``uncertainty=True`` (a model with norm-bounded terms, eq. 4.3): the LMIs hold for every
    A_i + M_il Delta_l N1_il, B_i + M_il Delta_l N2_il with ||Delta_l|| <= 1.  The proof of (16)
    enters A and B K_j only through He(L (A [Q^T 0 0 0] + B K_j [0 Q^T 0 0])), L = [I; d2 I; 0;
    d3 I] (the multipliers of the descriptor equation), so each term adds He(L M Delta N_l) with
    N_l = [N1 Q^T, theta N2 K_j Q^T, 0, 0]; the S-procedure (thesis App. A, eq. A.14-A.20) bounds it
    by eps_l L M M^T L^T + N_l^T N_l / eps_l, i.e. one Schur row [N_l, 0, ..., -eps_l I] per term and
    eps_l L M M^T L^T in rows 1-4, with multipliers eps_l > 0 of their own in every Xi_ij."""
    Ks = gains_of(model, K)
    if not (tau_bar >= 0 and math.isfinite(tau_bar)):
        raise ValueError(f"tau_bar must be a finite number >= 0, got {tau_bar!r}")
    th = sorted({float(v) for v in theta_box})
    if th[0] <= 0:
        raise ValueError(f"theta_box must be positive (theta = 1 / mass scale), got {theta_box!r}")
    n, r = model.n_states, model.n_rules
    t2 = float(tau_bar) ** 2
    theorem = "Seed 003 eq. (18) rows 1-4, (21), fixed gains (delay-dependent stability)"
    if uncertainty:
        theorem += ", with the model's norm-bounded uncertainty (S-procedure)"
    prob = LMIProblem(theorem, scale=max(1.0, max(np.linalg.norm(a, 2) for a in model.A)), margin=margin)
    Qv = prob.var("Q", (n, n))
    P, S11, S22 = prob.sym("P", n), prob.sym("S11", n), prob.sym("S22", n)
    S12 = prob.var("S12", (n, n))
    for name, M in (("P", P), ("S11", S11), ("S22", S22)):
        prob.lmi(f"{name} > 0", name, M, sense=">")
    prob.lmi("(21) [[S11, S12], [*, S22]] >= 0", "S", [[S11], [S12.T, S22]], sense=">=")
    Z = np.zeros((n, n))
    common = _common(Ks)
    pairs = [(i, i) for i in range(r)] if common else [(i, j) for i in range(r) for j in range(r)]
    if uncertainty and model.norm_bounded is None:
        raise ValueError(f"uncertainty=True needs norm-bounded uncertainty; model {model.name!r} has none")
    for theta in th:
        for i, j in pairs:
            A, BK = model.A[i], theta * model.B[i] @ Ks[j]
            AQ = A @ Qv.T
            BKb = BK @ Qv.T          # B Kb_j with Kb_j = K_j Q^T
            rows = [
                [t2 * S11 - S22 + he(AQ)],
                [S22 + d2 * AQ + BKb.T, -S22 + d2 * he(BKb)],
                [-S12, S12, -S11],
                [P + t2 * S12.T - Qv + d3 * AQ, -d2 * Qv + d3 * BKb, Z, t2 * S22 - d3 * he(Qv)],
            ]
            where = f"theta={theta:.6g}, i={i + 1}, j={j + 1}"
            if uncertainty:
                _delay_uncertainty_rows(prob, rows, model, i, theta * Ks[j], Qv, (1.0, d2, 0.0, d3), where)
            prob.lmi("(18) Xi_ij < 0, rows 1-4", where, assemble(rows), sense="<")
    return prob.solve(solver)


def _delay_uncertainty_rows(prob: LMIProblem, rows: list, model: TSModel, i: int, K, Qv, c, where: str) -> None:
    """The S-procedure rows of :func:`delay_stability` (``uncertainty=True``) for rule ``i`` and
    the gain ``K`` (theta K_j), in place: eps_l c_a c_b M M^T in block (a, b) of rows 1-4 and the
    row [N1 Q^T, N2 K Q^T, 0, 0, 0 ..., -eps_l I] per term l."""
    from .lmi.blocks import uncertainty_terms

    for l, (M, N1, N2) in enumerate(uncertainty_terms(model, i)):
        e = prob.scalar(f"eps_{where}_{l + 1}")
        prob.lmi("epsilon > 0", f"{where}, term {l + 1}", [[e]], sense=">")
        MM = M @ M.T
        for a in range(4):
            for b in range(a + 1):
                if c[a] * c[b] != 0:
                    rows[a][b] = rows[a][b] + (c[a] * c[b]) * e * MM
        k = len(rows)
        rows.append([N1 @ Qv.T, N2 @ K @ Qv.T, None, None] + [None] * (k - 4) + [-e * np.eye(M.shape[1])])


def certified_delay_margin(model: TSModel, K, *, d2: float = 0.1, d3: float = 0.1, hi: float = 0.05,
                           rel_tol: float = 1e-3, theta_box: tuple[float, float] = (1.0, 1.0),
                           d_grid: Sequence[tuple[float, float]] | None = None, max_tau: float = 10.0,
                           solver: str = "auto", uncertainty: bool = False) -> CertifiedMargin:
    """Largest tau_bar (s) certified by :func:`delay_stability`, by bisection from 0 (``hi`` the
    first upper probe, doubled while certified).  ``d_grid``: several (d2, d3) pairs, the best kept.
    ``uncertainty=True``: over the model's norm-bounded uncertainty (:func:`delay_stability`)."""
    grid = list(d_grid) if d_grid else [(d2, d3)]
    best = None
    for a, b in grid:
        def probe(tau, a=a, b=b):
            return probe_solution(lambda: delay_stability(model, K, tau, d2=a, d3=b, theta_box=theta_box,
                                                          solver=solver, uncertainty=uncertainty))
        theorem = "Seed 003 eq. (18) rows 1-4, (21), fixed gains"
        if uncertainty:
            theorem += ", over the model's norm-bounded uncertainty"
        settings = {"d2": a, "d3": b, "theta_box": list(theta_box), "rel_tol": rel_tol, "uncertainty": uncertainty}
        try:
            res = bisect_max(probe, 0.0, hi, rel_tol=rel_tol, max_hi=max_tau)
            cm = CertifiedMargin("delay_s", theorem, res.value, res.bracket,
                                 f"certified up to tau_bar = {res.value * 1e3:.4g} ms, "
                                 f"not at {res.bracket[1] * 1e3:.4g} ms",
                                 res.probes, settings)
        except NotCertifiedAtStart as exc:
            cm = CertifiedMargin("delay_s", theorem, None, (None, 0.0),
                                 "not certified even without delay (tau_bar = 0): the LMIs have no solution for "
                                 "these gains", exc.probes, settings)
        except Unbounded as exc:
            cm = CertifiedMargin("delay_s", theorem, exc.level, (exc.level, None),
                                 f"certified for every tau_bar up to {exc.level:g} s (search limit)", exc.probes,
                                 settings)
        if best is None or (cm.value or -1) > (best.value or -1):
            best = cm
    return best


def mass_scale_stability(model: TSModel, K, s_lo: float, s_hi: float, *, margin: float = 1e-7,
                         solver: str = "auto"):
    """Common P > 0 with He(P (A_i + theta B_i K_j)) < 0 (Tanaka-Wang pairs) at theta = 1/s_hi and
    1/s_lo (module docstring).  Raises the engine's LMIError when not certified."""
    Ks = gains_of(model, K)
    if not (0 < s_lo <= s_hi and math.isfinite(s_hi)):
        raise ValueError(f"mass scales need 0 < s_lo <= s_hi < inf, got ({s_lo!r}, {s_hi!r})")
    n, r = model.n_states, model.n_rules
    theorem = "Quadratic stability of the PDC loop over a mass box (B_i / s, thesis eq. 2.45, Tanaka-Wang pairs)"
    prob = LMIProblem(theorem, scale=max(1.0, max(np.linalg.norm(a, 2) for a in model.A)), margin=margin)
    P = prob.sym("P", n)
    prob.lmi("P > 0", "P", P - 1e-3 * np.eye(n), sense=">=")  # normalization (homogeneous LMIs)
    common = _common(Ks)
    for s in sorted({float(s_lo), float(s_hi)}):
        theta = 1.0 / s
        G = [[model.A[i] + theta * model.B[i] @ Ks[j] for j in range(r)] for i in range(r)]
        for i in range(r):
            prob.lmi("G_ii < 0", f"s={s:.6g}, i={i + 1}", he(P @ G[i][i]), sense="<")
            if common:
                continue
            for j in range(i + 1, r):
                prob.lmi("G_ij + G_ji < 0", f"s={s:.6g}, i={i + 1}, j={j + 1}", he(P @ (G[i][j] + G[j][i])), sense="<")
    return prob.solve(solver)



def mass_box_stability(model: TSModel, K, box, *, grid: int = 5, solver: str = "auto"):
    """Theorem 4.1 with the gains fixed (``robust_stability_of_gains``) on :func:`mass_box_model`.
    Raises the engine's LMIError when not certified."""
    from .lmi.robust import robust_stability_of_gains

    return robust_stability_of_gains(mass_box_model(model, box, grid=grid), gains_of(model, K), solver=solver)


def certified_mass_margin(model: TSModel, K, *, direction: str = "up", body: str = "all", theorem: str = "quadratic",
                          rel_tol: float = 1e-3, max_scale: float = 1e3, solver: str = "auto") -> CertifiedMargin:
    """Largest s >= 1 (``direction="up"``: the scale of ``body`` -- or of every mass, ``"all"`` --
    in [1, s]) or smallest s <= 1 (``"down"``: [s, 1]) certified.  ``theorem="quadratic"``:
    :func:`mass_scale_stability` (affine in theta = 1/s, exact vertices; ``body="all"`` only);
    ``"robust"``: :func:`mass_box_stability` (the box as norm-bounded uncertainty, Thm 4.1 with the
    gains fixed).  Only for the plants of :data:`RIGID_BODY_PLANTS` (module docstring)."""
    bodies = mass_bodies(model)
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    if theorem not in ("quadratic", "robust"):
        raise ValueError(f"theorem must be 'quadratic' or 'robust', got {theorem!r}")
    if body != "all" and body not in bodies:
        raise ValueError(f"{model.name!r} has no body {body!r}; bodies: {', '.join(bodies)} (or 'all')")
    if theorem == "quadratic" and body != "all":
        raise ValueError("theorem='quadratic' certifies a common scale of every mass (body='all'); "
                         "use theorem='robust' for one body")
    name = "mass_scale" if body == "all" else f"mass_scale.{body}"

    def check(lo, hi):
        if theorem == "quadratic":
            return mass_scale_stability(model, K, lo, hi, solver=solver)
        if lo == hi == 1.0:
            from .lmi.robust import robust_stability_of_gains  # nominal: the model as it is
            if model.norm_bounded is not None:
                return robust_stability_of_gains(model, gains_of(model, K), solver=solver)
            return mass_scale_stability(model, K, 1.0, 1.0, solver=solver)
        return mass_box_stability(model, K, {body: (lo, hi)}, solver=solver)

    theorem_txt = ("Quadratic stability over the mass box (B_i / s)" if theorem == "quadratic" else
                   "Thm 4.1 with fixed gains over the mass box as norm-bounded uncertainty")
    if direction == "up":
        probe = lambda s: probe_solution(lambda: check(1.0, s))  # noqa: E731
    else:  # search over 1/s upwards
        probe = lambda q: probe_solution(lambda: check(1.0 / q, 1.0))  # noqa: E731
    settings = {"body": body, "theorem": theorem, "rel_tol": rel_tol}
    key = f"{name}_{direction}"
    try:
        res = bisect_max(probe, 1.0, 2.0, rel_tol=rel_tol, max_hi=max_scale)
    except NotCertifiedAtStart as exc:
        return CertifiedMargin(key, theorem_txt, None, (None, 1.0),
                               "not certified at the nominal masses", exc.probes, settings)
    except Unbounded as exc:
        v = exc.level if direction == "up" else 1.0 / exc.level
        return CertifiedMargin(key, theorem_txt, v, (v, None),
                               f"certified up to the search limit ({v:g})", exc.probes, settings)
    if direction == "up":
        return CertifiedMargin(key, theorem_txt, res.value, res.bracket,
                               f"certified for {body} mass scales in [1, {res.value:.5g}], "
                               f"not [1, {res.bracket[1]:.5g}]", res.probes, settings)
    v, b = 1.0 / res.value, 1.0 / res.bracket[1]
    return CertifiedMargin(key, theorem_txt, v, (v, b),
                           f"certified for {body} mass scales in [{v:.5g}, 1], not [{b:.5g}, 1]",
                           [(1.0 / q, o) for q, o in res.probes], settings)


# ----------------------------------------------------------------------------- disturbance gain
def certified_disturbance_margin(design, w_energy: float, *, energy_bound: float | None = None,
                                 x0=None, r_energy: float = 0.0, domain: bool = True) -> CertifiedMargin:
    """Largest disturbance gain g (w = g w0) certified by an H-infinity design's L2-gain bound.

    Thm 4.4 (eq. 4.32, bound kind ``gamma2``) and Thm 4.6 (eq. 4.50, ``rho2``) prove, with
    V = xb' P xb their Lyapunov function, the dissipation inequality
    dV/dt + z'Qz - gamma^2 (w'w + r'r) <= 0 (z = C x for Thm 4.4, the tracking error for 4.6;
    r'r only for 4.6), so over any horizon

        int z'Qz dt <= V(0) + gamma^2 (g^2 E_w + E_r)                                  (E)
        V(xb(t))    <= V(0) + gamma^2 (g^2 E_w + E_r)  for every t                     (V)

    with E_w = int w0'w0 dt (``w_energy``, the disturbance at gain 1 over the run) and E_r the
    reference energy (``r_energy``).  An energy bound B on int z'Qz (``energy_bound``) is
    therefore certified for g <= g_E = sqrt((B - V(0) - gamma^2 E_r) / (gamma^2 E_w)).  The
    theorem covers the plant only where the T-S model does, inside its state domain; by (V)
    the state stays in the ellipsoid V <= c(g), whose extent along x_k is sqrt(c (P^-1)_kk), so
    (Thm 4.4, ``domain=True``) the domain |x_k| <= d_k (bounded coordinates) is certified for
    g <= g_D = sqrt((min_k d_k^2 / (P^-1)_kk - V(0)) / (gamma^2 E_w)).  The certified margin is
    min(g_E, g_D) (either alone if only one applies).  ``x0``: xb(0) in the design's Lyapunov
    coordinates (default 0, the theorems' own L2-gain setting).  (Over 80 lines because of this
    derivation; the code is one straight pass: checks, g_E, g_D, the result.)"""
    kind = (design.bound or {}).get("kind")
    if kind not in ("gamma2", "rho2") or "C_bar" in (design.params or {}):
        raise ValueError(f"certified disturbance margins need an H-infinity bound of Thm 4.4 (gamma2) or Thm 4.6 "
                         f"(rho2); design {design.theorem!r} has bound kind {kind!r}")
    if not (isinstance(w_energy, (int, float, np.floating)) and math.isfinite(w_energy) and w_energy > 0):
        raise ValueError(f"w_energy must be a positive number (the disturbance's energy at gain 1), got {w_energy!r}")
    if energy_bound is not None and not (math.isfinite(energy_bound) and energy_bound > 0):
        raise ValueError(f"energy_bound must be a positive number, got {energy_bound!r}")
    if not (math.isfinite(r_energy) and r_energy >= 0):
        raise ValueError(f"r_energy must be a number >= 0, got {r_energy!r}")
    g2 = float(design.bound["value"])
    P = np.asarray(design.lyapunov["P"], dtype=float)
    xb0 = np.zeros(P.shape[0]) if x0 is None else np.asarray(x0, dtype=float).reshape(-1)
    if xb0.shape != (P.shape[0],):
        raise ValueError(f"x0 must have {P.shape[0]} entries (the design's Lyapunov coordinates), got {xb0.shape}")
    V0 = float(xb0 @ P @ xb0)
    eq = "Thm 4.4 (eq. 4.32)" if kind == "gamma2" else "Thm 4.6 (eq. 4.50)"
    settings = {"gamma2": g2, "w_energy": float(w_energy), "r_energy": float(r_energy), "V0": V0,
                "energy_bound": energy_bound}
    cands = {}
    notes = []
    if energy_bound is not None:
        num = energy_bound - V0 - g2 * r_energy
        cands["energy"] = math.sqrt(num / (g2 * w_energy)) if num > 0 else None
        if num <= 0:
            notes.append(f"the energy bound {energy_bound:g} is not certified even without disturbance "
                         f"(V(0) + gamma^2 E_r = {V0 + g2 * r_energy:.4g})")
    if domain and kind == "gamma2":
        Pinv = np.linalg.inv(P)
        box = design.model.domain.state if design.model.domain is not None else None
        lim = []
        if box is not None:
            for k, (lo, hi) in enumerate(box):
                d = min(-float(lo), float(hi))
                if math.isfinite(d):
                    lim.append((d * d / Pinv[k, k], k))
        if lim:
            cmax, kmin = min(lim)
            num = cmax - V0
            cands["domain"] = math.sqrt(num / (g2 * w_energy)) if num > 0 else None
            settings["domain_state"] = int(kmin)
            if num <= 0:
                notes.append("x(0) is not inside a level set of V within the model's domain")
        else:
            notes.append("the model's domain bounds no state: only the energy bound applies")
    elif domain:
        notes.append("the domain ellipsoid is in tracking coordinates (Thm 4.6): not used")
    if not cands:
        raise ValueError("nothing to certify: give energy_bound and/or a model with a bounded state domain")
    settings.update({f"g_{k}": v for k, v in cands.items()})
    if any(v is None for v in cands.values()):
        return CertifiedMargin("disturbance_gain", eq + ", L2-gain dissipation", None, (None, 0.0),
                               "; ".join(notes) or "not certified", [], settings)
    which = min(cands, key=cands.get)
    v = cands[which]
    msg = (f"certified for disturbance gains up to {v:.5g} (limited by the {which} bound; "
           + ", ".join(f"g_{k} = {c:.5g}" for k, c in cands.items()) + ")")
    if notes:
        msg += "; " + "; ".join(notes)
    return CertifiedMargin("disturbance_gain", eq + ", L2-gain dissipation", v, (v, v), msg, [], settings)
