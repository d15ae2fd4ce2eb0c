"""Algorithm 5.1 (thesis Sec. 5.6): the iterative LMI procedure for Theorems 5.7/5.8.

Step 2: c = 1 (here c = 0 first: the full box is tried before any shrinking), sigma = 0.05.
Step 3: fixed-LF gains K*_jk by Thm 5.3-5.6 (``descriptor_robust_fixed``) on the parameter box
scaled by (1 - c sigma); infeasible -> Step 5.  Step 4: those gains in Thm 5.7/5.8
(``descriptor_plf_analysis``) on the full box; feasible -> Step 6 (stop).  Step 5: while
1 - c sigma > 0, c += 1 and back to Step 3.  Step 6: no factor passed -> ``ILMIFailed`` with the
history of every iteration (factor, status of both steps, times, gain size).
"""
from __future__ import annotations

import time

import numpy as np

from tsfuzzy.models.descriptor import DescriptorModel

from .parametric import descriptor_plf_analysis
from .uncertain import descriptor_robust_fixed

__all__ = ["descriptor_ilmi"]


def descriptor_ilmi(model: DescriptorModel, Ar, Q, *, Dr=None, dE=None, rho2: float | None = 0.001, sigma: float = 0.05,
                    pairing: str | None = None, common_B: bool | None = None, fixed_rho2: float | None = None,
                    solver: str = "auto", max_iter: int | None = None, n_samples: int = 300) -> dict:
    """Algorithm 5.1: for factor = 1, 1 - sigma, 1 - 2 sigma, ... (> 0): fixed-LF gains at level
    ``fixed_rho2`` (default ``rho2``) on the box scaled by the factor, then the PLF conditions at
    ``rho2`` on the full box with those gains; stops at the first factor that passes.  ``rho2=None``:
    both steps minimize rho^2 (the PLF minimum with the gains of the first factor that passes).

    Returns {"design" (the fixed-LF DescriptorDesign whose gains passed), "analysis" (the PLF
    result), "history"}; raises ``controllers.lmi.parametric.ILMIFailed`` carrying the history
    when no factor passes (or after ``max_iter`` iterations)."""
    from ..core import InfeasibleDesign, NotVerified, SolverFailure
    from ..parametric import ILMIFailed
    if not (isinstance(sigma, (int, float)) and 0 < sigma < 1):
        raise ValueError(f"sigma must be in (0, 1), got {sigma!r}")
    if rho2 is not None and not rho2 > 0:
        raise ValueError(f"rho2 must be positive, got {rho2!r}")
    if max_iter is not None and not (isinstance(max_iter, int) and max_iter >= 1):
        raise ValueError(f"max_iter must be a positive integer, got {max_iter!r}")
    fr2 = rho2 if fixed_rho2 is None else fixed_rho2
    history = []
    c = 0
    theorem = "Algorithm 5.1"
    while 1.0 - c * sigma > 1e-12 and (max_iter is None or c < max_iter):
        f = 1.0 - c * sigma
        h = {"c": c, "factor": round(f, 12), "fixed_status": "", "plf_status": "", "plf_time": 0.0}
        t0 = time.perf_counter()
        try:
            fixed = descriptor_robust_fixed(model, Ar, Q, Dr=Dr, dE=dE, rho2=fr2, pairing=pairing, common_B=common_B,
                                            theta_scale=f, solver=solver, n_samples=n_samples)
            h["fixed_status"] = "feasible"
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            h["fixed_status"] = type(exc).__name__
            h["fixed_time"] = time.perf_counter() - t0
            history.append(h)
            c += 1
            continue
        h["fixed_time"] = time.perf_counter() - t0
        h["K_max"] = float(np.abs(fixed.K1).max())
        step_theorem = "5.8" if fixed.theorem.startswith("Theorem 5.6") else "5.7"
        theorem = f"Algorithm 5.1 ({fixed.theorem.split(' (')[0]} -> Theorem {step_theorem})"
        t1 = time.perf_counter()
        try:
            an = descriptor_plf_analysis(model, fixed.K1, fixed.K2, Ar, Q, Dr=Dr, dE=dE, rho2=rho2,
                                         pairing=fixed.params["pairing"], common_B=fixed.params["common_B"],
                                         solver=solver, n_samples=n_samples)
            h["plf_status"] = "feasible"
            h["sample_check_max_eig"] = an["sample_check"]["max_eig"]
        except (InfeasibleDesign, SolverFailure, NotVerified) as exc:
            an = None
            h["plf_status"] = type(exc).__name__
        h["plf_time"] = time.perf_counter() - t1
        history.append(h)
        if an is not None:
            return {"design": fixed, "analysis": an, "history": history, "theorem": theorem}
        c += 1
    raise ILMIFailed(theorem, history)
