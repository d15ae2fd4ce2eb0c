"""The control period is a design input: a continuous-time PDC design under a zero-order hold.

A testbed (or a real controller) samples the state every h seconds, computes u_k = sum_j mu_j K_j x
from the sample and holds it until the next sample; an actuator delay tau shifts the held input:

    u(t) = sum_j mu_j(x(t_k - tau)) K_j x(t_k - tau),   t in [t_k, t_{k+1}),  t_{k+1} - t_k <= h.

The theorems of :mod:`controllers.lmi` are continuous-time; this module checks a design for a given
(h, tau) from both sides.

Necessary (:func:`zoh_check`, :func:`zoh_max_period`, :func:`zoh_max_delay`): every frozen loop
(plant rule i, controller rule j, every realization of the model's uncertainty) discretized
exactly and stable -- :mod:`controllers.zoh`, whose names are re-exported here.

Sufficient (:func:`sampled_data_certificate`).  The input delay approach (Fridman, Seuret, Richard,
"Robust sampled-data stabilization of linear systems: an input delay approach", Automatica 40
(2004) 1441-1446) writes the held, delayed input as a time-varying delay

    x'(t) = sum_i sum_j mu_i(t) mu_j(t_k - tau) (A_i x(t) + B_i K_j x(t - eta(t))),
    eta(t) = t - t_k + tau in [tau, tau + h),   eta' = 1 between samples (a sawtooth).

The two sums use different membership values, so the products w_ij = mu_i(t) mu_j(t_k - tau) are
convex weights over *all ordered pairs* (i, j) and nothing links w_ij to w_ji: the certificate
imposes its LMI for every ordered pair (``relax.add_double_sum(..., relaxation="all_pairs")``), as
seed 003's delay theorem needs for the same reason.  With tau0 = tau, tau1 = tau + h and
x0 = x(t - tau0), x_eta = x(t - eta), x1 = x(t - tau1), the Lyapunov-Krasovskii functional

    V = x'Px + int_{t-tau0}^t x'S0 x + int_{t-tau1}^{t-tau0} x'S1 x
        + tau0 int_{-tau0}^0 int_{t+s}^t xdot'R0 xdot + h int_{-tau1}^{-tau0} int_{t+s}^t xdot'R1 xdot
        + V_W,   V_W = h^2 int_{t_k-tau}^t xdot'W xdot - (pi^2/4) int_{t_k-tau}^{t-tau} (x(s) - x(t_k-tau))'W(...)

has no term whose derivative involves eta', so it allows eta' = 1 (a functional with
int_{t-eta(t)}^t x'Qx would need eta' < 1).  V_W is the sawtooth term of Liu & Fridman ("Wirtinger's
inequality and Lyapunov-based sampled-data stabilization", Automatica 48 (2012) 102-108), carried
to the delayed sample: it is >= 0 by Wirtinger's inequality (x(s) - x(t_k - tau) vanishes at
s = t_k - tau and the window t - t_k is at most h) and does not increase at a sample (before it the
window [t_k - tau, t] contains the new window [t_{k+1} - tau, t_{k+1}], and the part dropped is >= 0
by Wirtinger's inequality again), so V is non-increasing at jumps and only its derivative between
samples matters.  Jensen's inequality on the R0 integral and, on the R1 integral split at t - eta,
Jensen's inequality with the reciprocally convex bound of Park, Ko and Jeong (Automatica 47 (2011)
235-238; [[R1, X], [X', R1]] >= 0) give V' <= sum_ij w_ij chi' Omega_ij chi for
xi = (x, x0, x_eta, x1) and, with norm-bounded uncertainty, chi = (xi, p), p_il = Delta_il(t) q_il:

    Psi_ij = He(E1' P G_ij) + E1'S0 E1 - E2'(S0 - S1) E2 - E4'S1 E4 - (E1 - E2)'R0 (E1 - E2)
             - [E2 - E3; E3 - E4]' [[R1, X], [X', R1]] [E2 - E3; E3 - E4] - (pi^2/4)(E2 - E3)'W(E2 - E3)
             - Ep' diag(eps_il I) Ep
    Omega_ij = [[Psi_ij,                *,       *             ],
                [Z G_ij,               -Z,       *             ],
                [diag(eps_il I) Q_ij,   0,  -diag(eps_il I)    ]]  < 0,
    Z = tau0^2 R0 + h^2 (R1 + W),  G_ij = A_i E1 + B_i K_j E3 + [M_i1 .. M_iL] Ep  (xdot = G_ij chi),
    Q_ij = stacked N1_il E1 + N2_il K_j E3  (q_il = Q_ij chi),

with P >= I (the LMIs are homogeneous), S0, S1, R0, W >= 0, [[R1, X], [X', R1]] >= 0; E_k select the
blocks of chi.  The engine imposes the Schur block as [[Psi, *], [tau1 Zs G, -Zs]] with
Z = tau1^2 Zs (an equivalent form): the strictness margin of -Z < 0 would otherwise force
R1, W >= margin / h^2 and fail for short periods.  The xdot' Z xdot terms are convex in xdot
(Z >= 0), so the weighted sum of the pair bounds bounds the mixed loop; the S-procedure term
sum_i mu_i sum_l eps_il (|q_il|^2 - |p_il|^2) >= 0 holds because q_il = sum_j mu_j(t_k - tau) q_ijl
and |q_il|^2 <= sum_j mu_j |q_ijl|^2.  For tau = 0, x0 = x: the S0, R0 blocks vanish and
xi = (x, x_eta, x1).  ``sawtooth=False`` drops V_W (W = 0): the plain interval-delay bound, which
covers any delay in [tau, tau + h] however it varies.  Parametric models: the LMIs at every vertex
of the parameter box (they are affine in A_i, B_i for fixed decision variables, and the functional
is parameter independent, so time-varying theta in the box is covered); no norm-bounded rows then
(the model's norm-bounded form covers the same box).  Certified at (h, tau), the loop is
exponentially stable for every sampling sequence with intervals at most h (variable, aperiodic
sampling included) and this delay; a certified period is never above the necessary bound (the LMI
of pair (i, j) alone proves that frozen loop stable), which the search checks.

Control laws: regulation and operating-point designs use K (the error e = x - x_d of thesis
Appendix A; the feed-forward u_d(mu) held with the sample cancels the affine terms exactly only
while the memberships are constant over a hold, which this module does not bound); tracking
designs use the error feedback K1 (x_r is driven by the stable reference model, so sampling it
enters the error loop as a bounded input; stability is that of the K1 loop, as for
``controllers.stepsize.fastest_mode``).  Only stability is certified: a design's cost or
H-infinity bound is a continuous-time statement that this module does not re-derive.
``control_period_hypothesis`` is what a certificate check asks: None when the design's certified
period covers the run's control period, else the broken hypothesis in words.
"""
from __future__ import annotations

