"""Thesis Chapter 3: guaranteed-cost tracking (Thm 3.2 on the 9-rule manipulator, Sec. 3.5.1;
Thm 3.4 on the cart-pole, Sec. 3.5.2, Table 3.1) and the simulations of Figs. 3.4 and 3.9 on MuJoCo."""
from __future__ import annotations

import math

import numpy as np

from .core import Result, cached, column, item

AR_359 = np.array([[0.0, 1.0], [-4.0, -3.0]])
# Table 3.1 K11 (rules 1..5) and J0 for the two weight sets (Q, R)
TABLE31_K11 = {(1e5, 1.0): [15213, 15862, 14646, 12155, 5978.4], (5e4, 2.0): [5382.8, 5611.4, 5180.7, 4300.6, 2187.1]}
TABLE31_J0 = {(1e5, 1.0): 1.26e9, (5e4, 2.0): 6.65e8}
SEC351 = {"a": 1838.4, "alpha": 5.1e4, "J0": 3.108e8, "case2_alpha": 2.1e4, "case2_J0": 1.2716e8}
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
                  f"(fixed-gain analysis); the printed point is feasible, not optimal ({REF}::test_sec351_*)",
                  details={"alpha": d.bound["alpha"], "a": d.bound["a"]})


@item("thm3.2-a", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1: attenuation a")
def _thm32_a(ctx):
    return Result(SEC351["a"], float(_gc351(ctx).bound["a"]), ("rel", 0.05),
                  "a different point of the same LMIs: ours minimizes J0 = alpha + a^2 int r'r; the printed a and "
                  f"alpha satisfy Thm 3.2 to print precision but are not its minimizer ({REF})")


@item("thm3.2-alpha", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1: alpha >= x_bar0' P x_bar0")
def _thm32_alpha(ctx):
    return Result(SEC351["alpha"], float(_gc351(ctx).bound["alpha"]), ("rel", 0.05),
                  "as for a: ours trades a larger alpha for a 8x smaller a; the printed P gives "
                  "x_bar0' P x_bar0 = 50968, "
                  f"consistent with the printed alpha ({REF})")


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
                  "ours is lower, as in case 1: the printed J0 is an upper bound from a non-optimal solution "
                  "(the thesis prints alpha and J0 only for this case; a and P not printed, 3 of 9 gains)",
                  details={"alpha": d.bound["alpha"], "printed_alpha": SEC351["case2_alpha"]})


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
             f"certify and does not follow from (3.44)-(3.47) "
             f"({REF}::test_table_3_1_gains_against_their_own_best_bound)")

for _q, _r, _case, _ql in ((1e5, 1.0, 1, "1e5"), (5e4, 2.0, 2, "5e4")):
    def _j0(ctx, q=_q, r=_r):
        d = _gc352(ctx, q, r)
        return Result(TABLE31_J0[(q, r)], float(d.bound["value"]), ("rel", 0.05), _T31_EXPL)

    def _k11(ctx, q=_q, r=_r):
        d = _gc352(ctx, q, r)
        ours = np.asarray(d.gains["K1"])[:, 0, 0]
        ratio = ours / np.array(TABLE31_K11[(q, r)])
        return Result(TABLE31_K11[(q, r)], column(ours), ("rel", 0.1),
                      f"not identifiable: the optimum of Thm 3.4 is flat in K (ours K11 = {ratio.min():.2f}-"
                      f"{ratio.max():.2f} x the printed at a lower J0; the printed gains certify within 1.2 % of our "
                      f"optimum) ({REF})", details={"ratio_ours_over_printed": column(ratio)})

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
