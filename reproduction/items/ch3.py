"""Thesis Chapter 3: guaranteed-cost tracking (Thm 3.2 on the 9-rule manipulator, Sec. 3.5.1;
Thm 3.4 on the cart-pole, Sec. 3.5.2, Table 3.1) and the simulations of Figs. 3.4 and 3.9 on MuJoCo."""
from __future__ import annotations

import math

import numpy as np

from tsfuzzy.models.printed import thesis_3_5_1 as P351
from tsfuzzy.models.printed.thesis_3_5_2 import TABLE31_J0, TABLE31_K

from .core import Result, cached, column, item

AR_359 = np.array([[0.0, 1.0], [-4.0, -3.0]])
# Table 3.1 K11 (rules 1..5) and J0 for the two weight sets (Q, R)
TABLE31_K11 = {qr: K[0] for qr, K in TABLE31_K.items()}
SEC351 = {"a": P351.CASE1_A, "alpha": P351.CASE1_ALPHA, "J0": P351.CASE1_J0, "case2_alpha": P351.CASE2_ALPHA,
          "case2_J0": P351.CASE2_J0}
REF = "tests/seeds/test_lmi_seed_numbers.py"


def _gc351(ctx):
    from tsfuzzy.controllers.examples import design_manipulator_gc
    return cached(ctx, "gc351", design_manipulator_gc)


