"""Seed 002: fuzzy-observer-based H-infinity reference tracking on the fuzzy-spatial model.

The observer (18) and controller (19)-(20) gains of the nerve fibre's fuzzy-spatial model
(``models.plants.nerve_hh``, two rules) by alternating two LMIs of the Theorem 4 condition (31)
(:func:`observer_hinf_tracking`), the condition (22) evaluated at given memberships
(:func:`tracking_condition`), and the design as a file-able record (:class:`SpatialDesign`,
:func:`design_nerve_fibre`).  The fuzzy-observer PDC of thesis Ch. 1 is :mod:`controllers.lmi.observer`.
"""
from __future__ import annotations

import numpy as np

from .core import LMIProblem


def _diag_var(prob: LMIProblem, name: str, N: int):
    E = np.eye(N)
    return sum(prob.scalar(f"{name}_{j + 1}") * np.outer(E[j], E[j]) for j in range(N))


def _split_blocks(sm, K, G):
    """Eq. (22) split by the memberships (two rules): mu_1 = (1 + d)/2, mu_2 = (1 - d)/2 per node for
    y (d) and for yhat (dh), D = diag over nodes (in all three sub-blocks of [y_R, y, e]):

        A(mu, muhat) = A_mid + D_d A_d + D_dh A_L + A_R D_dh,   B_v(muhat) = B_mid + D_dh B_dh

    A_mid: eq. (22) at mu = muhat = 1/2; A_d: the model A(mu) in the y and e rows (Psi_22, Psi_32);
    A_L: -A(muhat) of Psi_32 and A(muhat) + G(muhat) C of Psi_33 (observer); A_R: B K(muhat) of
    Psi_21..23 (controller, memberships on the right); B_dh: G(muhat) D_n.  K, G: per-rule lists
    (numpy or expressions)."""
    N = sm.N
    Z = np.zeros((N, N))
    I = np.eye(N)
    a1, a2 = float(sm.A_local[0]), float(sm.A_local[1])
    am, ah = 0.5 * (a1 + a2), 0.5 * (a1 - a2)
    Km, Kh = 0.5 * (K[0] + K[1]), 0.5 * (K[0] - K[1])
    Gm, Gh = 0.5 * (G[0] + G[1]), 0.5 * (G[0] - G[1])
    BKm, BKh = sm.B @ Km, sm.B @ Kh
    A_mid = _vstack([np.hstack([sm.A_R, Z, Z]),
                     _hstack([-BKm, am * I + sm.T + BKm, -BKm]),
                     _hstack([Z, Z, am * I + sm.T + Gm @ sm.C])])
    zr = np.zeros((N, 3 * N))
    A_d = np.vstack([zr, np.hstack([Z, ah * I, Z]), np.hstack([Z, ah * I, Z])])
    A_L = _vstack([zr, zr, _hstack([Z, -ah * I, ah * I + Gh @ sm.C])])
    A_R = _vstack([zr, _hstack([-BKh, BKh, -BKh]), zr])
    nr, nd, nn = sm.B_R.shape[1], sm.Bd.shape[1], sm.Dn.shape[1]
    B_mid = _vstack([np.hstack([sm.B_R, np.zeros((N, nd + nn))]),
                     np.hstack([np.zeros((N, nr)), sm.Bd, np.zeros((N, nn))]),
                     _hstack([np.zeros((N, nr)), sm.Bd, Gm @ sm.Dn])])
    B_dh = _vstack([np.zeros((2 * N, nr + nd + nn)), _hstack([np.zeros((N, nr + nd)), Gh @ sm.Dn])])
    return A_mid, A_d, A_L, A_R, B_mid, B_dh


def _is_expr(v) -> bool:
    return not isinstance(v, np.ndarray)


def _hstack(parts):
    if not any(_is_expr(p) for p in parts):
        return np.hstack(parts)
    cols = [p.shape[1] for p in parts]
    out = 0
    c0 = 0
    for p, c in zip(parts, cols):
        S = np.zeros((c, sum(cols)))
        S[:, c0:c0 + c] = np.eye(c)
        out = out + p @ S
        c0 += c
    return out


def _vstack(parts):
    if not any(_is_expr(p) for p in parts):
        return np.vstack(parts)
    rows = [p.shape[0] for p in parts]
    out = 0
    r0 = 0
    for p, r in zip(parts, rows):
        S = np.zeros((sum(rows), r))
        S[r0:r0 + r, :] = np.eye(r)
        out = out + S @ p
        r0 += r
    return out


