#!/usr/bin/env python
"""Run one headless episode of a design (or a baseline) on a testbed env and write the results.

    python scripts/rollout.py ENV_ID (--design design.json | --baseline {zero,lqr,lqr-ff,computed-torque})
                              [set-up flags]
                              [--out DIR] [--video out.mp4]

Writes to DIR (default runs/rollout), all or nothing; DIR holds exactly this run afterwards (an
earlier run's folder is replaced as a whole, a folder with other files is refused):
  metrics.json    ISE/IAE of the tracking error, control energy, realized J = int e'Qe + u'Ru dt,
                  max |u|, final error, error after the transient, converged/diverged and why,
                  saturation, and certificate: {kind, bound, measured, holds, applies, reasons}
                  (the design's guarantee recomputed for this run's x(0), x_r(0), r(t), horizon)
  trajectory.npz  t, x, x_r, u (applied), u_cmd, u_raw (policy output), w, masses, saturated
  trajectory.png  states and references, tracking errors, control inputs (thesis Figs. 3.4-3.6)

The control period defaults to one physics step (1 ms on MuJoCo): the designs are continuous-time
(the 9-rule manipulator design goes unstable with a 20 ms zero-order hold).  The physics step is
refined (1 ms / k) when the design's fastest closed-loop mode needs it; a physics step given that is too
coarse is refused with the step needed unless --allow-coarse-step (envs.physics_step.resolve_step).  Example (thesis
Sec. 3.5.1):
    python scripts/design.py two_link_9rule guaranteed-cost --reference eq3.54 --Q 25e3 --R 0.5 \\
        --x0 0.5,0,-0.5,0 --tf 30 --out runs/gc.json
    python scripts/rollout.py TSFuzzy/TwoLink-v0 --design runs/gc.json --scenario thesis_3.5.1 \\
        --out runs/gc_rollout --video runs/gc_rollout/video.mp4
"""
from __future__ import annotations

import argparse
import sys

from tsfuzzy.controllers.cli import add_policy_args, source_from_args, user_errors
from tsfuzzy.envs.cli import (
    OUT_DIR_HELP,
    Parser,
    add_env_arg,
    add_episode_args,
    add_measure_args,
    add_step_arg,
    add_video_args,
    config_from_args,
    lqr_weights,
    run_main,
)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_env_arg(p)
    add_policy_args(p)
    add_episode_args(p)
    add_step_arg(p)
    add_measure_args(p)
    p.add_argument("--out", default="runs/rollout", metavar="DIR", help=OUT_DIR_HELP + " (default runs/rollout)")
    p.add_argument("--no-plot", action="store_true", help="skip trajectory.png")
    add_video_args(p, out_flag=True)
    return p


def main(argv=None) -> int:
    from tsfuzzy.envs.testbed import rollout, summary_line

    args = build_parser().parse_args(argv)
    cfg = config_from_args(args)
    res = rollout(cfg, source_from_args(args, *lqr_weights(args)), out_dir=args.out, video=args.video, fps=args.fps,
                  speed=args.speed, width=args.width, height=args.height, quality=args.quality,
                  plot=not args.no_plot, transient=args.transient, converge_tol=args.converge_tol,
                  allow_coarse_step=args.allow_coarse_step)
    print(summary_line(res["metrics"]))
    for f in res["files"]:
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
