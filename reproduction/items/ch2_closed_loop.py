"""Thesis Chapter 2's closed loops on the testbed: Sec. 2.5.1's Table 2.2 PDC on the MuJoCo cart-pole in
the scenarios of Fig. 2.6 (fixed masses, time-varying masses, the gravity disturbance), a robust
H-infinity tracking design on the Table 2.1 interval model, the printed TORA gains on MuJoCo (Fig. 2.10)
and the buck converter's eq. (2.51) over V_in in [27, 33] V (Fig. 2.8).  Printed gains:
``models.printed.thesis_2_5``; the tests: tests/seeds/test_thesis_ch2_closed_loop.py (the buck converter:
tests/seeds/test_thesis_ch2_buck.py, ``reproduction.thesis_ch2_buck``)."""
from __future__ import annotations

import math

import numpy as np

from .core import Result, cached, column, item

REF = "tests/seeds/test_thesis_ch2_closed_loop.py"
AMP_249 = 1.0 / abs(complex(3.0, 3.0))    # |x_r1| of eq. (2.49) in steady state: 1 / |4 - w^2 + 3 j w| at w = 1
G_LITERAL = 9.8 + 9.8 * 6370e3 / (6370e3 + 100.0)    # scenario thesis_2.5.1_dg (dg as printed, H = 100)


def linear_error_amplitude(K, m: float, M: float, g: float = 9.8, l: float = 0.5) -> float:
    """Steady-state |e1| of u = K (x - x_r) on eq. (2.47) linearized at x = 0 with masses m, M and gravity
    g, tracking eq. (2.49) (r = sin t): e'' = (A21 + B K1) e + B K2 e' + (A21 + 1) x_r, so
    |e1| = (A21 + 1) |x_r1| / |1 + A21 + B K1 + j B K2|, A21 = g / d, B = -a / d, d = 4l/3 - a m l,
    a = 1 / (m + M).  An independent closed form (no simulation, no T-S model)."""
    a = 1.0 / (m + M)
    d = 4.0 * l / 3.0 - a * m * l
    A21, B = g / d, -a / d
    k1, k2 = np.ravel(K)[:2]
    return float((A21 + 1.0) * AMP_249 / abs(complex(1.0 + A21 + B * k1, B * k2)))


def _cartpole_run(policy, scenario: str, **kw) -> dict:
    """One 20 s episode on TSFuzzy/CartPole-v0 (1 ms physics, 5 ms control): max |e1| after 10 s, min x2,
    max |u|, saturated steps, termination."""
    from tsfuzzy import envs
    env = envs.make_env("TSFuzzy/CartPole-v0", scenario=scenario, **kw).unwrapped
    try:
        out = envs.run_episode(env, policy, seed=0)
    finally:
        env.close()
    t, x, xr, u = out["t"], out["x"], out["x_r"], out["u"]
    late = t > 10.0
    done = out["termination"] == "" and t[-1] >= 20.0 - 1e-9
    return {"late_error": float(np.abs(x[late, 0] - xr[late, 0]).max()) if done else math.inf,
            "min_x2": float(x[:, 1].min()), "max_abs_u": float(np.abs(u).max()),
            "saturated_steps": int(np.count_nonzero(np.abs(u[:, 0]) >= 1000.0 - 1e-9)),
            "termination": out["termination"], "x1": x[:, 0], "t": t}


def printed_policy():
    """Table 2.2's gains as the PDC u = sum_j mu_j K_j (x - x_r) on the cart-pole's observation."""
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K
    return PDCPolicy(get_model("cartpole_5rule").rule_base, "tracking_e", K1=TABLE_2_2_K,
                     K2=np.zeros_like(TABLE_2_2_K), state_index=[0, 1], reference_index=[4, 5])


def _printed_runs(ctx):
    def make():
        pol = printed_policy()
        return {sc: _cartpole_run(pol, sc) for sc in ("thesis_2.5.1_m2_M8", "thesis_2.5.1_m3_M10", "thesis_2.5.1",
                                                      "thesis_2.5.1_dg")}
    return cached(ctx, "ch2-fig2.6-printed", make)


_TRACKS = f"'tracks' read as |e1| after 10 s below 10 % of the reference amplitude {AMP_249:.4f} rad"


