"""Policy sources for the testbed: what drives the plant, and how a run is judged.

A *source* is the design side of an episode.  It satisfies the duck-typed protocol that
:mod:`envs.testbed` defines (``envs.testbed.Source``), so this module never imports ``envs``:

* ``label`` (str), ``kind`` ("design", "baseline:zero", "baseline:lqr", "policy"), ``path``;
* ``defaults(n_x) -> dict`` -- env keywords the source suggests (a design's x(0));
* ``cost_weights(n_x, n_u) -> (Q, R)`` -- the weights of the realized cost J (None: the env's);
* ``policy_for(env) -> (policy, description)`` -- the callable ``obs -> action`` on ``env``'s
  observation layout (read from ``env.unwrapped``: ``n_x, n_u, obs_slices, reference, plant,
  Q, R``), ``ValueError`` if the source does not fit the plant;
* ``assess(traj, conditions) -> dict`` -- the certificate entry of metrics.json
  (:func:`controllers.certificate.check_certificate` for designs, "no certificate" otherwise);
* optional ``step_requirement(integrator) -> dict | None`` -- the largest physics step that
  resolves the loop (designs: :func:`controllers.stepsize.step_requirement`); the testbed picks
  or refuses the step with it (``envs.testbed.resolve_step``).

:func:`load_source` turns a design file, a :class:`~controllers.lmi.result.DesignResult`, a
baseline name or a callable into a source.
"""
from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .baselines import BASELINES, LinearPolicy, ZeroPolicy, lqr_gain
from .certificate import check_certificate, no_certificate

__all__ = ["DesignSource", "BaselineSource", "CallableSource", "load_source", "check_compatible", "mass_issue"]


def _layout(env, n_model: int | None = None) -> tuple[list[int], list[int] | None]:
    """(observation indices of the policy's state, of x_r or None).  ``n_model``: the design
    model's state count -- the seed states, or the seed states and the extras (a model with the
    cart-pole's cart, observation [x, extras, x_r])."""
    u = env.unwrapped
    xi = list(range(u.n_x if n_model is None else n_model))
    sl = u.obs_slices["x_r"]
    ri = list(range(sl.start, sl.stop)) if u.reference is not None else None
    return xi, ri


def _unit(name: str) -> str | None:
    """The unit in a model state name "theta [rad]" -> "rad" (None without one)."""
    name = str(name)
    if name.endswith("]") and "[" in name:
        return name[name.rindex("[") + 1:-1].strip().replace(" ", "")
    return None


def check_compatible(design, env, label: str = "design") -> None:
    """ValueError unless ``design`` fits this env's plant -- always, however the design was
    loaded (``trust=True`` / ``--trust-design`` skips only the file's integrity check):

    * the model's states and inputs are the plant's (counts), its plant name (``meta.plant``,
      where given) is the env's;
    * the state units of the model's state names ("i_L [A]") are the env's (catches a design
      for another plant of the same size whose plant name was removed);
    * the rule base's premises read plant states that the observation has;
    * the feedback gains K / K1 / K2 are (rules, inputs, states).
    """
    u = env.unwrapped
    m = design.model
    env_name = u.spec.id if u.spec else type(u).__name__
    plant = (m.meta or {}).get("plant")
    what = (f"{label} is for model {m.name!r} (plant {plant or '?'}, {m.n_states} states, {m.n_inputs} inputs); "
            f"{env_name} is plant {u.plant.name!r} with {u.n_x} states and {u.n_u} inputs")
    full = _full_state_model(design, env)
    if (m.n_states != u.n_x and not full) or m.n_inputs != u.n_u or (plant is not None and plant != u.plant.name):
        raise ValueError(what)
    if full and design.law != "regulation":
        raise ValueError(f"{label}: model {m.name!r} has the plant's extra states too ({m.n_states} = {u.n_x} + "
                         f"{u.n_extra}); only regulation laws are run on such models (the reference has {u.n_x} states)")
    units = getattr(u.plant, "state_units", None)
    if full:
        units = tuple(units or ()) + tuple(getattr(u.plant, "extra_units", ()) or ())
    if units and m.state_names and len(m.state_names) == len(units):
        for i, (nm, eu) in enumerate(zip(m.state_names, units)):
            mu = _unit(nm)
            eu = str(eu).strip().replace(" ", "")
            if mu is not None and eu and mu not in ("-", "") and eu != "-" and mu != eu:
                raise ValueError(f"{what}; state {i + 1} is {nm!r} in the model but in {eu} on the plant")
    top = m.rule_base.max_state_index
    if top >= (m.n_states if full else u.n_x):
        raise ValueError(f"{label}: the rule base of model {m.name!r} reads state {top} (0-based), "
                         f"but {env_name}'s observation has {u.n_x} plant states")
    r = m.rule_base.n_rules
    n = m.n_states if full else u.n_x
    for k in ("K", "K1", "K2"):
        if k not in design.gains:
            continue
        K = np.asarray(design.gains[k])
        if K.shape != (r, u.n_u, n):
            raise ValueError(f"{label}: gain {k} has shape {K.shape}; {env_name} needs ({r}, {u.n_u}, {n}) "
                             f"(rules, inputs, states)")


