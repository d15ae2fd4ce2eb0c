"""The fallback chain of ``LMIProblem.solve``: completions, the attempts of a plan until one
verifies, centring, and the outcome (``Solution`` or the errors of ``errors.py``); the
``solve_options`` override (see the ``core.py`` docstring, "Solving" and "Outcomes")."""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .attempts import _PLANS, _defaults, _route_solver
from .backends import Block
from .errors import InfeasibleDesign, NotVerified, SolverFailure
from .verify import VerificationReport, _violation

__all__ = ["SolveInfo", "Solution", "solve_options", "SOLVERS", "DEFAULT_SOLVER"]

DEFAULT_SOLVER = "auto"

#: Solver names accepted by ``LMIProblem.solve`` (case-insensitive).
SOLVERS = ("AUTO", "CVXOPT", "CLARABEL", "SCS", "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC")


_OPTIONS: dict = {"active_set": None, "solver": None, "center": "param"}


class solve_options:
    """Context manager overriding, for every ``LMIProblem.solve`` inside it, the route (``solver``)
    and the active-set switch (``active_set``) -- for benchmarks and cross-checks that call whole
    theorems:  ``with solve_options(solver="CVXOPT", active_set=False): design = theorem(...)``."""

    _KEEP = object()

    def __init__(self, solver: str | None = None, active_set: bool | None = None, center=_KEEP):
        self.new = {"solver": solver, "active_set": active_set}
        self.center = center

    def __enter__(self):
        self.old = dict(_OPTIONS)
        _OPTIONS.update({k: v for k, v in self.new.items() if v is not None})
        if self.center is not solve_options._KEEP:
            _OPTIONS["center"] = self.center
        return self

    def __exit__(self, *exc):
        _OPTIONS.clear()
        _OPTIONS.update(self.old)
        return False


@dataclass(frozen=True)
class SolveInfo:
    solver: str
    status: str
    iterations: int | None
    setup_time: float   # building the LMIs and their coefficient data [s]
    solve_time: float   # the solvers' own time, all attempts [s]
    verify_time: float
    objective: float | None
    attempts: tuple = ()   # ((route, status, seconds), ...) in the order tried

    def to_dict(self) -> dict:
        d = dict(self.__dict__)
        d["attempts"] = [list(a) for a in self.attempts]
        return d

    @classmethod
    def from_dict(cls, d) -> "SolveInfo":
        """Design files written before ``attempts`` existed load with an empty list."""
        d = dict(d)
        d["attempts"] = tuple(tuple(a) for a in d.get("attempts", ()))
        return cls(**d)


@dataclass
class Solution:
    values: dict[str, np.ndarray]
    info: SolveInfo
    report: VerificationReport

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


def _group(weights: list[tuple[str, float]]) -> list[tuple[str, float]]:
    """Sum certificate weights per family ("(3.24) phi_ii < 0 [i=3]" -> "(3.24) phi_ii < 0")."""
    out: dict[str, float] = {}
    for name, w in weights:
        fam = name.rsplit(" [", 1)[0]
        out[fam] = out.get(fam, 0.0) + w
    return sorted(out.items(), key=lambda t: -t[1])


