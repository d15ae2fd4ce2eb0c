#!/usr/bin/env python
"""Benchmark the identification path: MuJoCo samples/s, interval-bound time, LP time by size,
with the thesis's MATLAB times beside (Pentium IV 3.4 GHz, SeDuMi/YALMIP, thesis Sec. 2.3.2
and 2.5.1).  All numbers of one run on this machine.

    python scripts/bench_identify.py [--repeat 3] [--out bench.json]
"""
from __future__ import annotations

import argparse
import itertools
import os
import sys
import time
import warnings

import numpy as np

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import run_main
from tsfuzzy.models.io import atomic_write
from tsfuzzy.models.ts_model import dumps_json

THESIS_S = {"ex232_set_I_lp": 3.12, "ex232_set_II_lp": 3.04, "ex232_skrjanc_linf_set_I": 3.35,
            "ex232_skrjanc_linf_set_II": 3.32, "cartpole_bounds": 69.29, "cartpole_lp": 33.25}


def best(fn, repeat):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=3, help="best of N runs (default 3)")
    p.add_argument("--out", help="also write the numbers as JSON")
    args = p.parse_args(argv)
    from tsfuzzy.models.fuzzy import RuleBase
    from tsfuzzy.models.identify import identify_interval, skrjanc_interval, uniform_premise
    from tsfuzzy.models.identify.mujoco import MujocoSystem, sample_domain
    from tsfuzzy.models.interval import bounds, bounds_bb, cos, sin
    from tsfuzzy.models.library import cartpole_5rule
    from tsfuzzy.models.plants.cartpole import CartPoleParams, mjcf
    rows = []

    def row(name, ours, thesis=None, note=""):
        rows.append({"case": name, "ours_s": ours, "thesis_s": thesis, "note": note})

    # Example 2.3.2
    v = 0.021 * np.arange(-47, 48)

    def g232(vv, pp):
        (x,), (gam,) = vv, pp
        return cos(x) * sin(x) + gam * sin(8 * x)

    lo, hi = bounds(g232, [v], [(0.0, 0.2)])
    for label, nsets in (("I", 8), ("II", 7)):
        mu = RuleBase((uniform_premise("v", 0, -1, 1, nsets),)).memberships(v[:, None])
        t, fit = best(lambda: identify_interval(v[:, None], lo, hi, mu, refine=None), args.repeat)
        row(f"Ex. 2.3.2 set {label}: LP (2.17), {fit.n_constraints} conditions", t, THESIS_S[f"ex232_set_{label}_lp"])
        t, sk = best(lambda: skrjanc_interval(v[:, None], lo, hi, mu, norm="linf"), args.repeat)
        row(f"Ex. 2.3.2 set {label}: Skrjanc l-inf, {sk.n_constraints} conditions", t,
            THESIS_S[f"ex232_skrjanc_linf_set_{label}"])

    # cart-pole, Sec. 2.5.1 (775 samples, masses as intervals)
    G = np.array(list(itertools.product(0.0698 * np.arange(-15, 16), 2.0 * np.arange(-2, 3), 500.0 * np.arange(-2, 3))))

    def g248(vv, pp):
        (x1, x2, u), (m, M) = vv, pp
        l, a = 0.5, 1 / (m + M)
        return (9.8 * sin(x1) - m * a * l * x2 ** 2 * sin(2 * x1) / 2 - a * cos(x1) * u) / (
            4 * l / 3 - m * a * l * cos(x1) ** 2)

    t, _ = best(lambda: bounds(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], splits=32), args.repeat)
    row("cart-pole (2.48): interval bounds, 775 samples x 32x32 uniform boxes", t)
    t, (clo, chi, gap) = best(lambda: bounds_bb(g248, G.T, [(2.0, 3.0), (8.0, 10.0)], tol=1e-6), args.repeat)
    row("cart-pole (2.48): branch and bound, 775 samples, gap <= 1e-6", t, THESIS_S["cartpole_bounds"],
        f"thesis: interval arithmetic + branch and bound; max gap {gap.max():.1e}")
    mu = cartpole_5rule().rule_base.memberships(G[:, :2])
    t, fit = best(lambda: identify_interval(G, clo, chi, mu, refine=None), args.repeat)
    row(f"cart-pole: LP (2.17), {fit.n_constraints} conditions", t, THESIS_S["cartpole_lp"])
    t, _ = best(lambda: identify_interval(G, clo, chi, mu), args.repeat)
    row("cart-pole: LP (2.17) + band refinement", t)

    # LP time by size (Sobol samples of the cart-pole function, 5 rules)
    from scipy.stats import qmc
    for N in (1000, 4000, 16000):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # Sobol balance warning for N not a power of 2
            P = qmc.scale(qmc.Sobol(3, seed=0).random(N), [-1.047, -4, -1000], [1.047, 4, 1000])
        plo, phi = bounds(g248, P.T, [(2.0, 3.0), (8.0, 10.0)], splits=8)
        pm = cartpole_5rule().rule_base.memberships(P[:, :2])
        t, fit = best(lambda: identify_interval(P, plo, phi, pm, refine=None), max(1, args.repeat - 1))
        row(f"LP (2.17) by size: N = {N}, {fit.n_constraints} conditions", t)

    # MuJoCo samples/s
    system = MujocoSystem(mjcf(CartPoleParams()), ["q:hinge", "v:hinge"], ["force"])
    X, U = sample_domain([[-1, 1], [-4, 4]], [[-1000, 1000]], 5000, seed=1)
    t, _ = best(lambda: system.xdot(X, U), args.repeat)
    row("MuJoCo x' samples (project cart-pole MJCF), 5000 samples", t, None, f"{5000 / t:.0f} samples/s")
    import gymnasium
    xml = os.path.join(os.path.dirname(gymnasium.__file__), "envs/mujoco/assets/inverted_pendulum.xml")
    gsys = MujocoSystem(xml, ["q:slider", "q:hinge", "v:slider", "v:hinge"], ["slide"])
    X, U = sample_domain([[-0.9, 0.9], [-0.2, 0.2], [-2, 2], [-2, 2]], [[-3, 3]], 5000, seed=1)
    t, _ = best(lambda: gsys.xdot(X, U), args.repeat)
    row("MuJoCo x' samples (gymnasium InvertedPendulum), 5000 samples", t, None, f"{5000 / t:.0f} samples/s")

    print(f"{'case':<72} {'ours [s]':>10} {'thesis [s]':>11}  note")
    for r in rows:
        th = "" if r["thesis_s"] is None else f"{r['thesis_s']:.2f}"
        print(f"{r['case']:<72} {r['ours_s']:10.4f} {th:>11}  {r['note']}")
    print("thesis times: MATLAB (SeDuMi/YALMIP) on a Pentium IV 3.4 GHz, 1 GB RAM (Sec. 2.3.2, 2.5.1); "
          "ours: HiGHS via scipy, numpy interval batches, this machine, best of", args.repeat)
    if args.out:
        with atomic_write(args.out) as fh:
            fh.write(dumps_json({"rows": rows, "repeat": args.repeat}, indent=1))
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
