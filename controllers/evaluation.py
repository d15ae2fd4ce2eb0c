"""Policy sources for the testbed: what drives the plant, and how a run is judged.

A *source* is the design side of an episode.  It satisfies the duck-typed protocol that
:mod:`envs.testbed` defines (``envs.testbed.Source``), so this module never imports ``envs``:

* ``label`` (str), ``kind`` ("design", "baseline:<name>" for the names of
  :data:`controllers.baselines.BASELINES`, "policy"), ``path``;
* ``defaults(n_x) -> dict`` -- env keywords the source suggests (a design's x(0); the
  feed-forward baselines' ``reference_rate=True``);
* ``cost_weights(n_x, n_u) -> (Q, R)`` -- the weights of the realized cost J (None: the env's);
* ``policy_for(env) -> (policy, description)`` -- the callable ``obs -> action`` on ``env``'s
  observation layout (read from ``env.unwrapped``: ``n_x, n_u, obs_slices, reference, plant,
  Q, R``), ``ValueError`` if the source does not fit the plant;
* ``assess(traj, conditions) -> dict`` -- the certificate entry of metrics.json
  (:func:`controllers.certificate.check_certificate` for designs, "no certificate" otherwise);
* optional ``step_requirement(integrator) -> dict | None`` -- the largest physics step that
  resolves the loop (designs: :func:`controllers.stepsize.step_requirement`); the testbed picks
  or refuses the step with it (``envs.physics_step.resolve_step``).

:func:`load_source` turns a design file, a :class:`~controllers.lmi.result.DesignResult`, a
baseline name or a callable into a source.
"""
from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .baselines import (BASELINES, CT_BANDWIDTH, ComputedTorquePolicy, FeedforwardLinearPolicy, LinearPolicy,
                        ZeroPolicy, check_full_actuation, ct_step_limit, library_model_for, lqr_gain)
from .certificate import check_certificate, no_certificate

__all__ = ["DesignSource", "BaselineSource", "CallableSource", "load_source", "check_compatible",
           "check_model_compatible", "mass_issue", "integrity_issue"]


def _layout(env, n_model: int | None = None) -> tuple[list[int], list[int] | None]:
    """(observation indices of the policy's state, of x_r or None).  ``n_model``: the design
    model's state count -- the seed states, or the seed states and the extras (a model with the
    cart-pole's cart, observation [x, extras, x_r])."""
    u = env.unwrapped
    xi = list(range(u.n_x if n_model is None else n_model))
    sl = u.obs_slices["x_r"]
    ri = list(range(sl.start, sl.stop)) if u.reference is not None else None
    return xi, ri


def _rate_layout(env, ri, name: str) -> list[int] | None:
    """Observation positions of x_r' (None without a reference, or where the env does not observe
    it); ValueError for the feed-forward baselines on a reference env without it."""
    sl = env.unwrapped.obs_slices.get("xr_dot")
    if ri is None or name not in ("computed-torque", "lqr-ff"):
        return None
    if sl is None:
        raise ValueError(f"the {name} baseline's feed-forward needs x_r' in the observation: build the env with "
                         "reference_rate=True (the testbed does, from the source's defaults)")
    return list(range(sl.start, sl.stop))


def _unit(name: str) -> str | None:
    """The unit in a model state name "theta [rad]" -> "rad" (None without one)."""
    name = str(name)
    if name.endswith("]") and "[" in name:
        return name[name.rindex("[") + 1:-1].strip().replace(" ", "")
    return None


def check_compatible(design, env, label: str = "design") -> None:
    """ValueError unless ``design`` fits this env's plant -- always, however the design was
    loaded (``trust=True`` / ``--trust-design`` skips only the file's integrity check):

    * its model fits the plant (:func:`check_model_compatible`);
    * the feedback gains K / K1 / K2 are (rules, inputs, states).
    """
    u = env.unwrapped
    m = design.model
    env_name = check_model_compatible(m, env, label)
    full = _full_state_model(m, env)
    if full and design.law != "regulation":
        raise ValueError(f"{label}: model {m.name!r} has the plant's extra states too ({m.n_states} = {u.n_x} + "
                         f"{u.n_extra}); only regulation laws are run on such models (the reference has {u.n_x} states)")
    r = m.rule_base.n_rules
    n = m.n_states if full else u.n_x
    for k in ("K", "K1", "K2"):
        if k not in design.gains:
            continue
        K = np.asarray(design.gains[k])
        if K.shape != (r, u.n_u, n):
            raise ValueError(f"{label}: gain {k} has shape {K.shape}; {env_name} needs ({r}, {u.n_u}, {n}) "
                             f"(rules, inputs, states)")


