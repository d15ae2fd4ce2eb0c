"""The seeds' perturbation schedules, disturbance signals, reference models and scenarios.

Every preset cites the seed section it comes from.  Names are stable identifiers used as spec
shorthands (``reference="eq3.54"``) and in :data:`SCENARIOS`.

Readings of the seeds that are not literal:

* ``thesis_4.5.1`` square waves: "periodical square waves of period 1 sec with amplitude 1 for
  t <= 5 and 0 otherwise" -- read as +1 on the first half period and -1 on the second (the
  MATLAB ``square`` convention), the same wave for w1 and w2.
* ``eq3.56`` keeps the initial reference state of Sec. 3.5.1 (the text does not repeat it).
* ``seed003``: the chapter gives no initial reference state; zero is used.
* ``buck_setpoint``: the thesis does not print x_d; [2 A, 12 V] is read from Fig. 2.8
  (v_C settles near 12 V, i_L = v_C / R = 2 A).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from tsfuzzy.models.plants import lee4

from .specs import DisturbanceSpec, ReferenceSpec, Sinusoids

__all__ = [
    "PERTURBATION_SCHEDULES",
    "DISTURBANCES",
    "REFERENCES",
    "SCENARIOS",
    "PresetSchedule",
    "PresetDisturbance",
    "PresetReference",
]


# --------------------------------------------------------------------------- mass schedules
def _pole_2_5_1(t):
    """m(t) = 2.5 + 0.5 sin(5t) kg (thesis Sec. 2.5.1)."""
    return 2.5 + 0.5 * np.sin(5.0 * t)


def _cart_2_5_1(t):
    """M(t) = 9 + sin(4t) kg (thesis Sec. 2.5.1 and 3.5.2)."""
    return 9.0 + np.sin(4.0 * t)


def _pole_3_5_2(t):
    """m(t) = 2.5 + 0.5 sin^2(5t) kg (thesis Sec. 3.5.2)."""
    return 2.5 + 0.5 * np.sin(5.0 * t) ** 2


def _link1_5_7_1(t):
    """m1(t) = 1 + 0.05 sin(2t) kg (thesis Sec. 5.7.1)."""
    return 1.0 + 0.05 * np.sin(2.0 * t)


def _link2_5_7_1(t):
    """m2(t) = 1 + 0.05 cos(2t) kg (thesis Sec. 5.7.1)."""
    return 1.0 + 0.05 * np.cos(2.0 * t)


@dataclass(frozen=True)
class PresetSchedule:
    """A seed's time-varying masses: plant name and body -> m(t) in kg."""

    plant: str
    bodies: Mapping[str, Callable[[Any], Any]]
    source: str


PERTURBATION_SCHEDULES: dict[str, PresetSchedule] = {
    "thesis_2.5.1": PresetSchedule("cartpole", {"pole": _pole_2_5_1, "cart": _cart_2_5_1}, "thesis Sec. 2.5.1"),
    "thesis_3.5.2": PresetSchedule("cartpole", {"pole": _pole_3_5_2, "cart": _cart_2_5_1}, "thesis Sec. 3.5.2"),
    "thesis_5.7.1": PresetSchedule("two_link", {"link1": _link1_5_7_1, "link2": _link2_5_7_1}, "thesis Sec. 5.7.1"),
}


# --------------------------------------------------------------------------- disturbances
def square_wave_4_5_1(t):
    """w1 = w2 = unit square wave of period 1 s for t <= 5 s, 0 afterwards (thesis Sec. 4.5.1)."""
    t = np.asarray(t, dtype=float)
    sq = np.where(np.mod(t, 1.0) < 0.5, 1.0, -1.0) * (t <= 5.0)
    return np.stack([sq, sq], axis=-1)


def pole_disturbance_4_5_2(t):
    """w = (5 sin(3t)/(t + 0.1))^2 added to x2' (thesis eq. 4.81, Sec. 4.5.2)."""
    t = np.asarray(t, dtype=float)
    return ((5.0 * np.sin(3.0 * t) / (t + 0.1)) ** 2)[..., None]


def torques_5_7_1(t):
    """w1 = 0.4 cos(10t) cos(2t) + 0.2 e^-t sin(4t), w2 = 0.3 sin(5t) + 0.25 e^-2t (Sec. 5.7.1)."""
    t = np.asarray(t, dtype=float)
    w1 = 0.4 * np.cos(10.0 * t) * np.cos(2.0 * t) + 0.2 * np.exp(-t) * np.sin(4.0 * t)
    w2 = 0.3 * np.sin(5.0 * t) + 0.25 * np.exp(-2.0 * t)
    return np.stack([w1, w2], axis=-1)


