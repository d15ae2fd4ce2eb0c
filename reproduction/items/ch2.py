"""Thesis Chapter 2: interval identification (Example 2.3.2, Tables 2.1, 2.3, 2.4, 2.5, the buck
converter of Sec. 2.5.2), by the LP (2.17) with interval bounds from ``models.interval``.  The same
computations and tolerances as tests/seeds/test_thesis_ch2_identification.py."""
from __future__ import annotations

import itertools
import math
import time

import numpy as np

from tsfuzzy.models.printed.thesis_2_5 import BUCK_A, BUCK_B, BUCK_DB
from tsfuzzy.models.printed.thesis_2_models import TABLE_2_1, TABLE_2_3, TABLE_2_4_UPPER, TABLE_2_5

from .core import Result, cached, column, item

PI = math.pi

REF = "tests/seeds/test_thesis_ch2_identification.py"


# ------------------------------------------------------------------ Example 2.3.2
@item("ch2-ex232-constraints", "thesis Sec. 2.3.2", "Example 2.3.2: LP constraint counts (sets I, II; [1] l-inf)",
      quick=True)
def _ex232(ctx):
    from tsfuzzy.models.fuzzy import RuleBase
    from tsfuzzy.models.identify import identify_interval, skrjanc_interval, uniform_premise
    from tsfuzzy.models.interval import bounds, cos, sin

    V = 0.021 * np.arange(-47, 48)

    def g(v, p):
        (x,), (gam,) = v, p
        return cos(x) * sin(x) + gam * sin(8 * x)

    lo, hi = bounds(g, [V], [(0.0, 0.2)])
    counts, times = [], []
    for nsets in (8, 7):
        mu = RuleBase((uniform_premise("v", 0, -1.0, 1.0, nsets),)).memberships(V[:, None])
        t = time.perf_counter()
        counts.append(identify_interval(V[:, None], lo, hi, mu).n_constraints)
        times.append(time.perf_counter() - t)
        if nsets == 8:
            linf = skrjanc_interval(V[:, None], lo, hi, mu, norm="linf").n_constraints
    counts.append(linf)
    ctx.cache["ch2-ex232-times"] = times
    return Result("293 / 292 / 382", " / ".join(map(str, counts)), ("equal", None),
                  "3N + r nv for the proposed LP (2.17), 4N + 2 for Skrjanc et al. with the l-inf norm")


@item("ch2-ex232-time", "thesis Sec. 2.3.2", "Example 2.3.2: LP (2.17) times for sets I / II [s]", quick=True)
def _ex232_time(ctx):
    if "ch2-ex232-times" not in ctx.cache:
        _ex232(ctx)
    return Result([3.12, 3.04], ctx.cache["ch2-ex232-times"], ("na", None),
                  "times on another machine and solver (MATLAB; [1] with l-inf: 3.35 / 3.32 s)")


# ------------------------------------------------------------------ cart-pole, Sec. 2.5.1
def _g248(v, p):
    """Eq. (2.48): x2' with m in [2, 3], M in [8, 10], l = 0.5, g = 9.8."""
    from tsfuzzy.models.interval import cos, sin
    (x1, x2, u), (m, M) = v, p
    l, a = 0.5, 1 / (m + M)
    return ((9.8 * sin(x1) - m * a * l * x2 ** 2 * sin(2 * x1) / 2 - a * cos(x1) * u)
            / (4 * l / 3 - m * a * l * cos(x1) ** 2))


def _cartpole(ctx):
    """Sec. 2.5.1's 775 samples, branch-and-bound bounds (tol 1e-6), memberships of ``cartpole_5rule``."""
    def make():
        from tsfuzzy.models.interval import bounds_bb
        from tsfuzzy.models.library import cartpole_5rule
        G = np.array(list(itertools.product(0.0698 * np.arange(-15, 16), 2.0 * np.arange(-2, 3),
                                            500.0 * np.arange(-2, 3))))
        t = time.perf_counter()
        lo, hi, gap = bounds_bb(_g248, G.T, [(2.0, 3.0), (8.0, 10.0)], tol=1e-6)
        t_bb = time.perf_counter() - t
        mu = cartpole_5rule().rule_base.memberships(G[:, :2])
        return {"G": G, "lo": lo, "hi": hi, "gap": float(gap.max()), "mu": mu, "t_bb": t_bb}
    return cached(ctx, "ch2-cartpole", make)


