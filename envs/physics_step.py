"""The physics step a policy source needs (thesis issue "step size is part of the physics").

A policy source (:class:`envs.testbed.Source`) may state the largest physics step that resolves
its closed loop: ``source.step_requirement(integrator)`` (optional; a
design's, from its fastest closed-loop mode |lambda|_max, is ``h <= bound / |lambda|_max`` by
``controllers.stepsize``) -> ``{"max_step": h, ...}`` or None.  :func:`resolve_step` applies it
before the env is built, by this rule:

* the step in force (``h``; the env's default, 1 ms on MuJoCo, unless set) already resolves the
  loop (``h <= max_step``): nothing changes;
* the user did not set the physics step: it becomes ``h0 / k`` with the smallest integer ``k``
  such that ``h0 / k <= max_step`` (``h0`` the step in force), so every period that was a whole
  number of steps stays one; a control period left at its default (one physics step) follows
  it, an explicit control period must be a whole number of new steps (a hold longer than one
  step is a sampled-data study; the certificate reports it as such); at most
  :data:`MAX_STEP_REFINEMENT` times finer, though: a design that needs more (a loop of
  |lambda| ~ 1e7 1/s would make a 0.5 s episode 3.4 million MuJoCo steps, two minutes) is
  refused with the step it needs -- set that step explicitly to run it anyway -- or, with
  ``allow_coarse_step=True``, run at ``h0`` and reported as unresolved;
* the user set the physics step (the config's physics step, a scenario's or an ``extra`` ``physics_dt``)
  above ``max_step``: ``ValueError`` naming the step needed, unless
  ``allow_coarse_step=True`` (CLI ``--allow-coarse-step``): then the run goes ahead as set and the
  certificate lists the unresolved step among its broken hypotheses.

The decision is recorded in ``metrics.json`` under ``"physics_step"``.
"""
from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Mapping

from .config import EpisodeConfig, env_kwargs, make_env, plant_info

__all__ = ["resolve_step", "integrator_of", "env_integrator", "MAX_STEP_REFINEMENT"]


def env_integrator(u) -> str:
    """The integrator of a built env in ``controllers.stepsize``'s names (see :func:`integrator_of`)."""
    model = getattr(u, "model", None)
    if model is not None and hasattr(model, "opt"):
        return "rk4" if int(model.opt.integrator) == 1 else "semi_implicit_euler"
    return "rk4"


@functools.lru_cache(maxsize=None)
def integrator_of(env_id: str) -> str:
    """The integrator of ``env_id``'s physics in ``controllers.stepsize``'s names: MuJoCo's
    "Euler" is semi-implicit Euler, its "RK4" and the ODE plants' fixed-step RK4 are "rk4";
    MuJoCo's implicit integrators treat damping implicitly but the held control input explicitly,
    so they count as "semi_implicit_euler"."""
    env = make_env(env_id, {})
    try:
        return env_integrator(env.unwrapped)
    finally:
        env.close()


#: the automatic refinement h0 -> h0 / k stops at this k (1 ms -> 10 us on MuJoCo: a 10 s episode
#: is then 10^6 physics steps, about 10 s of MuJoCo here); a finer step must be set explicitly
MAX_STEP_REFINEMENT = 100


def _steps(cfg: EpisodeConfig) -> tuple[float | None, float | None]:
    """(physics step, control period) the config sets, s (None: not set)."""
    return cfg.physics_dt, cfg.control_dt


def _with_steps(cfg: EpisodeConfig, physics: float, control: float | None) -> EpisodeConfig:
    return dataclasses.replace(cfg, physics_dt=physics, control_dt=control)


def _forced(cfg: EpisodeConfig, kw: Mapping[str, Any]) -> str:
    """Who set the physics step ("" if nobody: the env's default is in force)."""
    if _steps(cfg)[0] is not None:
        return "the set-up's physics step"
    if "physics_dt" in cfg.extra:
        return "extra physics_dt"
    if "physics_dt" in kw:
        return f"scenario {cfg.scenario!r}"
    return ""


