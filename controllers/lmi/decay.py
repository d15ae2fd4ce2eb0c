"""The maximum decay rate with an input constraint (Tanaka & Wang 2001): the largest alpha with
He(A_i Y + B_i X_j) + 2 alpha Y < 0 (relaxed), so ||x(t)|| <= c e^(-alpha t) ||x(0)||, together with
the input constraint Y >= phi^2 I, [[Y, X_i^T], [X_i, mu^2 I]] >= 0 (||u(t)|| <= mu for every
||x(0)|| <= phi; without it the rate is unbounded for controllable local models).  A
generalized-eigenvalue problem solved by bisection on one compiled problem (alpha an engine
``Parameter``); the common conditions are those of ``stability._stab_problem``.
"""
from __future__ import annotations

from tsfuzzy.models.ts_model import TSModel

from .blocks import epsilon_names, model_terms
from .core import InfeasibleDesign, Parameter, SolverFailure
from .result import DesignResult, finish
from .search import NotCertifiedAtStart, Unbounded, bisect_max, probe_solution
from .stability import _stab_problem

__all__ = ["max_decay_rate"]


def _bisect(build, lo: float, hi: float, rel_tol: float, solver: str, max_hi: float):
    """Largest alpha in [lo, hi] for which build()'s problem, with its parameter set to alpha, is
    certified; grows hi while certified.  The problem is built once (``build`` returns it and its
    ``Parameter``) and re-solved per probe; a probe that fails numerically counts as "not
    certified" and the search goes on (``search.bisect_max``).  Returns ((alpha, solution),
    lowest probed level not certified, problem, parameter, search result)."""
    prob, par = build()

    def probe(a):
        par.value = a
        return probe_solution(lambda: prob.solve(solver))

    try:
        res = bisect_max(probe, lo, hi, rel_tol=rel_tol, max_hi=max_hi)
    except NotCertifiedAtStart as exc:
        last = exc.probes[-1][1] if exc.probes else "not certified"
        if not str(last).startswith("InfeasibleDesign"):      # a numerical failure proves nothing
            raise SolverFailure(prob.theorem, "not_certified", f"lower bracket alpha = {lo}: {last}") from None
        raise InfeasibleDesign(prob.theorem, last,
                               [(f"conditions at the lower bracket alpha = {lo}", 1.0)]) from None
    except Unbounded as exc:
        raise SolverFailure(prob.theorem, "unbounded", f"decay rate certified beyond {exc.level:.3g}; "
                            "add an input constraint (mu, phi)") from None
    return (res.value, res.solution), res.bracket[1], prob, par, res