def _tracking_lmi(prob, sm, P, K, G, xi, rho2, R1, R2, X1, X2, Q=None):
    """Eq. (27) for every node-wise membership (mu, muhat), as one LMI.

    With the split of ``_split_blocks`` and P commuting with the diagonal D (structure (28)),
    Pi(mu, muhat) = Pi_mid + He(F_d D_d E') + He(F_dh D_dh E'), F_d = [A_d' P; 0],
    F_dh = [A_L' P + P A_R; (P B_dh)'] -- affine in the node-wise d, dh in [-1, 1] (the role of
    Lemma 3's lifting: no products of memberships remain).  Young's inequality with diagonal
    X > 0 (commuting with D, D^2 <= I): He(F D E') <= F X^-1 F' + E X E'.  So
    [[Pi_mid + E (X1 + X2) E', F_d, F_dh], [F_d', -X1, 0], [F_dh', 0, -X2]] < 0 implies (27) for all
    memberships; it stands in for the seed's relaxed matrices Xi (Lemma 3) and the bounding of
    Lemma 5 / Theorem 5.  Rows: [ybar (3N), v, P (1/rho^2 term), P (1/xi term), R, w_d, w_dh].

    State delay (``Q`` given): Theta_11 gains +Q, a row block ybar(t - tau) with
    A_tau(mu, muhat)' P and xi Sigma_tau - Q is inserted after ybar (eq. (27)); A_tau(mu, muhat) =
    diag(0, mu (x) A_tau,i1, muhat (x) A_tau,i2) splits like A (left-multiplied memberships), so F_d
    and F_dh gain the rows A_tau,d' P and A_tau,dh' P."""
    N = sm.N
    n3 = 3 * N
    A_mid, A_d, A_L, A_R, B_mid, B_dh = _split_blocks(sm, K, G)
    nv = B_mid.shape[1]
    Sigma = np.zeros((n3, n3))
    Sigma[N:2 * N, N:2 * N] = 2.0 * sm.sigma ** 2 * np.eye(N)
    R = _weights(sm, R1, R2)
    PA = P @ A_mid
    yy = PA + PA.T + xi * Sigma + X1 + X2
    Fd = (P @ A_d).T                     # He(P D_d A_d) = He((P A_d)' D_d)... with D P = P D
    Fdh = (P @ A_L).T + P @ A_R
    Fdh_v = (P @ B_dh).T                 # v rows of F_dh
    if Q is None:
        return [[yy],
                [(P @ B_mid).T, -rho2 * np.eye(nv)],
                [P, None, -rho2 * np.eye(n3)],
                [P, None, None, -xi * np.eye(n3)],
                [R, None, None, None, -np.eye(R.shape[0])],
                [Fd.T, None, None, None, None, -X1],
                [Fdh.T, Fdh_v.T, None, None, None, None, -X2]]
    Tm, Td, Tdh = _delay_split(sm)
    Sig_t = np.zeros((n3, n3))
    Sig_t[N:2 * N, N:2 * N] = 2.0 * sm.sigma_tau ** 2 * np.eye(N)
    return [[yy + Q],
            [(P @ Tm).T, xi * Sig_t - Q],
            [(P @ B_mid).T, None, -rho2 * np.eye(nv)],
            [P, None, None, -rho2 * np.eye(n3)],
            [P, None, None, None, -xi * np.eye(n3)],
            [R, None, None, None, None, -np.eye(R.shape[0])],
            [Fd.T, P @ Td, None, None, None, None, -X1],
            [Fdh.T, P @ Tdh, Fdh_v.T, None, None, None, None, -X2]]


def _delay_split(sm):
    """A_tau(mu, muhat) = T_mid + D_d T_d + D_dh T_dh (two rules, memberships as in _split_blocks)."""
    N = sm.N
    Z = np.zeros((N, N))
    I = np.eye(N)
    t1, t2 = float(sm.A_delay[0]), float(sm.A_delay[1])
    tm, th = 0.5 * (t1 + t2), 0.5 * (t1 - t2)
    Tm = np.block([[Z, Z, Z], [Z, tm * I, Z], [Z, Z, tm * I]])
    Td = np.block([[Z, Z, Z], [Z, th * I, Z], [Z, Z, Z]])
    Tdh = np.block([[Z, Z, Z], [Z, Z, Z], [Z, Z, th * I]])
    return Tm, Td, Tdh


