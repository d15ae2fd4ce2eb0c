#!/usr/bin/env python
"""The first command on a fresh machine: design, roll out, measure, plot and film, headless.

    python scripts/quickstart.py [--out runs/quickstart]

1. designs the 9-rule two-link manipulator guaranteed-cost tracking controller of thesis
   Sec. 3.5.1 (Theorem 3.2, Q = 25e3 I, R = diag(0.5, 0.5), x(0) = [0.5, 0, -0.5, 0],
   reference eq. 3.54/3.55 with x_r(0) = [-0.5, 0, 0.5, 0], horizon 30 s);
2. runs it on TSFuzzy/TwoLink-v0 (MuJoCo, 1 ms physics and control, scenario thesis_3.5.1);
3. writes design.json, metrics.json (with the certificate J <= J0), trajectory.npz,
   trajectory.png (thesis Figs. 3.4-3.6) and video.mp4 into the folder.
"""
from __future__ import annotations

import argparse
import sys

from _cli import run_main


def main(argv=None) -> int:
    import testbed

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/quickstart", metavar="DIR", help="output folder (default runs/quickstart)")
    p.add_argument("--relaxation", default="tuan", choices=("tuan", "tanaka_wang", "liu_zhang"),
                   help="double-sum relaxation of the design (default tuan = thesis Lemma A.1, ~10 s; "
                        "tanaka_wang ~2 s, same J0 to 6 digits)")
    p.add_argument("--duration", type=float, help="episode length, s (default 30, as in the thesis)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--width", type=int, default=480, help="video width (default 480)")
    p.add_argument("--height", type=int, default=480, help="video height (default 480)")
    args = p.parse_args(argv)
    testbed.quickstart(args.out, relaxation=args.relaxation, duration=args.duration, fps=args.fps,
                       width=args.width, height=args.height)
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]))