def _fit(ctx, key, **kw):
    """One LP of Sec. 2.5.1 on the cart-pole data (cached; its solve time in ``ctx.cache["ch2-time-" + key]``)."""
    from tsfuzzy.models.identify import identify_interval, skrjanc_interval
    d = _cartpole(ctx)

    def make():
        t = time.perf_counter()
        if key == "skrjanc-affine":
            f = skrjanc_interval(d["G"], d["lo"], d["hi"], d["mu"], affine=True, norm="l1")
        else:
            f = identify_interval(d["G"], d["lo"], d["hi"], d["mu"], **kw)
        ctx.cache["ch2-time-" + key] = time.perf_counter() - t
        return f
    return cached(ctx, "ch2-fit-" + key, make)


def _t21(ctx):
    return _fit(ctx, "homogeneous")


@item("ch2-t2.1-a21", "thesis Table 2.1", "cart-pole interval model (2.48) by LP (2.17): a21, rules 1-5", quick=True)
def _t21_a21(ctx):
    f = _t21(ctx)
    return Result(column(TABLE_2_1[:, 0]), column(f.theta[:, 0]), ("rel", 0.007),
                  details={"lambda": f.lam, "n_constraints": f.n_constraints, "bb_gap": _cartpole(ctx)["gap"]})


@item("ch2-t2.1-b21", "thesis Table 2.1", "cart-pole interval model: b21, rules 1-5", quick=True)
def _t21_b21(ctx):
    return Result(column(TABLE_2_1[:, 2]), column(_t21(ctx).theta[:, 2]), ("abs", 1.2e-4),
                  "to the printed 4 decimals")


@item("ch2-t2.1-db21", "thesis Table 2.1", "cart-pole interval model: delta b21, rules 1-5", quick=True)
def _t21_db21(ctx):
    return Result(column(TABLE_2_1[:, 5]), column(_t21(ctx).dtheta[:, 2]), ("abs", 1.2e-4),
                  "to the printed 4 decimals")


@item("ch2-t2.1-da21", "thesis Table 2.1", "cart-pole interval model: delta a21, rules 1-5", quick=True)
def _t21_da21(ctx):
    return Result(column(TABLE_2_1[:, 3]), column(_t21(ctx).dtheta[:, 0]), ("rel", 0.03),
                  "rules 2-4 within 3 %, rules 1 and 5 6 % / 11 % off: the optimum of the min-max LP (2.17) is a "
                  f"face, not a point; {_on_face(ctx, 0)}; SeDuMi returns an interior point, HiGHS a vertex",
                  shown_by=_FACE_TEST)


@item("ch2-t2.1-da22", "thesis Table 2.1", "cart-pole interval model: delta a22, rules 1-5", quick=True)
def _t21_da22(ctx):
    return Result(column(TABLE_2_1[:, 4]), column(_t21(ctx).dtheta[:, 1]), ("abs", 0.0011),
                  "rules 2-4 within 0.0011; rules 1 and 5 give 0 against the printed 0.0062 / 0.0040: the weakly "
                  "excited a22 half-widths are not pinned by the min-max objective (both ~1e-2 against a21's ~1); "
                  f"{_on_face(ctx, 1)}, so the thesis's interior point cannot be recovered", shown_by=_FACE_TEST)


_FACE_TEST = f"{REF}::test_table_2_1_printed_half_widths_lie_on_the_optimal_face"