class _SolveMixin:
    """``LMIProblem.solve`` and its chain (uses ``_blocks``, ``_objective_vector``, ``_run``,
    ``_fallback``, ``verify`` and the problem's state)."""

    def solve(self, solver: str = DEFAULT_SOLVER, *, verify: bool = True, raise_on_fail: bool = True,
              active_set: bool | None = None, fallback: bool = True, center: float | None = None,
              **solver_opts) -> Solution:
        """Solve (route of the module docstring), check every LMI in numpy, and return values,
        solver info (with every attempt) and the report.

        ``active_set``: None (default) = on for the CVXOPT routes when lazy LMIs exist.
        ``fallback`` (default True): when no attempt gives a verified point, (1) a phase-1
        problem min t s.t. F_b(x) <= (t - delta_b) I: its dual is checked as an infeasibility
        certificate (``InfeasibleDesign`` only if it passes ``certificate.certify``), a point with
        t* <= delta/2 as a feasible point (``verify``); (2) with an objective, the minimum is then bracketed by bisection on the level
        L of c'x <= L over feasibility problems (status "bisection": verified, within
        ``level_rel_tol`` = 1e-3 of the best level the solvers could certify).
        ``center`` (e.g. 1e-5): after the optimum J*, return instead a central point of
        {LMIs, c'x <= J* + center |J*|} (a feasibility solve: the interior-point method ends
        near that set's analytic centre).  For objectives that are flat in most variables (the
        guaranteed-cost bound barely depends on the gains) the exact optimum sits on a face
        with fragile gains; the central point certifies a bound within ``center`` of J*.
        ``raise_on_fail=False`` returns a Solution whatever the outcome (status "infeasible",
        "unbounded", "solver_error", or "not_verified"), for searches that probe many levels.
        """
        solver = _OPTIONS["solver"] or solver
        if active_set is None:
            active_set = _OPTIONS["active_set"]
        key = solver.upper()
        if key not in SOLVERS:
            names = [s.lower() if s == "AUTO" else s for s in SOLVERS]
            raise ValueError(f"unknown solver {solver!r}; choose one of {names}")
        t_start = time.perf_counter()
        blocks = self._blocks()
        c, c0 = self._objective_vector()
        setup = (t_start - self._t0 if self._solves == 0 else 0.0) + (time.perf_counter() - t_start)
        self._solves += 1
        lazy = np.array([L.lazy for L in self._lmis], dtype=bool)
        use_active = lazy.any() and (active_set is True or (active_set is None and key in ("AUTO", "CVXOPT")))
        plan = _PLANS[key]
        st = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": setup}
        if self._completions and verify and key in ("AUTO", "CVXOPT", "CLARABEL") and active_set is not False:
            done = self._try_completions(plan, blocks, c, c0, lazy, solver_opts, st)
            if done is not None:
                return done
        blocks = [None if L.shadow else b for L, b in zip(self._lmis, blocks)]
        out = self._chain(plan, blocks, c, lazy if use_active else None, verify, solver_opts, st)
        if _OPTIONS["center"] != "param":
            center = _OPTIONS["center"]
        if center and out["final"] is not None and out["final"][0] == "optimal" and np.any(c):
            self._center(plan, blocks, c, out, solver_opts, st, float(center),
                         lazy if use_active else None)
        if out["final"] is None and out["infeasible"] is None and out["unbounded"] is None and fallback \
                and verify and key not in ("SCS", "CVXPY_CLARABEL", "CVXPY_SCS", "CVXOPT_GENERIC"):
            self._fallback(plan, blocks, c, c0, solver_opts, st, out)
        return self._finish(out, st, c, c0, raise_on_fail)

    def _try_completions(self, plan, blocks, c, c0, lazy, solver_opts, st):
        groups = {g for g, _, _ in self._completions}
        sub = [b if (L.group is None or L.shadow) and (L.group in groups or L.group is None) else None
               for L, b in zip(self._lmis, blocks)]
        route, backend, opts = plan[0]
        opts = {**_defaults(backend), **opts, **solver_opts}
        opts.pop("equilibrate", False)   # _run equilibrates itself
        t1 = time.perf_counter()
        res, note = self._run(backend, opts, sub, c, lazy)
        dt = time.perf_counter() - t1
        st["solve_time"] += res.solve_time or dt
        st["iters"] += int(res.iterations or 0)
        label = f"{route} (completion of {', '.join(sorted(groups))}; {note})"
        if res.status != "optimal":
            st["attempts"].append((label, f"{res.status}; whole problem next", round(dt, 4)))
            return None
        self._set_values(res.x)
        for _, complete, names in self._completions:
            vals = complete()
            for nm in names:
                self._vars[nm].value = vals[nm]
        report = self.verify()
        obj = float(c @ res.x)           # the group's variables do not enter the objective
        lb = res.extra.get("lower_bound")
        gap_ok = lb is not None and obj - lb <= 1e-6 * max(1.0, abs(obj))
        if not (report.passed and gap_ok and not np.any(c[self._group_var_index()])):
            why = "not verified" if not report.passed else f"objective {obj:.7g} above the lower bound {lb}"
            st["attempts"].append((label, f"{why}; whole problem next", round(dt, 4)))
            return None
        st["attempts"].append((label, f"optimal, verified (lower bound {lb:.7g})", round(dt, 4)))
        values = {k: np.array(v.value, dtype=float) for k, v in self._vars.items()}
        return self._finish({"final": ("optimal", values, report, self._current_x(), route)}, st, c, c0, True)

    def _group_var_index(self):
        idx = []
        for _, _, names in self._completions:
            for nm in names:
                v = self._vars[nm]
                idx.extend(range(self._offsets[v], self._offsets[v] + v.nfree))
        return np.array(idx, dtype=int)

    def _chain(self, plan, blocks, c, lazy, verify, solver_opts, st, extra_ok=None, start=()):
        """Run the attempts of ``plan`` until one gives a verified optimal point."""
        out = {"final": None, "infeasible": None, "unbounded": None, "unverified": None, "fallback": None,
               "estimate": None, "certificate": None}
        for n_try, (route, backend, opts) in enumerate(plan):
            opts = {**_defaults(backend), **opts, **solver_opts}
            t1 = time.perf_counter()
            res, note = self._run(backend, opts, blocks, c, lazy if n_try == 0 else None, start)
            dt = time.perf_counter() - t1
            st["last_active"] = res.extra.get("active", ())
            st["solve_time"] += res.solve_time if res.solve_time else dt
            st["setup"] += float(res.extra.get("setup", 0.0))
            st["iters"] += int(res.iterations or 0)
            label = route + (f" ({note})" if note else "")
            if res.status == "infeasible":
                # a solver's claim: accepted only with a certificate that passes the numpy check
                t2 = time.perf_counter()
                cert = self._certify(blocks, res.duals)
                dt += time.perf_counter() - t2
                if cert.passed:
                    st["attempts"].append((label, f"infeasible, {cert.summary()}", round(dt, 4)))
                    res.extra["certificate"] = cert
                    out["infeasible"] = res
                    return out
                st["attempts"].append((label, f"infeasible claimed, {cert.summary()}", round(dt, 4)))
                self._keep_best(out, cert)
                # the claim's own dual is no certificate: phase 1 on the same route, whose dual is
                # the strongest one (or whose point says the problem is feasible: go on)
                if verify and backend.partition(":")[0] in ("CVXOPT", "CLARABEL"):
                    self._phase1([(route, backend, plan[n_try][2])], blocks, solver_opts, st, out)
                    if out["infeasible"] is not None:
                        return out
                continue
            if res.status == "unbounded":
                st["attempts"].append((label, "unbounded", round(dt, 4)))
                out["unbounded"] = res
                return out
            if res.x is None:
                st["attempts"].append((label, f"failed: {res.raw_status}", round(dt, 4)))
                continue
            if out["estimate"] is None:
                out["estimate"] = float(c @ res.x)
            values = self._set_values(res.x)
            report = self.verify() if verify else VerificationReport(())
            ok = (not verify or report.passed) and (extra_ok is None or extra_ok(res.x))
            if ok:
                if res.status == "optimal":
                    st["attempts"].append((label, "optimal, verified" if verify else "optimal", round(dt, 4)))
                    out["final"] = ("optimal", values, report, res.x, label)
                    return out
                st["attempts"].append((label, f"{res.raw_status}, verified", round(dt, 4)))
                obj = float(c @ res.x)
                if out["fallback"] is None or obj < out["fallback"][0]:
                    out["fallback"] = (obj, values, report, res.x, label)
                continue
            st["attempts"].append((label, f"{res.raw_status or res.status}, NOT verified", round(dt, 4)))
            if out["unverified"] is None or _violation(report) < _violation(out["unverified"][0]):
                out["unverified"] = (report, values, res.x)
        if out["fallback"] is not None:
            obj, values, report, x, label = out["fallback"]
            self._set_values_from(values)
            out["final"] = ("inaccurate", values, report, x, label)
        return out

    def _center(self, plan, blocks, c, out, solver_opts, st, rel, lazy=None):
        """Replace the optimal point by a central point of {LMIs, c'x <= J* + rel |J*|}: a
        feasibility solve from the interior-point method's start lands near that set's
        analytic centre, away from the optimal face (larger margins, same bound within rel)."""
        x = out["final"][3]
        J = float(c @ x)
        level = J + rel * max(abs(J), 1e-12)
        cnz = np.flatnonzero(c)
        lb = Block(cnz, c[cnz][:, None, None], np.array([[-level]]), 0.0)
        sub = {"attempts": [], "solve_time": 0.0, "iters": 0, "setup": 0.0}
        lz = None if lazy is None else np.append(lazy, False)
        # a feasibility problem: any verified point will do, so the duality gap needs no accuracy
        copts = {**solver_opts, **({"abstol": 1e-3, "reltol": 1e-3} if plan[0][1] == "CVXOPT" else {})}
        o = self._chain(plan[:1], blocks + [lb], np.zeros(c.size), lz, True, copts, sub,
                        extra_ok=lambda y: float(c @ y) <= level + 1e-9 * max(1.0, abs(level)),
                        start=st.get("last_active", ()))
        st["solve_time"] += sub["solve_time"]
        st["iters"] += sub["iters"]
        if o["final"] is not None:
            st["attempts"].append((f"centring within {rel:g} of the optimum", "verified",
                                   sub["attempts"][-1][2] if sub["attempts"] else 0.0))
            out["final"] = ("optimal",) + tuple(o["final"][1:4]) + (out["final"][4],)
        else:
            self._set_values_from(out["final"][1])

    def _finish(self, out, st, c, c0, raise_on_fail) -> Solution:
        attempts = tuple(st["attempts"])
        tried = "; ".join(f"{a[0]}: {a[1]} ({a[2]:.2f} s)" for a in attempts)
        t2 = time.perf_counter()
        if out["final"] is not None:
            status, values, report, x, label = out["final"]
            for k, v in self._vars.items():
                v.value = values[k]
            info = SolveInfo(_route_solver(label), status, st["iters"], st["setup"], st["solve_time"],
                             time.perf_counter() - t2, float(c @ x + c0), attempts)
            return Solution(values, info, report)
        last = attempts[-1][0] if attempts else "none"
        if out["infeasible"] is not None:
            res = out["infeasible"]
            info = SolveInfo(_route_solver(last), "infeasible", st["iters"], st["setup"], st["solve_time"], 0.0,
                             None, attempts)
            cert = res.extra["certificate"]
            weights = [(f"{L.family} [{L.label}]", w) for L, w in zip(self._lmis, cert.weights)]
            total = sum(w for _, w in weights) or 1.0
            weights = sorted(((f, w / total) for f, w in weights if w > 0), key=lambda t: -t[1])
            for v in self._vars.values():
                v.value = None
            if raise_on_fail:
                raise InfeasibleDesign(self.theorem, f"infeasible ({res.raw_status})", _group(weights), cert)
            return Solution({k: None for k in self._vars}, info, VerificationReport(()))
        status = "unbounded" if out["unbounded"] is not None else \
            "not_verified" if out["unverified"] is not None else "solver_error"
        info = SolveInfo(_route_solver(last), status, st["iters"], st["setup"], st["solve_time"], 0.0, None, attempts)
        if status == "not_verified":
            report, values, _ = out["unverified"]
            self._set_values_from(values)
            if raise_on_fail:
                raise NotVerified(self.theorem, report, tried, out.get("certificate"))
            return Solution(values, info, report)
        for v in self._vars.values():
            v.value = None
        if raise_on_fail:
            raise SolverFailure(self.theorem, status, f"tried {tried}", out.get("certificate"))
        return Solution({k: None for k in self._vars}, info, VerificationReport(()))
