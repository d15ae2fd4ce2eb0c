"""Guaranteed-cost tracking: thesis Theorem 3.2 (eq. 3.23-3.26) and robust Theorem 3.4
(eq. 3.44-3.47).

Plant (3.8)/(3.2), reference model xr' = A_r xr + r(t) (3.4), control law
u = sum_j mu_j (K1_j x + K2_j xr) (3.10), cost J = int_0^tf e'Qe + u'Ru dt (3.6).  The
theorems minimize alpha + a^2 int_0^tf r'r dt subject to

    Phi_ij = [[H_ij, *, *], [W, -Q^-1, *], [X_j, 0, -R^-1]] (< 0, relaxed by Lemma A.1)
    H_ij = Y A_bar_i^T + X_j^T B_bar_i^T + (*) + I/a^2  (+ M_i eps_i M_i^T for Thm 3.4)
    [[-alpha, x_bar(0)^T], [x_bar(0), -Y]] < 0                                   (3.26)

and certify J <= J0 = x_bar(0)' P x_bar(0) + a^2 int r'r dt < alpha + a^2 int r'r dt (3.30).

The transcription here is the same feasible set, written so that it is well conditioned:
* error coordinates xi = (e, xr) = T x_bar (a congruence by T = [[I, -I], [0, I]]):
  A_xi = [[A, A - A_r], [0, A_r]], W = [I 0] Y_xi, x_bar(0) -> xi(0) = (e(0), xr(0));
* Schur blocks [Q^(1/2) W, -I] and [R^(1/2) X_j, -I] instead of -Q^-1, -R^-1;
* 1/a^2 as the variable g (so H_ij = He(...) + g T T^T, T T^T being the image of I under the
  congruence) and a^2 <= t through [[t, 1], [1, g]] >= 0: the objective alpha + t int r'r is
  linear and every Phi_ij stays (2n + n + m)-square as in the thesis;
* Q and R normalized by s = max(lambda_max(Q), lambda_max(R)) (the optimal gains do not
  change; alpha, a^2, P, J0 scale by s and are reported in the original units).
"""
from __future__ import annotations

import cvxpy as cp
import numpy as np
from scipy.integrate import quad

from models.ts_model import TSModel

from .blocks import (epsilon_vars, gain_limit, gains_from, hurwitz, psd_sqrt, tracking_augmentation,
                     uncertainty_terms, weight, with_uncertainty)
from .core import LMIProblem, assemble, he
from .relax import add_double_sum
from .result import DesignResult

__all__ = ["guaranteed_cost_tracking", "reference_energy"]


def reference_energy(r, tf: float, t0: float = 0.0) -> float:
    """int_t0^tf r(t)' r(t) dt for a callable r(t) -> vector (adaptive quadrature)."""
    if not tf > t0:
        raise ValueError(f"tf must exceed t0, got tf={tf!r}, t0={t0!r}")
    val, err = quad(lambda t: float(np.dot(np.ravel(r(t)), np.ravel(r(t)))), t0, tf, limit=500)
    return float(val)


