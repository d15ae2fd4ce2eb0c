"""Thesis Chapter 2 reproductions: Example 2.3.2, Table 2.1 (homogeneous cart-pole), Tables 2.3/2.4
(affine cart-pole, proposed and Skrjanc et al.), the buck converter of Sec. 2.5.2 and the TORA
model of Table 2.5, all identified from their equations by the LP (2.17) with interval bounds
from ``models.interval``.  Run with -s to see ours beside the printed values."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from tsfuzzy.models.fuzzy import RuleBase
from tsfuzzy.models.identify import identify_interval, identify_ts, skrjanc_interval, uniform_premise
from tsfuzzy.models.interval import bounds, bounds_bb, cos, sin
from tsfuzzy.models.library import buck_2rule, cartpole_5rule, tora_4rule
from tsfuzzy.models.plants.buck import BuckParams, identification_data
from tsfuzzy.models.printed.thesis_2_5 import BUCK_A, BUCK_B
from tsfuzzy.models.printed.thesis_2_models import TABLE_2_1, TABLE_2_3, TABLE_2_4_UPPER, TABLE_2_5

PI = math.pi

# ------------------------------------------------------------------ Example 2.3.2
V232 = 0.021 * np.arange(-47, 48)           # v_j = 0.021 k, k = -47..47 (N = 95)


def g232(v, p):
    (x,), (gam,) = v, p
    return cos(x) * sin(x) + gam * sin(8 * x)   # g_nom = cos v sin v, dg = gamma sin 8v, 0 <= gamma <= 0.2


@pytest.fixture(scope="module")
def ex232():
    lo, hi = bounds(g232, [V232], [(0.0, 0.2)])
    out = {"lo": lo, "hi": hi}
    for label, nsets in (("I", 8), ("II", 7)):          # Fig. 2.1: 8 and 7 equidistant triangles
        mu = RuleBase((uniform_premise("v", 0, -1.0, 1.0, nsets),)).memberships(V232[:, None])
        out[label] = (mu, identify_interval(V232[:, None], lo, hi, mu),
                      skrjanc_interval(V232[:, None], lo, hi, mu, norm="l1"),
                      skrjanc_interval(V232[:, None], lo, hi, mu, norm="linf"))
    return out


def test_ex232_interval_bounds_exact(ex232):
    # the family's envelope in closed form: gamma sin 8v spans [min(0, .2 sin 8v), max(0, .2 sin 8v)]
    s = 0.2 * np.sin(8 * V232)
    base = np.cos(V232) * np.sin(V232)
    assert np.allclose(ex232["lo"], base + np.minimum(0, s), atol=1e-15)
    assert np.allclose(ex232["hi"], base + np.maximum(0, s), atol=1e-15)


def test_ex232_constraint_counts(ex232):
    # Sec. 2.3.2: 3N + r nv = 293 (set I) and 292 (set II); [1] with the l-inf norm: 4N + 2 = 382
    assert ex232["I"][1].n_constraints == 293
    assert ex232["II"][1].n_constraints == 292
    assert ex232["I"][3].n_constraints == ex232["II"][3].n_constraints == 382


@pytest.mark.parametrize("label, lam, err", [("I", 0.2081296, 0.1605180), ("II", 0.2164655, 0.1569306)])
def test_ex232_bands(ex232, label, lam, err):
    """Our lambda and error band beside Figs. 2.2-2.5.  The thesis prints no lambda; its
    Figs. 2.3(a)/2.5(a) show sup/inf(psi - g) of the proposed model inside +-0.2 (set I axis) and
    Fig. 2.3(b) the Skrjanc bounds reaching +-0.8 near the origin (set I), Fig. 2.4/2.5(b) up to
    the +-5 axis (set II).  Asserted: our lambda (to 1e-6, regression of an LP optimum checked
    below by a second HiGHS solve), enclosure of every sample, lambda = max(e_lo + e_hi), the
    proposed error band < 0.2, and Skrjanc's error band far larger and at the origin."""
    lo, hi = ex232["lo"], ex232["hi"]
    mu, fit, sk1, skinf = ex232[label]
    v = V232[:, None]
    p_lo, p_hi = fit.lower(v, mu), fit.upper(v, mu)
    assert np.all(p_lo <= lo + 1e-9) and np.all(p_hi >= hi - 1e-9)            # (2.9), (2.10)
    assert fit.lam == pytest.approx(lam, abs=1e-6)
    assert fit.lam == pytest.approx(np.max((lo - p_lo) + (p_hi - hi)), abs=1e-9)   # (2.13)
    e = max(np.max(lo - p_lo), np.max(p_hi - hi))
    assert e == pytest.approx(err, abs=1e-5) and e < 0.2
    # the band refinement keeps the optimal lambda of the plain first stage
    fit_plain = identify_interval(v, lo, hi, mu, refine=None)
    assert fit_plain.lam == pytest.approx(fit.lam, abs=1e-9)
    for sk in (sk1, skinf):
        s_lo, s_hi = sk.lower(v, mu), sk.upper(v, mu)
        assert np.all(s_lo <= lo + 1e-9) and np.all(s_hi >= hi - 1e-9)
        err_s = np.maximum(lo - s_lo, s_hi - hi)
        assert err_s.max() > 4 * e                                   # "very high near the origin"
    # the l1 fit (the thesis's figures): largest error inside the supports of the rules about the
    # origin (set I: the two central rules, |v| < 3/7; set II: the central rule and its neighbours,
    # |v| < 2/3); the l-inf fit spreads its worst error
    err_s = np.maximum(lo - sk1.lower(v, mu), sk1.upper(v, mu) - hi)
    assert abs(V232[np.argmax(err_s)]) < (3 / 7 if label == "I" else 2 / 3)
    if label == "I":   # Fig. 2.3(b): the Skrjanc error reaches the +-0.8 of its axis
        assert np.max(np.maximum(lo - sk1.lower(v, mu), sk1.upper(v, mu) - hi)) == pytest.approx(0.80, abs=0.01)
    print(f"\nEx. 2.3.2 set {label}: lambda {fit.lam:.6f}, max error {e:.4f} (Fig. 2.3/2.5(a): within 0.2); "
          f"Skrjanc l1 {np.max(np.maximum(lo - sk1.lower(v, mu), sk1.upper(v, mu) - hi)):.3f}, "
          f"l-inf {np.max(np.maximum(lo - skinf.lower(v, mu), skinf.upper(v, mu) - hi)):.3f}")


