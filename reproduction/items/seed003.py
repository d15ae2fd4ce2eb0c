"""Seed 003 (input-delayed manipulator): gains (23), (24) and K_1..K_9 with the 24 ms / 30 ms delay
results of its Figs. 2-6 on MuJoCo, and the delay margin of gain (23) (issue 12)."""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.printed import seed003 as printed

from .core import Result, cached, item

K23, K24, K_PDC = printed.K23, printed.K24, printed.K_PDC
AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)
#: tolerance on the relative (Frobenius) distance to the printed gains (TARGETS.md: < 0.15)
GAIN_TOL = 0.15
_GAIN_EXPL = ("the seed prints no gamma and no objective ('the LMIs are feasible to find a solution'): its gains are "
              "one point of a feasible set, ours the min-gamma^2 point; the printed (17)/(18) lost the -d2 Q^T of "
              "block (2,4), restored from (16)")


def _cbar():
    C = np.zeros((2, 8))
    C[0, 0], C[0, 4], C[1, 2], C[1, 6] = 10, -10, 10, -10
    return C


def _episode(ctx, source, name, title, scenario="seed003_stabilization", transient=None, **kw):
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario=scenario, **kw)
    return rollout(cfg, source, out_dir=ctx.out / name, title=title, transient=transient), [f"{name}/trajectory.png"]


def _seed003_episode(ctx, K, delay_ms, name, title):
    """One 10 s seed-003 Sec. 4 episode (scenario seed003_stabilization) of u = K x; figure."""
    from tsfuzzy.controllers.baselines import regulation_policy
    out, figs = _episode(ctx, regulation_policy(K), name, title, delay=delay_ms / 1e3)
    return out, float(np.linalg.norm(out["traj"]["x"][-1, :4])), figs


@item("003-fig2", "seed 003 Fig. 2", "K(23), no delay: ||x(10 s)|| (the seed: converges quickly)", quick=True)
def _fig2(ctx):
    _, nx, figs = _seed003_episode(ctx, K23, 0.0, "seed003_fig2", "seed 003 Fig. 2: K(23), no delay")
    return Result("converges", nx, ("below", 1e-6), "converged: ||x(10 s)|| below 1e-6", figs)


@item("003-fig3", "seed 003 Fig. 3", "K(23), 24 ms delay: ||x(10 s)|| (the seed: does not converge)", quick=True)
def _fig3(ctx):
    _, nx, figs = _seed003_episode(ctx, K23, 24.0, "seed003_fig3", "seed 003 Fig. 3: K(23), 24 ms")
    return Result("does not converge", nx, ("above", 0.5),
                  "a limit cycle bounded by the torque limits: ||x(10 s)|| stays of the order of ||x(0)|| = 1.70", figs)


@item("003-fig4", "seed 003 Fig. 4", "printed K(24) (x_r = 0), 30 ms delay: ||x(10 s)|| (the seed: converges)")
def _fig4(ctx):
    _, nx, figs = _seed003_episode(ctx, K24[:, :4], 30.0, "seed003_fig4", "seed 003 Fig. 4: K(24), 30 ms")
    return Result("converges", nx, ("below", 1e-6), "converged: ||x(10 s)|| below 1e-6", figs)


@item("003-K23-30ms", "seed 003 Sec. 4", "K(23) with the 30 ms delay of Fig. 4: ||x(10 s)|| (the robust gain the "
      "delay-dependent design replaces)")
def _k23_30(ctx):
    _, nx, figs = _seed003_episode(ctx, K23, 30.0, "seed003_k23_30ms", "seed 003: K(23), 30 ms")
    return Result("does not converge (24 ms already fails, Fig. 3)", nx, ("above", 0.5),
                  "keeps oscillating where K(24) converges (item 003-fig4) (tests/seeds/test_e2e_seed003.py)", figs)


def _tracking(ctx, which):
    """Scenario seed003_tracking (x0 = [0.5, 0, -0.5, 0], r, w, 30 ms, 20 s) with the printed K(24)
    (one rule) or K_1..K_9 (9-rule PDC), u = K_j [x; x_r]: max |e1|, |e3| after 5 s (cached)."""
    def make():
        from tsfuzzy.controllers.pdc import PDCPolicy
        from tsfuzzy.models.fuzzy import RuleBase
        from tsfuzzy.models.library import get_model
        if which == "K24":
            rb, K, name, title = RuleBase(premises=(), rules=({},)), K24[None], "seed003_fig5", "seed 003 Fig. 5: K(24)"
        else:
            rb, K, name, title = get_model("two_link_9rule").rule_base, K_PDC, "seed003_fig6", "seed 003 Fig. 6: K1..K9"
        pol = PDCPolicy(rb, "tracking_x", K1=K[:, :, :4], K2=K[:, :, 4:])
        out, figs = _episode(ctx, pol, name, title + " tracking, 30 ms", scenario="seed003_tracking", transient=5.0)
        late = np.asarray(out["metrics"]["error_after_transient_per_state"], float)
        done = out["traj"]["termination"] == ""
        amp = float(np.abs(out["traj"]["x_r"][:, [0, 2]]).max())
        return {"e1": float(late[0]) if done else float("inf"), "e3": float(late[2]) if done else float("inf"),
                "amp": amp, "figs": figs, "termination": out["traj"]["termination"]}
    return cached(ctx, f"seed003-tracking-{which}", make)


