#!/usr/bin/env python
"""Benchmark the end-to-end path (thin CLI over envs.benchmark.rollout_benchmark): episodes per
second of a 20 s TSFuzzy/TwoLink-v0 episode at 1 ms physics with the 9-rule PDC policy on one
core, sweep throughput with 1 and 2 workers (scaling ratio), video rendering frames per second
at 480x480.  All figures come from the same run and are printed side by side."""
from __future__ import annotations

import argparse
import sys

from controllers.cli import load_design, user_errors
from envs.cli import run_main


def main(argv=None) -> int:
    from controllers.evaluation import DesignSource
    from controllers.examples import design_manipulator_gc
    from envs.benchmark import rollout_benchmark, rollout_report

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--design", help="a 9-rule manipulator design file (default: design one, ~2 s)")
    p.add_argument("--duration", type=float, default=20.0, help="episode length, s (default 20)")
    p.add_argument("--repeats", type=int, default=3, help="timing rounds, best kept (default 3)")
    p.add_argument("--sweep-episodes", type=int, default=8, help="episodes per sweep timing (default 8)")
    p.add_argument("--frames", type=int, default=60, help="video frames timed (default 60)")
    p.add_argument("--size", type=int, default=480, help="video width and height (default 480)")
    args = p.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr)  # noqa: E731
    if args.design:
        design = load_design(args.design)
    else:
        log("designing the 9-rule guaranteed-cost controller (tanaka_wang relaxation) ...")
        design = design_manipulator_gc(relaxation="tanaka_wang")
    res = rollout_benchmark(DesignSource(design, "gc_9rule"), duration=args.duration, repeats=args.repeats,
                            sweep_episodes=args.sweep_episodes, video_frames=args.frames, size=args.size, log=log)
    print(rollout_report(res))
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
