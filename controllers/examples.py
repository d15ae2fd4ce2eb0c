"""Ready-made designs of the seeds, for the quickstart, the benchmarks and the tests.

Each function solves the LMI design of one published example with the seed's data; the numbers
are the thesis's (no env is imported: the reference model is restated here, and a test checks
it against ``envs.presets.REFERENCES``).
"""
from __future__ import annotations

import numpy as np

__all__ = ["A_R_354", "reference_354", "design_manipulator_gc"]

#: thesis eq. (3.54): the reference model x_r' = A_r x_r + r of Sec. 3.5.1
A_R_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], dtype=float)
#: x_r(0) of Sec. 3.5.1
X_R0_351 = (-0.5, 0.0, 0.5, 0.0)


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
    from models.library import get_model

    from .lmi import guaranteed_cost_tracking, reference_energy
    from .lmi.cost import CENTER

    energy = reference_energy(reference_354, tf)
    if u_max is not None:
        kw["u_max"] = u_max
    kw.setdefault("center", CENTER)   # a central point within 1e-5 of min J0: its gains survive MuJoCo's limits
    return guaranteed_cost_tracking(get_model("two_link_9rule"), 25e3 * np.eye(4), np.diag([0.5, 0.5]),
                                    A_R_354, list(x0), list(X_R0_351), energy, relaxation=relaxation, **kw)