# ------------------------------------------------------------------ cart-pole, Sec. 2.5.1
def g248(v, p):
    """Eq. (2.48): the interval-valued x2' with m in [2, 3], M in [8, 10], l = 0.5, g_r = 9.8."""
    (x1, x2, u), (m, M) = v, p
    l, a = 0.5, 1 / (m + M)
    return (9.8 * sin(x1) - m * a * l * x2 ** 2 * sin(2 * x1) / 2 - a * cos(x1) * u) / (
        4 * l / 3 - m * a * l * cos(x1) ** 2)




@pytest.fixture(scope="module")
def cartpole_data():
    # Sec. 2.5.1: x1 = 0.0698 l1 (l1 = -15..15), x2 = 2 l2 (l2 = -2..2), u = 500 l3 (l3 = -2..2)
    G = np.array(list(itertools.product(0.0698 * np.arange(-15, 16), 2.0 * np.arange(-2, 3),
                                        500.0 * np.arange(-2, 3))))
    # the thesis's branch and bound (Sec. 2.3.3): enclosure certified within 1e-6 of the true range
    lo, hi, gap = bounds_bb(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], tol=1e-6)
    assert gap.max() <= 1e-6
    mu = cartpole_5rule().rule_base.memberships(G[:, :2])    # triangles on |x1| at 0, pi/12, ..., pi/3
    return G, lo, hi, mu


