#!/usr/bin/env python
"""Thesis Chapter 5 (fuzzy descriptor systems): the long reproductions.

    python scripts/thesis_ch5.py [--out runs/thesis_ch5] [--manipulator] [--solver auto|CLARABEL]

Writes results.json (and fig5_1.png):

1. Example (5.23)/(5.24): Thm 5.2 at Q = 0.1 I, rho^2 = 0.01 (our X, K) beside the printed X, K;
   the printed point checked against Thm 5.2 for phi = 4 and over a scan of phi; Fig. 5.1
   (x0 = [0.5, 0], x_r0 = 0, w = sin 5t, r = 2 sin(t/2), 50 s, RK4 at 2 ms) with both gain sets.
2. ``--manipulator`` (slow: the PLF problem has 144 LMIs of size 24): Sec. 5.7.1, the fixed-LF
   min rho^2 (dA only, r on the velocity rows) and the printed PLF / fixed gains analysed by
   Thm 5.8 at rho^2 = 0.001, then Algorithm 5.1.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

AR_5 = np.array([[0.0, 1.0], [-2.0, -3.0]])
DR_5 = np.array([[0.0], [1.0]])
AR_581 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
DR_581 = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)


def _j(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {str(k): _j(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_j(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    return v


def example_5_23(out: Path):
    import importlib.util

    from controllers.lmi.descriptor import (DescriptorDesign, check_descriptor_lmis, descriptor_control,
                                            descriptor_hinf_tracking)
    from models.descriptor import descriptor_1dof, simulate
    spec = importlib.util.spec_from_file_location("ch5", Path(__file__).resolve().parents[1] / "tests/seeds/test_thesis_ch5.py")
    ch5 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ch5)
    m = descriptor_1dof()
    K1p, K2p = ch5.printed_gains()
    res = {"printed_check_phi4": check_descriptor_lmis(m, AR_5, 0.1, DR_5, 0.01, ch5.X_PRINTED, K1p, K2p)}
    scan = {}
    for phi in np.round(np.arange(2.5, 4.51, 0.05), 3):
        scan[float(phi)] = check_descriptor_lmis(descriptor_1dof(phi=phi), AR_5, 0.1, DR_5, 0.01, ch5.X_PRINTED, K1p, K2p)["max_condition"]
    ok = [p for p, v in scan.items() if v < 0]
    res["printed_feasible_phi_range"] = [min(ok), max(ok)] if ok else None
    t = time.perf_counter()
    ours = descriptor_hinf_tracking(m, AR_5, 0.1 * np.eye(2), Dr=DR_5, rho2=0.01)
    res["ours"] = {"time_s": time.perf_counter() - t, "verified": ours.verified, "K1": ours.K1, "K2": ours.K2, "X": ours.X}
    res["printed"] = {"K1": K1p, "K2": K2p}
    mn = descriptor_hinf_tracking(m, AR_5, 0.1 * np.eye(2), Dr=DR_5)
    res["min_rho2"] = {"ours": mn.rho2, "note": "unbounded below up to the |X3.| <= 1e9 bound"}
    sims = {}
    printed = DescriptorDesign("printed", K1p, K2p, ch5.X_PRINTED, 0.01, False, {}, None, None, m)
    for name, d in (("printed", printed), ("ours", ours)):
        t = time.perf_counter()
        s = simulate(m, descriptor_control(d), [0.5, 0.0], 50.0, 2e-3, w=lambda t: [np.sin(5 * t)],
                     reference=(AR_5, DR_5, lambda t: [2 * np.sin(t / 2)], [0.0, 0.0]))
        e = s["x"] - s["x_r"]
        late = s["t"] > 10
        sims[name] = {"wall_s": time.perf_counter() - t, "max_abs_e_after_10s": np.abs(e[late]).max(axis=0),
                      "max_abs_u": float(np.abs(s["u"]).max()), "t": s["t"][::50], "x": s["x"][::50], "x_r": s["x_r"][::50]}
    res["fig_5_1"] = sims
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, figsize=(6, 5), sharex=True)
        for k in range(2):
            ax[k].plot(sims["ours"]["t"], sims["ours"]["x_r"][:, k], "k-", label="x_r")
            for name, st in (("printed", "--"), ("ours", ":")):
                ax[k].plot(sims[name]["t"], sims[name]["x"][:, k], st, label=f"x ({name} gains)")
            ax[k].set_ylabel(["x1 [rad]", "x2 [rad/s]"][k])
        ax[1].set_xlabel("t [s]")
        ax[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(out / "fig5_1.png", dpi=110)
        plt.close(fig)
    except Exception as exc:  # plotting is optional
        res["plot_error"] = str(exc)
    return res


def manipulator(solver: str):
    import importlib.util

    from controllers.lmi.descriptor import descriptor_ilmi, descriptor_plf_analysis, descriptor_robust_fixed
    from models.descriptor import two_link_descriptor_9rule
    spec = importlib.util.spec_from_file_location("ch5", Path(__file__).resolve().parents[1] / "tests/seeds/test_thesis_ch5.py")
    ch5 = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ch5)
    m = two_link_descriptor_9rule()
    Q = 0.01 * np.eye(4)
    res = {}
    t = time.perf_counter()
    try:
        d = descriptor_robust_fixed(m, AR_581, Q, Dr=DR_581, solver=solver)
        res["fixed_min_rho2"] = {"ours": d.rho2, "max_abs_K1": float(np.abs(d.K1).max()), "time_s": time.perf_counter() - t}
    except Exception as exc:
        res["fixed_min_rho2"] = {"error": f"{type(exc).__name__}: {exc}"}
    K1 = np.repeat(np.array(ch5.PLF_K1)[:, None], 9, axis=1)
    K2 = np.repeat(np.array(ch5.PLF_K2)[:, None], 9, axis=1)
    t = time.perf_counter()
    try:
        an = descriptor_plf_analysis(m, K1, K2, AR_581, Q, Dr=DR_581, rho2=0.001, solver=solver)
        res["printed_plf_gains_thm_5_8_at_0.001"] = {"passed": an["report"].passed, "time_s": time.perf_counter() - t}
    except Exception as exc:
        res["printed_plf_gains_thm_5_8_at_0.001"] = {"error": f"{type(exc).__name__}: {str(exc)[:400]}",
                                                      "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    try:
        out = descriptor_ilmi(m, AR_581, Q, Dr=DR_581, rho2=0.001, solver=solver)
        res["algorithm_5_1"] = {"history": out["history"], "time_s": time.perf_counter() - t,
                                "K1": out["design"].K1[:, 0], "K2": out["design"].K2[:, 0]}
    except Exception as exc:
        res["algorithm_5_1"] = {"error": f"{type(exc).__name__}: {str(exc)[:600]}", "time_s": time.perf_counter() - t}
    return res


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/thesis_ch5")
    p.add_argument("--manipulator", action="store_true")
    p.add_argument("--solver", default="auto")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {"example_5_23": example_5_23(out)}
    if a.manipulator:
        res["manipulator_5_7_1"] = manipulator(a.solver)
    (out / "results.json").write_text(json.dumps(_j(res), indent=1, default=str))
    print(f"wrote {out / 'results.json'}")


if __name__ == "__main__":
    from controllers.cli import user_errors
    from envs.cli import run_main

    run_main(main, user_errors())
