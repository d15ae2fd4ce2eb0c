"""Sweep grids: ``FIELD=lo:hi:n`` / ``FIELD=a,b,c`` axes over env keywords.

A grid field names one env keyword (or a field inside a spec); :data:`GRID_FIELDS` lists
them, with the module table of :mod:`envs.config` for how they relate to the env keywords and
the CLI flags.  :func:`parse_grid` checks the syntax, :func:`apply_field` sets one value in a
copy of the env keywords, :func:`validate_grid` builds the env for every value before any
episode runs.
"""
from __future__ import annotations

import copy
import dataclasses
import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .config import make_env
from .specs import SPEC_KINDS, coerce_spec

__all__ = ["GRID_FIELDS", "parse_values", "parse_grid", "apply_field", "validate_grid", "check_field"]

#: Grid fields (``--grid FIELD=SPEC``) and what they set: the env keywords' names (module table
#: of :mod:`envs.config`), times in seconds.
GRID_FIELDS = {
    "mass": "scale of every perturbable body's mass (perturbation.scale.<all bodies>)",
    "mass.<body>": "scale of one body's mass",
    "delay": "input delay, s (delay.tau)",
    "noise": "measurement-noise standard deviation (noise.std)",
    "disturbance_gain": "gain of the disturbance (needs --disturbance or a scenario with one)",
    "control_dt": "control period, s",
    "t_final": "episode length, s",
    "init_noise": "half-width of uniform noise on x(0)",
    "x0.<i>": "component i (0-based) of the initial state",
    "params.<name>": "plant parameter (e.g. params.u1_max, params.g)",
    "<kind>.<field>[.<key>]": "any field of a spec: perturbation, delay, disturbance, noise, reference "
                              "(e.g. delay.tau, disturbance.gain, perturbation.scale.link2)",
}

def parse_values(text: str) -> list[float]:
    """``lo:hi:n`` (n points, ends included), ``a,b,c`` or one number."""
    s = text.strip()
    try:
        if ":" in s:
            parts = s.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, k = float(parts[0]), float(parts[1]), int(parts[2])
            if k < 1:
                raise ValueError
            vals = np.linspace(lo, hi, k).tolist()
        else:
            vals = [float(v) for v in s.split(",")]
    except ValueError:
        raise ValueError(f"grid values {text!r}: use lo:hi:n, a,b,c or a number") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"grid values {text!r} must be finite numbers")
    return [float(v) for v in vals]


def parse_grid(items: Iterable[str]) -> list[tuple[str, list[float]]]:
    """``["mass=0.8:1.2:5", "delay=0,0.024,0.03"]`` -> [(field, values), ...] (fields checked
    syntactically here, against the env by :func:`validate_grid`)."""
    axes = []
    for it in items:
        if "=" not in it:
            raise ValueError(f"grid {it!r}: use FIELD=lo:hi:n or FIELD=a,b,c")
        name, spec = it.split("=", 1)
        name = name.strip()
        _field_kind(name)  # syntax check: ValueError for an unknown field
        if any(a == name for a, _ in axes):
            raise ValueError(f"grid field {name!r} given twice")
        axes.append((name, parse_values(spec)))
    return axes


def _field_kind(name: str) -> str:
    simple = {"mass", "delay", "noise", "disturbance_gain", "control_dt", "t_final", "init_noise"}
    if name in simple:
        return name
    head, _, rest = name.partition(".")
    if rest and head in ("mass", "x0", "params") or (rest and head in SPEC_KINDS):
        return head
    raise ValueError(f"unknown grid field {name!r}; fields: " + ", ".join(GRID_FIELDS))


def check_field(name: str) -> str:
    """``name`` if it is a grid field (:data:`GRID_FIELDS`), else a
    ValueError naming it and the fields (for searches over one field: ``envs.margins``)."""
    _field_kind(name)
    return name


def _set_path(d: dict, path: Sequence[str], value) -> None:
    for k in path[:-1]:
        nxt = d.get(k)
        if not isinstance(nxt, dict):
            nxt = coerce_spec(k, nxt).to_dict() if k in SPEC_KINDS and nxt is not None else {}
            d[k] = nxt
        d = nxt
    d[path[-1]] = value


