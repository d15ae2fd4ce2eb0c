#!/usr/bin/env python
"""The first command on a fresh machine: a certified tracking controller on MuJoCo, headless.

    python scripts/quickstart.py [--out runs/quickstart]

The task is thesis Sec. 3.5.1: the two-link arm (both links upright, open-loop unstable) follows
the reference model of eq. 3.54/3.55 for 30 s under its torque limits |u| <= 25 / 15 N m
(TSFuzzy/TwoLink-v0, 1 ms physics and control).

1. designs the certified tracking controller (``controllers.examples.design_manipulator_certified``,
   an addition to the thesis): a two-degree-of-freedom PDC law u = sat(sum mu_j K_j e + u_ff)
   with the model-matching feed-forward u_ff of a 25-rule T-S model of the arm's own equations,
   certified by the generalized sector condition (saturation allowed) with a model mismatch of up
   to 1.6 N m per joint (``controllers.lmi.saturated_tracking``);
2. computes the largest certified region along the thesis's initial error e(0) = x(0) - x_r(0)
   = (1, 0, -1, 0) rad: no certificate of this kind contains it (the feed-forward alone needs
   19.9 of the 25 N m), so the design contains s e(0), s the largest certified scale (printed),
   and the run starts inside, at x_r(0) + s e(0) / 2;
3. runs it on MuJoCo and writes design.json, metrics.json, trajectory.npz, trajectory.png and
   video.mp4 into the folder; tracking verdict: the joint-angle error after the transient
   (t >= 7.5 s) against 0.01 rad; certificate: applies (every hypothesis measured on the run
   holds) and holds (the funnel V(e(t)) <= v(t)); metrics.json carries the verdict
   (``verdict``) and the comparison runs' (``comparison``);
4. runs the same design with the link-2 mass x 1.2 and a 10 ms actuator delay, the thesis's own
   design (Theorem 3.2, no input limits), and the computed-torque and LQR + feed-forward
   baselines, and prints them beside it (error, peak torque, saturated steps, certificate).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import run_main
from tsfuzzy.models.ts_model import dumps_json

#: the verdict "tracks": the joint-angle error after the transient below this (rad)
TRACK_TOL = 0.01
#: the joint angles of the two-link state x = (q1, q1', q2, q2')
ANGLES = (0, 2)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/quickstart", metavar="DIR", help="output folder (default runs/quickstart)")
    p.add_argument("--t-final", dest="t_final", type=float,
                   help="episode length, s (default 30, as in the thesis)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    p.add_argument("--width", type=int, default=480, help="video width (default 480)")
    p.add_argument("--height", type=int, default=480, help="video height (default 480)")
    p.add_argument("--no-comparison", action="store_true",
                   help="only the certified design's nominal run (no perturbed run, thesis design or baselines)")
    return p


def angle_error(met) -> float | None:
    """max over t >= transient of the joint-angle errors |q_i - q_r,i| (rad)."""
    per = met.get("error_after_transient_per_state")
    return None if per is None else float(max(per[i] for i in ANGLES))


def verdict(met) -> dict:
    """tracks / certificate applies / holds / saturated steps / broken hypotheses of one run."""
    c = met["certificate"]
    err = angle_error(met)
    return {"tracks": err is not None and not met["diverged"] and err <= TRACK_TOL, "angle_error": err,
            "tolerance": TRACK_TOL, "transient": met.get("transient"), "applies": bool(c["applies"]),
            "holds": c["holds"], "saturated_steps": int(met["saturated_steps"]), "broken": list(c["reasons"])}


def verdict_line(v) -> str:
    err = "n/a" if v["angle_error"] is None else f"{v['angle_error']:.3g} rad"
    cert = ("certificate applies and holds" if v["applies"] and v["holds"] else
            f"certificate {'applies' if v['applies'] else 'does not apply'}, "
            f"{ {True: 'holds', False: 'FAILS', None: 'not measured'}[v['holds']] }")
    s = (f"{'tracks' if v['tracks'] else 'does NOT track'} (joint-angle error after {v['transient']:g} s: {err}, "
         f"tolerance {v['tolerance']:g} rad); {cert}; saturated in {v['saturated_steps']} steps")
    if v["broken"]:
        s += "; broken: " + "; ".join(v["broken"])
    return s


def _row(met) -> dict:
    """What the comparison keeps of a run: its verdict, peak torques and certificate."""
    c = met["certificate"]
    return {**verdict(met), "max_abs_u_per_input": met.get("max_abs_u_per_input"),
            "certificate": {k: c.get(k) for k in ("kind", "bound", "measured", "holds", "applies", "reasons")}}


def _table(rows) -> str:
    head = f"  {'run':44s} {'angle err (rad)':>15s} {'max|u1|,|u2| (N m)':>19s} {'sat. steps':>10s}  certificate"
    lines = [head]
    for label, met in rows:
        c = met["certificate"]
        err = angle_error(met)
        mu = met.get("max_abs_u_per_input") or [met["max_abs_u"]]
        cert = ("none" if c["kind"] == "none" else
                f"{c['kind']}: {'applies' if c['applies'] else 'n/a'}, "
                f"{ {True: 'holds', False: 'fails', None: '?'}[c['holds']] }")
        lines.append(f"  {label:44s} {('n/a' if err is None else f'{err:.3g}'):>15s} "
                     f"{', '.join(f'{v:.1f}' for v in mu):>19s} {met['saturated_steps']:>10d}  {cert}")
    return "\n".join(lines)


def _config(t_final, x0, **kw):
    from tsfuzzy.envs.config import EpisodeConfig

    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", x0=[float(v) for v in x0], **kw)
    if t_final is not None:
        cfg.t_final = float(t_final)
    return cfg


def _start(log):
    """(x(0) of the run, x(0) the design contains, region scale, time): the largest certified region
    along the thesis's e(0) reaches s e(0); the design contains s e(0) and the run starts at half
    of it (V(e(0)) <= 1/4: room for what the actuator delay's dead time adds)."""
    from tsfuzzy.controllers.examples import X_R0_351, design_manipulator_certified

    t = time.perf_counter()
    xr0 = np.array(X_R0_351)
    x0_thesis = np.array([0.5, 0.0, -0.5, 0.0])
    e0 = x0_thesis - xr0
    reg = design_manipulator_certified(x0=x0_thesis, objective="region")
    s = reg.bound["region_scale"]
    x0 = xr0 + 0.5 * s * e0
    x0_design = xr0 + s * e0
    log(f"  the thesis's x(0) = {x0_thesis.tolist()} starts 1 rad from x_r(0): outside every certificate of this kind "
        f"(the largest certified region along e(0) reaches {s:.4g} e(0), |e1| = {s:.3g} rad; the feed-forward alone "
        f"needs {reg.bound['u_ff_max'][0]:.1f} of 25 N m, so the feedback cannot hold the ~19 N m of gravity "
        f"difference at |e1| = 1 rad); the run starts inside it at x_r(0) + {0.5 * s:.3g} e(0)")
    return x0, x0_design, s, time.perf_counter() - t


def _comparison(cfg_of, x0, des, t_final, log):
    """[(label, metrics)]: the perturbed run, the thesis's design and the baselines."""
    from tsfuzzy.controllers.evaluation import DesignSource, load_source
    from tsfuzzy.controllers.examples import design_manipulator_gc
    from tsfuzzy.envs.testbed import rollout

    hold = des.model.holding_input(x0, des.model.memberships(x0))
    rows = []
    pert = cfg_of(t_final, x0, mass_scale={"link2": 1.2}, extra={"delay": {"tau": 0.01, "history": hold.tolist()}})
    log("  the same design with the link-2 mass x 1.2 and a 10 ms actuator delay (before t = 0 the actuators "
        "hold x(0) with the model's holding torque) ...")
    rows.append(("certified, link-2 mass x1.2, 10 ms delay", rollout(pert, DesignSource(des, "certified"),
                                                                       plot=False)["metrics"]))
    log("  the thesis's design (Theorem 3.2, no input limits, from the thesis's x(0)) ...")
    gc = design_manipulator_gc()
    rows.append(("thesis Thm 3.2 (from the thesis's x(0))",
                 rollout(cfg_of(t_final, [0.5, 0.0, -0.5, 0.0]), DesignSource(gc, "thesis"), plot=False)["metrics"]))
    for name in ("computed-torque", "lqr-ff"):
        src = load_source(name, ff_model=des.model) if name == "lqr-ff" else load_source(name)
        rows.append((f"baseline {name}", rollout(cfg_of(t_final, x0), src, plot=False)["metrics"]))
    return rows


def quickstart(out_dir, *, t_final=None, fps=30.0, width=480, height=480, comparison=True, log=print) -> dict:
    """Design, roll out with video, compare (module docstring); returns the run, its verdict and the
    comparison rows."""
    from tsfuzzy.controllers.evaluation import DesignSource
    from tsfuzzy.controllers.examples import design_manipulator_certified
    from tsfuzzy.envs.testbed import rollout
    from tsfuzzy.models.io import atomic_write, to_jsonable

    out = Path(out_dir)
    t0 = time.perf_counter()
    log("designing the certified tracking controller (thesis Sec. 3.5.1 task, |u| <= 25 / 15 N m; two-DOF PDC on a "
        "25-rule T-S model of the arm's equations, saturation allowed by the generalized sector condition) ...")
    x0, x0_design, scale, _ = _start(log)
    des = design_manipulator_certified(x0=x0_design)
    b = des.bound
    log(des.summary())
    eb, uff, u0 = b["error_bound"], b["u_ff_max"], b["u0"]
    log(f"  certified on the run's hypotheses: |q_i - q_r,i| <= {eb[0]:.3g} / {eb[2]:.3g} rad, "
        f"feed-forward <= {uff[0]:.1f} / {uff[1]:.1f} N m ({u0[0]:.1f} / {u0[1]:.1f} left "
        f"for feedback), model mismatch absorbed: {b['mismatch'][0]:g} N m per joint")
    t1 = time.perf_counter()
    cfg = _config(t_final, x0)
    log("rolling out on TSFuzzy/TwoLink-v0 (reference eq. 3.54/3.55, 1 ms physics and control) with video ...")
    res = rollout(cfg, DesignSource(des, "certified", path=str(out / "design.json")), out_dir=out,
                  video=out / "video.mp4", fps=fps, width=width, height=height,
                  title="certified two-DOF PDC (Sec. 3.5.1 task, 25/15 N m)")
    with atomic_write(out / "design.json") as fh:
        fh.write(dumps_json(des.to_dict(), indent=1))
    v = verdict(res["metrics"])
    log("certified design, nominal arm: " + verdict_line(v))
    rows = [("certified (nominal arm)", res["metrics"])]
    if comparison:
        log("comparison runs ...")
        rows += _comparison(_config, x0, des, t_final, log)
        pv = verdict(rows[1][1])
        log("certified design, link-2 mass x1.2 and 10 ms delay: " + verdict_line(pv))
    t2 = time.perf_counter()
    doc = dict(res["metrics"], verdict=v, region_scale=scale,
               comparison={label: _row(met) for label, met in rows[1:]})
    with atomic_write(out / "metrics.json") as fh:      # the run's metrics with the verdicts beside
        fh.write(dumps_json(to_jsonable(doc), indent=1))
    log(_table(rows))
    vid = res["video"]
    log(f"  video: {vid['frames']} frames {vid['size'][0]}x{vid['size'][1]} at {vid['fps']:g} fps")
    files = sorted({str(out / "design.json"), str(out / "video.mp4"), *res["files"]})
    log(f"wrote {', '.join(files)} in {t2 - t0:.1f} s")
    return {"design": des, "metrics": res["metrics"], "verdict": v, "rows": rows, "region_scale": scale, "x0": x0,
            "files": files, "video": vid, "timing": {"design_s": t1 - t0, "runs_s": t2 - t1, "total_s": t2 - t0}}


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    quickstart(args.out, t_final=args.t_final, fps=args.fps, width=args.width, height=args.height,
               comparison=not args.no_comparison)
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
