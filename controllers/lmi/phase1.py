"""The fallback when no attempt gives a verified point: a phase-1 problem (infeasibility
certificate or a feasible point), then bisection on the objective level (see ``LMIProblem.solve``);
and ``_certify``, the numpy check of every infeasibility claim (``certificate.py``)."""
from __future__ import annotations

import time

import numpy as np

from .attempts import _defaults
from .backends import Block, ConicResult, single_thread
from .certificate import Certificate, better_certificate, certify


class _Phase1Mixin:
    """``LMIProblem``'s fallback (uses ``_call``, ``_chain``, ``verify``, ``_set_values``)."""

    def _thresholds(self, blocks) -> list[float]:
        """theta_b of the numpy check per block (``verify``): -delta/2 (strict), tol * scale
        (non-strict: the largest tolerance the check grants); for a block beyond the problem's
        LMIs (the level c'x - L <= 0 of a bisection or centring) the 1e-9 max(1, |L|) its probe allows."""
        th = [-0.5 * L.delta if L.strict else self.tol * self.scale for L in self._lmis]
        for b in blocks[len(th):]:
            th.append(0.0 if b is None else 1e-9 * max(1.0, float(np.abs(b.F0).max(initial=0.0))))
        return th[:len(blocks)]

    def _certify(self, blocks, duals) -> Certificate:
        """Check dual matrices as an infeasibility certificate of ``blocks`` (``certificate.certify``)."""
        with single_thread():
            return certify(blocks, duals, self._thresholds(blocks), self._nvar)

    def _passes(self, x) -> bool:
        """Whether the point x passes the numpy check (``verify``)."""
        if not np.all(np.isfinite(x)):
            return False
        self._set_values(x)
        return self.verify().passed

    @staticmethod
    def _keep_best(out, cert: Certificate):
        """Remember the best certificate that did not pass (reported with the failure)."""
        old = out.get("certificate")
        out["certificate"] = cert if old is None else better_certificate(old, cert)

    def _phase1(self, plan, blocks, solver_opts, st, out):
        """Phase 1 on the routes of ``plan``: min t s.t. F_b(x) <= (t - delta_b) I, t >= -1.  Its
        dual is the best normalized Farkas certificate (value t*), so every route's dual (even
        from a stalled solve: singular problems have no primal minimizer) is checked with
        ``_certify``; a pass sets ``out["infeasible"]``.  Returns the first optimal result with
        t* <= delta/2 (a candidate feasible point), else None.  Routes already tried (by the chain,
        after a solver's claim) are skipped."""
        n = self._nvar
        pb = [None if b is None else Block(np.append(b.idx, n), np.concatenate([b.F, -np.eye(b.size)[None]]),
                                           b.F0, b.delta) for b in blocks]
        pb.append(Block(np.array([n]), -np.ones((1, 1, 1)), -np.ones((1, 1)), 0.0))
        cp1 = np.zeros(n + 1)
        cp1[n] = 1.0
        delta_min = min([b.delta for b in blocks if b is not None and b.delta > 0] or [self.margin * self.scale])
        done = st.setdefault("phase1_done", {})
        for route, backend, opts in plan:
            if route in done:
                if done[route] is not None:
                    return done[route]
                continue
            opts = {**_defaults(backend), **opts, **solver_opts}
            equil = opts.pop("equilibrate", False)
            t1 = time.perf_counter()
            res = self._call(backend, opts, pb, cp1, equil)
            dt = time.perf_counter() - t1
            st["solve_time"] += res.solve_time or dt
            st["iters"] += int(res.iterations or 0)
            tval = None if res.x is None else float(res.x[n])
            status = f"{res.status}" + ("" if tval is None else f", t* = {tval:.3g}")
            if tval is not None and tval <= 0.5 * delta_min and (res.status == "optimal" or self._passes(res.x[:n])):
                # a feasible point: optimal, or any iterate (a stalled solve too) that passes the check
                st["attempts"].append((f"phase 1 via {route}", status, round(dt, 4)))
                done[route] = res
                return res
            done[route] = None
            if res.duals is not None:
                t2 = time.perf_counter()
                cert = self._certify(blocks, res.duals[:len(blocks)])
                status += f"; {cert.summary()}"
                if cert.passed:
                    st["attempts"].append((f"phase 1 via {route}", status, round(time.perf_counter() - t1, 4)))
                    out["infeasible"] = ConicResult("infeasible", None, duals=list(cert.duals),
                                                    raw_status=f"phase 1 via {route}, t* = "
                                                    + ("n/a" if tval is None else f"{tval:.3g}"),
                                                    extra={"certificate": cert})
                    return None
                self._keep_best(out, cert)
                dt += time.perf_counter() - t2
            st["attempts"].append((f"phase 1 via {route}", status, round(dt, 4)))
        return None

    def _fallback(self, plan, blocks, c, c0, solver_opts, st, out):
        """Phase 1 (``_phase1``: infeasibility certificate or a feasible point), then bisection on
        the objective level (see ``solve``)."""
        n = self._nvar
        p1 = self._phase1(plan, blocks, solver_opts, st, out)
        if p1 is None:
            return
        x1 = p1.x[:n]
        values = self._set_values(x1)
        report = self.verify()
        if not report.passed:
            return
        best = ("feasible (phase 1)", values, report, x1, "phase 1")
        if not np.any(c):
            out["final"] = best
            return
        # ---- bisection on the objective level over feasibility problems
        from .search import bisect_min

        cnz = np.flatnonzero(c)
        zero = np.zeros(n)
        known_level = float(c @ x1)
        est = out["estimate"] if out["estimate"] is not None else known_level
        lo = min(est, known_level) - 1e-3 * max(abs(known_level), 1e-12)
        fplan = [p for p in plan if "equilibrated" not in p[0]] or plan

        def probe(level):
            lb = Block(cnz, c[cnz][:, None, None], np.array([[-level]]), 0.0)      # c'x - level <= 0
            sub = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": 0.0}
            o = self._chain(fplan, blocks + [lb], zero, None, True, solver_opts, sub,
                            extra_ok=lambda x: float(c @ x) <= level + 1e-9 * max(1.0, abs(level)))
            st["solve_time"] += sub["solve_time"]
            st["iters"] += sub["iters"]
            if o["final"] is not None:
                return True, o["final"], f"level {level:.6g}: verified"
            what = "infeasible" if o["infeasible"] is not None else "not certified"
            return False, None, f"level {level:.6g}: {what}"

        t1 = time.perf_counter()
        res = bisect_min(probe, lo, known_level, rel_tol=1e-3, known=(known_level, ("known",) + tuple(best[1:])))
        f = res.solution
        st["attempts"].append((f"bisection on the objective level, {len(res.probes)} probes",
                               f"best verified level {res.value:.6g}, not certified at {res.bracket[1]:.6g}",
                               round(time.perf_counter() - t1, 4)))
        self._set_values_from(f[1])
        out["final"] = ("bisection",) + tuple(f[1:4]) + ("level bisection",)
        out["level_bracket"] = res.bracket
