"""The physics integrator's step rule: fastest closed-loop mode and the integration step it needs.

High-gain designs have very fast closed-loop modes: the fixed-LF gains of thesis Table 4.2 give
the pendulum (4.81) a real mode near -4.8e3 1/s, so an explicit 1 ms step (h |lambda| = 4.8)
diverges while 0.2 ms (0.95) tracks.  ``fastest_mode`` computes max |lambda| over the local
closed loops of a design; ``required_step`` turns it into a step by the rule

    h * |lambda|_max <= STEP_BOUNDS[integrator]

with the bounds set at three quarters of the integrator's stability limit on the negative real axis
(explicit / semi-implicit Euler: limit 2, bound 1.5; classical RK4: limit 2.785, bound 2.0).
``check_integrator_step`` raises a ValueError naming the step needed (or returns the report when
the step resolves the mode); ``step_requirement`` is what a design source hands the testbed
(``envs.physics_step.resolve_step`` picks a step h0 / k that meets it, or refuses a coarser step the
user forced).

Scope: this is a rule for the *integration step of the simulated plant* (a numerical method
resolving a continuous-time loop), not for the *control period*.  A controller that samples the
state and holds its input for h seconds (a zero-order hold, e.g. gymnasium's MuJoCo v5 envs hold
each action for 50 ms) is a sampled-data loop, which can be unstable at a period this rule calls
resolved: that is checked by :mod:`controllers.sampled` (``zoh_check``, the exact discretization
of every frozen loop, and ``sampled_data_certificate``, the Lyapunov-Krasovskii certificate).
"""
from __future__ import annotations

import numpy as np

__all__ = ["STEP_BOUNDS", "STABILITY_LIMITS", "fastest_mode", "required_step", "check_integrator_step",
           "step_requirement", "design_step_requirement"]

#: Real-axis stability limit of h |lambda| for each integrator.
STABILITY_LIMITS = {"euler": 2.0, "semi_implicit_euler": 2.0, "rk4": 2.785}
#: The documented rule: h |lambda|_max must stay below these (3/4 of the stability limit, rounded).
STEP_BOUNDS = {"euler": 1.5, "semi_implicit_euler": 1.5, "rk4": 2.0}


def _closed_loops(A, B, K, Ar=None, law="regulation"):
    """All local closed loops A_i + B_i K_j (i, j over rules) of the state (or error) dynamics."""
    A, B, K = np.asarray(A, float), np.asarray(B, float), np.asarray(K, float)
    return A[:, None] + np.einsum("inm,jmk->ijnk", B, K)


