"""Mass boxes as norm-bounded uncertainty: the T-S model of a box of mass scales from the plant's
equations (every name here is importable from :mod:`controllers.margins`, whose
:func:`~controllers.margins.certified_mass_margin` and ``mass_box_stability`` use it).

Mass box as norm-bounded uncertainty (:func:`mass_scaled_matrices`, :func:`mass_box_model`,
:func:`controllers.margins.certified_mass_margin` with ``theorem="robust"``).  From the plant's equations at each
rule's centre q_c (the B_i of both library models are the equations' input rows there):

* two-link (eq. 3.52): M(q; m) q'' = tau - h(q, q'; m) with M and h linear in (m1, m2).  The
  model's input rows are M(q_c)^-1 (checked), so F_i = M(q_c; m0) [A_i]_acc is its force-level
  model of -h.  Row 1 of -h is (m1 + m2) g l1 sin q1 - m2 l1 l2 sin(q1 - q2) q2'^2, row 2 is
  m2 g l2 sin q2 + m2 l1 l2 sin(q1 - q2) q1'^2, so at masses m: [A_i]_acc(m) = M(q_c; m)^-1
  D(m) F_i and [B_i]_acc(m) = M(q_c; m)^-1, D scaling row 1's angle columns by
  (m1 + m2)/(m1_0 + m2_0) and every other entry by m2/m2_0;
* cart-pole (eq. 2.47): x2' = (g sin x1 - a m l x2^2 sin(2 x1)/2 - a cos(x1) u) / den,
  a = 1/(m + M), den = 4l/3 - a m l cos^2 x1: at the rule centre c, [A_i]_2(m, M) =
  [A_i]_2 den_0/den and [B_i]_2(m, M) = [B_i]_2 (a/a_0) den_0/den.

Both give A_i and B_i / s when every mass is scaled by s.  A box of per-body scales is then an
interval model (eq. 2.33-2.34): the entry-wise hull over a grid of the box (the entries are
monotone in each scale along every grid line -- checked, so the vertices carry the extremes),
centre model plus eq. (2.35)-(2.40).  A common scale s in [s_lo, s_hi] uses the exact one-term
form B_i(theta) = theta_c B_i + sqrt(theta_r) B_i F sqrt(theta_r), ||F|| <= 1
(``NormBounded.scaled_input``).  A model that has its own norm-bounded uncertainty (the
cart-pole's identification bounds) keeps it: the mass terms are appended.  The robust theorem
with the gains fixed (:func:`controllers.lmi.robust.robust_stability_of_gains`, Thm 4.1) then
certifies the whole box; :func:`controllers.margins.certified_mass_margin` bisects its upper (or lower) end.
"""
from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from tsfuzzy.models.ts_model import TSModel
from tsfuzzy.models.uncertainty import NormBounded, interval_hull

__all__ = ["RIGID_BODY_PLANTS", "mass_bodies", "mass_scaled_matrices", "mass_box_model"]

#: plants whose non-input forces all scale with the masses (B -> B / s is exact)
RIGID_BODY_PLANTS = ("two_link", "cartpole")

#: the bodies of each plant's mass scales (the env's ``mass.<body>`` names)
_BODIES = {"two_link": ("link1", "link2"), "cartpole": ("cart", "pole")}


def mass_bodies(model: TSModel) -> tuple[str, ...]:
    """The body names of the model's plant (``mass.<body>`` in the envs)."""
    plant = (model.meta or {}).get("plant")
    if plant not in RIGID_BODY_PLANTS:
        raise ValueError(f"certified mass margins need a model of a plant whose forces all scale with the masses "
                         f"({', '.join(RIGID_BODY_PLANTS)}); {model.name!r} is for plant {plant!r}")
    return _BODIES[plant]


def _rule_centres(model: TSModel) -> np.ndarray:
    """(r, n) premise-variable centres of each rule (NaN for a state no premise tests)."""
    out = np.full((model.n_rules, model.n_states), np.nan)
    by_name = {p.name: p for p in model.rule_base.premises}
    for i, rule in enumerate(model.rule_base.rules):
        for name, set_name in rule.items():
            prem = by_name[name]
            c = getattr(prem.sets[set_name], "center", None)
            if c is None or prem.transform not in ("identity", "abs"):
                raise ValueError(f"per-body mass maps need triangular sets on the states (or |states|); "
                                 f"{model.name!r} premise {name!r} is {prem.transform!r} / "
                                 f"{type(prem.sets[set_name]).__name__}")
            out[i, prem.state] = float(c)
    return out