#: Seed 003, Sec. 4: w1 = 0.1 sin 2t, w2 = 0.1 cos 2t, w3 = 0.1 cos 2t, w4 = 0.1 sin 2t.
SEED003_DISTURBANCE = Sinusoids(omega=[2.0], sin_amp=[[0.1, 0.0, 0.0, 0.1]], cos_amp=[[0.0, 0.1, 0.1, 0.0]])


@dataclass(frozen=True)
class PresetDisturbance:
    """A seed's disturbance: the plants it applies to and the spec it stands for."""

    plants: tuple[str, ...]
    spec: DisturbanceSpec
    source: str


DISTURBANCES: dict[str, PresetDisturbance] = {
    "thesis_4.5.1": PresetDisturbance(
        ("lee4",), DisturbanceSpec(signal=square_wave_4_5_1, entry="state", D=lee4.D), "thesis Sec. 4.5.1"
    ),
    "thesis_4.5.2": PresetDisturbance(
        ("cartpole",),
        DisturbanceSpec(signal=pole_disturbance_4_5_2, entry="state", D=[[0.0], [1.0]]),
        "thesis eq. 4.81",
    ),
    "thesis_5.7.1": PresetDisturbance(
        ("two_link",), DisturbanceSpec(signal=torques_5_7_1, entry="input"), "thesis Sec. 5.7.1 (D = B)"
    ),
    "seed003": PresetDisturbance(
        ("two_link",), DisturbanceSpec(signal=SEED003_DISTURBANCE, entry="state", D=np.eye(4)), "seed 003 eq. 2, Sec. 4"
    ),
}


# --------------------------------------------------------------------------- reference models
_AR_2 = [[0.0, 1.0], [-4.0, -3.0]]  # eq. 2.49, 3.59, 4.82
_AR_354 = [[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]]  # eq. 3.54, 5.81, seed 003
_AR_356 = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [-1, -2, -3, -4]]  # eq. 3.56


def _sin_cos(n: int, omega: float, sin_amp: dict[int, float], cos_amp: dict[int, float]) -> Sinusoids:
    s = [0.0] * n
    c = [0.0] * n
    for i, a in sin_amp.items():
        s[i] = a
    for i, a in cos_amp.items():
        c[i] = a
    return Sinusoids(omega=[omega], sin_amp=[s], cos_amp=[c])


@dataclass(frozen=True)
class PresetReference:
    """A seed's reference model (the plants it was used with are informative only)."""

    plants: tuple[str, ...]
    spec: ReferenceSpec
    source: str


REFERENCES: dict[str, PresetReference] = {
    "eq2.49": PresetReference(
        ("cartpole",), ReferenceSpec(A_r=_AR_2, r=_sin_cos(2, 1.0, {1: 1.0}, {}), x0=[0, 0]), "thesis eq. 2.49"
    ),
    "eq3.59": PresetReference(
        ("cartpole",), ReferenceSpec(A_r=_AR_2, r=_sin_cos(2, 1.0, {1: 5.0}, {}), x0=[0, 0]), "thesis eq. 3.59"
    ),
    "eq4.82": PresetReference(
        ("cartpole",), ReferenceSpec(A_r=_AR_2, r=_sin_cos(2, 1.0, {1: 5.0}, {}), x0=[0, 0]), "thesis eq. 4.82"
    ),
    "eq3.54": PresetReference(
        ("two_link",),
        ReferenceSpec(A_r=_AR_354, r=_sin_cos(4, 1.0, {1: 8.0}, {3: 8.0}), x0=[-0.5, 0, 0.5, 0]),
        "thesis eq. 3.54/3.55, x_r(0) of Sec. 3.5.1",
    ),
    "eq3.56": PresetReference(
        ("two_link",),
        ReferenceSpec(A_r=_AR_356, r=_sin_cos(4, 2.0, {1: 0.5}, {3: 2.0}), x0=[-0.5, 0, 0.5, 0]),
        "thesis eq. 3.56/3.57",
    ),
    "eq5.81": PresetReference(
        ("two_link",),
        ReferenceSpec(A_r=_AR_354, r=_sin_cos(4, 1.0, {1: 7.0}, {3: 7.0}), x0=[0, 0, 0, 0]),
        "thesis eq. 5.81 (zero initial condition)",
    ),
    "seed003": PresetReference(
        ("two_link",),
        ReferenceSpec(A_r=_AR_354, r=_sin_cos(4, 1.0, {1: 8.0}, {3: 8.0}), x0=[0, 0, 0, 0]),
        "seed 003 Sec. 4: A_r and r(t) = [0, 8 sin t, 0, 8 cos t]",
    ),
    "buck_setpoint": PresetReference(
        ("buck",), ReferenceSpec(A_r=np.zeros((2, 2)), x0=[2.0, 12.0]), "thesis Sec. 2.5.2, x_d read from Fig. 2.8"
    ),
}