import hashlib
import itertools
import math
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from tsfuzzy.models.validate import nonnegative, positive

from .lmi.blocks import uncertainty_terms
from .lmi.core import LMIProblem, assemble, he, problem_scale
from .lmi.relax import add_double_sum
from .lmi.search import NotCertifiedAtStart, Unbounded, bisect_max, probe_solution
from .zoh import (
    SIGN_VERTEX_LIMIT,
    _feedback_gain,
    _uses_uncertainty,
    frozen_loops,
    zoh_check,
    zoh_discretization,
    zoh_loop_matrix,
    zoh_max_delay,
    zoh_max_period,
    zoh_spectral_radius,
)

__all__ = ["zoh_discretization", "zoh_loop_matrix", "frozen_loops", "zoh_spectral_radius", "zoh_check",
           "zoh_max_period", "zoh_max_delay", "SampledDataCertificate", "sampled_data_certificate",
           "certified_period", "control_period_hypothesis", "SIGN_VERTEX_LIMIT", "THEOREM"]

THEOREM = ("Sampled-data input-delay LKF (Fridman-Seuret-Richard 2004; Jensen + reciprocally convex bound, "
           "Park et al. 2011; Wirtinger sawtooth term, Liu-Fridman 2012), all ordered rule pairs")


@dataclass
class SampledDataCertificate:
    """Outcome of :func:`sampled_data_certificate`.

    certified : the LMIs are feasible and verified at (h, tau).
    margin : the verification report's worst strict margin (-lambda_max, >= delta / 2 when
        certified), None when not certified.
    max_period : largest certified period at this tau (bisection, relative ``rel_tol``), 0 when no
        period is certified, None when not searched.
    max_delay : largest certified delay at this h, likewise.
    necessary_period : the frozen-loop bound (:func:`zoh_max_period`, all pairs) at this tau;
        max_period <= necessary_period always.
    info, report : the solver info and verification report of the solve at (h, tau) (None when
        not certified); ``outcome`` the probe's text (status or the error).
    """

    certified: bool
    h: float
    tau: float
    margin: float | None
    max_period: float | None
    max_delay: float | None
    necessary_period: float
    robust: bool
    sawtooth: bool
    outcome: str
    info: object = None
    report: object = None
    lyapunov: dict = field(default_factory=dict)
    searches: dict = field(default_factory=dict)
    theorem: str = THEOREM

    def to_dict(self) -> dict:
        return {"certified": self.certified, "h": self.h, "tau": self.tau, "margin": self.margin,
                "max_period": self.max_period, "max_delay": self.max_delay,
                "necessary_period": self.necessary_period, "robust": self.robust, "sawtooth": self.sawtooth,
                "outcome": self.outcome, "theorem": self.theorem,
                "solver": None if self.info is None else self.info.to_dict(),
                "verification": None if self.report is None else self.report.summary(),
                "searches": self.searches}


