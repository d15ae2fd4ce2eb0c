"""Flexible-joint inverted pendulum: seed 001 eq. (17)-(22) (Liu, Sun, Sun, Li; homotopy BMI paper).

Seed equations (with ``th1`` the rotor angle, ``th2`` the pendulum angle from upright)::

    I1 th1'' + I2 th2'' = m g l sin th2 + u                                     (17)
    I2 th2'' = -(beta_d/eps)(th2' - th1') - (beta_s/eps^2)(th2 - th1) + m g l sin th2   (18)

and with ``x1 = th2``, ``x2 = th2'``, ``x3 = (th2 - th1)/eps^2``, ``x4 = (th2' - th1')/eps``::

    x1' = x2                                                                   (19)
    x2' = (m g l sin x1 - beta_s x3 - beta_d x4) / I2                          (20)
    x3' = x4 / eps                                                             (21)
    x4' = (m g l sin x1 / I2 - beta_s x3 / Ip - beta_d x4 / Ip) / eps - u / (eps I1)   (22)

with ``Ip = I1 I2 / (I1 + I2)``.  ``I2`` is the pendulum's inertia about the pivot (it multiplies
``th2''`` against the gravity torque ``m g l sin th2`` about the pivot).

Recovered parameters.  The extraction lost every digit 0 and 1 and every minus sign
("I = kgm 2, m = kg, l = m, ... beta_s = 3Nm, beta_d = 3Nmsec and eps = .."), but the T-S
matrices kept ``A1 = [. 7.35 .5 2.25 . 73.5 35. 52.5]``, ``A2 = [. .5 2.25 . 35. 52.5]``.  With
``sin x1 = (sin x1/x1) x1`` the two rules have ``sin x1/x1 = 1`` (A1) and ``= 0`` (A2, the bound
at ``x1 = +-pi``), so::

    A = [[0, 1, 0, 0], [r mgl/I2, 0, -beta_s/I2, -beta_d/I2],
         [0, 0, 0, 1/eps], [r mgl/(eps I2), 0, -beta_s/(eps Ip), -beta_d/(eps Ip)]],
    B = [0, 0, 0, -1/(eps I1)]^T

with ``r = 1`` or ``0``.  The unique reading consistent with the surviving digits and with the
lost ones being only 0s and 1s is::

    m = 1 kg, l = 1 m, g = 9.8 m/s^2, I1 = 1 kg m^2, I2 = 4/3 kg m^2, eps = 0.1,
    beta_s = 2 N m/rad, beta_d = 3 N m s/rad

check: ``mgl/I2 = 7.35``, ``mgl/(eps I2) = 73.5``, ``beta_s/I2 = 1.5``, ``beta_d/I2 = 2.25``,
``1/eps = 10``, ``1/Ip = 1.75``, ``beta_s/(eps Ip) = 35``, ``beta_d/(eps Ip) = 52.5``,
``B = [0, 0, 0, -10]`` (all digits 0/1: lost, as printed "B = B2 =").  ``I2 = 4/3 = m (2l)^2/3``
is a uniform rod of mass 1 kg and length 2 m about its end, centre of mass at l = 1 m.  The text
prints beta_s = 3, but no value other than 2 fits A1 and A2 (beta_s = 3 would give 2.25 and
52.5 in the beta_s column, duplicating the beta_d column): the matrices are taken as the truth.
The lost initial state "x(0) = [,,,]" consists of 0s and 1s only.

MuJoCo model: rotor (hinge ``rotor``, absolute angle th1) with the pendulum (hinge ``shaft``,
relative angle ``phi = th2 - th1``) as its child; the shaft joint carries stiffness
``beta_s/eps^2`` and damping ``beta_d/eps``; the motor drives the rotor joint.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping

import numpy as np

from ..validate import positive
from .common import MujocoPlant, fmt, mjcf_preamble, quat_y


@dataclasses.dataclass(frozen=True)
class FlexJointParams:
    """Physical parameters of the flexible-joint pendulum (recovered reading, module docstring).

    Attributes
    ----------
    I1 : float
        Rotor inertia about its axis, kg m^2 (1).
    I2 : float
        Pendulum inertia about the pivot, kg m^2 (4/3 = m (2l)^2/3).
    m : float
        Pendulum mass, kg (1).
    l : float
        Pivot to pendulum centre of mass, m (1).
    g : float
        Gravity, m/s^2 (9.8).
    beta_s : float
        Shaft spring constant (times eps^2 in eq. 18), N m/rad (2).
    beta_d : float
        Shaft damping (times eps in eq. 18), N m s/rad (3).
    eps : float
        Singular-perturbation parameter (0.1).
    m_rotor : float
        Rotor mass, kg (1; not in the seed -- it sits on the axis and only scales I1).
    u_max : float
        Torque limit, N m (20; the seed gives none).
    """

    I1: float = 1.0
    I2: float = 4.0 / 3.0
    m: float = 1.0
    l: float = 1.0
    g: float = 9.8
    beta_s: float = 2.0
    beta_d: float = 3.0
    eps: float = 0.1
    m_rotor: float = 1.0
    u_max: float = 20.0

    @property
    def Ip(self) -> float:
        """``Ip = I1 I2 / (I1 + I2)`` (below eq. 22)."""
        return self.I1 * self.I2 / (self.I1 + self.I2)


def dynamics(x: np.ndarray, u: float, p: FlexJointParams = FlexJointParams()) -> np.ndarray:
    """Seed 001 eq. (19)-(22); ``x = [th2, th2', (th2-th1)/eps^2, (th2'-th1')/eps]``."""
    x1, x2, x3, x4 = (float(v) for v in x)
    u = float(np.asarray(u).reshape(-1)[0])
    mgl = p.m * p.g * p.l
    s = math.sin(x1)
    return np.array(
        [
            x2,
            (mgl * s - p.beta_s * x3 - p.beta_d * x4) / p.I2,
            x4 / p.eps,
            (mgl * s / p.I2 - p.beta_s * x3 / p.Ip - p.beta_d * x4 / p.Ip) / p.eps - u / (p.eps * p.I1),
        ]
    )


def ts_matrices(p: FlexJointParams = FlexJointParams()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The exact two-rule T-S model ``(A1, A2, B)`` of seed 001 (sin x1/x1 = 1 and 0)."""
    mgl = p.m * p.g * p.l

    def A(r: float) -> np.ndarray:
        return np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [r * mgl / p.I2, 0.0, -p.beta_s / p.I2, -p.beta_d / p.I2],
                [0.0, 0.0, 0.0, 1.0 / p.eps],
                [r * mgl / (p.eps * p.I2), 0.0, -p.beta_s / (p.eps * p.Ip), -p.beta_d / (p.eps * p.Ip)],
            ]
        )

    B = np.array([[0.0], [0.0], [0.0], [-1.0 / (p.eps * p.I1)]])
    return A(1.0), A(0.0), B


def mjcf(p: FlexJointParams = FlexJointParams()) -> str:
    """MJCF of the flexible-joint pendulum generated from ``p`` (the single source of truth)."""
    i_com = p.I2 - p.m * p.l**2
    stiff = p.beta_s / p.eps**2
    damp = p.beta_d / p.eps
    L = 2.0 * p.l
    return f"""<mujoco model="flexjoint">
  <!-- Flexible-joint inverted pendulum, seed 001 eq. (17)-(22), recovered parameters
       (models/plants/flexjoint.py docstring).
       Generated by models/plants/flexjoint.py:mjcf() from FlexJointParams; do not edit by hand. -->
  {mjcf_preamble(-p.g)}
  <worldbody>
    <light pos="0 -4 4" dir="0 0.7 -0.7" diffuse="0.5 0.5 0.5"/>
    <camera name="frame" pos="0 {fmt(-2.7 * L)} 0" xyaxes="1 0 0 0 0 1"/>
    <geom name="backdrop" type="plane" pos="0 1 0" zaxis="0 -1 0" size="{fmt(2 * L)} {fmt(2 * L)} 0.1" material="grid"/>
    <body name="rotor" pos="0 0 0">
      <!-- th1: rotor angle, driven by the motor -->
      <joint name="rotor" type="hinge" axis="0 1 0" damping="0"/>
      <!-- rotor inertia I1 = {p.I1} kg m^2 about its axis (mass {p.m_rotor} kg on the axis) -->
      <inertial pos="0 0 0" mass="{fmt(p.m_rotor)}" diaginertia="{fmt(p.I1)} {fmt(p.I1)} {fmt(p.I1)}"/>
      <geom name="rotor" type="cylinder" fromto="0 -0.1 0 0 -0.02 0" size="0.2" rgba="0.5 0.5 0.55 1"/>
      <geom name="marker" type="box" pos="0 -0.11 0.14" size="0.02 0.01 0.05" rgba="0.9 0.2 0.2 1"/>
      <body name="pendulum" pos="0 0 0">
        <!-- flexible shaft: phi = th2 - th1, spring beta_s/eps^2 = {stiff:.6g}, damper beta_d/eps = {damp:.6g} -->
        <joint name="shaft" type="hinge" axis="0 1 0" stiffness="{fmt(stiff)}" damping="{fmt(damp)}" springref="0"/>
        <!-- rod: mass m = {p.m} kg, centre of mass at l = {p.l} m, I2 = {p.I2:.6g} kg m^2 about the pivot -->
        <inertial pos="0 0 {fmt(p.l)}" mass="{fmt(p.m)}" diaginertia="{fmt(i_com)} {fmt(i_com)} {fmt(1e-6 * i_com)}"/>
        <geom name="pendulum" type="capsule" fromto="0 0.02 0 0 0.02 {fmt(L)}" size="0.04" rgba="0.9 0.6 0.2 1"/>
      </body>
    </body>
    <!-- reference ghost: the pendulum at the reference angle x_r1 -->
    <body name="ghost_pendulum" mocap="true" pos="0 0 0">
      <geom class="ghost" type="capsule" fromto="0 0.05 0 0 0.05 {fmt(L)}" size="0.045"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="torque" joint="rotor" gear="1" ctrlrange="{fmt(-p.u_max)} {fmt(p.u_max)}"/>
  </actuator>
</mujoco>
"""


class FlexJoint(MujocoPlant):
    """Flexible-joint inverted pendulum (seed 001 eq. 17-22) with its MJCF.

    State ``[th2, th2', (th2-th1)/eps^2, (th2'-th1')/eps]``, input: rotor torque u.
    """

    name = "flexjoint"
    state_labels = (
        "x1: pendulum angle from upright",
        "x2: pendulum rate",
        "x3: shaft twist / eps^2",
        "x4: shaft twist rate / eps",
    )
    state_units = ("rad", "rad/s", "rad", "rad/s")
    input_labels = ("u: rotor torque",)
    input_units = ("N m",)
    params_type = FlexJointParams
    mass_bodies = ("rotor", "pendulum")
    disturbance_dofs = (0, 1)
    ghost_bodies = ("ghost_pendulum",)

    def _validate(self, p: FlexJointParams) -> None:
        super()._validate(p)
        for k in ("I1", "I2", "m", "l", "g", "beta_s", "beta_d", "eps", "m_rotor", "u_max"):
            positive(f"flexjoint parameter {k}", getattr(p, k))
        if not p.I2 > p.m * p.l**2:
            raise ValueError(f"flexjoint needs I2 > m l^2 (inertia about the pivot), got I2={p.I2!r}")

    @property
    def domain(self) -> np.ndarray:
        """The two-rule model covers x1 in [-pi, pi] (sin x1/x1 >= 0); others unbounded."""
        inf = np.inf
        return np.array([[-math.pi, math.pi], [-inf, inf], [-inf, inf], [-inf, inf]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        return dynamics(x, u, self.params)

    def ts_matrices(self):
        return ts_matrices(self.params)

    def mjcf(self) -> str:
        return mjcf(self.params)

    @property
    def S(self) -> np.ndarray:
        # qpos = [th1, phi], qvel = [th1', phi'];  th2 = th1 + phi
        e = self.params.eps
        return np.array(
            [[1, 1, 0, 0], [0, 0, 1, 1], [0, 1 / e**2, 0, 0], [0, 0, 0, 1 / e]], dtype=float
        )

    @property
    def input_map(self) -> np.ndarray:
        return np.array([[1.0], [0.0]])

    def masses(self) -> dict[str, float]:
        return {"rotor": self.params.m_rotor, "pendulum": self.params.m}

    def params_for_masses(self, masses: Mapping[str, float]) -> FlexJointParams:
        p = self.params
        mr = float(masses.get("rotor", p.m_rotor))
        mp = float(masses.get("pendulum", p.m))
        return dataclasses.replace(p, m_rotor=mr, I1=p.I1 * mr / p.m_rotor, m=mp, I2=p.I2 * mp / p.m)

    def ghost_poses(self, x_r, qpos):
        return [(np.zeros(3), quat_y(float(x_r[0])))]
