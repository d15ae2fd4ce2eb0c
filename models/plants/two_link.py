"""Two-link robotic manipulator: thesis eq. (3.52) / (5.80) and seed 003 eq. (1)-(2).

Geometry (thesis Fig. 3.2, Sec. 3.5.1 and 5.7.1).  Point masses ``m1``, ``m2`` at the ends of
massless links of lengths ``l1``, ``l2``; both angles are measured from the upward vertical and
``q2`` is the *absolute* angle of link 2 -- that is what the printed inertia matrix implies,
``M12 = m2 l1 l2 (s1 s2 + c1 c2) = m2 l1 l2 cos(q1 - q2)``.  Torques at both joints, no friction.
State ``x = [q1, q1', q2, q2']`` (thesis Sec. 3.5.1), input ``tau = [tau1, tau2]``: the generalized
forces conjugate to the absolute angles ``(q1, q2)`` in eq. (3.52).

Equations used as the analytic model (Lagrange's equations for this M, derived here)::

    (m1+m2) l1^2 q1'' + m2 l1 l2 cos(q1-q2) q2'' + m2 l1 l2 sin(q1-q2) q2'^2 - (m1+m2) g l1 sin q1 = tau1
    m2 l1 l2 cos(q1-q2) q1'' + m2 l2^2 q2'' - m2 l1 l2 sin(q1-q2) q1'^2 - m2 g l2 sin q2 = tau2

with kinetic energy ``T = (m1+m2) l1^2 q1'^2/2 + m2 l2^2 q2'^2/2 + m2 l1 l2 cos(q1-q2) q1' q2'`` and
potential ``V = (m1+m2) g l1 cos q1 + m2 g l2 cos q2``.

Seed discrepancies (kept as :func:`dynamics_printed` and measured by a test):

* thesis (3.52) prints ``C = m2 l1 l2 (c1 s2 - s1 c2) [[0, -q2'], [-q1', 0]]``: row 1 of ``C q'``
  equals the Lagrangian term, row 2 has the wrong sign of the ``q1'^2`` term, and
  ``Mdot - 2C`` is not skew-symmetric;
* thesis (3.52) prints ``G2 = + m2 l2 g s2``, the hanging-pendulum sign, while ``G1`` has the
  inverted sign.  The thesis' own 9-rule model (A5: a23 < 0, a43 > 0) and Table 5.2 (a43 > 0)
  correspond to the upright sign used here;
* seed 003 eq. (1) prints ``M12 = m1 l1 l2 (...)`` (m1 for m2, harmless at m1 = m2) and
  ``V = m2 l1 l2 (c1 c2 - s1 s2) [...]`` (cos(q1+q2)), but its expanded eq. (2) ``f1, f2`` are
  the thesis' printed C with the upright G2 = -m2 l2 g s2 (``source="seed003"`` below).

MuJoCo joint angles are relative for a serial chain.  The conversion is done once, by the
constant map ``q_abs = T q_mj`` with ``T = [[1, 0], [1, 1]]`` (``q2 = q_shoulder + q_elbow``):
positions and rates transform with ``T`` (matrix :attr:`TwoLink.S`), and by virtual work
``tau . dq_abs = tau . T dq_mj`` the joint torques are ``T^T tau = [tau1 + tau2, tau2]``.  The MJCF
realizes ``T^T`` with a fixed tendon ``q2_abs = shoulder + elbow`` carrying actuator ``tau2``, so
``ctrl = tau`` directly.  MuJoCo's mass matrix is ``T^T M(q) T``.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping

import numpy as np

from ..validate import positive
from .common import POINT_INERTIA_PER_KG, MujocoPlant, fmt, mjcf_preamble, quat_y

#: q_abs = T @ q_mujoco
T = np.array([[1.0, 0.0], [1.0, 1.0]])


@dataclasses.dataclass(frozen=True)
class TwoLinkParams:
    """Physical parameters of the two-link manipulator (SI units).

    Attributes
    ----------
    m1, m2 : float
        Point masses at the link ends, kg (1 and 1; thesis Sec. 3.5.1, 5.7.1; seed 003 Sec. 4).
    l1, l2 : float
        Link lengths, m (1 and 1).
    g : float
        Gravity, m/s^2: 9.81 in the thesis (Sec. 3.5.1), 9.8 in seed 003 eq. (1).
    u1_max, u2_max : float
        Torque limits |tau1| <= 25, |tau2| <= 15 N m (thesis Sec. 5.7.1).
    """

    m1: float = 1.0
    m2: float = 1.0
    l1: float = 1.0
    l2: float = 1.0
    g: float = 9.81
    u1_max: float = 25.0
    u2_max: float = 15.0


def mass_matrix(q: np.ndarray, p: TwoLinkParams = TwoLinkParams()) -> np.ndarray:
    """Inertia matrix M(q) of eq. (3.52) as printed (absolute angles)."""
    q1, q2 = float(q[0]), float(q[1])
    c12 = math.sin(q1) * math.sin(q2) + math.cos(q1) * math.cos(q2)
    m12 = p.m2 * p.l1 * p.l2 * c12
    return np.array([[(p.m1 + p.m2) * p.l1**2, m12], [m12, p.m2 * p.l2**2]])


def _solve2(M: np.ndarray, b0: float, b1: float) -> tuple[float, float]:
    det = M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]
    return (M[1, 1] * b0 - M[0, 1] * b1) / det, (M[0, 0] * b1 - M[1, 0] * b0) / det


def dynamics(x: np.ndarray, u: np.ndarray, p: TwoLinkParams = TwoLinkParams()) -> np.ndarray:
    """Lagrangian-consistent equations for the M(q) of eq. (3.52) (module docstring).

    Parameters
    ----------
    x : array_like, shape (4,)
        ``[q1, q1', q2, q2']`` (rad, rad/s), both angles absolute, from the upward vertical.
    u : array_like, shape (2,)
        ``[tau1, tau2]`` generalized forces on ``(q1, q2)``, N m.

    Returns
    -------
    ndarray, shape (4,)
    """
    q1, w1, q2, w2 = (float(v) for v in x)
    tau1, tau2 = (float(v) for v in np.asarray(u).reshape(-1))
    M = mass_matrix((q1, q2), p)
    s12 = math.sin(q1 - q2)
    k = p.m2 * p.l1 * p.l2
    h1 = k * s12 * w2 * w2 - (p.m1 + p.m2) * p.g * p.l1 * math.sin(q1)
    h2 = -k * s12 * w1 * w1 - p.m2 * p.g * p.l2 * math.sin(q2)
    a1, a2 = _solve2(M, tau1 - h1, tau2 - h2)
    return np.array([w1, a1, w2, a2])


def ts_coefficients(q1: float, q2: float, p: TwoLinkParams = TwoLinkParams()) -> tuple[np.ndarray, np.ndarray]:
    """(A(q), B(q)) with ``dynamics(x, u) = A(q) x + B(q) u`` exactly when q1' = q2' = 0 (no
    Coriolis terms): the gravity terms in sector form, ``G sin q = (G sinc q) q``, through M(q)^-1.
    The rule matrices of ``models.library.two_link_plant_25rule``."""
    Mi = np.linalg.inv(mass_matrix((q1, q2), p))

    def sinc(q):
        return 1.0 if q == 0.0 else math.sin(q) / q

    g1 = (p.m1 + p.m2) * p.g * p.l1 * sinc(q1)
    g2 = p.m2 * p.g * p.l2 * sinc(q2)
    N = np.array([[g1, 0.0, 0.0, 0.0], [0.0, 0.0, g2, 0.0]])
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    A[[1, 3]] = Mi @ N
    B = np.zeros((4, 2))
    B[[1, 3]] = Mi
    return A, B


def dynamics_printed(
    x: np.ndarray, u: np.ndarray, p: TwoLinkParams = TwoLinkParams(), source: str = "thesis"
) -> np.ndarray:
    """Equations exactly as printed, ``M q'' + C q' + G = tau``.

    Parameters
    ----------
    source : {"thesis", "seed003"}
        ``"thesis"``: eq. (3.52) with its C and its G (``G2 = + m2 l2 g s2``).
        ``"seed003"``: seed 003 eq. (2), i.e. the same C with ``G2 = - m2 l2 g s2``.

    These are *not* the physics of the M(q) they print (see module docstring); kept so that
    the discrepancy is documented by a test against MuJoCo.
    """
    if source not in ("thesis", "seed003"):
        raise ValueError(f"source must be 'thesis' or 'seed003', got {source!r}")
    q1, w1, q2, w2 = (float(v) for v in x)
    tau1, tau2 = (float(v) for v in np.asarray(u).reshape(-1))
    s1, c1, s2, c2 = math.sin(q1), math.cos(q1), math.sin(q2), math.cos(q2)
    M = mass_matrix((q1, q2), p)
    k = p.m2 * p.l1 * p.l2 * (c1 * s2 - s1 * c2)
    # C q' with C = k [[0, -q2'], [-q1', 0]]
    cq1, cq2 = -k * w2 * w2, -k * w1 * w1
    g1 = -(p.m1 + p.m2) * p.l1 * p.g * s1
    g2 = p.m2 * p.l2 * p.g * s2 if source == "thesis" else -p.m2 * p.l2 * p.g * s2
    a1, a2 = _solve2(M, tau1 - cq1 - g1, tau2 - cq2 - g2)
    return np.array([w1, a1, w2, a2])


def mjcf(p: TwoLinkParams = TwoLinkParams()) -> str:
    """MJCF of the manipulator generated from ``p`` (the single source of truth)."""
    i1 = POINT_INERTIA_PER_KG * p.m1
    i2 = POINT_INERTIA_PER_KG * p.m2
    reach = p.l1 + p.l2
    side = fmt(2 * reach)  # half-size of the backdrop plane
    return f"""<mujoco model="two_link">
  <!-- Two-link manipulator, thesis eq. (3.52)/(5.80), seed 003 eq. (1).
       Generated by models/plants/two_link.py:mjcf() from TwoLinkParams; do not edit by hand. -->
  {mjcf_preamble(-p.g, comment=f"g = {p.g} m/s^2 (9.81 thesis, 9.8 seed 003); 1 ms semi-implicit Euler; no contacts")}
  <worldbody>
    <light pos="0 -4 4" dir="0 0.7 -0.7" diffuse="0.5 0.5 0.5"/>
    <camera name="frame" pos="0 {fmt(-2.7 * reach)} 0" xyaxes="1 0 0 0 0 1"/>
    <geom name="backdrop" type="plane" pos="0 1 0" zaxis="0 -1 0" size="{side} {side} 0.1" material="grid"/>
    <geom name="base" type="cylinder" fromto="0 -0.06 0 0 0.06 0" size="0.06" rgba="0.5 0.5 0.5 1"/>
    <body name="link1" pos="0 0 0">
      <!-- q1: absolute angle of link 1 from the upward vertical, positive towards +x -->
      <joint name="shoulder" type="hinge" axis="0 1 0"/>
      <!-- point mass m1 = {p.m1} kg at the end of the massless link l1 = {p.l1} m -->
      <inertial pos="0 0 {fmt(p.l1)}" mass="{fmt(p.m1)}" diaginertia="{fmt(i1)} {fmt(i1)} {fmt(i1)}"/>
      <geom name="link1" type="capsule" fromto="0 0 0 0 0 {fmt(p.l1)}" size="0.03" rgba="0.3 0.45 0.8 1"/>
      <geom name="mass1" type="sphere" pos="0 0 {fmt(p.l1)}" size="0.08" rgba="0.9 0.6 0.2 1"/>
      <body name="link2" pos="0 0 {fmt(p.l1)}">
        <!-- MuJoCo's elbow angle is relative: q2 (absolute) = shoulder + elbow -->
        <joint name="elbow" type="hinge" axis="0 1 0"/>
        <!-- point mass m2 = {p.m2} kg at the end of the massless link l2 = {p.l2} m -->
        <inertial pos="0 0 {fmt(p.l2)}" mass="{fmt(p.m2)}" diaginertia="{fmt(i2)} {fmt(i2)} {fmt(i2)}"/>
        <geom name="link2" type="capsule" fromto="0 0 0 0 0 {fmt(p.l2)}" size="0.03" rgba="0.3 0.45 0.8 1"/>
        <geom name="mass2" type="sphere" pos="0 0 {fmt(p.l2)}" size="0.08" rgba="0.9 0.6 0.2 1"/>
      </body>
    </body>
    <!-- reference ghost: links at the reference angles (x_r1, x_r3) -->
    <body name="ghost_link1" mocap="true" pos="0 0 0">
      <geom class="ghost" type="capsule" fromto="0 0 0 0 0 {fmt(p.l1)}" size="0.035"/>
    </body>
    <body name="ghost_link2" mocap="true" pos="0 0 {fmt(p.l1)}">
      <geom class="ghost" type="capsule" fromto="0 0 0 0 0 {fmt(p.l2)}" size="0.035"/>
    </body>
  </worldbody>
  <tendon>
    <!-- absolute angle of link 2: the actuator on it applies T^T tau = [tau2, tau2] -->
    <fixed name="q2_abs">
      <joint joint="shoulder" coef="1"/>
      <joint joint="elbow" coef="1"/>
    </fixed>
  </tendon>
  <actuator>
    <!-- tau = generalized forces on the absolute angles of eq. (3.52); limits of Sec. 5.7.1 -->
    <motor name="tau1" joint="shoulder" gear="1" ctrlrange="{fmt(-p.u1_max)} {fmt(p.u1_max)}"/>
    <motor name="tau2" tendon="q2_abs" gear="1" ctrlrange="{fmt(-p.u2_max)} {fmt(p.u2_max)}"/>
  </actuator>