@item("ch2-fig2.6-masses", "thesis Fig. 2.6", "Table 2.2 PDC on MuJoCo, x(0) = [pi/3, 0], eq. (2.49), 20 s, fixed "
      "masses m = 2 / M = 8 and m = 3 / M = 10: max |e1| after 10 s [rad]", quick=True)
def _fig26_masses(ctx):
    from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K
    runs = _printed_runs(ctx)
    a, b = runs["thesis_2.5.1_m2_M8"], runs["thesis_2.5.1_m3_M10"]
    pred = [linear_error_amplitude(TABLE_2_2_K[0], 2.0, 8.0), linear_error_amplitude(TABLE_2_2_K[0], 3.0, 10.0)]
    gap = float(np.abs(a["x1"] - b["x1"]).max())
    return Result("tracks (Fig. 2.6)", column([a["late_error"], b["late_error"]]), ("below", 0.1 * AMP_249),
                  f"{_TRACKS}.  The printed law u = K (x - x_r) has no feed-forward of x_r: its steady-state error "
                  f"is that of the linear loop at x = 0 with rule 1's gain, (A21 + 1)|x_r1| / |1 + A21 + B K1 + j B K2|"
                  " "
                  f"= {pred[0]:.4f} / {pred[1]:.4f} rad for the two mass sets (closed form), which the MuJoCo runs "
                  f"meet; at Fig. 2.6's scale (x1 axis -0.2..1) that error is 3-4 % of the axis, the figure's "
                  f"'tracking'.  Both runs converge from pi/3 (min x2 {a['min_x2']:.2f} / {b['min_x2']:.2f} rad/s, "
                  f"the figure's axis reaches -2.5), the two curves differ by at most {gap:.3f} rad; |u| reaches the "
                  f"1000 N bound in {a['saturated_steps']} / {b['saturated_steps']} of 4001 steps (the start)",
                  details={"predicted": pred, "min_x2": [a["min_x2"], b["min_x2"]], "max_gap_x1": gap,
                           "saturated_steps": [a["saturated_steps"], b["saturated_steps"]]},
                  shown_by=f"{REF}::test_table_2_2_gains_track_within_their_linear_error_band")


@item("ch2-fig2.6-schedule", "thesis Sec. 2.5.1", "Table 2.2 PDC on MuJoCo with m = 2.5 + 0.5 sin 5t, M = 9 + sin 4t "
      "(scenario thesis_2.5.1): max |e1| after 10 s [rad]", quick=True)
def _fig26_schedule(ctx):
    from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K
    r = _printed_runs(ctx)["thesis_2.5.1"]
    band = [linear_error_amplitude(TABLE_2_2_K[0], m, M) for m, M in ((2.0, 8.0), (3.0, 10.0), (2.0, 10.0),
                                                                      (3.0, 8.0))]
    return Result("tracks (Sec. 2.5.1, text)", r["late_error"], ("below", 0.1 * AMP_249),
                  f"{_TRACKS}; with the masses varying the error stays within the frozen linear loop's range over "
                  f"the mass box, {min(band):.4f}-{max(band):.4f} rad (closed form)",
                  details={"frozen_band": band, "min_x2": r["min_x2"]},
                  shown_by=f"{REF}::test_table_2_2_gains_track_within_their_linear_error_band")


@item("ch2-fig2.6-gravity", "thesis Sec. 2.5.1", "Table 2.2 PDC on MuJoCo with the gravity disturbance dg read as "
      "printed (g -> g + g R/(R + H), H = 100; scenario thesis_2.5.1_dg) and the mass schedule: max |e1| after 10 s "
      "[rad]", quick=True)
def _fig26_gravity(ctx):
    from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K
    r = _printed_runs(ctx)["thesis_2.5.1_dg"]
    pred = linear_error_amplitude(TABLE_2_2_K[0], 2.5, 9.0, g=G_LITERAL)
    return Result("tracks with dg (Sec. 2.5.1, text)", r["late_error"], ("below", 0.1 * AMP_249),
                  f"{_TRACKS}.  dg = g (6370e3 / 6370e3 + H) read literally is g R/(R + H) = {G_LITERAL - 9.8:.4f} "
                  f"m/s^2 (gravity doubled; realized as the MJCF gravity, which is exactly the w = [0, dg sin x1 / "
                  f"(4l/3 - a m l cos^2 x1)] of the text): the loop stays stable and its error doubles to the linear "
                  f"prediction at g + dg, {pred:.4f} rad (closed form).  Read physically, dg = g (R/(R + H))^2 - g is "
                  f"-3.1e-4 m/s^2 (H in m) or -0.30 m/s^2 (H in km): no visible change (test)",
                  details={"predicted": pred, "g": G_LITERAL, "min_x2": r["min_x2"]},
                  shown_by=f"{REF}::test_table_2_2_gains_track_within_their_linear_error_band")