def _full_state_model(design, env) -> bool:
    """The design's model has the plant's seed states and its extras (e.g. the cart-pole's cart
    position and velocity), in the observation's order."""
    u = env.unwrapped
    return u.n_extra > 0 and design.model.n_states == u.n_x + u.n_extra


def _mass_fields(plant, body: str, nominal: Mapping[str, float]) -> set[str]:
    """The parameter fields that follow ``body``'s mass."""
    p0 = plant.params_for_masses(dict(nominal))
    p1 = plant.params_for_masses({**nominal, body: nominal[body] * 1.5})
    return {f.name for f in dataclasses.fields(p0) if getattr(p0, f.name) != getattr(p1, f.name)}


def mass_issue(plant, nominal: Mapping[str, float], design, masses: np.ndarray, names: Sequence[str]) -> str:
    """"" if the run's masses are those the design's model covers, else why not.

    Robust designs (norm-bounded uncertainty) cover the model's ``<param>_range`` entries of
    ``model.meta["params"]``; nominal designs the nominal values there.  Masses map to the
    analytic parameters through the plant's ``params_for_masses`` (``nominal``: the env's
    nominal masses).  Plants without that map (ODE plants) or models without
    ``meta["params"]`` are not checked; a body whose mass no parameter of ``meta["params"]``
    follows is covered only at its nominal mass.
    """
    meta = (design.model.meta or {}).get("params") or {}
    if not meta or not hasattr(plant, "params_for_masses") or masses.size == 0:
        return ""
    robust = design.params.get("robust", design.method == "robust") is True
    issues = []
    lo, hi = masses.min(axis=0), masses.max(axis=0)
    for i, b in enumerate(names):
        fields = [f for f in _mass_fields(plant, b, nominal) if f in meta]
        off = [float(v) for v in (lo[i], hi[i]) if abs(float(v) - float(nominal[b])) > 1e-9 * float(nominal[b])]
        if not fields and off:
            issues.append(f"{b} mass {max(off, key=lambda v: abs(v - nominal[b])):.4g} (nominal {nominal[b]:g}): "
                          "the model states no parameter that follows it")
        for v in sorted({float(lo[i]), float(hi[i])}):
            p = plant.params_for_masses({**nominal, b: v})
            for f in fields:
                val = float(getattr(p, f))
                rng = meta.get(f"{f}_range")
                if robust and rng is not None:
                    if not (rng[0] - 1e-12 <= val <= rng[1] + 1e-12):
                        issues.append(f"{b} mass gives {f} = {val:.4g}, outside the model's range "
                                      f"[{rng[0]:g}, {rng[1]:g}]")
                else:
                    ref = float(meta[f])
                    if abs(val - ref) > 1e-9 * max(1.0, abs(ref)):
                        issues.append(f"{b} mass gives {f} = {val:.4g}, the model's is {ref:g}"
                                      + ("" if robust else " (nominal design)"))
    issues = list(dict.fromkeys(issues))
    if not issues:
        return ""
    return "masses outside the model: " + "; ".join(issues[:3]) + ("; ..." if len(issues) > 3 else "")


def model_masses(plant, nominal: Mapping[str, float], design) -> dict[str, float]:
    """The design model's nominal mass of each body (``model.meta["params"]``: the field that
    follows the body's mass and equals it at the env's nominal masses, e.g. the cart-pole's M
    and m), else the env's nominal mass."""
    meta = (design.model.meta or {}).get("params") or {}
    out = {}
    for b, v in nominal.items():
        out[b] = float(v)
        if meta and hasattr(plant, "params_for_masses"):
            p0 = plant.params_for_masses(dict(nominal))
            for f in sorted(_mass_fields(plant, b, nominal)):
                if f in meta and abs(float(getattr(p0, f)) - float(v)) <= 1e-12 * max(1.0, abs(float(v))):
                    out[b] = float(meta[f])
                    break
    return out


