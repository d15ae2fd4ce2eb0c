"""The sources without a certificate: a baseline policy by name (:class:`BaselineSource`, the
policies of :mod:`controllers.baselines`) and any callable ``obs -> action`` (:class:`CallableSource`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ..baselines import (
    BASELINES,
    CT_BANDWIDTH,
    ComputedTorquePolicy,
    FeedforwardLinearPolicy,
    LinearPolicy,
    ZeroPolicy,
    check_full_actuation,
    ct_step_limit,
    library_model_for,
    lqr_gain,
)
from ..certificate import no_certificate
from .compatibility import _layout, _rate_layout, check_model_compatible


@dataclass
class BaselineSource:
    """A baseline policy (:mod:`controllers.baselines`), by name:

    * ``"zero"``: u = 0;
    * ``"lqr"``: u = K (x - x_r), K from :func:`lqr_gain` with weights ``Q``/``R``, else the env's
      reward weights;
    * ``"lqr-ff"``: u = u_ff + K (x - x_r), the same K plus the model-matching feed-forward
      u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu) of the T-S model ``model``
      (:class:`FeedforwardLinearPolicy`).  Which model: ``model`` if given (a
      :class:`~models.ts_model.TSModel` or a library name) -- the CLI passes the model of the
      first ``--design``, the certified design the baseline is compared with -- else the
      library's model of the env's plant (:func:`library_model_for`: ``two_link_9rule`` for the
      two-link); ``model_from`` says where it came from in the policy description;
    * ``"computed-torque"``: inverse dynamics of the plant's nominal MJCF plus a critically
      damped PD of bandwidth ``bandwidth`` rad/s (:class:`ComputedTorquePolicy`; fully actuated
      MuJoCo plants only).

    The two feed-forward baselines need x_r' in the observation: :meth:`defaults` asks for the
    env keyword ``reference_rate=True`` (:func:`envs.config.env_kwargs` applies it only where
    the set-up has a reference model; without one they regulate to the origin).
    """

    name: str
    Q: Any = None
    R: Any = None
    label: str | None = None
    model: Any = None
    model_from: str | None = None
    bandwidth: float | None = None
    path = None

    def __post_init__(self):
        if self.name not in BASELINES:
            raise ValueError(f"unknown baseline {self.name!r}; baselines: {', '.join(BASELINES)}")
        if self.label is None:
            self.label = self.name
        if self.bandwidth is not None:
            w = self.bandwidth
            if isinstance(w, bool) or not isinstance(w, (int, float, np.floating)) or not (math.isfinite(w) and w > 0):
                raise ValueError(f"the computed-torque bandwidth must be a positive number of rad/s, got {w!r}")
            self.bandwidth = float(w)

    @property
    def kind(self) -> str:
        return f"baseline:{self.name}"

    def defaults(self, n_x: int) -> dict[str, Any]:
        return {"reference_rate": True} if self.name in ("computed-torque", "lqr-ff") else {}

    def cost_weights(self, n_x: int, n_u: int):
        return None, None

    def policy_for(self, env) -> tuple[Callable, dict]:
        u = env.unwrapped
        desc: dict[str, Any] = {"label": self.label, "kind": self.kind}
        if self.name == "zero":
            return ZeroPolicy(u.n_u), desc
        xi, ri = _layout(env)
        di = _rate_layout(env, ri, self.name)
        if self.name == "computed-torque":
            return self._computed_torque(env, ri, di, desc)
        Q = u.Q if self.Q is None else np.asarray(self.Q, dtype=float)
        R = u.R if self.R is None else np.asarray(self.R, dtype=float)
        K, _ = lqr_gain(u.plant, Q, R)
        desc.update(K=K.tolist(), Q=np.asarray(Q).tolist(), R=np.asarray(R).tolist())
        if self.name == "lqr":
            desc["law"] = "u = K (x - x_r)" if ri else "u = K x"
            return LinearPolicy(K, xi, ri), desc
        model, origin = self._ff_model(env)
        pol = FeedforwardLinearPolicy(K, model, xi, ri, di)
        desc.update(law="u = u_ff + K (x - x_r), u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu)" if ri
                    else "u = u_ff + K x, u_ff = -B_mu^+ a0_mu (no reference: x_r = x_r' = 0)",
                    feedforward_model=model.name, feedforward_model_from=origin)
        return pol, desc

    def step_requirement(self, integrator: str = "semi_implicit_euler") -> dict[str, Any] | None:
        """computed-torque: the largest physics step that keeps its nominal error loop
        e'' + 2 omega e' + omega^2 e = 0 stable with the input held over one step
        (:func:`controllers.baselines.ct_step_limit`, three quarters of the limit, the margin of
        :data:`controllers.stepsize.STEP_BOUNDS`); None for the other baselines."""
        if self.name != "computed-torque":
            return None
        w = CT_BANDWIDTH if self.bandwidth is None else self.bandwidth
        bound = 0.75 * ct_step_limit(integrator)
        return {"max_step": bound / w, "lambda_max": w, "bound": bound, "integrator": integrator,
                "modes": "nominal error poles at -omega (double)"}

    def _computed_torque(self, env, ri, di, desc):
        u = env.unwrapped
        check_full_actuation(u.plant)
        m = u.plant.load_model()
        lim = m.actuator_ctrllimited.astype(bool)
        lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
        if np.any(lim & ((lo != u.plant.u_low) | (hi != u.plant.u_high))):
            raise ValueError(f"the MJCF ctrlrange of {u.plant.name} ({m.actuator_ctrlrange.tolist()}) is not the env's "
                             f"action limits ({np.asarray(u.plant.u_low).tolist()}, "
                             f"{np.asarray(u.plant.u_high).tolist()}): computed torque saturates at the ctrlrange")
        w = CT_BANDWIDTH if self.bandwidth is None else self.bandwidth
        pol = ComputedTorquePolicy(u.plant, list(range(u.n_state)), ri, di, bandwidth=w)
        desc.update(law="u = B_act^-1 ID(q, q', q''_r + Kd (q'_r - q') + Kp (q_r - q)) (mj_inverse, nominal MJCF), "
                        "saturated at the ctrlrange" if ri else
                        "u = B_act^-1 ID(q, q', -Kd q' - Kp q) (mj_inverse, nominal MJCF; no reference: regulation "
                        "to the origin), saturated at the ctrlrange",
                    bandwidth=w, Kp=pol.Kp, Kd=pol.Kd, model="nominal MJCF of the plant (no perturbation)")
        return pol, desc

    def _ff_model(self, env):
        """(model, where it came from) of the lqr-ff feed-forward, checked against the env."""
        from ..cli import load_model

        u = env.unwrapped
        model, origin = self.model, self.model_from
        if model is None:
            model, origin = library_model_for(u.plant.name), "the model library's model of the plant"
        elif isinstance(model, str):
            model, origin = load_model(model), origin or f"model {model!r}"
        origin = origin or "given"
        if getattr(model, "E", None) is not None or not hasattr(model, "matching_input"):
            raise ValueError(f"the lqr-ff feed-forward needs an explicit T-S model x' = sum mu_i (A_i x + B_i u); "
                             f"{getattr(model, 'name', type(model).__name__)!r} ({origin}) is a descriptor model")
        check_model_compatible(model, env, f"the lqr-ff feed-forward model ({origin})")
        return model, origin

    def assess(self, traj, conditions) -> dict[str, Any]:
        return no_certificate("baseline policy: no certificate")


@dataclass
class CallableSource:
    """Any callable ``policy(obs) -> action`` (no certificate)."""

    policy: Callable
    label: str | None = None
    path = None
    kind = "policy"

    def __post_init__(self):
        if self.label is None:
            self.label = type(self.policy).__name__

    def defaults(self, n_x: int) -> dict[str, Any]:
        return {}

    def cost_weights(self, n_x: int, n_u: int):
        return None, None

    def policy_for(self, env) -> tuple[Callable, dict]:
        return self.policy, {"label": self.label, "kind": self.kind}

    def assess(self, traj, conditions) -> dict[str, Any]:
        return no_certificate("user policy: no certificate")
