"""Baseline policies to compare a design with -- the controllers a roboticist would try first:

* ``zero``             u = 0 (the open loop);
* ``lqr``              u = K (x - x_r), K the LQR gain of the plant's analytic linearization at the
                       origin (:func:`lqr_gain`);
* ``lqr-ff``           u = u_ff + K (x - x_r): the same K plus the T-S model's model-matching
                       feed-forward u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu)
                       (:meth:`models.ts_model.TSModel.matching_input`; :class:`FeedforwardLinearPolicy`);
* ``computed-torque``  inverse dynamics of the plant's MJCF (``mujoco.mj_inverse``) at the measured
                       state with the desired acceleration of a critically damped PD on the
                       tracking error (:class:`ComputedTorquePolicy`; fully actuated MuJoCo plants).

A policy is a callable ``policy(obs) -> action`` on an env's observation layout
``[x, extras, x_r, x_r']`` (``x_index`` / ``r_index`` / ``rate_index`` pick the seed states, the
reference and its derivative; x_r' is observed with the env keyword ``reference_rate=True``).
No env is imported; :class:`ComputedTorquePolicy` compiles its own MuJoCo model from the plant.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["LinearPolicy", "ZeroPolicy", "ComputedTorquePolicy", "FeedforwardLinearPolicy", "lqr_gain",
           "regulation_policy", "library_model_for", "check_full_actuation", "ct_step_limit", "BASELINES",
           "CT_BANDWIDTH"]

#: baseline names accepted by :func:`controllers.evaluation.load_source`
BASELINES = ("zero", "lqr", "computed-torque", "lqr-ff")

#: default bandwidth omega of the computed-torque baseline's PD, rad/s (Kp = omega^2, Kd = 2 omega)
CT_BANDWIDTH = 10.0


class LinearPolicy:
    """u = K (x - x_r) (or K x without a reference) on the env's observation layout."""

    def __init__(self, K: np.ndarray, x_index: Sequence[int], r_index: Sequence[int] | None):
        self.K = np.asarray(K, dtype=float)
        self.xi = np.asarray(x_index, dtype=np.intp)
        self.ri = None if not r_index else np.asarray(r_index, dtype=np.intp)

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=float)
        e = obs[self.xi] if self.ri is None else obs[self.xi] - obs[self.ri]
        return self.K @ e


class ZeroPolicy:
    """u = 0 (the open loop)."""

    def __init__(self, m: int):
        self.m = m

    def __call__(self, obs):
        return np.zeros(self.m)


def lqr_gain(plant, Q, R, eps: float = 1e-6) -> tuple[np.ndarray, dict]:
    """LQR gain K (u = K x) of the plant's analytic model linearized at the origin.

    The Jacobians are central differences of ``plant.dynamics`` at x = 0, u = 0 (step ``eps``);
    the origin must be an equilibrium.  Returns K and {A, B, P}.
    """
    import scipy.linalg as sl

    n, m = plant.n_x, plant.n_u
    x0, u0 = np.zeros(n), np.zeros(m)
    f0 = np.asarray(plant.dynamics(x0, u0), dtype=float)
    if np.abs(f0).max() > 1e-9:
        raise ValueError(f"the origin is not an equilibrium of {plant.name} (f(0, 0) = {f0.tolist()}); "
                         "the LQR baseline linearizes there")
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for i in range(n):
        d = np.zeros(n)
        d[i] = eps
        A[:, i] = (np.asarray(plant.dynamics(d, u0)) - np.asarray(plant.dynamics(-d, u0))) / (2 * eps)
    for j in range(m):
        d = np.zeros(m)
        d[j] = eps
        B[:, j] = (np.asarray(plant.dynamics(x0, d)) - np.asarray(plant.dynamics(x0, -d))) / (2 * eps)
    Q = np.asarray(Q, dtype=float)
    R = np.asarray(R, dtype=float)
    P = sl.solve_continuous_are(A, B, Q, R)
    K = -np.linalg.solve(R, B.T @ P)
    return K, {"A": A, "B": B, "P": P}


