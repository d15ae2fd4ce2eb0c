"""Thesis Chapter 5 (fuzzy descriptor systems): the long reproductions.

    python scripts/thesis_ch5.py [--out runs/thesis_ch5] [--manipulator] [--scenario] [--solver auto|CLARABEL]
        [--t-final 20]

Writes results.json (and fig5_1.png, fig5_6_8.png):

1. Example (5.23)/(5.24): Thm 5.2 at Q = 0.1 I, rho^2 = 0.01 (our X, K) beside the printed X, K;
   the printed point checked against Thm 5.2 for phi = 4 and over a scan of phi; Fig. 5.1
   (x0 = [0.5, 0], x_r0 = 0, w = sin 5t, r = 2 sin(t/2), 50 s, RK4 at 2 ms) with both gain sets.
2. ``--manipulator`` (slow): Sec. 5.7.1 at rho^2 = 0.001, Q = 0.01 I, D_r on the velocity rows
   (r = [0, 7 sin t, 0, 7 cos t]), dA of Table 5.3 (dE of Table 5.4 makes E singular, see
   tests/seeds/test_thesis_ch5.py): the printed X0, X1, X2 with the printed PLF gains checked in
   numpy (``printed_plf_point``: S(nu), the dissipation inequality on the box without multipliers,
   the level it certifies, the multiconvexity conditions (5.79)); the printed PLF and fixed-LF gains
   in Thm 5.6 for given gains; our Algorithm 5.1 (Thm 5.6 -> Thm 5.8), with its time.
4. ``--figs-5-3-5``: Figs. 5.3-5.5 on two_link/thesis_5.7.1 (zero initial state, the rest as in 3.)
   for the printed PLF and fixed-LF gains (rho^2 = 0.001), our stored gains (0.001) and our Thm 5.6
   design at 0.01 (``figs_5_3_5``): int e'Qe / int (w'w + r'r) against rho^2, errors, inputs.
3. ``--scenario``: two_link/thesis_5.7.1_x0 on MuJoCo (Figs. 5.6-5.8; x0 = [0.5, 0, -0.5, 0],
   x_r0 = [-0.5, 0, 0.5, 0], masses 1 + 0.05 sin 2t / 1 + 0.05 cos 2t, torques w1/w2, (5.81)) for
   the printed PLF gains, our PLF gains (from ``--manipulator`` of the same run, or the file
   given by --ours) and the printed fixed-LF gains, each at the physics step its fastest
   closed-loop mode needs (``descriptor_fastest_mode`` with the semi-implicit Euler rule of
   controllers.stepsize), with the actuator limits of the scenario (25/15 N m) and lifted (the
   thesis's figures are unsaturated), velocity bounds of the episode's domain lifted (``DOMAIN_5_6``):
   tracking error after the transient, control effort.

Measured on the 2-core development machine (heavily shared; MuJoCo, semi-implicit Euler):

* printed PLF point: S(nu) >= 27.92; (5.66) on 16 vertices + 300 samples holds at rho^2 = 1e-3
  (lambda_max -9.84e-4), 1e-4 and 3e-5, fails at 1e-5; (5.79) fails for every (l, i) (lambda_min
  from -3.8e4 to -5.6e6).  The printed PLF and the printed fixed-LF gains both pass Thm 5.6 for
  given gains on the full box at 1e-3 (9.0 s, 9.9 s).
* fastest modes |eig E^-1 (A + B K1)|: printed PLF 1846 1/s (step <= 0.81 ms), printed fixed-LF
  45573 1/s (<= 33 us), ours 23899 1/s (<= 63 us).
* Algorithm 5.1, rho^2 = 0.001: c = 0 passes (Thm 5.6 15.6 s, Thm 5.8 463 s wall, 479 s in all;
  1153 s in a more loaded run; sample check lambda_max -9.2e-4, S(theta) >= 0.36); our |K1| up to
  2.19e4 (printed PLF: 821, printed fixed-LF: 4.3e4), max |K1 - K1_printed| = 26 x max |K1_printed|.
* two_link/thesis_5.7.1_x0, 20 s, transient 2 s, limits 25/15 N m (unsaturated in brackets):
  printed PLF at 0.5 ms: max |e| [0.0165, 0.0185, 0.0146, 0.0253], int u'u dt 4139 (6009);
  printed fixed-LF at 20 us: [0.0036, 0.0037, 0.0039, 0.0039], 4360 (3.87e5; |u(0)| 5.0e4/5.2e4);
  ours at 50 us: [3.4e-4, 6.4e-4, 1.25e-3, 1.33e-3], 4291 (7.7e4; |u(0)| 1.4e4/1.9e4).
* --figs-5-3-5, two_link/thesis_5.7.1, 20 s (never saturated: max |u| 17.4 / 8.4 N m < 25 / 15),
  int e'Qe / int (w'w + r'r) and max |e| after 2 s: printed PLF (0.5 ms) 1.01e-7,
  [0.0165, 0.0185, 0.0147, 0.0161]; printed fixed-LF (20 us) 5.5e-9, [0.0036, 0.0037, 0.0039,
  0.0039]; ours 0.001 (50 us) 3.5e-10, [3.4e-4, 6.4e-4, 1.25e-3, 1.30e-3]; ours Thm 5.6 at 0.01
  (2.9 s design, 50 us) 3.4e-10, [3.4e-4, 6.6e-4, 1.23e-3, 1.28e-3]; int u'u 4038-4120.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from tsfuzzy.models.printed.thesis_5_3_3 import AR as AR_5  # the reference model of (5.23)
from tsfuzzy.models.printed.thesis_5_3_3 import DR as DR_5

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
    from tsfuzzy.controllers.lmi.descriptor import (
        DescriptorDesign,
        check_descriptor_lmis,
        descriptor_control,
        descriptor_hinf_tracking,
    )
    from tsfuzzy.models.descriptor import descriptor_1dof, simulate
    from tsfuzzy.models.printed import thesis_5_3_3 as ch5
    m = descriptor_1dof()
    K1p, K2p = ch5.printed_gains()
    res = {"printed_check_phi4": check_descriptor_lmis(m, AR_5, 0.1, DR_5, 0.01, ch5.X_PRINTED, K1p, K2p)}
    scan = {}
    for phi in np.round(np.arange(2.5, 4.51, 0.05), 3):
        chk = check_descriptor_lmis(descriptor_1dof(phi=phi), AR_5, 0.1, DR_5, 0.01, ch5.X_PRINTED, K1p, K2p)
        scan[float(phi)] = chk["max_condition"]
    ok = [p for p, v in scan.items() if v < 0]
    res["printed_feasible_phi_range"] = [min(ok), max(ok)] if ok else None
    t = time.perf_counter()
    ours = descriptor_hinf_tracking(m, AR_5, 0.1 * np.eye(2), Dr=DR_5, rho2=0.01)
    res["ours"] = {"time_s": time.perf_counter() - t, "verified": ours.verified, "K1": ours.K1, "K2": ours.K2,
                   "X": ours.X}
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
                      "max_abs_u": float(np.abs(s["u"]).max()), "t": s["t"][::50], "x": s["x"][::50],
                      "x_r": s["x_r"][::50]}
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


def _printed():
    """The printed Sec. 5.7.1 numbers (``models.printed.thesis_5_7_1``)."""
    from tsfuzzy.models.printed import thesis_5_7_1
    return thesis_5_7_1


def printed_plf_point(n_samples: int = 300) -> dict:
    """Independent numpy check of the printed Sec. 5.7.1 PLF point (X0, X1, X2, PLF gains) on the
    descriptor model of Tables 5.1-5.3: S(nu) > 0, the dissipation inequality (5.66) on the box
    (``check_descriptor_robust``: vertices + random theta, rates, memberships, Delta vertices), the
    smallest rho^2 of a decade grid at which it holds, and Pi*_li of (5.79)."""
    from tsfuzzy.controllers.lmi.descriptor import check_descriptor_robust
    from tsfuzzy.controllers.lmi.descriptor.uncertain import _full_X, uncertain_descriptor_data
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    pr = _printed()
    m = two_link_descriptor_9rule()
    X0, Xl = pr.X_PRINTED[0], pr.X_PRINTED[1:]
    K1, K2 = pr.per_rule(pr.PLF_K1), pr.per_rule(pr.PLF_K2)
    res = {}
    for r2 in (1e-3, 1e-4, 3e-5, 1e-5):
        c = check_descriptor_robust(m, K1, K2, X0, Xl, AR_581, 0.01 * np.eye(4), DR_581, r2, pairing="same",
                                    n_samples=n_samples)
        res[f"rho2={r2:g}"] = {"max_eig": c["max_eig"], "passed": c["passed"], "min_eig_S": c["min_eig_S"],
                               "n_points": c["n_points"]}
    data = uncertain_descriptor_data(m)
    n = 4
    pis = {}
    for l in range(2):
        Xf = _full_X(Xl[l])
        for i in range(9):
            Al = np.zeros((3 * n, 3 * n))
            Al[2 * n:, :n] = data.Al[l, i]
            Al[2 * n:, n:2 * n] = data.Al[l, i] - data.El[l, i] @ AR_581
            Al[2 * n:, 2 * n:] = -data.El[l, i]
            P = Al @ Xf
            pis[f"l={l + 1},i={i + 1}"] = float(np.linalg.eigvalsh(P + P.T)[0])
    res["pi_min_eig"] = pis
    res["pi_min_eig_worst"] = min(pis.values())
    return res


def manipulator(solver: str) -> dict:
    from tsfuzzy.controllers.lmi.descriptor import descriptor_fastest_mode, descriptor_fixed_analysis, descriptor_ilmi
    from tsfuzzy.controllers.stepsize import required_step
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    pr = _printed()
    m = two_link_descriptor_9rule()
    Q = 0.01 * np.eye(4)
    res = {"printed_plf_point": printed_plf_point()}
    for name, (K1, K2) in (("printed_plf", (pr.PLF_K1, pr.PLF_K2)), ("printed_flf", (pr.FLF_K1, pr.FLF_K2))):
        fm = descriptor_fastest_mode(m, pr.per_rule(K1))
        res[f"{name}_fastest_mode"] = {**fm, "euler_step": required_step(fm["lambda_max"])}
        t = time.perf_counter()
        try:
            an = descriptor_fixed_analysis(m, pr.per_rule(K1), pr.per_rule(K2), AR_581, Q, Dr=DR_581, rho2=0.001,
                                           solver=solver)
            res[f"{name}_thm_5_6_given_gains_rho2_0.001"] = {"feasible": an["report"].passed,
                                                               "time_s": time.perf_counter() - t}
        except Exception as exc:
            res[f"{name}_thm_5_6_given_gains_rho2_0.001"] = {"error": f"{type(exc).__name__}: {str(exc)[:300]}",
                                                               "time_s": time.perf_counter() - t}
    t = time.perf_counter()
    try:
        out = descriptor_ilmi(m, AR_581, Q, Dr=DR_581, rho2=0.001, solver=solver)
        d, an = out["design"], out["analysis"]
        fm = descriptor_fastest_mode(m, d.K1)
        res["algorithm_5_1"] = {"history": out["history"], "time_s": time.perf_counter() - t,
                                "theorem": out["theorem"], "verified": an["report"].passed,
                                "sample_check": an["sample_check"], "K1": d.K1[:, 0], "K2": d.K2[:, 0],
                                "X0": an["X0"], "Xl": an["Xl"], "fastest_mode": fm,
                                "euler_step": required_step(fm["lambda_max"]),
                                "K1_rel_diff_to_printed": float(np.abs(d.K1[:, 0] - pr.PLF_K1).max()
                                                                / np.abs(pr.PLF_K1).max())}
    except Exception as exc:
        res["algorithm_5_1"] = {"error": f"{type(exc).__name__}: {str(exc)[:600]}", "time_s": time.perf_counter() - t}
    return res


#: the scenario's domain with the velocity bounds lifted: the thesis's own Fig. 5.6 transient reaches
#: |x2|, |x4| of about 6 rad/s, beyond the scenario's [-5, 5] (which ends that episode at once)
DOMAIN_5_6 = [[-np.pi / 3, np.pi / 3], [-np.inf, np.inf], [-np.pi / 3, np.pi / 3], [-np.inf, np.inf]]


def run_5_7_1(K1, K2, *, t_final: float, physics_dt: float, limits=None, transient: float = 2.0,
              keep_every: int = 0, domain=None, scenario: str = "thesis_5.7.1_x0") -> dict:
    """Scenario two_link/thesis_5.7.1_x0 (or ``scenario``, e.g. thesis_5.7.1: zero initial state,
    Figs. 5.3-5.5) on MuJoCo with the PDC law (5.28), mu^e = mu: u =
    sum_i mu_i (K1_i e + K2_i x_r), K1, K2 of shape (9, 2, 4); control period = physics step.
    ``limits`` = (u1_max, u2_max) replaces the scenario's 25/15 N m, ``domain`` its domain (episode
    end; e.g. ``DOMAIN_5_6``).  Returns the tracking error
    after ``transient`` (max |e_k| and RMS per state), the control effort (int u'u dt of the applied
    input, max |u| commanded and applied), the episode's end, the H-infinity integrals of (5.5) with
    Q = 0.01 I: ``int_eQe`` = int e'Qe dt and ``int_w2_r2`` = int (w'w + r'r) dt (w the applied torque
    disturbance, r = [7 sin t, 7 cos t] the reference input on D_r = [e2 e4], so r'r = 49), both as
    sums over the physics steps, and, with ``keep_every``, the series."""
    from tsfuzzy import envs
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    if not (physics_dt > 0 and t_final > transient >= 0):
        raise ValueError(f"need physics_dt > 0 and t_final > transient >= 0, got {physics_dt!r}, {t_final!r}, "
                         f"{transient!r}")
    rb = two_link_descriptor_9rule().plant.rule_base
    kw = dict(scenario=scenario, physics_dt=physics_dt, control_dt=physics_dt, t_final=t_final)
    if limits is not None:
        kw["params"] = dict(u1_max=float(limits[0]), u2_max=float(limits[1]))
    if domain is not None:
        kw["domain"] = domain
    env = envs.make_env("TSFuzzy/TwoLink-v0", **kw)
    sl = env.unwrapped.obs_slices
    pol = PDCPolicy(rb, "tracking_e", K1=np.asarray(K1, float), K2=np.asarray(K2, float),
                    state_index=list(range(sl["x"].start, sl["x"].stop)),
                    reference_index=list(range(sl["x_r"].start, sl["x_r"].stop)))
    obs, _ = env.reset(seed=0)
    ts, es, ucmd, uapp, xs, xrs, ws = [], [], [], [], [], [], []
    term = trunc = False
    info = {}
    while not (term or trunc):
        u = pol(obs)
        obs, _, term, trunc, info = env.step(u)
        ts.append(info["t"])
        es.append(np.asarray(info["e"], float))
        ucmd.append(np.asarray(u, float))
        uapp.append(np.asarray(info["u"], float))
        ws.append(np.asarray(info["w"], float).reshape(-1))
        if keep_every:
            xs.append(np.asarray(info["x"], float))
            xrs.append(np.asarray(info["x_r"], float))
    t, e, uc, ua = np.array(ts), np.array(es), np.array(ucmd), np.array(uapp)
    late = t >= transient
    out = {"physics_dt": physics_dt, "limits": None if limits is None else list(limits), "t_end": float(t[-1]),
           "completed": bool(trunc and not term), "termination": info.get("termination"),
           "max_abs_e_after_transient": np.abs(e[late]).max(axis=0) if late.any() else None,
           "rms_e_after_transient": np.sqrt((e[late] ** 2).mean(axis=0)) if late.any() else None,
           "control_energy": float((ua ** 2).sum() * physics_dt), "max_abs_u_cmd": np.abs(uc).max(axis=0),
           "max_abs_u_applied": np.abs(ua).max(axis=0), "e0": e[0], "transient_s": transient,
           "int_eQe": float(0.01 * (e ** 2).sum() * physics_dt),
           "int_w2_r2": float(((np.array(ws) ** 2).sum() + 49.0 * len(t)) * physics_dt)}
    out["ratio"] = out["int_eQe"] / out["int_w2_r2"]
    if keep_every:
        k = slice(None, None, keep_every)
        out["series"] = {"t": t[k], "x": np.array(xs)[k], "x_r": np.array(xrs)[k], "e": e[k], "u": ua[k]}
    return out


def scenario(ours, t_final: float, only=None) -> dict:
    """Printed PLF, our PLF and printed fixed-LF gains on two_link/thesis_5.7.1_x0 (module docstring)."""
    from tsfuzzy.controllers.lmi.descriptor import descriptor_fastest_mode
    from tsfuzzy.controllers.stepsize import required_step
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    pr = _printed()
    m = two_link_descriptor_9rule()
    sets = {"printed_plf": (pr.PLF_K1, pr.PLF_K2), "printed_flf": (pr.FLF_K1, pr.FLF_K2)}
    if ours is not None:
        sets["ours_plf"] = (np.asarray(ours[0], float), np.asarray(ours[1], float))
    if only:
        sets = {k: v for k, v in sets.items() if k in only}
    res = {}
    for name, (K1, K2) in sets.items():
        lam = descriptor_fastest_mode(m, pr.per_rule(K1))["lambda_max"]
        need = required_step(lam)
        # the largest of 1, 0.5, 0.2, 0.1, ... ms that the rule allows
        h = next(s for s in (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5) if s <= need)
        for lim_name, lim in (("limits_25_15", None), ("unsaturated", (1e6, 1e6))):
            t0 = time.perf_counter()
            r = run_5_7_1(K1, K2, t_final=t_final, physics_dt=h, limits=lim, domain=DOMAIN_5_6,
                          keep_every=max(1, int(round(0.01 / h))))
            r.update({"lambda_max": lam, "required_step": need, "wall_s": time.perf_counter() - t0})
            res[f"{name}/{lim_name}"] = r
    return res


def physics_step_for(K1) -> dict:
    """The largest of 1, 0.5, 0.2, 0.1, ... ms that the semi-implicit Euler rule of controllers.stepsize
    allows for the loops E_k^-1 (A_i + B_i K1_j) of the Sec. 5.7.1 model (K1 (9, 2, 4))."""
    from tsfuzzy.controllers.lmi.descriptor import descriptor_fastest_mode
    from tsfuzzy.controllers.stepsize import required_step
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    pr = _printed()
    lam = descriptor_fastest_mode(two_link_descriptor_9rule(), pr.per_rule(K1))["lambda_max"]
    need = required_step(lam)
    h = next((s for s in (1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5) if s <= need), None)
    if h is None:
        raise ValueError(f"fastest mode {lam:.4g} 1/s needs a step <= {need:.3g} s, below 10 us")
    return {"physics_dt": h, "required_step": need, "lambda_max": lam}


def our_fixed_lf_design(rho2: float, solver: str = "auto"):
    """Thm 5.6 (fixed LF, full box) at rho2 for Sec. 5.7.1 (Q = 0.01 I, D_r = [e2 e4], dA of
    Table 5.3): Algorithm 5.1's step 3 at c = 0, a certified design by itself.  -> (K1, K2) (9, 2, 4)."""
    from tsfuzzy.controllers.lmi.descriptor import descriptor_robust_fixed
    from tsfuzzy.models.descriptor import two_link_descriptor_9rule
    d = descriptor_robust_fixed(two_link_descriptor_9rule(), AR_581, 0.01 * np.eye(4), Dr=DR_581, rho2=rho2,
                                solver=solver)
    if not d.verified:
        raise RuntimeError(f"Thm 5.6 at rho^2 = {rho2}: the design did not verify")
    return d.K1[:, 0], d.K2[:, 0]