def _lkf_problem(model, K, h: float, tau: float, *, robust: bool, sawtooth: bool, margin: float) -> LMIProblem:
    """The LMIs of the module docstring at (h, tau) for gains K (r, m, n)."""
    n, r = model.n_states, model.n_rules
    delayed = tau > 0
    verts = [("nominal", model.A, model.B)]
    if robust and model.parametric is not None:
        par = model.parametric
        verts = [(f"theta={tuple(float(t) for t in v)}", *par.at(model.A, model.B, v))
                 for v in itertools.product(*par.theta_box.tolist())]
    nb_rows = robust and model.norm_bounded is not None and model.parametric is None
    terms = [uncertainty_terms(model, i) for i in range(r)] if nb_rows else [[] for _ in range(r)]
    p_sizes = [M.shape[1] for M, _, _ in terms[0]]
    ptot = int(sum(p_sizes))
    k = 4 if delayed else 3
    Nc = k * n + ptot
    I = np.eye(Nc)
    E1 = I[:n]
    E2 = I[n:2 * n] if delayed else E1
    E3 = I[(k - 2) * n:(k - 1) * n]
    E4 = I[(k - 1) * n:k * n]
    Ep = I[k * n:]
    prob = LMIProblem(THEOREM, scale=problem_scale(model), margin=margin)
    P = prob.sym("P", n)
    S1 = prob.sym("S1", n)
    R1 = prob.sym("R1", n)
    X = prob.var("X", (n, n))
    prob.lmi("P >= I (normalization)", "P", P - np.eye(n), sense=">=")
    prob.lmi("S1 >= 0", "S1", S1, sense=">=")
    prob.lmi("[[R1, X], [X', R1]] >= 0 (reciprocally convex)", "R1", [[R1], [X.T, R1]], sense=">=")
    Rt = assemble([[R1], [X.T, R1]])
    F = np.vstack([E2 - E3, E3 - E4])
    Psi0 = -(E4.T @ S1 @ E4) - F.T @ Rt @ F
    t1 = tau + h          # Z = t1^2 Zs: the Schur block -Zs is O(R) for any h (module docstring)
    Zs = (h / t1) ** 2 * R1
    if delayed:
        S0 = prob.sym("S0", n)
        R0 = prob.sym("R0", n)
        prob.lmi("S0 >= 0", "S0", S0, sense=">=")
        prob.lmi("R0 >= 0", "R0", R0, sense=">=")
        Psi0 = Psi0 + E1.T @ S0 @ E1 - E2.T @ (S0 - S1) @ E2 - (E1 - E2).T @ R0 @ (E1 - E2)
        Zs = Zs + (tau / t1) ** 2 * R0
    else:
        Psi0 = Psi0 + E1.T @ S1 @ E1
    if sawtooth:
        W = prob.sym("W", n)
        prob.lmi("W >= 0 (Wirtinger sawtooth term)", "W", W, sense=">=")
        Psi0 = Psi0 - (math.pi ** 2 / 4) * ((E2 - E3).T @ W @ (E2 - E3))
        Zs = Zs + (h / t1) ** 2 * W
    eps = [[prob.scalar(f"eps_{i + 1}_{l + 1}") for l in range(len(p_sizes))] for i in range(r)]
    offs = np.concatenate([[0], np.cumsum(p_sizes)]).astype(int)
    sel = [np.diag([1.0 if offs[l] <= q < offs[l + 1] else 0.0 for q in range(ptot)])
           for l in range(len(p_sizes))]   # diag(eps_il I_pl) = sum_l eps_il sel_l

    for lab, A, B in verts:
        def omega(i, j, A=A, B=B):
            G = A[i] @ E1 + B[i] @ K[j] @ E3            # x' = G chi
            if not ptot:
                return assemble([[Psi0 + he(E1.T @ P @ G)], [t1 * (Zs @ G), -Zs]])
            Mi = np.hstack([M for M, _, _ in terms[i]])
            G = G + Mi @ Ep
            Q = np.vstack([N1 @ E1 + N2 @ K[j] @ E3 for _, N1, N2 in terms[i]])
            Ed = sum(e * s for e, s in zip(eps[i], sel))
            Psi = Psi0 + he(E1.T @ P @ G) - Ep.T @ Ed @ Ep
            return assemble([[Psi], [t1 * (Zs @ G), -Zs], [Ed @ Q, None, -Ed]])

        add_double_sum(prob, r, omega, relaxation="all_pairs",
                       eq_ij=f"Omega_ij < 0 [{lab}]" if len(verts) > 1 else "Omega_ij < 0")
    return prob