def regulation_policy(K, rule_base=None, **kw):
    """A PDC regulation policy u = sum mu_i K_i x; ``K`` (m, n) with no rule base: one rule."""
    from tsfuzzy.models.fuzzy import RuleBase

    from .pdc import PDCPolicy

    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        K = K[None]
    if rule_base is None:
        if K.shape[0] != 1:
            raise ValueError("several rules need a rule base")
        rule_base = RuleBase(premises=(), rules=({},))
    return PDCPolicy(rule_base, "regulation", K=K, **kw)


def library_model_for(plant_name: str):
    """The first model of :data:`models.library.MODELS` (in its order) whose ``meta["plant"]`` is
    ``plant_name`` -- e.g. ``two_link_9rule`` for the two-link, ``cartpole_5rule`` for the cart-pole
    (the library's first of its two); ValueError if the library has none."""
    from tsfuzzy.models.library import MODELS

    for name, build in MODELS.items():
        model = build()
        if (model.meta or {}).get("plant") == plant_name:
            return model
    raise ValueError(f"the model library has no T-S model of plant {plant_name!r} for the lqr-ff feed-forward; "
                     "give a design (--design) whose model it is")


class FeedforwardLinearPolicy:
    """u = u_ff(x, x_r, x_r') + K (x - x_r): LQR feedback on the tracking error plus the T-S
    model's model-matching feed-forward (the ``lqr-ff`` baseline).

    u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu) with mu the model's memberships at the plant state x
    (:meth:`models.ts_model.TSModel.matching_input`): for a model that is exact and matched
    (B_mu spans the residual) it makes e = x - x_r obey e' = A_mu e + B_mu K e.  A model with an
    operating point (``x_eq``, ``u_eq``; in deviations) is evaluated as :class:`controllers.pdc.PDCPolicy`
    evaluates it: memberships at x - x_eq, x_r - x_eq in place of x_r, u_eq added.  Without a
    reference (``r_index`` None) x_r = x_r' = 0 and u_ff is the model's holding input at the origin.

    Parameters
    ----------
    K : (m, n) feedback gain.
    model : an explicit :class:`~models.ts_model.TSModel` (no descriptor E) with n states, m inputs.
    x_index, r_index, rate_index : positions of x, x_r and x_r' in the observation (the last two
        None without a reference).
    """

    def __init__(self, K: np.ndarray, model, x_index: Sequence[int], r_index: Sequence[int] | None,
                 rate_index: Sequence[int] | None):
        self.K = np.asarray(K, dtype=float)
        m, n = self.K.shape
        if getattr(model, "E", None) is not None or not hasattr(model, "matching_input"):
            raise ValueError(f"the lqr-ff feed-forward needs an explicit T-S model x' = sum mu_i (A_i x + B_i u); "
                             f"{getattr(model, 'name', type(model).__name__)!r} is a descriptor model")
        if (model.n_states, model.n_inputs) != (n, m):
            raise ValueError(f"model {model.name!r} has {model.n_states} states and {model.n_inputs} inputs; "
                             f"the plant has {n} and {m}")
        if (r_index is None) != (rate_index is None):
            raise ValueError("the feed-forward needs both x_r and x_r' (or neither)")
        self.model = model
        self.xi = np.asarray(x_index, dtype=np.intp)
        self.ri = None if r_index is None else np.asarray(r_index, dtype=np.intp)
        self.di = None if rate_index is None else np.asarray(rate_index, dtype=np.intp)
        self.x_eq = None if model.x_eq is None else np.asarray(model.x_eq, dtype=float)
        self.u_eq = None if model.u_eq is None else np.asarray(model.u_eq, dtype=float)
        self._zero = np.zeros(n)

    def feedforward(self, obs) -> np.ndarray:
        """u_ff at this observation (the operating point's u_eq included)."""
        obs = np.asarray(obs, dtype=float)
        x = obs[self.xi]
        xr = self._zero if self.ri is None else obs[self.ri]
        xr_dot = self._zero if self.di is None else obs[self.di]
        if self.x_eq is not None:
            x, xr = x - self.x_eq, xr - self.x_eq
        if not np.all(np.isfinite(x)):
            raise ValueError("state has non-finite entries")         # what TSModel.memberships says
        # mu(x) by RuleBase.memberships_one (a single state: the values of
        # TSModel.memberships to 1e-15, without its numpy calls on a one-row batch: 0.5 ms a step)
        mu = np.array(self.model.rule_base.memberships_one(x))
        u = self.model.matching_input(xr, xr_dot, mu)
        return u if self.u_eq is None else u + self.u_eq

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=float)
        e = obs[self.xi] if self.ri is None else obs[self.xi] - obs[self.ri]
        return self.feedforward(obs) + self.K @ e


