"""Certified margins of designs on models identified from an MJCF (``scripts/identify.py``):
the mass box from MuJoCo itself, and the sampled-data forms for a plant that holds its input.

Mass box (:func:`mujoco_mass_box_model`).  The plants of :mod:`controllers.mass_box` map masses
to their T-S model through their own equations; an MJCF has none, so the map is MuJoCo's: at each
rule's centre c_i (the premise variables at their sets' centres, the other states at the
operating point) the Jacobians A(c_i; s), B(c_i; s) of x' are taken by central differences with
the masses scaled by s (inertias along, ``mj_setConst``), and the rule's matrices move by the
change, A_i(s) = A_i + A(c_i; s) - A(c_i; 1) (B likewise).  The box of scales is then the interval
hull over a grid of it (entries checked monotone along the grid, so its vertices carry the
extremes, eq. 2.33-2.34), as norm-bounded terms (eq. 2.35-2.40) appended to the model's own
identified bands.  Unlike the B_i / s form this includes what does not scale with mass (joint
damping, armature, springs).

A model identified over mass ranges (``--mass BODY=lo:hi``) already holds its box in its bands:
a robust design on it certifies those ranges (:func:`identified_mass_margin`), and the MuJoCo box
is for models without ranges.

Certified margins (:func:`certified_mjcf_mass_margin`, :func:`certified_sampled_delay_margin`),
gains fixed, by :func:`controllers.lmi.search.bisect_max`: the mass scale up to which Thm 4.1
(``robust_stability_of_gains``) -- or, for a control period h longer than the physics step, the
sampled-data certificate of :mod:`controllers.sampled` at h -- holds on the box model; the delay
up to which the sampled-data certificate holds at h (its ``max_delay`` search).
"""
from __future__ import annotations

import itertools
import math

import numpy as np

from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import NormBounded, interval_hull

from .lmi.search import NotCertifiedAtStart, Unbounded, bisect_max, probe_solution
from .margins import CertifiedMargin, gains_of

__all__ = ["is_mjcf_model", "mujoco_mass_box_model", "certified_mjcf_mass_margin", "certified_sampled_delay_margin",
           "identified_mass_margin"]


def is_mjcf_model(model: TSModel) -> bool:
    """True for a model identified (or linearized) from an MJCF by :mod:`models.identify`."""
    return "mjcf" in ((model.meta or {}).get("identification") or {})


def _system(model: TSModel):
    from tsfuzzy.models.identify.mujoco_system import MujocoSystem

    ident = model.meta["identification"]
    T = ident.get("state_map")
    n = model.n_states
    T = None if T is None or np.array_equal(np.asarray(T, float), np.eye(n)) else np.asarray(T, float)
    return MujocoSystem(ident["mjcf"], ident["state"], ident["inputs"], state_map=T)


def _centres(model: TSModel) -> np.ndarray:
    """(r, n) absolute rule centres: the operating point (or 0) with each premise state at its
    set's centre (deviation models: the centre added to x_eq)."""
    from .mass_box import _rule_centres

    base = np.zeros(model.n_states) if model.x_eq is None else np.asarray(model.x_eq, dtype=float)
    if not model.rule_base.premises:
        return base[None].copy()
    C = _rule_centres(model)
    return base + np.where(np.isnan(C), 0.0, C)


def _scaled(mj_model, scales: dict):
    import mujoco

    m = mj_model.__copy__()
    for bid, s in scales.items():
        m.body_mass[bid] = mj_model.body_mass[bid] * s
        m.body_inertia[bid] = mj_model.body_inertia[bid] * s
    mujoco.mj_setConst(m, mujoco.MjData(m))
    return m


