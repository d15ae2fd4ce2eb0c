"""Phase 1 (an infeasibility certificate or a feasible point when no attempt verified) and the
numpy check of every infeasibility claim (``certify_claim``, ``certificate.py``); see
``LMIProblem.solve``.  Functions of a problem, its blocks and the solve's ``Trace``/``Outcome``."""
from __future__ import annotations

import time

import numpy as np

from .attempts import call_backend
from .backends import get_backend
from .certificate import Certificate, better_certificate, certify
from .conic import Block, ConicResult, single_thread
from .outcome import Outcome, Trace
from .plan import Attempt

__all__ = ["certify_claim", "keep_best", "passes", "phase1"]


def certify_claim(prob, blocks, duals) -> Certificate:
    """Check dual matrices as an infeasibility certificate of ``blocks`` (``certificate.certify``)."""
    with single_thread():
        return certify(blocks, duals, prob._thresholds(blocks), prob._nvar)


def passes(prob, x) -> bool:
    """Whether the point x passes the numpy check (``verify``)."""
    if not np.all(np.isfinite(x)):
        return False
    prob._set_values(x)
    return prob.verify().passed


def keep_best(out: Outcome, cert: Certificate):
    """Remember the best certificate that did not pass (reported with the failure)."""
    old = out.certificate
    out.certificate = cert if old is None else better_certificate(old, cert)


def phase1(prob, plan: list[Attempt], blocks, solver_opts: dict, tr: Trace, out: Outcome):
    """Phase 1 on the attempts of ``plan``: min t s.t. F_b(x) <= (t - delta_b) I, t >= -1.  Its
    dual is the best normalized Farkas certificate (value t*), so every route's dual (even
    from a stalled solve: singular problems have no primal minimizer) is checked with
    ``certify_claim``; a pass sets ``out.infeasible``.  Returns the first optimal result with
    t* <= delta/2 (a candidate feasible point), else None.  Routes already tried (by the chain,
    after a solver's claim) are skipped."""
    n = prob._nvar
    pb = [None if b is None else Block(np.append(b.idx, n), np.concatenate([b.F, -np.eye(b.size)[None]]),
                                       b.F0, b.delta) for b in blocks]
    pb.append(Block(np.array([n]), -np.ones((1, 1, 1)), -np.ones((1, 1)), 0.0))
    cp1 = np.zeros(n + 1)
    cp1[n] = 1.0
    delta_min = min([b.delta for b in blocks if b is not None and b.delta > 0] or [prob.margin * prob.scale])
    done = tr.phase1_done
    for a in plan:
        route = a.label
        if route in done:
            if done[route] is not None:
                return done[route]
            continue
        opts = {**get_backend(a.backend).defaults(), **a.options, **solver_opts}
        equil = opts.pop("equilibrate", False)
        # CVXOPT stalled by a singular Schur complement: its iterate's dual is checked first, and only
        # if it does not certify is the run repeated regularized (near the boundary the stalled dual
        # is the better certificate: example (4.30) at gamma^2 0.08 certifies at iteration 82, the
        # regularized rerun's dual, after 100 iterations, misses the backward-error test)
        modes = ["return", "regularize"] if a.backend == "CVXOPT" else [None]
        for mode in modes:
            t1 = time.perf_counter()
            res = call_backend(a.backend, opts if mode is None else {**opts, "on_singular": mode}, pb, cp1, equil,
                               tol=prob.tol, scale=prob.scale)
            dt = time.perf_counter() - t1
            tr.solve_time += res.solve_time or dt
            tr.iters += int(res.iterations or 0)
            tval = None if res.x is None else float(res.x[n])
            label = f"phase 1 via {route}" + (" (singular KKT iterate)" if res.extra.get("singular_stop") else "")
            status = f"{res.status}" + ("" if tval is None else f", t* = {tval:.3g}")
            if tval is not None and tval <= 0.5 * delta_min and (res.status == "optimal" or passes(prob, res.x[:n])):
                # a feasible point: optimal, or any iterate (a stalled solve too) that passes the check
                tr.add(label, status, dt)
                done[route] = res
                return res
            done[route] = None
            if res.duals is not None:
                t2 = time.perf_counter()
                cert = certify_claim(prob, blocks, res.duals[:len(blocks)])
                status += f"; {cert.summary()}"
                if cert.passed:
                    tr.add(label, status, time.perf_counter() - t1)
                    out.infeasible = ConicResult("infeasible", None, duals=list(cert.duals),
                                                 raw_status=f"phase 1 via {route}, t* = "
                                                 + ("n/a" if tval is None else f"{tval:.3g}"),
                                                 extra={"certificate": cert})
                    return None
                keep_best(out, cert)
                dt += time.perf_counter() - t2
            tr.add(label, status, dt)
            if not res.extra.get("singular_stop"):
                break
    return None
