#!/usr/bin/env python
"""Sweep designs over a grid of perturbations: episodes in parallel, certificate vs. measured.

    python scripts/evaluate.py ENV_ID --design a.json [--design b.json ...] [--baseline lqr]
                               [--baseline computed-torque]
                               --grid mass=0.8:1.2:5 --grid delay=0:0.04:5 [--episodes N]
                               [--workers W] --out DIR [set-up flags]

Grid fields (FIELD=lo:hi:n, FIELD=a,b,c or FIELD=value), applied over the set-up flags:
  mass                 scale of every perturbable body's mass     mass.<body>   one body's
  delay                input delay, s                             noise         measurement noise std
  disturbance_gain     disturbance gain (needs --disturbance)     control_dt    control period, s
  t_final              episode length, s                          init_noise    x(0) noise
  x0.<i>               initial-state component i                  params.<name> plant parameter
  <kind>.<field>[.<key>]  any spec field: perturbation.scale.link2, delay.tau, disturbance.gain, ...

Episode k of every grid point and design uses seed --seed + k.  The physics step of the set-up
follows the designs' fastest closed-loop modes (the smallest requirement; envs.physics_step.resolve_step,
--allow-coarse-step to keep a coarser physics step given; grid axes are not re-checked).  --backend ray [--address auto]
runs the same episodes as Ray tasks (a local Ray, or a cluster); an episode that fails there is a
failed row, not a crash.  A worker process that dies (OOM
kill, segfault) has its episode run again on a fresh worker once, then the episode is a failed
row (column "failed"; a warning names it); --task-timeout fails episodes that run too long.
Grids of more than 100000 episodes need --yes.  Writes to DIR, all or nothing (DIR holds exactly
this run afterwards: an earlier run's folder is replaced, a folder with other files refused):
  results.csv    one row per episode: design, grid values, seed, every metric, certificate
                 kind/bound/measured/holds/applies/reasons (byte-identical for any --workers)
  summary.json   per design: counts, where on the grid the certificate held / failed, where the
                 loop stayed stable although the certificate did not apply, where it diverged
  heatmap_<design>.png  --metric over two grid axes (mean over episodes and other axes)
"""
from __future__ import annotations

import argparse
import sys

from tsfuzzy.controllers.cli import add_policy_args, sources_from_args, user_errors
from tsfuzzy.envs.cli import (
    OUT_DIR_HELP,
    Parser,
    add_env_arg,
    add_episode_args,
    add_measure_args,
    add_step_arg,
    config_from_args,
    lqr_weights,
    run_main,
)


def build_parser() -> argparse.ArgumentParser:
    from tsfuzzy.envs.metrics import METRIC_DOC

    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_env_arg(p)
    add_policy_args(p, many=True)
    g = p.add_argument_group("sweep")
    g.add_argument("--grid", action="append", default=[], metavar="FIELD=SPEC",
                   help="a grid axis (repeatable; fields above)")
    g.add_argument("--episodes", type=int, default=1, help="episodes per grid point and design (default 1)")
    g.add_argument("--workers", type=int, help="parallel processes, >= 1, at most the CPU count (more are capped "
                   "at it, with a note; default: the CPU count)")
    g.add_argument("--task-timeout", type=float, metavar="S",
                   help="fail an episode that runs longer than S seconds (its worker is killed; default: no limit)")
    g.add_argument("--yes", action="store_true", help="run grids of more than 100000 episodes")
    g.add_argument("--backend", choices=("local", "ray", "vector"), default="local",
                   help="local: worker processes here (default); ray: Ray tasks (needs pip install -e '.[cluster]'); "
                        "vector: lockstep batches on the vector env in this process; results.csv identical")
    g.add_argument("--address", metavar="ADDR",
                   help="with --backend ray: the Ray cluster (auto: the cluster of this node; ray://HOST:10001); "
                        "default: a local Ray with --workers CPUs")
    g.add_argument("--out", required=True, metavar="DIR", help=OUT_DIR_HELP)
    numeric = sorted(k for k in METRIC_DOC if k != "divergence_reason")
    g.add_argument("--metric", default="error_after_transient", choices=numeric, metavar="NAME",
                   help="heat-map metric (default error_after_transient; booleans give the fraction of "
                        "episodes): " + ", ".join(numeric))
    g.add_argument("--heatmap-axes", nargs="+", metavar="FIELD", help="one or two grid fields (default: the first two)")
    color = g.add_mutually_exclusive_group()
    color.add_argument("--log-color", dest="log_color", action="store_true", default=None,
                       help="logarithmic colour scale")
    color.add_argument("--linear-color", dest="log_color", action="store_false", help="linear colour scale")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_episode_args(p)
    add_step_arg(p)
    add_measure_args(p)
    return p


def main(argv=None) -> int:
    from tsfuzzy.envs.physics_step import resolve_step
    from tsfuzzy.envs.sweep import sweep

    args = build_parser().parse_args(argv)
    sources = sources_from_args(args, *lqr_weights(args))
    cfg, step = resolve_step(config_from_args(args), sources, allow_coarse_step=args.allow_coarse_step)
    if step is not None and step["decision"] != "resolved":
        print(f"physics step: {step['decision']} ({step['source']} needs <= {step['required_max_step']:.4g} s)")
    res = sweep(cfg, sources, args.grid, out_dir=args.out,
                episodes=args.episodes, workers=args.workers, metric=args.metric, heatmap_axes=args.heatmap_axes,
                transient=args.transient, converge_tol=args.converge_tol, progress=not args.no_progress,
                log_color=args.log_color, task_timeout=args.task_timeout, yes=args.yes, backend=args.backend,
                address=args.address)
    s = res["summary"]
    if s["timing"].get("workers_note"):
        print(f"note: {s['timing']['workers_note']}")
    workers = s["timing"]["workers"] or "the cluster's CPUs as"
    print(f"{s['timing']['episodes']} episodes in {res['wall_s']:.1f} s with {workers} worker(s)"
          f" (certified margins of the designs' gains: {s['timing']['margins_s']:.1f} s before them)")
    for label, d in s["designs"].items():
        c = d["counts"]
        print(f"  {label} ({d['certificate_kind']}): {d['episodes']} episodes: certified {c['certified']} "
              f"({c['certified_by_margins']} by the margin certificates), certificate FAILED "
              f"{c['certificate_failed']}, not covered {c['not_covered']} (of which stable "
              f"{c['not_applicable_but_stable']}); converged {c['converged']}, diverged {c['diverged']}")
        if d.get("margins"):
            for name, m in d["margins"].items():
                for e in (m if isinstance(m, list) else [m]):
                    print(f"    certified {name}: {e['message']} ({e['label']})")
    for f in res["files"]:
        print(f"wrote {f}")
    if res["failed"]:
        print(f"warning: {len(res['failed'])} episode(s) failed (column 'failed' of results.csv): "
              + "; ".join(f"episode {r['episode']} ({r['design']}): {r['failed']}" for r in res["failed"][:3])
              + ("; ..." if len(res["failed"]) > 3 else ""), file=sys.stderr)
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
