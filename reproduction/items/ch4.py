"""Thesis Chapter 4: robust H-infinity stabilization and tracking with fixed (Thm 4.4, 4.6) and
parametric Lyapunov functions (Thm 4.5, 4.7; ``controllers.lmi.parametric``) on example (4.30)
(Sec. 4.5.1, Table 4.1) and the pendulum (4.81) (Sec. 4.5.2, Table 4.2)."""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.printed import thesis_4 as printed

from .core import Result, cached, item

AR_482, DR_482 = printed.AR_482, printed.DR_482
# Tables 4.1 / 4.2 as printed (models.printed.thesis_4): gains (r, 1, n), P(theta) = P0 + sum theta_l P_l
K41_PLF, K41_FLF = (np.array(K, float)[:, None, :] for K in (printed.K41_PLF, printed.K41_FLF))
K42_PLF = np.array(printed.K42_PLF, float)[:, None, :]
P41, P42 = printed.P41, printed.P42
PUBLISHED = {**printed.MIN_LEVELS, "table41_gamma2": printed.TABLE41_GAMMA2, "table42_rho2": printed.TABLE42_RHO2}
REF = "tests/seeds/test_thesis_ch4.py"


def _lee4(ctx):
    def make():
        from tsfuzzy.controllers.lmi.parametric import plf_system
        from tsfuzzy.models.library import get_model
        m = get_model("lee4_4rule")
        return m, plf_system(m, "hinf", Q=1.0)
    return cached(ctx, "ch4-lee4", make)


def _pend(ctx):
    def make():
        from tsfuzzy.controllers.lmi.parametric import plf_system
        from tsfuzzy.models.library import get_model
        m = get_model("pendulum_2rule")
        return m, plf_system(m, "tracking", Q=100 * np.eye(2), Ar=AR_482, Dr=DR_482)
    return cached(ctx, "ch4-pend", make)


@item("thm4.4-gamma2", "thesis Sec. 4.5.1", "Theorem 4.4, example (4.30): min gamma^2 (a1 = 1e-3, a2 = 100)",
      quick=True)
def _thm44(ctx):
    from tsfuzzy.controllers.lmi import hinf_stabilize
    from tsfuzzy.models.library import get_model

    thesis = hinf_stabilize(get_model("lee4_4rule", d1_factor="thesis"), 1.0, gain_limits=(0.001, 100.0))
    exact = hinf_stabilize(get_model("lee4_4rule"), 1.0, gain_limits=(0.001, 100.0))
    return Result(PUBLISHED["fixed_gamma2"], float(thesis.bound["value"]), ("rel", 0.05),
                  f"with the thesis's printed rank-one factor of the d1 term; the exact factorization gives "
                  f"{exact.bound['value']:.4f} (tests/seeds/test_lmi_seed_numbers.py)",
                  details={"exact_factor": float(exact.bound["value"])})


def _lee4_fixed(m, level=None):
    from tsfuzzy.controllers.lmi import hinf_stabilize
    return hinf_stabilize(m, 1.0, gamma2=level, robust=True, gain_limits=(0.001, 100.0))


def _pend_fixed(m, level=None):
    from tsfuzzy.controllers.lmi import hinf_tracking
    return hinf_tracking(m, AR_482, 100 * np.eye(2), Dr=DR_482, rho2=level, robust=True, gain_limits=(0.001, 10.0))


def _tracking_gains(d):
    return np.concatenate([d.gains["K1"], d.gains["K2"]], axis=2)


def _reading_a(model, sysd, fixed, gain_of=None):
    """Reading (A) of the printed minimum: Algorithm 4.2 run at a given level (Step 3 fixed-LF gains
    on the box shrunk by 1 - c sigma, Step 4 the PLF theorem at the same level), bisected between
    the Step-3 lower bound and the full-box fixed-LF minimum (which passes at c = 0)."""
    from tsfuzzy.controllers.lmi.parametric.level import ilmi_min_level
    hi = float(fixed(model).bound["value"])
    return ilmi_min_level(fixed, fixed, sysd, model, hi=hi * (1 + 1e-6), rel_tol=0.02, gain_of=gain_of), hi


_READINGS = "tests/seeds/test_thesis_ch4_readings.py"