def _on_face(ctx, col: int) -> str:
    """The LP (2.17) with the printed half-width of column ``col`` of rule 1 (then rule 5) held: its least lambda
    against the free optimum's (equal: the printed entry is an optimal point too)."""
    from tsfuzzy.models.identify import identify_interval
    d, free = _cartpole(ctx), _t21(ctx).lam
    held = [identify_interval(d["G"], d["lo"], d["hi"], d["mu"], fixed={("delta", i, col): TABLE_2_1[i, 3 + col]}).lam
            for i in (0, 4)]
    return (f"with the printed entry of rule 1 (rule 5) held the least lambda is {held[0]:.7g} ({held[1]:.7g}), the "
            f"free optimum's {free:.7g}: each printed entry lies on the optimal face")


@item("ch2-t2.1-bb-time", "thesis Sec. 2.5.1", "branch-and-bound bounds of (2.48) on 775 samples: run time [s]",
      quick=True)
def _t21_time(ctx):
    d = _cartpole(ctx)
    return Result(69.29, d["t_bb"], ("na", None),
                  f"a time on another machine and language (MATLAB); ours certifies the enclosure within "
                  f"{d['gap']:.1e} of the true range", details={"bb_gap": d["gap"]})


@item("ch2-t2.1-lp-time", "thesis Sec. 2.5.1", "LP (2.17) for Table 2.1's nominal model and bounds: run time [s]",
      quick=True)
def _t21_lp_time(ctx):
    _t21(ctx)
    return Result(33.25, ctx.cache["ch2-time-homogeneous"], ("na", None),
                  "a time on another machine and solver (MATLAB); ours: HiGHS, with the band refinement")


@item("ch2-skrjanc-homogeneous", "thesis Sec. 2.5.1", "Comparison: the LP of Skrjanc et al. on the homogeneous "
      "cart-pole model")
def _skrjanc_hom(ctx):
    from tsfuzzy.models.identify import skrjanc_interval
    d = _cartpole(ctx)
    try:
        skrjanc_interval(d["G"], d["lo"], d["hi"], d["mu"], norm="l1")
        ours = "feasible"
    except ValueError as exc:
        ours = "infeasible" if "infeasible" in str(exc) else f"error: {exc}"
    return Result("infeasible", ours, ("equal", None))


@item("ch2-t2.3-a21", "thesis Table 2.3", "affine cart-pole model (proposed): a21, rules 1-5")
def _t23_a21(ctx):
    f = _fit(ctx, "affine", affine=True)
    return Result(column(TABLE_2_3[:, 1]), column(f.theta[:, 0]), ("rel", 0.01),
                  details={"a20": column(f.theta[:, 3]), "lambda": f.lam})


@item("ch2-t2.3-b21", "thesis Table 2.3", "affine cart-pole model (proposed): b21, rules 1-5")
def _t23_b21(ctx):
    return Result(column(TABLE_2_3[:, 3]), column(_fit(ctx, "affine", affine=True).theta[:, 2]), ("rel", 0.005))


_CENTRES = np.array([0, PI / 12, PI / 6, PI / 4, PI / 3])


@item("ch2-t2.3-band", "thesis Table 2.3", "affine model: half-band d a20 + d a21 |x1| + 4 d a22 + 1000 d b21 at the "
      "rule centres")
def _t23_band(ctx):
    f = _fit(ctx, "affine", affine=True)
    da21, da22, db21, da20 = f.dtheta.T
    T = TABLE_2_3
    return Result(column(T[:, 4] + T[:, 5] * _CENTRES + T[:, 6] * 4 + T[:, 7] * 1000),
                  column(da20 + da21 * _CENTRES + da22 * 4 + db21 * 1000), ("rel", 0.05),
                  "the sum the LP pins (x2 = 4, u = 1000); its split between d a20 and d a21 is not unique (next item)")


