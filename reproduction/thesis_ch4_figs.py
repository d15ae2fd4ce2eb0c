"""Thesis Ch. 4, Figs. 4.2-4.8: the closed loops of our Algorithm 4.2 designs and of the printed
gains (models.printed.thesis_4) on the ODE env of example (4.30) (Figs. 4.2-4.5) and on the MuJoCo
pendulum (4.81) (Figs. 4.6-4.8); ``scripts/thesis_ch4.py --parts figs_4_2_5,figs_4_6_8`` runs them
(:mod:`tsfuzzy.reproduction.thesis_ch4` documents the measured numbers)."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from tsfuzzy.models.printed.thesis_4 import AR_482, DR_482, K41_FLF, K41_PLF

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