class ComputedTorquePolicy:
    """Computed torque (inverse dynamics plus PD) from the plant's MJCF, through ``mujoco.mj_inverse``.

    At the measured state (q, q') -- the observation's full state mapped to MuJoCo's generalized
    coordinates, ``[q; q'] = S^-1 x`` (:attr:`models.plants.common.MujocoPlant.S`) -- the desired
    acceleration is a critically damped PD on the error,

        q''_d = q''_r + Kd (q'_r - q') + Kp (q_r - q),   Kp = omega^2, Kd = 2 omega,

    with ``[q_r; q'_r] = S^-1 x_r`` and ``q''_r`` the rate rows of ``S^-1 x_r'`` (x_r' observed with
    ``reference_rate=True``); without a reference q_r = q'_r = q''_r = 0 (regulation to the
    origin).  ``mj_inverse`` on a private ``MjData`` gives the generalized force
    ``tau = M(q) q''_d + c(q, q') - passive`` (continuous-time inverse dynamics), and the
    actuator controls solve ``moment^T diag(gain) ctrl = tau`` (the actuator transmission; for the
    two-link ``moment = T``, the tendon of :mod:`models.plants.two_link`).  On the exact plant the
    error obeys e'' + 2 omega e' + omega^2 e = 0 (double pole at -omega) while no input saturates.

    The model is the plant's NOMINAL one, compiled here from ``plant.mjcf()``: a controller knows
    the nominal plant, not the perturbation the env applies to its own ``MjModel`` (mass scales
    and schedules, disturbances), so a perturbed run shows the baseline's sensitivity to them.

    Saturation: the command is returned unclipped; the env clips its action at the actuator
    limits, which must be the MJCF's ``ctrlrange`` (checked by the source,
    :class:`controllers.evaluation.BaselineSource`), so the applied input is the command
    saturated at the ctrlrange and the episode counts the clipped steps (``saturated_steps``),
    as for the other baselines.

    Parameters
    ----------
    plant : a :class:`~models.plants.common.MujocoPlant` with as many actuators as degrees of
        freedom (motors: fixed gain, no bias, no activation dynamics) and no extra states.
    x_index, r_index, rate_index : positions of the full state, x_r and x_r' in the observation
        (the last two None without a reference).
    bandwidth : omega, rad/s (positive, finite).

    Raises ValueError for a plant that is not simulated by MuJoCo or not fully actuated
    (cart-pole, TORA, flexible joint: computed torque cannot impose every acceleration).
    """

    def __init__(self, plant, x_index: Sequence[int], r_index: Sequence[int] | None = None,
                 rate_index: Sequence[int] | None = None, bandwidth: float = CT_BANDWIDTH):
        import mujoco

        check_full_actuation(plant)
        if (r_index is None) != (rate_index is None):
            raise ValueError("computed torque needs both x_r and x_r' (or neither)")
        w = float(bandwidth)
        if not (math.isfinite(w) and w > 0):
            raise ValueError(f"the computed-torque bandwidth must be a positive number of rad/s, got {bandwidth!r}")
        self._mj = mujoco
        self.plant = plant
        self.model = plant.load_model()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.nq = m.nv
        self.bandwidth = w
        self.Kp, self.Kd = w * w, 2.0 * w
        self.Sinv = np.linalg.inv(np.asarray(plant.S, dtype=float))
        self.xi = np.asarray(x_index, dtype=np.intp)
        self.ri = None if r_index is None else np.asarray(r_index, dtype=np.intp)
        self.di = None if rate_index is None else np.asarray(rate_index, dtype=np.intp)
        self.gain = np.asarray(m.actuator_gainprm[:, 0], dtype=float).copy()
        self._moment = np.zeros((m.nu, m.nv))

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Actuator controls realizing the generalized acceleration ``qdd`` at (q, q') (MuJoCo
        coordinates) on the nominal model, unsaturated."""
        mj, m, d = self._mj, self.model, self.data
        d.qpos[:] = q
        d.qvel[:] = qd
        d.qacc[:] = qdd
        mj.mj_inverse(m, d)
        mj.mju_sparse2dense(self._moment, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
        return np.linalg.solve(self._moment.T * self.gain, d.qfrc_inverse)

    def desired_acceleration(self, obs) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q', q''_d) at this observation, MuJoCo coordinates."""
        obs = np.asarray(obs, dtype=float)
        n = self.nq
        z = self.Sinv @ obs[self.xi]
        q, qd = z[:n], z[n:]
        if self.ri is None:
            return q, qd, -self.Kd * qd - self.Kp * q
        zr = self.Sinv @ obs[self.ri]
        qdd_r = (self.Sinv @ obs[self.di])[n:]
        return q, qd, qdd_r + self.Kd * (zr[n:] - qd) + self.Kp * (zr[:n] - q)

    def __call__(self, obs):
        q, qd, qdd = self.desired_acceleration(obs)
        return self.inverse_dynamics(q, qd, qdd)