def _certify(model, K, h, tau, robust, sawtooth, solver, margin):
    """One probe: (certified, solution or None, outcome)."""
    return probe_solution(lambda: _lkf_problem(model, K, h, tau, robust=robust, sawtooth=sawtooth,
                                               margin=margin).solve(solver))


def _search(probe, lo: float, hi: float, cap: float, rel_tol: float, geometric: bool = False):
    """Largest certified level in [lo, hi) by ``search.bisect_max``: ``lo`` is probed first (0 is
    returned when it is not certified); ``hi`` is the first unstable level of the frozen loops (or
    the search limit ``cap`` when none was found), which no certificate can reach -- one that does
    is reported as a defect, except at ``cap`` where the result is ``cap`` (certified that far).
    ``geometric``: bisect ln(level / lo) (lo > 0), for brackets that span decades."""
    if geometric:
        to, back = (lambda v: math.log(v / lo)), (lambda L: lo * math.exp(L))
        kw = {"rel_tol": 0.0, "abs_tol": math.log1p(rel_tol)}
    else:
        to, back = (lambda v: v), (lambda L: L)
        kw = {"rel_tol": rel_tol}

    def levels(probes):
        return [[float(back(a)), str(o)] for a, o in probes]

    try:
        res = bisect_max(lambda L: probe(back(L)), to(lo), to(hi), max_hi=to(hi) + 0.5 * abs(to(hi)), **kw)
    except NotCertifiedAtStart as exc:
        return 0.0, {"value": 0.0, "probes": levels(exc.probes)}
    except Unbounded as exc:
        if hi >= cap:
            return float(back(exc.level)), {"value": float(back(exc.level)), "probes": levels(exc.probes),
                                            "note": "certified up to the search limit"}
        raise RuntimeError(f"sampled-data certificate: certified at {back(exc.level):.6g}, beyond the level {hi:.6g} "
                           "where a frozen sampled loop is unstable -- a defect, please report it") from None
    return float(back(res.value)), {"value": float(back(res.value)), "bracket": [back(v) for v in res.bracket],
                                    "probes": levels(res.probes)}