def _reading_b(sysd, fixed, K):
    """Reading (B), reported beside reading (A): Step 4 *minimizing* the level for the gains K of the fixed-LF
    minimum design (one factor), with a sampled check off the vertices."""
    from tsfuzzy.controllers.lmi.parametric import check_plf, plf_analysis
    an = plf_analysis(sysd, K)
    return float(an.gamma2), bool(check_plf(sysd, K, an.P0, an.Pl, an.gamma2, n_samples=300)["passed"])


_READING_A = ("reading A, the one used for every PLF minimum of Ch. 4: Algorithm 4.2 as printed is run at a "
              "given level (Step 3 fixed-LF gains on the box shrunk by 1 - c sigma, Step 4 the PLF theorem at the "
              "same level) and the minimum is the smallest level that passes (bisection to 2 %)")


@item("thm4.5-plf-gamma2", "thesis Sec. 4.5.1", "PLF min gamma^2, example (4.30), exact factors (reading A: "
      "Algorithm 4.2 run at a given level)")
def _thm45a(ctx):
    from tsfuzzy.controllers.lmi.hinf import hinf_stabilize
    m, sysd = _lee4(ctx)
    s, fixed_min = _reading_a(m, sysd, _lee4_fixed)
    fixed = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0))
    b, b_ok = _reading_b(sysd, fixed, fixed.gains["K"])
    return Result(PUBLISHED["plf_gamma2"], s.value, ("rel", 0.05),
                  f"{_READING_A}.  Not reproduced: the smallest passing level is in ({s.bracket[1]:.4g}, "
                  f"{s.value:.4g}] "
                  f"(Step-3 lower bound {s.lower_bound:.4g}), below our fixed-LF {fixed_min:.4f} (PLF < fixed holds) "
                  f"but 14 % above 0.076.  Beside it, reading B (Step 4 minimizing gamma^2 for the gains of the "
                  f"fixed-LF minimum design) gives {b:.4f} (sampled check {'passed' if b_ok else 'FAILED'}): near "
                  f"0.076, but the same reading gives 2.3e-4 against the printed 0.01 on the pendulum (item "
                  f"thm4.7-plf-rho2), so it is not the thesis's procedure and its match here is a coincidence.  With "
                  f"the thesis's rank-one d1 factor (fixed-LF 0.0896 = 0.087 to 3 %) reading A fails at 0.09: that "
                  f"factor's uncertainty set does not contain the model's d1-term ({_READINGS})",
                  details={"bracket": list(s.bracket), "lower_bound": s.lower_bound, "fixed_min": fixed_min,
                           "factor": s.best.factor, "probes": len(s.probes), "reading_B": b,
                           "reading_B_sample_check": b_ok})


def _steps(hist) -> str:
    return "; ".join(f"({f:.2f}, {a.replace('InfeasibleDesign', 'infeasible')}, "
                     f"{b.replace('InfeasibleDesign', 'infeasible') or '-'})" for f, a, b in hist)


@item("thm4.5-c-sigma", "thesis Sec. 4.5.1", "Algorithm 4.2 as printed (Steps 3-6) at gamma^2 = 0.1, example (4.30): "
      "c sigma of the returned gains (exact factors; thesis factor beside)")
def _thm45_csigma(ctx):
    from tsfuzzy.controllers.lmi.core import solve_options
    from tsfuzzy.controllers.lmi.parametric import plf_hinf
    from tsfuzzy.models.library import get_model
    out = {}
    for f in ("exact", "thesis"):
        # on the CVXOPT route: Step 3 at a fixed gamma^2 has many solutions and Step 4's verdict depends
        # on which one the solver returns (the IPM's gains fail Step 4 at factor 1.0)
        with solve_options(solver="CVXOPT"):
            d = plf_hinf(get_model("lee4_4rule", d1_factor=f), 1.0, gamma2=0.1, gain_limits=(0.001, 100.0),
                         mode="thesis", n_samples=50)
        passed = [h["factor"] for h in d.extras["ilmi"] if h["plf_status"] == "feasible"]
        out[f] = (round(1.0 - passed[-1], 10), [(h["factor"], h["fixed_status"], h["plf_status"])
                                                 for h in d.extras["ilmi"]])
    return Result(0.9, out["exact"][0], ("abs", 0.025),
                  f"the thesis: 'a feasible solution is obtained with c sigma = 0.9' (Step 3 on 10 % of the box).  "
                  f"Ours, Steps 3-6 as printed (a passing Step 4 goes on shrinking; the first Step-4 failure stops "
                  f"with the latest pass): exact factors, (factor, Step 3, Step 4) = {_steps(out['exact'][1])} "
                  f"(c sigma {out['exact'][0]:.2f}); with the thesis's rank-one d1 factor "
                  f"Step 3 is feasible on the full box (its fixed-LF minimum 0.0896 < 0.1, the printed 0.087 < 0.1 "
                  f"too) and Step 4 fails at 0.95 (c sigma {out['thesis'][0]:.2f}).  The printed 0.9 needs Step 4 to "
                  f"pass from the first feasible factor down to 0.1 and fail at 0.05 (tests/seeds/test_thesis_ch4_"
                  f"readings.py).  Solved on the CVXOPT route: Step 3's LMIs at a fixed gamma^2 have many solutions, "
                  f"and with the gains of the default route's IPM Step 4 already fails at factor 1.0",
                  details={"exact": out["exact"][1], "thesis_factor": out["thesis"][1],
                           "c_sigma_thesis_factor": out["thesis"][0]})


