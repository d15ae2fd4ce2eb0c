"""Thesis Chapter 5: fuzzy descriptor systems -- example (5.23)/(5.24) with Theorem 5.2 (Sec. 5.3.3,
Fig. 5.1) and the two-link descriptor model of Sec. 5.7.1 (Tables 5.1-5.4, Figs. 5.6-5.8).
Functions of ``controllers.lmi.descriptor`` and ``models.descriptor``; the printed matrices from
``models.printed`` (thesis_5_3_3, thesis_5_7_1)."""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.printed.thesis_5_3_3 import AR as AR_5
from tsfuzzy.models.printed.thesis_5_3_3 import DR as DR_5
from tsfuzzy.models.printed.thesis_5_3_3 import X_PRINTED, printed_gains
from tsfuzzy.models.printed.thesis_5_7_1 import FLF_K1, FLF_K2, PLF_K1, PLF_K2
from tsfuzzy.models.printed.thesis_5_7_1 import X_PRINTED as X571_PRINTED
from tsfuzzy.models.printed.thesis_5_7_1 import per_rule as _per_rule

from .core import Result, column, item

REF = "tests/seeds/test_thesis_ch5.py"


@item("ch5-ex5.23-printed", "thesis Sec. 5.3.3", "printed X, K of (5.23)/(5.24) in Thm 5.2 (phi = 4, rho^2 = 0.01): "
      "largest lambda_max of the conditions", quick=True)
def _printed(ctx):
    from tsfuzzy.controllers.lmi.descriptor import check_descriptor_lmis
    from tsfuzzy.models.descriptor import descriptor_1dof
    K1, K2 = printed_gains()
    c = check_descriptor_lmis(descriptor_1dof(), AR_5, 0.1, DR_5, 0.01, X_PRINTED, K1, K2)
    def worst(phi):
        m = descriptor_1dof(phi=phi)
        return check_descriptor_lmis(m, AR_5, 0.1, DR_5, 0.01, X_PRINTED, K1, K2)["max_condition"]

    def edge(inside, outside):          # bisection of the feasible sector's end to 1e-4
        for _ in range(14):
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if worst(mid) < 0 else (inside, mid)
        return inside
    lo, hi = edge(3.5, 3.0), edge(3.5, 4.0)
    return Result("satisfies Thm 5.2", float(c["max_condition"]), ("below", 0.0),
                  f"with the printed phi = 4 the i = 1 conditions fail (the i = 2 ones hold); not the 3-digit "
                  f"rounding of X31/X33; the printed point satisfies every condition for phi in [{lo:.4f}, {hi:.4f}] "
                  f"(bisected to 1e-4): it was computed for a smaller cubic-term sector than the printed phi = 4",
                  details={"phi_range": [lo, hi], "min_eig_S": float(c["min_eig_S"])},
                  shown_by=f"{REF}::test_printed_X_and_K_satisfy_thm_5_2_only_for_a_smaller_sector")


@item("ch5-ex5.23-design", "thesis Sec. 5.3.3", "Theorem 5.2 on (5.23)/(5.24), Q = 0.1 I: feasible at rho^2 = 0.01",
      quick=True)
def _design(ctx):
    from tsfuzzy.controllers.lmi.descriptor import descriptor_hinf_tracking
    from tsfuzzy.models.descriptor import descriptor_1dof
    d = descriptor_hinf_tracking(descriptor_1dof(), AR_5, 0.1 * np.eye(2), Dr=DR_5, rho2=0.01)
    dmin = descriptor_hinf_tracking(descriptor_1dof(), AR_5, 0.1 * np.eye(2), Dr=DR_5)
    return Result("feasible", "feasible" if d.verified else "not verified", ("equal", None),
                  f"our X, K differ from the printed ones (one point of a feasible set); min rho^2 of the same LMIs: "
                  f"{dmin.rho2:.3g}", details={"min_rho2": float(dmin.rho2)})


@item("ch5-fig5.1", "thesis Fig. 5.1", "printed (5.23) gains, x0 = [0.5, 0], w = sin 5t, r = 2 sin(t/2), RK4 4 ms, "
      "12 s: max |e| after 8 s", quick=True)
def _fig51(ctx):
    from tsfuzzy.controllers.lmi.descriptor import DescriptorDesign, descriptor_control
    from tsfuzzy.models.descriptor import descriptor_1dof, simulate
    m = descriptor_1dof()
    K1, K2 = printed_gains()
    d = DescriptorDesign("printed (5.23)", K1, K2, X_PRINTED, 0.01, False, {}, None, None, m)
    res = simulate(m, descriptor_control(d), [0.5, 0.0], 12.0, 4e-3, w=lambda t: [np.sin(5 * t)],
                   reference=(AR_5, DR_5, lambda t: [2 * np.sin(t / 2)], [0.0, 0.0]))
    e = res["x"] - res["x_r"]
    late = res["t"] > 8.0
    amp = float(np.abs(res["x_r"][:, 0]).max())
    return Result("tracks (Fig. 5.1)", float(np.abs(e[late]).max()), ("below", 0.1 * amp),
                  f"'tracks' read as: |e| after 8 s below 10 % of the reference amplitude ({amp:.3f}); max |u| = "
                  f"{np.abs(res['u']).max():.2f} ({REF})")


