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
solver time, total wall time (best of --repeat rounds, routes interleaved), iterations, verified, J0 / objective,
and the speed-up of the total against the cvxpy+clarabel route of the same case in this run.

    python scripts/bench_lmi.py [--repeat 2] [--quick] [--scs] [--relaxations tuan,tanaka_wang]
    python scripts/bench_lmi.py --base /tmp/base [--versus k24,gc,plf,infeas] [--versus-only]

``--quick`` skips the Liu-Zhang case on the routes that solve the whole Liu-Zhang problem
(hundreds of seconds); BLAS is limited to one thread inside every solve.

``--base DIR``: the issue-19 cases side by side with a checkout of the reference code (``git
worktree add /tmp/base 90cf35d``), each run in a fresh interpreter (``PYTHONPATH=DIR``; before the
``tsfuzzy`` namespace the packages were the top-level ``controllers`` and ``models``), the two
codes interleaved round after round (``--repeat``), the median wall time of each reported with
their ratio, the target of the issue, whether both are verified and the relative difference of
the optima (asserted <= 1e-4 by the tests of the routes).  Cases (``--versus``): ``k24`` seed 003
common delay gain K(24) (``delay_hinf_tracking(..., gains="common")``, eq. 17-22, tau_bar = 30 ms,
d2 = d3 = d4 = 0.1), ``k1-k9`` the 9-rule PDC delay design (several minutes; not in the default
list), ``gc`` the 9-rule guaranteed-cost default ``controllers.examples.design_manipulator_gc()``,
``plf`` one PLF solve of Ch. 4 (Thm 4.5 min gamma^2 for the printed fixed-LF gains of Table 4.1,
``plf_analysis``), ``infeas`` one infeasibility proof (Thm 4.5 at gamma^2 = 0.1 for the printed
PLF gains of Table 4.1: infeasible, certified), ``alg51`` Algorithm 5.1 on the Sec. 5.7.1 two-link
descriptor model at rho^2 = 0.001 (``descriptor_ilmi``: Thm 5.6, then Thm 5.8 with its gains; a
feasibility design, so "value" is 1 when its analysis passed; the reference takes about 8 min).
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


#: the issue-19 cases: (title, target "ratio >= x" or "seconds <= y", code run in a fresh interpreter; ``P``
#: is the import prefix of the code under test, ``K41_FLF`` / ``K41_PLF`` the printed Table 4.1 gains of
#: ``models.printed.thesis_4``, (r, m, n))
VERSUS = {
    "k24": ("seed 003 K(24), common delay gain", (10.0, 8.0),
            "d = delay_hinf_tracking(get_model('two_link_9rule'), AR, CBAR, 0.030, 0.1, 0.1, 0.1, gains='common')\n"
            "value = d.bound['value']"),
    "k1-k9": ("seed 003 K1..K9, 9-rule PDC delay", (10.0, 28.0),
              "d = delay_hinf_tracking(get_model('two_link_9rule'), AR, CBAR, 0.030, 0.1, 0.1, 0.1, gains='pdc')\n"
              "value = d.bound['value']"),
    "gc": ("9-rule GC default (Lemma A.1)", (None, 0.3),
           "d = design_manipulator_gc()\nvalue = d.bound['value']"),
    "plf": ("Ch. 4 PLF solve, Thm 4.5 min gamma^2", (5.0, None),
            "d = plf_analysis(plf_system(get_model('lee4_4rule'), 'hinf', Q=1.0), K41_FLF)\n"
            "value = d.gamma2"),
    "infeas": ("Ch. 4 infeasibility proof, Thm 4.5", (5.0, None),
               "try:\n    d = plf_analysis(plf_system(get_model('lee4_4rule'), 'hinf', Q=1.0), K41_PLF, gamma2=0.1)\n"
               "    value = 'feasible'\nexcept InfeasibleDesign:\n    value = 'infeasible'\n    d = None"),
    "alg51": ("Sec. 5.7.1 Algorithm 5.1 (Thm 5.6 -> Thm 5.8)", (10.0, None),
              "AR5 = np.array([[0, 1, 0, 0], [-6, -5, 0, 0], [0, 0, 0, 1], [0, 0, -6, -5]], float)\n"
              "DR5 = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], float)\n"
              "out = descriptor_ilmi(two_link_descriptor_9rule(), AR5, 0.01 * np.eye(4), Dr=DR5, rho2=0.001)\n"
              "d = None\nvalue = float(out['analysis']['report'].passed)"),
}
VERSUS_DEFAULT = "k24,gc,plf,infeas"

_WORKER = """
import json, sys, time
import numpy as np
P = sys.argv[1]
ns = {}
exec(f"from {P}controllers.lmi import delay_hinf_tracking, InfeasibleDesign", ns)
exec(f"from {P}controllers.lmi.parametric import plf_analysis, plf_system", ns)
exec(f"from {P}controllers.examples import design_manipulator_gc", ns)
exec(f"from {P}models.library import get_model", ns)
exec(f"from {P}controllers.lmi.descriptor import descriptor_ilmi", ns)
exec(f"from {P}models.descriptor import two_link_descriptor_9rule", ns)
data = json.loads(sys.argv[2])
ns.update(np=np, AR=np.array(data['AR']), CBAR=np.array(data['CBAR']), K41_FLF=np.array(data['K41_FLF']),
          K41_PLF=np.array(data['K41_PLF']))
for name in ('two_link_9rule', 'lee4_4rule'):     # the model library's loading is not timed
    ns['get_model'](name)
t0 = time.perf_counter()
exec(data['code'], ns)
total = time.perf_counter() - t0
d = ns['d']
info = getattr(d, 'info', None)
value = ns['value'] if isinstance(ns['value'], str) else float(ns['value'])
print('RESULT ' + json.dumps({'total': total, 'value': value,
      'verified': bool(getattr(d, 'verified', d is None or getattr(d, 'passed', True))),
      'attempts': [list(a[:2]) + [round(a[2], 2)] for a in info.attempts] if info is not None else []}))
"""