def test_cartpole_bounds_enclose_family(cartpole_data):
    from tsfuzzy.models.interval import sampled_range
    G, lo, hi, _ = cartpole_data
    s_lo, s_hi = sampled_range(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], points=9)
    # branch and bound: encloses the sampled family and is within its 1e-6 certificate of it
    assert np.all(lo <= s_lo + 1e-12) and np.all(hi >= s_hi - 1e-12)
    assert np.max((s_lo - lo) + (hi - s_hi)) <= 2e-6
    lo32, hi32 = bounds(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], splits=32)
    assert np.all(lo32 <= lo + 1e-12) and np.all(hi32 >= hi - 1e-12)
    over32 = np.max((s_lo - lo32) + (hi32 - s_hi))
    lo4, hi4 = bounds(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], splits=4)
    over4 = np.max((s_lo - lo4) + (hi4 - s_hi))
    # subdividing the box (Sec. 2.3.3) shrinks the overestimation ~ 1/k: 4 x 4 -> 32 x 32 boxes
    assert over32 < over4 / 5
    assert over32 < 0.01 * np.max(np.abs(hi))                # below 1 % of |x2'| max (~90 rad/s^2)


def test_table_2_1(cartpole_data):
    """Table 2.1 from eq. (2.48) with branch-and-bound bounds: b21 and delta b21 to the printed
    4 decimals (1e-4), a21 within 0.7 %, a22 = 0, delta a22 of rules 2-4 within 0.0011 (rules
    1, 5: 0 against 0.0062, 0.0040), delta a21 of rules 2-4 within 3 % (rules 1 and 5: 6 %, 11 %;
    their printed values lie on the optimal face, next test).
    The optimum of (2.17) is a min-max whose optimal face is not a point: SeDuMi (the thesis)
    returns an interior point of it, HiGHS a vertex refined to the least mean band; entries
    that only the worst samples pin (a21, b21) agree closely, the half-widths of the weakly
    excited a22 only to their order of magnitude (both ~1e-2 against a21's ~1)."""
    G, lo, hi, mu = cartpole_data
    fit = identify_interval(G, lo, hi, mu)
    a21, a22, b21 = fit.theta.T
    da21, da22, db21 = fit.dtheta.T
    T = TABLE_2_1
    print("\nTable 2.1  ours | thesis")
    for i in range(5):
        print(f"  rule {i + 1}: a21 {a21[i]:8.4f} | {T[i, 0]:8.4f}   b21 {b21[i]:8.4f} | {T[i, 2]:8.4f}   "
              f"da21 {da21[i]:7.4f} | {T[i, 3]:7.4f}   da22 {da22[i]:7.4f} | {T[i, 4]:7.4f}   "
              f"db21 {db21[i]:7.4f} | {T[i, 5]:7.4f}")
    assert fit.n_constraints == 3 * 775 + 5 * 3
    assert np.allclose(a21, T[:, 0], rtol=0.007)
    assert np.allclose(a22, 0.0, atol=1e-9)
    assert np.allclose(b21, T[:, 2], atol=1.2e-4)
    assert np.allclose(db21, T[:, 5], atol=1.2e-4)
    assert np.allclose(da21[1:4], T[1:4, 3], rtol=0.03)
    assert np.allclose(da22[1:4], T[1:4, 4], atol=0.0011)
    assert fit.lam == pytest.approx(2.14084, abs=1e-4)
    # the norm-bounded form of eq. (2.35)-(2.40) spans exactly the identified intervals
    model = identify_ts("cp", cartpole_5rule().rule_base, G[:, :2], G[:, 2:],
                        np.c_[G[:, 1], lo], np.c_[G[:, 1], hi])
    nb = model.norm_bounded
    dA, dB = nb.delta_matrices([1.0] * nb.n_terms)
    assert np.allclose(dA[:, 1, 0], da21, atol=1e-6) and np.allclose(dB[:, 1, 0], db21, atol=1e-6)
    assert np.allclose(model.A[:, 0], [[0.0, 1.0]] * 5, atol=1e-9)          # x1' = x2 exactly