def _weights(sm, R1, R2) -> np.ndarray:
    """R of eq. (24) with the Riemann weights of Remark 6: ||R ybar||^2 = sum_j (R1^2 (y_R - y)_j^2 +
    R2^2 e_j^2) dx."""
    N = sm.N
    R = np.zeros((2 * N, 3 * N))
    w = np.sqrt(sm.dx)
    R[:N, :N] = R1 * w * np.eye(N)
    R[:N, N:2 * N] = -R1 * w * np.eye(N)
    R[N:, 2 * N:] = R2 * w * np.eye(N)
    return R


def _sym_P(prob, N, name="P"):
    P11, P12, P22, P33 = (_diag_var(prob, f"{name}{ab}", N) for ab in ("11", "12", "22", "33"))
    Z = np.zeros((N, N))
    return _vstack([_hstack([P11, P12, Z]), _hstack([P12, P22, Z]), _hstack([Z, Z, P33])])


def _tracking_step(sm, *, P=None, K=None, G=None, R1=1.0, R2=1.0, margin=1e-7, solver="auto",
                   gain_bound=None):
    """One LMI of the alternation: either P (and xi, rho^2) for fixed gains, or the gains for fixed P."""
    N, M = sm.N, len(sm.A_local)
    p, q = sm.B.shape[1], sm.C.shape[0]
    scale = float(max(1.0, np.linalg.norm(sm.T, 2), np.abs(sm.A_local).max()))
    step = "P" if P is None else "gains"
    prob = LMIProblem(f"Seed 002 Thm 4 (eq. 31) by alternation: {step} step", scale=scale, margin=margin)
    xi = prob.scalar("xi")
    rho2 = prob.scalar("rho2")
    prob.lmi("xi > 0", "xi", [[xi]], sense=">")
    if P is None:
        Pv = _sym_P(prob, N)
        prob.lmi("P > 0 (28)", "P", Pv - 1e-6 * np.eye(3 * N), sense=">=")
        prob.lmi("trace(P) <= 3N (normalization)", "trace",
                 3 * N - sum(np.eye(3 * N)[:, k:k + 1].T @ Pv @ np.eye(3 * N)[:, k:k + 1] for k in range(3 * N)),
                 sense=">=")
        Kv, Gv = K, G
    else:
        Pv = P
        Kv = [prob.var(f"K{i + 1}", (p, N)) for i in range(M)]
        Gv = [prob.var(f"G{i + 1}", (N, q)) for i in range(M)]
        if gain_bound is not None:
            for i in range(M):
                prob.lmi("||K_i|| <= gain_bound", f"i={i + 1}",
                         [[gain_bound * np.eye(p)], [Kv[i].T, gain_bound * np.eye(N)]], sense=">=")
                prob.lmi("||G_i|| <= gain_bound", f"i={i + 1}",
                         [[gain_bound * np.eye(N)], [Gv[i].T, gain_bound * np.eye(q)]], sense=">=")
    X1 = _diag_var(prob, "Xd", 3 * N)
    X2 = _diag_var(prob, "Xdh", 3 * N)
    prob.lmi("X > 0 (membership relaxation)", "X_d", X1, sense=">")
    prob.lmi("X > 0 (membership relaxation)", "X_dh", X2, sense=">")
    Q = None
    if np.any(np.asarray(sm.A_delay) != 0):
        Q = _sym_P(prob, N, name="Q")
        prob.lmi("Q > 0 (28)", "Q", Q, sense=">")
    blocks = _tracking_lmi(prob, sm, Pv, Kv, Gv, xi, rho2, R1, R2, X1, X2, Q)
    prob.lmi("(27) for all node-wise memberships (Lemma 3 + Young relaxation)", "all", blocks, sense="<")
    prob.minimize(rho2)
    sol = prob.solve(solver)
    if Q is not None:
        sol.values["Q_matrix"] = _value_P(sol, N, name="Q")
    if P is None:
        Pn = _value_P(sol, N)
        return Pn, K, G, float(sol["xi"]), float(sol["rho2"]), sol
    return P, [sol[f"K{i + 1}"] for i in range(M)], [sol[f"G{i + 1}"] for i in range(M)], float(sol["xi"]), \
        float(sol["rho2"]), sol