@item("thm3.2-J0", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1 (Q = 25e3 I, R = 0.5 I): J0")
def _thm32(ctx):
    d = _gc351(ctx)
    return Result(SEC351["J0"], float(d.bound["value"]), ("rel", 0.05),
                  "ours is 3.2x lower: the printed solution (a, alpha, P of p. 59) satisfies Thm 3.2 but its J0 is "
                  "not alpha + a^2 int r'r (that is 6.489e9), and the printed gains certify 1.96e8 at best "
                  "(fixed-gain analysis); the printed point is feasible, not optimal",
                  details={"alpha": d.bound["alpha"], "a": d.bound["a"]},
                  shown_by=f"{REF}::test_sec351_printed_solution_satisfies_thm_3_2_but_its_J0_is_not_alpha_plus_a2_int_rr")


@item("thm3.2-a", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1: attenuation a")
def _thm32_a(ctx):
    return Result(SEC351["a"], float(_gc351(ctx).bound["a"]), ("rel", 0.05),
                  "a different point of the same LMIs: ours minimizes J0 = alpha + a^2 int r'r; the printed a and "
                  "alpha satisfy Thm 3.2 to print precision but are not its minimizer: the printed gains certify "
                  "1.96e8 at best, ours 9.74e7", shown_by=_CASE1_GAINS_TEST)


@item("thm3.2-alpha", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1: alpha >= x_bar0' P x_bar0")
def _thm32_alpha(ctx):
    return Result(SEC351["alpha"], float(_gc351(ctx).bound["alpha"]), ("rel", 0.05),
                  "as for a: ours trades a larger alpha for a 8x smaller a; the printed P gives "
                  "x_bar0' P x_bar0 = 50968, "
                  "consistent with the printed alpha; not the minimizer (item thm3.2-a)", shown_by=_CASE1_GAINS_TEST)


_CASE1_GAINS_TEST = f"{REF}::test_sec351_printed_gains_certify_no_lower_bound_than_our_optimum"


def _gc351_case2(ctx):
    """Case 2 (Q = 10e3 I, R = 2 I), taken at the central point (J0 within 1e-5 of the minimum) as case 1."""
    def make():
        from tsfuzzy.controllers.examples import A_R_354, X_R0_351, reference_354
        from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, reference_energy
        from tsfuzzy.controllers.lmi.cost import CENTER
        from tsfuzzy.models.library import get_model
        return guaranteed_cost_tracking(get_model("two_link_9rule"), 10e3 * np.eye(4), 2.0 * np.eye(2), A_R_354,
                                        [0.5, 0.0, -0.5, 0.0], list(X_R0_351), reference_energy(reference_354, 30.0),
                                        center=CENTER)
    return cached(ctx, "gc351-case2", make)


@item("thm3.2-J0-case2", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 2 (Q = 10e3 I, R = 2 I): J0")
def _thm32b(ctx):
    d = _gc351_case2(ctx)
    return Result(SEC351["case2_J0"], float(d.bound["value"]), ("rel", 0.05),
                  "ours is lower; the printed J0 does not follow from the printed gains and alpha: with alpha = "
                  "2.1e4 the vertex conditions of the printed rules 1, 5, 9 alone need J0 >= 5.98e8 (item "
                  "thm3.2-case2-printed)",
                  details={"alpha": d.bound["alpha"], "printed_alpha": SEC351["case2_alpha"]}, shown_by=_CASE2_TEST)


_CASE2_TEST = f"{REF}::test_sec351_case2_printed_alpha_and_J0_cannot_hold_with_the_printed_gains"


@item("thm3.2-case2-printed", "thesis Sec. 3.5.1", "Theorem 3.2 case 2: the least J0 that the printed gains of "
      "rules 1, 5, 9 (any completion) certify with the printed alpha = 2.1e4 (vertex conditions, int r'r = 1920)",
      quick=True)
def _thm32b_printed(ctx):
    from tsfuzzy.controllers.examples import A_R_354
    from tsfuzzy.controllers.lmi import guaranteed_cost_of_gains
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.printed import thesis_3_5_1 as T
    args = (get_model("two_link_9rule"), T.CASE2_K1, T.CASE2_K2, T.CASE2_Q * np.eye(4), T.CASE2_R * np.eye(2),
            A_R_354, [0.5, 0.0, -0.5, 0.0], [-0.5, 0.0, 0.5, 0.0])
    fixed = guaranteed_cost_of_gains(*args, 1920.0, rules=T.CASE2_RULES, alpha=T.CASE2_ALPHA)
    free = guaranteed_cost_of_gains(*args, 1920.0, rules=T.CASE2_RULES)
    low = guaranteed_cost_of_gains(*args, 91.9, rules=T.CASE2_RULES, alpha=T.CASE2_ALPHA)
    implied_a2 = (T.CASE2_J0 - T.CASE2_ALPHA) / 1920.0
    return Result(T.CASE2_J0, fixed.J0, ("rel", 0.05),
                  f"the printed alpha and J0 cannot both hold for the printed gains: at mu = e_i the double sum is "
                  f"Phi_ii, so the vertex conditions of rules 1, 5, 9 bound every completion of the gains from below "
                  f"(controllers.lmi.guaranteed_cost_of_gains, rules=...); with x_bar0' P x_bar0 <= 2.1e4 they need "
                  f"a^2 >= {fixed.a2:.4g}, the printed pair implies a^2 = {implied_a2:.4g}.  With alpha free the "
                  f"least J0 is {free.J0:.4g} (alpha {free.alpha:.3g}) < 1.2716e8; read with int r'r = 91.9 (what "
                  f"case 1's printed a, alpha, J0 imply) the printed pair is possible (J0 >= {low.J0:.4g})",
                  details={"a2_needed": fixed.a2, "a2_implied": implied_a2, "J0_alpha_free": free.J0,
                           "alpha_free": free.alpha, "J0_int_rr_91.9": low.J0}, shown_by=_CASE2_TEST)


def _gc352(ctx, q, r):
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, reference_energy
    from tsfuzzy.models.library import get_model

    def make():
        E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
        return guaranteed_cost_tracking(get_model("cartpole_5rule"), q * np.eye(2), r, AR_359, [math.pi / 3, 0.0],
                                        [0.0, 0.0], E)
    return cached(ctx, f"gc352-{q:g}-{r:g}", make)


_T31_EXPL = ("Table 3.1's gains are near-optimal for Thm 3.4: the best J0 they certify (fixed-gain analysis, P, a, "
             "eps free) is 5.32e7 / 2.77e7, within 1.2 % of our optimum -- the printed J0 is 24x what its own gains "
             "certify and does not follow from (3.44)-(3.47) "
             "")
_T31_TEST = f"{REF}::test_table_3_1_gains_against_their_own_best_bound"

for _q, _r, _case, _ql in ((1e5, 1.0, 1, "1e5"), (5e4, 2.0, 2, "5e4")):
    def _j0(ctx, q=_q, r=_r):
        d = _gc352(ctx, q, r)
        return Result(TABLE31_J0[(q, r)], float(d.bound["value"]), ("rel", 0.05), _T31_EXPL, shown_by=_T31_TEST)

    def _k11(ctx, q=_q, r=_r):
        d = _gc352(ctx, q, r)
        ours = np.asarray(d.gains["K1"])[:, 0, 0]
        ratio = ours / np.array(TABLE31_K11[(q, r)])
        return Result(TABLE31_K11[(q, r)], column(ours), ("rel", 0.1),
                      f"not identifiable: the optimum of Thm 3.4 is flat in K (ours K11 = {ratio.min():.2f}-"
                      f"{ratio.max():.2f} x the printed at a lower J0; the printed gains certify within 1.2 % of our "
                      f"optimum)", details={"ratio_ours_over_printed": column(ratio)}, shown_by=_T31_TEST)

    item(f"thm3.4-J0-case{_case}", "thesis Sec. 3.5.2",
         f"Theorem 3.4, cart-pole, Table 3.1 weights Q = {_ql} I, R = {_r:g}: J0")(_j0)
    item(f"table3.1-K11-case{_case}", "thesis Table 3.1",
         f"Theorem 3.4 gains, Q = {_ql} I, R = {_r:g}: K11 of rules 1-5")(_k11)


# ------------------------------------------------------------------ Figs. 3.4-3.6 and 3.9 (MuJoCo)
def _tracks(out, angles, amplitude):
    """max |e| of the angle states after the transient, and 10 % of the reference amplitude (the bound it is
    held to)."""
    late = np.asarray(out["metrics"]["error_after_transient_per_state"], float)
    return float(late[angles].max()), 0.1 * amplitude


def _fig34_run(ctx, d, name, title, ref="tests/seeds/test_e2e_thesis.py"):
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout
    out = rollout(EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1"), load_source(d), out_dir=ctx.out / name,
                  title=title)
    amp = float(np.abs(out["traj"]["x_r"][:, [0, 2]]).max())
    err, bound = _tracks(out, [0, 2], amp)
    c = out["metrics"]["certificate"]
    if out["traj"]["termination"]:
        err = float("inf")
    return Result("tracks (Figs. 3.4-3.6)", err, ("below", bound),
                  f"'tracks' read as: angle errors after the transient below 10 % of the reference amplitude "
                  f"({amp:.3f} rad); measured J = {c['measured']:.3g} <= J0 = {c['bound']:.3g} ({ref})",
                  [f"{name}/trajectory.png"],
                  details={"per_state": out["metrics"]["error_after_transient_per_state"], "J": c["measured"],
                           "termination": out["traj"]["termination"]})


@item("fig3.4", "thesis Figs. 3.4-3.6", "Thm 3.2 case 1 on MuJoCo (eq. 3.54/3.55, 30 s, limits 25/15 N m): "
      "max |e_angle| after 7.5 s [rad]")
def _fig34(ctx):
    from tsfuzzy.controllers.examples import design_manipulator_gc
    from tsfuzzy.controllers.lmi.core import solve_options

    # the design tests/seeds/test_e2e_thesis.py runs (conftest gc_design: the point cvxpy + Clarabel returns)
    with solve_options(solver="CVXPY_CLARABEL", center=None):
        d = design_manipulator_gc(relaxation="tanaka_wang")
    return _fig34_run(ctx, d, "fig3_4", "thesis Fig. 3.4: Thm 3.2 case 1 on MuJoCo")


@item("fig3.4-case2", "thesis Figs. 3.4-3.6", "Thm 3.2 case 2 (Q = 10e3 I, R = 2 I) on MuJoCo (eq. 3.54/3.55, 30 s, "
      "limits 25/15 N m): max |e_angle| after 7.5 s [rad]")
def _fig34b(ctx):
    return _fig34_run(ctx, _gc351_case2(ctx), "fig3_4_case2", "thesis Figs. 3.4-3.6: Thm 3.2 case 2 on MuJoCo",
                      ref="no seed test runs case 2")


@item("fig3.9", "thesis Fig. 3.9", "Thm 3.4 (Table 3.1 weights) on MuJoCo, m = 2.5 + 0.5 sin^2 5t, M = 9 + sin 4t, "
      "eq. (3.59), 20 s: max |e1| after 5 s [rad]")
def _fig39(ctx):
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout

    d = _gc352(ctx, 1e5, 1.0)
    out = rollout(EpisodeConfig("TSFuzzy/CartPole-v0", scenario="thesis_3.5.2"), load_source(d), transient=5.0,
                  out_dir=ctx.out / "fig3_9", title="thesis Fig. 3.9: Thm 3.4 on MuJoCo")
    amp = float(np.abs(out["traj"]["x_r"][:, 0]).max())
    err, bound = _tracks(out, [0], amp)
    return Result("tracks (Fig. 3.9)", err, ("below", bound),
                  f"'tracks' read as: |e1| after 5 s below 10 % of the reference amplitude ({amp:.3f} rad, "
                  "= 5/|3 + 3j|); the set-up leaves the model's domain |x1| <= pi/3, |x2| <= 4 in the transient, "
                  "so the certificate holds but does not apply (tests/seeds/test_e2e_thesis.py)",
                  ["fig3_9/trajectory.png"],
                  details={"per_state": out["metrics"]["error_after_transient_per_state"]})


# ------------------------------------------------------------------ Fig. 3.7: reference (3.56)-(3.57)
@item("fig3.7", "thesis Fig. 3.7", "Thm 3.2 (Q = 25e3 I, R = 0.5 I) with the reference (3.56)/(3.57) on MuJoCo "
      "(scenario thesis_3.5.1_eq3.56, 30 s, limits 25/15 N m): max |e_angle| after 7.5 s [rad]")
def _fig37(ctx):
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, reference_energy
    from tsfuzzy.controllers.lmi.cost import CENTER
    from tsfuzzy.envs.presets import REFERENCES
    from tsfuzzy.models.library import get_model
    ref = REFERENCES["eq3.56"].spec          # A_r of (3.56), r(t) = [0, 0.5 sin 2t, 0, 2 cos 2t] of (3.57)
    d = guaranteed_cost_tracking(get_model("two_link_9rule"), 25e3 * np.eye(4), np.diag([0.5, 0.5]), ref.A_r,
                                 [0.5, 0.0, -0.5, 0.0], list(ref.x0), reference_energy(ref.r, 30.0), center=CENTER)
    res = _fig34_run(ctx, d, "fig3_7", "thesis Fig. 3.7: Thm 3.2 with eq. (3.56)/(3.57) on MuJoCo",
                     ref="tests/seeds/test_e2e_thesis.py::test_fig_3_7_reference_3_56_tracks_on_mujoco, marked long")
    res.published = "closely tracks (Fig. 3.7)"
    res.details["J0"] = float(d.bound["value"])
    return res