@item("ch2-t2.3-da20", "thesis Table 2.3", "affine model: delta a20 (the split of the band), rules 1-5")
def _t23_da20(ctx):
    from tsfuzzy.models.identify import identify_interval
    d, T = _cartpole(ctx), TABLE_2_3
    fixed = {**{("delta", i, 3): T[i, 4] for i in range(5)}, **{("delta", i, 0): T[i, 5] for i in range(5)}}
    held = identify_interval(d["G"], d["lo"], d["hi"], d["mu"], affine=True, fixed=fixed).lam
    free = _fit(ctx, "affine", affine=True).lam
    return Result(column(T[:, 4]), column(_fit(ctx, "affine", affine=True).dtheta[:, 3]), ("rel", 0.05),
                  "with the constant 1 among the regressors the band at |x1| ~ 0 can be carried by d a20 or d a21; "
                  f"but the printed split is not an optimum of (2.17): with its d a20 and d a21 held the least lambda "
                  f"is {held:.5g}, {100 * (held / free - 1):.1f} % above the free optimum {free:.5g}; only the pinned "
                  "sum (previous item) agrees", details={"lambda_printed_split": held, "lambda_free": free},
                  shown_by=f"{REF}::test_table_2_3_printed_split_is_not_on_the_optimal_face")


@item("ch2-t2.4-a21", "thesis Table 2.4", "affine lower/upper models of Skrjanc et al. (l1): a21 of the upper model")
def _t24_a21(ctx):
    return Result(column(TABLE_2_4_UPPER[:, 1]), column(_fit(ctx, "skrjanc-affine").theta_hi[:, 0]), ("rel", 0.025))


@item("ch2-t2.4-b21", "thesis Table 2.4", "Skrjanc et al. (l1): b21 of the upper model")
def _t24_b21(ctx):
    return Result(column(TABLE_2_4_UPPER[:, 3]), column(_fit(ctx, "skrjanc-affine").theta_hi[:, 2]), ("rel", 0.02))


@item("ch2-t2.4-a20", "thesis Table 2.4", "Skrjanc et al. (l1): affine term a20 of the upper model, rules 1-5")
def _t24_a20(ctx):
    from tsfuzzy.models.identify.lp import regressors
    d, sk = _cartpole(ctx), _fit(ctx, "skrjanc-affine")
    U, G, mu = TABLE_2_4_UPPER, d["G"], d["mu"]
    Xr = regressors(G, affine=True)
    p_hi = np.einsum("jr,jr->j", mu, Xr @ np.c_[U[:, 1:], U[:, 0]].T)
    p_lo = np.einsum("jr,jr->j", mu, Xr @ np.c_[U[:, 1:], -U[:, 0]].T)
    cut = float(min(np.min(p_hi - d["hi"]), np.min(d["lo"] - p_lo)))
    obj_printed = float(np.sum(p_hi - d["hi"]) + np.sum(d["lo"] - p_lo))
    return Result(column(U[:, 0]), column(sk.theta_hi[:, 3]), ("rel", 0.04),
                  f"rules 1-2 within 4 %, rules 3-5 smaller here.  Independent check: the printed model does not "
                  f"enclose the bounds of (2.48) (it cuts the band by {-cut:.3f} rad/s^2 at some samples), and ours, "
                  f"which does, has the smaller objective (2.18) ({sk.objective:.1f} vs {obj_printed:.1f}): the "
                  f"printed a20 is not the l1 optimum for (2.48)", shown_by=f"{REF}::test_tables_2_3_2_4_affine",
                  details={"printed_cut": cut, "objective_ours": sk.objective, "objective_printed": obj_printed})


# ------------------------------------------------------------------ buck converter, Sec. 2.5.2
def _buck(ctx):
    def make():
        from tsfuzzy.models.identify import identify_ts
        from tsfuzzy.models.library import buck_2rule
        from tsfuzzy.models.plants.buck import BuckParams, identification_data
        p = BuckParams()
        X, U, lo, hi = identification_data(p)
        return identify_ts("buck", buck_2rule().rule_base, X, U, lo, hi,
                           affine=True, rows={1: [1 / p.C, -1 / (p.R * p.C), 0.0]}), p.L
    return cached(ctx, "ch2-buck", make)


@item("ch2-buck-B", "thesis Sec. 2.5.2", "buck converter (2.50), V_in in [27, 33] V: B_1, B_2", quick=True)
def _buck_B(ctx):
    model, _ = _buck(ctx)
    return Result(list(BUCK_B), column(model.B[:, 0, 0]), ("rel", 2e-5), "to the printed 5 digits")