def _value_P(sol, N, name="P"):
    d = {ab: np.diag([float(sol[f"{name}{ab}_{j + 1}"]) for j in range(N)]) for ab in ("11", "12", "22", "33")}
    Z = np.zeros((N, N))
    return np.block([[d["11"], d["12"], Z], [d["12"], d["22"], Z], [Z, Z, d["33"]]])


def tracking_condition(sm, P, K, G, xi, rho2, mu, muhat, R1=1.0, R2=1.0, Q=None) -> float:
    """lambda_max of Theorem 3's matrix (27) built directly from eq. (22) at node-wise memberships
    mu (of y) and muhat (of yhat), (N, 2) each: the independent numpy check of the design.  (The
    (1/rho^2 + 1/xi) P P term is added as a matrix, not by a Schur complement.)"""
    N = sm.N
    Z = np.zeros((N, N))
    Amu = np.diag(mu @ sm.A_local)
    Ahat = np.diag(muhat @ sm.A_local)
    Kmu = sum(K[i] @ np.diag(muhat[:, i]) for i in range(2))
    Gmu = sum(np.diag(muhat[:, i]) @ G[i] for i in range(2))
    BK = sm.B @ Kmu
    A = np.block([[sm.A_R, Z, Z], [-BK, Amu + sm.T + BK, -BK], [Z, Amu - Ahat, Ahat + sm.T + Gmu @ sm.C]])
    nr, nd, nn = sm.B_R.shape[1], sm.Bd.shape[1], sm.Dn.shape[1]
    Bv = np.block([[sm.B_R, np.zeros((N, nd)), np.zeros((N, nn))],
                   [np.zeros((N, nr)), sm.Bd, np.zeros((N, nn))],
                   [np.zeros((N, nr)), sm.Bd, Gmu @ sm.Dn]])
    n3 = 3 * N
    Sigma = np.zeros((n3, n3))
    Sigma[N:2 * N, N:2 * N] = 2 * sm.sigma ** 2 * np.eye(N)
    R = _weights(sm, R1, R2)
    Th = A.T @ P + P @ A + (1 / rho2 + 1 / xi) * P @ P + xi * Sigma + R.T @ R
    if Q is None:
        Pi = np.block([[Th, P @ Bv], [Bv.T @ P, -rho2 * np.eye(Bv.shape[1])]])
    else:
        At = np.block([[Z, Z, Z], [Z, np.diag(mu @ sm.A_delay), Z], [Z, Z, np.diag(muhat @ sm.A_delay)]])
        St = np.zeros((n3, n3))
        St[N:2 * N, N:2 * N] = 2 * sm.sigma_tau ** 2 * np.eye(N)
        nv = Bv.shape[1]
        Pi = np.block([[Th + Q, P @ At, P @ Bv], [At.T @ P, xi * St - Q, np.zeros((n3, nv))],
                       [Bv.T @ P, np.zeros((nv, n3)), -rho2 * np.eye(nv)]])
    return float(np.linalg.eigvalsh(0.5 * (Pi + Pi.T))[-1])


