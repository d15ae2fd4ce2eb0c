"""The pipeline of ``LMIProblem.solve``: compile -> route (``plan.py``) -> completions -> the chain of
attempts (``chain.py``) on the ``Backend`` registry (``backends``) -> centring -> phase 1 and the level
bisection -> ``Outcome`` -> ``Solution`` or the errors of ``errors.py`` (``outcome.finish``).  Options
are passed explicitly (``options.SolveOptions``); see the ``core.py`` docstring, "Solving" and
"Outcomes".  ``SolveInfo``, ``Solution``, ``solve_options``, ``SOLVERS`` and ``DEFAULT_SOLVER`` stay
importable from here."""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .attempts import run_attempt
from .backends import get_backend
from .chain import run_chain
from .conic import Block
from .options import SolveOptions, solve_options
from .outcome import Outcome, Point, Solution, SolveInfo, Trace, finish
from .phase1 import phase1
from .plan import DEFAULT_SOLVER, SOLVERS, Attempt, get_route
from .search import bisect_min

__all__ = ["solve", "SolveInfo", "Solution", "solve_options", "SOLVERS", "DEFAULT_SOLVER"]


def solve(prob, solver: str = DEFAULT_SOLVER, *, verify: bool = True, raise_on_fail: bool = True,
          active_set: bool | None = None, fallback: bool = True, center: float | None = None,
          options: SolveOptions = SolveOptions(), **solver_opts) -> Solution:
    """``LMIProblem.solve`` (its docstring describes the arguments) with its overrides ``options``."""
    solver, active_set, center = options.resolve(solver, active_set, center)
    route = get_route(solver)
    t_start = time.perf_counter()
    blocks = prob._blocks()
    c, c0 = prob._objective_vector()
    setup = (t_start - prob._t0 if prob._solves == 0 else 0.0) + (time.perf_counter() - t_start)
    prob._solves += 1
    lazy = np.array([L.lazy for L in prob._lmis], dtype=bool)
    use_active = lazy.any() and (active_set is True or (active_set is None and route.active_set_default))
    plan = list(route.plan)
    tr = Trace(setup=setup)
    if prob._completions and verify and route.completions and active_set is not False:
        done = _try_completions(prob, plan[0], blocks, c, c0, lazy, solver_opts, tr)
        if done is not None:
            return done
    blocks = [None if L.shadow else b for L, b in zip(prob._lmis, blocks)]
    out = run_chain(prob, plan, blocks, c, lazy if use_active else None, verify, solver_opts, tr)
    if center and out.final is not None and out.final.status == "optimal" and np.any(c):
        _center(prob, plan, blocks, c, out, solver_opts, tr, float(center), lazy if use_active else None)
    if not out.decided and fallback and verify and route.fallback:
        _fallback(prob, plan, blocks, c, solver_opts, tr, out)
    return finish(prob, out, tr, c, c0, raise_on_fail)


def _try_completions(prob, first: Attempt, blocks, c, c0, lazy, solver_opts, tr: Trace):
    """The completion short cut (``LMIProblem.add_completion``) on the plan's first attempt: the
    ``Solution`` when verified and optimal by the lower bound, else None (whole problem next)."""
    groups = {g for g, _, _ in prob._completions}
    sub = [b if (L.group is None or L.shadow) and (L.group in groups or L.group is None) else None
           for L, b in zip(prob._lmis, blocks)]
    opts = {**get_backend(first.backend).defaults(), **first.options, **solver_opts}
    opts.pop("equilibrate", False)   # run_attempt equilibrates itself
    t1 = time.perf_counter()
    res, note = run_attempt(first.backend, opts, sub, c, lazy, tol=prob.tol, scale=prob.scale)
    dt = time.perf_counter() - t1
    tr.solve_time += res.solve_time or dt
    tr.iters += int(res.iterations or 0)
    label = f"{first.label} (completion of {', '.join(sorted(groups))}; {note})"
    if res.status != "optimal":
        tr.add(label, f"{res.status}; whole problem next", dt)
        return None
    prob._set_values(res.x)
    for _, complete, names in prob._completions:
        vals = complete()
        for nm in names:
            prob._vars[nm].value = vals[nm]
    report = prob.verify()
    obj = float(c @ res.x)           # the group's variables do not enter the objective
    lb = res.extra.get("lower_bound")
    gap_ok = lb is not None and obj - lb <= 1e-6 * max(1.0, abs(obj))
    if not (report.passed and gap_ok and not np.any(c[_group_var_index(prob)])):
        why = "not verified" if not report.passed else f"objective {obj:.7g} above the lower bound {lb}"
        tr.add(label, f"{why}; whole problem next", dt)
        return None
    tr.add(label, f"optimal, verified (lower bound {lb:.7g})", dt)
    values = {k: np.array(v.value, dtype=float) for k, v in prob._vars.items()}
    return finish(prob, Outcome(final=Point("optimal", values, report, prob._current_x(), first.label)),
                  tr, c, c0, True)