def check_model_compatible(m, env, label: str = "design") -> str:
    """ValueError unless the T-S model ``m`` fits this env's plant; returns the env's name.

    * the model's states and inputs are the plant's (counts), its plant name (``meta.plant``,
      where given) is the env's;
    * the state units of the model's state names ("i_L [A]") are the env's (catches a model
      for another plant of the same size whose plant name was removed);
    * the rule base's premises read plant states that the observation has.
    """
    u = env.unwrapped
    env_name = u.spec.id if u.spec else type(u).__name__
    plant = (m.meta or {}).get("plant")
    what = (f"{label} is for model {m.name!r} (plant {plant or '?'}, {m.n_states} states, {m.n_inputs} inputs); "
            f"{env_name} is plant {u.plant.name!r} with {u.n_x} states and {u.n_u} inputs")
    full = _full_state_model(m, env)
    if (m.n_states != u.n_x and not full) or m.n_inputs != u.n_u or (plant is not None and plant != u.plant.name):
        raise ValueError(what)
    entries = ((m.meta or {}).get("identification") or {}).get("state")
    env_entries = getattr(u.plant, "state_entries", None)
    if entries and env_entries and list(entries) != list(env_entries):   # an MJCF plant: the same state map
        raise ValueError(f"{what}; the model's state is {list(entries)}, the plant's {list(env_entries)}")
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
    return env_name


def _full_state_model(model, env) -> bool:
    """The model has the plant's seed states and its extras (e.g. the cart-pole's cart position
    and velocity), in the observation's order."""
    u = env.unwrapped
    return u.n_extra > 0 and model.n_states == u.n_x + u.n_extra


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
    ident = (design.model.meta or {}).get("identification") or {}
    if "mjcf" in ident and masses.size:
        return _identified_mass_issue(ident, nominal, design, masses, names)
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


def _identified_mass_issue(ident: Mapping, nominal: Mapping[str, float], design, masses: np.ndarray,
                           names: Sequence[str]) -> str:
    """A model identified from MuJoCo covers the masses it was sampled at: the MJCF's (nominal),
    and -- for a robust design, which uses the identified bands -- each ``mass_ranges`` body
    anywhere in its range (``identify_mujoco(mass_ranges=...)``, ``--mass BODY=lo:hi``)."""
    ranges = {b: tuple(map(float, r)) for b, r in (ident.get("mass_ranges") or {}).items()}
    robust = (design.params or {}).get("robust") is not False and design.model.norm_bounded is not None
    lo, hi = masses.min(axis=0), masses.max(axis=0)
    issues = []
    for i, b in enumerate(names):
        m0 = float(nominal.get(b, lo[i]))
        rng = ranges.get(b) if robust else None
        if rng is not None:
            if lo[i] < rng[0] * (1 - 1e-12) or hi[i] > rng[1] * (1 + 1e-12):
                issues.append(f"{b} mass {lo[i]:.4g}..{hi[i]:.4g} kg outside the identified range "
                              f"[{rng[0]:.4g}, {rng[1]:.4g}]")
        elif abs(lo[i] - m0) > 1e-9 * abs(m0) or abs(hi[i] - m0) > 1e-9 * abs(m0):
            where = (" (a nominal design covers the nominal masses only)" if b in ranges else
                     " (identified at the MJCF's mass; --mass BODY=lo:hi identifies a range)")
            issues.append(f"{b} mass {hi[i] if abs(hi[i] - m0) > abs(lo[i] - m0) else lo[i]:.4g} kg, the model's "
                          f"is {m0:.4g}{where}")
    if not issues:
        return ""
    return "masses outside the model: " + "; ".join(issues[:3]) + ("; ..." if len(issues) > 3 else "")


def integrity_issue(doc: Mapping) -> str:
    """Why the design file ``doc`` (its JSON) fails the integrity check of
    ``DesignResult.from_dict`` ("" if it passes): no fingerprint, no integrity hash, or a hash
    that does not match (the file was edited after it was verified).  What ``--trust-design``
    skips, recorded instead of enforced."""
    from .lmi.result import design_digest

    if not doc.get("model_fingerprint"):
        return "the design has no model fingerprint"
    if not doc.get("integrity"):
        return "the design has no integrity hash"
    if doc["integrity"] != design_digest(doc):
        return "the design was modified after it was verified (integrity hash mismatch)"
    return ""