def sampled_data_certificate(model, gains, law: str, h: float, tau: float = 0.0, *, robust: bool | None = None,
                             sawtooth: bool = True, max_period: bool = True, max_delay: bool = True,
                             rel_tol: float = 1e-3, solver: str = "auto",
                             margin: float = 1e-6) -> SampledDataCertificate:
    """Sufficient condition for control period h and delay tau (module docstring: the LKF and its
    LMI Omega_ij < 0 for every ordered rule pair and parameter vertex, solved and verified by the
    engine's ``LMIProblem.solve``).

    ``max_period``: also the largest certified period at this tau, by bisection between a certified
    level (h itself, else 1e-3 of the necessary bound) and the first unstable period of the frozen
    loops; ``max_delay``: the largest certified delay at this h, by bisection between 0 and the
    first unstable delay of the frozen loops.  Each probe is one LMI solve; a probe that fails
    numerically counts as not certified (``search.bisect_max``).  ``robust``: norm-bounded rows
    (S-procedure, one multiplier per rule and term) and parametric vertices when the model has
    them, unless robust=False (the nominal matrices).  ``sawtooth=False``: without the Wirtinger
    term V_W (the plain interval-delay functional)."""
    positive("h", h, "a positive period [s]")
    nonnegative("tau", tau, "a non-negative delay [s]")
    positive("rel_tol", rel_tol, "a positive relative tolerance")
    if model.E is not None:
        raise ValueError(f"model {model.name!r} is a descriptor model (E_i given); the sampled-data certificate "
                         "is for x' = A x + B u")
    K = _feedback_gain(model, gains, law)
    rob = _uses_uncertainty(model, robust)
    CAP = 1e3
    memo: dict = {}

    def probe(h_, tau_):
        if (h_, tau_) not in memo:
            memo[(h_, tau_)] = _certify(model, K, h_, tau_, rob, sawtooth, solver, margin)
        return memo[(h_, tau_)]

    def probe_h(level):
        return probe(level, tau)

    nec = zoh_max_period(model, gains, law, tau, robust=rob, h_max=CAP)
    nec_hi = nec["bracket"][1] if nec["bracket"] is not None else (0.0 if nec["max_period"] == 0 else CAP)
    if h < nec["max_period"]:
        ok, sol, outcome = probe_h(h)
    else:
        ok, sol, outcome = False, None, (f"h = {h:g} s is not below the frozen-loop bound {nec['max_period']:.6g} s "
                                         "(a frozen sampled loop is unstable)")
    searches = {}
    hmax = tmax = None
    if max_period:
        if nec_hi == 0.0:
            hmax, searches["period"] = 0.0, {"value": 0.0, "probes": []}
        else:
            hmax, searches["period"] = _search(probe_h, h if ok else 1e-3 * nec_hi, nec_hi, CAP, rel_tol,
                                               geometric=not ok)
    if max_delay:
        nec_t = zoh_max_delay(model, gains, law, h, robust=rob)
        cap_t = 64 * h
        top = nec_t["bracket"][1] if nec_t["bracket"] is not None else (0.0 if nec_t["max_delay"] == 0 else cap_t)
        if top == 0.0:
            tmax, searches["delay"] = 0.0, {"value": 0.0, "probes": []}
        else:
            tmax, searches["delay"] = _search(lambda level: probe(h, level), 0.0, top, cap_t, rel_tol)
    return SampledDataCertificate(
        certified=bool(ok), h=float(h), tau=float(tau), margin=None if sol is None else float(sol.report.worst_margin),
        max_period=hmax, max_delay=tmax, necessary_period=float(nec["max_period"]), robust=rob, sawtooth=sawtooth,
        outcome=outcome, info=None if sol is None else sol.info, report=None if sol is None else sol.report,
        lyapunov={} if sol is None else {k: np.asarray(v) for k, v in sol.values.items()}, searches=searches)


# ------------------------------------------------------------------ what a certificate check asks
_CACHE: "OrderedDict[str, dict]" = OrderedDict()
_CACHE_SIZE = 64


def _design_key(design, delay: float, robust) -> str:
    from .lmi.result import model_fingerprint

    h = hashlib.sha256()
    h.update(model_fingerprint(design.model).encode())
    h.update(str(design.law).encode())
    for k in sorted(design.gains):
        h.update(k.encode())
        h.update(np.ascontiguousarray(design.gains[k], dtype=float).tobytes())
    h.update(repr((float(delay), robust)).encode())
    return h.hexdigest()