# --------------------------------------------------------------------------- scenarios
_PI3 = math.pi / 3

#: Per plant: named bundles of environment keywords reproducing a seed's simulation set-up.
#: Pass ``scenario=<name>`` to an environment; explicit keywords override the bundle.
SCENARIOS: dict[str, dict[str, dict[str, Any]]] = {
    # The thesis's cart-pole model has no cart coordinate (eq. 2.47 eliminates it), so its figures
    # are reproduced without the env's rail (rail=False): the cart runs freely, and the drift is
    # reported in the metrics (cart_max_abs_position, cart_final_velocity).
    "cartpole": {
        "thesis_2.5.1": dict(
            perturbation="thesis_2.5.1", reference="eq2.49", x0=[_PI3, 0.0], init_noise=0.0, t_final=20.0,
            rail=False,
        ),
        # Fig. 2.6's two curves: the fixed masses of the caption (dashed m = 2, M = 8; solid m = 3, M = 10)
        "thesis_2.5.1_m2_M8": dict(params=dict(m=2.0, M=8.0), reference="eq2.49", x0=[_PI3, 0.0], init_noise=0.0,
                                   t_final=20.0, rail=False),
        "thesis_2.5.1_m3_M10": dict(params=dict(m=3.0, M=10.0), reference="eq2.49", x0=[_PI3, 0.0], init_noise=0.0,
                                    t_final=20.0, rail=False),
        # the gravity disturbance of Sec. 2.5.1, w = [0, dg sin x1 / (4l/3 - a m l cos^2 x1)]: exactly the
        # dg-term of eq. (2.47), so it is realized as the plant's gravity g + dg (the MJCF option); dg as
        # printed, "g (6370e3 / 6370e3 + H)", H = 100, read literally dg = g R/(R + H) (gravity ~doubled;
        # the physical g (R/(R + H))^2 - g is -3e-4 m/s^2 for H in m: pass params=dict(g=...) for it),
        # with the time-varying masses of the text
        "thesis_2.5.1_dg": dict(
            params=dict(g=9.8 + 9.8 * 6370e3 / (6370e3 + 100.0)), perturbation="thesis_2.5.1", reference="eq2.49",
            x0=[_PI3, 0.0], init_noise=0.0, t_final=20.0, rail=False,
        ),
        # The eq. (3.59) reference swings to +-1.18 rad, beyond the model's domain |x1| <= pi/3
        # (and the transient from pi/3 reaches |x2| > 4): the thesis's Fig. 3.9 runs outside the
        # domain it designed for, so the scenario only ends the episode when the pole falls.
        "thesis_3.5.2": dict(
            perturbation="thesis_3.5.2", reference="eq3.59", x0=[_PI3, 0.0], init_noise=0.0, t_final=20.0,
            Q=1e5 * np.eye(2), R=np.eye(1), domain=[[-math.pi / 2, math.pi / 2], [-math.inf, math.inf]],
            rail=False,
        ),
        "thesis_4.5.2": dict(
            params=dict(m=2.0, M=8.0, eta=1000.0), disturbance="thesis_4.5.2", reference="eq4.82",
            x0=[_PI3, 0.0], init_noise=0.0, t_final=15.0,
            domain=[[-75 * math.pi / 180, 75 * math.pi / 180], [-6.0, 6.0]], Q=100 * np.eye(2), rail=False,
        ),
    },
    "two_link": {
        "thesis_3.5.1": dict(
            reference="eq3.54", x0=[0.5, 0.0, -0.5, 0.0], init_noise=0.0, t_final=30.0,
            Q=25e3 * np.eye(4), R=np.diag([0.5, 0.5]),
        ),
        "thesis_3.5.1_eq3.56": dict(
            reference="eq3.56", x0=[0.5, 0.0, -0.5, 0.0], init_noise=0.0, t_final=30.0,
            Q=25e3 * np.eye(4), R=np.diag([0.5, 0.5]),
        ),
        "thesis_5.7.1": dict(
            perturbation="thesis_5.7.1", disturbance="thesis_5.7.1", reference="eq5.81",
            x0=[0.0, 0.0, 0.0, 0.0], init_noise=0.0, t_final=20.0, Q=0.01 * np.eye(4),
            domain=[[-_PI3, _PI3], [-5.0, 5.0], [-_PI3, _PI3], [-5.0, 5.0]],
        ),
        # Figs. 5.6-5.8: the same set-up from x(0) = [0.5, 0, -0.5, 0], x_r(0) = [-0.5, 0, 0.5, 0]
        "thesis_5.7.1_x0": dict(
            perturbation="thesis_5.7.1", disturbance="thesis_5.7.1",
            reference=ReferenceSpec(A_r=_AR_354, r=_sin_cos(4, 1.0, {1: 7.0}, {3: 7.0}), x0=[-0.5, 0.0, 0.5, 0.0]),
            x0=[0.5, 0.0, -0.5, 0.0], init_noise=0.0, t_final=20.0, Q=0.01 * np.eye(4),
            domain=[[-_PI3, _PI3], [-5.0, 5.0], [-_PI3, _PI3], [-5.0, 5.0]],
        ),
        "seed003_stabilization": dict(
            params=dict(g=9.8), delay=0.024, x0=[1.2, 0.0, -1.2, 0.0], init_noise=0.0, t_final=10.0,
        ),
        "seed003_tracking": dict(
            params=dict(g=9.8), delay=0.030, reference="seed003", disturbance="seed003",
            x0=[0.5, 0.0, -0.5, 0.0], init_noise=0.0, t_final=20.0,
        ),
    },
    "tora": {
        "thesis_2.5.3": dict(x0=[1.0, 0.0, 0.0, 0.0], init_noise=0.0, t_final=100.0),
    },
    "flexjoint": {
        # x(0) printed as "[,,,]" (digits 0/1 lost); [1, 0, 0, 0] fits the axes of Fig. 3
        "seed001": dict(x0=[1.0, 0.0, 0.0, 0.0], init_noise=0.0, t_final=10.0),
    },
    "lee4": {
        "thesis_4.5.1": dict(disturbance="thesis_4.5.1", x0=[0.0, 0.0, 0.0, 0.0], init_noise=0.0, t_final=15.0),
        # Figs. 4.4-4.5 start at x1(0) = 0.8 = a, on the model's domain bound, and the fixed-LF
        # gains of Table 4.1 need |u| ~ 360 at t = 0 and swing x1 to about -2 (the axis of
        # Fig. 4.4): the actuator limit is lifted to 1000 and the episode ends only outside
        # |x1| <= 2.5, |x3| <= 1.5.  Those gains also need a control period of about 1 ms: at the
        # env's default 10 ms hold they diverge within a few periods, while control_dt = physics_dt
        # = 1 ms (RK4) completes and matches a 0.1 ms run (measured: |u|max 357.2 N both ways, 2 s);
        # Table 4.1's PLF gains run at the default step (measured: |u| <= 98, |x| < 0.011 at 15 s).
        "thesis_4.5.1_x0": dict(x0=[0.8, 0.1, -0.1, -0.5], init_noise=0.0, t_final=15.0, params=dict(u_max=1000.0),
                                domain=[[-2.5, 2.5], [-math.inf, math.inf], [-1.5, 1.5], [-math.inf, math.inf]]),
        # the same start with the square waves of Sec. 4.5.1 on (the text does not say whether
        # Figs. 4.4-4.5 had them; scripts/thesis_ch4.py --parts figs_4_2_5 runs both)
        "thesis_4.5.1_x0_w": dict(disturbance="thesis_4.5.1", x0=[0.8, 0.1, -0.1, -0.5], init_noise=0.0, t_final=15.0,
                                  params=dict(u_max=1000.0),
                                  domain=[[-2.5, 2.5], [-math.inf, math.inf], [-1.5, 1.5], [-math.inf, math.inf]]),
    },
    "buck": {
        "thesis_2.5.2": dict(
            perturbation=dict(scale_range={"V_in": (0.9, 1.1)}), reference="buck_setpoint",
            x0=[0.0, 0.0], init_noise=0.0, t_final=0.02,
        ),
    },
}


def apply_scenario(plant_name: str, scenario: str | None, params: Any, kwargs: dict) -> tuple[Any, dict]:
    """Merge a scenario of :data:`envs.presets.SCENARIOS` under explicit keywords.

    Explicit keywords win; a ``params`` dict is merged field by field over the scenario's.
    """
    if scenario is None:
        return params, kwargs
    table = SCENARIOS.get(plant_name, {})
    if scenario not in table:
        raise ValueError(f"unknown scenario {scenario!r} for {plant_name}; scenarios: {sorted(table)}")
    merged = dict(table[scenario])
    sc_params = merged.pop("params", None)
    for k, v in kwargs.items():
        if v is not None:
            merged[k] = v
    if params is None:
        params = sc_params
    elif isinstance(params, Mapping) and sc_params is not None:
        params = {**sc_params, **params}
    return params, merged