def test_table_2_1_printed_half_widths_lie_on_the_optimal_face(cartpole_data):
    """The optimum of (2.17) is not unique, shown on the printed entries that differ from ours: the LP with
    delta a21 (or delta a22) of rule 1 or 5 held at its printed value reaches the free optimum lambda* =
    2.140843 (to 1e-9): each printed entry is on the optimal face, so ours (a vertex) and the thesis's
    (SeDuMi's interior point) are both optimal and the entry is not identifiable.  Held together, the printed
    delta a21 and delta a22 of all rules give lambda 0.09 % above lambda*; with delta b21 too the LP is
    infeasible (4-decimal rounding times |u| = 1000 cuts the band)."""
    G, lo, hi, mu = cartpole_data
    free = identify_interval(G, lo, hi, mu).lam
    T = TABLE_2_1
    for rule in (0, 4):
        for col in (0, 1):
            fit = identify_interval(G, lo, hi, mu, fixed={("delta", rule, col): T[rule, 3 + col]})
            assert fit.lam == pytest.approx(free, rel=1e-9), (rule, col)
            assert fit.dtheta[rule, col] == pytest.approx(T[rule, 3 + col], abs=1e-12)
    both = identify_interval(G, lo, hi, mu, fixed={("delta", i, k): T[i, 3 + k] for i in range(5) for k in (0, 1)})
    assert both.lam == pytest.approx(free * 1.00085, rel=2e-4)
    with pytest.raises(ValueError, match="infeasible"):
        identify_interval(G, lo, hi, mu, fixed={("delta", i, k): T[i, 3 + k] for i in range(5) for k in range(3)})
    with pytest.raises(ValueError, match="bad fixed entry"):
        identify_interval(G, lo, hi, mu, fixed={("delta", 5, 0): 1.0})


def test_skrjanc_homogeneous_cartpole_infeasible(cartpole_data):
    """Sec. 2.5.1, "Comparison": the LP of [1] is infeasible for the homogeneous cart-pole model."""
    G, lo, hi, mu = cartpole_data
    with pytest.raises(ValueError, match="infeasible"):
        skrjanc_interval(G, lo, hi, mu, norm="l1")