def observer_hinf_tracking(sm, *, R1: float = 1.0, R2: float = 1.0, iterations: int = 20, rel_tol: float = 1e-3,
                           k0: float = 100.0, gain_bound: float | None = None, solver: str = "auto",
                           margin: float = 1e-7):
    """Seed 002 Theorems 3-4, eq. (22)-(31): fuzzy observer (18) and controller (19)-(20) gains for the
    fuzzy-spatial model ``sm`` (``models.plants.nerve_hh.SpatialModel``), minimizing rho (37).

    The matrix inequality (27) is bilinear in (P, K_i, G_i).  The seed reduces it to the LMI (36)
    (Theorem 5) by the bounding of Lemma 5; this function solves the same Theorem 4 condition
    (31) -- for every node-wise membership, through the affine split of ``_tracking_lmi`` and a
    Young relaxation in place of Lemma 3's relaxed matrices -- by alternating two LMIs: P (with
    xi, rho^2) for fixed gains and the gains (with xi, rho^2) for fixed P, each minimizing rho^2,
    from the collocated high-gain point K_i = -k0 B', G_i = -k0 C' (``k0 = 0``: open loop; the fibre
    is open-loop stable, so every k0 >= 0 is a feasible start).  rho^2 never increases along the
    iterations (each LMI contains the previous point).
    P has the block structure of (28) with P_22 free (a superset of (28), which ties P_22 = P_11).
    A state delay (A_tau,i != 0, Lyapunov-Krasovskii term Q of eq. (26)) adds its blocks
    (``_tracking_lmi``); the nerve example has none (A_tau,i = 0, sigma_tau = 0), so Q drops out.

    Returns a dict: K (M, p, N), G (M, N, q), P, xi, rho (= sqrt(rho^2)), history of rho, solver infos.
    """
    M = len(sm.A_local)
    if len(sm.A_local) != 2:
        raise ValueError(f"observer_hinf_tracking handles the two-rule model of seed 002, got {len(sm.A_local)} rules")
    if not k0 >= 0:
        raise ValueError(f"k0 must be >= 0, got {k0!r}")
    K = [-k0 * sm.B.T for _ in range(M)]
    G = [-k0 * sm.C.T for _ in range(M)]
    P, _, _, xi, rho2, sol = _tracking_step(sm, K=K, G=G, R1=R1, R2=R2, solver=solver, margin=margin)
    hist = [{"step": "P", "rho": float(np.sqrt(rho2)), "xi": xi}]
    infos = [sol.info]
    for it in range(iterations):
        P, K, G, xi, r_g, sol = _tracking_step(sm, P=P, R1=R1, R2=R2, solver=solver, margin=margin,
                                               gain_bound=gain_bound)
        hist.append({"step": "gains", "rho": float(np.sqrt(r_g)), "xi": xi})
        infos.append(sol.info)
        P, _, _, xi, r_p, sol = _tracking_step(sm, K=K, G=G, R1=R1, R2=R2, solver=solver, margin=margin)
        hist.append({"step": "P", "rho": float(np.sqrt(r_p)), "xi": xi})
        infos.append(sol.info)
        done = rho2 - r_p <= rel_tol * rho2
        rho2 = r_p
        if done:
            break
    return {"K": np.stack(K), "G": np.stack(G), "P": P, "xi": xi, "rho": float(np.sqrt(rho2)), "rho2": rho2,
            "Q": sol.values.get("Q_matrix"), "history": hist, "infos": infos, "report": sol.report}


SPATIAL_DESIGN_FORMAT = "tsfuzzy-spatial-design/1"


class SpatialDesign(dict):
    """The result of ``observer_hinf_tracking`` as a file-able record (a dict with a summary).

    Keys: K (M, p, N), G (M, N, q), P, xi, rho, rho2, history; ``spatial_params`` (the
    ``NerveHHParams`` fields of the design grid), ``A_local``, ``sigma`` rebuild the model."""

    def summary(self) -> str:
        h = ", ".join(f"{x['rho']:.4g}" for x in self.get("history", []))
        return (f"Seed 002 observer-based H-inf tracking (eq. 22-31, alternating LMIs) on a {self['grid']}-node grid, "
                f"A_i = {np.round(self['A_local'], 4).tolist()}, sigma = {self['sigma']:.3g}\n"
                f"  certificate: rho = {self['rho']:.6g} (rho^2 = {self['rho2']:.6g}), xi = {self['xi']:.4g}\n"
                f"  rho along the alternation: {h}")

    def to_dict(self) -> dict:
        keep = ("K", "G", "P", "xi", "rho", "rho2", "history", "spatial_params", "A_local", "sigma", "grid")
        out = {"format": SPATIAL_DESIGN_FORMAT}
        for k in keep:
            v = self.get(k)
            out[k] = v.tolist() if isinstance(v, np.ndarray) else v
        return out

    @classmethod
    def from_dict(cls, d) -> "SpatialDesign":
        if not isinstance(d, dict) or d.get("format") != SPATIAL_DESIGN_FORMAT:
            raise ValueError(f"not a spatial design file (format {d.get('format') if isinstance(d, dict) else None!r}, "
                             f"expected {SPATIAL_DESIGN_FORMAT!r})")
        out = cls(d)
        for k in ("K", "G", "P", "A_local"):
            out[k] = np.asarray(d[k], dtype=float)
        return out

    def spatial_model(self):
        from tsfuzzy.models.plants.nerve_hh import NerveHHParams, spatial_model
        p = dict(self["spatial_params"])
        for k in ("sensors", "actuators", "disturbance", "noise_map", "y_range"):
            if k in p:
                p[k] = tuple(p[k])
        sm = spatial_model(NerveHHParams(**p), A_local=self["A_local"])
        sm.sigma = float(self["sigma"])
        return sm