</mujoco>
"""


class TwoLink(MujocoPlant):
    """Two-link manipulator plant (thesis eq. 3.52, seed 003 eq. 1) with its MJCF.

    State ``x = [q1, q1', q2, q2']`` with absolute angles from upright, input ``[tau1, tau2]``.
    """

    name = "two_link"
    state_labels = (
        "x1: q1, link 1 angle from upright",
        "x2: q1'",
        "x3: q2, link 2 absolute angle from upright",
        "x4: q2'",
    )
    state_units = ("rad", "rad/s", "rad", "rad/s")
    input_labels = ("tau1", "tau2")
    input_units = ("N m", "N m")
    params_type = TwoLinkParams
    mass_bodies = ("link1", "link2")
    disturbance_dofs = (0, 1)
    ghost_bodies = ("ghost_link1", "ghost_link2")

    def _validate(self, p: TwoLinkParams) -> None:
        super()._validate(p)
        for k in ("m1", "m2", "l1", "l2", "g", "u1_max", "u2_max"):
            positive(f"two_link parameter {k}", getattr(p, k))

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.params.u1_max, self.params.u2_max])

    @property
    def domain(self) -> np.ndarray:
        """Thesis Sec. 3.5.1: q1, q2 in [-pi/2, pi/2]; rates unbounded (Sec. 5.7.1: +-5)."""
        h = math.pi / 2
        return np.array([[-h, h], [-np.inf, np.inf], [-h, h], [-np.inf, np.inf]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        return dynamics(x, u, self.params)

    def dynamics_printed(self, x, u, source: str = "thesis") -> np.ndarray:
        return dynamics_printed(x, u, self.params, source)

    def mass_matrix(self, q) -> np.ndarray:
        return mass_matrix(q, self.params)

    def mjcf(self) -> str:
        return mjcf(self.params)

    @property
    def S(self) -> np.ndarray:
        # qpos = [shoulder, elbow]; x = [q1, q1', q1 + elbow, q1' + elbow']
        return np.array([[1, 0, 0, 0], [0, 0, 1, 0], [1, 1, 0, 0], [0, 0, 1, 1]], dtype=float)

    @property
    def input_map(self) -> np.ndarray:
        return T.T.copy()

    def masses(self) -> dict[str, float]:
        return {"link1": self.params.m1, "link2": self.params.m2}

    def params_for_masses(self, masses: Mapping[str, float]) -> TwoLinkParams:
        return dataclasses.replace(
            self.params,
            m1=float(masses.get("link1", self.params.m1)),
            m2=float(masses.get("link2", self.params.m2)),
        )

    def ghost_poses(self, x_r, qpos):
        p = self.params
        q1, q2 = float(x_r[0]), float(x_r[2])
        elbow = np.array([p.l1 * math.sin(q1), 0.0, p.l1 * math.cos(q1)])
        return [(np.zeros(3), quat_y(q1)), (elbow, quat_y(q2))]
