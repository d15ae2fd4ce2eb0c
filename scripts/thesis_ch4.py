#!/usr/bin/env python
"""Thesis Chapter 4 with parametric Lyapunov functions: the long reproductions.

    python scripts/thesis_ch4.py [--out runs/thesis_ch4] [--skip-map] [--map-grid 5x3] [--workers 2]

Writes results.json (every number below, seed value beside ours) and fig4_1_plf.png /
fig4_1_fixed.png (the stabilization region over (a_d1, a_d2) in [1, 3] x [1, 2]):

1. Example (4.30), Sec. 4.5.1: min gamma^2 with the fixed LF (Thm 4.4, a1 = 0.001, a2 = 100) and
   with the PLF (Thm 4.5 + Algorithm 4.2, sigma = 0.05, every factor, best kept); ILMI times.
2. Table 4.1: Algorithm 4.2 at gamma^2 = 0.1 (first factor whose fixed-LF gains pass Thm 4.5);
   our gains, P0, P1, P2 beside the printed ones; the printed gains analysed by Thm 4.5.
3. Pendulum (4.81), Sec. 4.5.2: min rho^2 fixed (Thm 4.6, a1 = 0.001, a2 = 10) and PLF
   (Thm 4.7 + Alg. 4.2); Table 4.2 at rho^2 = 0.05; the printed gains analysed by Thm 4.7.
4. Fig. 4.1: ``controllers.lmi.feasibility_map`` with Thm 4.3 + Alg. 4.1 vs Thm 4.1.
5. The physics step each design needs (``controllers.stepsize``).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

AR_482 = np.array([[0.0, 1.0], [-4.0, -3.0]])
DR_482 = np.array([[0.0], [1.0]])
K41_PLF = [[-41.87, -379.3, 135.8, 26.85], [-42.09, -381.6, 136.7, 27.02],
           [-34.73, -310.3, 110.0, 21.76], [-35.12, -314.1, 111.4, 22.06]]
K41_FLF = [[-124.7, -1472, 604.2, 99.60], [-124.5, -1469, 603.3, 99.44],
           [-105.4, -1238, 506.7, 83.60], [-107.6, -1265, 517.7, 85.42]]
K42_PLF = [[10.139, 2.4517, 0.1307, 0.0123], [9.3189, 3.0388, 0.2819, 0.0627]]
K42_FLF = [[58.624, 27.700, 0.2215, 0.2055], [63.365, 29.703, 0.4579, 0.2542]]


def _j(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, dict):
        return {k: _j(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_j(x) for x in v]
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, complex):
        return [v.real, v.imag]
    return v


def _try(fn):
    try:
        return fn()
    except Exception as exc:   # recorded in results.json, the run goes on
        return {"error": f"{type(exc).__name__}: {exc}"}


def lee4_part():
    from controllers.lmi import hinf_stabilize
    from controllers.lmi.parametric import plf_analysis, plf_hinf, plf_system
    from models.library import get_model
    m = get_model("lee4_4rule")
    sysd = plf_system(m, "hinf", Q=1.0)
    out = {}
    t = time.perf_counter()
    fixed = hinf_stabilize(m, 1.0, gain_limits=(0.001, 100.0))
    out["fixed_min_gamma2"] = {"seed": 0.087, "ours": fixed.bound["value"], "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    plf = plf_hinf(m, 1.0, gain_limits=(0.001, 100.0))
    out["plf_min_gamma2"] = {"seed": 0.076, "ours": plf.bound["value"], "ilmi_time_s": time.perf_counter() - t,
                             "best_factor": [h["factor"] for h in plf.extras["ilmi"] if h["gamma2"] == plf.bound["value"]],
                             "history": plf.extras["ilmi"], "sample_check": plf.extras["sample_check"]}
    # H2's reading of the fixed-LF number: the thesis's rank-one factor of the d1-term (p. 75)
    mt = get_model("lee4_4rule", d1_factor="thesis")
    t = time.perf_counter()
    fixed_t = hinf_stabilize(mt, 1.0, gain_limits=(0.001, 100.0))
    an_t = _try(lambda: plf_analysis(sysd, fixed_t.gains["K"]))
    plf_t = _try(lambda: plf_hinf(mt, 1.0, gain_limits=(0.001, 100.0)))
    out["thesis_factor"] = {
        "fixed_min_gamma2": {"seed": 0.087, "ours": fixed_t.bound["value"]},
        "plf_of_those_gains": an_t if isinstance(an_t, dict) else an_t.gamma2,
        "plf_ilmi_best": plf_t if isinstance(plf_t, dict) else {"ours": plf_t.bound["value"], "history": plf_t.extras["ilmi"]},
        "time_s": time.perf_counter() - t,
        "note": "the rank-one factor d1 [0, 1/a, a, 0]' [a/2, a, 3a/4, 0] is not a superset of the true d1-term "
                "(row 3 differs), so its Thm 4.4 certificate does not cover (4.30); the PLF analysis uses (4.30)"}
    t = time.perf_counter()
    d41 = _try(lambda: plf_hinf(m, 1.0, gamma2=0.1, gain_limits=(0.001, 100.0)))
    if isinstance(d41, dict):
        out["table_4_1"] = d41
    else:
        h = d41.extras["ilmi"]
        out["table_4_1"] = {"ilmi_time_s": time.perf_counter() - t,
                            "seed_final_iteration_time_s": 92.64,
                            "final_iteration_time_s": d41.extras["final_iteration_time_s"],
                            "seed_c_sigma": 0.9, "c_sigma": round(1 - h[-1]["factor"], 10),
                            "K_plf_ours": d41.gains["K"][:, 0, :], "K_plf_seed": K41_PLF,
                            "K_fixed_ours_at_that_factor": d41.extras["fixed_lf_gains"]["K"][:, 0, :],
                            "K_fixed_seed": K41_FLF, "P0": d41.lyapunov["P0"], "P1": d41.lyapunov["Pl"][0],
                            "P2": d41.lyapunov["Pl"][1], "history": h, "sample_check": d41.extras["sample_check"]}
    out["table_4_1"]["printed_gains_min_gamma2_thm_4_5"] = {
        "plf_column": _try(lambda: plf_analysis(sysd, np.array(K41_PLF)[:, None, :]).gamma2),
        "fixed_column": _try(lambda: plf_analysis(sysd, np.array(K41_FLF)[:, None, :]).gamma2)}
    return out


def pendulum_part():
    from controllers.lmi import hinf_tracking
    from controllers.lmi.parametric import plf_analysis, plf_hinf_tracking, plf_system
    from controllers.stepsize import check_step
    from models.library import get_model
    m = get_model("pendulum_2rule")
    Q = 100 * np.eye(2)
    sysd = plf_system(m, "tracking", Q=Q, Ar=AR_482, Dr=DR_482)
    out = {}
    t = time.perf_counter()
    fixed = hinf_tracking(m, AR_482, Q, Dr=DR_482, gain_limits=(0.001, 10.0))
    out["fixed_min_rho2"] = {"seed": 0.0326, "ours": fixed.bound["value"], "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    plf = _try(lambda: plf_hinf_tracking(m, AR_482, Q, Dr=DR_482, gain_limits=(0.001, 10.0)))
    out["plf_min_rho2"] = plf if isinstance(plf, dict) else {
        "seed": 0.01, "ours": plf.bound["value"], "ilmi_time_s": time.perf_counter() - t, "history": plf.extras["ilmi"]}
    t = time.perf_counter()
    d42 = _try(lambda: plf_hinf_tracking(m, AR_482, Q, Dr=DR_482, rho2=0.05, gain_limits=(0.001, 10.0)))
    if isinstance(d42, dict):
        out["table_4_2"] = d42
    else:
        K = np.concatenate([d42.gains["K1"], d42.gains["K2"]], axis=2)[:, 0, :]
        out["table_4_2"] = {"ilmi_time_s": time.perf_counter() - t, "seed_final_iteration_time_s": 272.6,
                            "final_iteration_time_s": d42.extras["final_iteration_time_s"],
                            "c_sigma": round(1 - d42.extras["ilmi"][-1]["factor"], 10),
                            "K_plf_ours": K, "K_plf_seed": K42_PLF,
                            "K_fixed_ours": np.concatenate([d42.extras["fixed_lf_gains"]["K1"],
                                                            d42.extras["fixed_lf_gains"]["K2"]], axis=2)[:, 0, :],
                            "K_fixed_seed": K42_FLF, "P0": d42.lyapunov["P0"], "Pl": d42.lyapunov["Pl"],
                            "sample_check": d42.extras["sample_check"],
                            "step": check_step(m, d42.gains, 1e-3, law="tracking_e", raise_error=False)}
    out["table_4_2"]["printed_gains_min_rho2_thm_4_7"] = {
        "plf_column": _try(lambda: plf_analysis(sysd, np.array(K42_PLF)[:, None, :]).gamma2),
        "fixed_column": _try(lambda: plf_analysis(sysd, np.array(K42_FLF)[:, None, :]).gamma2)}
    for name, K in (("printed_plf", K42_PLF), ("printed_fixed", K42_FLF)):
        K = np.array(K)[:, None, :]
        out["table_4_2"][f"step_{name}"] = check_step(m, {"K1": K[:, :, :2], "K2": K[:, :, 2:]}, 1e-3,
                                                      law="tracking_e", raise_error=False)
    return out


def map_part(outdir: Path, grid: tuple[int, int], workers: int):
    from controllers.lmi.feasibility_map import design_check, feasibility_map, plot_feasibility_map
    g = {"ad1": np.linspace(1, 3, grid[0]), "ad2": np.linspace(1, 2, grid[1])}
    res = {}
    for key, method, title in (("plf", "plf-stabilize", "Thm 4.3 + Alg. 4.1 (PLF)"),
                               ("fixed", "robust", "Thm 4.1 (constant LF)")):
        fm = feasibility_map(design_check("lee4_4rule", method), g, workers=workers)
        plot_feasibility_map(fm, outdir / f"fig4_1_{key}.png", title=f"(4.30): {title}")
        res[key] = fm.to_dict()
    return res


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/thesis_ch4")
    p.add_argument("--skip-map", action="store_true")
    p.add_argument("--map-grid", default="5x3", help="points on a_d1 x a_d2 (thesis Fig. 4.1: 11x11)")
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {}

    def save():   # after every part, so that a long run leaves what it has
        (out / "results.json").write_text(json.dumps(_j(res), indent=1, default=str))

    res["pendulum"] = pendulum_part()
    save()
    res["lee4"] = lee4_part()
    save()
    if not a.skip_map:
        nx, ny = (int(v) for v in a.map_grid.lower().split("x"))
        res["fig_4_1"] = map_part(out, (nx, ny), a.workers)
        save()
    print(f"wrote {out / 'results.json'}")


if __name__ == "__main__":
    from controllers.cli import user_errors
    from envs.cli import run_main

    run_main(main, user_errors())