@dataclass
class DesignSource:
    """An LMI design: its PDC policy, its x(0), its cost weights and its certificate.

    ``integrity``: why the file failed its integrity check when it was loaded anyway
    (``trust=True``, ``--trust-design``; "" if it passed): such a design is never reported as
    verified, and its certificate does not apply (the gains may not be those verified);
    ``margins`` (:class:`controllers.coverage.MarginCertificates`, built on first need): the
    certified delay and mass margins of the design's gains, computed once and cached here, so
    that a run outside the design theorem's delay / mass hypotheses is judged against the same
    certified box as ``scripts/margins.py`` prints (:mod:`controllers.coverage`);
    ``margin_d_grid`` overrides its (d2, d3) pairs (:data:`controllers.coverage.D_GRID`)."""

    design: Any
    label: str | None = None
    path: str | None = None
    integrity: str = ""
    margin_d_grid: Any = None
    margins: Any = None
    #: the step requirement by integrator, computed once (:meth:`step_requirement`)
    _step_reqs: dict = dataclasses.field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.label is None:
            self.label = self.design.method

    kind = "design"

    def defaults(self, n_x: int) -> dict[str, Any]:
        """The design's x(0) (where it has one); a two-DOF law also asks to observe x_r'
        (``reference_rate``, used only where the run has a reference model)."""
        out: dict[str, Any] = {}
        x0 = self.design.params.get("x0")
        n_model = self.design.model.n_states   # a model with the plant's extras (cart) takes them in x0 too
        size = None if x0 is None else np.asarray(x0).size
        if size == n_x or (size == n_model and n_model > n_x and self.design.model.x_eq is None):
            x0 = np.asarray(x0, dtype=float).reshape(-1)
            if self.design.model.x_eq is not None:   # the design's x(0) is a deviation from x_eq
                x0 = x0 + np.asarray(self.design.model.x_eq, dtype=float)
            out["x0"] = [float(v) for v in x0]
        if self.design.law == "two_dof":
            out["reference_rate"] = True
        return out

    def operating_point(self, n_x: int):
        """(x_eq, u_eq) of a model in deviations from its operating point (regulation drives the
        plant there: the metrics measure from it), else None."""
        m = self.design.model
        if m.x_eq is None or np.asarray(m.x_eq).size != n_x:
            return None
        return np.asarray(m.x_eq, dtype=float), np.asarray(m.u_eq, dtype=float)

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
                                "law": d.law, "model": d.model.name,
                                "verified": bool(d.verified) and not self.integrity, "bound": d.bound}
        if self.integrity:
            desc["integrity"] = f"failed: {self.integrity} (loaded with --trust-design)"
        if d.law == "regulation":
            pol = PDCPolicy.from_design(d, state_index=xi)
            if ri:
                desc["note"] = "regulation law u = sum mu_i K_i x ignores the reference"
        elif d.law == "two_dof":
            pol = self._two_dof_policy(env, xi, ri, desc)
        elif ri is None:
            pol = PDCPolicy(d.model.rule_base, "regulation", K=d.gains["K1"], state_index=xi)
            desc["note"] = "no reference model: x_r = 0, u = sum mu_i K1_i x"
        else:
            pol = PDCPolicy.from_design(d, state_index=xi, reference_index=ri)
        return pol, desc

    def _two_dof_policy(self, env, xi, ri, desc):
        """u = sat(sum mu_j K_j e + u_ff): x_r and x_r' from the observation; without a reference
        model x_r = x_r' = 0 and the law is u = sat(sum mu_j K_j x) (the model has no a0 then)."""
        from .pdc import PDCPolicy

        d, u = self.design, env.unwrapped
        if ri is None:
            if d.model.a0 is not None:
                raise ValueError(f"{self.label}: a two-DOF design of a model with affine terms needs a reference "
                                 "model (its feed-forward holds x_r)")
            umax = np.asarray(d.bound["u_max"], dtype=float)
            desc["note"] = "no reference model: x_r = 0, u = sat(sum mu_i K_i x)"
            return PDCPolicy(d.model.rule_base, "regulation", K=d.gains["K"], state_index=xi,
                             saturation=(-umax, umax))
        sl = u.obs_slices.get("xr_dot")
        if sl is None:
            raise ValueError(f"{self.label}: a two-DOF design's feed-forward needs x_r' in the observation: make "
                             "the env with reference_rate=True")
        return PDCPolicy.from_design(d, state_index=xi, reference_index=ri, rate_index=list(range(sl.start, sl.stop)))

    def step_requirement(self, integrator: str = "semi_implicit_euler") -> dict[str, Any] | None:
        """``{"max_step", "lambda_max", "bound", "rules", ...}``: the largest physics step with
        h |lambda|_max <= bound for ``integrator`` (:func:`controllers.stepsize.design_step_requirement`;
        descriptor designs by their E_k^-1 (A_i + B_i K_j) loops), None for a design without
        state-feedback gains."""
        from .stepsize import design_step_requirement

        if integrator not in self._step_reqs:     # once per source: the testbed's step and the certificate
            self._step_reqs[integrator] = design_step_requirement(self.design, integrator)
        return self._step_reqs[integrator]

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
        return coverage(self.design, self.margin_certificates() if self._has_margins() else None, delay=delay,
                        scales=scales, model_issue=issue)

    def _has_margins(self) -> bool:
        """Margin certificates exist for state-feedback PDC gains (K of a regulation law, K1 of a
        tracking law); a funnel certificate measures delay and masses in its mismatch instead."""
        d = self.design
        if dict(d.bound or {}).get("kind") == "funnel" or d.law == "two_dof":
            return False
        return ("K" if d.law == "regulation" else "K1") in d.gains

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
        if cond.get("physics_dt") is not None:    # the requirement the testbed chose the step by
            try:
                cond["step_requirement"] = self.step_requirement(str(cond.get("integrator", "semi_implicit_euler")))
            except (AttributeError, KeyError, TypeError, ValueError):   # no gains / a model without them
                cond["step_requirement"] = None
        out = check_certificate(self.design, _model_states(self.design, traj), cond)
        if self.integrity:   # the file's verification is not evidence for these gains
            out["reasons"] = [f"design integrity check failed: {self.integrity} (loaded with --trust-design); "
                              "its verification does not cover the gains run"] + list(out["reasons"])
            out["applies"] = False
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
        from .cli import load_model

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


