"""Inverted pendulum on a cart: thesis eq. (2.47), (3.58) and (4.81).

Seed model (thesis Sec. 2.5.1, 3.5.2, 4.5.2)::

    x1' = x2
    x2' = (g sin x1 - a m l x2^2 sin(2 x1)/2 - eta a cos(x1) u) / (4l/3 - a m l cos^2 x1) + w

with ``a = 1/(m + M)``, ``x1`` the pole angle from the upward vertical (rad), ``x2`` its rate,
``u`` the force on the cart (N; kN with ``eta = 1000`` in eq. 4.81) and ``w`` the disturbance of
eq. (4.81) (zero in eq. 2.47/3.58).

Physical reading.  The ``4l/3 - a m l cos^2`` denominator is exactly the uniform-rod cart-pole
with the cart coordinate eliminated: pole = uniform rod of mass ``m`` and length ``2l`` hinged at
its end on the cart (inertia ``m (2l)^2/12`` about its centre, ``4 m l^2/3`` about the hinge),
cart of mass ``M`` on a frictionless horizontal rail, force ``eta u`` on the cart.  Lagrange's
equations in (cart position ``s``, pole angle ``x1``)::

    (M + m) s'' + m l cos(x1) x1'' - m l sin(x1) x1'^2 = eta u
    m l cos(x1) s'' + (4/3) m l^2 x1'' - m g l sin(x1) = 0

and eliminating ``s''`` gives eq. (2.47) term by term.  Sign convention that makes MuJoCo agree
with the seed's ``- a cos(x1) u`` term: the force is positive along +x and the angle is positive
when the pole top leans towards +x (a hinge about +y with the pole along +z at x1 = 0, so the
pole's centre is at ``(s + l sin x1, l cos x1)``).  Pushing the cart forward then swings the pole
backwards, which is the minus sign of the seed.  With the opposite angle convention the sign of
the ``u`` term would flip.

The MuJoCo model has the cart's slider, which the seed eliminates; the cart position and
velocity are appended after the seed's states (``extra_labels``).

Rail.  The seed states no rail (its model has no cart coordinate).  The cart runs on a rail of
half-length ``RAIL_HALF_LENGTH`` = 2.4 m, the track of the classic cart-pole benchmark (Barto,
Sutton and Anderson 1983; gymnasium's CartPole): the env ends the episode when the cart passes
an end (``rail=`` of :class:`envs.core.TSFuzzyEnv`; ``rail=False`` lets it run freely, as the
seed's model does).  The MJCF draws the rail and its end stops at that length (visual only:
the model has no contacts).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Mapping

import numpy as np

from ..validate import positive
from .common import MujocoPlant, fmt, mjcf_preamble, quat_y


@dataclasses.dataclass(frozen=True)
class CartPoleParams:
    """Physical parameters of the cart-pole (SI units).

    Attributes
    ----------
    m : float
        Pole mass, kg.  Nominal 2.5 (mid-range of m in [2, 3], thesis Sec. 2.5.1 below eq. 2.47;
        Sec. 4.5.2 uses m = 2).
    M : float
        Cart mass, kg.  Nominal 9 (mid-range of M in [8, 10], Sec. 2.5.1; Sec. 4.5.2 uses M = 8).
    l : float
        Half-length of the pole, m (2l = 1 m, Sec. 2.5.1).
    g : float
        Gravitational acceleration g_r, m/s^2 (9.8, Sec. 2.5.1).
    eta : float
        Input gain: force on the cart = eta * u (eq. 4.81: eta = 1000, u in kN; 1 otherwise).
    u_max : float
        Actuator limit |u| <= u_max in units of u (Sec. 2.5.1 / 4.5.2: u in [-1000, 1000]).
    """

    m: float = 2.5
    M: float = 9.0
    l: float = 0.5
    g: float = 9.8
    eta: float = 1.0
    u_max: float = 1000.0


def dynamics(x: np.ndarray, u: float, p: CartPoleParams = CartPoleParams(), w: float = 0.0) -> np.ndarray:
    """Seed equations (2.47) / (3.58); with ``p.eta`` and ``w`` eq. (4.81).

    Parameters
    ----------
    x : array_like, shape (2,)
        ``[x1, x2]``: pole angle from upright (rad) and its rate (rad/s).
    u : float
        Input; the force on the cart is ``p.eta * u`` newtons.
    p : CartPoleParams
    w : float
        Disturbance added to ``x2'`` (eq. 4.81), rad/s^2.

    Returns
    -------
    ndarray, shape (2,)
    """
    x1, x2 = float(x[0]), float(x[1])
    u = float(np.asarray(u).reshape(-1)[0])
    a = 1.0 / (p.m + p.M)
    s, c = math.sin(x1), math.cos(x1)
    num = p.g * s - a * p.m * p.l * x2 * x2 * math.sin(2.0 * x1) / 2.0 - p.eta * a * c * u
    den = 4.0 * p.l / 3.0 - a * p.m * p.l * c * c
    return np.array([x2, num / den + w])


def cart_acceleration(x: np.ndarray, u: float, p: CartPoleParams = CartPoleParams()) -> float:
    """Acceleration of the cart (the coordinate eq. 2.47 eliminates), m/s^2.

    From the first Lagrange equation: ``s'' = a (eta u + m l sin(x1) x2^2 - m l cos(x1) x1'')``.
    """
    x1, x2 = float(x[0]), float(x[1])
    u = float(np.asarray(u).reshape(-1)[0])
    th_dd = dynamics(x, u, p)[1]
    a = 1.0 / (p.m + p.M)
    return a * (p.eta * u + p.m * p.l * math.sin(x1) * x2 * x2 - p.m * p.l * math.cos(x1) * th_dd)


#: half-length of the rail, m (module docstring)
RAIL_HALF_LENGTH = 2.4


def mjcf(p: CartPoleParams = CartPoleParams()) -> str:
    """MJCF of the cart-pole generated from ``p`` (the single source of truth)."""
    L = 2.0 * p.l
    i_rod = p.m * L * L / 12.0
    i_axis = 1e-6 * i_rod  # about the rod's own axis: never excited (planar motion)
    i_cart = p.M * 0.01  # the cart only translates; any positive inertia will do
    preamble = mjcf_preamble(-p.g, texrepeat=20, comment=f"g_r = {p.g} m/s^2 (Sec. 2.5.1); 1 ms semi-implicit Euler; "
                                                         "no contacts in this model")
    rail_lo, rail_hi = fmt(-RAIL_HALF_LENGTH), fmt(RAIL_HALF_LENGTH)  # the rail's ends, m
    return f"""<mujoco model="cartpole">
  <!-- Inverted pendulum on a cart, thesis eq. (2.47) / (3.58) / (4.81).
       Generated by models/plants/cartpole.py:mjcf() from CartPoleParams; do not edit by hand. -->
  {preamble}
  <worldbody>
    <light pos="0 -3 4" dir="0 0.6 -0.8" diffuse="0.5 0.5 0.5"/>
    <geom name="floor" type="plane" pos="0 0 -0.3" size="50 50 0.1" material="grid"/>
    <!-- rail of half-length {fmt(RAIL_HALF_LENGTH)} m (the env ends the episode at its ends) -->
    <geom name="rail" type="capsule" fromto="{rail_lo} 0 -0.06 {rail_hi} 0 -0.06" size="0.015" rgba="0.6 0.6 0.6 1"/>
    <geom name="rail_end_left" type="box" pos="{rail_lo} 0 -0.06" size="0.02 0.08 0.08" rgba="0.8 0.2 0.2 1"/>
    <geom name="rail_end_right" type="box" pos="{rail_hi} 0 -0.06" size="0.02 0.08 0.08" rgba="0.8 0.2 0.2 1"/>
    <body name="cart" pos="0 0 0">
      <camera name="frame" mode="trackcom" pos="0 -3.2 0.45" xyaxes="1 0 0 0 0 1"/>
      <joint name="slider" type="slide" axis="1 0 0"/>
      <!-- cart mass M = {p.M} kg (Sec. 2.5.1: M in [8, 10]) -->
      <inertial pos="0 0 0" mass="{fmt(p.M)}" diaginertia="{fmt(i_cart)} {fmt(i_cart)} {fmt(i_cart)}"/>
      <geom name="cart" type="box" size="0.2 0.12 0.06" rgba="0.3 0.45 0.8 1"/>
      <body name="pole" pos="0 0 0">
        <!-- x1: angle from upright, positive when the top leans to +x (see module docstring) -->
        <joint name="hinge" type="hinge" axis="0 1 0"/>
        <!-- uniform rod: mass m = {p.m} kg, length 2l = {L} m, inertia m(2l)^2/12 about its centre -->
        <inertial pos="0 0 {fmt(p.l)}" mass="{fmt(p.m)}" diaginertia="{fmt(i_rod)} {fmt(i_rod)} {fmt(i_axis)}"/>
        <geom name="pole" type="capsule" fromto="0 0 0 0 0 {fmt(L)}" size="0.025" rgba="0.9 0.6 0.2 1"/>
      </body>
    </body>
    <!-- reference ghost: the pole at the reference angle x_r1, drawn on the cart -->
    <body name="ghost_pole" mocap="true" pos="0 0 0">
      <geom class="ghost" type="capsule" fromto="0 0 0 0 0 {fmt(L)}" size="0.03"/>
    </body>
  </worldbody>
  <actuator>
    <!-- force on the cart = eta u, eta = {p.eta} (eq. 4.81); |u| <= {p.u_max} -->
    <motor name="force" joint="slider" gear="{fmt(p.eta)}" ctrlrange="{fmt(-p.u_max)} {fmt(p.u_max)}"/>
  </actuator>