def apply_field(kw: dict, name: str, value: float, plant: Mapping[str, Any]) -> dict:
    """A copy of env keywords ``kw`` with grid field ``name`` set to ``value``."""
    kw = copy.deepcopy(kw)
    head = _field_kind(name)
    rest = name.partition(".")[2]
    v = float(value)
    if head == "mass":
        bodies = plant["perturbable"] if not rest else [rest]
        for b in rest and [rest] or bodies:
            if b not in plant["perturbable"]:
                raise ValueError(f"grid field {name!r}: {plant['plant']} has no perturbable {b!r}; "
                                 f"names: {', '.join(plant['perturbable'])}")
        pert = coerce_spec("perturbation", kw.get("perturbation")).to_dict()
        sched = pert.get("schedule")
        scheduled = set()
        if isinstance(sched, str):
            from .presets import PERTURBATION_SCHEDULES

            if sched in PERTURBATION_SCHEDULES:
                scheduled = set(PERTURBATION_SCHEDULES[sched].bodies)
        elif isinstance(sched, Mapping):
            scheduled = set(sched)
        scale = dict(pert.get("scale") or {})
        free = [b for b in bodies if b not in scheduled]
        if not free:
            raise ValueError(f"grid field {name!r}: {', '.join(bodies)} follow the mass schedule {sched!r}; "
                             "a scale would clash with it")
        for b in free:
            scale[b] = v
        pert["scale"] = scale
        kw["perturbation"] = pert
    elif head == "delay" and not rest:
        kw["delay"] = {**coerce_spec("delay", kw.get("delay")).to_dict(), "tau": v}
    elif head == "noise" and not rest:
        kw["noise"] = {**coerce_spec("noise", kw.get("noise")).to_dict(), "std": v}
    elif head == "disturbance_gain" and not rest:
        if kw.get("disturbance") is None:
            raise ValueError("grid field 'disturbance_gain' needs a disturbance (--disturbance PRESET)")
        kw["disturbance"] = {**coerce_spec("disturbance", kw["disturbance"]).to_dict(), "gain": v}
    elif head == "control_dt":
        kw["control_dt"] = v
    elif head == "t_final":
        kw["t_final"] = v
    elif head == "init_noise":
        kw["init_noise"] = v
    elif head == "x0":
        try:
            i = int(rest)
        except ValueError:
            raise ValueError(f"grid field {name!r}: the index after 'x0.' must be an integer") from None
        x0 = list(kw.get("x0") or [0.0] * plant["n_x"])
        if not 0 <= i < len(x0):
            raise ValueError(f"grid field {name!r}: x0 has {len(x0)} entries")
        x0[i] = v
        kw["x0"] = x0
    elif head == "params":
        if rest not in plant["params_fields"]:
            raise ValueError(f"grid field {name!r}: {plant['plant']} has no parameter {rest!r}; "
                             f"parameters: {', '.join(plant['params_fields'])}")
        p = kw.get("params") or {}
        p = dict(p) if isinstance(p, Mapping) else {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
        p[rest] = v
        kw["params"] = p
    else:  # <kind>.<field>[.<key>]
        _set_path(kw, [head] + rest.split("."), v)
    return kw


#: Grid values per axis that :func:`validate_grid` builds the env for (longer axes: this many,
#: evenly spaced, both ends included).
VALIDATE_PER_AXIS = 256


def validate_grid(env_id: str, base_kw: dict, axes, plant) -> None:
    """Build the env once per grid value (each axis on the base set-up): bad fields or values
    raise ValueError before any episode runs.  O(sum of axis lengths), not O(grid points);
    an axis longer than :data:`VALIDATE_PER_AXIS` is checked at that many evenly spaced values
    (ends included) -- a bad value in between still stops the sweep with its ValueError when
    its episode runs."""
    for name, values in axes:
        if len(values) > VALIDATE_PER_AXIS:
            idx = np.unique(np.linspace(0, len(values) - 1, VALIDATE_PER_AXIS).round().astype(int))
            values = [values[i] for i in idx]
        for v in values:
            kw = apply_field(base_kw, name, v, plant)
            try:
                env = make_env(env_id, kw)
            except ValueError as exc:
                raise ValueError(f"grid field {name}={v:g}: {exc}") from None
            env.close()
