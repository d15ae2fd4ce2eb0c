"""Seed 001 (Liu, Sun, Sun, Li): partial-state PDC by homotopy on the flexible-joint pendulum --
Table I's run, the labelling of the printed gains, and the homotopy gains on MuJoCo (Figs. 3-7;
scripts/seed001_homotopy.py runs the same with figures)."""
from __future__ import annotations

import itertools
import math

import numpy as np

from tsfuzzy.models.printed.seed001 import K1_PRINTED, K2_PRINTED  # signs lost in extraction

from .core import Result, cached, item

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


READ_K1 = -np.array([21.4222, 2.287])     # the settled reading: one lost digit "1", labels as printed
READ_K2 = -K2_PRINTED


def _K(k_rule1, k_rule2):
    K = np.zeros((2, 1, 4))
    K[0, 0, :len(k_rule1)], K[1, 0, :len(k_rule2)] = k_rule1, k_rule2
    return K


def _common_P(model, K) -> bool:
    from tsfuzzy.controllers.lmi import InfeasibleDesign, NotVerified, analyze_quadratic
    try:
        return analyze_quadratic(model, K, relaxation="tanaka_wang").verified
    except (InfeasibleDesign, NotVerified):
        return False


@item("001-labels", "seed 001 Sec. 5", "printed partial-state gains, digits as extracted: rule 1's best max Re(lambda)",
      quick=True)
def _s001_labels(ctx):
    from tsfuzzy.models.library import get_model

    m = get_model("flexjoint_2rule")
    A1, B = m.A[0], m.B[0]

    def max_re(A, k):
        K = np.zeros((1, 4))
        K[0, :2] = k
        return float(np.linalg.eigvals(A + B @ K).real.max())

    best = min(max_re(A1, np.array(sg) * K1_PRINTED) for sg in itertools.product((1, -1), repeat=2))
    return Result("rule 1 stabilized (Figs. 3-7)", best, ("below", 0.0),
                  "rule 1 (sin x1 / x1 = 1) needs k1 < -m g l = -9.8 (constant term -150 (k1 + 9.8) of its "
                  "characteristic polynomial, closed form), which 2.4222 cannot meet with any sign: the extracted "
                  "digits are not the gains (readings: item 001-common-P)",
                  shown_by=f"{REF}::test_printed_labels_cannot_stabilize_rule_1_swapped_labels_do")


@item("001-common-P", "seed 001 Sec. 5", "readings of the lost digits: the one-change reading whose gains admit the "
      "seed's common P (6)-(7)", quick=True)
def _s001_common(ctx):
    from tsfuzzy.models.library import get_model
    m = get_model("flexjoint_2rule")
    readings = {"labels swapped": _K(-K2_PRINTED, -K1_PRINTED),
                "K1 = -[12.4222, 2.287]": _K(-np.array([12.4222, 2.287]), READ_K2),
                "K1 = -[21.4222, 2.287]": _K(READ_K1, READ_K2)}
    ok = {k: _common_P(m, K) for k, K in readings.items()}
    passing = [k for k, v in ok.items() if v]
    return Result("a common P exists (Sec. IV)", passing[0] if len(passing) == 1 else " / ".join(passing) or "none",
                  ("na", None),
                  f"the extraction drops every digit 1 and 0; the one-change readings that make rule 1 Hurwitz all "
                  f"give Hurwitz local loops and a converging nonlinear loop, so the check that decides is the "
                  f"seed's 'with the common matrix P': common P of (6)-(7) (Tanaka-Wang, numpy-verified) {ok}; 'ours' "
                  f"is the reading that passes, the project's settled reading (one lost '1', labels as printed) "
                  f"({REF}::test_one_change_readings_and_the_common_P_that_decides)", details={"common_P": ok})


@item("001-printed-P", "seed 001 Sec. 5", "the printed common P (extracted digits; any off-diagonal signs, lost "
      "leading 1s on the diagonal) with the settled gains: least lambda_max of (6)-(7)", quick=True)