def test_tables_2_3_2_4_affine(cartpole_data):
    """Affine cart-pole models (Tables 2.3, 2.4).  Nominal a21 within 1 %, b21 within 0.5 %,
    a20 = a22 = 0 (the table's zeros) and lambda no larger than the homogeneous model's.  The
    half-widths split differently between the affine term and a21: with the constant 1 in v the
    band at |x1| ~ 0 can be carried by either, the optimal face is large (the sum
    d a20 + d a21 |x1| is what is pinned), and the thesis's interior-point split is not
    reproducible from (2.17) alone; we assert the pinned sum at the rule centres to 5 % (measured: 3 %).
    Table 2.4 (Skrjanc, l1): a21 within 2.5 %, b21 within 2 %, |a20| of rules 1-2 within 4 %
    (rules 3-5: see below)."""
    G, lo, hi, mu = cartpole_data
    fit = identify_interval(G, lo, hi, mu, affine=True)
    hom = identify_interval(G, lo, hi, mu)
    a21, a22, b21, a20 = fit.theta.T
    da21, da22, db21, da20 = fit.dtheta.T
    T = TABLE_2_3
    assert np.allclose(a21, T[:, 1], rtol=0.01) and np.allclose(b21, T[:, 3], rtol=0.005)
    assert np.allclose(a20, 0, atol=1e-6) and np.allclose(a22, 0, atol=1e-9)
    assert fit.lam <= hom.lam + 1e-9
    centres = np.array([0, PI / 12, PI / 6, PI / 4, PI / 3])
    ours = da20 + da21 * centres + da22 * 4 + db21 * 1000
    theirs = T[:, 4] + T[:, 5] * centres + T[:, 6] * 4 + T[:, 7] * 1000
    print("\nTable 2.3 pinned half-band at the rule centres (x2 = 4, u = 1000): ours", ours.round(3),
          "thesis", theirs.round(3))
    assert np.allclose(ours, theirs, rtol=0.05)
    sk = skrjanc_interval(G, lo, hi, mu, affine=True, norm="l1")
    U = TABLE_2_4_UPPER
    print("Table 2.4 upper a20 ours", sk.theta_hi[:, 3].round(3), "thesis", U[:, 0])
    assert np.allclose(sk.theta_hi[:, 0], U[:, 1], rtol=0.025)
    assert np.allclose(sk.theta_lo[:, 0], U[:, 1], rtol=0.025)
    assert np.allclose(sk.theta_hi[:, 2], U[:, 3], rtol=0.02)
    # affine terms: rules 1-2 within 4 %; rules 3-5 are smaller here (17.1, 13.7, 9.5 against
    # 18.7, 16.4, 14.6).  Independent check that the printed model is not the l1 optimum for
    # eq. (2.48)'s bounds: it does not even enclose them (it cuts the band by 0.079 rad/s^2 at
    # some samples), and our model, which does, has a smaller objective (2.18).
    assert np.allclose(sk.theta_hi[:2, 3], U[:2, 0], rtol=0.04)
    assert np.allclose(sk.theta_lo[:2, 3], -U[:2, 0], rtol=0.04)
    from tsfuzzy.models.identify.lp import regressors
    Xr = regressors(G, affine=True)
    printed_hi = np.einsum("jr,jr->j", mu, Xr @ np.c_[U[:, 1:], U[:, 0]].T)
    printed_lo = np.einsum("jr,jr->j", mu, Xr @ np.c_[U[:, 1:], -U[:, 0]].T)
    assert min(np.min(printed_hi - hi), np.min(lo - printed_lo)) < -0.05
    assert sk.objective < np.sum(printed_hi - hi) + np.sum(lo - printed_lo)
    assert np.all(sk.upper(G, mu) >= hi - 1e-9) and np.all(sk.lower(G, mu) <= lo + 1e-9)


def test_table_2_3_printed_split_is_not_on_the_optimal_face(cartpole_data):
    """The printed delta a20 / delta a21 split of Table 2.3 cannot come from (2.17): with those ten entries held
    at their printed values the least lambda is 2.2527, 6.4 % above the free optimum 2.1163 -- the split is
    not one of the optimal points (the pinned half-band sum at the rule centres still agrees to 5 %)."""
    G, lo, hi, mu = cartpole_data
    free = identify_interval(G, lo, hi, mu, affine=True).lam
    T = TABLE_2_3            # our columns: a21, a22, b21, 1 (affine last)
    fixed = {**{("delta", i, 3): T[i, 4] for i in range(5)}, **{("delta", i, 0): T[i, 5] for i in range(5)}}
    held = identify_interval(G, lo, hi, mu, affine=True, fixed=fixed).lam
    assert free == pytest.approx(2.1163, abs=1e-3) and held == pytest.approx(2.2527, abs=1e-3)
    assert held > 1.06 * free