@item("ch2-buck-A12", "thesis Sec. 2.5.2", "buck converter: A_i(1,2), rules 1-2", quick=True)
def _buck_A12(ctx):
    model, _ = _buck(ctx)
    return Result([float(BUCK_A[0, 1])] * 2, column(model.A[:, 0, 1]), ("rel", 5e-4), "-1/L to the printed 4 digits")


@item("ch2-buck-dB", "thesis Sec. 2.5.2", "buck converter: delta B_1, delta B_2", quick=True)
def _buck_dB(ctx):
    model, L = _buck(ctx)
    dB = np.array(model.meta["identification"]["delta_B"])[:, 0, 0]
    return Result(list(BUCK_DB), column(dB), ("rel", 0.05),
                  f"cannot follow from (2.50): the u-coefficient (V_in + V_D - R_M x1)/L varies with V_in by exactly "
                  f"+-3 V / L = {3.0 / L:.5g}, so any interval model containing the family needs delta B >= that "
                  f"(ours: equal)", details={"lower_bound_3V_over_L": 3.0 / L},
                  shown_by=f"{REF}::test_buck_sec_2_5_2")


# ------------------------------------------------------------------ TORA, Sec. 2.5.3
def _tora(ctx):
    def make():
        from tsfuzzy.models.identify import identify_ts
        from tsfuzzy.models.library import tora_4rule
        eps = 0.1
        G = np.array(list(itertools.product(np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.linspace(-PI, PI, 37),
                                            np.linspace(-1, 1, 9), np.linspace(-1, 1, 3))))
        z1, z2, y1, y2, u = G.T
        f4 = (eps * np.cos(y1) * (z1 - (1 + y2 ** 2) * eps * np.sin(y1)) + u) / (1 - eps ** 2 * np.cos(y1) ** 2)
        F = np.c_[z2, -z1 + eps * np.sin(y1), y2, f4]
        m = identify_ts("tora", tora_4rule().rule_base, G[:, :4], G[:, 4:], F, F,
                        rows={0: [0, 1, 0, 0, 0], 2: [0, 0, 0, 1, 0]})
        return np.c_[m.A[:, 1, 2], m.A[:, 3, 0], m.A[:, 3, 2], m.B[:, 3, 0]]
    return cached(ctx, "ch2-tora", make)


_TORA_EXPL = ("the thesis takes the premises 'as defined in [8]' and states no domain; with the library's sets and "
              "the domain z1, z2, y2, u in [-1, 1], y1 in [-pi, pi] the tolerance is set by that unknown")
_A43_EXPL = ("rules 1-3 within 0.007; rule 4 ('y2 about +-a') -0.031 against -0.0627: its a43 carries the x4'-term "
             "eps^2 (1 + y2^2) sin y1 cos y1 / (1 - eps^2 cos^2 y1) and grows with the y2 range that the unprinted set "
             "a and domain give: -0.031 (a = 1 on |y2| <= 1, the library's), -0.048 (1.5), -0.071 (2); the printed "
             "value lies inside that range")
for _k, (_name, _tol) in enumerate((("a23", 0.02), ("a41", 0.01), ("a43", 0.01), ("b41", 0.005))):
    def _tora_item(ctx, k=_k, tol=_tol):
        if k == 2:
            return Result(column(TABLE_2_5[:, k]), column(_tora(ctx)[:, k]), ("abs", tol), _A43_EXPL,
                          shown_by=f"{REF}::test_table_2_5_a43_of_rule_4_is_set_by_the_unprinted_y2_set")
        return Result(column(TABLE_2_5[:, k]), column(_tora(ctx)[:, k]), ("abs", tol), _TORA_EXPL)
    item(f"ch2-t2.5-{_name}", "thesis Table 2.5", f"TORA model (2.52)/(2.54): {_name}, rules 1-4",
         quick=True)(_tora_item)