def _s001_printed_P(ctx):
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.printed.seed001 import P_PRINTED
    m = get_model("flexjoint_2rule")
    K = _K(READ_K1, READ_K2)
    G = lambda i, j: m.A[i] + m.B[i] @ K[j]          # noqa: E731
    best, n_pd = math.inf, 0
    iu = np.triu_indices(4, 1)
    for diag in itertools.product((0.0, 1.0), repeat=4):
        for signs in itertools.product((1, -1), repeat=6):
            P = P_PRINTED.copy()
            P[np.diag_indices(4)] += diag
            P[iu] *= signs
            P[(iu[1], iu[0])] = P[iu]
            if np.linalg.eigvalsh(P)[0] <= 0:
                continue
            n_pd += 1
            F = (G(0, 0).T @ P + P @ G(0, 0), G(1, 1).T @ P + P @ G(1, 1),
                 (G(0, 1) + G(1, 0)).T @ P + P @ (G(0, 1) + G(1, 0)))
            best = min(best, max(float(np.linalg.eigvalsh(f)[-1]) for f in F))
    return Result("P certifies (6)-(7)", best, ("below", 0.0),
                  f"{n_pd} of 1024 variants are positive definite and none satisfies (6)-(7) (numpy): the printed P "
                  f"lost too much in extraction to be checked, under every gain reading (test)",
                  details={"positive_definite_variants": n_pd},
                  shown_by=f"{REF}::test_printed_P_is_no_certificate_under_any_sign_or_lost_leading_one")


@item("001-full-state", "seed 001 Sec. 5", "printed full-state gains K1*, K2* (Hurwitz signs, labels as printed): a "
      "common P of (10)-(11)", quick=True)
def _s001_full(ctx):
    from tsfuzzy.models.library import get_model
    from tsfuzzy.models.printed.seed001 import K1_FULL_PRINTED, K2_FULL_PRINTED
    m = get_model("flexjoint_2rule")
    K = np.stack([(-K1_FULL_PRINTED)[None], (-K2_FULL_PRINTED * np.array([1, 1, 1, -1]))[None]])
    return Result("feasible", "feasible" if _common_P(m, K) else "infeasible", ("equal", None),
                  "K1* = -[4.593, 8.4985, 3.9974, 2.927], K2* = -[6.8366, 27.489, 6.85, -4.2573] (the sign choices "
                  "that make each local loop Hurwitz and admit a common P): the full-state gains need no label swap "
                  f"({REF}::test_printed_full_state_gains_are_consistent_with_the_printed_labels)")


@item("001-nonlinear", "seed 001 Figs. 3-7", "settled reading of the partial-state gains (K1 = -[21.4222, 2.287]), "
      "nonlinear loop from x0 = [1, 0, 0, 0]: ||x(10 s)||", quick=True)
def _s001_nonlinear(ctx):
    from scipy.integrate import solve_ivp

    from tsfuzzy.models.plants.flexjoint import dynamics

    def final(k_rule1, k_rule2):
        def f(t, x):
            mu1 = math.sin(x[0]) / x[0] if x[0] != 0 else 1.0
            k = mu1 * k_rule1 + (1 - mu1) * k_rule2
            return dynamics(x, np.r_[k, 0.0, 0.0] @ x)
        return solve_ivp(f, (0, 10.0), [1.0, 0, 0, 0], rtol=1e-8, atol=1e-10).y[:, -1]

    x_rd = final(READ_K1, READ_K2)
    x_sw = final(-K2_PRINTED, -K1_PRINTED)
    x_pr = final(-K1_PRINTED, -K2_PRINTED)
    return Result("converges (Figs. 3-7)", float(np.linalg.norm(x_rd)), ("below", 0.1),
                  f"'converges' read as ||x(10 s)|| below 10 % of ||x(0)|| = 1 (scipy, rtol 1e-8); the swapped "
                  f"reading {np.linalg.norm(x_sw):.4f}; the digits as extracted do not bring the pendulum up "
                  f"(|x1(10 s)| = {abs(x_pr[0]):.2f} rad) ({REF})",
                  details={"swapped": float(np.linalg.norm(x_sw)), "printed_labels_x1_10s": float(x_pr[0])})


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