def _hinf_design(ctx):
    """Theorem 4.6 (robust H-infinity tracking, the thesis's form of [66]'s concept) on the Table 2.1 interval
    model with the disturbance channel D = [0; 1] of the dg term, reference (2.49), with Sec. 4.5.2's weights
    for the same plant and reference (Q = 100 I, gain limits a1 = 1e-3, a2 = 10): Sec. 2.5.1 prints none."""
    def make():
        from tsfuzzy.controllers.lmi import hinf_tracking
        from tsfuzzy.models.library import get_model
        m = get_model("cartpole_5rule").with_(D=np.tile([[[0.0], [1.0]]], (5, 1, 1)))
        return hinf_tracking(m, np.array([[0.0, 1.0], [-4.0, -3.0]]), 100 * np.eye(2), Dr=np.array([[0.0], [1.0]]),
                             robust=True, gain_limits=(0.001, 10.0))
    return cached(ctx, "ch2-2.5.1-hinf", make)


@item("ch2-t2.2-design", "thesis Table 2.2", "robust H-infinity tracking (Thm 4.6, uncertain model of Table 2.1, "
      "D = [0; 1], Q = 100 I, a1 = 1e-3, a2 = 10): K_i1 of rules 1-5", quick=True)
def _t22_design(ctx):
    from tsfuzzy.models.printed.thesis_2_5 import TABLE_2_2_K
    d = _hinf_design(ctx)
    return Result(column(TABLE_2_2_K[:, 0, 0]), column(d.gains["K1"][:, 0, 0]), ("na", None),
                  f"no comparable number: Sec. 2.5.1 prints neither Q nor the attenuation level, and [66]'s law "
                  f"u = K (x - x_r) has no gain on x_r, while Thm 4.6's u = K1 e + K2 x_r does (ours K2_1 = "
                  f"{np.round(d.gains['K2'][0, 0], 1).tolist()}); min rho^2 = {d.bound['value']:.4g}, the same order "
                  f"of "
                  f"gains as Table 2.2 (K_i2: ours {np.round(d.gains['K1'][:, 0, 1], 1).tolist()})",
                  details={"rho2": float(d.bound["value"]), "K1": d.gains["K1"].tolist(), "K2": d.gains["K2"].tolist()})


@item("ch2-t2.2-design-mujoco", "thesis Fig. 2.6", "our Thm 4.6 design (item ch2-t2.2-design) on MuJoCo, scenario "
      "thesis_2.5.1 (time-varying masses): max |e1| after 10 s [rad]", quick=True)
def _t22_design_mujoco(ctx):
    from tsfuzzy.controllers.pdc import PDCPolicy
    d = _hinf_design(ctx)
    r = _cartpole_run(PDCPolicy.from_design(d, state_index=[0, 1], reference_index=[4, 5]), "thesis_2.5.1")
    printed = _printed_runs(ctx)["thesis_2.5.1"]["late_error"]
    return Result("tracks (Fig. 2.6)", r["late_error"], ("below", 0.1 * AMP_249),
                  f"{_TRACKS}; ours tracks worse than the printed gains ({printed:.4f} rad): its x_r gain K2 is what "
                  f"minimizes rho^2 with r as a worst-case input and the uncertainty acting on x = e + x_r, not the "
                  f"feed-forward that cancels (A_i - A_r) x_r; the thesis's form with a fixed gain on e only is not "
                  f"a theorem of the project",
                  details={"printed_late_error": printed, "min_x2": r["min_x2"],
                           "saturated_steps": r["saturated_steps"]})


# ------------------------------------------------------------------ TORA, Sec. 2.5.3 / Fig. 2.10
def tora_policy(K):
    """u = sum_i mu_i K_i z on the transformed state z = transform(x) of eq. (2.53)-(2.54) (memberships of
    ``tora_4rule`` at z), applied as the rotor torque ``torque_from_v(x, v)`` (unit scales: SI = normalized)."""
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.plants.tora import torque_from_v, transform
    pdc = PDCPolicy(get_model("tora_4rule").rule_base, "regulation", K=K)

    def policy(obs):
        x = np.asarray(obs, dtype=float)[:4]
        return np.array([torque_from_v(x, float(pdc(transform(x))[0]))])
    return policy


