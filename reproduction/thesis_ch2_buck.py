"""Thesis Sec. 2.5.2 / Fig. 2.8: the buck converter's set-point law (2.51) on ``TSFuzzy/Buck-v0``, with
the printed K1, K2 and with our Theorem 2.1 design on the Algorithm 2.1 model.

Law (2.51) with V_in the measured input voltage and the denominator's sign from the equilibrium of
eq. (2.50) (the printed "+ R_M x1" has lost its minus sign)::

    u = u_ff(x) + sum_j mu_j(x) K_j (x - x_d),   u_ff(x) = (x2d + V_D) / (V_in + V_D - R_M x1)

(the project's sign: u = ... + K e; the thesis writes -K_j, so the printed gains are ``-BUCK_K``).
Since (V_in + V_D - R_M x1) u_ff = x2d + V_D, the error e = x - x_d of eq. (2.50) obeys exactly

    e' = A_e e + B(x1, V_in) sum_j mu_j K_j e,   A_e = [[0, -1/L], [1/C, -1/(R C)]]   (x1d = x2d / R)

with B(x1, V_in) = (V_in + V_D - R_M x1)/L, which the identified interval model covers:
B_mu +- dB_i, dB_i = 3/L for V_in in [27, 33] V.  The Algorithm 2.1 model writes the same blended
drift with a rule-dependent affine term (its a0 / x1-column split is not unique), so
:func:`law_2_51_model` puts it in one (A, a0) for both rules (the drift is affine in x: A_1 = A_2
and the memberships are affine in i_L): Theorem 2.1 about x_d on that model is the certificate of
the loop above, the uncertainty term dB K e included (no uncertain offset: u_ff uses the measured
V_in).

Our design (:func:`design`): ``robust_stabilize`` (Thm 2.1, per-rule eps) with the invariant
ellipsoid through the start-up e(0) = x(0) - x_d = (-2 A, -12 V), inside the domain's box about x_d,
|i_L - 2| <= 2 A, |v_C - 12| <= 12 V (the domain i_L in [0, 4] A, v_C in [0, 40] V), and with
|K e| <= :func:`feedback_margin` (so u stays in [0, 1] for every V_in in [27, 33] V and i_L in the
domain), objective "region" (the largest certified fraction s of e(0); eq. (2.46) with the
ellipsoid conditions of ``controllers.lmi.ellipsoid``, an addition to the thesis).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.plants.buck import BuckParams

__all__ = ["X_D", "V_IN_RANGE", "V_IN_RUNS", "DECAY_RATE", "SETTLE_TOL", "feedback_margin", "law_2_51_model",
           "identified", "design", "certified_region", "law_2_51", "printed_gains", "run"]

#: x_d read off Fig. 2.8 (not printed): v_C = 12 V, i_L = v_C / R = 2 A (scenario thesis_2.5.2)
X_D = np.array([2.0, 12.0])
#: the thesis's input-voltage interval and the three voltages the runs use
V_IN_RANGE = (27.0, 33.0)
V_IN_RUNS = (27.0, 30.0, 33.0)
#: our design's decay rate alpha [1/s] (V = e'Pe decays at 2 alpha): the settling of the printed gains'
#: run (about 5 ms to 1 % at 30 V) with the certified region still 2/3 of the start-up
DECAY_RATE = 500.0
#: "regulated": |v_C - x2d| <= 1 % of x2d
SETTLE_TOL = 0.01


def feedback_margin(p: BuckParams = BuckParams(), v_in=V_IN_RANGE, x2d: float = float(X_D[1])) -> float:
    """min over V_in in ``v_in`` and i_L in [0, i_max] of min(u_ff, 1 - u_ff): the feedback part K e may
    take this much either way with the duty ratio u_ff + K e still in [0, 1].  u_ff grows with i_L and
    falls with V_in, so the extremes are corners: 0.379 (V_in = 33 V, i_L = 0; the binding side) and
    1 - 0.479 (27 V, 4 A)."""
    lo = (x2d + p.V_D) / (max(v_in) + p.V_D)
    hi = (x2d + p.V_D) / (min(v_in) + p.V_D - p.R_M * p.i_max)
    return float(min(lo, 1.0 - hi))


def law_2_51_model(model, X):
    """The identified model with its blended drift sum_i mu_i (A_i x + a0_i) written as one (A, a0) for
    every rule: the exact affine fit on the identification states ``X`` (N, 2) (module docstring);
    ValueError if the drift is not affine there."""
    f0 = model.rhs(X, np.zeros((len(X), model.n_inputs)))
    G = np.c_[X, np.ones(len(X))]
    coef, *_ = np.linalg.lstsq(G, f0, rcond=None)
    res = float(np.abs(G @ coef - f0).max())
    if res > 1e-9 * float(np.abs(f0).max()):
        raise ValueError(f"the drift of model {model.name!r} is not affine in x (residual {res:.3g})")
    r = model.n_rules
    return model.with_(name=model.name + "_law_2_51", A=np.tile(coef[:-1].T, (r, 1, 1)), a0=np.tile(coef[-1], (r, 1)))


def design(model, decay_rate: float = DECAY_RATE, objective: str = "region", p: BuckParams = BuckParams()):
    """Our Theorem 2.1 design (module docstring) on ``model`` (:func:`law_2_51_model` of the identified
    model): ``robust_stabilize`` with per-rule eps about x_d, the ellipsoid through x(0) = 0 inside the
    model's domain and |K e| <= :func:`feedback_margin`; objective "region" (largest certified s) or
    "min_gain" (e(0) itself in the ellipsoid).  Raises the engine's ``InfeasibleDesign`` when the LMIs
    have no solution."""
    from tsfuzzy.controllers.lmi import robust_stabilize
    return robust_stabilize(model, epsilon="per_rule", operating_point=X_D, decay_rate=decay_rate,
                            x0=[0.0, 0.0], u_max=[feedback_margin(p)], objective=objective)


def identified(p: BuckParams = BuckParams(), decay_rate: float = DECAY_RATE):
    """Algorithm 2.1 (Steps 3-7) on the Sec. 2.5.2 data with our design (objective "region") as Step 5:
    the homogeneous candidate violates (2.31), the affine one is identified and designed.  Returns the
    ``Algorithm21Result``; its ``design`` is :func:`design` on ``law_2_51_model(result.model, X)``,
    which is ``design.model``."""
    from tsfuzzy.controllers.algorithm_2_1 import algorithm_2_1
    from tsfuzzy.models.library import buck_2rule
    from tsfuzzy.models.plants.buck import identification_data
    X, U, lo, hi = identification_data(p)
    lib = buck_2rule()
    rows = {1: [1 / p.C, -1 / (p.R * p.C), 0.0]}
    # the domain i_L in [0, 4] A, v_C in [0, 40] V, u in [0, 1] (the library model's)
    common = {"rule_base": lib.rule_base, "rows": rows, "domain": lib.domain}
    cands = [common, {**common, "affine": True}]
    return algorithm_2_1(X, U, lo, hi, cands, lambda m: design(law_2_51_model(m, X), decay_rate, "region", p),
                         name="buck")


def certified_region(model, K, decay_rate: float = DECAY_RATE, p: BuckParams = BuckParams()) -> float:
    """The largest certified fraction s of e(0) for fixed gains ``K`` (project sign): Theorem 2.1 with the
    gains fixed (``robust_stability_of_gains``, per-rule eps, Lemma A.1) on the error system of ``model``
    (its A_i, B_i, dB_i; e coordinates) with the ellipsoid conditions of :func:`design`."""
    from tsfuzzy.controllers.lmi.robust import robust_stability_of_gains
    lo, hi = np.asarray(model.domain.state, dtype=float).T
    sol = robust_stability_of_gains(model.with_(a0=None), K, epsilon="per_rule", relaxation="tuan",
                                    decay_rate=decay_rate, x0=-X_D, u_max=[feedback_margin(p)],
                                    state_bounds=np.minimum(X_D - lo, hi - X_D), objective="region")
    return float(sol["region_scale"])


def printed_gains() -> np.ndarray:
    """Eq. (2.51)'s K1, K2 in the project's sign (u = ... + K e): (2, 1, 2)."""
    from tsfuzzy.models.printed.thesis_2_5 import BUCK_K
    return -BUCK_K


def law_2_51(K, v_in: float, p: BuckParams = BuckParams()):
    """The PDC policy of law (2.51) with gains ``K`` (r, 1, 2) (project sign) and the measured V_in."""
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.library import buck_2rule
    rb = buck_2rule().rule_base
    K = np.asarray(K, dtype=float)
    Kxd = K @ X_D

    def u_ff(obs):
        mu = rb.memberships(np.asarray(obs, dtype=float)[:2])
        return np.array([(X_D[1] + p.V_D) / (v_in + p.V_D - p.R_M * obs[0])]) - mu @ Kxd
    return PDCPolicy(rb, "regulation", K=K, feedforward=u_ff)


def run(K, v_in: float, P=None, ff_vin: float | None = None) -> dict:
    """One 20 ms episode of law (2.51) with gains ``K`` on TSFuzzy/Buck-v0 (scenario thesis_2.5.2, x(0) = 0,
    RK4 1 us, 10 us control) at input voltage ``v_in`` (``ff_vin``: the V_in the feed-forward uses,
    default the measured one).  Returns termination, t_end, x_final, the i_L range after the start
    (peak_iL, min_iL), the duty-ratio range over the steps, ``settle`` (the time after which
    |v_C - 12| <= 1 % to the end; inf if never) and, with ``P``, the first time ``t_in`` at which
    V = e'Pe <= 1 (the run inside the certified ellipsoid) and the largest rise of V between steps."""
    from tsfuzzy import envs
    env = envs.make_env("TSFuzzy/Buck-v0", scenario="thesis_2.5.2", perturbation={"scale": {"V_in": v_in / 30.0}})
    env = env.unwrapped
    try:
        out = envs.run_episode(env, law_2_51(K, v_in if ff_vin is None else ff_vin), seed=0)
    finally:
        env.close()
    t, x, u = out["t"], out["x"][:, :2], out["u"][1:, 0]
    bad = np.nonzero(np.abs(x[:, 1] - X_D[1]) > SETTLE_TOL * X_D[1])[0]
    settle = 0.0 if not bad.size else (float(t[bad[-1] + 1]) if bad[-1] + 1 < len(t) else float("inf"))
    res = {"termination": out["termination"], "t_end": float(t[-1]), "x_final": x[-1].copy(),
           "peak_iL": float(x[:, 0].max()), "min_iL": float(x[1:, 0].min()), "u_min": float(u.min()),
           "u_max": float(u.max()), "settle": settle}
    if P is not None:
        e = x - X_D
        V = np.einsum("ti,ij,tj->t", e, np.asarray(P, dtype=float), e)
        inside = np.nonzero(V <= 1.0)[0]
        res.update(V0=float(V[0]), t_in=float(t[inside[0]]) if inside.size else float("inf"),
                   V_rise=float(np.diff(V).max()))
    return res
