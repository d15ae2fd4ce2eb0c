"""Seed 001 reproduction: partial-state PDC by homotopy on the flexible-joint pendulum.

    python scripts/seed001_homotopy.py [--out runs/seed001] [--N 8] [--t-final 10] [--u-max 200]

1. Step 1: full-state gains by LMIs (10)-(11) with min trace(P) (``full_state_min_trace``).
2. Algorithm 1 with K_i = [Kbar_i, 0] (x1, x2 measured), N = 8: the iteration history beside
   the seed's Table I (the seed's iterates are one of infinitely many feasible points of each LMI,
   so they are printed for comparison, not expected to the digit).
3. The rule labelling of the printed partial-state gains: local eigenvalues over every sign choice,
   the static condition of rule 1, the nonlinear loop from x0 = [1, 0, 0, 0] (scipy), and whether a
   common P exists, for the labels as printed and swapped.
4. MuJoCo ``TSFuzzy/FlexJoint-v0`` (scenario seed001: x0 = [1, 0, 0, 0], 1 ms physics and control):
   full-state vs partial-state (the partial-state policy reads only obs[0:2]) and the printed gains
   with the resolved labels: x1..x4 and u (Figs. 3-7), written to ``figs3-7.png``, ``metrics.json``
   and ``table_I.txt``.  The seed gives no torque limit; ``--u-max`` (default 200 N m) sets the
   actuator range, and the peak torque is reported.
"""
from __future__ import annotations

import argparse
import itertools
import math
from pathlib import Path

import numpy as np

from tsfuzzy.models.printed.seed001 import K1_FULL_PRINTED, K2_FULL_PRINTED, TABLE_I
from tsfuzzy.models.ts_model import dumps_json

#: Seed 001 as printed (models.printed.seed001; signs as in Table I row 8; digits as extracted).
PRINTED_FULL = {"K1": K1_FULL_PRINTED.tolist(), "K2": K2_FULL_PRINTED.tolist()}
PRINTED_TABLE_I = TABLE_I
PRINTED_PARTIAL = {"K1": TABLE_I[-1][0], "K2": TABLE_I[-1][1]}


def local_eigs(model, k_rule1, k_rule2):
    """max Re eig(A_i + B_i [k, 0, 0]) for each rule."""
    out = []
    for i, k in enumerate((k_rule1, k_rule2)):
        K = np.zeros((1, model.n_states))
        K[0, :len(k)] = k
        out.append(float(np.linalg.eigvals(model.A[i] + model.B[i] @ K).real.max()))
    return out


def best_signs(model, k_rule1, k_rule2):
    """The sign choice minimizing the worse of the two local loops' max Re eig."""
    best = None
    for s in itertools.product((1.0, -1.0), repeat=4):
        e = local_eigs(model, np.multiply(s[:2], np.abs(k_rule1)), np.multiply(s[2:], np.abs(k_rule2)))
        if best is None or max(e) < max(best[1]):
            best = (s, e)
    return best


def nonlinear_loop(K, x0, t_final=10.0):
    """Seed 001 eq. (19)-(22) under u = sum mu_i K_i x (scipy, rtol 1e-8)."""
    from scipy.integrate import solve_ivp

    from tsfuzzy.models.plants.flexjoint import dynamics

    def f(t, x):
        mu1 = math.sin(x[0]) / x[0] if x[0] != 0 else 1.0
        return dynamics(x, (mu1 * K[0] + (1 - mu1) * K[1]) @ x)

    sol = solve_ivp(f, (0.0, t_final), x0, rtol=1e-8, atol=1e-10)
    return sol.t, sol.y


