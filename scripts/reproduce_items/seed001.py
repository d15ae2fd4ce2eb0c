"""Seed 001 (Liu, Sun, Sun, Li): partial-state PDC by homotopy on the flexible-joint pendulum --
Table I's run, the labelling of the printed gains, and the homotopy gains on MuJoCo (Figs. 3-7;
scripts/seed001_homotopy.py runs the same with figures)."""
from __future__ import annotations

import itertools
import math

import numpy as np

from .core import Result, cached, item

K1_PRINTED, K2_PRINTED = np.array([2.4222, 2.287]), np.array([24.7666, 2.548])    # signs lost in extraction
REF = "tests/seeds/test_seed001.py"


def _designs(ctx):
    def make():
        from tsfuzzy.controllers.lmi.homotopy import full_state_min_trace, partial_state_homotopy
        from tsfuzzy.models.library import get_model
        m = get_model("flexjoint_2rule")
        fs = full_state_min_trace(m, solver="CLARABEL")
        return fs, partial_state_homotopy(m, measured=[0, 1], N=8, start=fs, solver="CLARABEL")
    return cached(ctx, "seed001-designs", make)


@item("001-tableI", "seed 001 Table I", "homotopy partial-state design: iterations to lambda = 1 at N = 8")
def _s001(ctx):
    _, d = _designs(ctx)
    h = d.extras["homotopy"]
    return Result(8, int(h["iterations"]), ("equal", None),
                  "k = 1..8 of Table I, lambda = k/8; the gains are verified (the printed ones carry lost signs)",
                  details={"N_final": h["N_final"], "converged": h["converged"]})


@item("001-labels", "seed 001 Sec. 5", "printed partial-state gains as labelled: rule 1's best max Re(lambda)",
      quick=True)
def _s001_labels(ctx):
    from tsfuzzy.models.library import get_model

    m = get_model("flexjoint_2rule")
    A1, A2, B = m.A[0], m.A[1], m.B[0]

    def max_re(A, k):
        K = np.zeros((1, 4))
        K[0, :2] = k
        return float(np.linalg.eigvals(A + B @ K).real.max())

    best = min(max_re(A1, np.array(sg) * K1_PRINTED) for sg in itertools.product((1, -1), repeat=2))
    swapped = max(max_re(A1, -K2_PRINTED), max_re(A2, -K1_PRINTED))
    return Result("rule 1 stabilized (Figs. 3-7)", best, ("below", 0.0),
                  "rule 1 (sin x1 / x1 = 1) needs k1 < -m g l = -9.8 (constant term -150 (k1 + 9.8) of its "
                  "characteristic polynomial), which 2.4222 cannot meet with any sign; with the labels swapped "
                  f"both local loops are Hurwitz (max Re = {swapped:.4f}): the printed labels are swapped ({REF})",
                  details={"swapped_max_re": swapped})


@item("001-swapped-nonlinear", "seed 001 Figs. 3-7", "printed partial-state gains, labels swapped (Table I row 8 "
      "signs), nonlinear loop from x0 = [1, 0, 0, 0]: ||x(10 s)||", quick=True)
def _s001_nonlinear(ctx):
    from scipy.integrate import solve_ivp

    from tsfuzzy.models.plants.flexjoint import dynamics

    def final(k_rule1, k_rule2):
        def f(t, x):
            mu1 = math.sin(x[0]) / x[0] if x[0] != 0 else 1.0
            k = mu1 * k_rule1 + (1 - mu1) * k_rule2
            return dynamics(x, np.r_[k, 0.0, 0.0] @ x)
        return solve_ivp(f, (0, 10.0), [1.0, 0, 0, 0], rtol=1e-8, atol=1e-10).y[:, -1]

    x_sw = final(-K2_PRINTED, -K1_PRINTED)
    x_pr = final(-K1_PRINTED, -K2_PRINTED)
    return Result("converges (Figs. 3-7)", float(np.linalg.norm(x_sw)), ("below", 0.05),
                  f"with the labels as printed the pendulum does not come up (|x1(10 s)| = {abs(x_pr[0]):.2f} rad); "
                  f"'converges' read as ||x(10 s)|| < 0.05 from ||x(0)|| = 1 (scipy, rtol 1e-8) ({REF})",
                  details={"printed_labels_x1_10s": float(x_pr[0])})


@item("001-mujoco", "seed 001 Figs. 3-7", "our homotopy partial-state gains on MuJoCo (scenario seed001, 1 ms, "
      "10 s, |u| <= 200 N m): max |x_i(10 s)|")
def _s001_mujoco(ctx):
    from tsfuzzy.controllers.observer_policy import partial_state_policy
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.envs import make_env
    from tsfuzzy.models.plants.flexjoint import FlexJointParams
    fs, d = _designs(ctx)
    res = {}
    for name, pol in (("full", PDCPolicy.from_design(fs)), ("partial", partial_state_policy(d))):
        env = make_env("TSFuzzy/FlexJoint-v0", scenario="seed001", control_dt=0.001, t_final=10.0,
                       params=FlexJointParams(u_max=200.0))
        try:
            obs, _ = env.reset(seed=0)
            umax, term = 0.0, False
            while True:
                obs, _, term, trunc, info = env.step(pol(obs))
                umax = max(umax, abs(float(info["u"][0])))
                if term or trunc:
                    break
        finally:
            env.close()
        res[name] = {"max_abs_x_final": float(np.abs(info["x"][:4]).max()) if not term else float("inf"),
                     "max_abs_u": umax, "terminated": bool(term)}
    return Result("converges (Figs. 3-7)", res["partial"]["max_abs_x_final"], ("below", 5e-3),
                  f"'converges' read as max |x_i(10 s)| < 5e-3 from x0 = [1, 0, 0, 0] (the seed's x0 is lost; "
                  f"scenario seed001 guesses it); the full-state gains: {res['full']['max_abs_x_final']:.2e}; peak "
                  f"|u| {res['partial']['max_abs_u']:.1f} N m (partial), never at the 200 N m range ({REF})",
                  details=res)
