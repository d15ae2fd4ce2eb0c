#!/usr/bin/env python
"""The first command on a fresh machine: design, roll out, measure, plot and film, headless.

    python scripts/quickstart.py [--out runs/quickstart]

1. designs the 9-rule two-link manipulator guaranteed-cost tracking controller of thesis
   Sec. 3.5.1 (Theorem 3.2, Q = 25e3 I, R = diag(0.5, 0.5), x(0) = [0.5, 0, -0.5, 0],
   reference eq. 3.54/3.55 with x_r(0) = [-0.5, 0, 0.5, 0], horizon 30 s);
2. runs it on TSFuzzy/TwoLink-v0 (MuJoCo, 1 ms physics and control, scenario thesis_3.5.1);
3. writes design.json, metrics.json (with the certificate J <= J0), trajectory.npz,
   trajectory.png (thesis Figs. 3.4-3.6) and video.mp4 into the folder.

The env keeps the manipulator's torque limits 25/15 N m (thesis Sec. 5.7.1), which the thesis's
design ignores: the command saturates early on, so the certificate holds without applying.
``--input-limits`` also designs with |u_k| <= 25/15 N m imposed in the LMIs (the ``u_max``
option of the guaranteed-cost theorem, its reference-channel form; a few minutes) and prints
both runs side by side.  Measured here: that design keeps |u| below the limits (max 19.4 N m)
but is too weak against gravity from this x(0): the arm leaves the model's domain (x3 < -pi/2)
at t = 1.3 s, so its certificate does not apply either.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from models.ts_model import dumps_json
from controllers.cli import user_errors
from envs.cli import run_main


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/quickstart", metavar="DIR", help="output folder (default runs/quickstart)")
    p.add_argument("--relaxation", default="tuan", choices=("tuan", "tanaka_wang", "liu_zhang"),
                   help="double-sum relaxation of the design (default tuan = thesis Lemma A.1, ~10 s; "
                        "tanaka_wang ~2 s, same J0 to 6 digits)")
    p.add_argument("--duration", type=float, help="episode length, s (default 30, as in the thesis)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--width", type=int, default=480, help="video width (default 480)")
    p.add_argument("--height", type=int, default=480, help="video height (default 480)")
    p.add_argument("--input-limits", action="store_true",
                   help="also design with the env's torque limits in the LMIs (u_max = 25, 15 N m) and print "
                        "both runs side by side (writes design_limits.json, metrics_limits.json)")
    return p


def quickstart(out_dir, *, relaxation="tuan", duration=None, fps=30.0, width=480, height=480, log=print) -> dict:
    """Design (Sec. 3.5.1), roll out on TSFuzzy/TwoLink-v0 with eq. 3.54/3.55, write design.json,
    metrics.json, trajectory.npz, trajectory.png and video.mp4 into ``out_dir``."""
    from controllers.evaluation import DesignSource
    from controllers.examples import design_manipulator_gc
    from envs.config import EpisodeConfig
    from envs.testbed import rollout, summary_line
    from models.io import atomic_write

    out = Path(out_dir)
    t0 = time.perf_counter()
    log("designing the 9-rule guaranteed-cost controller (thesis Sec. 3.5.1, Theorem 3.2) ...")
    des = design_manipulator_gc(relaxation=relaxation)
    t1 = time.perf_counter()
    log(des.summary())
    log(f"  ({t1 - t0:.1f} s)")
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", duration=duration)
    log("rolling out on TSFuzzy/TwoLink-v0 (reference eq. 3.54/3.55, 1 ms physics and control) with video ...")
    res = rollout(cfg, DesignSource(des, "gc_9rule", path=str(out / "design.json")), out_dir=out,
                  video=out / "video.mp4", fps=fps, width=width, height=height, title="9-rule GC (Sec. 3.5.1)")
    with atomic_write(out / "design.json") as fh:
        fh.write(dumps_json(des.to_dict(), indent=1))
    t2 = time.perf_counter()
    log(summary_line(res["metrics"]))
    v = res["video"]
    log(f"  video: {v['frames']} frames {v['size'][0]}x{v['size'][1]} at {v['fps']:g} fps "
        f"(rendered at {v['frames_per_s']:.0f} frames/s)")
    files = sorted({str(out / "design.json"), str(out / "video.mp4"), *res["files"]})
    log(f"wrote {', '.join(files)} in {t2 - t0:.1f} s")
    res["design"] = des
    res["timing"] = {"design_s": t1 - t0, "rollout_s": t2 - t1, "total_s": t2 - t0}
    return res


def with_input_limits(out_dir, res, *, relaxation="tanaka_wang", duration=None, log=print) -> dict:
    """The same set-up designed with |u_k| <= u_max_k (the env's limits): its rollout beside ``res``."""
    from controllers.evaluation import DesignSource
    from controllers.examples import design_manipulator_gc
    from envs.config import EpisodeConfig
    from envs.testbed import rollout, summary_line
    from models.io import atomic_write

    out = Path(out_dir)
    log("designing again with the torque limits |u| <= [25, 15] N m in the LMIs ...")
    des = design_manipulator_gc(relaxation=relaxation, u_max=[25.0, 15.0], reference_channel="reference")
    log(des.summary())
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", duration=duration)
    lim = rollout(cfg, DesignSource(des, "gc_9rule_limits"), plot=False)
    with atomic_write(out / "design_limits.json") as fh:
        fh.write(dumps_json(des.to_dict(), indent=1))
    with atomic_write(out / "metrics_limits.json") as fh:
        fh.write(dumps_json(lim["metrics"], indent=1))
    log("without input limits in the design:\n" + summary_line(res["metrics"]))
    log("with input limits in the design:\n" + summary_line(lim["metrics"]))
    return lim


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    res = quickstart(args.out, relaxation=args.relaxation, duration=args.duration, fps=args.fps, width=args.width,
                     height=args.height)
    if args.input_limits:
        with_input_limits(args.out, res, duration=args.duration)
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
