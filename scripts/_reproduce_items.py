"""The registry of scripts/reproduce.py: one small function per reproduced table entry, number or
figure of the seeds (published values from /work/shared/seeds/TARGETS.md and the seeds' text).

An item is ``@item(id, section, title, quick=...)`` on a function ``fn(ctx) -> Result``: it
computes *ours* (never a stored number), states the published value, the tolerance and how they
compare, and an explanation for a difference the project has traced (the tests that show it are
named).  ``ctx`` has ``out`` (the report folder, for figures) and ``cache`` (designs shared by
items).  The verdict is computed here from ``compare``:

* ``("rel", tol)`` / ``("abs", tol)``: |ours - published| within tol (relative / absolute);
* ``("equal", None)``: equal (counts, iteration numbers);
* ``("below", bound)`` / ``("above", bound)``: ours < bound / ours > bound (a published claim
  such as "does not converge" stated as a bound on a measured quantity);
* ``("na", None)``: not applicable (the seed prints no number; ours is reported).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

__all__ = ["Result", "Item", "ITEMS", "item", "verdict"]


@dataclass
class Result:
    published: Any
    ours: Any
    compare: tuple
    explanation: str = ""          # why it differs (or how the comparison is read)
    figures: list = field(default_factory=list)
    details: dict = field(default_factory=dict)


@dataclass
class Item:
    id: str
    section: str
    title: str
    fn: Callable
    quick: bool = False


ITEMS: list[Item] = []


def item(id: str, section: str, title: str, *, quick: bool = False):
    def deco(fn):
        ITEMS.append(Item(id, section, title, fn, quick))
        return fn
    return deco


def verdict(res: Result) -> str:
    """"reproduced", "differs" or "not applicable" from ``res.compare`` (module docstring)."""
    kind, tol = res.compare
    p, o = res.published, res.ours
    if kind == "na":
        return "not applicable"
    if kind == "equal":
        ok = p == o
    elif kind == "rel":
        ok = abs(float(o) - float(p)) <= tol * abs(float(p))
    elif kind == "abs":
        ok = abs(float(o) - float(p)) <= tol
    elif kind == "below":
        ok = float(o) < float(tol)
    elif kind == "above":
        ok = float(o) > float(tol)
    else:
        raise ValueError(f"unknown comparison {kind!r}")
    return "reproduced" if ok else "differs"


# ============================================================== helpers
K23 = np.array([[-115.6439, -49.9782, -13.4219, -3.7453], [14.6547, -3.4203, -62.7788, -22.1846]])
K24 = np.array([[-52.5581, -14.8674, 0.7159, -0.0785, 33.3479, 5.8168, -5.0603, -0.6409],
                [-0.6312, -0.5382, -31.8608, -8.5689, -1.9704, -0.2084, 22.7118, 3.7215]])
AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)


def _seed003_episode(ctx, K, delay_ms, name, title):
    """One 10 s seed-003 Sec. 4 episode (scenario seed003_stabilization) of u = K x; figure."""
    from controllers.baselines import regulation_policy
    from envs.config import EpisodeConfig
    from envs.testbed import rollout

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization", delay_ms=delay_ms)
    out = rollout(cfg, regulation_policy(K), out_dir=ctx.out / name, title=title)
    x = out["traj"]["x"][:, :4]
    return out, float(np.linalg.norm(x[-1])), [f"{name}/trajectory.png"]


# ============================================================== thesis Ch. 2 (identification)
@item("ch2-ex232-constraints", "thesis Sec. 2.3.2", "Example 2.3.2: LP constraint counts (sets I, II; [1] l-inf)",
      quick=True)
def _ex232(ctx):
    from models.fuzzy import RuleBase
    from models.identify import identify_interval, skrjanc_interval, uniform_premise
    from models.interval import bounds, cos, sin

    V = 0.021 * np.arange(-47, 48)

    def g(v, p):
        (x,), (gam,) = v, p
        return cos(x) * sin(x) + gam * sin(8 * x)

    lo, hi = bounds(g, [V], [(0.0, 0.2)])
    counts = []
    for nsets in (8, 7):
        mu = RuleBase((uniform_premise("v", 0, -1.0, 1.0, nsets),)).memberships(V[:, None])
        counts.append(identify_interval(V[:, None], lo, hi, mu).n_constraints)
        if nsets == 8:
            linf = skrjanc_interval(V[:, None], lo, hi, mu, norm="linf").n_constraints
    counts.append(linf)
    return Result("293 / 292 / 382", " / ".join(map(str, counts)), ("equal", None),
                  "3N + r nv for the proposed LP (2.17), 4N + 2 for Skrjanc et al. with the l-inf norm")


# ============================================================== thesis Ch. 3 (guaranteed cost)
@item("thm3.2-J0", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 1 (Q = 25e3 I, R = 0.5 I): J0")
def _thm32(ctx):
    from controllers.examples import design_manipulator_gc

    d = ctx.cache.get("gc351")
    if d is None:
        d = ctx.cache["gc351"] = design_manipulator_gc()
    return Result(3.108e8, float(d.bound["value"]), ("rel", 0.05),
                  "ours is 3.2x lower: the printed solution (a, alpha, P of p. 59) satisfies Thm 3.2 but its J0 is "
                  "not alpha + a^2 int r'r, and the printed gains certify no lower bound than our optimum "
                  "(tests/seeds/test_lmi_seed_numbers.py::test_sec351_*)",
                  details={"alpha": d.bound["alpha"], "a": d.bound["a"]})


@item("thm3.2-J0-case2", "thesis Sec. 3.5.1", "Theorem 3.2, manipulator, case 2 (Q = 10e3 I, R = 2 I): J0")
def _thm32b(ctx):
    from controllers.examples import A_R_354, X_R0_351, reference_354
    from controllers.lmi import guaranteed_cost_tracking, reference_energy
    from models.library import get_model

    d = guaranteed_cost_tracking(get_model("two_link_9rule"), 10e3 * np.eye(4), 2.0 * np.eye(2), A_R_354,
                                 [0.5, 0.0, -0.5, 0.0], list(X_R0_351), reference_energy(reference_354, 30.0))
    return Result(1.2716e8, float(d.bound["value"]), ("rel", 0.05),
                  "ours is lower, as in case 1: the printed J0 is an upper bound from a non-optimal solution "
                  "(the thesis prints alpha and J0 only for this case)", details={"alpha": d.bound["alpha"]})


@item("thm3.4-J0", "thesis Sec. 3.5.2", "Theorem 3.4, cart-pole, Table 3.1 weights Q = 1e5 I, R = 1: J0")
def _thm34(ctx):
    from controllers.lmi import guaranteed_cost_tracking, reference_energy
    from models.library import get_model

    E = reference_energy(lambda t: np.array([0.0, 5.0 * np.sin(t)]), 20.0)
    d = guaranteed_cost_tracking(get_model("cartpole_5rule"), 1e5 * np.eye(2), 1.0,
                                 np.array([[0.0, 1.0], [-4.0, -3.0]]), [math.pi / 3, 0.0], [0.0, 0.0], E)
    return Result(1.26e9, float(d.bound["value"]), ("rel", 0.05),
                  "ours is 24x lower; Table 3.1's gains are 0.17-0.60 x ours and certify only a higher bound "
                  "(tests/seeds/test_lmi_seed_numbers.py::test_table_3_1_gains_against_their_own_best_bound)")


# ============================================================== thesis Ch. 4 (H-infinity)
@item("thm4.4-gamma2", "thesis Sec. 4.5.1", "Theorem 4.4, example (4.30): min gamma^2 (a1 = 1e-3, a2 = 100)")
def _thm44(ctx):
    from controllers.lmi import hinf_stabilize
    from models.library import get_model

    thesis = hinf_stabilize(get_model("lee4_4rule", d1_factor="thesis"), 1.0, gain_limits=(0.001, 100.0))
    exact = hinf_stabilize(get_model("lee4_4rule"), 1.0, gain_limits=(0.001, 100.0))
    return Result(0.087, float(thesis.bound["value"]), ("rel", 0.05),
                  f"with the thesis's printed rank-one factor of the d1 term; the exact factorization gives "
                  f"{exact.bound['value']:.4f}", details={"exact_factor": float(exact.bound["value"])})


@item("thm4.6-rho2", "thesis Sec. 4.5.2", "Theorem 4.6, pendulum (4.81): min rho^2 (Q = 100 I, a1 = 1e-3, a2 = 10)")
def _thm46(ctx):
    from controllers.lmi import hinf_tracking
    from models.library import get_model

    Ar, Dr = np.array([[0.0, 1.0], [-4.0, -3.0]]), np.array([[0.0], [1.0]])
    vals = {}
    for beta in (75.0, 70.0, 80.0):
        d = hinf_tracking(get_model("pendulum_2rule", beta_deg=beta), Ar, 100 * np.eye(2), Dr=Dr,
                          gain_limits=(0.001, 10.0))
        vals[beta] = float(d.bound["value"])
    return Result(0.0326, vals[75.0], ("rel", 0.05),
                  f"beta of eq. (4.81) is not defined in the thesis (cos 75 deg used); min rho^2 is "
                  f"{vals[70.0]:.4f} at 70 deg and {vals[80.0]:.4f} at 80 deg, which brackets the printed value",
                  details={"beta_70": vals[70.0], "beta_80": vals[80.0]})


# ============================================================== seed 001
@item("001-tableI", "seed 001 Table I", "homotopy partial-state design: iterations to lambda = 1 at N = 8")
def _s001(ctx):
    from controllers.lmi.homotopy import full_state_min_trace, partial_state_homotopy
    from models.library import get_model

    m = get_model("flexjoint_2rule")
    fs = full_state_min_trace(m, solver="CLARABEL")
    d = partial_state_homotopy(m, measured=[0, 1], N=8, start=fs, solver="CLARABEL")
    h = d.extras["homotopy"]
    return Result(8, int(h["iterations"]), ("equal", None),
                  "k = 1..8 of Table I, lambda = k/8; the gains are verified (the printed ones carry lost signs)",
                  details={"N_final": h["N_final"], "converged": h["converged"]})


@item("001-labels", "seed 001 Sec. 5", "printed partial-state gains as labelled: rule 1's best max Re(lambda)",
      quick=True)
def _s001_labels(ctx):
    import itertools

    from models.library import get_model

    m = get_model("flexjoint_2rule")
    A1, A2, B = m.A[0], m.A[1], m.B[0]
    k1, k2 = np.array([2.4222, 2.287]), np.array([24.7666, 2.548])   # printed (signs lost)

    def max_re(A, k):
        K = np.zeros((1, 4))
        K[0, :2] = k
        return float(np.linalg.eigvals(A + B @ K).real.max())

    best = min(max_re(A1, np.array(sg) * k1) for sg in itertools.product((1, -1), repeat=2))
    swapped = max(max_re(A1, -k2), max_re(A2, -k1))
    return Result("rule 1 stabilized (Figs. 3-7)", best, ("below", 0.0),
                  "rule 1 (sin x1 / x1 = 1) needs k1 < -m g l = -9.8 (constant term -150 (k1 + 9.8) of its "
                  "characteristic polynomial), which 2.4222 cannot meet with any sign; with the labels swapped "
                  f"both local loops are Hurwitz (max Re = {swapped:.4f}): the printed labels are swapped "
                  "(tests/seeds/test_seed001.py)", details={"swapped_max_re": swapped})


# ============================================================== seed 002
@item("002-rho0", "seed 002 Sec. V", "HH cable: attenuation level rho0 against a gain-independent lower bound",
      quick=True)
def _s002_rho0(ctx):
    from controllers.lmi.spatial_tracking import tracking_lower_bound
    from models.plants.nerve_hh import NerveHHParams, spatial_model

    sm = spatial_model(NerveHHParams(n_grid=10), A_local=[-0.8089, -2.6473])   # the printed model
    sm.sigma = 1.67e-2
    b = tracking_lower_bound(sm, weight="dx", omegas=np.array([0.0, 0.1, 1.0, 10.0, 100.0]))["bound"]
    return Result(0.0440, b, ("rel", 0.05),
                  "ours is a lower bound on any rho satisfying (27), hence (36)-(37), for any gains (R1 = R2 = 1; "
                  f"the seed prints neither): 0.0440 would need R1 <= {0.0440 / b:.3f}; Theorem 5 itself gives "
                  "rho = 44.5 at N = 10 (tests/seeds/test_seed002.py)")


@item("002-A1", "seed 002 eq. (12)", "HH cable: local linear model A1", quick=True)
def _s002(ctx):
    from models.plants.nerve_hh import secant_models

    return Result(-0.8089, float(secant_models()[0]), ("abs", 5e-5),
                  "A2 and sigma are inconsistent with the printed f (tests/seeds/test_seed002.py)")


# ============================================================== seed 003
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


@item("003-K24", "seed 003 eq. (24)", "delay-dependent common gain, tau_bar = 30 ms: ||K - K(24)|| / ||K(24)||")
def _k24(ctx):
    from controllers.lmi import delay_hinf_tracking
    from models.library import get_model

    C = np.zeros((2, 8))
    C[0, 0], C[0, 4], C[1, 2], C[1, 6] = 10, -10, 10, -10
    d = delay_hinf_tracking(get_model("two_link_9rule"), AR_354, C, 0.030, 0.1, 0.1, 0.1, gains="common")
    ctx.cache["delay30"] = d
    K = np.concatenate([d.gains["K1"][0], d.gains["K2"][0]], axis=1)
    rel = float(np.linalg.norm(K - K24) / np.linalg.norm(K24))
    return Result(0.0, rel, ("abs", 0.15),
                  "the printed (17)/(18) lost the -d2 Q^T of block (2,4), restored from (16); the rest of the gap "
                  "is the solver's optimum (gamma^2 minimized)", details={"gamma2": float(d.bound["value"])})


@item("003-margin", "seed 003 Sec. 4 (issue 12)", "K(23) delay margin: measured (MuJoCo) vs the seed's 24 ms; "
      "certified (eq. 18 with K fixed)")
def _margin(ctx):
    from controllers.baselines import regulation_policy
    from controllers.margins import certified_delay_margin
    from envs.config import EpisodeConfig
    from envs.margins import EnvProbe, margin
    from models.library import get_model

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="seed003_stabilization")
    m = margin(EnvProbe(cfg, regulation_policy(K23)), "delay_ms", 0.0, 24.0, criterion="converged", resolution=1.0)
    c = certified_delay_margin(get_model("two_link_9rule"), K23, d2=0.1, d3=0.01, hi=0.01, rel_tol=1e-2)
    return Result("fails at 24 ms", m.bracket[1], ("below", 24.0 + 1e-9),
                  f"the loop converges up to {m.bracket[0]:g} ms and not from {m.bracket[1]:g} ms on (1 ms "
                  f"resolution, 10 s, criterion converged); the LMI certifies {c.value * 1e3:.2f} ms",
                  details={"measured_bracket_ms": list(m.bracket), "certified_ms": c.value * 1e3})