def _two_link_map(model: TSModel):
    from tsfuzzy.models.plants.two_link import TwoLinkParams, mass_matrix

    p = model.meta.get("params") or {}
    base = TwoLinkParams(m1=p.get("m1", 1.0), m2=p.get("m2", 1.0), l1=p.get("l1", 1.0), l2=p.get("l2", 1.0))
    C = _rule_centres(model)
    if model.n_states != 4 or np.isnan(C[:, [0, 2]]).any():
        raise ValueError(f"{model.name!r}: the two-link map needs 4 states and rules centred on x1 and x3")
    acc = [1, 3]
    F = []
    for i in range(model.n_rules):
        M0 = mass_matrix((C[i, 0], C[i, 2]), base)
        if not np.allclose(model.B[i][acc], np.linalg.inv(M0), atol=1e-9) or np.abs(model.B[i][[0, 2]]).max() > 0:
            raise ValueError(f"{model.name!r} rule {i + 1}: B_i is not [0; M(q_c)^-1] at the rule centre "
                             f"{C[i, [0, 2]]}; the per-body mass map needs the equations' input rows")
        F.append(M0 @ model.A[i][acc])

    def at(scales):
        m1, m2 = base.m1 * scales.get("link1", 1.0), base.m2 * scales.get("link2", 1.0)
        pm = dataclasses.replace(base, m1=m1, m2=m2)
        r1, r2 = (m1 + m2) / (base.m1 + base.m2), m2 / base.m2
        D = np.array([[r1, r2, r1, r2], [r2, r2, r2, r2]])
        A, B = model.A.copy(), model.B.copy()
        for i in range(model.n_rules):
            Minv = np.linalg.inv(mass_matrix((C[i, 0], C[i, 2]), pm))
            A[i][acc] = Minv @ (D * F[i])
            B[i][acc] = Minv
        return A, B
    return at


def _cartpole_map(model: TSModel):
    p = model.meta.get("params") or {}
    if model.n_states != 2:
        raise ValueError(f"{model.name!r}: the cart-pole map needs the 2-state pole model")
    m0, M0, l = float(p.get("m", 2.5)), float(p.get("M", 9.0)), float(p.get("l", 0.5))
    C = _rule_centres(model)[:, 0]
    if np.isnan(C).any():
        raise ValueError(f"{model.name!r}: the cart-pole map needs rules centred on x1")
    c2 = np.cos(C) ** 2
    a0 = 1.0 / (m0 + M0)
    den0 = 4 * l / 3 - a0 * m0 * l * c2

    def at(scales):
        m, M = m0 * scales.get("pole", 1.0), M0 * scales.get("cart", 1.0)
        a = 1.0 / (m + M)
        ratio = den0 / (4 * l / 3 - a * m * l * c2)
        A, B = model.A.copy(), model.B.copy()
        A[:, 1, :] *= ratio[:, None]
        B[:, 1, :] *= (a / a0 * ratio)[:, None]
        return A, B
    return at


def mass_scaled_matrices(model: TSModel, scales) -> tuple[np.ndarray, np.ndarray]:
    """A_i, B_i of the T-S model with each body's mass (and inertia) times ``scales[body]``
    (missing bodies: 1; ``{"all": s}``: every body), from the plant's equations (module
    docstring).  Every body scaled by s gives (A_i, B_i / s) exactly."""
    bodies = mass_bodies(model)
    sc = _scales(model, scales, bodies)
    if len(set(sc.values())) == 1:
        s = next(iter(sc.values()))
        return model.A.copy(), model.B / s
    at = (_two_link_map if model.meta["plant"] == "two_link" else _cartpole_map)(model)
    return at(sc)