@item("ch5-t5.4-dE", "thesis Table 5.4", "two-link descriptor model: det of the velocity block of E_5 + dE at the "
      "printed |dE_24| bound", quick=True)
def _t54(ctx):
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    Ev = m.E[4][np.ix_([1, 3], [1, 3])]
    dE = m.plant.meta["dE_bounds"][4]
    det = float(np.linalg.det(Ev + dE * np.array([[0, 1], [1, 0]])))
    return Result("E + dE regular (robust design with dE, Thms 5.4-5.8)", det, ("above", 0.0),
                  f"independent computation: with |dE_24| = |dE_42| <= {dE:.3f} the velocity block of E_5 (theta = 0, "
                  f"det {np.linalg.det(Ev):.3f}) reaches det {det:.3f} < 0, so E + dE is singular inside the "
                  f"uncertainty "
                  f"set and no robust certificate with the exact dE term exists; the designs here use dA only",
                  shown_by=f"{REF}::test_table_5_4_delta_E_makes_E_singular")


@item("ch5-fig5.6", "thesis Figs. 5.6-5.8", "printed PLF gains on MuJoCo (scenario thesis_5.7.1_x0, 0.5 ms step, 3 s, "
      "velocity bounds lifted): max |e| over 2-3 s")
def _fig56(ctx):
    from tsfuzzy import envs
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    K1, K2 = np.array(PLF_K1), np.array(PLF_K2)
    # the PLF gains' fastest mode is 1846 1/s: h |lambda| = 0.92 <= 1.5 at 0.5 ms (1 ms does not resolve it); the
    # thesis's own Fig. 5.6 transient leaves the velocity bounds [-5, 5] of the scenario's domain
    domain = [[-np.pi / 3, np.pi / 3], [-np.inf, np.inf], [-np.pi / 3, np.pi / 3], [-np.inf, np.inf]]
    env = envs.make_env("TSFuzzy/TwoLink-v0", scenario="thesis_5.7.1_x0", physics_dt=5e-4, control_dt=5e-4,
                        t_final=3.0, domain=domain)
    try:
        obs, _ = env.reset(seed=0)
        sl = env.unwrapped.obs_slices
        es, ts, xr_all, term = [], [], [], False
        while True:
            x, xr = obs[sl["x"]], obs[sl["x_r"]]
            mu = m.plant.memberships(x)
            u = np.einsum("i,imn->mn", mu, K1) @ (x - xr) + np.einsum("i,imn->mn", mu, K2) @ xr
            obs, _, term, trunc, info = env.step(u)
            es.append(info["e"])
            ts.append(info["t"])
            xr_all.append(xr)
            if term or trunc:
                break
    finally:
        env.close()
    es, ts, xr_all = np.array(es), np.array(ts), np.array(xr_all)
    amp = float(np.abs(xr_all[:, [0, 2]]).max())
    err = float(np.abs(es[ts >= 2.0]).max()) if not term else float("inf")
    return Result("tracks (Figs. 5.6-5.8)", err, ("below", 0.1 * amp),
                  f"'tracks' read as: |e| after 2 s below 10 % of the reference amplitude ({amp:.3f} rad); masses "
                  f"1 + 0.05 sin 2t / 1 + 0.05 cos 2t, torques w1/w2, the scenario's 25/15 N m limits ({REF571})",
                  details={"terminated": bool(term), "per_state": column(np.abs(es[ts >= 2.0]).max(axis=0))})

# ------------------------------------------------------------------ Sec. 5.7.1, the printed PLF point
AR_581 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
DR_581 = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
REF571 = "tests/seeds/test_thesis_ch5_uncertain.py"


@item("ch5-5.7.1-plf-level", "thesis Sec. 5.7.1", "printed X0, X1, X2 and PLF gains, dissipation inequality (5.66) "
      "at rho^2 = 0.001 on the box (numpy, dA only): largest eigenvalue", quick=True)
def _s571_level(ctx):
    from tsfuzzy.controllers.lmi.descriptor import check_descriptor_robust
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    K1, K2 = _per_rule(PLF_K1), _per_rule(PLF_K2)
    X0, Xl = X571_PRINTED[0], X571_PRINTED[1:]

    def chk(rho2):
        return check_descriptor_robust(m, K1, K2, X0, Xl, AR_581, 0.01 * np.eye(4), DR_581, rho2, pairing="same",
                                       n_samples=200)
    c = chk(1e-3)
    lower = {lv: bool(chk(lv)["passed"]) for lv in (1e-4, 3e-5, 1e-5)}
    passing = min([1e-3] + [lv for lv, ok in lower.items() if ok])
    failing = max([0.0] + [lv for lv, ok in lower.items() if not ok])
    return Result("certifies rho^2 = 0.001", float(c["max_eig"]), ("below", 0.0),
                  f"S(nu) > 0 (lambda_min {c['min_eig_S']:.2f}); at 216 points (vertices + random theta, rates, "
                  f"memberships) the inequality holds down to {passing:g} and fails at {failing:g}: the printed point "
                  f"is good for a lower level than printed (between {failing:g} and {passing:g} on these points); "
                  f"Table 5.4's dE is left out (it makes E singular, item ch5-t5.4-dE) ({REF571})",
                  details={"passed": {f"{k:g}": v for k, v in lower.items()}})