@item("table4.1-flf", "thesis Table 4.1", "printed fixed-LF gains: min gamma^2 under Thm 4.5 (designed for 0.1)")
def _t41_flf(ctx):
    from tsfuzzy.controllers.lmi.parametric import plf_analysis
    _, sysd = _lee4(ctx)
    return Result(PUBLISHED["table41_gamma2"], float(plf_analysis(sysd, K41_FLF).gamma2),
                  ("below", PUBLISHED["table41_gamma2"]),
                  "the printed gains pass at the printed level: an independent consistency check of model (4.30) and "
                  f"Thm 4.5 ({REF})")


@item("table4.1-plf", "thesis Table 4.1", "printed PLF gains: min gamma^2 under Thm 4.5 (designed for 0.1)")
def _t41_plf(ctx):
    from dataclasses import replace

    from tsfuzzy.controllers.lmi.parametric import plf_analysis
    _, sysd = _lee4(ctx)
    g = float(plf_analysis(sysd, K41_PLF).gamma2)
    nominal = float(plf_analysis(replace(sysd, theta_box=np.zeros((2, 2)), rate_box=np.zeros((2, 2))), K41_PLF).gamma2)
    frozen = _frozen_hinf2(_lee4(ctx)[0], K41_PLF)
    return Result(PUBLISHED["table41_gamma2"], g, ("below", PUBLISHED["table41_gamma2"]),
                  f"cannot follow from the printed equations and model: independently of any Lyapunov function, the "
                  f"frozen-parameter closed loops of the printed PLF gains have H-infinity norm^2 {frozen:.3f} > 0.1 "
                  f"at "
                  f"a vertex of the theta box (numpy frequency grid); the nominal model theta = 0 needs only "
                  f"{nominal:.4f}; the printed P0, P1, P2 violate (4.38) at samples of the box",
                  details={"nominal_gamma2": nominal, "frozen_hinf2": frozen},
                  shown_by=f"{REF}::test_table_4_1_printed_plf_gains_cannot_reach_0_1")


def _frozen_hinf2(m, K, omegas=np.logspace(-3, 4, 1500)):
    """max over the theta-box vertices and rules i (mu = e_i) of sigma_max(C_i (j w - A_i - B_i K_i)^-1 D_i)^2
    on a frequency grid: a lower bound of any gamma^2 that Thm 4.4 or 4.5 certifies for K (constant theta is
    admissible: 0 is in the rate box)."""
    import itertools
    best = 0.0
    for v in itertools.product(*m.parametric.theta_box.tolist()):
        A, B = m.parametric.at(m.A, m.B, np.array(v))
        for i in range(m.n_rules):
            Acl = A[i] + B[i] @ K[i]
            if np.max(np.linalg.eigvals(Acl).real) >= 0:
                return float("inf")
            n = Acl.shape[0]
            for w in omegas:
                T = m.C[i] @ np.linalg.solve(1j * w * np.eye(n) - Acl, m.D[i])
                best = max(best, float(np.linalg.svd(T, compute_uv=False)[0] ** 2))
    return best


@item("thm4.6-rho2", "thesis Sec. 4.5.2", "Theorem 4.6, pendulum (4.81): min rho^2 (Q = 100 I, a1 = 1e-3, a2 = 10)",
      quick=True)