def _group_var_index(prob):
    idx = []
    for _, _, names in prob._completions:
        for nm in names:
            v = prob._vars[nm]
            idx.extend(range(prob._offsets[v], prob._offsets[v] + v.nfree))
    return np.array(idx, dtype=int)


def _level_block(c, level) -> Block:
    """The block c'x - level <= 0."""
    cnz = np.flatnonzero(c)
    return Block(cnz, c[cnz][:, None, None], np.array([[-level]]), 0.0)


def _center(prob, plan, blocks, c, out: Outcome, solver_opts, tr: Trace, rel, lazy=None):
    """Replace the optimal point by a central point of {LMIs, c'x <= J* + rel |J*|}: a
    feasibility solve from the interior-point method's start lands near that set's
    analytic centre, away from the optimal face (larger margins, same bound within rel)."""
    J = float(c @ out.final.x)
    level = J + rel * max(abs(J), 1e-12)
    sub = Trace()
    lz = None if lazy is None else np.append(lazy, False)
    # a feasibility problem: any verified point will do, so the duality gap needs no accuracy
    copts = {**solver_opts, **get_backend(plan[0].backend).feasibility_options}
    o = run_chain(prob, plan[:1], blocks + [_level_block(c, level)], np.zeros(c.size), lz, True, copts, sub,
                  extra_ok=lambda y: float(c @ y) <= level + 1e-9 * max(1.0, abs(level)), start=tr.last_active)
    tr.solve_time += sub.solve_time
    tr.iters += sub.iters
    if o.final is not None:
        tr.attempts.append((f"centring within {rel:g} of the optimum", "verified",
                            sub.attempts[-1][2] if sub.attempts else 0.0))
        out.final = replace(o.final, status="optimal", label=out.final.label)
    else:
        prob._set_values_from(out.final.values)


def _fallback(prob, plan, blocks, c, solver_opts, tr: Trace, out: Outcome):
    """Phase 1 (``phase1.phase1``: infeasibility certificate or a feasible point), then bisection on
    the objective level over feasibility problems (see ``LMIProblem.solve``)."""
    n = prob._nvar
    p1 = phase1(prob, plan, blocks, solver_opts, tr, out)
    if p1 is None:
        return
    x1 = p1.x[:n]
    values = prob._set_values(x1)
    report = prob.verify()
    if not report.passed:
        return
    best = Point("feasible (phase 1)", values, report, x1, "phase 1")
    if not np.any(c):
        out.final = best
        return
    zero = np.zeros(n)
    known_level = float(c @ x1)
    est = out.estimate if out.estimate is not None else known_level
    lo = min(est, known_level)
    lo -= 1e-3 * max(abs(lo), 1e-12)     # just below the solvers' estimate (taken as not certified)
    fplan = [a for a in plan if not a.options.get("equilibrate")] or plan     # the probes: unscaled data

    def probe(level):
        sub = Trace()
        o = run_chain(prob, fplan, blocks + [_level_block(c, level)], zero, None, True, solver_opts, sub,
                      extra_ok=lambda x: float(c @ x) <= level + 1e-9 * max(1.0, abs(level)))
        tr.solve_time += sub.solve_time
        tr.iters += sub.iters
        if o.final is not None:
            return True, o.final, f"level {level:.6g}: verified"
        what = "infeasible" if o.infeasible is not None else "not certified"
        return False, None, f"level {level:.6g}: {what}"

    t1 = time.perf_counter()
    known = (known_level, replace(best, status="known"))
    first = 0
    near = est + 1e-3 * max(abs(est), 1e-12)
    if near < known_level:
        # the solvers' own (unverified) optimum is mostly just short of passing the check: a level just
        # above it, if verified, brackets the minimum at once (else the halving starts at phase 1's level)
        first = 1
        ok, sol, _ = probe(near)
        if ok:
            known = (near, sol)
    res = bisect_min(probe, lo, known[0], rel_tol=1e-3, known=known)
    tr.add(f"bisection on the objective level, {len(res.probes) + first} probes",
           f"best verified level {res.value:.6g}, not certified at {res.bracket[1]:.6g}", time.perf_counter() - t1)
    prob._set_values_from(res.solution.values)
    out.final = replace(res.solution, status="bisection", label="level bisection")
    out.level_bracket = res.bracket
