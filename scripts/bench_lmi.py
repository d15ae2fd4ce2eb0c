#!/usr/bin/env python
"""Benchmark of the LMI engine, every route measured side by side in one run.

Cases: the 9-rule manipulator guaranteed-cost design of thesis Sec. 3.5.1 (Thm 3.2, Q = 25e3 I,
R = diag(0.5, 0.5), A_r of eq. 3.54, x0 = (0.5, 0, -0.5, 0), x_r0 = (-0.5, 0, 0.5, 0),
int r'r = 64 * 30) with the relaxations Lemma A.1 ("tuan", the default), "tuan_coactive",
"tanaka_wang" and "liu_zhang"; and the example (4.30) H-infinity design (Thm 4.4 with the gain
limits of Sec. 4.5.1).  Routes:

  default        solver="auto": CVXOPT, structured KKT step, active set over the pair conditions
                 (the theorem's default: the exact minimizer)
  centred        the same, then a central point within 1e-5 of the minimum (center=1e-5, one more
                 feasibility solve; what controllers.examples and the quickstart use)
  no-active-set  CVXOPT structured on the whole problem
  cvxopt-generic CVXOPT with its own dense-Cholesky KKT solver, whole problem
  clarabel       Clarabel through its own API, whole problem
  cvxpy+clarabel the LMI data as a cvxpy problem solved by Clarabel (the reference: what the
                 layer did before the numpy engine, cvxpy compilation included)
  scs            SCS through its own API (only with --scs: slow, and it does not verify the GC case)

For each: set-up (building the LMIs and their data; cvxpy compilation for the cvxpy route),
solver time, total wall time (best of --repeat rounds, routes interleaved), iterations, verified, J0 / objective, and the
speed-up of the total against the cvxpy+clarabel route of the same case in this run.

    python scripts/bench_lmi.py [--repeat 2] [--quick] [--scs] [--relaxations tuan,tanaka_wang]

``--quick`` skips the Liu-Zhang case on the routes that solve the whole Liu-Zhang problem
(hundreds of seconds); BLAS is limited to one thread inside every solve.
"""
from __future__ import annotations

import argparse
import sys
import time
import timeit

import numpy as np

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import run_main

AR_354 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)

KEEP = object()
ROUTES = {   # name: (solver, active_set, centring)
    "default": ("auto", None, KEEP),
    "centred": ("auto", None, 1e-5),
    "no-active-set": ("CVXOPT", False, None),
    "cvxopt-generic": ("CVXOPT_GENERIC", False, None),
    "clarabel": ("CLARABEL", False, None),
    "cvxpy+clarabel": ("CVXPY_CLARABEL", False, None),
    "scs": ("SCS", False, None),
}
REFERENCE = "cvxpy+clarabel"


def cases(relaxations):
    from tsfuzzy.controllers.lmi import guaranteed_cost_tracking, hinf_stabilize
    from tsfuzzy.models.library import get_model
    two, lee = get_model("two_link_9rule"), get_model("lee4_4rule")
    out = []
    for rel in relaxations:
        out.append((f"GC Thm 3.2, 9 rules, {rel}", rel,
                    lambda rel=rel: guaranteed_cost_tracking(
                        two, 25e3 * np.eye(4), np.diag([0.5, 0.5]), AR_354, [0.5, 0, -0.5, 0], [-0.5, 0, 0.5, 0],
                        64.0 * 30.0, relaxation=rel)))
    out.append(("H-inf Thm 4.4, (4.30), tuan", "tuan",
                lambda: hinf_stabilize(lee, 1.0, gain_limits=(0.001, 100.0))))
    return out


def run_once(fn, route):
    from tsfuzzy.controllers.lmi import LMIError
    from tsfuzzy.controllers.lmi.core import solve_options
    solver, active, center = ROUTES[route]
    kw = {} if center is KEEP else {"center": center}
    t0 = time.perf_counter()
    try:
        with solve_options(solver=solver, active_set=active, **kw):
            res = fn()
    except LMIError as exc:
        return {"error": " ".join(str(exc).split())[:110], "total": time.perf_counter() - t0}
    total = time.perf_counter() - t0
    return {"setup": res.info.setup_time, "solve": res.info.solve_time, "total": total,
            "status": res.info.status, "iters": res.info.iterations, "verified": res.verified,
            "bound": res.bound["value"], "route": res.info.attempts[-1][0] if res.info.attempts else ""}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=2, help="runs per fast route; the fastest is reported (noisy machine)")
    p.add_argument("--quick", action="store_true", help="skip Liu-Zhang on the whole-problem routes")
    p.add_argument("--scs", action="store_true", help="add the SCS route (slow)")
    p.add_argument("--relaxations", default="tuan,tuan_coactive,tanaka_wang,liu_zhang",
                   help="relaxations for the guaranteed-cost case (comma list)")
    args = p.parse_args(argv)
    routes = [r for r in ROUTES if r != "scs" or args.scs]
    hdr = (f"{'case':34s} {'route':15s} {'set-up s':>9s} {'solve s':>9s} {'total s':>8s} {'iters':>6s} "
           f"{'verified':>8s} {'J0 / objective':>15s} {'speed-up':>8s}  status")
    print(hdr)
    print("-" * len(hdr))
    for name, rel, fn in cases(args.relaxations.split(",")):
        rows = {}
        # the routes run interleaved, round after round, so that a load change on a shared
        # machine hits all of them alike; the slow routes run in the first round only
        for rnd in range(args.repeat):
            for route in routes:
                if rel == "liu_zhang" and args.quick and route not in ("default", "centred"):
                    continue
                slow = route in ("cvxopt-generic", "scs", "clarabel") or rel == "liu_zhang"
                if rnd > 0 and slow:
                    continue
                r = run_once(fn, route)
                if route not in rows or ("error" not in r and ("error" in rows[route] or r["total"] < rows[route]["total"])):
                    rows[route] = r
        ref = rows.get(REFERENCE)
        for route, r in rows.items():
            if "error" in r:
                print(f"{name:34s} {route:15s} {'':9s} {'':9s} {r['total']:8.2f} {'':6s} {'':8s} {'':15s} {'':8s}  "
                      f"FAILED: {r['error']}")
                continue
            up = (f"{ref['total'] / r['total']:7.1f}x" if ref and "error" not in ref else "   -    ")
            print(f"{name:34s} {route:15s} {r['setup']:9.3f} {r['solve']:9.3f} {r['total']:8.2f} {r['iters']:6d} "
                  f"{'yes' if r['verified'] else 'NO':>8s} {r['bound']:15.7g} {up:>8s}  {r['status']} ({r['route']})")
        sys.stdout.flush()
    # PDC policy evaluation, 9 rules, tracking law
    from tsfuzzy.controllers.pdc import PDCPolicy
    from tsfuzzy.models.library import get_model
    m = get_model("two_link_9rule")
    rng = np.random.default_rng(0)
    pol = PDCPolicy(m.rule_base, "tracking_x", K1=rng.normal(size=(9, 2, 4)), K2=rng.normal(size=(9, 2, 4)))
    obs = np.array([0.3, 0.1, -0.4, 0.2, 0.1, 0.0, 0.2, 0.0])
    n = 20000
    t = min(timeit.repeat(lambda: pol(obs), number=n, repeat=5)) / n
    print(f"\nPDC policy, 9 rules, tracking law: {t * 1e6:.2f} us per call")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