def _thm46(ctx):
    from tsfuzzy.controllers.lmi import hinf_tracking
    from tsfuzzy.models.library import get_model

    vals = {}
    for beta in (75.0, 70.0, 80.0):
        d = hinf_tracking(get_model("pendulum_2rule", beta_deg=beta), AR_482, 100 * np.eye(2), Dr=DR_482,
                          gain_limits=(0.001, 10.0))
        vals[beta] = float(d.bound["value"])
    return Result(PUBLISHED["fixed_rho2"], vals[75.0], ("rel", 0.05),
                  f"beta of eq. (4.81) is not defined in the thesis (cos 75 deg used); min rho^2 is "
                  f"{vals[70.0]:.4f} at 70 deg and {vals[80.0]:.4f} at 80 deg, which brackets the printed value",
                  details={"beta_70": vals[70.0], "beta_80": vals[80.0]})


@item("thm4.7-plf-rho2", "thesis Sec. 4.5.2", "PLF min rho^2, pendulum (4.81) (reading A: Algorithm 4.2 run at a "
      "given level)")
def _thm47a(ctx):
    from tsfuzzy.controllers.lmi import hinf_tracking
    m, sysd = _pend(ctx)
    s, fixed_min = _reading_a(m, sysd, _pend_fixed, gain_of=_tracking_gains)
    fixed = hinf_tracking(m, AR_482, 100 * np.eye(2), Dr=DR_482, gain_limits=(0.001, 10.0))
    K = _tracking_gains(fixed)
    b, b_ok = _reading_b(sysd, fixed, K)
    return Result(PUBLISHED["plf_rho2"], s.value, ("abs", 0.005),
                  f"{_READING_A}.  To the printed one digit: the smallest passing level is in ({s.bracket[1]:.4g}, "
                  f"{s.value:.4g}] and no level below the Step-3 lower bound {s.lower_bound:.4g} (fixed-LF minimum on "
                  f"the factor-0.05 box) can pass; fixed-LF on the full box {fixed_min:.4f}.  Beside it, reading B "
                  f"(Step 4 minimizing rho^2 for the gains of the fixed-LF minimum design) gives {b:.3g} (sampled "
                  f"check {'passed' if b_ok else 'FAILED'}): those gains sit on the gain limit (max |K| = "
                  f"{np.abs(K).max():.0f}) and their frozen-parameter H-infinity norm^2 alone is ~2.3e-4, a real "
                  f"property of them, 40x below the printed 0.01 ({_READINGS})",
                  details={"bracket": list(s.bracket), "lower_bound": s.lower_bound, "fixed_min": fixed_min,
                           "factor": s.best.factor, "probes": len(s.probes), "reading_B": b,
                           "reading_B_sample_check": b_ok})


@item("table4.2-plf", "thesis Table 4.2", "printed PLF gains: min rho^2 under Thm 4.7 (designed for 0.05)", quick=True)
def _t42_plf(ctx):
    from tsfuzzy.controllers.lmi.parametric import plf_analysis
    _, sysd = _pend(ctx)
    return Result(PUBLISHED["table42_rho2"], float(plf_analysis(sysd, K42_PLF).gamma2),
                  ("below", PUBLISHED["table42_rho2"]), f"the printed gains are consistent with Thm 4.7 ({REF})")


@item("fig4.9", "thesis Figs. 4.9-4.11", "Table 4.2 PLF gains on MuJoCo (scenario thesis_4.5.2, 1 ms, 6 s): "
      "max |e| over 3-6 s")
def _fig49(ctx):
    from tsfuzzy import envs
    m, _ = _pend(ctx)
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", control_dt=1e-3, t_final=6.0)
    try:
        obs, _ = env.reset(seed=0)
        sl = env.unwrapped.obs_slices
        es, ts, term = [], [], False
        while True:
            x, xr = obs[sl["x"]], obs[sl["x_r"]]
            Kmu = np.einsum("i,imn->mn", m.memberships(x), K42_PLF)
            obs, _, term, trunc, info = env.step(Kmu[:, :2] @ (x - xr) + Kmu[:, 2:] @ xr)
            es.append(info["e"])
            ts.append(info["t"])
            if term or trunc:
                break
    finally:
        env.close()
    es, ts = np.array(es), np.array(ts)
    amp = 5.0 / abs(complex(3.0, 3.0))      # |H(j1)| of the reference model (4.82) driven at 1 rad/s
    err = float(np.abs(es[ts >= 3.0]).max()) if not term else float("inf")
    return Result("tracks (Figs. 4.9-4.11)", err, ("below", 0.1 * amp),
                  f"'tracks' read as: |e| after 3 s below 10 % of the reference amplitude bound {amp:.3f} "
                  "(the fixed-LF gains need <= 0.27 ms by controllers.stepsize; tests/seeds/test_thesis_ch4.py)",
                  details={"terminated": bool(term), "t_end": float(ts[-1])})


