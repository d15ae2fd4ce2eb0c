"""Thesis Chapter 4 with parametric Lyapunov functions: the long reproductions.

    python scripts/thesis_ch4.py [--out runs/thesis_ch4] [--parts pendulum,lee4,map] [--skip-map]
                                 [--map-grid 5x3 | --full-map] [--workers 2]

``--full-map`` runs Fig. 4.1 at the thesis's resolution (11 x 11 on a_d1 in [1, 3], a_d2 in
[1, 2]); ``--parts map --full-map`` runs only that.

Writes results.json (every number below, seed value beside ours) and fig4_1_plf.png /
fig4_1_fixed.png (the stabilization region over (a_d1, a_d2) in [1, 3] x [1, 2]):

1. Example (4.30), Sec. 4.5.1: min gamma^2 with the fixed LF (Thm 4.4, a1 = 0.001, a2 = 100) and
   with the PLF under reading (A) (the smallest level Algorithm 4.2 passes, run at that level)
   and (B) (Step 4 minimizing gamma^2 for the fixed-LF minimum design's gains), for the exact
   and the thesis's rank-one factor of the d1-term; ILMI times.
2. Table 4.1: Algorithm 4.2 at gamma^2 = 0.1, mode "first" and "thesis" (Steps 3-6 as printed);
   our gains, P0, P1, P2 beside the printed ones; the printed gains under Thm 4.5.
3. Pendulum (4.81), Sec. 4.5.2: min rho^2 fixed (Thm 4.6, a1 = 0.001, a2 = 10) and PLF
   (readings (A), (B)); Table 4.2 at rho^2 = 0.05 (both modes); the printed gains under Thm 4.7.
4. Fig. 4.1: ``controllers.lmi.feasibility_map`` with Thm 4.3 + Alg. 4.1 vs Thm 4.1.
   Figs. 4.6-4.9 (``--parts scenario``): our PLF design on MuJoCo for 15 s, its bound checked.
5. The physics step each design needs (``controllers.stepsize``).
6. ``--parts figs_4_2_5`` (Figs. 4.2-4.5, example (4.30) on the ODE env): our Algorithm 4.2 designs at
   gamma^2 = 0.1, 0.5 and the printed Table 4.1 gains from x(0) = 0 with the square waves and from
   x(0) = [0.8, 0.1, -0.1, -0.5] without and with them; int z'z against gamma^2 int w'w + V(0);
   gamma^2 = 0.08 refused (ILMI history).  Writes fig4_2_3.png, fig4_4_5.png.
7. ``--parts figs_4_6_8`` (Figs. 4.6-4.8, pendulum on MuJoCo, x(0) = [pi/3, 0]): our PLF designs at
   rho^2 = 0.1 and at 0.011 (0.01 is refused: below our minimum [0.01078, 0.0110]) beside 0.05;
   int e'Qe against rho^2 int |w~|^2 + V(0), late error.  Writes fig4_6_8.png.

Measured (15 s, 2-core development machine):

* figs_4_2_5, x(0) = 0 with the square waves (int w'w = 10.002), RK4 at 1 ms (the step rule allows
  9-28 ms): int z'z / int w'w = 6.0e-6 (ours 0.1, |K| 1217, Step 3 factor 0.85), 6.4e-6 (ours 0.5,
  |K| 618, factor 1.0), 9.4e-6 (printed PLF, Thm 4.5 level 0.496), 6.9e-6 (printed fixed-LF, level
  0.1); peak |x1| 0.23-0.26 (Fig. 4.2: 0.25), |u| 1.7-2.7 (Fig. 4.3: 2).  x(0) = [0.8, 0.1, -0.1,
  -0.5], no w: int z'z 0.0327 / 0.0355 / 0.0300 / 0.0309 <= V(0) 0.453 / 0.405 / 10.48 / 0.507;
  every set swings x1 out of the domain (peak |x1| 2.31 / 2.21 / 1.44 / 2.01; Fig. 4.4: -2), peak
  |u| 232.6 / 117.8 / 98.4 / 357.2 (Fig. 4.5 inset: about -300 for the fixed LF).  gamma^2 = 0.08:
  refused, 20 ILMI iterations (factors 1-0.85 Step 3 infeasible, 0.8-0.05 Step 4 infeasible).
* figs_4_6_8 (MuJoCo): rho^2 = 0.01 refused (Step 3 infeasible at all 20 factors); int e'Qe <=
  bound: 0.011 132.6 <= 256.7 (0.2 ms step), 0.05 137.0 <= 438.8 (0.5 ms), 0.1 134.2 <= 621.5
  (1 ms), 0.1 at factor 1.0 141.2 <= 633.0 (0.5 ms); late (3-15 s) |e| [0.0082, 0.0112],
  [0.0028, 0.0081], [0.0046, 0.0095], [0.0082, 0.0088]; peak |u| = |u(0)| 36.3 / 20.2 / 14.7 / 24.7.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tsfuzzy.models.printed.thesis_4 import AR_482, DR_482, K41_FLF, K41_PLF, K42_FLF, K42_PLF, MIN_LEVELS

from .thesis_ch4_figs import figs_4_2_5_part, figs_4_6_8_part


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


def _reading_a(fixed_at_level, fixed_min, sysd, model, hi, gain_of=None):
    """Reading (A) of the minimum: the smallest level at which Algorithm 4.2 (run at that level)
    passes, by bisection (controllers.lmi.parametric.level)."""
    from tsfuzzy.controllers.lmi.parametric.level import ilmi_min_level
    r = ilmi_min_level(fixed_at_level, fixed_min, sysd, model, hi=hi, gain_of=gain_of)
    return r.to_dict()


def _table(design, kind, t0, seed_time, extra):
    h = design.extras["ilmi"]
    return {"ilmi_time_s": time.perf_counter() - t0, "seed_final_iteration_time_s": seed_time,
            "final_iteration_time_s": design.extras["final_iteration_time_s"],
            "c_sigma": round(1 - h[-1]["factor"], 10) if kind == "first" else
            round(1 - [x for x in h if x["plf_status"] == "feasible"][-1]["factor"], 10),
            "history": h, "P0": design.lyapunov["P0"], "Pl": design.lyapunov["Pl"],
            "sample_check": design.extras["sample_check"], **extra}


def lee4_part():
    """Example (4.30): fixed-LF minimum (Thm 4.4), the PLF minimum under readings (A) and (B)
    (tests/seeds/test_thesis_ch4_readings.py), both factorizations of the d1-term, Table 4.1."""
    from tsfuzzy.controllers.lmi import hinf_stabilize
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_hinf, plf_system
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    sysd = plf_system(m, "hinf", Q=1.0)
    out = {}
    for fac in ("exact", "thesis"):
        mf = get_model("lee4_4rule", d1_factor=fac)
        t = time.perf_counter()
        fixed = hinf_stabilize(mf, 1.0, gain_limits=(0.001, 100.0))
        o = {"fixed_min_gamma2": {"seed": MIN_LEVELS["fixed_gamma2"], "ours": fixed.bound["value"],
                                  "time_s": time.perf_counter() - t}}
        t = time.perf_counter()
        b = _try(lambda: plf_analysis(sysd, fixed.gains["K"]).gamma2)
        o["plf_min_gamma2_reading_B"] = {"seed": MIN_LEVELS["plf_gamma2"], "ours": b, "time_s": time.perf_counter() - t}
        t = time.perf_counter()
        o["plf_min_gamma2_reading_A"] = {"seed": MIN_LEVELS["plf_gamma2"], "time_s": None, **_try(lambda: _reading_a(
            lambda mm, lv: hinf_stabilize(mm, 1.0, gamma2=lv, robust=True, gain_limits=(0.001, 100.0)),
            lambda mm: hinf_stabilize(mm, 1.0, robust=True, gain_limits=(0.001, 100.0)), sysd, mf, 0.1))}
        o["plf_min_gamma2_reading_A"]["time_s"] = time.perf_counter() - t
        out[f"d1_factor_{fac}"] = o
    out["note"] = ("d1_factor 'thesis': the printed rank-one factor of the d1-term (p. 75) is not a superset of the "
                   "model's d1-term (row 3 differs), so its Thm 4.4 certificate does not cover (4.30); "
                   "Step 4 uses (4.30)")
    for mode in ("first", "thesis"):
        t = time.perf_counter()
        d41 = _try(lambda: plf_hinf(m, 1.0, gamma2=0.1, gain_limits=(0.001, 100.0), mode=mode))
        out[f"table_4_1_{mode}"] = d41 if isinstance(d41, dict) else _table(d41, mode, t, 92.64, {
            "seed_c_sigma": 0.9, "K_plf_ours": d41.gains["K"][:, 0, :], "K_plf_seed": K41_PLF,
            "K_fixed_ours_at_that_factor": d41.extras["fixed_lf_gains"]["K"][:, 0, :], "K_fixed_seed": K41_FLF})
    out["table_4_1_printed_gains"] = {
        "plf_column_passes_0.53": _try(lambda: plf_analysis(sysd, np.array(K41_PLF)[:, None, :],
                                                            gamma2=0.53).gamma2),
        "fixed_column_passes_0.1": _try(lambda: plf_analysis(sysd, np.array(K41_FLF)[:, None, :], gamma2=0.1).gamma2)}
    return out


def pendulum_part():
    """Pendulum (4.81): fixed-LF minimum (Thm 4.6), PLF minimum under readings (A) and (B),
    Table 4.2 (both ILMI modes), the printed gains under Thm 4.7, the physics step each needs."""
    from tsfuzzy.controllers.lmi import hinf_tracking
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_hinf_tracking, plf_system
    from tsfuzzy.controllers.stepsize import check_integrator_step
    from tsfuzzy.models.library import get_model
    m = get_model("pendulum_2rule")
    Q = 100 * np.eye(2)
    sysd = plf_system(m, "tracking", Q=Q, Ar=AR_482, Dr=DR_482)
    gl = (0.001, 10.0)

    def gain_of(d):
        return np.concatenate([d.gains["K1"], d.gains["K2"]], axis=2)

    out = {}
    t = time.perf_counter()
    fixed = hinf_tracking(m, AR_482, Q, Dr=DR_482, gain_limits=gl)
    out["fixed_min_rho2"] = {"seed": MIN_LEVELS["fixed_rho2"], "ours": fixed.bound["value"],
                             "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    out["plf_min_rho2_reading_B"] = {"seed": MIN_LEVELS["plf_rho2"],
                                     "ours": _try(lambda: plf_analysis(sysd, gain_of(fixed)).gamma2),
                                     "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    out["plf_min_rho2_reading_A"] = {"seed": MIN_LEVELS["plf_rho2"], **_try(lambda: _reading_a(
        lambda mm, lv: hinf_tracking(mm, AR_482, Q, Dr=DR_482, rho2=lv, robust=True, gain_limits=gl),
        lambda mm: hinf_tracking(mm, AR_482, Q, Dr=DR_482, robust=True, gain_limits=gl), sysd, m, 0.05, gain_of))}
    out["plf_min_rho2_reading_A"]["time_s"] = time.perf_counter() - t
    for mode in ("first", "thesis"):
        t = time.perf_counter()
        d42 = _try(lambda: plf_hinf_tracking(m, AR_482, Q, Dr=DR_482, rho2=0.05, gain_limits=gl, mode=mode))
        out[f"table_4_2_{mode}"] = d42 if isinstance(d42, dict) else _table(d42, mode, t, 272.6, {
            "K_plf_ours": gain_of(d42)[:, 0, :], "K_plf_seed": K42_PLF,
            "K_fixed_ours": np.concatenate([d42.extras["fixed_lf_gains"]["K1"],
                                            d42.extras["fixed_lf_gains"]["K2"]], axis=2)[:, 0, :],
            "K_fixed_seed": K42_FLF,
            "step": check_integrator_step(m, d42.gains, 1e-3, law="tracking_e", raise_error=False)})
    out["table_4_2_printed_gains_min_rho2_thm_4_7"] = {
        "plf_column": _try(lambda: plf_analysis(sysd, np.array(K42_PLF)[:, None, :]).gamma2),
        "fixed_column": _try(lambda: plf_analysis(sysd, np.array(K42_FLF)[:, None, :]).gamma2)}
    for name, K in (("printed_plf", K42_PLF), ("printed_fixed", K42_FLF)):
        K = np.array(K)[:, None, :]
        out[f"step_{name}"] = check_integrator_step(m, {"K1": K[:, :, :2], "K2": K[:, :, 2:]}, 1e-3,
                                                    law="tracking_e", raise_error=False)
    return out


def scenario_part(t_final: float = 15.0):
    """Figs. 4.6-4.9 on MuJoCo (cartpole/thesis_4.5.2, x0 = [pi/3, 0], 15 s) with our PLF design at
    rho^2 = 0.05: Algorithm 4.2's final iteration as printed (Step 3 on the factor-0.05 box, Step 4
    on the full box) and, beside it, the full-box Step-3 gains; int e'Qe against the bound
    rho^2 int |w~|^2 + max_nu x~0' P(nu) x~0, the late error and the peak input."""
    import itertools

    from tsfuzzy import envs
    from tsfuzzy.controllers.lmi import hinf_tracking
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_system, shrunk_model
    from tsfuzzy.models.library import get_model
    m = get_model("pendulum_2rule")
    Q = 100 * np.eye(2)
    sysd = plf_system(m, "tracking", Q=Q, Ar=AR_482, Dr=DR_482)
    out = {}
    for factor in (0.05, 1.0):
        f = hinf_tracking(shrunk_model(m, factor), AR_482, Q, Dr=DR_482, rho2=0.05, robust=True,
                          gain_limits=(0.001, 10.0))
        K = np.concatenate([f.gains["K1"], f.gains["K2"]], axis=2)
        an = plf_analysis(sysd, K, gamma2=0.05)
        env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", control_dt=1e-3, t_final=t_final)
        obs, _ = env.reset(seed=0)
        sl = env.unwrapped.obs_slices
        xt0 = np.concatenate([obs[sl["x"]] - obs[sl["x_r"]], obs[sl["x_r"]]])
        Je = Jw = umax = 0.0
        es = []
        while True:
            x, xr = obs[sl["x"]], obs[sl["x_r"]]
            Kmu = np.einsum("i,imn->mn", m.memberships(x), K)
            u = Kmu[:, :2] @ (x - xr) + Kmu[:, 2:] @ xr
            obs, _, term, trunc, info = env.step(u)
            e = info["e"]
            es.append(e)
            umax = max(umax, float(np.abs(u).max()))
            Je += float(e @ Q @ e) * 1e-3
            Jw += (float(np.sum(np.square(info["w"]))) + (5.0 * np.sin(info["t"])) ** 2) * 1e-3
            if term or trunc:
                break
        es = np.array(es)
        V0 = max(xt0 @ (an.P0 + np.tensordot(v, an.Pl, axes=1)) @ xt0 for v in itertools.product([-1.0, 1.0], repeat=3))
        out[f"factor_{factor}"] = {"K": K[:, 0, :], "t_end": info["t"], "terminated": bool(term),
                                   "termination": info.get("termination"), "int_eQe": Je, "bound": 0.05 * Jw + V0,
                                   "late_abs_e_max_after_3s": np.abs(es[3000:]).max(axis=0) if len(es) > 3000 else None,
                                   "u_max": umax}
    return out


