"""The hypotheses of a design's theorem a run may break (delay, masses, zero-order hold, physics
step, domain, input range, reference model, initial state): :func:`hypotheses` lists them in words."""
from __future__ import annotations

from typing import Mapping

import numpy as np

from .run import _arr, _domain_exit, _input_exit, _Run


def _delay_and_masses(design, run: _Run, sampled: bool = False) -> dict[str, list[str]]:
    """The delay and mass hypotheses, ``{"delay": [...], "masses": [...]}``: ``cond["coverage"]``
    (the design's theorem and its margin certificates, :func:`controllers.coverage.coverage`; sets
    ``run.covered``), else the design's theorem alone (a delay beyond its tau_bar, or any delay
    without one; ``cond["mass_issue"]``).  ``sampled``: a held loop whose delay the sampled-data
    check judges (:func:`_hold_hypothesis`): no delay entries here."""
    cond = run.cond
    cover = cond.get("coverage")
    if cover is None:
        from ..coverage import coverage

        cover = coverage(design, None, delay=0.0 if sampled else float(cond.get("delay", 0.0) or 0.0), scales={},
                         model_issue=str(cond.get("mass_issue") or ""))
    elif sampled:
        cover = {"delay": [], "masses": list(cover.get("masses") or []),
                 "covered": [c for c in cover.get("covered") or [] if not c.startswith("delay")]}
    run.covered = list(cover.get("covered") or [])
    return cover


#: what a funnel certificate (two-DOF law under saturation) absorbs into its measured mismatch
#: delta instead of assuming it away: delay, zero-order hold, saturation, noise, disturbances, masses
_ABSORBED_BY_MISMATCH = ("funnel",)


def hypotheses(design, run: _Run) -> list[str]:
    """The theorem's hypotheses this run broke (empty: the certificate applies)."""
    cond, b = run.cond, dict(design.bound or {})
    kind = b.get("kind", "none")
    if kind in _ABSORBED_BY_MISMATCH:
        return _funnel_hypotheses(design, run)
    delay = float(cond.get("delay", 0.0) or 0.0)
    hold, step = cond.get("control_dt"), cond.get("physics_dt")
    # a held loop's stability is certified with the run's delay (controllers.sampled, below)
    sampled = kind == "stable" and hold is not None and step is not None and float(hold) > float(step) * (1 + 1e-9)
    dm = _delay_and_masses(design, run, sampled)
    reasons: list[str] = list(dm["delay"])
    sat = int(cond.get("saturated_steps", 0) or 0)
    if sat:
        reasons.append(f"actuator saturation in {sat} of {int(cond.get('steps', len(run.t) - 1))} control steps: "
                       "the theorem assumes none")
    reasons += _hold_hypothesis(design, cond, kind, delay)
    reasons += _step_hypothesis(design, cond)
    if cond.get("noise"):
        reasons.append("measurement noise: the theorem assumes exact state feedback")
    w = run.w
    has_w = bool(cond.get("disturbance")) or (w.size > 0 and bool(np.any(w != 0)))
    if has_w and kind in ("J0", "sum_J0", "decay_rate", "stable"):
        reasons.append("disturbance: the theorem has none")
    reasons.extend(dm["masses"])
    reasons += _common_hypotheses(design, run)
    return reasons


def _hold_hypothesis(design, cond: Mapping, kind: str, delay: float) -> list[str]:
    """A zero-order hold longer than the physics step: the sampled-data check of
    :mod:`controllers.sampled` (stability of the held loop, all ordered rule pairs, with the run's
    delay).  A period beyond the certified one is a broken hypothesis; within it the loop is
    certified stable, which covers kind "stable" -- the bounds of the other kinds are
    continuous-time and the hold still breaks them (the message gives the certified period)."""
    hold, step = cond.get("control_dt"), cond.get("physics_dt")
    if hold is None or step is None or float(hold) <= float(step) * (1 + 1e-9):
        return []
    from ..sampled import certified_period, control_period_hypothesis

    try:
        why = control_period_hypothesis(design, float(hold), float(delay), physics_dt=float(step))
        cp = None if why is not None or kind == "stable" else certified_period(design, float(delay))["max_period"]
    except (AttributeError, KeyError, TypeError):      # not a design the sampled-data check can read
        return [f"zero-order hold of {float(hold) * 1e3:g} ms (longer than the {float(step) * 1e3:g} ms physics "
                "step): the theorem is continuous-time"]
    if why is not None:
        return [why]
    if kind == "stable":
        return []
    return [f"zero-order hold of {float(hold) * 1e3:g} ms: the {kind} bound is continuous-time (the held loop is "
            f"certified stable up to {cp * 1e3:.4g} ms, controllers.sampled)"]


def _step_hypothesis(design, cond: Mapping) -> list[str]:
    """The physics step must resolve the fastest closed-loop mode (controllers.stepsize):
    ``cond["step_requirement"]`` when the caller has it (a design source computes it once, for
    the testbed's choice of step and for this check), else computed here."""
    step = cond.get("physics_dt")
    if step is None:
        return []
    if "step_requirement" in cond:
        req = cond["step_requirement"]
    else:
        from ..stepsize import design_step_requirement
        try:
            req = design_step_requirement(design, str(cond.get("integrator", "semi_implicit_euler")))
        except (AttributeError, KeyError, TypeError, ValueError):   # no gains / a model without them
            req = None
    if req is not None and float(step) > req["max_step"]:
        return [f"physics step {float(step) * 1e3:g} ms does not resolve the fastest closed-loop mode "
                f"|lambda| = {req['lambda_max']:.4g} 1/s (h |lambda| = {float(step) * req['lambda_max']:.3g} > "
                f"{req['bound']}); a step of at most {req['max_step'] * 1e3:.3g} ms is needed"]
    return []


def _funnel_hypotheses(design, run: _Run) -> list[str]:
    """A funnel certificate's hypotheses that are not measured by its check: the physics step,
    the domain and the reference model (delay, hold, saturation, noise, disturbances and masses
    are in the measured mismatch, which ``_check_funnel`` compares with the certified bound)."""
    return _step_hypothesis(design, run.cond) + _common_hypotheses(design, run)


def _common_hypotheses(design, run: _Run) -> list[str]:
    """The state and input domain, the end of a cart's rail and the reference model: hypotheses
    of every kind."""
    reasons, params, cond = [], design.params or {}, run.cond
    exit_msg = _domain_exit(design.model, run.t, run.x) if run.finite else "non-finite state"
    if exit_msg:
        reasons.append(exit_msg)
    in_msg = _input_exit(design.model, run.t, run.u) if run.finite else ""
    if in_msg:
        reasons.append(in_msg)
    term = str(cond.get("termination", "") or "")
    if term.startswith("rail"):      # the cart's rail (envs.core): its end is outside every theorem here
        reasons.append(f"the episode ended at the end of the cart's rail ({term[6:]}): the theorem has no rail")
    Ar_design = _arr(params, "Ar")
    if design.law != "regulation" and Ar_design is not None and run.A_r is not None:
        Ar_run = np.asarray(run.A_r, dtype=float)
        if Ar_run.shape != Ar_design.shape or not np.allclose(Ar_run, Ar_design, rtol=1e-9, atol=1e-12):
            reasons.append("the run's reference model A_r differs from the design's")
    return reasons