def max_decay_rate(model: TSModel, mu: float | None, phi: float | None, *, robust: bool | None = None,
                   relaxation: str = "tanaka_wang", rel_tol: float = 1e-3, gain_limits=None, solver: str = "auto",
                   max_rate: float = 1e6, margin: float = 1e-6) -> DesignResult:
    """Maximum decay rate alpha with ``||u|| <= mu`` for ``||x(0)|| <= phi`` (bisection on alpha).

    The generalized-eigenvalue problem of Tanaka & Wang (2001): the largest alpha with::

        He(A_i Y + B_i X_j) + 2 alpha Y < 0   (relaxed),   Y >= phi^2 I,   [[Y, X_j'], [X_j, mu^2 I]] >= 0,

    so V' <= -2 alpha V and ``||u(t)|| <= mu`` for every ``||x(0)|| <= phi`` (the input constraint keeps
    the rate finite).  Solved by bisection on alpha over one compiled problem.  Norm-bounded
    uncertainty is used (the rows of Thm 4.1, eq. 4.5) unless ``robust=False``; affine terms and
    descriptor matrices are refused.

    Parameters
    ----------
    model : TSModel
        The T-S model (n states, m inputs, r rules); optional norm-bounded uncertainty.
    mu : float
        The input bound ``||u(t)|| <= mu`` (input units), > 0; required.
    phi : float
        The radius of the initial states ``||x(0)|| <= phi`` (state units), > 0; required.
    robust : bool, optional
        None (default): add the rows of Thm 4.1 when the model has norm-bounded uncertainty;
        False: the nominal model.
    relaxation : str, optional
        Double-sum relaxation (default "tanaka_wang").
    rel_tol : float, optional
        Relative width of the final bisection bracket (default 1e-3).
    gain_limits : tuple of float, optional
        (a1, a2) of Remark 4.1.
    solver : {"auto", "IPM", "CVXOPT", "CLARABEL", "SCS"}, optional
        The SDP route.
    max_rate : float, optional
        The bracket grows (doubling from 1) up to this rate; beyond it the rate counts as
        unbounded (SolverFailure).  Default 1e6.
    margin : float, optional
        Relative strictness margin of the strict LMIs.

    Returns
    -------
    DesignResult
        ``method="decay"``, law ``"regulation"``, ``gains["K"]`` (r, m, n) at the certified rate;
        ``lyapunov["P"]`` (n, n) (``lyapunov["eps"]`` when robust); ``bound`` of kind
        ``"decay_rate"``: ``value`` = the largest certified alpha, ``infeasible_above`` (the
        lowest probed rate not certified), ``mu`` and ``phi``.

    Raises
    ------
    InfeasibleDesign
        Not even alpha = 0 is certified (with the infeasibility certificate of that probe).
    SolverFailure
        The lower bracket failed numerically, or the rate is certified beyond ``max_rate``.
    ValueError
        ``mu`` or ``phi`` missing or not positive, an affine or descriptor model.

    Examples
    --------
    >>> import numpy as np
    >>> from tsfuzzy import get_model, max_decay_rate
    >>> d = max_decay_rate(get_model("pendulum_2rule"), 10.0, 1.0, robust=False, rel_tol=0.01)
    >>> d.verified, d.bound["kind"], bool(0 < d.bound["value"] < d.bound["infeasible_above"])
    (True, 'decay_rate', True)
    >>> bool(np.linalg.norm(d.gains["K"], 2, axis=(1, 2)).max() <= 10.0 / 1.0)   # ||K_j|| <= mu / phi
    True
    """
    if mu is None or phi is None:
        raise ValueError("the maximum decay rate needs an input constraint: give mu (input bound) "
                         "and phi (initial-state radius)")
    if not (mu > 0 and phi > 0):
        raise ValueError(f"mu and phi must be positive, got mu={mu!r}, phi={phi!r}")
    theorem = "Maximum decay rate with input constraint (Tanaka-Wang, GEVP by bisection)"
    robust = model_terms(model, theorem, robust=robust)
    if robust:
        theorem += ", robust rows of Thm 4.1 (eq. 4.5)"

    def build():
        a = Parameter("alpha")
        prob, Y, X = _stab_problem(model, relaxation, theorem, alpha=a, input_bound=(mu, phi),
                                   gain_limits=gain_limits, margin=margin, robust=robust)
        return prob, a

    (alpha, sol), hi, prob, _, search = _bisect(build, 0.0, 1.0, rel_tol, solver, max_rate)
    return finish(sol, model, theorem=theorem, method="decay",
                  bound={"kind": "decay_rate", "value": float(alpha), "infeasible_above": float(hi),
                         "mu": float(mu), "phi": float(phi)},
                  params={"relaxation": relaxation, "mu": mu, "phi": phi, "rel_tol": rel_tol, "robust": robust,
                          "gain_limits": gain_limits},
                  eps=epsilon_names(model, False) if robust else None)


# ------------------------------------------------------------------ design record (lmi.registry)
from .registry import COMMON, Theorem, register  # noqa: E402  (the record after the function it names)

register(Theorem(
    method="decay", function=max_decay_rate, bound="decay_rate", law="regulation",
    cite="Tanaka & Wang 2001 (decay rate, input constraint)",
    summary="maximum decay rate with ||u|| <= --mu for ||x(0)|| <= --phi",
    flags=("mu", "phi", *COMMON),
    call=lambda inp: max_decay_rate(inp.model, inp.get("mu"), inp.get("phi"), **inp.common())))