def mujoco_mass_box_model(model: TSModel, box, *, grid: int = 5, step: float = 1e-6) -> TSModel:
    """The model of a box of mass scales as norm-bounded uncertainty (module docstring);
    ``box`` = ``{"all": (lo, hi)}`` (every body with a positive mass scaled by one s) or
    ``{body: (lo, hi), ...}`` (the others nominal)."""
    from tsfuzzy.models.identify.mujoco import _jacobians

    if not is_mjcf_model(model):
        raise ValueError(f"model {model.name!r} was not identified from an MJCF (meta identification mjcf)")
    sysm = _system(model)
    m = sysm.model
    bodies = [m.body(k).name for k in range(m.nbody)]
    mass_bodies = [k for k in range(1, m.nbody) if m.body_mass[k] > 0]
    axes = []
    for b, iv in dict(box).items():
        lo, hi = (float(v) for v in iv)
        if not (0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"mass box {b!r}: need 0 < lo <= hi < inf, got ({lo!r}, {hi!r})")
        if b == "all":
            ids = mass_bodies
        elif b in bodies[1:]:
            ids = [bodies.index(b)]
        else:
            raise ValueError(f"mass box: unknown body {b!r}; the MJCF has bodies {bodies[1:]} (or 'all')")
        axes.append((ids, np.linspace(lo, hi, int(grid)) if hi > lo else np.array([lo])))
    if all(len(v) == 1 for _, v in axes):
        raise ValueError(f"mass box {dict(box)} is a single point: there is no uncertainty to describe")
    C = _centres(model)
    u0 = np.zeros(model.n_inputs) if model.u_eq is None else np.asarray(model.u_eq, dtype=float)

    def jac(mm):
        out = []
        for c in C:
            A, B = _jacobians(lambda x, u: sysm.xdot(x[None], u[None], model=mm)[0], c, u0, step)
            out.append((A, B))
        return np.array([a for a, _ in out]), np.array([b for _, b in out])

    A1, B1 = jac(m)
    shape = tuple(len(v) for _, v in axes)
    As = np.empty(shape + model.A.shape)
    Bs = np.empty(shape + model.B.shape)
    for idx in itertools.product(*[range(k) for k in shape]):
        scales: dict = {}
        for (ids, vals), k in zip(axes, idx):
            for bid in ids:
                scales[bid] = scales.get(bid, 1.0) * float(vals[k])
        As[idx], Bs[idx] = jac(_scaled(m, scales))
    As = model.A + (As - A1)
    Bs = model.B + (Bs - B1)
    for ax, k in enumerate(shape):
        if k < 3:
            continue
        for X, what in ((As, "A"), (Bs, "B")):
            d = np.diff(X, axis=ax)
            tol = 1e-9 * max(1.0, float(np.abs(X).max()))
            if np.any((d.max(axis=ax) > tol) & (d.min(axis=ax) < -tol)):
                raise ValueError(f"mass box: an entry of {what}_i is not monotone in the scale; the grid's hull "
                                 "would not bound it")
    Ac, Bc, dA, dB = interval_hull(As.reshape((-1,) + model.A.shape), Bs.reshape((-1,) + model.B.shape))
    nb = NormBounded.from_interval_bounds(dA, dB) if (dA > 0).any() or (dB > 0).any() else None
    own = model.norm_bounded
    if own is not None and nb is not None:
        nb = NormBounded(own.M + nb.M, own.N1 + nb.N1, own.N2 + nb.N2)
    elif nb is None:
        nb = own
    meta = {**(model.meta or {}), "mass_box": {str(b): list(map(float, v)) for b, v in dict(box).items()},
            "mass_box_form": "MuJoCo Jacobians at the rule centres, interval hull over the grid"}
    return model.with_(A=np.asarray(Ac), B=np.asarray(Bc), norm_bounded=nb, meta=meta)


def identified_mass_margin(design, *, body: str = "all", direction: str = "up",
                           nominal: dict | None = None) -> CertifiedMargin | None:
    """The mass scales a robust design on a model identified over mass ranges
    (``identify_mujoco(mass_ranges=...)``) certifies by construction: its bands contain x' for
    every mass in the ranges, and the design (Thm 4.1 / the sampled-data LKF with the bands) is
    verified on them.  ``body="all"``: every body scaled by one s, so every body with a positive
    mass must have a range and s is limited by the narrowest; None when the model has no ranges
    (or the design is nominal)."""
    model = design.model
    ident = (model.meta or {}).get("identification") or {}
    ranges = ident.get("mass_ranges") or {}
    if not ranges or (design.params or {}).get("robust") is False or model.norm_bounded is None:
        return None
    sysm = _system(model)
    m = sysm.model
    masses = {m.body(k).name: float(m.body_mass[k]) for k in range(1, m.nbody) if m.body_mass[k] > 0}
    if nominal:
        masses.update({b: float(v) for b, v in nominal.items() if b in masses})
    bodies = list(masses) if body == "all" else [body]
    theorem = "the identified mass range (the design's bands contain it)"
    key = f"mass_scale{'' if body == 'all' else '.' + body}_{direction}"
    missing = [b for b in bodies if b not in ranges]
    if missing:
        return CertifiedMargin(key, theorem, None, (None, 1.0), f"bodies {missing} were identified at their nominal "
                               "mass only (no --mass range)", [], {"body": body, "ranges": ranges})
    if direction == "up":
        v = min(float(ranges[b][1]) / masses[b] for b in bodies)
        ok = v >= 1.0
    else:
        v = max(float(ranges[b][0]) / masses[b] for b in bodies)
        ok = v <= 1.0
    if not ok:
        return CertifiedMargin(key, theorem, None, (None, 1.0), "the nominal masses are outside the identified ranges",
                               [], {"body": body, "ranges": ranges})
    return CertifiedMargin(key, theorem, v, (v, None), f"certified for {body} mass scales in "
                           + (f"[1, {v:.5g}]" if direction == "up" else f"[{v:.5g}, 1]")
                           + " (" + ", ".join(f"{b} {ranges[b][0]:g}-{ranges[b][1]:g} kg" for b in bodies) + ")",
                           [], {"body": body, "ranges": ranges, "nominal": {b: masses[b] for b in bodies}})


def _law(design) -> str:
    return getattr(design, "law", "regulation")


