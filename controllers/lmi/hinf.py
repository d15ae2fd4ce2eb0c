"""Robust H-infinity design with a fixed (common) Lyapunov function.

* ``hinf_stabilize`` -- thesis Theorem 4.4 (eq. 4.34-4.35), for (4.33)
  xdot = sum mu_i ((A_i + dA_i) x + (B_i + dB_i) u + D_i w), y = sum mu_i C_i x, certifying
  int y'Qy <= gamma^2 int w'w from x(0) = 0 (4.32):

      Phi_ij = [[He(A_i Y + B_i W_j) + sum_l eps_l M_il M_il^T, *, *, *],
                [D_i^T,                  -gamma^2 I, *, *],
                [Q^(1/2) C_i Y,          0, -I, *],
                [N_i1l Y + N_i2l W_j,    0, 0, -eps_l I]]

  (the thesis's -Q^-1 block is written as Q^(1/2) C_i Y with -I; the eps_l M^T rows are
  Schur-complemented into the (1,1) block, and the printed "N_i11^T + W_j^T N_i21^T" is read
  as N_i11 Y + N_i21 W_j, the only form the proof in Appendix A gives).
* ``hinf_tracking`` -- thesis Theorem 4.6 (eq. 4.55-4.56) for the reference model
  xr' = A_r xr + D_r r (4.48) and u = sum mu_j (K1_j e + K2_j xr) (4.52), certifying
  int e'Qe <= rho^2 int (w'w + r'r) from zero initial state (4.50).  In x_tilde = (e, xr),
  w_tilde = (w, r): A_tilde_i = [[A_i, A_i - A_r], [0, A_r]], B_tilde_i = [B_i; 0],
  D_tilde_i = [[D_i, -D_r], [0, D_r]], dA_tilde_i = [[dA_i, dA_i], [0, 0]] (eq. 4.54), and

      Phi_ij = [[He(A_tilde_i Y + B_tilde_i X_j) + sum_l eps_il M_bar M_bar^T, *, *, *],
                [D_tilde_i^T, -rho^2 I, *, *], [Q^(1/2) [I 0] Y, 0, -I, *],
                [N1_il [Y11 + Y21, Y21^T + Y22] + N2_il X_j, 0, 0, -eps_il I]],

  the printed A11_ij/A21_ij/A31_ij blocks with X_j = [X1_j, X2_j].

Both minimize gamma^2 (rho^2) unless a value is given, and take the gain limits of
Remark 4.1 (eq. 4.77-4.78 / 4.79-4.80), which the thesis uses with a1 = 0.001, a2 = 100
(Sec. 4.5.1) and a1 = 0.001, a2 = 10 (Sec. 4.5.2).
"""
from __future__ import annotations

import numpy as np

from tsfuzzy.models.ts_model import TSModel

from .blocks import (epsilon_names, epsilon_vars, gain_limit, hurwitz, model_terms, psd_sqrt,
                     tracking_augmentation, uncertain_phi, weight)
from .core import LMIProblem, assemble, he, problem_scale
from .relax import UNCERTAINTY_PAIRS, add_double_sum
from .result import DesignResult, finish

__all__ = ["hinf_stabilize", "hinf_tracking"]


def _with_gain_norm(res):
    """Adds max_j ||K_j||_2 (K_j = [K1_j, K2_j] for tracking) to the bound: a minimum level that
    needs unbounded gain (the singular problems, where the engine brackets the infimum by
    bisection on the level, status "bisection") is reached with a large gain, reported beside
    the level."""
    K = res.gains["K"] if "K" in res.gains else np.concatenate([res.gains["K1"], res.gains["K2"]], axis=2)
    res.bound["gain_norm"] = float(max(np.linalg.norm(k, 2) for k in K))
    return res


def _pairs_arg(value) -> None:
    if value not in UNCERTAINTY_PAIRS:
        raise ValueError(f"uncertainty_pairs must be one of {UNCERTAINTY_PAIRS}, got {value!r}")


def _pairs_param(robust: bool, value: str) -> dict:
    """``params`` entry of the pair form, for robust designs only (nominal design files unchanged)."""
    return {"uncertainty_pairs": value} if robust else {}


def _level(name, value):
    if value is None:
        return None
    v = float(value)
    if not v > 0:
        raise ValueError(f"{name} must be positive, got {value!r}")
    return v


