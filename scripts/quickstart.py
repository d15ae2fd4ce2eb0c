#!/usr/bin/env python
"""The first command on a fresh machine: design, roll out, measure, plot and film, headless.

    python scripts/quickstart.py [--out runs/quickstart]

1. designs the 9-rule manipulator guaranteed-cost tracking controller of thesis Sec. 3.5.1
   (Theorem 3.2, eq. 3.54/3.55) with the env's torque limits |u| <= [25, 15] N m as an input
   constraint (an addition: ``controllers.examples.design_manipulator_gc_limited``, an invariant
   ellipsoid with |u_k| <= u_max_k and the state in the model's domain on it), and without them;
2. runs both on TSFuzzy/TwoLink-v0 (MuJoCo, 1 ms physics and control, scenario thesis_3.5.1);
3. writes the input-limited run's design.json, metrics.json, trajectory.npz, trajectory.png and
   video.mp4 into the folder and prints both runs (``--thesis-only``: the thesis's design alone).

Measured here: with the limits the certificate applies and holds (J = 2.16e6 <= J0 = 1.04e8) but the
low-gain loop (max |K1| = 27) does not track (error after the transient 1.65 rad); the thesis's
design (max |K1| = 1.3e4) tracks (0.0069 rad) but saturates in 1091 of 30000 steps.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from tsfuzzy.models.ts_model import dumps_json
from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import run_main


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/quickstart", metavar="DIR", help="output folder (default runs/quickstart)")
    p.add_argument("--relaxation", default="tuan", choices=("tuan", "tanaka_wang", "liu_zhang"),
                   help="double-sum relaxation of the thesis's design (default tuan = thesis Lemma A.1; "
                        "tanaka_wang: same J0 to 6 digits); the input-limited design uses tanaka_wang")
    p.add_argument("--t-final", "--duration", dest="t_final", type=float,
                   help="episode length, s (default 30, as in the thesis; --duration: the older spelling)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--width", type=int, default=480, help="video width (default 480)")
    p.add_argument("--height", type=int, default=480, help="video height (default 480)")
    p.add_argument("--thesis-only", action="store_true",
                   help="only the thesis's design without the torque limits in the LMIs (its files are written)")
    return p


def _compare(lim, free) -> str:
    """One line: what the input constraint bought and cost (from the two runs' metrics)."""
    def cert(c):
        return f"{'applies' if c['applies'] else 'does not apply'} and {'holds' if c['holds'] else 'fails'}"

    def err(m):
        return "n/a" if m["error_after_transient"] is None else f"{m['error_after_transient']:.3g} rad"

    return (f"side by side: certificate {cert(lim['certificate'])} with the limits in the LMIs, "
            f"{cert(free['certificate'])} without; error after the transient {err(lim)} vs {err(free)}, "
            f"saturated steps {lim['saturated_steps']} vs {free['saturated_steps']}")


def _config(EpisodeConfig, duration):
    """The thesis_3.5.1 set-up, its episode length ``t_final`` replaced by ``duration`` (s) when given."""
    import dataclasses

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1")
    if duration is None:
        return cfg
    return dataclasses.replace(cfg, t_final=float(duration))


def _designs(relaxation, thesis_only, log):
    """[(label, design, seconds)]: the input-limited design first (it gets the files), then the thesis's."""
    from tsfuzzy.controllers.examples import U_MAX_TWO_LINK, design_manipulator_gc, design_manipulator_gc_limited

    out = []
    if not thesis_only:
        t = time.perf_counter()
        log(f"designing the 9-rule guaranteed-cost controller with |u| <= {U_MAX_TWO_LINK} N m in the LMIs "
            "(thesis Sec. 3.5.1, Theorem 3.2 + invariant-set input and domain bounds) ...")
        d = design_manipulator_gc_limited()
        out.append(("gc_9rule_limits", d, time.perf_counter() - t))
        log(d.summary())
        b = d.bound
        log(f"  certified on the T-S model: |u| <= {b['u_bound'][0]:.4g} / {b['u_bound'][1]:.4g} N m, |x1| <= "
            f"{b['state_bound']['x1']:.4g}, |x3| <= {b['state_bound']['x3']:.4g} rad (domain pi/2)  "
            f"({out[-1][2]:.1f} s)")
    t = time.perf_counter()
    log(f"designing {'the' if thesis_only else 'also the'} thesis's controller (Theorem 3.2, no input limits) ...")
    d = design_manipulator_gc(relaxation=relaxation)
    out.append(("gc_9rule", d, time.perf_counter() - t))
    log(d.summary() if thesis_only else f"  J0 = {d.bound['value']:.6g}  ({out[-1][2]:.1f} s)")
    return out


def quickstart(out_dir, *, relaxation="tuan", duration=None, fps=30.0, width=480, height=480, thesis_only=False,
               log=print) -> dict:
    """Design (Sec. 3.5.1, with and without the torque limits), roll out on TSFuzzy/TwoLink-v0 with
    eq. 3.54/3.55, write design.json, metrics.json, trajectory.npz, trajectory.png and video.mp4 of
    the first design (the input-limited one unless ``thesis_only``) into ``out_dir``; the other
    design's rollout is measured and printed (``res["others"]``), not written."""
    from tsfuzzy.controllers.evaluation import DesignSource
    from tsfuzzy.envs.config import EpisodeConfig
    from tsfuzzy.envs.testbed import rollout, summary_line
    from tsfuzzy.models.io import atomic_write

    out = Path(out_dir)
    t0 = time.perf_counter()
    designs = _designs(relaxation, thesis_only, log)
    t1 = time.perf_counter()
    cfg = _config(EpisodeConfig, duration)
    (label, des, _), others = designs[0], designs[1:]
    log("rolling out on TSFuzzy/TwoLink-v0 (reference eq. 3.54/3.55, 1 ms physics and control) with video ...")
    res = rollout(cfg, DesignSource(des, label, path=str(out / "design.json")), out_dir=out,
                  video=out / "video.mp4", fps=fps, width=width, height=height,
                  title="9-rule GC (Sec. 3.5.1)" + ("" if thesis_only else ", |u| limits in the LMIs"))
    with atomic_write(out / "design.json") as fh:
        fh.write(dumps_json(des.to_dict(), indent=1))
    res["others"] = {lab: rollout(cfg, DesignSource(d, lab), plot=False)["metrics"] for lab, d, _ in others}
    t2 = time.perf_counter()
    if others:
        log("with the torque limits in the design:")
    log(summary_line(res["metrics"]))
    for lab, met in res["others"].items():
        log("without them (the thesis's design):\n" + summary_line(met))
        log(_compare(res["metrics"], met))
    v = res["video"]
    log(f"  video ({label}): {v['frames']} frames {v['size'][0]}x{v['size'][1]} at {v['fps']:g} fps "
        f"(rendered at {v['frames_per_s']:.0f} frames/s)")
    files = sorted({str(out / "design.json"), str(out / "video.mp4"), *res["files"]})
    log(f"wrote {', '.join(files)} in {t2 - t0:.1f} s")
    res["design"] = des
    res["designs"] = {lab: d for lab, d, _ in designs}
    res["timing"] = {"design_s": t1 - t0, "rollout_s": t2 - t1, "total_s": t2 - t0}
    return res


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    quickstart(args.out, relaxation=args.relaxation, duration=args.t_final, fps=args.fps, width=args.width,
               height=args.height, thesis_only=args.thesis_only)
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
