"""Thesis Algorithm 2.1 (Sec. 2.4): identification and robust fuzzy control design of an uncertain
nonlinear system, with its Step 6 loop over candidate fuzzy models.

    Step 1   choose the memberships, premise and antecedent variables      (a candidate)
    Step 2   the input-measurement data V and the bounds of (2.29)         (``X``, ``U``, ``f_lo``, ``f_hi``)
    Step 3   the LP (2.17) for every nonlinear row; infeasible -> Step 6   (``models.identify.identify_ts``)
    Step 4-5 the matrices (2.34) and the norm-bounded form (2.35)-(2.40); the robust design; feasible -> Step 7
    Step 6   next candidate ("adjust the membership functions, rules and the premise and antecedent
             variables"), up to the last one
    Step 7   stop with the first candidate whose design is feasible.

``candidates`` are the Step 1 / Step 6 choices in the order to try: dicts with a ``rule_base`` and the
``identify_ts`` keywords that shape the model (``affine``, ``rows``, ``domain``...).  The design is any
callable model -> DesignResult (e.g. ``lambda m: robust_stabilize(m, epsilon="per_rule")``, Theorem 2.1).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

from .lmi import LMIError
from .lmi.result import DesignResult

__all__ = ["Algorithm21Result", "algorithm_2_1"]


@dataclass
class Algorithm21Result:
    """The first feasible candidate (index, model, design) and the record of every attempt
    (candidate index, step reached, outcome)."""
    index: int
    model: object
    design: DesignResult
    history: list = field(default_factory=list)


def algorithm_2_1(X, U, f_lo, f_hi, candidates: Sequence[dict], design: Callable[[object], DesignResult], *,
                  name: str = "algorithm_2_1") -> Algorithm21Result:
    """Run Steps 3-7 over ``candidates`` (module docstring).  Raises ValueError naming every candidate's
    outcome when none gives a feasible design ("the proposed method cannot be applied", Sec. 2.4)."""
    from tsfuzzy.models.identify import identify_ts
    if not candidates:
        raise ValueError("algorithm_2_1 needs at least one candidate fuzzy model")
    history = []
    for k, cand in enumerate(candidates):
        opts = dict(cand)
        if "rule_base" not in opts:
            raise ValueError(f"candidate {k} has no rule_base: {sorted(opts)}")
        rb = opts.pop("rule_base")
        try:
            model = identify_ts(f"{name}_{k}", rb, X, U, f_lo, f_hi, **opts)              # Steps 3-4
        except ValueError as exc:                                                        # Step 3 -> Step 6
            history.append({"candidate": k, "step": 3, "outcome": f"identification: {exc}"})
            continue
        try:
            d = design(model)                                                            # Step 5
        except LMIError as exc:                                                          # -> Step 6
            history.append({"candidate": k, "step": 5, "outcome": f"design: {type(exc).__name__}: {exc}"})
            continue
        history.append({"candidate": k, "step": 7, "outcome": "feasible"})
        return Algorithm21Result(k, model, d, history)
    raise ValueError("Algorithm 2.1: no candidate gives a feasible design; "
                     + "; ".join(f"candidate {h['candidate']} (step {h['step']}): {h['outcome'][:160]}"
                                 for h in history))