# ------------------------------------------------------------------ buck converter, Sec. 2.5.2
def test_buck_sec_2_5_2():
    """Eq. (2.50) with V_in in [27, 33] V, premise N1 = x1/4 A (library ``buck_2rule``).
    B_1 = 301.68e3 and B_2 = 312.64e3 are reproduced to 5 digits and A(1,2) = -10.14e3 to the
    printed 4 (A's second row is linear and written directly, Remark 2.3).  Not reproduced, because it
    cannot follow from (2.50): the printed delta B_i = 211.5 / 209.9.  The u-coefficient
    (V_in + V_D - R_M x1)/L varies with V_in by exactly +-3 V / L = +-30.43e3 (computed independently
    below), so any interval model that contains the family needs delta B >= 30.43e3 (ours: equal).  The
    affine term: (2.50) has a0 = [-V_D/L, 0] in both rules; with the sector premise x1 = 4 mu_1 the constant and the x1
    column are interchangeable, so we check the blended model, not the split."""
    b = buck_2rule()
    p = BuckParams()
    L, C, R = p.L, p.C, p.R
    X, U, lo, hi = identification_data(p)
    # Remark 2.3: the linear row x2' = x1/C - x2/(RC) is written directly, not identified
    model = identify_ts("buck", b.rule_base, X, U, lo, hi, affine=True, rows={1: [1 / C, -1 / (R * C), 0.0]})
    assert model.B[:, 0, 0] == pytest.approx(BUCK_B, rel=2e-5)
    assert np.allclose(model.A[:, 1], BUCK_A[1], rtol=2e-4)                        # printed, 4 digits
    assert np.allclose(model.A[:, 0, 1], BUCK_A[0, 1], rtol=5e-4)                   # -1/L = -10144.05
    dB = np.array(model.meta["identification"]["delta_B"])[:, 0, 0]
    assert dB == pytest.approx([3.0 / L] * 2, rel=1e-6)            # ours; printed 211.5, 209.9
    assert 3.0 / L == pytest.approx(30432.1, rel=1e-5)
    mid = 0.5 * (lo[:, 0] + hi[:, 0])
    blended = model.rhs(X, U)[:, 0]
    assert np.allclose(blended, mid, atol=1e-6 * np.abs(mid).max())   # = (2.50) at V_in = 30 V


# ------------------------------------------------------------------ TORA, Sec. 2.5.3
def test_table_2_5_tora():
    """TORA in the coordinates of (2.54) for rows 1-3 and the original x4' of (2.52) written in
    them for row 4 (that is what Table 2.5's a41 ~ eps cos y1/(1 - eps^2 cos^2 y1) and
    b41 ~ 1/(1 - eps^2 cos^2 y1) are).  No uncertain parameter: only the approximation error
    enters delta.  The thesis takes the premises "as defined in [8]" and states no domain; with
    the library's sets (triangles on |y1| at 0, pi/2, pi and on |y2| at 0, 1) and the domain
    z1, z2, y2, u in [-1, 1], y1 in [-pi, pi] the entries agree to the tolerances below, which
    are set by that unknown: a23 0.02, a41 0.01, a43 0.035, b41 0.005 (absolute)."""
    eps = 0.1
    G = np.array(list(itertools.product(np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.linspace(-PI, PI, 37),
                                        np.linspace(-1, 1, 9), np.linspace(-1, 1, 3))))
    z1, z2, y1, y2, u = G.T
    f4 = (eps * np.cos(y1) * (z1 - (1 + y2 ** 2) * eps * np.sin(y1)) + u) / (1 - eps ** 2 * np.cos(y1) ** 2)
    F = np.c_[z2, -z1 + eps * np.sin(y1), y2, f4]
    # rows 1 and 3 are linear (z1' = z2, y1' = y2): written directly (Remark 2.3)
    model = identify_ts("tora", tora_4rule().rule_base, G[:, :4], G[:, 4:], F, F,
                        rows={0: [0, 1, 0, 0, 0], 2: [0, 0, 0, 1, 0]})
    T = TABLE_2_5
    ours = np.c_[model.A[:, 1, 2], model.A[:, 3, 0], model.A[:, 3, 2], model.B[:, 3, 0]]
    print("\nTable 2.5 (a23, a41, a43, b41) ours\n", ours.round(4), "\nthesis\n", T)
    assert np.allclose(ours[:, 0], T[:, 0], atol=0.02)
    assert np.allclose(ours[:, 1], T[:, 1], atol=0.01)
    assert np.allclose(ours[:, 2], T[:, 2], atol=0.035)
    assert np.allclose(ours[:, 3], T[:, 3], atol=0.005)
    # structure of (2.55): the other entries are the exact ones
    A = model.A
    assert np.allclose(A[:, 0], [[0, 1, 0, 0]] * 4, atol=1e-8) and np.allclose(A[:, 2], [[0, 0, 0, 1]] * 4, atol=1e-8)
    assert np.allclose(A[:, 1, 0], -1, atol=1e-8)
    # every sample inside the interval model (training coverage by construction of (2.17))
    from tsfuzzy.models.identify.mujoco import validate_coverage
    assert validate_coverage(model, G[:, :4], G[:, 4:], F, F, tol=1e-7)["coverage"] == 1.0