def tora_run(K, t_final: float = 100.0) -> dict:
    """TSFuzzy/TORA-v0, scenario thesis_2.5.3 (x(0) = [1, 0, 0, 0]), 1 ms physics, 5 ms control."""
    from tsfuzzy import envs
    env = envs.make_env("TSFuzzy/TORA-v0", scenario="thesis_2.5.3", t_final=t_final).unwrapped
    try:
        out = envs.run_episode(env, tora_policy(K), seed=0)
    finally:
        env.close()
    x = out["x"][:, :4]
    return {"termination": out["termination"], "t_end": float(out["t"][-1]), "x_final": x[-1],
            "peak": np.abs(x).max(axis=0), "min_x2": float(x[:, 1].min()), "max_abs_u": float(np.abs(out["u"]).max())}


@item("ch2-fig2.10", "thesis Fig. 2.10", "printed TORA gains K1..K4 on MuJoCo (x(0) = [1 0 0 0], 100 s): ||x(100 s)||")
def _fig210(ctx):
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.printed.thesis_2_5 import TORA_K
    r = tora_run(TORA_K)
    m = get_model("tora_4rule")
    slow = max(float(np.linalg.eigvals(m.A[i] + m.B[i] @ TORA_K[i]).real.max()) for i in range(4))
    ok = r["termination"] == "" and r["t_end"] >= 100.0 - 1e-9
    return Result("regulated to 0 (Fig. 2.10)", float(np.linalg.norm(r["x_final"])) if ok else math.inf,
                  ("below", 0.01),
                  f"'regulated' read as ||x(100 s)|| below 1 % of ||x(0)||; peaks |x1..x4| = "
                  f"{np.round(r['peak'], 3).tolist()} against Fig. 2.10's axes 1, 1 (x2 in [-1, 0.5]), 1.5, 1.5 "
                  f"(x3, x4 peak within 3 % of the axis limit); min x2 {r['min_x2']:.3f}; peak torque "
                  f"{r['max_abs_u']:.1f} N m. "
                  f"The local loops are Hurwitz with slow oscillatory modes (largest real part {slow:.4f} at rule 1, "
                  f"the rotor far from 0), hence the 100 s horizon",
                  details={"peak": column(r["peak"]), "x_final": column(r["x_final"]), "slowest_local_mode": slow})


# ------------------------------------------------------------------ buck converter, Sec. 2.5.2 / Fig. 2.8
@item("ch2-fig2.8", "thesis Fig. 2.8", "eq. (2.51) with the printed K1, K2 on the buck env (x(0) = 0, 20 ms), V_in = "
      "27 / 30 / 33 V, V_in in the feed-forward: v_C(20 ms) [V]")
