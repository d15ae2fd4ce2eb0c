"""Does a design fit an env, and is a design file intact: the plant and observation checks
(:func:`check_compatible`, :func:`check_model_compatible`), the masses a design's model covers
(:func:`mass_issue`, :func:`model_masses`) and a design file's integrity (:func:`integrity_issue`)."""
from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np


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
                         f"{u.n_extra}); only regulation laws are run on such models "
                         f"(the reference has {u.n_x} states)")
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
    from ..lmi.result import design_digest

    if not doc.get("model_fingerprint"):
        return "the design has no model fingerprint"
    if not doc.get("integrity"):
        return "the design has no integrity hash"
    if doc["integrity"] != design_digest(doc):
        return "the design was modified after it was verified (integrity hash mismatch)"
    return ""