def rollout(policy, u_max, duration):
    from tsfuzzy.envs import make_env
    from tsfuzzy.models.plants.flexjoint import FlexJointParams
    env = make_env("TSFuzzy/FlexJoint-v0", scenario="seed001", control_dt=0.001, t_final=duration,
                   params=FlexJointParams(u_max=u_max))
    obs, _ = env.reset(seed=0)
    T, X, U = [0.0], [np.asarray(obs[:4], dtype=float)], []   # noise-free: obs = x(0)
    while True:
        u = policy(obs)
        obs, _, term, trunc, info = env.step(u)
        T.append(info["t"])
        X.append(np.asarray(info["x"])[:4])
        U.append(np.asarray(info["u"]).reshape(-1))
        if term or trunc:
            break
    env.close()
    return np.array(T), np.array(X), np.array(U), bool(term)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/seed001")
    ap.add_argument("--N", type=int, default=8)
    ap.add_argument("--t-final", dest="t_final", type=float, default=10.0, help="episode length, s (default 10)")
    ap.add_argument("--u-max", type=float, default=200.0)
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    from tsfuzzy.controllers.lmi.homotopy import full_state_min_trace, partial_state_homotopy
    from tsfuzzy.controllers.observer_policy import partial_state_policy
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.library import get_model

    model = get_model("flexjoint_2rule")
    fs = full_state_min_trace(model)
    d = partial_state_homotopy(model, measured=[0, 1], N=args.N, start=fs)
    hist = d.extras["homotopy"]
    lines = ["Seed 001 Table I: ours (accepted steps of Algorithm 1) vs printed", fs.summary(), d.summary(),
             "full-state K* (ours):  " + "  ".join(np.array2string(k.ravel(), precision=4) for k in fs.gains["K"]),
             "full-state (printed):  " + str(PRINTED_FULL),
             f"{'k':>2} {'N':>3} {'lambda':>7} step  ours Kbar1 | Kbar2                         printed K1 | K2"]
    acc = [s for s in hist["steps"] if s["feasible"]]
    for k, s in enumerate(acc, start=1):
        K = np.asarray(s["K"])[:, 0, :2]
        pr = PRINTED_TABLE_I[k - 1] if k <= len(PRINTED_TABLE_I) and args.N == 8 else ("", "")
        lines.append(f"{k:2d} {s['N']:3d} {s['lambda']:7.4f}  {s['kind']}   "
                     f"[{K[0, 0]:9.4f} {K[0, 1]:9.4f}] | [{K[1, 0]:9.4f} {K[1, 1]:9.4f}]     {pr[0]} | {pr[1]}")
    lines.append(f"attempts: {len(hist['steps'])} (K-steps and P-steps), accepted: {hist['iterations']}, "
                 f"final N = {hist['N_final']}")
    lines.append("P (ours, trace n):\n" + np.array2string(d.lyapunov["P"], precision=4))

    # ---- labelling of the printed partial-state gains
    ev = {}
    for lab, (k1, k2) in {"as printed": (PRINTED_PARTIAL["K1"], PRINTED_PARTIAL["K2"]),
                          "swapped": (PRINTED_PARTIAL["K2"], PRINTED_PARTIAL["K1"])}.items():
        s, e = best_signs(model, k1, k2)
        K = np.zeros((2, 1, 4))
        K[0, 0, :2], K[1, 0, :2] = np.multiply(s[:2], np.abs(k1)), np.multiply(s[2:], np.abs(k2))
        t, y = nonlinear_loop(K[:, 0, :], np.array([1.0, 0, 0, 0]))
        from tsfuzzy.controllers.lmi import analyze_quadratic
        try:
            analyze_quadratic(model, K)
            commonP = True
        except Exception:   # InfeasibleDesign / NotVerified: no common P
            commonP = False
        ev[lab] = {"signs": s, "max_re_eig_rule1": e[0], "max_re_eig_rule2": e[1], "x_10s": y[:, -1].tolist(),
                   "common_P": commonP, "K_rule1": K[0, 0, :2].tolist(), "K_rule2": K[1, 0, :2].tolist()}
        lines.append(f"printed partial gains, labels {lab}: best signs {s}, max Re eig rule 1 {e[0]:+.4f}, "
                     f"rule 2 {e[1]:+.4f}; nonlinear loop x(10 s) = {np.round(y[:, -1], 4).tolist()}; "
                     f"common P (Tanaka-Wang): {commonP}")
    lines.append("rule 1 (sin x1/x1 = 1) static condition: det(A1 + B K) = -150 (k1 + 9.8) > 0  <=>  "
                 "k1 < -m g l = -9.8")
    (out / "table_I.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))

    # ---- MuJoCo: full vs partial state, printed gains with the resolved labels
    Kp = np.zeros((2, 1, 4))
    Kp[0, 0, :2], Kp[1, 0, :2] = ev["swapped"]["K_rule1"], ev["swapped"]["K_rule2"]
    pols = {"full-state (ours)": PDCPolicy.from_design(fs), "partial-state (ours)": partial_state_policy(d),
            "partial-state (printed, labels swapped)": PDCPolicy(model.rule_base, "regulation", K=Kp)}
    runs, metrics = {}, {}
    for name, pol in pols.items():
        T, X, U, term = rollout(pol, args.u_max, args.t_final)
        runs[name] = (T, X, U)
        after = T[1:] >= args.t_final / 2
        metrics[name] = {"terminated": term, "x_final": X[-1].tolist(), "max_abs_u": float(np.abs(U).max()),
                         "control_energy": float(np.sum(U ** 2) * 0.001),
                         "max_abs_x1_after_half": float(np.abs(X[1:][after, 0]).max()),
                         "settling_time_x1_2pct": float(next((T[i] for i in range(len(T))
                                                              if np.all(np.abs(X[i:, 0]) <= 0.02)), float("nan")))}
        print(f"MuJoCo {name}: x(T) = {np.round(X[-1], 5).tolist()}, max|u| = {metrics[name]['max_abs_u']:.2f} N m, "
              f"settling(2%) = {metrics[name]['settling_time_x1_2pct']:.3f} s")
    (out / "metrics.json").write_text(dumps_json({"design": {"K_full": fs.gains["K"].tolist(),
                                                             "K_partial": d.gains["K"].tolist(),
                                                             "P": d.lyapunov["P"].tolist(), "homotopy": hist},
                                                  "labelling": ev, "mujoco": metrics, "u_max": args.u_max},
                                                 indent=1, default=float))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(5, 1, figsize=(7, 12), sharex=True)
        names = ["x1 [rad] (Fig. 3)", "x2 [rad/s] (Fig. 4)", "x3 (Fig. 5)", "x4 (Fig. 6)", "u [N m] (Fig. 7)"]
        for (name, (T, X, U)), ls in zip(runs.items(), ("--", "-", ":")):
            for k in range(4):
                ax[k].plot(T, X[:, k], ls, label=name)
            ax[4].plot(T[1:], U[:, 0], ls, label=name)
        for a, nm in zip(ax, names):
            a.set_ylabel(nm)
            a.grid(True, alpha=0.3)
        ax[0].legend(fontsize=7)
        ax[-1].set_xlabel("t [s]")
        fig.suptitle("Seed 001 on MuJoCo FlexJoint-v0: full- vs partial-state (x0 = [1, 0, 0, 0])")
        fig.tight_layout()
        fig.savefig(out / "figs3-7.png", dpi=90)
    except ImportError:
        print("matplotlib missing: no figure")
    print(f"wrote {out}/table_I.txt, metrics.json, figs3-7.png")
    return 0