def _fig28(ctx):
    from tsfuzzy.controllers.lmi import robust_stabilize
    from tsfuzzy.reproduction import thesis_ch2_buck as buck
    vins = buck.V_IN_RUNS
    Kp = buck.printed_gains()
    actual = {v: buck.run(Kp, v) for v in vins}
    nominal = {v: buck.run(Kp, v, ff_vin=30.0) for v in (27.0, 33.0)}
    alg = buck.identified()
    d = alg.design
    ours = {v: buck.run(d.gains["K"], v, P=d.lyapunov["P"]) for v in vins}
    s_printed = buck.certified_region(d.model, Kp)
    s_slow = buck.design(d.model, decay_rate=1.0).bound["region_scale"]
    plain = robust_stabilize(d.model, epsilon="per_rule", operating_point=buck.X_D, decay_rate=buck.DECAY_RATE)
    plain_run = buck.run(plain.gains["K"], 30.0)
    vc = [float(actual[v]["x_final"][1]) for v in vins]

    def each(runs, value, fmt=".2f"):
        return " / ".join(format(value(runs[v]), fmt) for v in vins)

    def ms(runs, key):
        return each(runs, lambda r: r[key] * 1e3)

    def amps(runs, key):
        return each(runs, lambda r: r[key])
    Kd = d.gains["K"]
    dl = np.asarray(d.bound["state_limits"], dtype=float)      # the box x_d +- d holding the ellipsoid
    (i_lo, v_lo), (i_hi, v_hi) = buck.X_D - dl, buck.X_D + dl
    e0 = -buck.X_D
    kv = np.abs(Kp[:, 0, 1])
    printed = (f"Printed gains at 27 / 30 / 33 V: peak i_L {amps(actual, 'peak_iL')} A, 1 % settling "
               f"{ms(actual, 'settle')} ms.")
    design = (f"Our Thm 2.1 design (per-rule eps, decay rate {buck.DECAY_RATE:.0f}/s) on the Algorithm 2.1 model "
              f"with the invariant ellipsoid through e(0) = ({e0[0]:g} A, {e0[1]:g} V) inside i_L in "
              f"[{i_lo:g}, {i_hi:g}] A, v_C in [{v_lo:g}, {v_hi:g}] V (the domain's box about x_d) "
              f"and |K e| <= {buck.feedback_margin():.3f} "
              f"(duty ratio in [0, 1] for V_in in [{buck.V_IN_RANGE[0]:g}, {buck.V_IN_RANGE[1]:g}] V), largest "
              f"certified region s = {d.bound['region_scale']:.3f} of e(0): K1 = {np.round(Kd[0, 0], 4).tolist()}, "
              f"K2 = {np.round(Kd[1, 0], 4).tolist()} (printed, same sign: {np.round(Kp[0, 0], 4).tolist()}, "
              f"{np.round(Kp[1, 0], 4).tolist()}, certify s = {s_printed:.3f} at the same rate).")
    run = (f"On the env: v_C(20 ms) = {each(ours, lambda r: r['x_final'][1], '.3f')} V, peak i_L "
           f"{amps(ours, 'peak_iL')} A, 1 % settling {ms(ours, 'settle')} ms, inside the certified ellipsoid "
           f"from t = {each(ours, lambda r: r['t_in'] * 1e6, '.0f')} us.")
    why = (f"e(0) itself cannot be certified: it lies on the bound i_L = 0, and the largest s is {s_slow:.3f} "
           "even at a decay rate of 1/s (containing e(0) is infeasible with the engine's checked certificate) "
           "(tests/seeds/test_thesis_ch2_buck.py).  Without the ellipsoid, Thm 2.1's min-gain design at the same "
           f"rate has max |K| = {np.abs(plain.gains['K']).max():.4f} and at 30 V ends '{plain_run['termination']}' "
           f"at t = {plain_run['t_end'] * 1e6:.0f} us (the start-up inrush).")
    return Result([12.0, 12.0, 12.0], column(vc), ("abs", 0.12),
                  f"x_d = [{buck.X_D[0]:g} A, {buck.X_D[1]:g} V] read off Fig. 2.8 (not printed); 'regulated' read "
                  f"as |v_C(20 ms) - {buck.X_D[1]:g}| <= {buck.SETTLE_TOL:.0%}; "
                  f"(2.51)'s V_in read as the measured input voltage (the law prints it).  With the nominal 30 V in "
                  f"the feed-forward instead the V_in mismatch goes through the weak voltage gain "
                  f"(|K_v| = {kv.min():.4f} / {kv.max():.4f} per V) to "
                  f"v_C(20 ms) = {nominal[27.0]['x_final'][1]:.3f} / {nominal[33.0]['x_final'][1]:.3f} V at 27 / 33 "
                  f"V.  {printed}  {design}  {run}  {why}",
                  details={"vc_nominal_vin": [float(nominal[v]["x_final"][1]) for v in (27.0, 33.0)],
                           "peak_iL": [actual[v]["peak_iL"] for v in vins],
                           "settle": [actual[v]["settle"] for v in vins],
                           "ours_K": d.gains["K"].tolist(), "ours_region_scale": d.bound["region_scale"],
                           "printed_region_scale": s_printed, "region_scale_at_rate_1": s_slow,
                           "ours_vc": [float(ours[v]["x_final"][1]) for v in vins],
                           "ours_peak_iL": [ours[v]["peak_iL"] for v in vins],
                           "ours_settle": [ours[v]["settle"] for v in vins],
                           "ours_termination": [ours[v]["termination"] for v in vins],
                           "ours_t_in": [ours[v]["t_in"] for v in vins],
                           "min_gain_K": plain.gains["K"].tolist(), "min_gain_termination": plain_run["termination"],
                           "min_gain_t_end": plain_run["t_end"]})
