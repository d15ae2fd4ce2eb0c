"""Ready-made designs of the seeds, for the quickstart, the benchmarks and the tests.

Each function solves the LMI design of one published example with the seed's data; the numbers
are the thesis's (no env is imported: the reference model is restated here, and a test checks
it against ``envs.presets.REFERENCES``).
"""
from __future__ import annotations

import numpy as np

__all__ = ["A_R_354", "reference_354", "design_manipulator_gc", "design_manipulator_gc_limited", "U_MAX_TWO_LINK",
           "R_PEAK_355", "X_R0_351", "design_manipulator_certified", "CERTIFIED_TRACKING"]

#: thesis eq. (3.54): the reference model x_r' = A_r x_r + r of Sec. 3.5.1
A_R_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], dtype=float)
#: x_r(0) of Sec. 3.5.1
X_R0_351 = (-0.5, 0.0, 0.5, 0.0)
#: the torque limits of the two-link plant (models.plants.two_link.TwoLinkParams u1_max, u2_max), N m
U_MAX_TWO_LINK = (25.0, 15.0)
#: sup_t r(t)' r(t) of eq. (3.55): 64 sin^2 t + 64 cos^2 t = 64
R_PEAK_355 = 64.0


def reference_354(t):
    """r(t) of thesis eq. (3.55): [0, 8 sin t, 0, 8 cos t] (vectorized over ``t``)."""
    t = np.asarray(t, dtype=float)
    z = np.zeros_like(t)
    return np.stack([z, 8.0 * np.sin(t), z, 8.0 * np.cos(t)], axis=-1)


def design_manipulator_gc(relaxation: str = "tuan", x0=(0.5, 0.0, -0.5, 0.0), tf: float = 30.0, *, u_max=None,
                          **kw):
    """The 9-rule manipulator guaranteed-cost design of thesis Sec. 3.5.1 (Theorem 3.2,
    eq. 3.23-3.26): Q = 25e3 I, R = diag(0.5, 0.5), reference eq. (3.54)/(3.55), x(0) and
    x_r(0) of the thesis, horizon ``tf``.  ``u_max`` (e.g. the env's torque limits [25, 15] N m)
    adds the input constraint of :func:`controllers.lmi.guaranteed_cost_tracking` (not part of
    the thesis's example); further keywords go to that function.  The design is taken at a central
    point certifying J0 within 1e-5 of the minimum (``center``, see ``controllers.lmi.cost.CENTER``):
    the exact minimizer's gains leave the model's domain on MuJoCo under the env's torque limits."""
    from tsfuzzy.models.library import get_model

    from .lmi import guaranteed_cost_tracking, reference_energy
    from .lmi.cost import CENTER

    energy = reference_energy(reference_354, tf)
    if u_max is not None:
        kw["u_max"] = u_max
    kw.setdefault("center", CENTER)   # a central point within 1e-5 of min J0: its gains survive MuJoCo's limits
    return guaranteed_cost_tracking(get_model("two_link_9rule"), 25e3 * np.eye(4), np.diag([0.5, 0.5]),
                                    A_R_354, list(x0), list(X_R0_351), energy, relaxation=relaxation, **kw)


def design_manipulator_gc_limited(relaxation: str = "tanaka_wang", x0=(0.5, 0.0, -0.5, 0.0), tf: float = 30.0, *,
                                  u_max=U_MAX_TWO_LINK, inv_rate: float = 3.0, u_refine: int = 0, **kw):
    """The Sec. 3.5.1 design of :func:`design_manipulator_gc` with the plant's torque limits as an
    input constraint -- an addition to the thesis: ``u_bound="invariant"`` of
    :func:`controllers.lmi.guaranteed_cost_tracking` (an invariant ellipsoid around (e(0), x_r(0))
    for every reference input with r'r <= 64 (eq. 3.55), on which |u_k| <= u_max_k and |q1|, |q2| <=
    pi/2), the reference-channel form of the cost LMIs (``reference_channel="reference"``: tighter,
    same proof) and Tanaka-Wang relaxation.

    ``inv_rate`` = 3 (lambda of the invariance LMI), measured here with the 30 s scenario on
    MuJoCo: no saturation, the arm stays in the domain (|q| <= 0.54 rad), the certificate applies
    and holds, but the low-gain loop (max |K1| = 27) does not track (error after the transient
    1.65 rad; lambda = 1 with the bisected level: 1.38 rad, also in the domain).
    ``u_refine`` = 0: the level is the first feasible one
    of the doubling search (within a factor 2 of the smallest; bisection costs one solve per step).
    Further keywords go to the theorem."""
    kw.setdefault("reference_channel", "reference")
    kw.setdefault("center", None)
    return design_manipulator_gc(relaxation, x0, tf, u_max=list(u_max), u_bound="invariant", r_peak=R_PEAK_355,
                                 inv_rate=inv_rate, u_refine=u_refine, **kw)


#: the certified tracking design of the main job: decay lam of V (1/s), the torque-equivalent
#: mismatch it absorbs (N m per joint; the largest with 25/15 N m and these settings is 1.75), the
#: half-width of the tube around q_r over which the feed-forward is bounded (rad)
CERTIFIED_TRACKING = {"decay": 12.0, "mismatch": 1.6, "tube": 0.02}


def design_manipulator_certified(x0=None, *, objective: str = "precision", m2: float = 1.0, **kw):
    """The Sec. 3.5.1 tracking task (eq. 3.54/3.55, 30 s, |u| <= 25/15 N m) with a certificate
    that survives saturation and model mismatch -- an addition to the thesis:
    :func:`controllers.lmi.saturated_tracking` on the 25-rule T-S model of the arm's own
    equations (``models.library.two_link_plant_25rule``, link-2 mass ``m2``), the two-DOF law
    u = sat(sum mu_j K_j e + u_ff) with the model-matching feed-forward, settings
    :data:`CERTIFIED_TRACKING` (overridden by keywords).  ``x0`` (default x_r(0) of the thesis):
    the plant's initial state, which the certified ellipsoid must contain (objective
    "precision"), or along whose error the region is maximized (objective "region")."""
    from tsfuzzy.models.library import get_model

    from .lmi.tracking import saturated_tracking

    opts = {**CERTIFIED_TRACKING, **kw}
    tube = float(opts.pop("tube"))
    mis = float(opts.pop("mismatch"))
    return saturated_tracking(get_model("two_link_plant_25rule", m2=m2), A_R_354, u_max=list(U_MAX_TWO_LINK),
                              reference=reference_354, xr0=list(X_R0_351),
                              x0=list(X_R0_351) if x0 is None else list(x0), t_final=30.0,
                              mismatch=[mis, mis], tube=[tube, np.inf, tube, np.inf], objective=objective, **opts)
