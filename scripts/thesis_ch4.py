#!/usr/bin/env python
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
        o = {"fixed_min_gamma2": {"seed": 0.087, "ours": fixed.bound["value"], "time_s": time.perf_counter() - t}}
        t = time.perf_counter()
        b = _try(lambda: plf_analysis(sysd, fixed.gains["K"]).gamma2)
        o["plf_min_gamma2_reading_B"] = {"seed": 0.076, "ours": b, "time_s": time.perf_counter() - t}
        t = time.perf_counter()
        o["plf_min_gamma2_reading_A"] = {"seed": 0.076, "time_s": None, **_try(lambda: _reading_a(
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
    out["fixed_min_rho2"] = {"seed": 0.0326, "ours": fixed.bound["value"], "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    out["plf_min_rho2_reading_B"] = {"seed": 0.01, "ours": _try(lambda: plf_analysis(sysd, gain_of(fixed)).gamma2),
                                     "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    out["plf_min_rho2_reading_A"] = {"seed": 0.01, **_try(lambda: _reading_a(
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


# --------------------------------------------------------------------------- Figs. 4.2-4.5
#: the physics steps tried, largest first; the first that the design's fastest mode allows is used
STEPS = (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)
LEE4_CLIP = ([-0.8, -1e9, -0.6, -1e9], [0.8, 1e9, 0.6, 1e9])   # premises held at their edges outside


def lee4_step(K, integrator: str = "rk4") -> dict:
    """The largest of :data:`STEPS` that resolves the regulation loops A_i + B_i K_j of (4.30)
    (``controllers.stepsize``, the rule the testbed's ``resolve_step`` applies; RK4 plant)."""
    from tsfuzzy.controllers.stepsize import check_integrator_step
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    rep = check_integrator_step(m, {"K": np.asarray(K, float)}, STEPS[0], integrator=integrator, raise_error=False)
    h = next((s for s in STEPS if s <= rep["required_step"]), None)
    if h is None:
        raise ValueError(f"no step of {STEPS} resolves |lambda| = {rep['lambda_max']:.4g} 1/s; "
                         f"need <= {rep['required_step']:.3g} s")
    return {"physics_dt": h, "required_step": rep["required_step"], "lambda_max": rep["lambda_max"]}


def lee4_run(K, *, scenario: str, t_final: float, physics_dt: float | None = None, keep_every: int = 0) -> dict:
    """Example (4.30) on the ODE env ``TSFuzzy/Lee4-v0`` (``scenario``: thesis_4.5.1 = x(0) = 0 with
    the square waves, thesis_4.5.1_x0 = x(0) = [0.8, 0.1, -0.1, -0.5], thesis_4.5.1_x0_w = both) under
    the PDC law u = sum_i mu_i K_i x (K (4, 1, 4)), control period = physics step (RK4; the step
    from :func:`lee4_step` unless given).  Returns int_0^T z'z dt with z = y = C x = 0.1 x2 + 0.1 x4
    (Q = 1; trapezoid on the physics-step samples), int_0^T w'w dt (the applied w of each step),
    their ratio, x(0), the peak |u|, |x| and the episode's end; with ``keep_every`` the series."""
    from tsfuzzy import envs
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    K = np.asarray(K, float)
    h = physics_dt if physics_dt is not None else lee4_step(K)["physics_dt"]
    env = envs.make_env("TSFuzzy/Lee4-v0", scenario=scenario, physics_dt=h, control_dt=h, t_final=t_final)
    obs, _ = env.reset(seed=0)
    x = obs[:4].copy()
    C = m.C[0, 0]
    ts, xs, us, ws = [0.0], [x.copy()], [], []
    term = trunc = False
    info = {}
    while not (term or trunc):
        u = float(m.memberships(np.clip(x, *LEE4_CLIP)) @ K[:, 0, :] @ x)
        obs, _, term, trunc, info = env.step(np.array([u]))
        x = obs[:4].copy()
        ts.append(info["t"])
        xs.append(x)
        us.append(u)
        ws.append(np.asarray(info["w"], float).reshape(-1) if info.get("w") is not None else np.zeros(2))
    env.close()
    t, X, U, W = np.array(ts), np.array(xs), np.array(us), np.array(ws)
    y2 = (X @ C) ** 2
    Jz = float(np.sum(0.5 * (y2[1:] + y2[:-1]) * np.diff(t)))
    Jw = float(np.sum(W ** 2) * h)
    out = {"scenario": scenario, "physics_dt": h, "t_end": float(t[-1]), "completed": bool(trunc and not term),
           "termination": info.get("termination"), "x0": X[0], "int_zz": Jz, "int_ww": Jw,
           "ratio": Jz / Jw if Jw > 0 else None, "max_abs_u": float(np.abs(U).max()),
           "max_abs_x": np.abs(X).max(axis=0), "x_final": X[-1],
           "left_domain": bool((np.abs(X[:, 0]) > 0.8).any() or (np.abs(X[:, 2]) > 0.6).any())}
    if keep_every:
        k = slice(None, None, keep_every)
        out["series"] = {"t": t[1:][k], "x": X[1:][k], "u": U[k]}
    return out


def lee4_V0(P0, Pl, x0, t0: float = 0.0) -> float:
    """V(0) = x0' P(theta(0)) x0 with theta = (d1, d2)(t0) of Sec. 4.5.1 (models.plants.lee4)."""
    from tsfuzzy.models.plants.lee4 import uncertainties
    th = np.array(uncertainties(t0))
    x0 = np.asarray(x0, float)
    return float(x0 @ (np.asarray(P0) + np.tensordot(th, np.asarray(Pl), axes=1)) @ x0)


def lee4_designs(levels=(0.1, 0.5)) -> dict:
    """Our Algorithm 4.2 designs (Thm 4.4 -> Thm 4.5, a1 = 0.001, a2 = 100, first passing factor) at
    the levels, and the printed Table 4.1 gains with the PLF certificate (Thm 4.5) each carries:
    the printed fixed-LF gains at 0.1, the printed PLF gains at their own minimum level.  Values:
    {"K", "gamma2", "P0", "Pl", "source", ...}."""
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_hinf, plf_system
    from tsfuzzy.models.library import get_model
    m = get_model("lee4_4rule")
    sysd = plf_system(m, "hinf", Q=1.0)
    out = {}
    for g in levels:
        t = time.perf_counter()
        d = plf_hinf(m, 1.0, gamma2=g, gain_limits=(0.001, 100.0), n_samples=100)
        out[f"ours_{g:g}"] = {"K": d.gains["K"], "gamma2": g, "P0": d.lyapunov["P0"], "Pl": d.lyapunov["Pl"],
                              "source": "Algorithm 4.2 (ours)", "factor": d.extras["ilmi"][-1]["factor"],
                              "time_s": time.perf_counter() - t, "verified": bool(d.verified)}
    for name, K, g in (("printed_plf", K41_PLF, None), ("printed_flf", K41_FLF, 0.1)):
        K = np.array(K, float)[:, None, :]
        if g is None:      # the printed PLF gains cannot reach 0.1: their own minimum, rounded up
            g = float(np.ceil(plf_analysis(sysd, K).gamma2 * 1e3) / 1e3)
        an = plf_analysis(sysd, K, gamma2=g)
        out[name] = {"K": K, "gamma2": g, "P0": an.P0, "Pl": an.Pl, "source": "Table 4.1 (printed)",
                     "verified": bool(an.report.passed)}
    return out


def lee4_refusal(level: float = 0.08) -> dict:
    """Algorithm 4.2 at a level below our minimum (0.0853-0.0866): the ILMIFailed history."""
    from tsfuzzy.controllers.lmi.parametric import plf_hinf
    from tsfuzzy.controllers.lmi.parametric.ilmi import ILMIFailed
    from tsfuzzy.models.library import get_model
    try:
        d = plf_hinf(get_model("lee4_4rule"), 1.0, gamma2=level, gain_limits=(0.001, 100.0), n_samples=100)
    except ILMIFailed as exc:
        return {"level": level, "refused": True, "message": str(exc),
                "history": [{k: h[k] for k in ("factor", "fixed_status", "plf_status")} for h in exc.history]}
    return {"level": level, "refused": False, "history": d.extras["ilmi"]}


def figs_4_2_5_part(outdir: Path, t_final: float = 15.0) -> dict:
    """Figs. 4.2-4.5 on the ODE env: x(0) = 0 with the square waves (Figs. 4.2/4.3; thesis: PLF at
    gamma^2 = 0.08, 0.1, 0.5) and x(0) = [0.8, 0.1, -0.1, -0.5] (Figs. 4.4/4.5; PLF vs fixed LF at
    0.1) without and with the square waves, for our designs at 0.1 and 0.5 and the printed gains.
    Per run the certificate's claim: int z'z <= gamma^2 int w'w + V(0) (V(0) = 0 for x(0) = 0),
    which holds as a consequence only while x stays in the model's domain (|x1| <= 0.8, |x3| <= 0.6)."""
    res = {"refusal_0.08": lee4_refusal(0.08)}
    des = lee4_designs()
    series = {}
    for name, d in des.items():
        st = lee4_step(d["K"])
        r = {"gamma2": d["gamma2"], "source": d["source"], "verified": d["verified"], "step": st,
             "max_abs_K": float(np.abs(d["K"]).max())}
        for sc in ("thesis_4.5.1", "thesis_4.5.1_x0", "thesis_4.5.1_x0_w"):
            t0 = time.perf_counter()
            run = lee4_run(d["K"], scenario=sc, t_final=t_final, physics_dt=st["physics_dt"],
                           keep_every=max(1, int(round(0.01 / st["physics_dt"]))))
            V0 = lee4_V0(d["P0"], d["Pl"], run["x0"])
            run["V0"] = V0
            run["bound"] = d["gamma2"] * run["int_ww"] + V0
            run["holds"] = bool(run["int_zz"] <= run["bound"])
            run["wall_s"] = time.perf_counter() - t0
            series[name, sc] = run.pop("series")
            r[sc] = run
            print(f"Figs. 4.2-4.5 {name} {sc}: int z'z {run['int_zz']:.4g} <= {run['bound']:.4g} "
                  f"(gamma^2 {d['gamma2']:g}, V0 {V0:.4g}, ratio {run['ratio']}) holds={run['holds']} "
                  f"|u|max {run['max_abs_u']:.4g} step {st['physics_dt']:g} left_domain={run['left_domain']}",
                  flush=True)
        res[name] = r
    try:
        _plot_lee4(series, outdir)
    except Exception as exc:   # plotting is optional
        res["plot_error"] = str(exc)
    return res


def _plot_lee4(series, outdir: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for sc, names, tag in (("thesis_4.5.1", ("ours_0.1", "ours_0.5", "printed_plf"), "fig4_2_3"),
                           ("thesis_4.5.1_x0", ("ours_0.1", "printed_plf", "printed_flf"), "fig4_4_5")):
        fig, ax = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
        for name in names:
            s = series.get((name, sc))
            if s is None:
                continue
            for k in range(4):
                ax[k].plot(s["t"], s["x"][:, k], label=name)
            ax[4].plot(s["t"], s["u"], label=name)
        for k in range(4):
            ax[k].set_ylabel(f"x{k + 1}")
        ax[4].set_ylabel("u")
        ax[4].set_xlabel("t [s]")
        ax[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(outdir / f"{tag}.png", dpi=100)
        plt.close(fig)


# --------------------------------------------------------------------------- Figs. 4.6-4.8
def pendulum_plf_gains(rho2: float, factor: float = 0.05) -> dict:
    """Algorithm 4.2's iteration at ``factor`` for the pendulum at level rho2: Step 3 (Thm 4.6 on the
    box shrunk to ``factor``, a1 = 0.001, a2 = 10) and Step 4 (Thm 4.7 on the full box at rho2).
    Factor 0.05 is the final iteration of the algorithm as printed (``ilmi(mode="thesis")`` passes
    every factor at rho^2 = 0.05 and 0.1) and the only passing one at 0.011.  Raises the LMI layer's
    InfeasibleDesign when either step fails."""
    from tsfuzzy.controllers.lmi import hinf_tracking
    from tsfuzzy.controllers.lmi.parametric import plf_analysis, plf_system, shrunk_model
    from tsfuzzy.models.library import get_model
    m = get_model("pendulum_2rule")
    Q = 100 * np.eye(2)
    f = hinf_tracking(shrunk_model(m, factor), AR_482, Q, Dr=DR_482, rho2=rho2, robust=True, gain_limits=(0.001, 10.0))
    K = np.concatenate([f.gains["K1"], f.gains["K2"]], axis=2)
    an = plf_analysis(plf_system(m, "tracking", Q=Q, Ar=AR_482, Dr=DR_482), K, gamma2=rho2)
    return {"K": K, "P0": an.P0, "Pl": an.Pl, "rho2": rho2, "factor": factor, "verified": bool(an.report.passed)}


def pendulum_run(K, P0, Pl, rho2: float, *, t_final: float, transient: float = 3.0, keep_every: int = 0) -> dict:
    """cartpole/thesis_4.5.2 on MuJoCo (pendulum (4.81), w of Sec. 4.5.2, reference (4.82), x(0) =
    [pi/3, 0], x_r(0) = 0) under u = sum mu_i (K1_i e + K2_i x_r) at 1 ms (control period = physics
    step; the step rule asks for <= 0.4-1.2 ms: ``controllers.stepsize``, semi-implicit Euler).
    The certificate (4.76) integrated: int e'Qe dt <= rho^2 int (w^2 + r^2) dt + V(0), V(0) <=
    max over the theta vertices of x~0' P(nu) x~0, x~ = (e, x_r) (valid while x stays in the domain,
    which the scenario enforces by ending the episode)."""
    import itertools

    from tsfuzzy import envs
    from tsfuzzy.controllers.stepsize import check_integrator_step
    from tsfuzzy.models.library import get_model
    m = get_model("pendulum_2rule")
    K = np.asarray(K, float)
    step = check_integrator_step(m, {"K1": K[:, :, :2], "K2": K[:, :, 2:]}, 1e-3, law="tracking_e", raise_error=False)
    h = next(s for s in STEPS if s <= step["required_step"])
    Q = 100 * np.eye(2)
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario="thesis_4.5.2", physics_dt=h, control_dt=h, t_final=t_final)
    obs, _ = env.reset(seed=0)
    sl = env.unwrapped.obs_slices
    xt0 = np.concatenate([obs[sl["x"]] - obs[sl["x_r"]], obs[sl["x_r"]]])
    Je = Jw = umax = 0.0
    ts, es, us, xs, xrs = [], [], [], [], []
    term = trunc = False
    info = {}
    while not (term or trunc):
        x, xr = obs[sl["x"]], obs[sl["x_r"]]
        Kmu = np.einsum("i,imn->mn", m.memberships(x), K)
        u = Kmu[:, :2] @ (x - xr) + Kmu[:, 2:] @ xr
        obs, _, term, trunc, info = env.step(u)
        e = np.asarray(info["e"], float)
        ts.append(info["t"])
        es.append(e)
        us.append(float(u[0]))
        xs.append(np.asarray(info["x"], float))
        xrs.append(np.asarray(info["x_r"], float))
        umax = max(umax, float(np.abs(u).max()))
        Je += float(e @ Q @ e) * h
        Jw += (float(np.sum(np.square(info["w"]))) + (5.0 * np.sin(info["t"])) ** 2) * h
    env.close()
    t, E = np.array(ts), np.array(es)
    V0 = max(float(xt0 @ (P0 + np.tensordot(v, Pl, axes=1)) @ xt0)
             for v in itertools.product([-1.0, 1.0], repeat=Pl.shape[0]))
    late = t >= transient
    out = {"physics_dt": h, "required_step": step["required_step"], "t_end": float(t[-1]),
           "completed": bool(trunc and not term), "termination": info.get("termination"), "int_eQe": Je,
           "int_w2_r2": Jw, "V0": V0, "bound": rho2 * Jw + V0, "holds": bool(Je <= rho2 * Jw + V0),
           "max_abs_e_after_transient": np.abs(E[late]).max(axis=0) if late.any() else None,
           "transient_s": transient, "max_abs_u": umax}
    if keep_every:
        k = slice(None, None, keep_every)
        out["series"] = {"t": t[k], "x": np.array(xs)[k], "x_r": np.array(xrs)[k], "e": E[k], "u": np.array(us)[k]}
    return out


def figs_4_6_8_part(outdir: Path, t_final: float = 15.0) -> dict:
    """Figs. 4.6-4.8 (rho^2 = 0.01, 0.05, 0.1) on MuJoCo with our PLF designs (module docstring, 7)."""
    from tsfuzzy.controllers.lmi.parametric import plf_hinf_tracking
    from tsfuzzy.controllers.lmi.parametric.ilmi import ILMIFailed
    from tsfuzzy.models.library import get_model
    res = {}
    try:
        plf_hinf_tracking(get_model("pendulum_2rule"), AR_482, 100 * np.eye(2), Dr=DR_482, rho2=0.01,
                          gain_limits=(0.001, 10.0), n_samples=50)
        res["rho2_0.01"] = {"refused": False}
    except ILMIFailed as exc:
        res["rho2_0.01"] = {"refused": True, "message": str(exc)[:400],
                            "history": [{k: h[k] for k in ("factor", "fixed_status", "plf_status")}
                                        for h in exc.history]}
    series = {}
    for r2, factor in ((0.011, 0.05), (0.05, 0.05), (0.1, 0.05), (0.1, 1.0)):
        g = pendulum_plf_gains(r2, factor)
        t0 = time.perf_counter()
        run = pendulum_run(g["K"], g["P0"], g["Pl"], r2, t_final=t_final, keep_every=10)
        series[r2, factor] = run.pop("series")
        run.update({"K": g["K"][:, 0, :], "factor": factor, "verified": g["verified"],
                    "wall_s": time.perf_counter() - t0})
        res[f"rho2_{r2:g}_factor_{factor:g}"] = run
        print(f"Figs. 4.6-4.8 rho^2 {r2:g} (factor {factor:g}): t_end {run['t_end']:.3f} "
              f"{run['termination'] or ''} int e'Qe {run['int_eQe']:.4g} <= {run['bound']:.4g}: {run['holds']}; "
              f"late |e| {run['max_abs_e_after_transient']}; |u|max {run['max_abs_u']:.3g}", flush=True)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(5, 1, figsize=(7, 11), sharex=True)
        for (r2, factor), s in series.items():
            if factor != 0.05:
                continue
            lab = f"rho^2 = {r2:g}"
            for k in range(2):
                ax[k].plot(s["t"], s["x"][:, k], label=lab)
                ax[2 + k].plot(s["t"], s["e"][:, k], label=lab)
            ax[4].plot(s["t"], s["u"], label=lab)
        s = series[0.05, 0.05]
        for k in range(2):
            ax[k].plot(s["t"], s["x_r"][:, k], "k-", lw=0.8, label="x_r")
        for k, lab in enumerate(["x1 [rad]", "x2 [rad/s]", "e1", "e2", "u [kN]"]):
            ax[k].set_ylabel(lab)
        ax[4].set_xlabel("t [s]")
        ax[0].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(outdir / "fig4_6_8.png", dpi=100)
        plt.close(fig)
    except Exception as exc:   # plotting is optional
        res["plot_error"] = str(exc)
    return res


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


if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