def map_part(outdir: Path, grid: tuple[int, int], workers: int, mode: str = "thesis"):
    """Fig. 4.1 (a) PLF (Thm 4.3 + Alg. 4.1) and (b) constant LF (Thm 4.1) over (a_d1, a_d2);
    with the region counts and the points feasible for one and not the other."""
    from tsfuzzy.controllers.lmi.feasibility_map import design_check, feasibility_map, plot_feasibility_map
    g = {"ad1": np.linspace(1, 3, grid[0]), "ad2": np.linspace(1, 2, grid[1])}
    res, fms = {}, {}
    for key, method, title, kw in (("plf", "plf-stabilize", "Thm 4.3 + Alg. 4.1 (PLF)",
                                    {"mode": mode, "n_samples": 50}),
                                   ("fixed", "robust", "Thm 4.1 (constant LF)", {})):
        fm = feasibility_map(design_check("lee4_4rule", method, **kw), g, workers=workers)
        plot_feasibility_map(fm, outdir / f"fig4_1_{key}.png", title=f"(4.30): {title}")
        res[key] = fm.to_dict()
        fms[key] = fm
        print(f"Fig. 4.1 {key}: {int(fm.feasible.sum())}/{fm.feasible.size} feasible, {fm.wall_time:.1f} s", flush=True)
    p, f = fms["plf"].feasible, fms["fixed"].feasible
    res["summary"] = {"grid": list(grid), "n_points": int(p.size), "plf_feasible": int(p.sum()),
                      "fixed_feasible": int(f.sum()), "both": int((p & f).sum()),
                      "plf_only": int((p & ~f).sum()), "fixed_only": int((f & ~p).sum()),
                      "fixed_only_points": [[float(fms["plf"].axes[0][i]), float(fms["plf"].axes[1][j])]
                                            for i, j in zip(*np.nonzero(f & ~p))],
                      "plf_wall_time_s": fms["plf"].wall_time, "fixed_wall_time_s": fms["fixed"].wall_time,
                      "workers": workers, "plf_mode": mode}
    return res


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/thesis_ch4")
    p.add_argument("--skip-map", action="store_true")
    p.add_argument("--map-grid", default="5x3", help="points on a_d1 x a_d2 (thesis Fig. 4.1: 11x11)")
    p.add_argument("--full-map", action="store_true", help="Fig. 4.1 at the thesis's 11 x 11 grid")
    p.add_argument("--parts", default="pendulum,lee4,scenario,map",
                   help="comma-separated subset of pendulum,lee4,scenario,map,figs_4_2_5,figs_4_6_8")
    p.add_argument("--t-final", type=float, default=15.0, help="horizon of the figs_* parts, s (thesis: 15)")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--map-mode", choices=("thesis", "first"), default="thesis",
                   help="Algorithm 4.1 as printed (stop at the first Step-4 failure) or try every factor")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {}

    def save():   # after every part, so that a long run leaves what it has
        (out / "results.json").write_text(json.dumps(_j(res), indent=1, default=str))

    parts = {x.strip() for x in a.parts.split(",") if x.strip()}
    known = {"pendulum", "lee4", "map", "scenario", "figs_4_2_5", "figs_4_6_8"}
    bad = parts - known
    if bad:
        raise ValueError(f"unknown --parts {sorted(bad)}; choose from {', '.join(sorted(known))}")
    if not a.t_final > 0:
        raise ValueError(f"--t-final must be positive, got {a.t_final!r}")
    if "pendulum" in parts:
        res["pendulum"] = pendulum_part()
        save()
    if "lee4" in parts:
        res["lee4"] = lee4_part()
        save()
    if "scenario" in parts:
        res["scenario_fig_4_9"] = scenario_part()
        save()
    if "figs_4_2_5" in parts:
        res["figs_4_2_5"] = figs_4_2_5_part(out, a.t_final)
        save()
    if "figs_4_6_8" in parts:
        res["figs_4_6_8"] = figs_4_6_8_part(out, a.t_final)
        save()
    if "map" in parts and not a.skip_map:
        nx, ny = (11, 11) if a.full_map else (int(v) for v in a.map_grid.lower().split("x"))
        res["fig_4_1"] = map_part(out, (nx, ny), a.workers, a.map_mode)
        save()
    print(f"wrote {out / 'results.json'}")