for _tab, _sys, _P, _K, _level, _eq in (("4.1", _lee4, P41, K41_PLF, 0.1, "(4.38)"),
                                        ("4.2", _pend, P42, K42_PLF, 0.05, "(4.69)-(4.70)")):
    def _printed_P(ctx, system=_sys, P=_P, K=_K, level=_level, eq=_eq, tab=_tab):
        from tsfuzzy.controllers.lmi.parametric import check_plf
        _, sysd = system(ctx)
        c = check_plf(sysd, K, P[0], np.stack(P[1:]), level, n_samples=100)
        extra = ("; the worst vertex (theta = (1, 1, 1), rate (-4, -4, -4), rule 2) reaches +5.7, and our own "
                 "certificate for the same gains rounded to 3 digits keeps its margin: not a rounding effect.  Thm "
                 "4.7 prints the rate term as '- (P(omega) - P0)', the proof (4.74) as + dP/dt (the code's): on the "
                 "symmetric rate box {-4, 4}^3 the two are the same conditions with omega -> -omega, and the printed "
                 "P fails the printed form by the same +5.72 at rate (4, 4, 4)" if tab == "4.2" else "")
        test = ("test_thesis_ch4.py::test_table_4_2_printed_P_fails_the_printed_minus_rate_form_too" if tab == "4.2"
                else "test_thesis_ch4.py::test_table_4_1_printed_plf_gains_cannot_reach_0_1")
        return Result(f"P(theta) certifies {level:g}", float(c["max_eig_condition"]), ("below", 0.0),
                      f"the printed P(theta) with the printed PLF gains violates {eq} at sampled points of the box "
                      f"(P(theta) > 0 holds: lambda_min {c['min_eig_P']:.3g}){extra}",
                      details={"min_eig_P": float(c["min_eig_P"]), "n_samples": int(c["n_samples"])},
                      shown_by=f"tests/seeds/{test}")
    item(f"table{_tab}-printed-P", f"thesis Table {_tab}", f"printed P0..P{len(_P) - 1} with the printed PLF gains at "
         f"level {_level:g}: largest lambda_max of the blended condition (numpy, 100 samples + vertices)",
         quick=True)(_printed_P)


@item("fig4.2", "thesis Figs. 4.2-4.3", "printed Table 4.1 fixed-LF gains on the (4.30) ODE env (scenario "
      "thesis_4.5.1: x(0) = 0, square waves, RK4 1 ms, 15 s): int z'z / int w'w against gamma^2 = 0.1")
def _fig42(ctx):
    from ..thesis_ch4_figs import lee4_run

    r = lee4_run(K41_FLF, scenario="thesis_4.5.1", t_final=15.0,
                     physics_dt=1e-3)
    ratio = float(r["ratio"]) if r["completed"] else float("inf")
    return Result("int z'z / int w'w <= gamma^2 = 0.1 (x(0) = 0)", ratio, ("below", 0.1),
                  f"from x(0) = 0 the certificate (Thm 4.4, these gains pass at 0.1) reads int z'z + V(T) <= "
                  f"gamma^2 int w'w; the square waves are far from the worst case, so the ratio sits decades below "
                  f"the level. Peak |x1| {r['max_abs_x'][0]:.3g} (Fig. 4.2: about 0.25), peak |u| "
                  f"{r['max_abs_u']:.3g} (Fig. 4.3: about 2) (tests/seeds/test_thesis_ch4_figs_2_5.py)",
                  details={"max_abs_x1": float(r["max_abs_x"][0]), "max_abs_u": float(r["max_abs_u"]),
                           "int_ww": float(r["int_ww"])})