def certified_mjcf_mass_margin(design, *, body: str = "all", direction: str = "up", control_dt: float | None = None,
                               delay: float = 0.0, rel_tol: float = 1e-2, max_scale: float = 1e2,
                               solver: str = "auto") -> CertifiedMargin:
    """Largest s >= 1 (``"up"``) or smallest s <= 1 (``"down"``) such that the mass box [1, s]
    (or [s, 1]) of ``body`` (``"all"``: every body) is certified (module docstring): by Thm 4.1
    with the gains fixed, or by the sampled-data certificate at ``control_dt`` (with ``delay``)."""
    from .lmi.robust import robust_stability_of_gains
    from .sampled import sampled_data_certificate

    model = design.model
    K = gains_of(model, design)
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    sampled = control_dt is not None
    robust_design = (design.params or {}).get("robust") is not False

    def check(lo, hi):
        base = model if robust_design else model.with_(norm_bounded=None)
        mm = base if lo == hi == 1.0 else mujoco_mass_box_model(base, {body: (lo, hi)})
        if sampled:
            law = "regulation" if _law(design) in ("regulation", "operating_point") else _law(design)
            gains = {"K": K} if law == "regulation" else {"K1": K}
            c = sampled_data_certificate(mm, gains, law, float(control_dt), float(delay), max_period=False,
                                         max_delay=False, solver=solver)
            if not c.certified:
                from .lmi.core import LMIError
                raise LMIError(f"sampled-data certificate not certified at h = {control_dt:g} s: {c.outcome}")
            return c
        if mm.norm_bounded is None:
            from .margins import mass_scale_stability
            return mass_scale_stability(mm, K, 1.0, 1.0, solver=solver)
        return robust_stability_of_gains(mm, K, solver=solver)

    theorem = (f"sampled-data LKF at h = {control_dt * 1e3:g} ms over the MuJoCo mass box" if sampled else
               "Thm 4.1 with fixed gains over the MuJoCo mass box (norm-bounded)")
    if direction == "up":
        probe = lambda s: probe_solution(lambda: check(1.0, s))  # noqa: E731
    else:
        probe = lambda q: probe_solution(lambda: check(1.0 / q, 1.0))  # noqa: E731
    key = f"mass_scale{'' if body == 'all' else '.' + body}_{direction}"
    settings = {"body": body, "control_dt": control_dt, "delay": delay, "rel_tol": rel_tol}
    try:
        res = bisect_max(probe, 1.0, 1.25, rel_tol=rel_tol, max_hi=max_scale)
    except NotCertifiedAtStart as exc:
        return CertifiedMargin(key, theorem, None, (None, 1.0), "not certified at the nominal masses", exc.probes,
                               settings)
    except Unbounded as exc:
        v = exc.level if direction == "up" else 1.0 / exc.level
        return CertifiedMargin(key, theorem, v, (v, None), f"certified up to the search limit ({v:g})", exc.probes,
                               settings)
    if direction == "up":
        msg = f"certified for {body} mass scales in [1, {res.value:.5g}], not [1, {res.bracket[1]:.5g}]"
        return CertifiedMargin(key, theorem, res.value, res.bracket, msg, res.probes, settings)
    v, b = 1.0 / res.value, 1.0 / res.bracket[1]
    msg = f"certified for {body} mass scales in [{v:.5g}, 1], not [{b:.5g}, 1]"
    return CertifiedMargin(key, theorem, v, (v, b), msg, [(1.0 / q, o) for q, o in res.probes], settings)


def certified_sampled_delay_margin(design, control_dt: float, *, rel_tol: float = 1e-2,
                                   solver: str = "auto") -> CertifiedMargin:
    """The largest input delay the sampled-data certificate (controllers.sampled) covers at the
    control period ``control_dt`` (its ``max_delay`` search; the design's bands where robust)."""
    from .sampled import sampled_data_certificate

    law = "regulation" if _law(design) in ("regulation", "operating_point") else _law(design)
    K = gains_of(design.model, design)
    gains = {"K": K} if law == "regulation" else {"K1": K}
    robust = False if (design.params or {}).get("robust") is False else None
    c = sampled_data_certificate(design.model, gains, law, float(control_dt), 0.0, robust=robust, max_period=False,
                                 max_delay=True, rel_tol=rel_tol, solver=solver)
    theorem = f"sampled-data LKF at h = {control_dt * 1e3:g} ms (controllers.sampled)"
    if not c.certified:
        return CertifiedMargin("delay", theorem, None, (None, 0.0), f"not certified at h = {control_dt:g} s, no delay",
                               [], {"control_dt": control_dt})
    v = float(c.max_delay)
    search = c.searches.get("delay", {})
    fail = search.get("bracket", [v, None])[1] if "note" not in search else None
    probes = [(float(a), str(o)) for a, o in search.get("probes", [])]
    return CertifiedMargin("delay", theorem, v, (v, fail), f"certified for delays up to {v * 1e3:.4g} ms at "
                           f"h = {control_dt * 1e3:g} ms", probes, {"control_dt": control_dt, "rel_tol": rel_tol})
