"""Seed 002 reproduction: fuzzy-observer H-infinity tracking of the Hodgkin-Huxley nerve fibre.

    python scripts/seed002_nerve.py [--out runs/seed002] [--grid 10] [--env-grid 10] [--iterations 3]
                                    [--model printed|secant] [--bound-only]
                                    [--theorem5 VARSIGMA ...] [--theorem5-grid N]

1. The fuzzy model of Sec. V: A_1 = f(-5)/(-5) (seed -0.8089), A_2 (seed -2.6473; the secant at
   30 mV is -11.90), the approximation bound sigma of Theorem 1 for both readings (seed 1.67e-2).
2. The observer-based H-infinity design (eq. (22)-(31), ``controllers.lmi.observer.
   observer_hinf_tracking``) on the grid dx = 1/9 (N = 10), with the printed A_i and sigma by
   default (``--model secant``: the secant model and its own sigma): rho beside the seed's
   rho_0 = 0.0440, and Theorem 3's matrix (27) checked in numpy at 200 random node-wise memberships
   and at the uniform vertices.
3. ``TSFuzzy/NerveHH-v0`` (scenario seed002: d = n = sin t, y(x, 0) = 0, reference (40), 30 ms)
   under the observer-based controller: the measured attenuation
   sqrt(int ||R ybar||^2 / int ||v||^2) (seed: 0.01712 vs rho_0 = 0.0440), Fig. 3 (reference,
   system, tracking error, estimation error) as ``fig3.png``, ``metrics.json``, ``design.json``.
0. (first, and alone with ``--bound-only``) the gain-independent lower bound on rho of (27) -- hence on
   rho_0 of (36)-(37) -- of ``controllers.lmi.spatial_tracking.tracking_lower_bound`` for the printed
   and the secant model, R_1 = R_2 = 1, the weights dx (eq. (23)) and sqrt(dx), and the influence
   functions read as unit-density patches (``models.plants.nerve_hh``) or as unit-mass deltas
   (1/dx in the cell holding the point); the seed's simulated ratio 0.01712 beside rho_0^2.
   With ``--theorem5``: Theorem 5's LMI (36)-(37) (``spatial_tracking.theorem5_lmi``, Appendix B's
   printed relaxation) on the printed model for each varsigma given, rho and (27) checked in numpy
   at 100 random node-wise memberships (the identity form of Lemma 3 is infeasible for M >= 2).
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from tsfuzzy.models.printed.seed002 import PRINTED
from tsfuzzy.models.ts_model import dumps_json

SEED = PRINTED         # A1, A2, sigma, rho0, ratio as printed (models.printed.seed002)


def _delta_reading(sm):
    """The same model with the influence functions as unit-mass deltas: gain / |cell| at the node
    whose cell holds the point (g(x) = delta(x - p) of Sec. V integrated over the cells)."""
    import copy

    from tsfuzzy.models.plants.nerve_hh import NerveHHParams
    p = NerveHHParams(n_grid=sm.N)
    lo = np.maximum(sm.x - sm.dx / 2, 0.0)
    hi = np.minimum(sm.x + sm.dx / 2, 1.0)

    def delta(points, gain=1.0):
        B = np.zeros((sm.N, len(points)))
        for i, q in enumerate(points):
            k = int(np.flatnonzero((lo <= q) & (q < hi) | ((q == 1.0) & (hi == 1.0)))[0])
            B[k, i] = gain / (hi[k] - lo[k])
        return B
    out = copy.copy(sm)
    out.B = delta(p.actuators) / p.c_m
    out.Bd = delta(p.disturbance) / p.c_m
    out.B_R = delta((0.3, 0.7), 200.0)
    return out


def theorem5_report(grid: int, varsigmas) -> tuple[list[str], list]:
    """Theorem 5 (36)-(37) on the printed model for each varsigma, checked against (27)."""
    from tsfuzzy.controllers.lmi.core import LMIError
    from tsfuzzy.controllers.lmi.observer import tracking_condition
    from tsfuzzy.controllers.lmi.spatial_tracking import theorem5_lmi
    from tsfuzzy.models.plants.nerve_hh import NerveHHParams, spatial_model
    sm = spatial_model(NerveHHParams(n_grid=grid), A_local=[SEED["A1"], SEED["A2"]])
    sm.sigma = SEED["sigma"]
    lines, res = [f"Theorem 5, LMI (36) with Appendix B's printed Xi, printed model, N = {grid}, weight dx R_1, "
                  f"R_1 = R_2 = 1:"], []
    rng = np.random.default_rng(0)
    w = float(np.sqrt(sm.dx))
    for vs in varsigmas:
        t0 = time.perf_counter()
        try:
            d = theorem5_lmi(sm, varsigma=vs, lemma3="printed")
        except LMIError as e:
            lines.append(f"  varsigma = {vs:g}: no certificate ({type(e).__name__}: {str(e)[:160]}) "
                         f"[{time.perf_counter() - t0:.1f} s]")
            res.append({"varsigma": vs, "error": str(e)})
            continue
        dt = time.perf_counter() - t0
        worst = max(tracking_condition(sm, d["P"], d["K"], d["G"], d["xi"], d["rho2"],
                                       np.c_[mu, 1 - mu], np.c_[mh, 1 - mh], R1=w, R2=w)
                    for mu, mh in (rng.uniform(size=(2, sm.N)) for _ in range(100)))
        lines.append(f"  varsigma = {vs:g}: rho = {d['rho']:.4f} (seed rho_0 = {SEED['rho0']}), xi = {d['xi']:.4g}, "
                     f"xi_2 = {d['xi2']:.4g}; (27) at 100 random memberships: max eig {worst:.3e}; {dt:.1f} s")
        res.append({"varsigma": vs, "rho": d["rho"], "xi": d["xi"], "xi2": d["xi2"], "max_eig_27": worst,
                    "seconds": dt})
    return lines, res


def bound_report(grid: int) -> tuple[list[str], dict]:
    """Step 0 of the module docstring."""
    from tsfuzzy.controllers.lmi.spatial_tracking import tracking_lower_bound
    from tsfuzzy.models.plants.nerve_hh import NerveHHParams, spatial_model
    p = NerveHHParams(n_grid=grid)
    printed = spatial_model(p, A_local=[SEED["A1"], SEED["A2"]])
    printed.sigma = SEED["sigma"]
    models = {"printed": printed, "secant": spatial_model(p)}
    lines = [f"lower bound on rho of (27) for every K_i, G_i (so on rho_0 of (37)); N = {grid}, dx = {printed.dx:.4f}, "
             f"R_1 = R_2 = 1 (seed rho_0 = {SEED['rho0']}):"]
    res = {}
    for name, sm in models.items():
        for infl, m in (("patch", sm), ("delta", _delta_reading(sm))):
            for w in ("dx", "sqrt_dx"):
                b = tracking_lower_bound(m, weight=w)
                res[f"{name}/{infl}/{w}"] = b
                lines.append(f"  {name:7s} model, {infl} influences, weight {w:7s}: rho > {b['bound']:.4f} "
                             f"(reference channel at mu = {b['reference']['membership']}, w = "
                             f"{b['reference']['omega']:.3g} rad/ms; estimation channel "
                             f"{b['estimation']['value']:.4g}); "
                             f"rho_0 = {SEED['rho0']} needs R_1 <= {SEED['rho0'] / b['reference']['value']:.3g}")
    lines.append(f"seed's simulated ratio {SEED['ratio']} vs rho_0^2 = {SEED['rho0'] ** 2:.6f}: "
                 f"{SEED['ratio'] / SEED['rho0'] ** 2:.2f}x above the certified bound (24); it implies rho >= "
                 f"{np.sqrt(SEED['ratio']):.4f} unless int ||O(dx^2)||^2 >= "
                 f"{SEED['ratio'] / SEED['rho0'] ** 2 - 1:.2f} int ||v||^2")
    return lines, res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/seed002")
    ap.add_argument("--grid", type=int, default=10, help="design grid nodes N (seed: 10, dx = 0.1111)")
    ap.add_argument("--env-grid", type=int, default=10, help="simulation grid nodes")
    ap.add_argument("--iterations", type=int, default=3, help="alternations of the design (each ~2 LMIs)")
    ap.add_argument("--model", choices=("printed", "secant"), default="printed")
    ap.add_argument("--k0", type=float, default=20.0, help="initial collocated gains K = -k0 B', G = -k0 C'")
    ap.add_argument("--gain-bound", type=float, default=200.0,
                    help="bound on ||K_i||, ||G_i|| (keeps the loop implementable at the control period)")
    ap.add_argument("--control-dt", type=float, default=0.005, help="control period [ms]")
    ap.add_argument("--u-max", type=float, default=1e7, help="actuator bound [uA/cm^2] (the seed gives none)")
    ap.add_argument("--bound-only", action="store_true", help="only step 0 (the lower bound on rho; seconds)")
    ap.add_argument("--theorem5", type=float, nargs="*", default=None, metavar="VARSIGMA",
                    help="also solve Theorem 5's LMI (36) for these varsigma (Lemma 5 scalar)")
    ap.add_argument("--theorem5-grid", type=int, default=None, help="grid for --theorem5 (default --grid)")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    b_lines, b_res = bound_report(args.grid)
    b_lines.append(f"(bound computed in {time.perf_counter() - t0:.2f} s)")
    print("\n".join(b_lines))
    (out / "lower_bound.txt").write_text("\n".join(b_lines) + "\n")
    (out / "lower_bound.json").write_text(dumps_json(b_res, indent=1, default=float))
    if args.theorem5:
        t5 = theorem5_report(args.theorem5_grid or args.grid, args.theorem5)
        b_lines += t5[0]
        b_res["theorem5"] = t5[1]
        print("\n".join(t5[0]))
        (out / "lower_bound.txt").write_text("\n".join(b_lines) + "\n")
        (out / "lower_bound.json").write_text(dumps_json(b_res, indent=1, default=float))
    if args.bound_only:
        return 0

    import gymnasium as gym

    from tsfuzzy import envs  # noqa: F401  (registers the ids)
    from tsfuzzy.controllers.lmi.observer import observer_hinf_tracking, tracking_condition
    from tsfuzzy.controllers.observer_policy import SpatialObserverPolicy
    from tsfuzzy.models.plants.nerve_hh import NerveHHParams, approximation_bound, secant_models, spatial_model

    p = NerveHHParams(n_grid=args.grid)
    sec = secant_models(p)
    rep = {"A1_secant": float(sec[0]), "A2_secant_30mV": float(sec[1]), "seed": SEED,
           "sigma_secant_model": approximation_bound(sec, p),
           "sigma_printed_model": approximation_bound([SEED["A1"], SEED["A2"]], p)}
    lines = [f"A1 = f(-5)/(-5) = {sec[0]:.5f}  (seed {SEED['A1']})",
             f"A2 = f(30)/30  = {sec[1]:.5f}  (seed {SEED['A2']}: not reproducible from the printed f)",
             f"sigma (Theorem 1, |y| >= 0.5): secant model {rep['sigma_secant_model']['sigma']:.4g}, printed A_i "
             f"{rep['sigma_printed_model']['sigma']:.4g} (seed {SEED['sigma']}); offset |f(0)| = "
             f"{rep['sigma_secant_model']['offset']:.3g}"]
    if args.model == "printed":
        sm = spatial_model(p, A_local=[SEED["A1"], SEED["A2"]])
        sm.sigma = SEED["sigma"]
    else:
        sm = spatial_model(p)
    t0 = time.perf_counter()
    des = observer_hinf_tracking(sm, iterations=args.iterations, k0=args.k0, gain_bound=args.gain_bound)
    t_design = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    worst = -np.inf
    for k in range(200):
        mu = rng.uniform(size=sm.N) if k % 4 else np.full(sm.N, float(k % 8 == 0))
        mh = rng.uniform(size=sm.N) if k % 4 else np.full(sm.N, float(k % 16 == 0))
        worst = max(worst, tracking_condition(sm, des["P"], des["K"], des["G"], des["xi"], des["rho2"],
                                              np.c_[mu, 1 - mu], np.c_[mh, 1 - mh]))
    lines.append(f"design ({args.model} model, N = {sm.N}, dx = {sm.dx:.4f}): rho = {des['rho']:.4f} "
                 f"(seed rho0 = {SEED['rho0']}), {len(des['history'])} LMIs in {t_design:.1f} s; history "
                 + ", ".join(f"{h['rho']:.4f}" for h in des["history"]))
    lines.append(f"Theorem 3 matrix (27) at 200 node-wise memberships: max eig = {worst:.3e} (< 0 required)")

    # ---- simulation on the env
    env = gym.make("TSFuzzy/NerveHH-v0", params={"n_grid": args.env_grid, "u_max": args.u_max},
                   control_dt=args.control_dt, render_mode="rgb_array").unwrapped
    pol = SpatialObserverPolicy(sm, des["K"], des["G"], dt=env.control_dt, x_env=env.x_nodes,
                                saturation=(env.action_space.low, env.action_space.high))
    obs, info = env.reset(seed=0)
    pol.reset()
    T, Y, YR, YH, U = [0.0], [info["x"]], [info["x_r"]], [pol.estimate.copy()], []
    while True:
        u = pol(obs)
        obs, _, term, trunc, info = env.step(u)
        T.append(info["t"])
        Y.append(info["x"])
        YR.append(info["x_r"])
        YH.append(pol.estimate_next.copy())
        U.append(info["u"])
        if term or trunc:
            break
    T, Y, YR, YH, U = map(np.asarray, (T, Y, YR, YH, U))
    from tsfuzzy.models.plants.nerve_hh import reference_input
    # performance ratio of eq. (24)/(25) on the design grid (Riemann sums, dx weights)
    Yd = np.array([np.interp(sm.x, env.x_nodes, y) for y in Y])
    YRd = np.array([np.interp(sm.x, env.x_nodes, y) for y in YR])
    num = np.sum(((YRd - Yd) ** 2 + (Yd - YH) ** 2).sum(axis=1) * sm.dx) * env.control_dt
    v = np.c_[reference_input(T), np.sin(T), np.sin(T)]
    den = np.sum((v ** 2).sum(axis=1)) * env.control_dt
    ratio = float(np.sqrt(num / den))
    lines.append(f"NerveHH-v0 ({args.env_grid} nodes, RK4 h = {env.physics_dt:.4g} ms, {len(T) - 1} control steps): "
                 f"sqrt(int ||R ybar||^2 / int ||v||^2) = {ratio:.4f} (certified rho {des['rho']:.4f}; seed ratio "
                 f"{SEED['ratio']} vs rho0 {SEED['rho0']}); terminated: {term}")
    lines.append(f"max |y_R| = {np.abs(YR).max():.2f} mV, max |y_R - y| = {np.abs(YRd - Yd).max():.3f} mV, "
                 f"max |e| after 5 ms = {np.abs((Yd - YH)[T >= 5]).max():.4f} mV, max |u| = {np.abs(U).max():.1f}")
    print("\n".join(lines))
    (out / "summary.txt").write_text("\n".join(lines) + "\n")
    (out / "metrics.json").write_text(dumps_json({
        "model": rep, "rho": des["rho"], "rho_history": des["history"], "xi": des["xi"], "design_time_s": t_design,
        "condition27_max_eig": worst, "ratio": ratio, "terminated": bool(term), "max_abs_u": float(np.abs(U).max()),
        "grid": sm.N, "env_grid": args.env_grid}, indent=1, default=float))
    (out / "design.json").write_text(dumps_json({"format": "tsfuzzy-spatial-design/1", "model": args.model,
                                                 "A_local": sm.A_local.tolist(), "sigma": sm.sigma, "grid": sm.N,
                                                 "K": des["K"].tolist(), "G": des["G"].tolist(),
                                                 "P": des["P"].tolist(), "rho": des["rho"], "xi": des["xi"]}))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 2, figsize=(11, 7))
        ext = [T[0], T[-1], env.x_nodes[0], env.x_nodes[-1]]
        for a, M, ttl in ((ax[0, 0], YR, "(a) reference y_R(x, t)"), (ax[0, 1], Y, "(b) H-H fibre y(x, t)"),
                          (ax[1, 0], YR - Y, "(c) tracking error y_R - y")):
            im = a.imshow(M.T, aspect="auto", origin="lower", extent=ext, cmap="viridis")
            a.set_title(ttl)
            a.set_xlabel("t [ms]")
            a.set_ylabel("x")
            fig.colorbar(im, ax=a, label="mV")
        ax[1, 1].plot(T, Yd - YH)
        ax[1, 1].set_title("(d) estimation error e(t) at the design nodes")
        ax[1, 1].set_xlabel("t [ms]")
        ax[1, 1].set_ylabel("mV")
        fig.tight_layout()
        fig.savefig(out / "fig3.png", dpi=80)
    except ImportError:
        print("matplotlib missing: no figure")
    frame = env.render()
    np.save(out / "render_frame.npy", frame)
    print(f"wrote {out}/summary.txt, metrics.json, design.json, fig3.png")
    return 0
