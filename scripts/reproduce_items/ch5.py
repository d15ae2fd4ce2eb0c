"""Thesis Chapter 5: fuzzy descriptor systems -- example (5.23)/(5.24) with Theorem 5.2 (Sec. 5.3.3,
Fig. 5.1) and the two-link descriptor model of Sec. 5.7.1 (Tables 5.1-5.4, Figs. 5.6-5.8).
Functions of ``controllers.lmi.descriptor`` and ``models.descriptor``; the printed matrices as in
tests/seeds/test_thesis_ch5.py."""
from __future__ import annotations

import numpy as np

from .core import Result, column, item

AR_5, DR_5 = np.array([[0.0, 1.0], [-2.0, -3.0]]), np.array([[0.0], [1.0]])
# (5.23)/(5.24), Q = 0.1 I, rho^2 = 0.01: the printed X blocks and gains K1_ik, K2_ik
X_PRINTED = {"X11": [[3.6783, -9.2633], [-9.2633, 109.4131]], "X21": [[0.5044, 0.9124], [-0.5114, -2.8609]],
             "X22": [[362.01, -71.42], [-71.42, 227.28]], "X31": [[-4.92e8, 112.29], [-0.6444, -81775]],
             "X32": [[1.0239, -2.8364], [79.828, -352.48]], "X33": [[4.92e8, -3.107], [-3.1071, 81291]]}
_K1 = {(0, 0): [-8.5519, -1.7772], (0, 1): [-8.7643, -1.8713], (1, 0): [-6.9749, -2.7477], (1, 1): [-6.8766, -2.7285]}
_K2 = {(0, 0): [-0.0271, 1.0333], (0, 1): [-0.0201, 1.0119], (1, 0): [-0.0111, -0.2714], (1, 1): [0.0302, -0.1605]}
# Sec. 5.7.1, printed PLF gains (rho^2 = 0.001): K1_i, K2_i for rules 1..9 (rule i = rule 10 - i)
PLF_K1 = [[[-811.3, -282.5, -256.1, -89.72], [-235.4, -84.05, -628.8, -219.2]],
          [[-814.2, -283.3, -126.3, -44.2], [-107.3, -38.53, -628.2, -218.4]],
          [[-820.7, -285.6, 247.0, 87.48], [264.1, 93.15, -618.1, -216.1]],
          [[-819.0, -283.3, -127.1, -44.2], [-107.2, -38.53, -626.2, -218.4]],
          [[-815.2, -282.2, -300.4, -105.4], [-280.2, -99.71, -631.3, -219.5]],
          [[-819.0, -283.3, -127.1, -44.2], [-107.3, -38.53, -626.2, -218.4]],
          [[-820.7, -285.6, 247.0, 87.48], [264.1, 93.15, -618.1, -216.1]],
          [[-814.2, -283.3, -126.3, -44.2], [-107.3, -38.53, -628.2, -218.4]],
          [[-811.3, -282.5, -256.1, -89.72], [-235.4, -84.05, -628.8, -219.2]]]
PLF_K2 = [[[-25.65, -9.785, -8.67, -5.192], [-3.919, -5.192, -16.38, -4.891]],
          [[-26.31, -9.782, -4.937, -3.137], [-1.9, -3.137, -17.98, -4.888]],
          [[-26.3, -9.78, 3.472, 2.808], [4.646, 2.809, -14.42, -4.886]],
          [[-31.08, -9.782, -5.793, -3.137], [-1.876, -3.137, -15.99, -4.888]],
          [[-30.33, -9.787, -9.603, -5.9], [-5.336, -5.9, -18.09, -4.892]],
          [[-31.08, -9.782, -5.793, -3.137], [-1.876, -3.137, -15.99, -4.888]],
          [[-26.3, -9.8, 3.472, 2.808], [4.646, 2.809, -14.42, -4.886]],
          [[-26.31, -9.782, -4.937, -3.137], [-1.9, -3.137, -17.98, -4.888]],
          [[-25.65, -9.785, -8.7, -5.192], [-3.919, -5.192, -16.38, -4.89]]]
REF = "tests/seeds/test_thesis_ch5.py"