def _tora_fit(a, y2_max):
    eps = 0.1
    G = np.array(list(itertools.product(np.linspace(-1, 1, 3), np.linspace(-1, 1, 3), np.linspace(-PI, PI, 37),
                                        np.linspace(-y2_max, y2_max, 9), np.linspace(-1, 1, 3))))
    z1, z2, y1, y2, u = G.T
    f4 = (eps * np.cos(y1) * (z1 - (1 + y2 ** 2) * eps * np.sin(y1)) + u) / (1 - eps ** 2 * np.cos(y1) ** 2)
    F = np.c_[z2, -z1 + eps * np.sin(y1), y2, f4]
    m = identify_ts("tora", tora_4rule(a).rule_base, G[:, :4], G[:, 4:], F, F,
                    rows={0: [0, 1, 0, 0, 0], 2: [0, 0, 0, 1, 0]})
    return np.c_[m.A[:, 1, 2], m.A[:, 3, 0], m.A[:, 3, 2], m.B[:, 3, 0]]


@pytest.mark.slow
def test_table_2_5_a43_of_rule_4_is_set_by_the_unprinted_y2_set():
    """Rule 4 ("y2 about +-a") carries the x2'-term eps^2 (1 + y2^2) sin y1 cos y1 / (1 - eps^2 cos^2): its a43
    grows with the y2 range that the unprinted set a and domain give (the thesis: "as defined in [8]").
    a = 1 rad/s on |y2| <= 1 (the library's choice): -0.031; a = 1.5 on 1.5: -0.048; a = 2 on 2: -0.071 --
    the printed -0.0627 lies inside that range, and at a = 2 every a43 is within 0.008 of the table."""
    a43 = {a: _tora_fit(a, a)[3, 2] for a in (1.0, 1.5, 2.0)}
    assert a43[1.0] == pytest.approx(-0.0314, abs=5e-4) and a43[1.5] == pytest.approx(-0.0484, abs=5e-4)
    assert a43[2.0] == pytest.approx(-0.0707, abs=5e-4)
    assert a43[2.0] < -0.0627 < a43[1.5]
    assert np.abs(_tora_fit(2.0, 2.0)[:, 2] - np.array([0.0012, 0.0061, -0.0127, -0.0627])).max() < 0.009


def test_identified_cartpole_feeds_theorem_2_1(cartpole_data):
    """Algorithm 2.1 steps 3-5: the identified model (eq. 2.48 -> LP 2.17 -> eq. 2.35-2.40) goes
    straight into Theorem 2.1 (eq. 2.46, one epsilon per rule); the design verifies, and its
    largest PDC gain agrees within 3 % with the same theorem on the printed Table 2.1 model
    (measured 0.8 %), every gain within 10 % (measured 6.6 %; the other rules' gains are not
    pinned by the min-max objective)."""
    from tsfuzzy.controllers.lmi import robust_stabilize
    G, lo, hi, _ = cartpole_data
    printed = cartpole_5rule()
    model = identify_ts("cartpole_identified", printed.rule_base, G[:, :2], G[:, 2:], np.c_[G[:, 1], lo],
                        np.c_[G[:, 1], hi], domain=printed.domain)
    ours = robust_stabilize(model, epsilon="per_rule")
    theirs = robust_stabilize(printed, epsilon="per_rule")
    assert ours.verified and theirs.verified
    # the theorem minimizes the largest gain bound: only the worst rule's gain is pinned
    big = [max(np.linalg.norm(K) for K in d.gains["K"]) for d in (ours, theirs)]
    assert big[0] == pytest.approx(big[1], rel=0.03)
    assert np.allclose(ours.gains["K"], theirs.gains["K"], rtol=0.10)