</mujoco>
"""


class CartPole(MujocoPlant):
    """Cart-pole plant (thesis eq. 2.47 / 3.58 / 4.81) with its MJCF.

    State ``x = [x1, x2]`` (pole angle from upright, rate), extras ``[s, s']`` (cart position
    and velocity), input ``u`` (force on the cart / eta).
    """

    name = "cartpole"
    state_labels = ("x1: pole angle from upright", "x2: pole angular velocity")
    state_units = ("rad", "rad/s")
    extra_labels = ("cart position", "cart velocity")
    extra_units = ("m", "m/s")
    input_labels = ("u: force on the cart / eta",)
    input_units = ("N (kN with eta=1000)",)
    params_type = CartPoleParams
    mass_bodies = ("cart", "pole")
    # a disturbance on x2' (eq. 4.81) is realized as a torque on the pole's hinge
    disturbance_dofs = (1,)
    ghost_bodies = ("ghost_pole",)
    # the cart position (full state [x1, x2, s, s']) runs on a rail of this half-length, m
    rail_state = 2
    rail_half_length = RAIL_HALF_LENGTH

    def _validate(self, p: CartPoleParams) -> None:
        super()._validate(p)
        for k in ("m", "M", "l", "g", "u_max"):
            positive(f"cartpole parameter {k}", getattr(p, k))
        if p.eta == 0:
            raise ValueError("cartpole parameter eta must be nonzero, got 0")

    @property
    def domain(self) -> np.ndarray:
        """Sec. 2.5.1: x1 in [-pi/3, pi/3], x2 in [-4, 4]."""
        return np.array([[-math.pi / 3, math.pi / 3], [-4.0, 4.0]])

    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        return dynamics(x, u, self.params)

    def cart_acceleration(self, x, u) -> float:
        return cart_acceleration(x, u, self.params)

    def mjcf(self) -> str:
        return mjcf(self.params)

    @property
    def S(self) -> np.ndarray:
        # qpos = [s, x1], qvel = [s', x1'];  x_full = [x1, x2, s, s']
        return np.array(
            [[0, 1, 0, 0], [0, 0, 0, 1], [1, 0, 0, 0], [0, 0, 1, 0]], dtype=float
        )

    @property
    def input_map(self) -> np.ndarray:
        return np.array([[self.params.eta], [0.0]])

    def masses(self) -> dict[str, float]:
        return {"cart": self.params.M, "pole": self.params.m}

    def params_for_masses(self, masses: Mapping[str, float]) -> CartPoleParams:
        return dataclasses.replace(
            self.params, M=float(masses.get("cart", self.params.M)), m=float(masses.get("pole", self.params.m))
        )

    def ghost_poses(self, x_r, qpos):
        return [(np.array([qpos[0], 0.0, 0.0]), quat_y(float(x_r[0])))]
