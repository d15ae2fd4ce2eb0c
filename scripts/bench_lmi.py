#!/usr/bin/env python
"""Benchmark of the LMI layer, measured side by side in one run.

For the 9-rule manipulator guaranteed-cost design (thesis Sec. 3.5.1, Thm 3.2) and the example
(4.30) H-infinity design (Thm 4.4 with the gain limits of Sec. 4.5.1), prints set-up time
(building the LMIs + cvxpy compilation), solver time, total, and the ratio set-up/solver, for
Clarabel and SCS, plus the cost of one PDC policy evaluation (9 rules).

    python scripts/bench_lmi.py [--repeat 3] [--no-scs] [--relaxations tanaka_wang,tuan]

Targets (issue 2): the 9-rule guaranteed-cost design end to end in under 3 s here, set-up at
most half of the solver's time.
"""
from __future__ import annotations

import argparse
import sys
import time
import timeit

import numpy as np

from _cli import run_main

AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)


def cases(relaxations):
    from controllers.lmi import guaranteed_cost_tracking, hinf_stabilize
    from models.library import get_model
    two, lee = get_model("two_link_9rule"), get_model("lee4_4rule")
    out = []
    for rel in relaxations:
        out.append((f"manipulator GC, Thm 3.2, {rel}",
                    lambda solver, rel=rel: guaranteed_cost_tracking(
                        two, 25e3 * np.eye(4), np.diag([0.5, 0.5]), AR_354, [0.5, 0, -0.5, 0], [-0.5, 0, 0.5, 0],
                        1920.0, relaxation=rel, solver=solver)))
    out.append(("example (4.30) H-inf, Thm 4.4, tuan",
                lambda solver: hinf_stabilize(lee, 1.0, gain_limits=(0.001, 100.0), solver=solver)))
    return out


def run_case(fn, solver, repeat):
    from controllers.lmi import LMIError
    best = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        try:
            res = fn(solver)
        except LMIError as exc:
            return {"error": " ".join(str(exc).split())[:120], "total": time.perf_counter() - t0}
        total = time.perf_counter() - t0
        row = {"setup": res.info.setup_time, "solve": res.info.solve_time, "total": total,
               "status": res.info.status, "iters": res.info.iterations, "verified": res.verified,
               "bound": res.bound["value"]}
        if best is None or total < best["total"]:
            best = row
    return best


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=3, help="runs per case; the fastest is reported (noisy machine)")
    p.add_argument("--no-scs", action="store_true", help="skip the SCS cross-check runs (slow)")
    p.add_argument("--relaxations", default="tanaka_wang,tuan",
                   help="relaxations for the guaranteed-cost case (comma list)")
    args = p.parse_args(argv)
    solvers = ["CLARABEL"] + ([] if args.no_scs else ["SCS"])
    print(f"{'case':42s} {'solver':8s} {'set-up s':>9s} {'solve s':>9s} {'total s':>8s} {'setup/solve':>11s}  result")
    for name, fn in cases(args.relaxations.split(",")):
        for solver in solvers:
            r = run_case(fn, solver, 1 if solver == "SCS" else args.repeat)
            if "error" in r:
                print(f"{name:42s} {solver:8s} {'':9s} {'':9s} {r['total']:8.2f} {'':11s}  FAILED: {r['error']}")
                continue
            print(f"{name:42s} {solver:8s} {r['setup']:9.3f} {r['solve']:9.3f} {r['total']:8.2f} "
                  f"{r['setup'] / r['solve']:11.2f}  {r['status']}, {r['iters']} it, "
                  f"{'verified' if r['verified'] else 'NOT verified'}, bound {r['bound']:.5g}")
    # PDC policy evaluation, 9 rules, tracking law
    from controllers.pdc import PDCPolicy
    from models.library import get_model
    m = get_model("two_link_9rule")
    rng = np.random.default_rng(0)
    pol = PDCPolicy(m.rule_base, "tracking_x", K1=rng.normal(size=(9, 2, 4)), K2=rng.normal(size=(9, 2, 4)))
    obs = np.array([0.3, 0.1, -0.4, 0.2, 0.1, 0.0, 0.2, 0.0])
    n = 20000
    t = min(timeit.repeat(lambda: pol(obs), number=n, repeat=5)) / n
    t_mu = min(timeit.repeat(lambda: m.rule_base.memberships_one(obs), number=n, repeat=5)) / n
    print(f"\nPDC policy, 9 rules, tracking law: {t * 1e6:.2f} us per call (memberships alone {t_mu * 1e6:.2f} us)")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]))
