"""The source of an LMI design (:class:`DesignSource`): its PDC policy on an env's observation
layout, its x(0) and cost weights, its physics-step requirement, its cached margin certificates
and its certificate check of a run."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from ..certificate import check_certificate
from .compatibility import _layout, check_compatible, mass_issue, model_masses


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
    _step_reqs: dict = field(default_factory=dict, init=False, repr=False, compare=False)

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
        from ..pdc import PDCPolicy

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
        from ..pdc import PDCPolicy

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
        from ..stepsize import design_step_requirement

        if integrator not in self._step_reqs:     # once per source: the testbed's step and the certificate
            self._step_reqs[integrator] = design_step_requirement(self.design, integrator)
        return self._step_reqs[integrator]

    def margin_certificates(self):
        """The design's :class:`controllers.coverage.MarginCertificates` (nothing is solved until
        a margin is asked for; then it is cached)."""
        if self.margins is None:
            from ..coverage import D_GRID, MarginCertificates
            from ..margins import gains_of

            d = self.design
            self.margins = MarginCertificates(d.model, gains_of(d.model, d),
                                              d_grid=self.margin_d_grid or D_GRID)
        return self.margins

    def coverage(self, plant, nominal: Mapping[str, float], masses, names, delay: float) -> dict[str, list[str]]:
        """:func:`controllers.coverage.coverage` of a run with these masses ((N+1, bodies) over
        ``names``) and this delay (s), computing the margins it needs (once)."""
        from ..coverage import coverage, mass_scales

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