def _sym(rows):
    n = len(rows)
    M = np.zeros((n, n))
    for i, r in enumerate(rows):
        for j, v in enumerate(r):
            M[i, j] = M[j, i] = v
    return M


X571_PRINTED = [   # Sec. 5.7.1 X0, X1, X2 (eq. 5.57, blocks X_ab of (5.35); "*" blocks symmetric)
    {"X11": _sym([[31.58], [-89.05, 3013], [0.1910, -0.8244, 31.28], [-0.3849, -1060, -88.50, 3770]]),
     "X21": np.array([[-19.48, 69.32, -1.425, -5.683], [26.69, -202.6, 3.350, 48.24],
                      [-0.6686, 0.0216, -16.96, 64.95], [-1.635, -0.4088, 19.38, -177.9]]),
     "X22": _sym([[5555], [-10467, 40977], [6.500, -11.89, 5692], [-11.30, 43.15, -11272, 42848]]),
     "X31": np.array([[-79387, 2923, -0.7348, -1078], [-136.5, -208310, 181.7, 53738],
                      [-0.2953, -1082, -79386, 3706], [151.0, 64491, -276.9, -259494]]),
     "X32": np.array([[43.21, -163.7, 0.4827, -2.134], [-1494, 9731, 105.8, 3391],
                      [-6.524, 52.24, 43.47, -157.1], [552.5, -974.7, -1722, 6579]]),
     "X33": _sym([[79342], [-11.68, 342555], [0.0299, -3.466, 79342], [-4.752, -185278, -8.180, 489497]])},
    {"X11": _sym([[0.1535], [0.1777, -198.4], [-0.0489, -0.6233, 0.062], [0.4618, 373.1, 0.043, -659.9]]),
     "X21": np.array([[13.83, 70.81, 26.19, 137.1], [-32.0, -76.24, -70.5, -217.7],
                      [-24.5, -128.5, 13.21, 66.28], [64.19, 208.4, -32.87, -96.30]]),
     "X22": _sym([[-7.720], [14.38, -66.65], [15.80, -18.46, -35.88], [-91.38, 73.75, 142.1, -531.1]]),
     "X31": np.array([[0.04473, -171.0, -0.5668, 315.3], [86.84, 7927, -160.8, -25798],
                      [0.5195, 318.0, 0.0211, -565.7], [-175.1, 13624, 333.2, 7505]]),
     "X32": np.array([[52.50, -78.52, -97.82, 196.0], [2293, -4402, 14046, -27490],
                      [101.8, -203.2, 52.03, -99.04], [670.6, 1504, -11478, 19024]]),
     "X33": _sym([[-0.042], [-4.465, -49635], [0.0159, 5.389, -0.0027], [5.052, 59452, -4.524, -96536]])},
    {"X11": _sym([[4.296], [5.364, 6974], [-3.150, -11.38, 2.616], [4.677, -8983, 1.840, 13072]]),
     "X21": np.array([[18.13, 137.8, -21.64, -167.7], [-86.53, -508.9, 106.0, 648.3],
                      [-28.44, -181.2, 59.78, 326.7], [109.0, 561.9, -180.5, -711.6]]),
     "X22": _sym([[4.499], [-80.16, 682.1], [0.07371, 120.9, -14.32], [19.9, -563.2, -78.70, 489.0]]),
     "X31": np.array([[0.8063, 6613, -8.033, -8354], [-5539, -47038, 7172, 227228],
                      [8.033, -8581, -0.8477, 12217], [6612, -53504, -9766, -123222]]),
     "X32": np.array([[113.7, -425.2, -144.0, 461.5], [-13484, 52214, 15979, -53224],
                      [-139.3, 536.6, 253.7, -624.6], [16363, -50661, -30390, 102718]]),
     "X33": _sym([[-1.52], [-0.21, 1124456], [1.118, -9.794, -0.895], [-7.92, -1374376, 20.915, 1872734]])},
]


def printed_gains():
    K1, K2 = np.zeros((2, 2, 1, 2)), np.zeros((2, 2, 1, 2))
    for (i, k), v in _K1.items():
        K1[i, k, 0] = v
    for (i, k), v in _K2.items():
        K2[i, k, 0] = v
    return K1, K2