def figs_5_3_5(t_final: float, solver: str = "auto", only=None) -> dict:
    """Figs. 5.3-5.5: scenario two_link/thesis_5.7.1 (zero initial state, masses 1 + 0.05 sin 2t /
    1 + 0.05 cos 2t, torques w1/w2, reference (5.81)) on MuJoCo for the printed PLF and fixed-LF gains
    (rho^2 = 0.001), our stored gains (tests/seeds/_thesis_ch5_ours.json, 0.001) and our Thm 5.6
    design at 0.01, each at the step its fastest mode needs, with the scenario's 25/15 N m limits and
    unsaturated.  The certificate's claim from the zero state (V(0) = x*'E*'X^-1 x* = 0 since e(0) =
    x_r(0) = 0): int e'Qe <= rho^2 int (w'w + r'r) (5.5)."""
    pr = _printed()
    o = json.loads((Path(__file__).resolve().parents[1] / "tests/seeds/_thesis_ch5_ours.json").read_text())
    sets = {"printed_plf": (pr.PLF_K1, pr.PLF_K2, 1e-3), "printed_flf": (pr.FLF_K1, pr.FLF_K2, 1e-3),
            "ours_0.001": (np.asarray(o["K1"], float), np.asarray(o["K2"], float), 1e-3)}
    res = {}
    if not only or "ours_0.01" in only:
        t0 = time.perf_counter()
        K1, K2 = our_fixed_lf_design(0.01, solver)
        sets["ours_0.01"] = (K1, K2, 1e-2)
        res["ours_0.01_design_time_s"] = time.perf_counter() - t0
    if only:
        sets = {k: v for k, v in sets.items() if k in only}
    for name, (K1, K2, rho2) in sets.items():
        st = physics_step_for(K1)
        for lim_name, lim in (("limits_25_15", None), ("unsaturated", (1e6, 1e6))):
            t0 = time.perf_counter()
            r = run_5_7_1(K1, K2, t_final=t_final, physics_dt=st["physics_dt"], limits=lim, transient=2.0,
                          scenario="thesis_5.7.1", keep_every=max(1, int(round(0.01 / st["physics_dt"]))))
            r.update({"rho2": rho2, "holds": bool(r["ratio"] <= rho2), **st,
                      "wall_s": time.perf_counter() - t0, "max_abs_e": np.abs(r["series"]["e"]).max(axis=0)})
            res[f"{name}/{lim_name}"] = r
            print(f"Figs. 5.3-5.5 {name}/{lim_name} at {st['physics_dt']:g} s: int e'Qe / int (w'w + r'r) = "
                  f"{r['ratio']:.3g} (rho^2 {rho2:g}); "
                  f"max |e| after 2 s {np.round(r['max_abs_e_after_transient'], 5)}; "
                  f"max |u| {np.round(r['max_abs_u_cmd'], 2)}; int u'u {r['control_energy']:.4g}; "
                  f"{'completed' if r['completed'] else r['termination']}", flush=True)
    return res


