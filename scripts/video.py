#!/usr/bin/env python
"""Record one episode of a design (or a baseline) to an H.264 MP4, off-screen.

    python scripts/video.py ENV_ID (--design design.json | --baseline {zero,lqr,lqr-ff,computed-torque}) [set-up flags]
                            --out run.mp4 [--fps 30] [--speed 1] [--width 480 --height 480]

MuJoCo renders off-screen (MUJOCO_GL=osmesa unless set; EGL works too), imageio-ffmpeg encodes
(libx264, yuv420p).  Real time by default: frame j shows simulated time j * speed / fps, so an
episode of T seconds gives floor(T fps / speed) + 1 frames.  Each frame carries the time, the
policy and the active perturbation (masses, delay, disturbance, noise); the reference is drawn
as a translucent green ghost.  The file appears only if the recording succeeds.
"""
from __future__ import annotations

import argparse
import sys

from tsfuzzy.controllers.cli import add_policy_args, source_from_args, user_errors
from tsfuzzy.envs.cli import (
    Parser,
    add_env_arg,
    add_episode_args,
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
    p.add_argument("--out", required=True, metavar="FILE.mp4",
                   help="video file to write (replaced if it is a regular file; a symlink is written through; "
                        "anything else is refused)")
    add_video_args(p, out_flag=False)
    return p


def main(argv=None) -> int:
    from tsfuzzy.envs.testbed import rollout, summary_line

    args = build_parser().parse_args(argv)
    cfg = config_from_args(args)
    res = rollout(cfg, source_from_args(args, *lqr_weights(args)), video=args.out, fps=args.fps, speed=args.speed,
                  width=args.width, height=args.height, quality=args.quality, plot=False)
    v = res["video"]
    print(summary_line(res["metrics"]))
    print(f"wrote {v['path']}: {v['frames']} frames {v['size'][0]}x{v['size'][1]} at {v['fps']:g} fps "
          f"(speed {v['speed']:g}); rendered {v['frames_per_s']:.1f} frames/s")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