def design_nerve_fibre(*, grid: int = 10, model: str = "printed", iterations: int = 3, k0: float = 20.0,
                       gain_bound: float | None = 200.0, solver: str = "auto") -> SpatialDesign:
    """Seed 002 Sec. V: the observer-based H-infinity tracking design on the nerve fibre.

    Builds the fuzzy-spatial model of the Hodgkin-Huxley fibre on a ``grid``-node discretization
    (``models.plants.nerve_hh.spatial_model``) and solves Theorems 3-4 (eq. 22-31) with
    :func:`observer_hinf_tracking`, minimizing rho (37) by alternating LMIs.

    Parameters
    ----------
    grid : int, optional
        Number of spatial nodes N of the discretization (the seed's Fig. 3 uses 10).
    model : {"printed", "secant"}, optional
        "printed": A_1 = -0.8089, A_2 = -2.6473 and sigma = 1.67e-2 as printed; "secant": the
        secants of the printed f at -5 and 30 mV with their Theorem 1 approximation bound.
    iterations : int, optional
        Alternations of the two LMIs (P for fixed gains, gains for fixed P); rho never increases.
    k0 : float, optional
        The collocated high-gain start K_i = -k0 B', G_i = -k0 C' (>= 0; the fibre is open-loop
        stable, so every k0 >= 0 is feasible).
    gain_bound : float, optional
        Bound on the gains' norms during the alternation (None: unbounded).
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route (default the engine's, "auto": the IPM first; at N = 10 its per-variable Schur
        formula for the 174-row closed-loop LMI makes the design 14 s against Clarabel's 57 s).

    Returns
    -------
    SpatialDesign
        A dict record (not a DesignResult: the fibre's gains are node-wise, eq. 18-20) with ``K``
        (M, p, N), ``G`` (M, N, q), ``P``, ``xi``, ``rho`` and ``rho2`` (the certified H-infinity
        level of eq. 37), ``history`` (rho per iteration), ``report`` (the numpy check), and
        ``spatial_params``, ``A_local``, ``sigma``, ``grid`` that rebuild the model.

    Raises
    ------
    ValueError
        An unknown ``model``, ``k0 < 0``.

    Examples
    --------
    >>> from tsfuzzy.controllers.lmi import design_nerve_fibre
    >>> d = design_nerve_fibre(grid=3, iterations=1)
    >>> d["grid"], d["K"].shape[0], bool(d["rho"] > 0)
    (3, 2, True)
    """
    import dataclasses as _dc

    from tsfuzzy.models.plants.nerve_hh import NerveHHParams, spatial_model
    from tsfuzzy.models.printed.seed002 import PRINTED
    if model not in ("printed", "secant"):
        raise ValueError(f"model must be 'printed' or 'secant', got {model!r}")
    p = NerveHHParams(n_grid=grid)
    if model == "printed":
        sm = spatial_model(p, A_local=[PRINTED["A1"], PRINTED["A2"]])
        sm.sigma = PRINTED["sigma"]
    else:
        sm = spatial_model(p)
    d = observer_hinf_tracking(sm, iterations=iterations, k0=k0, gain_bound=gain_bound, solver=solver)
    out = SpatialDesign(d)
    out.update(spatial_params=_dc.asdict(p), A_local=np.asarray(sm.A_local), sigma=float(sm.sigma), grid=sm.N)
    return out


# ------------------------------------------------------------------ design records (lmi.registry)
from .registry import Theorem, register  # noqa: E402


def _nerve_call(inp):
    if inp.get("grid") < 3:
        raise ValueError(f"--grid must be at least 3 nodes, got {inp.get('grid')}")
    return design_nerve_fibre(grid=inp.get("grid"), model=inp.get("fibre_model"), iterations=inp.get("iterations"),
                              solver=inp.get("solver"))


register(Theorem(
    method="observer-hinf-tracking", function=design_nerve_fibre, bound="rho2", law="tracking_e",
    cite="seed 002 eq. (22)-(31)", summary="seed 002's fuzzy-spatial fibre (MODEL nerve_hh; --grid, --fibre-model)",
    flags=("grid", "fibre_model", "iterations", "solver"), model="nerve_hh", call=_nerve_call))
