"""Thesis Chapter 4: the printed data (models.printed.thesis_4, re-exported for the Ch. 4 test files),
designs shared by those files (computed once per session, ``functools.cache``), and numpy evaluators
independent of controllers/lmi/parametric."""
from __future__ import annotations

import functools
import itertools

import numpy as np

from tsfuzzy.models.printed.thesis_4 import AR_482, DR_482, P41, P42, sym  # noqa: F401  (the printed data)

Q_452 = 100 * np.eye(2)


# --------------------------------------------------------------------------- shared designs
@functools.cache
def pendulum():
    from tsfuzzy.models.library import get_model
    return get_model("pendulum_2rule")


@functools.cache
def lee4(d1_factor: str = "exact"):
    from tsfuzzy.models.library import get_model
    return get_model("lee4_4rule", d1_factor=d1_factor)


@functools.cache
def pendulum_fixed_min():
    """Thm 4.6 min rho^2 on the full box, a1 = 0.001, a2 = 10 (Sec. 4.5.2)."""
    from tsfuzzy.controllers.lmi import hinf_tracking
    return hinf_tracking(pendulum(), AR_482, Q_452, Dr=DR_482, gain_limits=(0.001, 10.0))


@functools.cache
def lee4_fixed_min(d1_factor: str = "exact"):
    """Thm 4.4 min gamma^2 on the full box, a1 = 0.001, a2 = 100 (Sec. 4.5.1)."""
    from tsfuzzy.controllers.lmi import hinf_stabilize
    return hinf_stabilize(lee4(d1_factor), 1.0, gain_limits=(0.001, 100.0))


def tracking_gains(design) -> np.ndarray:
    return np.concatenate([design.gains["K1"], design.gains["K2"]], axis=2)


# --------------------------------------------------------------------------- independent numpy
def pendulum_augmented(theta, i, Dr=DR_482):
    """Augmented system (4.67) of the pendulum at frozen theta, rule i, built here from the
    model's printed matrices: x~ = (e, x_r), w~ = (w, r)."""
    m = pendulum()
    A = m.A[i] + np.tensordot(theta, m.parametric.A[:, i], axes=1)
    B = m.B[i] + np.tensordot(theta, m.parametric.B[:, i], axes=1)
    Z = np.zeros((2, 2))
    At = np.block([[A, A - AR_482], [Z, AR_482]])
    Bt = np.vstack([B, np.zeros((2, 1))])
    Dt = np.block([[m.D[i], -Dr], [np.zeros((2, 1)), Dr]])
    return At, Bt, Dt


def pendulum_vertex_worst(K, P0, Pl, rho2, Q=Q_452, rate_sign=1.0):
    """max lambda_max over the vertex LMIs (4.69)-(4.70) of Thm 4.7 at theta in {-1, 1}^3,
    rate in {-4, 4}^3, for K (2, 4) and P(theta) = P0 + sum theta_l P_l; returns (value, where).
    ``rate_sign`` +1: the rate term + dP/dt = + sum w_l P_l of the proof (eq. 4.74); -1: the
    printed Lambda's "- (P(omega) - P0)" of Theorem 4.7."""
    Qb = np.zeros((4, 4))
    Qb[:2, :2] = Q
    worst = (-np.inf, None)
    for v in itertools.product([-1.0, 1.0], repeat=3):
        P = P0 + np.tensordot(v, Pl, axes=1)
        for w in itertools.product([-4.0, 4.0], repeat=3):
            dP = rate_sign * np.tensordot(w, Pl, axes=1)
            G = {}
            for i in range(2):
                At, Bt, Dt = pendulum_augmented(np.array(v), i)
                for j in range(2):
                    Acl = At + Bt @ K[j][None, :]
                    lam = Acl.T @ P + P @ Acl + dP + Qb
                    G[i, j] = np.block([[lam, P @ Dt], [Dt.T @ P, -rho2 * np.eye(Dt.shape[1])]])
            cands = [(G[0, 0], "ii,i=1"), (G[1, 1], "ii,i=2"),
                     (G[0, 0] + 0.5 * (G[0, 1] + G[1, 0]), "ij,i=1"), (G[1, 1] + 0.5 * (G[0, 1] + G[1, 0]), "ij,i=2")]
            for M, tag in cands:
                e = float(np.linalg.eigvalsh(M)[-1])
                if e > worst[0]:
                    worst = (e, (v, w, tag))
    return worst


def frozen_hinf2_lower(A, D, Cz, omegas=np.logspace(-3, 4, 1500)) -> float:
    """A lower bound of the squared H-infinity norm of (A, D, Cz) (Hurwitz A): the largest
    sigma_max(Cz (j omega I - A)^-1 D)^2 on the frequency grid."""
    n = A.shape[0]
    if np.max(np.linalg.eigvals(A).real) >= 0:
        raise ValueError("frozen closed loop is not Hurwitz")
    best = 0.0
    for om in omegas:
        T = Cz @ np.linalg.solve(1j * om * np.eye(n) - A, D)
        best = max(best, float(np.linalg.svd(T, compute_uv=False)[0] ** 2))
    return best


def pendulum_frozen_hinf2(K, Q=Q_452) -> float:
    """max over the theta vertices and rules i (mu = e_i, K_i) of the frozen e-channel
    H-infinity norm^2 -- a lower bound of any rho^2 that Thm 4.6 or 4.7 certifies for K
    (constant theta is admissible since 0 is in the rate box; each LMI family implies the
    bounded-real inequality of every one-rule frozen system)."""
    Cz = np.hstack([np.linalg.cholesky(Q).T, np.zeros((2, 2))])
    best = 0.0
    for v in itertools.product([-1.0, 1.0], repeat=3):
        for i in range(2):
            At, Bt, Dt = pendulum_augmented(np.array(v), i)
            best = max(best, frozen_hinf2_lower(At + Bt @ K[i][None, :], Dt, Cz))
    return best
