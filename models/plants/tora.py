"""Translational oscillator with a rotational proof-mass actuator (TORA): thesis eq. (2.52)-(2.54).

Physical system (thesis Fig. 2.9, Bupp-Bernstein-Coppola benchmark): a cart of mass ``M`` on a
linear spring ``k`` moves along x in the *horizontal* plane (gravity plays no role); on it a rotor
of inertia ``I`` about its vertical axis carries an eccentric proof mass ``m`` at radius ``e``;
torque ``N`` drives the rotor.  With the proof mass at ``(x_c + e sin th, -e cos th)``::

    (M + m) x_c'' + k x_c = m e (th'^2 sin th - th'' cos th)
    (I + m e^2) th''      = -m e x_c'' cos th + N

Normalization (time and length scaling).  With ``omega = sqrt(k/(M+m))`` (time scale),
``L = sqrt((I + m e^2)/(M+m))`` (length scale) and ``N0 = k (I + m e^2)/(M + m)`` (torque scale),
the variables ``tau = omega t``, ``xi = x_c/L``, ``u = N/N0`` turn the equations into eq. (2.52)::

    x1' = x2,  x2' = (-x1 + eps x4^2 sin x3 - eps cos(x3) u) / (1 - eps^2 cos^2 x3)
    x3' = x4,  x4' = (eps cos(x3) (x1 - eps x4^2 sin x3) + u) / (1 - eps^2 cos^2 x3)

(' = d/dtau) with ``eps = m e / sqrt((I + m e^2)(M + m))``.  The default parameters make all three
scales exactly one (``omega = 1 1/s``, ``L = 1 m``, ``N0 = 1 N m``) and ``eps = 0.1`` (thesis,
below eq. 2.52), so the normalized equations hold in SI units with no conversion:
``M = 0.8 kg`` (cart 0.6 + rotor 0.2), ``m = 0.2 kg``, ``e = 0.5 m``, ``I = 0.95 kg m^2``,
``k = 1 N/m``.  For other parameters :func:`to_normalized` / :func:`dynamics_si` apply the scaling;
the environment's observation and action are always the SI state ``[x_c, x_c', th, th']`` and
the torque ``N`` (equal to the normalized ones at the default parameters).

The thesis designs its T-S model on the transformed system (2.54); :func:`transform` and
:func:`torque_from_v` implement eq. (2.53) so a controller for (2.54) can drive this plant.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping

import numpy as np

from ..validate import positive
from .common import POINT_INERTIA_PER_KG, MujocoPlant, fmt, mjcf_preamble, quat_z


@dataclasses.dataclass(frozen=True)
class ToraParams:
    """Physical parameters of the TORA (SI units); defaults give eps = 0.1 with unit scales.

    Attributes
    ----------
    m_cart : float
        Cart body mass, kg (0.6).
    m_rotor : float
        Rotor body mass (translates with the cart), kg (0.2).  ``M = m_cart + m_rotor``.
    I : float
        Rotor inertia about its axis, proof mass excluded, kg m^2 (0.95).
    m : float
        Proof mass, kg (0.2).
    e : float
        Eccentricity of the proof mass, m (0.5).
    k : float
        Spring constant, N/m (1.0).
    u_max : float
        Torque limit, N m (50; the seed gives none).
    """

    m_cart: float = 0.6
    m_rotor: float = 0.2
    I: float = 0.95
    m: float = 0.2
    e: float = 0.5
    k: float = 1.0
    u_max: float = 50.0

    @property
    def M(self) -> float:
        """Translating mass without the proof mass, kg."""
        return self.m_cart + self.m_rotor

    @property
    def eps(self) -> float:
        """Coupling ``eps = m e / sqrt((I + m e^2)(M + m))`` of eq. (2.52)."""
        return self.m * self.e / math.sqrt((self.I + self.m * self.e**2) * (self.M + self.m))

    @property
    def omega(self) -> float:
        """Time scale ``sqrt(k/(M+m))``, 1/s (tau = omega t)."""
        return math.sqrt(self.k / (self.M + self.m))

    @property
    def length_scale(self) -> float:
        """Length scale ``sqrt((I + m e^2)/(M+m))``, m (x_c = L xi)."""
        return math.sqrt((self.I + self.m * self.e**2) / (self.M + self.m))

    @property
    def torque_scale(self) -> float:
        """Torque scale ``k (I + m e^2)/(M+m)``, N m (N = N0 u)."""
        return self.k * (self.I + self.m * self.e**2) / (self.M + self.m)


def dynamics(x: np.ndarray, u: float, eps: float = 0.1) -> np.ndarray:
    """Normalized TORA equations, thesis eq. (2.52), ``x = [xi, xi', th, th']`` (' = d/dtau)."""
    x1, x2, x3, x4 = (float(v) for v in x)
    u = float(np.asarray(u).reshape(-1)[0])
    s, c = math.sin(x3), math.cos(x3)
    den = 1.0 - eps * eps * c * c
    return np.array(
        [
            x2,
            (-x1 + eps * x4 * x4 * s) / den - eps * c / den * u,
            x4,
            eps * c * (x1 - eps * x4 * x4 * s) / den + u / den,
        ]
    )


def to_normalized(x_si: np.ndarray, p: ToraParams) -> np.ndarray:
    """SI state ``[x_c, x_c', th, th']`` to the normalized state of eq. (2.52)."""
    L, w = p.length_scale, p.omega
    return np.array([x_si[0] / L, x_si[1] / (L * w), x_si[2], x_si[3] / w])


def from_normalized(x_n: np.ndarray, p: ToraParams) -> np.ndarray:
    """Normalized state of eq. (2.52) to the SI state ``[x_c, x_c', th, th']``."""
    L, w = p.length_scale, p.omega
    return np.array([x_n[0] * L, x_n[1] * L * w, x_n[2], x_n[3] * w])


def dynamics_si(x_si: np.ndarray, N: float, p: ToraParams = ToraParams()) -> np.ndarray:
    """Time derivative of the SI state under torque ``N``, through eq. (2.52) and the scaling."""
    L, w = p.length_scale, p.omega
    u = float(np.asarray(N).reshape(-1)[0]) / p.torque_scale
    f = dynamics(to_normalized(x_si, p), u, p.eps)
    return np.array([x_si[1], L * w * w * f[1], x_si[3], w * w * f[3]])


def transform(x: np.ndarray, eps: float = 0.1) -> np.ndarray:
    """Coordinates ``[z1, z2, y1, y2]`` of eq. (2.54): ``z1 = x1 + eps sin x3``, ``z2 = x2 + eps x4 cos x3``."""
    x1, x2, x3, x4 = (float(v) for v in x)
    return np.array([x1 + eps * math.sin(x3), x2 + eps * x4 * math.cos(x3), x3, x4])


def untransform(z: np.ndarray, eps: float = 0.1) -> np.ndarray:
    """Inverse of :func:`transform`."""
    z1, z2, y1, y2 = (float(v) for v in z)
    return np.array([z1 - eps * math.sin(y1), z2 - eps * y2 * math.cos(y1), y1, y2])


def v_from_torque(x: np.ndarray, u: float, eps: float = 0.1) -> float:
    """New input ``v`` of the feedback transformation (2.53) for the (normalized) torque ``u``."""
    z1, _, y1, y2 = transform(x, eps)
    c = math.cos(y1)
    return (eps * c * (z1 - (1.0 + y2 * y2) * eps * math.sin(y1)) + float(u)) / (1.0 - eps * eps * c * c)


def torque_from_v(x: np.ndarray, v: float, eps: float = 0.1) -> float:
    """Torque ``u`` that realizes input ``v`` of eq. (2.54) (inverse of eq. 2.53)."""
    z1, _, y1, y2 = transform(x, eps)
    c = math.cos(y1)
    return (1.0 - eps * eps * c * c) * float(v) - eps * c * (z1 - (1.0 + y2 * y2) * eps * math.sin(y1))


def mjcf(p: ToraParams = ToraParams()) -> str:
    """MJCF of the TORA generated from ``p`` (the single source of truth)."""
    i_pm = POINT_INERTIA_PER_KG * p.m
    i_cart = 0.01 * p.m_cart
    return f"""<mujoco model="tora">
  <!-- TORA, thesis eq. (2.52); motion in the horizontal x-y plane, gravity along -z does no work.
       eps = {p.eps:.6g}, omega = {p.omega:.6g} 1/s, L = {p.length_scale:.6g} m, N0 = {p.torque_scale:.6g} N m.
       Generated by models/plants/tora.py:mjcf() from ToraParams; do not edit by hand. -->
  {mjcf_preamble(-9.81)}
  <worldbody>
    <light pos="0 0 5" dir="0 0 -1" diffuse="0.5 0.5 0.5"/>
    <camera name="frame" pos="0 0 6" xyaxes="1 0 0 0 1 0"/>
    <geom name="floor" type="plane" pos="0 0 -0.1" size="5 5 0.1" material="grid"/>
    <geom name="wall" type="box" pos="-2.2 0 0" size="0.05 0.6 0.1" rgba="0.5 0.5 0.5 1"/>
    <site name="wall_anchor" pos="-2.15 0 0"/>
    <body name="cart" pos="0 0 0">
      <!-- x_c: cart position along x; linear spring k = {p.k} N/m to the wall (joint stiffness) -->
      <joint name="slider" type="slide" axis="1 0 0" stiffness="{fmt(p.k)}" springref="0"/>
      <inertial pos="0 0 0" mass="{fmt(p.m_cart)}" diaginertia="{fmt(i_cart)} {fmt(i_cart)} {fmt(i_cart)}"/>
      <geom name="cart" type="box" size="0.35 0.35 0.04" rgba="0.3 0.45 0.8 1"/>
      <site name="cart_anchor" pos="-0.35 0 0"/>
      <body name="rotor" pos="0 0 0.05">
        <!-- th: rotor angle about the vertical axis; th = 0 puts the proof mass at -y -->
        <joint name="rotor" type="hinge" axis="0 0 1"/>
        <!-- rotor: mass {p.m_rotor} kg, inertia I = {p.I} kg m^2 about its axis -->
        <inertial pos="0 0 0" mass="{fmt(p.m_rotor)}" diaginertia="{fmt(p.I / 2)} {fmt(p.I / 2)} {fmt(p.I)}"/>
        <geom name="arm" type="capsule" fromto="0 0 0 0 {fmt(-p.e)} 0" size="0.02" rgba="0.7 0.7 0.7 1"/>
        <geom name="hub" type="cylinder" size="0.06 0.02" rgba="0.7 0.7 0.7 1"/>
        <body name="proof_mass" pos="0 {fmt(-p.e)} 0">
          <!-- proof mass m = {p.m} kg at eccentricity e = {p.e} m (point mass) -->
          <inertial pos="0 0 0" mass="{fmt(p.m)}" diaginertia="{fmt(i_pm)} {fmt(i_pm)} {fmt(i_pm)}"/>
          <geom name="proof_mass" type="sphere" size="0.07" rgba="0.9 0.6 0.2 1"/>
        </body>
      </body>
    </body>
    <!-- reference ghost: cart at x_r1, proof mass at angle x_r3 -->
    <body name="ghost_cart" mocap="true" pos="0 0 0">
      <geom class="ghost" type="box" size="0.35 0.35 0.04"/>
    </body>
    <body name="ghost_rotor" mocap="true" pos="0 0 0.05">
      <geom class="ghost" type="capsule" fromto="0 0 0 0 {fmt(-p.e)} 0" size="0.025"/>
      <geom class="ghost" type="sphere" pos="0 {fmt(-p.e)} 0" size="0.075"/>
    </body>
  </worldbody>
  <tendon>
    <spatial name="spring" width="0.015" rgba="0.8 0.8 0.3 1">
      <site site="wall_anchor"/>
      <site site="cart_anchor"/>
    </spatial>
  </tendon>
  <actuator>
    <motor name="torque" joint="rotor" gear="1" ctrlrange="{fmt(-p.u_max)} {fmt(p.u_max)}"/>
  </actuator>
</mujoco>
"""


class Tora(MujocoPlant):
    """TORA plant (thesis eq. 2.52) with its MJCF.

    State (SI) ``[x_c, x_c', th, th']``, equal to the normalized state of eq. (2.52) at the
    default parameters; input: rotor torque N.
    """

    name = "tora"
    state_labels = ("x1: cart position", "x2: cart velocity", "x3: rotor angle", "x4: rotor rate")
    state_units = ("m", "m/s", "rad", "rad/s")
    input_labels = ("u: rotor torque",)
    input_units = ("N m",)
    params_type = ToraParams
    mass_bodies = ("cart", "rotor", "proof_mass")
    disturbance_dofs = (0, 1)
    ghost_bodies = ("ghost_cart", "ghost_rotor")

    def _validate(self, p: ToraParams) -> None:
        super()._validate(p)
        for k in ("m_cart", "m_rotor", "I", "m", "e", "k", "u_max"):
            positive(f"tora parameter {k}", getattr(p, k))

    @property
    def eps(self) -> float:
        return self.params.eps

    @property
    def domain(self) -> np.ndarray:
        """Rules of Sec. 2.5.3 cover y1 = x3 in [-pi, pi]; the other states are unbounded."""
        inf = np.inf
        return np.array([[-inf, inf], [-inf, inf], [-math.pi, math.pi], [-inf, inf]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        """SI-state derivative (eq. 2.52 through the scaling; identical to it at defaults)."""
        return dynamics_si(x, u, self.params)

    def mjcf(self) -> str:
        return mjcf(self.params)

    @property
    def S(self) -> np.ndarray:
        # qpos = [x_c, th], qvel = [x_c', th']
        return np.array([[1, 0, 0, 0], [0, 0, 1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=float)

    @property
    def input_map(self) -> np.ndarray:
        return np.array([[0.0], [1.0]])

    def masses(self) -> dict[str, float]:
        p = self.params
        return {"cart": p.m_cart, "rotor": p.m_rotor, "proof_mass": p.m}

    def params_for_masses(self, masses: Mapping[str, float]) -> ToraParams:
        p = self.params
        m_rotor = float(masses.get("rotor", p.m_rotor))
        return dataclasses.replace(
            p,
            m_cart=float(masses.get("cart", p.m_cart)),
            m_rotor=m_rotor,
            I=p.I * m_rotor / p.m_rotor,  # rotor inertia scales with the rotor's mass
            m=float(masses.get("proof_mass", p.m)),
        )

    def ghost_poses(self, x_r, qpos):
        c = np.array([float(x_r[0]), 0.0, 0.0])
        return [(c, np.array([1.0, 0, 0, 0])), (c + np.array([0, 0, 0.05]), quat_z(float(x_r[2])))]
