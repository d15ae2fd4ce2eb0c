"""Worst-case search with scipy.optimize refinements (envs.margins.worst_case(method=...)) beside
adaptive subdivision, on boxes whose worst point is known analytically.

* f(x, y) = 3x - 2y + 0.5 x y on [-1, 1]^2: the gradient (3 + y/2, -2 + x/2) has signs (+, -)
  everywhere in the box, so the worst (largest) value is at the corner (1, -1): f = 4.5.
* g(x, y) = -(x - 0.3)^2 - 2 (y + 0.7)^2 + 0.1 x y: an interior maximum where the gradient
  vanishes, (2 (x - 0.3) = 0.1 y, 4 (y + 0.7) = 0.1 x), solved in the test.
Each method's evaluation count on the same case is printed (the report's comparison).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tsfuzzy.envs.margins import WORST_CASE_METHODS, worst_case

BOX = {"x": (-1.0, 1.0), "y": (-1.0, 1.0)}


def _probe(points):
    return [{"diverged": False, "f": 3 * p["x"] - 2 * p["y"] + 0.5 * p["x"] * p["y"],
             "g": -(p["x"] - 0.3) ** 2 - 2 * (p["y"] + 0.7) ** 2 + 0.1 * p["x"] * p["y"]} for p in points]


G_STAR = np.linalg.solve([[2.0, -0.1], [-0.1, 4.0]], [0.6, -2.8])     # grad g = 0


@pytest.mark.parametrize("method", WORST_CASE_METHODS)
def test_every_method_finds_the_analytic_worst_corner(method):
    r = worst_case(_probe, BOX, performance="f", mesh=2, levels=3, method=method, max_evals=40)
    assert r.worst == {"x": 1.0, "y": -1.0} and r.worst_value == pytest.approx(4.5)
    assert r.method == method and r.to_dict()["method"] == method


def test_interior_worst_point_and_evaluations_per_method():
    tol = {"subdivision": 2 / 2 ** 7, "nelder-mead": 1e-3, "l-bfgs-b": 1e-3, "direct": 0.02,
           "differential_evolution": 0.05}
    used = {}
    for method in WORST_CASE_METHODS:
        kw = dict(levels=6, top_k=1) if method == "subdivision" else dict(top_k=1, max_evals=120)
        r = worst_case(_probe, BOX, performance="g", mesh=3, method=method, seed=3, **kw)
        again = worst_case(_probe, BOX, performance="g", mesh=3, method=method, seed=3, **kw)
        assert again.points == r.points, method                 # deterministic for a seed
        err = max(abs(r.worst["x"] - G_STAR[0]), abs(r.worst["y"] - G_STAR[1]))
        used[method] = (len(r.points), err)
        assert err <= tol[method], (method, r.worst, G_STAR)
        assert len(r.points) <= 9 + (120 if method != "subdivision" else 6 * 9)
    print("\nevaluations to the interior maximum (mesh 3x3 included): "
          + ", ".join(f"{m}: {n} (error {e:.1e})" for m, (n, e) in used.items()))


def test_scipy_methods_respect_the_budget_snap_delays_and_survive_divergence():
    calls = []

    def probe(points):
        calls.extend(points)
        return [{"diverged": p["delay"] > 0.030, "cost_J": 1e3 * p["delay"] * (2.0 - p["mass"]) ** 2}
                for p in points]

    r = worst_case(probe, {"delay": (0.0, 0.040), "mass": (0.8, 1.2)}, performance="cost_J", mesh=2,
                   method="nelder-mead", max_evals=15, steps={"delay": 0.001}, top_k=2)
    assert len(r.points) <= 4 + 15 and all(abs(p["delay"] / 0.001 - round(p["delay"] / 0.001)) < 1e-9 for p in calls)
    assert r.worst_value == math.inf and r.worst["delay"] > 0.030
    # a degenerate axis (lo = hi) stays fixed; nothing to refine when every axis is a point
    r = worst_case(_probe, {"x": (0.5, 0.5), "y": (-1.0, 1.0)}, performance="f", mesh=2, method="direct",
                   max_evals=20)
    assert r.worst == {"x": 0.5, "y": -1.0}
    r = worst_case(lambda pts: _probe([{**p, "y": 0.0} for p in pts]), {"x": (0.5, 0.5)}, performance="f", mesh=2,
                   method="differential_evolution")
    assert len(r.points) == 1 and r.worst_value == pytest.approx(1.5)
    with pytest.raises(ValueError, match="unknown worst-case method"):
        worst_case(_probe, BOX, performance="f", method="simplex")
    with pytest.raises(ValueError, match="max_evals"):
        worst_case(_probe, BOX, performance="f", method="direct", max_evals=0)