def hinf_stabilize(model: TSModel, Q=1.0, *, gamma2: float | None = None, robust: bool | None = None,
                   relaxation: str = "tuan", gain_limits=None, solver: str = "auto",
                   margin: float = 1e-6, uncertainty_pairs: str = "sound") -> DesignResult:
    """Theorem 4.4: robust H-infinity stabilization, minimum gamma^2 unless ``gamma2`` is given.
    ``uncertainty_pairs``: "sound" (default) or the printed pair form "thesis" (relax.add_double_sum)."""
    _pairs_arg(uncertainty_pairs)
    if model.D is None:
        raise ValueError(f"H-infinity design needs disturbance matrices D_i; model {model.name!r} has none")
    if model.C is None:
        raise ValueError(f"H-infinity design needs output matrices C_i; model {model.name!r} has none")
    gamma2 = _level("gamma2", gamma2)
    robust = model_terms(model, "Theorem 4.4 (eq. 4.34-4.35)", robust=robust)
    n, m, r, nw, q = model.n_states, model.n_inputs, model.n_rules, model.n_disturbances, model.C.shape[1]
    Q = weight("Q", Q, q)
    Sq = psd_sqrt(Q)
    theorem = "Theorem 4.4 (eq. 4.34-4.35)"
    if robust and uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    prob = LMIProblem(theorem, scale=problem_scale(model), margin=margin)
    Y = prob.sym("Y", n)
    W = [prob.var(f"X{j + 1}", (m, n)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    g2 = prob.scalar("gamma2") if gamma2 is None else gamma2
    eps = epsilon_vars(prob, model, per_rule=False, eq="(4.34)") if robust else []

    def phi(i, j):
        H = he(model.A[i] @ Y + model.B[i] @ W[j])
        rows = [[H], [model.D[i].T, -g2 * np.eye(nw)], [Sq @ model.C[i] @ Y, None, -np.eye(q)]]
        if robust:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            return uncertain_phi(rows, model, i, eps, Y, W[j])
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="(4.34) phi_ii < 0",
                   eq_ij="(4.35) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", pairs=model.rule_base.coactive_pairs(),
                   uncertainty_pairs=uncertainty_pairs)
    if gain_limits is not None:
        gain_limit(prob, Y, W, *gain_limits, eq="(4.77)-(4.78)")
    if gamma2 is None:
        prob.lmi("gamma^2 > 0", "gamma2", [[g2]], sense=">")
        prob.minimize(g2)
    sol = prob.solve(solver)
    g2v = float(sol["gamma2"]) if gamma2 is None else gamma2
    return _with_gain_norm(finish(sol, model, theorem=theorem, method="hinf",
                  bound={"kind": "gamma2", "value": g2v, "minimized": gamma2 is None, "search": sol.info.status},
                  params={"Q": Q, "gamma2": gamma2, "robust": robust, "relaxation": relaxation,
                          "gain_limits": gain_limits, **_pairs_param(robust, uncertainty_pairs)},
                  eps=epsilon_names(model, False) if robust else []))


def hinf_tracking(model: TSModel, Ar, Q, *, Dr=None, rho2: float | None = None, robust: bool | None = None,
                  relaxation: str = "tuan", gain_limits=None, solver: str = "auto",
                  margin: float = 1e-6, uncertainty_pairs: str = "sound", feedforward: bool = False,
                  reference=None, xr0=None, t_final: float | None = None) -> DesignResult:
    """Theorem 4.6: robust H-infinity tracking (fixed Lyapunov), minimum rho^2 unless given.
    ``uncertainty_pairs``: "sound" (default) or the printed pair form "thesis" (relax.add_double_sum).

    ``feedforward``: the two-DOF law u = sum mu_j K_j e + u_ff with the model-matching feed-forward
    (an addition, ``lmi.feedforward``): Theorem 4.4 on the error system, int e'Qe <= rho^2 int w'w
    from e(0) = 0 (r is cancelled); ``reference``, ``xr0``, ``t_final`` give the feed-forward budget.

    Returns
    -------
    DesignResult: law ``tracking_e`` (eq. 4.52; ``two_dof`` with ``feedforward``), bound of kind
    ``"rho2"`` (minimum rho^2 or the given level).
    """
    _pairs_arg(uncertainty_pairs)
    if feedforward:
        from .feedforward import check_matched, error_output_model, with_feedforward

        check_matched(model, Ar, Dr, "Theorem 4.6 with the feed-forward")
        if model.D is None:
            raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {model.name!r} has none")
        base = hinf_stabilize(error_output_model(model), Q, gamma2=rho2, robust=robust, relaxation=relaxation,
                              gain_limits=gain_limits, solver=solver, margin=margin,
                              uncertainty_pairs=uncertainty_pairs)
        base.bound["kind"] = "rho2"
        d = with_feedforward(base, model, Ar, reference=reference, Dr=Dr, xr0=xr0, t_final=t_final)
        d.method = "hinf-tracking"
        return d
    if model.D is None:
        raise ValueError(f"H-infinity tracking needs disturbance matrices D_i; model {model.name!r} has none")
    rho2 = _level("rho2", rho2)
    robust = model_terms(model, "Theorem 4.6 (eq. 4.55-4.56)", robust=robust)
    n, m, r, nw = model.n_states, model.n_inputs, model.n_rules, model.n_disturbances
    Ar = hurwitz("A_r", Ar, n)
    Dr = np.eye(n) if Dr is None else np.atleast_2d(np.asarray(Dr, dtype=float))
    if Dr.shape[0] != n:
        raise ValueError(f"D_r must have {n} rows, got shape {Dr.shape}")
    nr = Dr.shape[1]
    Q = weight("Q", Q, n)
    Sq = psd_sqrt(Q)
    Ax, Bx, _ = tracking_augmentation(model, Ar)
    N = 2 * n
    Dx = np.zeros((r, N, nw + nr))
    Dx[:, :n, :nw] = model.D
    Dx[:, :n, nw:] = -Dr
    Dx[:, n:, nw:] = Dr
    theorem = "Theorem 4.6 (eq. 4.55-4.56)"
    if robust and uncertainty_pairs == "thesis":
        theorem += ", printed pair form"
    prob = LMIProblem(theorem, scale=problem_scale(model, Ar), margin=margin)
    Y = prob.sym("Y", N)
    X = [prob.var(f"X{j + 1}", (m, N)) for j in range(r)]
    prob.lmi("Y > 0", "Y", Y, sense=">")
    p2 = prob.scalar("rho2") if rho2 is None else rho2
    eps = epsilon_vars(prob, model, per_rule=True, eq="(4.55)") if robust else None
    Ie = np.hstack([np.eye(n), np.zeros((n, n))])

    def phi(i, j):
        H = he(Ax[i] @ Y + Bx[i] @ X[j])
        rows = [[H], [Dx[i].T, -p2 * np.eye(nw + nr)], [Sq @ Ie @ Y, None, -np.eye(n)]]
        if robust:   # S-procedure rows kept per (i, j) in the pair conditions (relax.add_double_sum)
            return uncertain_phi(rows, model, i, eps[i], Y, X[j], n_aug=N, repeat_n1=True)
        return assemble(rows)

    add_double_sum(prob, r, phi, relaxation=relaxation, eq_ii="(4.55) phi_ii < 0",
                   eq_ij="(4.56) phi_ii/(r-1) + (phi_ij + phi_ji)/2 < 0", pairs=model.rule_base.coactive_pairs(),
                   uncertainty_pairs=uncertainty_pairs)
    if gain_limits is not None:
        gain_limit(prob, Y, X, *gain_limits, eq="(4.79)-(4.80)")
    if rho2 is None:
        prob.lmi("rho^2 > 0", "rho2", [[p2]], sense=">")
        prob.minimize(p2)
    sol = prob.solve(solver)
    p2v = float(sol["rho2"]) if rho2 is None else rho2
    return _with_gain_norm(finish(sol, model, theorem=theorem, method="hinf-tracking", law="tracking_e",
                  coords="e_xr", bound={"kind": "rho2", "value": p2v, "minimized": rho2 is None,
                                        "search": sol.info.status},
                  params={"Q": Q, "Ar": Ar, "Dr": Dr, "rho2": rho2, "robust": robust,
                          "relaxation": relaxation, "gain_limits": gain_limits,
                          **_pairs_param(robust, uncertainty_pairs)},
                  eps=epsilon_names(model, True) if robust else None))


# ------------------------------------------------------------------ design records (lmi.registry)
from .registry import COMMON, Theorem, register  # noqa: E402


def _q_weight(inp):
    return 1.0 if inp.get("Q") is None else inp.get("Q")


def _tracking_call(inp):
    ref, n = inp.reference, inp.model.n_states
    kw = {**inp.common(), **inp.kwargs("rho2")}
    if inp.get("feedforward"):
        Dr = ref.input_matrix()
        r = ref.signal()
        kw.update(feedforward=True, reference=None if r is None else (lambda t: r(t)), xr0=ref.initial(inp.get("xr0")),
                  t_final=inp.get("tf"))
        return hinf_tracking(inp.model, ref.A_r, np.eye(n) if inp.get("Q") is None else inp.get("Q"),
                             Dr=None if ref.D_r is None else Dr, **kw)
    return hinf_tracking(inp.model, ref.A_r, np.eye(n) if inp.get("Q") is None else inp.get("Q"),
                         Dr=ref.input_matrix(), **kw)


register(Theorem(
    method="hinf", function=hinf_stabilize, bound="gamma2", law="regulation",
    cite="thesis Thm 4.4 (eq. 4.34-4.35)", summary="robust H-infinity stabilization, min gamma^2 (or --gamma2)",
    flags=("Q", "gamma2", *COMMON), output_sized=("Q",),
    call=lambda inp: hinf_stabilize(inp.model, _q_weight(inp), **inp.common(), **inp.kwargs("gamma2"))))
register(Theorem(
    method="hinf-tracking", function=hinf_tracking, bound="rho2", law="tracking_e",
    cite="thesis Thm 4.6 (eq. 4.55-4.56); the feed-forward form: an addition",
    summary="robust H-infinity tracking, min rho^2 (or --rho2); D_r from the preset's non-zero channels",
    flags=("Q", "rho2", "feedforward", "xr0", "tf", *COMMON), needs=("reference",), call=_tracking_call))