@dataclass
class DesignSource:
    """An LMI design: its PDC policy, its x(0), its cost weights and its certificate.

    ``margins`` (:class:`controllers.coverage.MarginCertificates`, built on first need): the
    certified delay and mass margins of the design's gains, computed once and cached here, so
    that a run outside the design theorem's delay / mass hypotheses is judged against the same
    certified box as ``scripts/margins.py`` prints (:mod:`controllers.coverage`);
    ``margin_d_grid`` overrides its (d2, d3) pairs (:data:`controllers.coverage.D_GRID`)."""

    design: Any
    label: str | None = None
    path: str | None = None
    margin_d_grid: Any = None
    margins: Any = None

    def __post_init__(self):
        if self.label is None:
            self.label = self.design.method

    kind = "design"

    def defaults(self, n_x: int) -> dict[str, Any]:
        x0 = self.design.params.get("x0")
        n_model = self.design.model.n_states   # a model with the plant's extras (cart) takes them in x0 too
        size = None if x0 is None else np.asarray(x0).size
        if size == n_x or (size == n_model and n_model > n_x):
            return {"x0": [float(v) for v in np.asarray(x0, dtype=float).reshape(-1)]}
        return {}

    def cost_weights(self, n_x: int, n_u: int):
        Q, R = self.design.params.get("Q"), self.design.params.get("R")
        Q = None if Q is None or np.asarray(Q).shape != (n_x, n_x) else np.asarray(Q, dtype=float)
        R = None if R is None or np.asarray(R).shape != (n_u, n_u) else np.asarray(R, dtype=float)
        return Q, R

    def policy_for(self, env) -> tuple[Callable, dict]:
        """Tracking designs read x_r from the observation; on an env without a reference model
        x_r = 0, so the law reduces to u = sum mu_i K1_i x (built as a regulation policy)."""
        from .pdc import PDCPolicy

        d = self.design
        check_compatible(d, env, self.label)
        xi, ri = _layout(env, d.model.n_states)
        desc: dict[str, Any] = {"label": self.label, "kind": self.kind, "theorem": d.theorem, "method": d.method,
                                "law": d.law, "model": d.model.name, "verified": bool(d.verified), "bound": d.bound}
        if d.law == "regulation":
            pol = PDCPolicy.from_design(d, state_index=xi)
            if ri:
                desc["note"] = "regulation law u = sum mu_i K_i x ignores the reference"
        elif ri is None:
            pol = PDCPolicy(d.model.rule_base, "regulation", K=d.gains["K1"], state_index=xi)
            desc["note"] = "no reference model: x_r = 0, u = sum mu_i K1_i x"
        else:
            pol = PDCPolicy.from_design(d, state_index=xi, reference_index=ri)
        return pol, desc

    def step_requirement(self, integrator: str = "semi_implicit_euler") -> dict[str, Any] | None:
        """``{"max_step", "lambda_max", "bound", "rules", ...}``: the largest physics step with
        h |lambda|_max <= bound for ``integrator`` (:func:`controllers.stepsize.design_step_requirement`;
        descriptor designs by their E_k^-1 (A_i + B_i K_j) loops), None for a design without
        state-feedback gains."""
        from .stepsize import design_step_requirement

        return design_step_requirement(self.design, integrator)

    def margin_certificates(self):
        """The design's :class:`controllers.coverage.MarginCertificates` (nothing is solved until
        a margin is asked for; then it is cached)."""
        if self.margins is None:
            from .coverage import D_GRID, MarginCertificates
            from .margins import gains_of

            d = self.design
            self.margins = MarginCertificates(d.model, gains_of(d.model, d),
                                              d_grid=self.margin_d_grid or D_GRID)
        return self.margins

    def coverage(self, plant, nominal: Mapping[str, float], masses, names, delay: float) -> dict[str, list[str]]:
        """:func:`controllers.coverage.coverage` of a run with these masses ((N+1, bodies) over
        ``names``) and this delay (s), computing the margins it needs (once)."""
        from .coverage import coverage, mass_scales

        masses = np.asarray(masses, dtype=float)
        issue = mass_issue(plant, nominal, self.design, masses, names) if plant is not None else ""
        scales = mass_scales(masses, names, model_masses(plant, nominal, self.design)) if plant is not None else {}
        margins = self.margin_certificates() if ("K" in self.design.gains or "K1" in self.design.gains) else None
        return coverage(self.design, margins, delay=delay, scales=scales, model_issue=issue)

    def prepare_margins(self, runs) -> None:
        """Compute the margins a list of planned runs needs, before they are sent to workers
        (the sweep calls it with one ``{"plant", "nominal_masses", "masses", "mass_names",
        "delay"}`` per grid point; ``masses`` (k, bodies) the values the run will see)."""
        for r in runs:
            self.coverage(r["plant"], r["nominal_masses"], r["masses"], r["mass_names"], r["delay"])

    def assess(self, traj: Mapping[str, Any], conditions: Mapping[str, Any]) -> dict[str, Any]:
        """The certificate entry: ``conditions`` as :func:`envs.testbed.run_conditions` gives them
        (plant, nominal masses for the mass check; delay, saturation, noise, ... for the rest)."""
        cond = dict(conditions)
        plant, nominal = cond.pop("plant", None), cond.pop("nominal_masses", None)
        if plant is not None:
            cond["coverage"] = self.coverage(plant, nominal, traj["masses"], traj["mass_names"],
                                             float(cond.get("delay", 0.0) or 0.0))
        out = check_certificate(self.design, _model_states(self.design, traj), cond)
        if self.margins is not None and (out.get("covered_by") or any("not covered" in r for r in out["reasons"])):
            out["margins"] = self.margins.to_dict()
        return out