@item("003-fig5", "seed 003 Fig. 5", "printed K(24) tracking (scenario seed003_tracking: r, w, 30 ms, 20 s): "
      "max |e1|, |e3| after 5 s [rad]")
def _fig5(ctx):
    r = _tracking(ctx, "K24")
    return Result("basically tracks; poor, x1 worst", [r["e1"], r["e3"]], ("below", r["amp"]),
                  f"the seed: 'can stabilise ... and can basically track', 'the differences ... can be easily "
                  f"identified, in particular, for x1'; read as: bounded errors below the reference amplitude "
                  f"({r['amp']:.3f} rad), and e1 > e3 here too ({r['e1']:.3f} vs {r['e3']:.3f}); x_r(0) = 0 assumed "
                  "(not printed)", r["figs"])


@item("003-fig6", "seed 003 Fig. 6", "printed K_1..K_9 PDC tracking (seed003_tracking, 30 ms, 20 s): max |e_angle| "
      "after 5 s relative to K(24)'s (Fig. 5)")
def _fig6(ctx):
    r, r5 = _tracking(ctx, "K1-K9"), _tracking(ctx, "K24")
    ratio = max(r["e1"], r["e3"]) / max(r5["e1"], r5["e3"])
    return Result("errors largely reduced vs Fig. 5", ratio, ("below", 0.5),
                  f"'largely reduced' read as: the largest angle error after 5 s at most half of K(24)'s; "
                  f"max |e1|, |e3| = {r['e1']:.3f}, {r['e3']:.3f} rad (K(24): {r5['e1']:.3f}, {r5['e3']:.3f})",
                  r["figs"], details={"e1": r["e1"], "e3": r["e3"]})


def _rel(K, Ks):
    return float(np.linalg.norm(K - Ks) / np.linalg.norm(Ks))


@item("003-K24", "seed 003 eq. (24)", "delay-dependent common gain, tau_bar = 30 ms: ||K - K(24)|| / ||K(24)||")
def _k24(ctx):
    from tsfuzzy.controllers.lmi import delay_hinf_tracking
    from tsfuzzy.models.library import get_model

    d = delay_hinf_tracking(get_model("two_link_9rule"), AR_354, _cbar(), 0.030, 0.1, 0.1, 0.1, gains="common")
    K = np.concatenate([d.gains["K1"][0], d.gains["K2"][0]], axis=1)
    return Result(0.0, _rel(K, K24), ("abs", GAIN_TOL), _GAIN_EXPL, details={"gamma2": float(d.bound["value"])})


@item("003-K1-K9", "seed 003 Sec. 4", "9-rule PDC delay design, tau_bar = 30 ms: largest ||K_j - K_j printed|| / "
      "||K_j printed|| (several minutes)")
def _k1_9(ctx):
    from tsfuzzy.controllers.lmi import delay_hinf_tracking
    from tsfuzzy.models.library import get_model

    d = delay_hinf_tracking(get_model("two_link_9rule"), AR_354, _cbar(), 0.030, 0.1, 0.1, 0.1, gains="pdc")
    K = np.concatenate([d.gains["K1"], d.gains["K2"]], axis=2)
    err = [_rel(K[j], K_PDC[j]) for j in range(9)]
    return Result(0.0, max(err), ("abs", GAIN_TOL), _GAIN_EXPL,
                  details={"per_rule": err, "gamma2": float(d.bound["value"])})


@item("003-margin", "seed 003 Sec. 4 (issue 12)", "K(23) delay margin: measured (MuJoCo) vs the seed's 24 ms; "
      "certified (eq. 18 with K fixed)")
def _margin(ctx):
    from tsfuzzy.controllers.baselines import regulation_policy
    from tsfuzzy.controllers.margins import certified_delay_margin
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.margins import EnvProbe, margin
    from tsfuzzy.models.library import get_model

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization")
    m = margin(EnvProbe(cfg, regulation_policy(K23)), "delay", 0.0, 0.024, criterion="converged", resolution=1e-3)
    lo_ms, hi_ms = m.bracket[0] * 1e3, m.bracket[1] * 1e3
    c = certified_delay_margin(get_model("two_link_9rule"), K23, d2=0.1, d3=0.01, hi=0.01, rel_tol=1e-2)
    return Result("fails at 24 ms", hi_ms, ("below", 24.0 + 1e-9),
                  f"the loop converges up to {lo_ms:g} ms and not from {hi_ms:g} ms on (1 ms resolution, 10 s, "
                  f"criterion converged); the LMI certifies {c.value * 1e3:.2f} ms",
                  details={"measured_bracket_ms": [lo_ms, hi_ms], "certified_ms": c.value * 1e3})