def _scales(model, scales, bodies) -> dict:
    scales = dict(scales)
    if "all" in scales:
        if len(scales) > 1:
            raise ValueError(f"give either 'all' or per-body scales, got {sorted(scales)}")
        scales = {b: scales["all"] for b in bodies}
    for b, v in scales.items():
        if b not in bodies:
            raise ValueError(f"{model.name!r} has no body {b!r}; bodies: {', '.join(bodies)} (or 'all')")
        if not (isinstance(v, (int, float, np.floating)) and math.isfinite(v) and v > 0):
            raise ValueError(f"mass scale of {b!r} must be a positive number, got {v!r}")
    return {b: float(scales.get(b, 1.0)) for b in bodies}


def mass_box_model(model: TSModel, box, *, grid: int = 5) -> TSModel:
    """The T-S model of a mass box as norm-bounded uncertainty (module docstring).

    ``box`` = ``{"all": (lo, hi)}`` (every mass times one s in [lo, hi]: the exact one-term
    form) or ``{body: (lo, hi), ...}`` (other bodies nominal: the interval hull over a
    ``grid``-point-per-axis grid of the box, monotonicity along every grid line checked).
    Returns the centre model with the mass terms (appended to the model's own terms)."""
    bodies = mass_bodies(model)
    if not box:
        raise ValueError("empty mass box: give {'all': (lo, hi)} or {body: (lo, hi)}")
    axes = {}
    for b, iv in dict(box).items():
        try:
            lo, hi = (float(v) for v in iv)
        except (TypeError, ValueError):
            raise ValueError(f"mass box {b!r}: give (lo, hi), got {iv!r}") from None
        if not (0 < lo <= hi and math.isfinite(hi)):
            raise ValueError(f"mass box {b!r}: need 0 < lo <= hi < inf, got ({lo!r}, {hi!r})")
        axes[b] = (lo, hi)
    _scales(model, {b: lo for b, (lo, _) in axes.items()}, bodies)   # names checked
    if all(lo == hi for lo, hi in axes.values()):
        raise ValueError(f"mass box {axes} is a single point: there is no uncertainty to describe")
    if "all" in axes or set(axes) == set(bodies) and len({v for v in axes.values()}) == 1:
        lo, hi = next(iter(axes.values()))
        Bc, nb = NormBounded.scaled_input(model.B, 1.0 / hi, 1.0 / lo)
        Ac = model.A
        how = "common scale: B_i theta, theta in [1/hi, 1/lo] (one term)"
    else:
        names = list(axes)
        vals = [np.linspace(lo, hi, int(grid)) if hi > lo else np.array([lo]) for lo, hi in axes.values()]
        shape = tuple(len(v) for v in vals)
        As = np.empty(shape + model.A.shape)
        Bs = np.empty(shape + model.B.shape)
        for idx in itertools.product(*[range(k) for k in shape]):
            As[idx], Bs[idx] = mass_scaled_matrices(model, {nm: float(v[k]) for nm, v, k in zip(names, vals, idx)})
        for ax, k in enumerate(shape):
            if k < 3:
                continue
            for X, what in ((As, "A"), (Bs, "B")):
                d = np.diff(X, axis=ax)
                tol = 1e-12 * max(1.0, float(np.abs(X).max()))
                if np.any((d.max(axis=ax) > tol) & (d.min(axis=ax) < -tol)):
                    raise ValueError(f"mass box: an entry of {what}_i is not monotone in the scale of "
                                     f"{names[ax]!r}; the vertex hull would not bound it")
        Ac, Bc, dA, dB = interval_hull(As.reshape((-1,) + model.A.shape), Bs.reshape((-1,) + model.B.shape))
        nb = NormBounded.from_interval_bounds(dA, dB)
        how = f"per-body interval hull over a {'x'.join(map(str, shape))} grid of the box"
    own = model.norm_bounded
    if own is not None:
        nb = NormBounded(own.M + nb.M, own.N1 + nb.N1, own.N2 + nb.N2)
    meta = {**(model.meta or {}), "mass_box": {b: list(v) for b, v in axes.items()}, "mass_box_form": how}
    return model.with_(A=np.asarray(Ac), B=np.asarray(Bc), norm_bounded=nb, meta=meta)