@item("ch5-ex5.23-printed", "thesis Sec. 5.3.3", "printed X, K of (5.23)/(5.24) in Thm 5.2 (phi = 4, rho^2 = 0.01): "
      "largest lambda_max of the conditions", quick=True)
def _printed(ctx):
    from controllers.lmi.descriptor import check_descriptor_lmis
    from models.descriptor import descriptor_1dof
    K1, K2 = printed_gains()
    c = check_descriptor_lmis(descriptor_1dof(), AR_5, 0.1, DR_5, 0.01, X_PRINTED, K1, K2)
    phis = np.round(np.arange(3.0, 4.001, 0.01), 3)
    ok = [float(p) for p in phis if check_descriptor_lmis(descriptor_1dof(phi=p), AR_5, 0.1, DR_5, 0.01, X_PRINTED,
                                                          K1, K2)["max_condition"] < 0]
    rng = f"[{min(ok):.2f}, {max(ok):.2f}]" if ok else "no phi in [3, 4]"
    return Result("satisfies Thm 5.2", float(c["max_condition"]), ("below", 0.0),
                  f"with the printed phi = 4 the i = 1 conditions fail (the i = 2 ones hold); not the 3-digit "
                  f"rounding of X31/X33; the printed point satisfies every condition for phi in {rng} (scan step "
                  f"0.01): it was computed for a smaller cubic-term sector than the printed phi = 4 ({REF})",
                  details={"phi_range": [min(ok), max(ok)] if ok else None, "min_eig_S": float(c["min_eig_S"])})


@item("ch5-ex5.23-design", "thesis Sec. 5.3.3", "Theorem 5.2 on (5.23)/(5.24), Q = 0.1 I: feasible at rho^2 = 0.01",
      quick=True)
def _design(ctx):
    from controllers.lmi.descriptor import descriptor_hinf_tracking
    from models.descriptor import descriptor_1dof
    d = descriptor_hinf_tracking(descriptor_1dof(), AR_5, 0.1 * np.eye(2), Dr=DR_5, rho2=0.01)
    dmin = descriptor_hinf_tracking(descriptor_1dof(), AR_5, 0.1 * np.eye(2), Dr=DR_5)
    return Result("feasible", "feasible" if d.verified else "not verified", ("equal", None),
                  f"our X, K differ from the printed ones (one point of a feasible set); min rho^2 of the same LMIs: "
                  f"{dmin.rho2:.3g}", details={"min_rho2": float(dmin.rho2)})


@item("ch5-fig5.1", "thesis Fig. 5.1", "printed (5.23) gains, x0 = [0.5, 0], w = sin 5t, r = 2 sin(t/2), RK4 4 ms, "
      "12 s: max |e| after 8 s", quick=True)
def _fig51(ctx):
    from controllers.lmi.descriptor import DescriptorDesign, descriptor_control
    from models.descriptor import descriptor_1dof, simulate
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
    from models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    Ev = m.E[4][np.ix_([1, 3], [1, 3])]
    dE = m.plant.meta["dE_bounds"][4]
    det = float(np.linalg.det(Ev + dE * np.array([[0, 1], [1, 0]])))
    return Result("E + dE regular (robust design with dE, Thms 5.4-5.8)", det, ("above", 0.0),
                  f"independent computation: with |dE_24| = |dE_42| <= {dE:.3f} the velocity block of E_5 (theta = 0, "
                  f"det {np.linalg.det(Ev):.3f}) reaches det {det:.3f} < 0, so E + dE is singular inside the "
                  f"uncertainty "
                  f"set and no robust certificate with the exact dE term exists; the designs here use dA only ({REF})")


@item("ch5-fig5.6", "thesis Figs. 5.6-5.8", "printed PLF gains on MuJoCo (scenario thesis_5.7.1_x0, 0.5 ms step, 3 s, "
      "velocity bounds lifted): max |e| over 2-3 s")