def _not_covered(design) -> str | None:
    """Why this module has no sampled-data certificate for a design (None: it has one)."""
    ex = getattr(design, "extras", None) or {}
    gains = getattr(design, "gains", None) or {}
    if "descriptor_model" in ex or getattr(design.model, "E", None) is not None:
        return "descriptor designs"
    if "L" in gains or "observer" in ex:
        return "observer-based designs (the sampled observer is not modelled)"
    return None


def certified_period(design, delay: float = 0.0, *, rel_tol: float = 1e-2) -> dict:
    """Largest control period the sampled-data certificate covers for ``design`` at input delay
    ``delay``, and the frozen-loop bound: {"max_period", "necessary_period", "delay", "robust",
    "search"}.  Solves the LMIs once per design and delay (a bisection on ln h from 1e-3 of the
    frozen-loop bound, relative ``rel_tol``: ~12 solves) and caches
    the answer (keyed by the model's fingerprint, the law, the gains and the delay).  The design's
    own ``params["robust"]`` is followed (a design made for the nominal model is checked on it)."""
    nonnegative("delay", delay, "a non-negative delay [s]")
    why = _not_covered(design)
    if why is not None:
        raise ValueError(f"controllers.sampled has no sampled-data certificate for {why}")
    robust = False if (design.params or {}).get("robust") is False else None
    key = _design_key(design, delay, robust)
    if key in _CACHE:
        _CACHE.move_to_end(key)
        return dict(_CACHE[key])
    model, gains, law = design.model, design.gains, design.law
    nec = zoh_max_period(model, gains, law, delay, robust=robust)
    rob = _uses_uncertainty(model, robust)
    K = _feedback_gain(model, gains, law)
    top = nec["bracket"][1] if nec["bracket"] is not None else (0.0 if nec["max_period"] == 0 else 1e3)
    if top == 0.0:
        hmax, search = 0.0, {"value": 0.0, "probes": []}
    else:
        hmax, search = _search(lambda level: _certify(model, K, level, delay, rob, True, "auto", 1e-6),
                               1e-3 * top, top, 1e3, rel_tol, geometric=True)
    out = {"max_period": hmax, "necessary_period": nec["max_period"], "delay": float(delay), "robust": rob,
           "search": search}
    _CACHE[key] = out
    while len(_CACHE) > _CACHE_SIZE:
        _CACHE.popitem(last=False)
    return dict(out)


def control_period_hypothesis(design, control_dt: float, delay: float = 0.0, *,
                              physics_dt: float | None = None) -> str | None:
    """The broken-hypothesis message of a run whose control period exceeds the design's certified
    one, or None when :func:`certified_period` covers ``control_dt`` at ``delay``.

    For a design this module cannot certify (descriptor, observer-based) the continuous-time rule
    stays: None when the hold is no longer than the physics step ``physics_dt`` (when given), else a
    message saying that no sampled-data certificate exists for it."""
    positive("control_dt", control_dt, "a positive control period [s]")
    nonnegative("delay", delay, "a non-negative delay [s]")

    def ms(s):
        return f"{s * 1e3:.4g} ms"

    why = _not_covered(design)
    if why is not None:
        if physics_dt is not None and control_dt <= float(physics_dt) * (1 + 1e-9):
            return None
        return (f"zero-order hold of {ms(control_dt)}: controllers.sampled has no sampled-data certificate for {why}; "
                "the theorem is continuous-time")
    cp = certified_period(design, delay)
    if control_dt <= cp["max_period"]:
        return None
    at = f" at input delay {ms(delay)}" if delay > 0 else ""
    nec = cp["necessary_period"]
    tail = (f"a frozen sampled loop is unstable above {ms(nec)}" if math.isfinite(nec) and nec > 0 else
            "a frozen loop is unstable at every period" if nec == 0 else "the frozen sampled loops are stable")
    if cp["max_period"] == 0.0:
        return (f"control period {ms(control_dt)}: the sampled-data certificate (controllers.sampled, all ordered rule "
                f"pairs) certifies no period for this design{at} ({tail})")
    return (f"control period {ms(control_dt)} exceeds the certified sampled-data period {ms(cp['max_period'])}{at} "
            f"(controllers.sampled, all ordered rule pairs; {tail})")