@item("ch5-5.7.1-fixed-gains", "thesis Sec. 5.7.1", "printed fixed-LF gains (rho^2 = 0.001): fixed-LF Thm 5.6 for "
      "given gains on the full box at 0.001 (dA only)")
def _s571_fixed(ctx):
    from tsfuzzy.controllers.lmi.descriptor import descriptor_fixed_analysis
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    res = {}
    for name, (K1, K2) in (("fixed-LF", (FLF_K1, FLF_K2)), ("PLF", (PLF_K1, PLF_K2))):
        try:
            an = descriptor_fixed_analysis(m, _per_rule(K1), _per_rule(K2), AR_581, 0.01 * np.eye(4), Dr=DR_581,
                                           rho2=1e-3)
            res[name] = "feasible" if an["report"].passed else "not verified"
        except Exception as exc:     # noqa: BLE001 - an infeasible certificate is a result here
            res[name] = f"{type(exc).__name__}"
    return Result("feasible", res["fixed-LF"], ("equal", None),
                  f"a consistency check of the model of Tables 5.1-5.3 and Thm 5.6: the printed fixed-LF gains pass; "
                  f"so do the printed PLF gains ({res['PLF']}): Algorithm 5.1 could have stopped at c = 1 with them "
                  f"({REF571})", details=res)


@item("ch5-5.7.1-multiconvexity", "thesis Sec. 5.7.1", "printed X1, X2: multiconvexity (5.79) Pi_li = He(A*_il X_l) "
      ">= 0, largest lambda_min over l, i", quick=True)
def _s571_multiconvex(ctx):
    from tsfuzzy.controllers.lmi.descriptor.uncertain import uncertain_descriptor_data
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    data = uncertain_descriptor_data(two_link_descriptor_9rule())
    mins = []
    for l in range(2):
        X = {k: np.asarray(v, float) for k, v in X571_PRINTED[l + 1].items()}
        Z = np.zeros((4, 4))
        Xf = np.block([[X["X11"], X["X21"].T, Z], [X["X21"], X["X22"], Z], [X["X31"], X["X32"], X["X33"]]])
        for i in range(9):
            Al = np.zeros((12, 12))          # A*_il on x* = (e, x_r, e'), eq. (5.7); B is certain: B*_l = 0
            Al[8:, :4] = data.Al[l, i]
            Al[8:, 4:8] = data.Al[l, i] - data.El[l, i] @ AR_581
            Al[8:, 8:] = -data.El[l, i]
            P = Al @ Xf
            mins.append(float(np.linalg.eigvalsh(P + P.T)[0]))
    return Result("Pi_li >= 0 (Thm 5.8)", max(mins), ("above", 0.0),
                  f"fails for every l, i (worst {min(mins):.3g}): the printed X1, X2 cannot be a solution of Theorem "
                  f"5.8 as printed, although the inequality it certifies holds on the sampled box (previous item) "
                  "(numpy evaluation of the printed X)", details={"worst": min(mins)},
                  shown_by=f"{REF571}::test_printed_X_slopes_violate_multiconvexity_5_79")


@item("ch5-fig5.3", "thesis Figs. 5.3-5.5", "printed PLF gains on MuJoCo (scenario thesis_5.7.1: zero start, 0.5 ms, "
      "2 s): int e'Qe / int (w'w + r'r) against rho^2 = 0.001")
def _fig53(ctx):
    from ..thesis_ch5 import run_5_7_1

    r = run_5_7_1(np.array(PLF_K1), np.array(PLF_K2), t_final=2.0, physics_dt=5e-4, transient=1.0,
                      scenario="thesis_5.7.1")
    ratio = float(r["ratio"]) if r["completed"] else float("inf")
    return Result("ratio <= rho^2 = 0.001 (V(0) = 0)", ratio, ("below", 1e-3),
                  f"from the zero state V(0) = 0, so (5.5) reads int e'Qe <= rho^2 int (w'w + r'r); measured far below "
                  f"the level, unsaturated (max |u| {np.round(r['max_abs_u_cmd'], 1).tolist()} N m < 25/15); max |e| "
                  f"over 1-2 s {np.round(r['max_abs_e_after_transient'], 4).tolist()} (tests/seeds/"
                  "test_thesis_ch5_figs_3_5.py)",
                  details={"max_abs_e_after_transient": column(r["max_abs_e_after_transient"])})