def resolve_step(cfg: EpisodeConfig, sources, *, allow_coarse_step: bool = False) -> tuple[EpisodeConfig, dict | None]:
    """(config, record): ``cfg`` with the physics step (and a defaulted control period) the
    sources' ``step_requirement`` needs, by the rule of the module docstring; ``sources`` one
    source or several (the smallest requirement wins).  ``record`` (None when no source states a
    requirement) says what was required, chosen and why.  ``ValueError`` names the step needed
    when the user's step is too coarse, unless ``allow_coarse_step``."""
    srcs = list(sources) if isinstance(sources, (list, tuple)) else [sources]
    integ = None
    reqs = []
    for src in srcs:
        fn = getattr(src, "step_requirement", None)
        if fn is None:
            continue
        integ = integ or integrator_of(cfg.env_id)
        req = fn(integ)
        if req is not None and math.isfinite(float(req["max_step"])):
            reqs.append((float(req["max_step"]), src.label, req))
    if not reqs:
        return cfg, None
    need, label, req = min(reqs, key=lambda t: t[0])
    plant = plant_info(cfg.env_id)
    first = getattr(srcs[0], "defaults", None)        # the env keywords the (first) source suggests
    kw = env_kwargs(cfg, defaults=first(plant["n_x"]) if callable(first) else {}, plant=plant)
    h = float(kw.get("physics_dt", plant["physics_dt"]))
    hold = float(kw["control_dt"])
    hold_default = _steps(cfg)[1] is None and "control_dt" not in cfg.extra and abs(hold - h) <= 1e-12 * h
    rec = {"required_max_step": need, "source": label, "integrator": integ, "physics_dt": h, "control_dt": hold,
           **{k: v for k, v in req.items() if k != "max_step"}}
    need_txt = (f"{label} needs a physics step of at most {need:.4g} s ({need * 1e3:.4g} ms) with {integ} "
                f"(fastest closed-loop mode |lambda| = {req.get('lambda_max', float('nan')):.4g} 1/s, "
                f"h |lambda| <= {req.get('bound', '?')})")
    if h <= need * (1 + 1e-12):
        rec["decision"] = "resolved"
        return cfg, rec
    who = _forced(cfg, kw)
    if not who:
        k = math.ceil(h / need * (1 - 1e-12))
        new = h / k
        if k > MAX_STEP_REFINEMENT:
            T = float(kw.get("t_final", plant.get("t_final", 0.0)) or 0.0)
            cost = f" ({T / new:.3g} physics steps for the {T:g} s episode)" if T > 0 else ""
            if not allow_coarse_step:
                raise ValueError(f"{need_txt}: a step of {new:.4g} s (= {h:g} s / {k}){cost} is finer than the "
                                 f"automatic refinement goes (down to {h:g} s / {MAX_STEP_REFINEMENT}); set the "
                                 f"physics step (--physics-dt {new:.4g}, physics_dt=...) to run it anyway, or "
                                 "--allow-coarse-step (allow_coarse_step=True) to keep "
                                 f"{h:g} s (the certificate then lists the unresolved step)")
            rec["decision"] = (f"coarse step kept ({h:g} s; the design needs {new:.4g} s = {h:g} s / {k}, beyond "
                               f"the automatic refinement's {MAX_STEP_REFINEMENT}; allow_coarse_step)")
            return cfg, rec
        if not hold_default:
            m = hold / new
            if abs(m - round(m)) > 1e-9 * m:
                raise ValueError(f"{need_txt}: the step would be {new:.4g} s, but the control period {hold:g} s is not "
                                 f"a whole number of such steps; set a physics step that divides it")
        out = _with_steps(cfg, new, new if hold_default else _steps(cfg)[1])
        rec.update(decision=f"physics step {h:g} s -> {new:.4g} s (= {h:g} s / {k})"
                            + (", control period with it" if hold_default else ""),
                   physics_dt=new, control_dt=new if hold_default else hold)
        return out, rec
    if not allow_coarse_step:
        raise ValueError(f"{need_txt}; the run's physics step is {h:g} s (set by {who}): use a physics step of at "
                         f"most {need:.4g} s, or --allow-coarse-step (allow_coarse_step=True) to run it anyway (the "
                         "certificate then lists the unresolved step as a broken hypothesis)")
    rec["decision"] = f"coarse step kept ({who}; allow_coarse_step)"
    return cfg, rec
