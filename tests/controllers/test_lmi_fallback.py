"""The fallback of ``LMIProblem.solve`` when no attempt verifies (``solve._fallback``): phase 1 gives a
verified point, then the minimum is bracketed by bisection on the objective level.  The first attempt's
own objective J_est (unverified) sets the bracket's lower end (J_est - 1e-3 |J_est|) and the first probe
(J_est + 1e-3 |J_est|): a bracket of 2e-3 relative that the halving closes to 1e-3 in one more probe,
where the halving from phase 1's level took a dozen (seed 002's P step: 16 probes, 45 s, now 3).
The failure is injected: the main attempts (CVXOPT, then equilibrated) return CVXOPT's optimum scaled
by (1 - 1e-4), which violates the LMI (not verified); phase 1 and the probes (zero objective) run the real back end."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from tsfuzzy.controllers.lmi import LMIProblem, chain
from tsfuzzy.controllers.lmi.conic import ConicResult

A = np.array([[-1.0, 2.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
P_OPT = solve_continuous_lyapunov(A.T, -np.eye(3))     # min trace P s.t. A'P + PA + I <= 0
OPTIMUM = float(np.trace(P_OPT))


def _problem():
    prob = LMIProblem("lyapunov")
    P = prob.sym("P", 3)
    prob.lmi("A'P + PA + I <= 0", "lyap", [[A.T @ P + P @ A + np.eye(3)]], sense="<=")
    prob.minimize(P[0, 0] + P[1, 1] + P[2, 2])
    return prob


def test_the_level_bisection_starts_at_the_solvers_estimate(monkeypatch):
    real = chain.run_attempt
    calls = {"main": 0, "probes": 0}

    def attempt(backend, opts, blocks, c, lazy, start=(), *, tol, scale):
        if np.any(c):                      # the minimization itself: an unverified near-optimum
            calls["main"] += 1
            res, _ = real(backend, opts, blocks, c, lazy, start, tol=tol, scale=scale)
            x = (1 - 1e-4) * res.x            # P scaled: A'P + PA + I has eigenvalue +1e-4 > 0
            return ConicResult("optimal", x, raw_status="injected, slightly infeasible"), ""
        calls["probes"] += 1
        return real(backend, opts, blocks, c, lazy, start, tol=tol, scale=scale)

    prob = _problem()
    monkeypatch.setattr(chain, "run_attempt", attempt)
    sol = prob.solve("CVXOPT")
    labels = [a[0] for a in sol.info.attempts]
    assert calls["main"] == 2 and labels[:2] == ["CVXOPT", "CVXOPT equilibrated"]
    assert all("NOT verified" in a[1] for a in sol.info.attempts[:2])
    assert labels[2] == "phase 1 via CVXOPT" and labels[3] == "bisection on the objective level, 2 probes"
    assert sol.info.status == "bisection" and sol.report.passed
    value = float(np.trace(sol["P"]))
    est = (1 - 1e-4) * OPTIMUM                                # the probes: est (1 + 1e-3) verified, est not
    level = est * (1 + 1e-3)                                  # the certified level: c'x <= level
    assert OPTIMUM * (1 - 1e-9) <= value <= level * (1 + 1e-9) and calls["probes"] == 2
    assert sol.info.attempts[3][1] == f"best verified level {level:.6g}, not certified at {est:.6g}"


def _stalled(monkeypatch, prob):
    """Every attempt returns the real optimum as a stalled run ("unknown"), verified or not."""
    real, calls = chain.run_attempt, []

    def attempt(backend, opts, blocks, c, lazy, start=(), *, tol, scale):
        res, note = real(backend, opts, blocks, c, lazy, start, tol=tol, scale=scale)
        calls.append(backend)
        return ConicResult("failed", res.x, raw_status="unknown"), note
    monkeypatch.setattr(chain, "run_attempt", attempt)
    return calls


def test_a_feasibility_problem_ends_at_the_first_verified_point(monkeypatch):
    """No objective: the first verified point of a stalled run solves the problem (status optimal, no
    further attempt); a minimization goes on through its plan and returns the point as "inaccurate"."""
    prob = LMIProblem("lyapunov feasibility")
    P = prob.sym("P", 3)
    prob.lmi("A'P + PA + I <= 0", "lyap", [[A.T @ P + P @ A + np.eye(3)]], sense="<=")
    calls = _stalled(monkeypatch, prob)
    sol = prob.solve("CVXOPT")
    assert calls == ["CVXOPT"] and sol.info.status == "optimal" and sol.report.passed
    assert sol.info.attempts[0][1] == "unknown, verified (a feasibility problem: solved)"
    calls.clear()
    sol = _problem().solve("CVXOPT")
    assert calls == ["CVXOPT", "CVXOPT"] and sol.info.status == "inaccurate"     # plain, then equilibrated
    assert [a[1] for a in sol.info.attempts] == ["unknown, verified"] * 2
    assert float(np.trace(sol["P"])) == pytest.approx(OPTIMUM, rel=1e-6)