def guaranteed_cost_tracking(model: TSModel, Q, R, Ar, x0, xr0, r_energy: float, *,
                             robust: bool | None = None, relaxation: str = "tuan",
                             reference_channel: str = "thesis", gain_limits: tuple[float, float] | None = None,
                             solver: str = "CLARABEL", margin: float = 1e-6) -> DesignResult:
    """Theorem 3.2 (nominal) or 3.4 (robust, norm-bounded uncertainty) guaranteed-cost tracking.

    Parameters
    ----------
    model : T-S model (n states, m inputs); for ``robust`` it needs ``norm_bounded``.
    Q, R : weights of the cost (3.6), n x n and m x m (scalars are multiples of I).
    Ar : reference-model matrix (Hurwitz), eq. (3.4).
    x0, xr0 : initial plant and reference states (the bound depends on them, Remark 3.1).
    r_energy : int_0^tf r'r dt of the reference input over the horizon (see ``reference_energy``).
    robust : Theorem 3.4 if True; default True when the model carries norm-bounded uncertainty.
    relaxation : double-sum relaxation (see ``relax``); the thesis uses Lemma A.1 ("tuan").
    reference_channel : "thesis" keeps the I/a^2 of eq. (3.13) on all 2n augmented states;
        "reference" uses only the reference-input channel [0; I] (tighter, same proof).
    gain_limits : optional (a1, a2) of Remark 4.1.
    """
    n, m, r = model.n_states, model.n_inputs, model.n_rules
    Q = weight("Q", Q, n)
    R = weight("R", R, m)
    Ar = hurwitz("A_r", Ar, n)
    x0 = np.asarray(x0, dtype=float).reshape(-1)
    xr0 = np.asarray(xr0, dtype=float).reshape(-1)
    if x0.size != n or xr0.size != n:
        raise ValueError(f"x0 and xr0 must have {n} entries, got {x0.size} and {xr0.size}")
    if not (np.isfinite(r_energy) and r_energy >= 0):
        raise ValueError(f"r_energy must be a non-negative number, got {r_energy!r}")
    if robust is None:
        robust = model.norm_bounded is not None
    if robust and model.norm_bounded is None:
        raise ValueError(f"Theorem 3.4 needs norm-bounded uncertainty; model {model.name!r} has none")
    if reference_channel not in ("thesis", "reference"):
        raise ValueError(f"reference_channel must be 'thesis' or 'reference', got {reference_channel!r}")
    theorem = "Theorem 3.4 (eq. 3.44-3.47)" if robust else "Theorem 3.2 (eq. 3.23-3.26)"
    eq_ii, eq_ij, eq_x0 = (("(3.45) phi_ii < 0", "(3.46) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", "(3.47)")
                           if robust else ("(3.24) phi_ii < 0", "(3.25) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", "(3.26)"))

    s = float(max(np.linalg.eigvalsh(Q)[-1], np.linalg.eigvalsh(R)[-1]))
    Sq, Sr = psd_sqrt(Q / s), psd_sqrt(R / s)
    Ax, Bx, T = tracking_augmentation(model, Ar)
    N = 2 * n
    D = T if reference_channel == "thesis" else T @ np.vstack([np.zeros((n, n)), np.eye(n)])
    xi0 = T @ np.concatenate([x0, xr0])

    prob = LMIProblem(theorem, margin=margin)
    Y = prob.sym("Y", N)
    X = [prob.var(f"X{j + 1}", (m, N)) for j in range(r)]
    g = prob.scalar("inv_a2")      # 1/a^2
    t = prob.scalar("a2_bound")    # t >= a^2
    alpha = prob.scalar("alpha")
    prob.lmi("Y > 0", "Y", Y, sense=">")
    # epigraph of the objective only (t >= a^2 = 1/g); the certificate uses a^2 = 1/g itself,
    # so this is a plain constraint, not one of the theorem's LMIs
    prob.constraint(cp.bmat([[t, 1.0], [1.0, g]]) >> 0)
    prob.lmi("1/a^2 > 0", "inv_a2", [[g]], sense=">")
    eps = epsilon_vars(prob, model, per_rule=True, eq="(3.45)") if robust else None
    Ie = np.hstack([np.eye(n), np.zeros((n, n))])
    DDt = D @ D.T

    def phi(i, j):
        H = he(Ax[i] @ Y + Bx[i] @ X[j]) + g * DDt
        rows = [[H], [Sq @ Ie @ Y, -np.eye(n)], [Sr @ X[j], None, -np.eye(m)]]
        if robust:
            with_uncertainty(rows, uncertainty_terms(model, i, n_aug=N, repeat_n1=True), eps[i], Y, X[j])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii=eq_ii, eq_ij=eq_ij,
                   pairs=model.rule_base.coactive_pairs())
    prob.lmi(f"{eq_x0} [[-alpha, x0'], [x0, -Y]] < 0", "x0", [[-alpha * np.ones((1, 1))], [xi0.reshape(-1, 1), -Y]], sense="<")
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits, eq="(4.79)-(4.80)")
    prob.minimize(alpha + t * r_energy)
    sol = prob.solve(solver)

    Yv = sol["Y"]
    Kxi = gains_from([sol[f"X{j + 1}"] for j in range(r)], Yv)
    K1 = Kxi[:, :, :n]
    K2 = Kxi[:, :, n:] - K1
    P_xi = s * np.linalg.inv(0.5 * (Yv + Yv.T))
    P = T.T @ P_xi @ T                                   # back to x_bar = (x, xr)
    a2 = s / float(sol["inv_a2"])
    alpha_v = s * float(sol["alpha"])
    xb0 = np.concatenate([x0, xr0])
    quad0 = float(xb0 @ P @ xb0)
    bound = {"kind": "J0", "value": alpha_v + a2 * r_energy, "alpha": alpha_v, "a2": a2, "a": float(np.sqrt(a2)),
             "x0_P_x0": quad0, "J0_tight": quad0 + a2 * r_energy, "r_energy": float(r_energy)}
    params = {"Q": Q, "R": R, "Ar": Ar, "x0": x0, "xr0": xr0, "relaxation": relaxation, "robust": robust,
              "reference_channel": reference_channel, "gain_limits": gain_limits, "cost_scale": s, "margin": margin}
    lyap = {"P": P, "Y_xi": Yv}
    if robust:
        lyap["eps"] = np.array([[float(e.value) for e in row] for row in eps])
    return DesignResult(theorem=theorem, method="guaranteed-cost", law="tracking_x", gains={"K1": K1, "K2": K2},
                        lyapunov=lyap, bound=bound, params=params, info=sol.info, report=sol.report, model=model)