def load_source(spec: Any, label: str | None = None, *, lqr_Q=None, lqr_R=None, trust: bool = False,
                ff_model=None, ff_model_from: str | None = None, ct_bandwidth: float | None = None):
    """A source from a design file path, a :class:`DesignResult`, a baseline name (``"zero"``,
    ``"lqr"``, ``"lqr-ff"``, ``"computed-torque"``; :class:`BaselineSource`) or a policy callable
    ``obs -> action``.  Anything that already has ``policy_for`` and ``assess`` is returned as it
    is.  Baseline options: ``lqr_Q``/``lqr_R`` the LQR weights (lqr, lqr-ff); ``ff_model`` the
    T-S model of lqr-ff's feed-forward (a TSModel or library name; None: the library's model of
    the env's plant) and ``ff_model_from`` a note on where it came from; ``ct_bandwidth`` the
    computed-torque PD bandwidth, rad/s (default :data:`controllers.baselines.CT_BANDWIDTH`).
    ``trust``: load a design file without its integrity check (``DesignResult.load(...,
    trust=True)``; the plant check of :func:`check_compatible` still applies)."""
    from .lmi.result import DesignResult

    if hasattr(spec, "policy_for") and hasattr(spec, "assess"):
        return spec
    if isinstance(spec, DesignResult):
        return DesignSource(spec, label=label)
    if isinstance(spec, str) and spec in BASELINES:
        return BaselineSource(spec, Q=lqr_Q, R=lqr_R, label=label,
                              model=ff_model if spec == "lqr-ff" else None,
                              model_from=ff_model_from if spec == "lqr-ff" else None,
                              bandwidth=ct_bandwidth if spec == "computed-torque" else None)
    if callable(spec) and not isinstance(spec, (str, os.PathLike)):
        return CallableSource(spec, label=label)
    path = Path(str(spec))
    from tsfuzzy.models.ts_model import load_json_file

    design, issue = load_json_file(path, "design", lambda d: (DesignResult.from_dict(d, trust=trust),
                                                              integrity_issue(d) if trust else ""))
    return DesignSource(design, label=label or path.stem, path=str(path), integrity=issue)