def fastest_mode(model, gains: dict, law: str = "regulation") -> dict:
    """max |lambda| over the closed loops A_i + B_i K_j (all rule pairs; nominal matrices).

    ``gains``: {"K": (r, m, n)} for regulation, {"K1", "K2"} for tracking (the error feedback K1
    sets the fast modes; x_r is driven by the stable reference model).  Parametric models are
    also evaluated at the vertices of their parameter box.
    """
    K = gains["K"] if law == "regulation" or "K1" not in gains else gains["K1"]
    mats = [(model.A, model.B)]
    par = getattr(model, "parametric", None)
    if par is not None:
        import itertools
        for v in itertools.product(*par.theta_box.tolist()):
            mats.append(par.at(model.A, model.B, v))
    best, where = 0.0, None
    for k, (A, B) in enumerate(mats):
        cl = _closed_loops(A, B, K)
        ev = np.linalg.eigvals(cl.reshape(-1, cl.shape[-2], cl.shape[-1]))
        mag = np.abs(ev)
        idx = np.unravel_index(np.argmax(mag), mag.shape)
        if mag[idx] > best:
            best = float(mag[idx])
            r = K.shape[0]
            where = {"rules": (int(idx[0] // r) + 1, int(idx[0] % r) + 1), "eigenvalue": complex(ev[idx]),
                     "theta_vertex": k}
    return {"lambda_max": best, **(where or {})}


def required_step(lambda_max: float, integrator: str = "semi_implicit_euler") -> float:
    """Largest step h with h * lambda_max <= STEP_BOUNDS[integrator]."""
    if integrator not in STEP_BOUNDS:
        raise ValueError(f"unknown integrator {integrator!r}; choose one of {sorted(STEP_BOUNDS)}")
    lam = float(lambda_max)
    if not lam >= 0:
        raise ValueError(f"lambda_max must be non-negative, got {lambda_max!r}")
    return float("inf") if lam == 0 else STEP_BOUNDS[integrator] / lam


def check_integrator_step(model, gains: dict, step: float, *, law: str = "regulation",
                          integrator: str = "semi_implicit_euler", raise_error: bool = True) -> dict:
    """Compare a physics integration step with the design's fastest mode; ValueError naming the step
    needed.  The report's ``resolved`` is about the integrator only: it says nothing about holding
    the input over a control period of that length (a zero-order hold), which
    ``controllers.sampled.zoh_check`` / ``sampled_data_certificate`` check; the report says so in
    ``"covers"``."""
    fm = fastest_mode(model, gains, law)
    need = required_step(fm["lambda_max"], integrator)
    rep = {"step": float(step), "required_step": need, "lambda_max": fm["lambda_max"],
           "h_lambda": float(step) * fm["lambda_max"], "bound": STEP_BOUNDS[integrator],
           "integrator": integrator, "resolved": float(step) <= need, "fastest": fm,
           "covers": "the physics integrator's step only, not the control period (zero-order hold): "
                     "see controllers.sampled"}
    if raise_error and not rep["resolved"]:
        raise ValueError(f"physics step {step:g} s does not resolve the design's fastest closed-loop mode "
                         f"|lambda| = {fm['lambda_max']:.4g} 1/s (rules {fm.get('rules')}): "
                         f"h |lambda| = {rep['h_lambda']:.3g} > {rep['bound']} for {integrator}; "
                         f"use a step of at most {need:.3g} s (the integrator's step rule; the control period, a "
                         "zero-order hold, is checked by controllers.sampled)")
    return rep


def step_requirement(model, gains: dict, law: str = "regulation",
                     integrator: str = "semi_implicit_euler") -> dict | None:
    """What the testbed needs to pick a physics step: ``{"max_step": required_step(...),
    "lambda_max", "bound", "integrator", "rules", "eigenvalue" [re, im]}``; None when the gains are not
    state feedback of the model's size (nothing to resolve)."""
    try:
        fm = fastest_mode(model, gains, law)
    except (KeyError, ValueError, TypeError):
        return None
    return {"max_step": required_step(fm["lambda_max"], integrator), "lambda_max": fm["lambda_max"],
            "bound": STEP_BOUNDS[integrator], "integrator": integrator, "rules": fm.get("rules"),
            "eigenvalue": None if fm.get("eigenvalue") is None else [float(fm["eigenvalue"].real),
                                                                     float(fm["eigenvalue"].imag)]}


def design_step_requirement(design, integrator: str = "semi_implicit_euler") -> dict | None:
    """:func:`step_requirement` of a :class:`~controllers.lmi.result.DesignResult`: descriptor
    designs (Ch. 5, ``extras["descriptor_model"]`` and ``extras["K1_ik"]``) by the descriptor closed
    loops E_k^-1 (A_i + B_i K1_jk) (``controllers.lmi.descriptor.descriptor_fastest_mode``), every
    other design by :func:`fastest_mode` of its model and gains.  The testbed's step choice and the
    certificate's step hypothesis both use this one function."""
    ex = getattr(design, "extras", None) or {}
    if "descriptor_model" in ex and "K1_ik" in ex:
        from tsfuzzy.models.descriptor import DescriptorModel

        from .lmi.descriptor import descriptor_fastest_mode

        try:
            fm = descriptor_fastest_mode(DescriptorModel.from_dict(ex["descriptor_model"]), ex["K1_ik"])
        except (KeyError, ValueError, TypeError, np.linalg.LinAlgError):
            return None
        return {"max_step": required_step(fm["lambda_max"], integrator), "lambda_max": fm["lambda_max"],
                "bound": STEP_BOUNDS[integrator], "integrator": integrator, "descriptor": True,
                "rules": [fm.get("i"), fm.get("k"), fm.get("j")]}
    return step_requirement(design.model, design.gains, design.law, integrator)