def _plot_5_3_5(res, out: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 4, figsize=(13, 8))
    runs = {k: v for k, v in res.items() if k.endswith("/unsaturated")}
    for name, r in runs.items():
        s = r["series"]
        for k in range(4):
            ax[0, k].plot(s["t"], s["x"][:, k], label=name.split("/")[0])
            ax[1, k].plot(s["t"], s["e"][:, k])
        for k in range(2):
            ax[2, k].plot(s["t"], s["u"][:, k])
    s = next(iter(runs.values()))["series"]
    for k in range(4):
        ax[0, k].plot(s["t"], s["x_r"][:, k], "k-", lw=0.8)
        ax[0, k].set_ylabel(f"x{k + 1}, x_r{k + 1}")
        ax[1, k].set_ylabel(f"e{k + 1}")
    ax[2, 0].set_ylabel("u1 [N m]")
    ax[2, 1].set_ylabel("u2 [N m]")
    ax[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig5_3_5.png", dpi=100)
    plt.close(fig)


def _plot_5_6_8(res, out: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 4, figsize=(13, 8))
    styles = (("printed_plf/unsaturated", "--"), ("printed_flf/unsaturated", ":"), ("ours_plf/unsaturated", "-."))
    for name, st in styles:
        if name not in res:
            continue
        s = res[name]["series"]
        for k in range(4):
            ax[0, k].plot(s["t"], s["x"][:, k], st, label=name.split("/")[0])
            ax[1, k].plot(s["t"], s["e"][:, k], st)
        for k in range(2):
            ax[2, k].plot(s["t"], s["u"][:, k], st)
    s = next(iter(res.values()))["series"]
    for k in range(4):
        ax[0, k].plot(s["t"], s["x_r"][:, k], "k-", lw=0.8)
        ax[0, k].set_ylabel(f"x{k + 1}, x_r{k + 1}")
        ax[1, k].set_ylabel(f"e{k + 1}")
    ax[0, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "fig5_6_8.png", dpi=100)
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/thesis_ch5")
    p.add_argument("--manipulator", action="store_true")
    p.add_argument("--scenario", action="store_true")
    p.add_argument("--figs-5-3-5", action="store_true",
                   help="Figs. 5.3-5.5: two_link/thesis_5.7.1 (zero initial state) for the printed and our gains")
    p.add_argument("--ours", help="npz with K1, K2 (9, 2, 4) of our PLF gains for --scenario without --manipulator")
    p.add_argument("--t-final", type=float, default=20.0)
    p.add_argument("--sets", help="--scenario: comma-separated subset of printed_plf,printed_flf,ours_plf; "
                   "--figs-5-3-5: of printed_plf,printed_flf,ours_0.001,ours_0.01")
    p.add_argument("--skip-example", action="store_true")
    p.add_argument("--solver", default="auto")
    a = p.parse_args(argv)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    res = {} if a.skip_example else {"example_5_23": example_5_23(out)}
    ours = None
    if a.manipulator:
        res["manipulator_5_7_1"] = manipulator(a.solver)
        alg = res["manipulator_5_7_1"].get("algorithm_5_1", {})
        if "K1" in alg:
            ours = (alg["K1"], alg["K2"])
    if a.ours:
        z = np.load(a.ours)
        ours = (z["K1"], z["K2"])
    if a.scenario:
        res["scenario_5_7_1_x0"] = scenario(ours, a.t_final, a.sets.split(",") if a.sets else None)
        try:
            _plot_5_6_8(res["scenario_5_7_1_x0"], out)
        except Exception as exc:  # plotting is optional
            res["plot_error_5_6_8"] = str(exc)
        for v in res["scenario_5_7_1_x0"].values():
            v.pop("series", None)
    if a.figs_5_3_5:
        if not a.t_final > 2.0:
            raise ValueError(f"--t-final must exceed the 2 s transient, got {a.t_final!r}")
        res["figs_5_3_5"] = figs_5_3_5(a.t_final, a.solver, a.sets.split(",") if a.sets else None)
        try:
            _plot_5_3_5(res["figs_5_3_5"], out)
        except Exception as exc:  # plotting is optional
            res["plot_error_5_3_5"] = str(exc)
        for v in res["figs_5_3_5"].values():
            if isinstance(v, dict):
                v.pop("series", None)
    (out / "results.json").write_text(json.dumps(_j(res), indent=1, default=str))
    print(f"wrote {out / 'results.json'}")
