#!/usr/bin/env python
"""Benchmark the environments' step and render throughput against a raw mj_step loop and
gymnasium's InvertedPendulum-v5 (thin CLI over envs.benchmark)."""

import argparse

from tsfuzzy.envs import benchmark


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--env", default="TSFuzzy/CartPole-v0", help="a MuJoCo-backed TSFuzzy id")
    ap.add_argument("--steps", type=int, default=20000, help="physics steps per timing repeat")
    ap.add_argument("--repeats", type=int, default=7, help="interleaved timing rounds (minimum kept)")
    ap.add_argument("--frames", type=int, default=30, help="frames for the render timing")
    ap.add_argument("--size", type=int, default=480, help="render width and height, pixels")
    args = ap.parse_args()
    res = benchmark.run(args.env, args.steps, args.repeats, args.frames, args.size)
    print(benchmark.report(res, args.env, args.size))


if __name__ == "__main__":
    from tsfuzzy.controllers.cli import user_errors
    from tsfuzzy.envs.cli import run_main

    run_main(main, user_errors())
