"""The chain of attempts: the attempts of a plan in order until one gives a verified optimal point
(for a feasibility problem, no objective: any verified point), an infeasibility claim whose
certificate passes the numpy check, or an unbounded problem (see the ``core.py`` docstring,
"Solving").  After a back end's failure that marks a weak infeasibility certificate
(``extra["weak_certificate"]``, the IPM's), that back end's later attempts are skipped.  Returns an
``Outcome``; records every attempt in the ``Trace``."""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from .attempts import run_attempt
from .backends import get_backend
from .outcome import Outcome, Point, Trace
from .phase1 import certify_claim, keep_best, phase1
from .plan import Attempt
from .verify import VerificationReport, _violation

__all__ = ["run_chain"]


def run_chain(prob, plan: list[Attempt], blocks, c, lazy, verify: bool, solver_opts: dict, tr: Trace,
              extra_ok=None, start=()) -> Outcome:
    """Run the attempts of ``plan`` until one gives a verified optimal point (the active set over
    ``lazy`` on the first attempt and those marked ``active_set``; ``extra_ok(x)``: a further test of a
    point, e.g. a level)."""
    out = Outcome()
    weak = set()       # back ends whose dual indicated infeasibility without a certificate that would pass
    for n_try, a in enumerate(plan):
        if a.backend in weak:
            tr.add(a.label, "skipped (its back end's dual indicated infeasibility: the next solver's claim)", 0.0)
            continue
        backend = get_backend(a.backend)
        opts = {**backend.defaults(), **a.options, **solver_opts}
        t1 = time.perf_counter()
        res, note = run_attempt(a.backend, opts, blocks, c, lazy if n_try == 0 or a.active_set else None, start,
                                tol=prob.tol, scale=prob.scale)
        dt = time.perf_counter() - t1
        tr.last_active = res.extra.get("active", ())
        tr.solve_time += res.solve_time if res.solve_time else dt
        tr.setup += float(res.extra.get("setup", 0.0))
        tr.iters += int(res.iterations or 0)
        label = a.label + (f" ({note})" if note else "")
        if res.status == "infeasible":
            # a solver's claim: accepted only with a certificate that passes the numpy check
            t2 = time.perf_counter()
            cert = certify_claim(prob, blocks, res.duals)
            dt += time.perf_counter() - t2
            if cert.passed:
                tr.add(label, f"infeasible, {cert.summary()}", dt)
                res.extra["certificate"] = cert
                out.infeasible = res
                return out
            tr.add(label, f"infeasible claimed, {cert.summary()}", dt)
            keep_best(out, cert)
            # the claim's own dual is no certificate: phase 1 on the same route, whose dual is
            # the strongest one (or whose point says the problem is feasible: go on)
            if verify and backend.reruns_phase1:
                phase1(prob, [a], blocks, solver_opts, tr, out)
                if out.infeasible is not None:
                    return out
            continue
        if res.status == "unbounded":
            tr.add(label, "unbounded", dt)
            out.unbounded = res
            return out
        if res.x is None:
            tr.add(label, f"failed: {res.raw_status}", dt)
            if res.extra.get("weak_certificate"):
                weak.add(a.backend)
            continue
        if out.estimate is None:
            out.estimate = float(c @ res.x)
        values = prob._set_values(res.x)
        report = prob.verify() if verify else VerificationReport(())
        ok = (not verify or report.passed) and (extra_ok is None or extra_ok(res.x))
        if ok:
            if res.status == "optimal" or (verify and not np.any(c)):
                # with no objective (a feasibility problem) every verified point is a solution: a stalled
                # solve's verified iterate ends the chain as an optimum would
                tr.add(label, ("optimal, verified" if verify else "optimal") if res.status == "optimal" else
                       f"{res.raw_status or res.status}, verified (a feasibility problem: solved)", dt)
                out.final = Point("optimal", values, report, res.x, label)
                return out
            tr.add(label, f"{res.raw_status}, verified", dt)
            obj = float(c @ res.x)
            if out.fallback is None or obj < out.fallback_objective:
                out.fallback, out.fallback_objective = Point(res.raw_status, values, report, res.x, label), obj
            continue
        tr.add(label, f"{res.raw_status or res.status}, NOT verified", dt)
        if out.unverified is None or _violation(report) < _violation(out.unverified.report):
            out.unverified = Point(res.raw_status or res.status, values, report, res.x, label)
    if out.fallback is not None:
        prob._set_values_from(out.fallback.values)
        out.final = replace(out.fallback, status="inaccurate")
    return out