def _fig56(ctx):
    import envs
    from models.descriptor import two_link_descriptor_9rule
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
# Sec. 5.7.1, printed fixed-LF gains K1_i, K2_i (rules 1..5; 6..9 printed equal to 4, 3, 2, 1)
_F1 = {1: [[-41645, -5611, 5096, 689.2], [5168, 696.5, -42911, -5797]],
       2: [[-40740, -5488, 8444, 1141], [8371, 1128, -41958, -5668]],
       3: [[-40395, -5442, 19120, 2584], [18959, 2555, -41742, -5640]],
       4: [[-40770, -5492, 8431, 1139], [8386, 1130, -41926, -5664]],
       5: [[-41141, -5542, 3755, 508], [3542, 477.3, -43014, -5811]]}
_F2 = {1: [[-166.5, -34.51, 9.151, -1.881], [13.26, -2.127, -169.1, -33.34]],
       2: [[-163.7, -33.47, 24.68, 2.191], [25.93, 1.532, -166.7, -32.17]],
       3: [[-162.2, -33.06, 70.99, 15.17], [68.16, 13.62, -162.2, -31.90]],
       4: [[-168.5, -33.50, 23.84, 2.175], [25.99, 1.549, -164.6, -32.14]],
       5: [[-169.7, -33.93, 3.713, -3.511], [6.451, -3.984, -171.6, -33.46]]}
# rules 6..9 are printed equal to rules 4, 3, 2, 1
FLF_K1 = np.array([_F1[min(i, 10 - i)] for i in range(1, 10)], dtype=float)
FLF_K2 = np.array([_F2[min(i, 10 - i)] for i in range(1, 10)], dtype=float)
AR_581 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
DR_581 = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)
REF571 = "tests/seeds/test_thesis_ch5_uncertain.py"


def _per_rule(K):
    """(r, m, n) rule gains -> the (r, r_e, m, n) layout of the descriptor designs (mu^e = mu)."""
    K = np.asarray(K, float)
    return np.repeat(K[:, None], K.shape[0], axis=1)


@item("ch5-5.7.1-plf-level", "thesis Sec. 5.7.1", "printed X0, X1, X2 and PLF gains, dissipation inequality (5.66) "
      "at rho^2 = 0.001 on the box (numpy, dA only): largest eigenvalue", quick=True)
def _s571_level(ctx):
    from controllers.lmi.descriptor import check_descriptor_robust
    from models.descriptor import two_link_descriptor_9rule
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
    from controllers.lmi.descriptor import descriptor_fixed_analysis
    from models.descriptor import two_link_descriptor_9rule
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
    from controllers.lmi.descriptor.uncertain import uncertain_descriptor_data
    from models.descriptor import two_link_descriptor_9rule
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
                  f"({REF571})", details={"worst": min(mins)})


@item("ch5-fig5.3", "thesis Figs. 5.3-5.5", "printed PLF gains on MuJoCo (scenario thesis_5.7.1: zero start, 0.5 ms, "
      "2 s): int e'Qe / int (w'w + r'r) against rho^2 = 0.001")
def _fig53(ctx):
    # the scenario runner of scripts/thesis_ch5.py (loaded by path, as tests/seeds/test_thesis_ch5_figs_3_5.py does)
    import importlib.util
    from pathlib import Path
    spec = importlib.util.spec_from_file_location("_reproduce_thesis_ch5",
                                                  Path(__file__).resolve().parents[1] / "thesis_ch5.py")
    ch5 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ch5)
    r = ch5.run_5_7_1(np.array(PLF_K1), np.array(PLF_K2), t_final=2.0, physics_dt=5e-4, transient=1.0,
                      scenario="thesis_5.7.1")
    ratio = float(r["ratio"]) if r["completed"] else float("inf")
    return Result("ratio <= rho^2 = 0.001 (V(0) = 0)", ratio, ("below", 1e-3),
                  f"from the zero state V(0) = 0, so (5.5) reads int e'Qe <= rho^2 int (w'w + r'r); measured far below "
                  f"the level, unsaturated (max |u| {np.round(r['max_abs_u_cmd'], 1).tolist()} N m < 25/15); max |e| "
                  f"over 1-2 s {np.round(r['max_abs_e_after_transient'], 4).tolist()} (tests/seeds/"
                  "test_thesis_ch5_figs_3_5.py)",
                  details={"max_abs_e_after_transient": column(r["max_abs_e_after_transient"])})
