"""Thesis Chapter 5: fuzzy descriptor systems -- example (5.23)/(5.24) with Theorem 5.2 (Sec. 5.3.3,
Fig. 5.1) and the two-link descriptor model of Sec. 5.7.1 (Tables 5.1-5.4, Figs. 5.6-5.8).
Functions of ``controllers.lmi.descriptor`` and ``models.descriptor``; the printed matrices as in
tests/seeds/test_thesis_ch5.py."""
from __future__ import annotations

import numpy as np

from .core import Result, item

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
    ok = [float(p) for p in phis
          if check_descriptor_lmis(descriptor_1dof(phi=p), AR_5, 0.1, DR_5, 0.01, X_PRINTED, K1, K2)["max_condition"] < 0]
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
                  f"det {np.linalg.det(Ev):.3f}) reaches det {det:.3f} < 0, so E + dE is singular inside the uncertainty "
                  f"set and no robust certificate with the exact dE term exists; the designs here use dA only ({REF})")


@item("ch5-fig5.6", "thesis Figs. 5.6-5.8", "printed PLF gains on MuJoCo (scenario thesis_5.7.1_x0, 1 ms, 3 s): "
      "max |e| over 2-3 s")
def _fig56(ctx):
    import envs
    from models.descriptor import two_link_descriptor_9rule
    m = two_link_descriptor_9rule()
    K1, K2 = np.array(PLF_K1), np.array(PLF_K2)
    env = envs.make_env("TSFuzzy/TwoLink-v0", scenario="thesis_5.7.1_x0", control_dt=1e-3, t_final=3.0)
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
                  f"1 + 0.05 sin 2t / 1 + 0.05 cos 2t, torques w1/w2 ({REF})", details={"terminated": bool(term)})