def _versus_once(root: str, prefix: str, code: str) -> dict:
    """One case in a fresh interpreter on the code at ``root`` (import prefix ``prefix``)."""
    import json
    import os
    import subprocess

    from tsfuzzy.models.printed.thesis_4 import K41_FLF, K41_PLF

    cbar = np.zeros((2, 8))
    cbar[0, 0], cbar[0, 4], cbar[1, 2], cbar[1, 6] = 10, -10, 10, -10
    gains = {k: np.array(K, float)[:, None, :].tolist() for k, K in (("K41_FLF", K41_FLF), ("K41_PLF", K41_PLF))}
    data = {"AR": AR_354.tolist(), "CBAR": cbar.tolist(), **gains, "code": code}
    env = {**os.environ, "PYTHONPATH": root, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
    out = subprocess.run([sys.executable, "-c", _WORKER, prefix, json.dumps(data)], capture_output=True, text=True,
                         env=env, cwd=root)
    for line in out.stdout.splitlines():
        if line.startswith("RESULT "):
            return json.loads(line[7:])
    return {"error": (out.stderr.strip().splitlines() or ["no output"])[-1][:110]}


def versus(base: str, names: list[str], repeat: int) -> None:
    """The issue-19 cases, this checkout against the reference checkout ``base``, side by side."""
    from pathlib import Path

    ours = str(Path(__file__).resolve().parents[1])
    hdr = (f"{'case':38s} {'90cf35d s':>10s} {'now s':>8s} {'ratio':>7s} {'target':>12s} {'met':>4s} "
           f"{'verified':>9s} {'rel. diff':>9s}  now: attempts")
    print(hdr)
    print("-" * len(hdr))
    for name in names:
        title, (ratio_t, secs_t), code = VERSUS[name]
        runs = {"base": [], "now": []}
        for _ in range(repeat):          # interleaved, so that a load change hits both alike
            runs["base"].append(_versus_once(base, "", code))
            runs["now"].append(_versus_once(ours, "tsfuzzy.", code))
        bad = [r["error"] for k in runs for r in runs[k] if "error" in r]
        if bad:
            print(f"{title:38s} FAILED: {bad[0]}")
            continue
        tb = float(np.median([r["total"] for r in runs["base"]]))
        tn = float(np.median([r["total"] for r in runs["now"]]))
        vb, vn = runs["base"][-1]["value"], runs["now"][-1]["value"]
        diff = (("same" if vb == vn else "DIFFERS") if isinstance(vb, str) else
                f"{abs(vn - vb) / max(abs(vb), 1e-300):9.1e}")
        met = ((ratio_t is None or tb / tn >= ratio_t) and (secs_t is None or tn <= secs_t))
        target = " and ".join(t for t in ((f">={ratio_t:g}x" if ratio_t else ""), (f"<={secs_t:g} s" if secs_t else ""))
                              if t)
        ok = all(r["verified"] for k in runs for r in runs[k])
        att = "; ".join(f"{a[0]}: {a[1]} {a[2]:.1f} s" for a in runs["now"][-1]["attempts"])
        print(f"{title:38s} {tb:10.2f} {tn:8.2f} {tb / tn:6.2f}x {target:>12s} {'yes' if met else 'no':>4s} "
              f"{'yes' if ok else 'NO':>9s} {diff:>9s}  {att}")
        sys.stdout.flush()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--repeat", type=int, default=2, help="runs per fast route; the fastest is reported (noisy machine)")
    p.add_argument("--quick", action="store_true", help="skip Liu-Zhang on the whole-problem routes")
    p.add_argument("--scs", action="store_true", help="add the SCS route (slow)")
    p.add_argument("--relaxations", default="tuan,tuan_coactive,tanaka_wang,liu_zhang",
                   help="relaxations for the guaranteed-cost case (comma list)")
    p.add_argument("--base", help="a checkout of the reference commit (git worktree add /tmp/base 90cf35d): "
                   "the issue-19 cases side by side with it")
    p.add_argument("--versus", default=VERSUS_DEFAULT, help=f"issue-19 cases (comma list of {', '.join(VERSUS)})")
    p.add_argument("--versus-only", action="store_true", help="with --base: only the side-by-side cases")
    args = p.parse_args(argv)
    if args.base:
        from pathlib import Path
        names = args.versus.split(",")
        unknown = [n for n in names if n not in VERSUS]
        if unknown:
            raise ValueError(f"unknown --versus case {unknown[0]!r}; choose from {', '.join(VERSUS)}")
        if not (Path(args.base) / "controllers" / "lmi").is_dir():
            raise ValueError(f"--base {args.base!r} is no checkout of the project (no controllers/lmi)")
        versus(args.base, names, max(1, args.repeat))
        if args.versus_only:
            return 0
        print()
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
                old = rows.get(route)
                if old is None or ("error" not in r and ("error" in old or r["total"] < old["total"])):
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