def _model_states(design, traj: Mapping[str, Any]) -> Mapping[str, Any]:
    """``traj`` with ``x`` (and ``x_r``, zero-padded) of the design model's states: the seed
    states, or the seed states and the extras (``traj["x_full"]``) for a model that has them."""
    n = design.model.n_states
    x = np.asarray(traj["x"])
    full = traj.get("x_full")
    if x.shape[1] == n or full is None or np.asarray(full).shape[1] < n:
        return traj
    out = dict(traj)
    out["x"] = np.asarray(full)[:, :n]
    xr = traj.get("x_r")
    if xr is not None:
        xr = np.asarray(xr)
        out["x_r"] = np.hstack([xr, np.zeros((xr.shape[0], n - xr.shape[1]))])
    return out


@dataclass
class BaselineSource:
    """``"zero"`` (u = 0) or ``"lqr"`` (u = K (x - x_r), K from :func:`lqr_gain` with weights
    ``Q``/``R``, else the env's reward weights)."""

    name: str
    Q: Any = None
    R: Any = None
    label: str | None = None
    path = None

    def __post_init__(self):
        if self.name not in BASELINES:
            raise ValueError(f"unknown baseline {self.name!r}; baselines: {', '.join(BASELINES)}")
        if self.label is None:
            self.label = self.name

    @property
    def kind(self) -> str:
        return f"baseline:{self.name}"

    def defaults(self, n_x: int) -> dict[str, Any]:
        return {}

    def cost_weights(self, n_x: int, n_u: int):
        return None, None

    def policy_for(self, env) -> tuple[Callable, dict]:
        u = env.unwrapped
        desc: dict[str, Any] = {"label": self.label, "kind": self.kind}
        if self.name == "zero":
            return ZeroPolicy(u.n_u), desc
        xi, ri = _layout(env)
        Q = u.Q if self.Q is None else np.asarray(self.Q, dtype=float)
        R = u.R if self.R is None else np.asarray(self.R, dtype=float)
        K, _ = lqr_gain(u.plant, Q, R)
        desc.update(law="u = K (x - x_r)" if ri else "u = K x", K=K.tolist(), Q=np.asarray(Q).tolist(),
                    R=np.asarray(R).tolist())
        return LinearPolicy(K, xi, ri), desc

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


def load_source(spec: Any, label: str | None = None, *, lqr_Q=None, lqr_R=None, trust: bool = False):
    """A source from a design file path, a :class:`DesignResult`, a baseline name (``"zero"``,
    ``"lqr"``; ``lqr_Q``/``lqr_R`` its weights) or a policy callable ``obs -> action``.
    Anything that already has ``policy_for`` and ``assess`` is returned as it is.  ``trust``:
    load a design file without its integrity check (``DesignResult.load(..., trust=True)``;
    the plant check of :func:`check_compatible` still applies)."""
    from .lmi.result import DesignResult

    if hasattr(spec, "policy_for") and hasattr(spec, "assess"):
        return spec
    if isinstance(spec, DesignResult):
        return DesignSource(spec, label=label)
    if isinstance(spec, str) and spec in BASELINES:
        return BaselineSource(spec, Q=lqr_Q, R=lqr_R, label=label)
    if callable(spec) and not isinstance(spec, (str, os.PathLike)):
        return CallableSource(spec, label=label)
    path = Path(str(spec))
    return DesignSource(DesignResult.load(path, trust=trust), label=label or path.stem, path=str(path))