def check_full_actuation(plant) -> None:
    """ValueError unless ``plant`` fits :class:`ComputedTorquePolicy`: a MuJoCo plant whose seed
    state is its whole state (no extras), with as many motor actuators (fixed gain, no bias, no
    activation dynamics) as degrees of freedom and an invertible transmission."""
    import mujoco

    if not hasattr(plant, "load_model"):
        raise ValueError(f"computed torque needs a MuJoCo plant (inverse dynamics of its MJCF); "
                         f"{plant.name} is simulated as an ODE")
    m = plant.load_model()
    if m.nu != m.nv:
        raise ValueError(f"computed torque needs full actuation: {plant.name} has {m.nu} actuator(s) for {m.nv} "
                         f"degrees of freedom (underactuated: no input imposes every acceleration)")
    if plant.n_extra:
        raise ValueError(f"computed torque needs the seed state to be the whole MuJoCo state; {plant.name} has "
                         f"{plant.n_extra} extra state(s) the reference does not cover")
    motor = ((m.actuator_gaintype == int(mujoco.mjtGain.mjGAIN_FIXED))
             & (m.actuator_biastype == int(mujoco.mjtBias.mjBIAS_NONE))
             & (m.actuator_dyntype == int(mujoco.mjtDyn.mjDYN_NONE)))
    if not motor.all():
        raise ValueError(f"computed torque maps forces to controls through motors (fixed gain, no bias, no activation "
                         f"dynamics); actuator {int(np.flatnonzero(~motor)[0])} of {plant.name} is not one")
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nu, m.nv))
    mujoco.mju_sparse2dense(M, d.actuator_moment, d.moment_rownnz, d.moment_rowadr, d.moment_colind)
    if np.linalg.matrix_rank(M * m.actuator_gainprm[:, :1]) < m.nv:
        raise ValueError(f"computed torque needs full actuation: the actuator transmission of {plant.name} is "
                         "singular")


def ct_step_limit(integrator: str = "semi_implicit_euler") -> float:
    """The stability limit of h omega for the computed-torque error loop (a double pole at -omega)
    integrated with step h and the input held over the step.

    Per dof the loop is q'' = -Kp q - Kd q' (Kp = omega^2, Kd = 2 omega).  Semi-implicit Euler
    (MuJoCo's "Euler": v+ = v + h a(q, v), q+ = q + h v+) gives the characteristic polynomial
    z^2 - (2 - a^2 - 2a) z + (1 - 2a), a = h omega; by Jury's test it is stable iff
    4 - 4a - a^2 > 0, i.e. a < 2 sqrt(2) - 2 = 0.828 -- well below the real-axis limit 2 of
    explicit Euler (z = 1 - a, double), because the position update uses the new velocity.
    (Measured on the two-link, 1 ms: omega = 800 rad/s decays, 850 rad/s oscillates at the torque
    limits.)  RK4: its real-axis limit 2.785 (a defective eigenvalue has the same region).
    """
    limits = {"semi_implicit_euler": 2.0 * math.sqrt(2.0) - 2.0, "euler": 2.0, "rk4": 2.785}
    if integrator not in limits:
        raise ValueError(f"unknown integrator {integrator!r}; choose one of {sorted(limits)}")
    return limits[integrator]
