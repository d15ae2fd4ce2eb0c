#!/usr/bin/env python
"""Benchmark the end-to-end path (thin CLI over envs.benchmark.rollout_benchmark): episodes per
second of a 20 s TSFuzzy/TwoLink-v0 episode at 1 ms physics with the 9-rule PDC policy on one
core, sweep throughput with 1 and 2 workers (scaling ratio), video rendering frames per second
at 480x480; then the vector env (envs.vector) beside the single-env loop and the raw mj_step
loop, the same sweep on Ray with 1 and 2 workers, and a sweep of 64 episodes on the vector
backend against the local one (1 worker): CPU time of the run phase, results.csv compared.  All
figures come from the same run and are printed side by side.

``--base DIR`` (issue 19 item 4): the vector-env rows and the sweep rows of this checkout side by
side with a checkout of the reference code (``git worktree add /tmp/base <commit>``), each in a
fresh interpreter (``PYTHONPATH=DIR``), one after the other, on the same design file::

    python scripts/bench_rollout.py --base /tmp/base [--vector-envs 64] [--sweep-episodes-vector 64]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from tsfuzzy.controllers.cli import load_design, user_errors
from tsfuzzy.envs.cli import run_main


def main(argv=None) -> int:
    from tsfuzzy.controllers.evaluation import DesignSource
    from tsfuzzy.controllers.examples import design_manipulator_gc
    from tsfuzzy.envs.benchmark import rollout_benchmark, rollout_report

    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--design", help="a 9-rule manipulator design file (default: design one, ~2 s)")
    p.add_argument("--t-final", dest="t_final", type=float, default=20.0, help="episode length, s (default 20)")
    p.add_argument("--repeats", type=int, default=3, help="timing rounds, best kept (default 3)")
    p.add_argument("--sweep-episodes", type=int, default=8, help="episodes per sweep timing (default 8)")
    p.add_argument("--frames", type=int, default=60, help="video frames timed (default 60)")
    p.add_argument("--size", type=int, default=480, help="video width and height (default 480)")
    p.add_argument("--vector-envs", default="16,64,128,256", help="vector env sizes N timed (default 16,64,128,256)")
    p.add_argument("--vector-duration", type=float, default=5.0,
                   help="episode length of the vector-env rows, s (default 5; memory grows as N x steps)")
    p.add_argument("--ray-episodes", type=int, default=8, help="episodes per Ray sweep timing (default 8; 0: skip)")
    p.add_argument("--only-new", action="store_true", help="only the vector-env and Ray rows")
    p.add_argument("--sweep-episodes-vector", dest="sweep_vector", type=int, default=64,
                   help="episodes of the vector-vs-local sweep rows (default 64, one batch; 0: skip)")
    p.add_argument("--base", help="a checkout of the reference code: the vector-env and sweep rows side by side "
                   "with it (module docstring)")
    p.add_argument("--json", action="store_true", help=argparse.SUPPRESS)   # --base's worker: one JSON line
    args = p.parse_args(argv)
    log = lambda s: print(s, file=sys.stderr)  # noqa: E731
    if args.design:
        design = load_design(args.design)
    else:
        log("designing the 9-rule guaranteed-cost controller (tanaka_wang relaxation) ...")
        design = design_manipulator_gc(relaxation="tanaka_wang")
    src = DesignSource(design, "gc_9rule")
    sizes = [int(v) for v in args.vector_envs.split(",") if v.strip()]
    if args.json:
        import json

        res = {"vector": vector_benchmark(src, sizes, args.vector_duration, args.repeats, log)}
        if args.sweep_vector > 0:
            res["sweep"] = sweep_benchmark(src, args.sweep_vector, args.vector_duration, log)
        print("RESULT " + json.dumps(res))
        return 0
    if args.base:
        print(versus_report(versus(args, design, log)))
        return 0
    if not args.only_new:
        res = rollout_benchmark(src, duration=args.t_final, repeats=args.repeats,
                                sweep_episodes=args.sweep_episodes, video_frames=args.frames, size=args.size, log=log)
        print(rollout_report(res))
    print(vector_report(vector_benchmark(src, sizes, args.vector_duration, args.repeats, log)))
    if args.sweep_vector > 0:
        print(sweep_report(sweep_benchmark(src, args.sweep_vector, args.vector_duration, log)))
    if args.ray_episodes > 0:
        from tsfuzzy.envs.ray_backend import RayUnavailable

        try:
            print(ray_report(ray_benchmark(src, args.ray_episodes, args.vector_duration, log)))
        except RayUnavailable as exc:          # the rows need the optional extra
            print(f"Ray rows skipped: {exc}")
    return 0


def _cfg(duration):
    from tsfuzzy.envs.config import EpisodeConfig

    # domain=False: every episode lasts its full duration whatever the design does (an exact-minimizer
    # design leaves the operating domain at 0.68 s, and the rows would then time 0.68 s episodes)
    return EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", t_final=duration, domain=False)


def vector_benchmark(src, sizes, duration, repeats, log) -> dict:
    """Per core, 1 ms physics and control, 9-rule PDC: the raw mj_step loop, today's single-env
    episode loop (envs.run_episode) and the vector env (envs.vector.run_episodes, batched PDC) at
    each N, and at N = 64 (or the first N) with per-row policy calls (``batch=False``; before issue
    19 item 4 what the sweep backend "vector" ran, the batched law then differing from the single
    env's by rounding; now both are bit-identical to the single env); best of ``repeats``,
    interleaved, CPU time of this process (the machine is shared)."""
    import time

    import mujoco

    from tsfuzzy.envs.episode import run_episode
    from tsfuzzy.envs.testbed import prepare
    from tsfuzzy.envs.vector import TSFuzzyVectorEnv, run_episodes

    cfg = _cfg(duration)
    env, policy, _, kw = prepare(cfg, src)
    u = env.unwrapped
    n_row = 64 if 64 in sizes else sizes[0]
    best = {"raw": float("inf"), "single": float("inf"), "rows": float("inf"),
            **{f"vec{N}": float("inf") for N in sizes}}
    steps = {}
    diff = {}
    for r in range(repeats):
        log(f"vector rows: round {r + 1}/{repeats} ...")
        u.reset(seed=0)
        t = time.process_time()
        for _ in range(u.max_steps):
            mujoco.mj_step(u.model, u.data)
        best["raw"] = min(best["raw"], time.process_time() - t)
        t = time.process_time()
        tr = run_episode(env, policy, seed=0)
        best["single"] = min(best["single"], time.process_time() - t)
        steps["single"] = tr["steps"]
        for N in sizes:
            venv = TSFuzzyVectorEnv(cfg.env_id, N, **kw)
            t = time.process_time()
            _, trs = run_episodes(venv, None, src, seeds=[0] * N)
            best[f"vec{N}"] = min(best[f"vec{N}"], (time.process_time() - t) / N)
            steps[f"vec{N}"] = trs[0]["steps"]
            same = trs[0]["x"].shape == tr["x"].shape
            diff["batched"] = float(np.max(np.abs(trs[0]["x"] - tr["x"]))) if same else None
            venv.close()
        venv = TSFuzzyVectorEnv(cfg.env_id, n_row, **kw)
        t = time.process_time()
        _, trs = run_episodes(venv, None, src, seeds=[0] * n_row, batch=False)
        best["rows"] = min(best["rows"], (time.process_time() - t) / n_row)
        diff["rows"] = bool(np.array_equal(trs[0]["x"], tr["x"]) and np.array_equal(trs[0]["u"], tr["u"]))
        venv.close()
    env.close()
    return {"duration": duration, "steps": steps, "best": best, "sizes": sizes, "n_rows": n_row, "diff": diff,
            "physics_dt": u.physics_dt, "control_dt": u.control_dt}


def vector_report(res) -> str:
    b, d = res["best"], res["duration"]
    L = [f"vector env vs single-env loop: TSFuzzy/TwoLink-v0 thesis_3.5.1 (domain off), 9-rule PDC, {d:g} s at "
         f"{res['physics_dt'] * 1e3:g} ms physics / {res['control_dt'] * 1e3:g} ms control, CPU s per episode "
         "(best of rounds), one core",
         f"{'loop':44s} {'s/episode':>10s} {'episodes/s':>11s} {'vs single':>10s} {'vs raw':>8s}"]

    def row(name, s):
        L.append(f"{name:44s} {s:10.4f} {1 / s:11.2f} {b['single'] / s:10.2f} {s / b['raw']:8.2f}")

    row("raw mj_step loop (no env, no policy)", b["raw"])
    row("single env + run_episode (today)", b["single"])
    for N in res["sizes"]:
        row(f"vector env N={N} + run_episodes, batched PDC", b[f"vec{N}"])
    row(f"vector env N={res['n_rows']}, per-row policy calls", b["rows"])
    d = res["diff"]
    L.append(f"(vs single: speed-up over today's loop; vs raw: times the raw mj_step floor; episode 0 against the "
             f"single env: batched PDC max |x - x_single| = {d['batched']:.2g} (0: the one law, bit for bit), "
             f"per-row calls bit-identical: {d['rows']})")
    return "\n".join(L)


def sweep_benchmark(src, episodes, duration, log) -> dict:
    """A sweep of ``episodes`` episodes (link masses 0.95 .. 1.05, ``duration`` s each) on the
    local backend with 1 worker (the single-env loop, in this process) and on the vector backend
    (one batch of up to 64): CPU time and wall time of the run phase (``envs.sweep._run_on``: the
    episodes, their envs and metrics; the margins prepared before it are the same for both), and
    whether results.csv is byte-identical."""
    import importlib
    import tempfile
    import time

    from tsfuzzy.envs.sweep import sweep

    mod = importlib.import_module("tsfuzzy.envs.sweep")
    run_on = mod._run_on
    cpu = []

    def timed(*a, **k):                    # the run phase's CPU time (every backend here runs in-process)
        t = time.process_time()
        try:
            return run_on(*a, **k)
        finally:
            cpu.append(time.process_time() - t)

    cfg = _cfg(duration)
    out = {}
    mod._run_on = timed
    try:
        with tempfile.TemporaryDirectory() as tmp:
            for backend in ("vector", "local"):
                log(f"sweep of {episodes} episodes, backend {backend} (1 worker) ...")
                res = sweep(cfg, [src], [f"mass=0.95:1.05:{episodes}"], out_dir=Path(tmp) / backend, workers=1,
                            progress=False, backend=backend)
                out[backend] = {"cpu_s": cpu[-1], "run_s": res["run_s"],
                                "csv": (Path(tmp) / backend / "results.csv").read_text()}
    finally:
        mod._run_on = run_on
    same = out["vector"]["csv"] == out["local"]["csv"]
    return {"episodes": episodes, "duration": duration, "identical": same,
            **{b: {k: v for k, v in r.items() if k != "csv"} for b, r in out.items()}}


def sweep_report(res) -> str:
    lo, ve = res["local"], res["vector"]
    return "\n".join([
        f"sweep of {res['episodes']} episodes ({res['duration']:g} s, 9-rule PDC): run phase, local backend (1 worker, "
        "the single-env loop) vs vector backend",
        f"{'backend':10s} {'CPU s':>8s} {'wall s':>8s} {'episodes/CPU s':>15s}",
        f"{'local':10s} {lo['cpu_s']:8.2f} {lo['run_s']:8.2f} {res['episodes'] / lo['cpu_s']:15.2f}",
        f"{'vector':10s} {ve['cpu_s']:8.2f} {ve['run_s']:8.2f} {res['episodes'] / ve['cpu_s']:15.2f}",
        f"vector vs local: {lo['cpu_s'] / ve['cpu_s']:.2f}x (CPU), {lo['run_s'] / ve['run_s']:.2f}x (wall); "
        f"results.csv byte-identical: {res['identical']}"])


def versus(args, design, log) -> dict:
    """The vector-env and sweep rows of the reference checkout ``args.base`` and of this one, each
    in a fresh interpreter on the same design file, one after the other."""
    import json
    import os
    import subprocess
    import tempfile

    ours = str(Path(__file__).resolve().parents[1])
    if not (Path(args.base) / "envs" / "vector").is_dir():
        raise ValueError(f"--base {args.base!r} is no checkout of the project with a vector env (no envs/vector)")
    res = {}
    with tempfile.TemporaryDirectory() as tmp:
        dfile = design.save(Path(tmp) / "gc_9rule.json")
        for name, root in (("base", args.base), ("ours", ours)):
            log(f"{name}: {root} ...")
            cmd = [sys.executable, str(Path(__file__).resolve()), "--only-new", "--json", "--design", str(dfile),
                   "--vector-envs", args.vector_envs, "--vector-duration", str(args.vector_duration),
                   "--repeats", str(args.repeats), "--sweep-episodes-vector", str(args.sweep_vector)]
            env = {**os.environ, "PYTHONPATH": root, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "osmesa")}
            out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=root)
            lines = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT ")]
            if not lines:
                raise RuntimeError(f"{name} run failed: {(out.stderr.strip().splitlines() or ['no output'])[-1]}")
            res[name] = json.loads(lines[-1][7:])
    return res


def versus_report(res) -> str:
    b, o = res["base"]["vector"], res["ours"]["vector"]
    L = [f"vector env and sweeps, reference checkout (base) vs this one (ours), each in a fresh interpreter: "
         f"TwoLink-v0 thesis_3.5.1 (domain off), 9-rule PDC, {o['duration']:g} s at {o['physics_dt'] * 1e3:g} ms, "
         "CPU s per episode (best of rounds), one core",
         f"{'loop':46s} {'base s/ep':>10s} {'ours s/ep':>10s} {'base x raw':>10s} {'ours x raw':>10s}"]

    def row(name, key):
        L.append(f"{name:46s} {b['best'][key]:10.4f} {o['best'][key]:10.4f} {b['best'][key] / b['best']['raw']:10.2f} "
                 f"{o['best'][key] / o['best']['raw']:10.2f}")

    row("raw mj_step loop (no env, no policy)", "raw")
    row("single env + run_episode", "single")
    for N in o["sizes"]:
        row(f"vector env N={N}, batched PDC", f"vec{N}")
    row(f"vector env N={o['n_rows']}, per-row policy calls", "rows")
    L.append(f"(episode 0 against the single env: base batched max |x - x_single| = {b['diff']['batched']:.2g}, "
             f"ours {o['diff']['batched']:.2g}; per-row calls bit-identical: base {b['diff']['rows']}, "
             f"ours {o['diff']['rows']})")
    if "sweep" in res["ours"] and "sweep" in res["base"]:
        sb, so = res["base"]["sweep"], res["ours"]["sweep"]
        L.append(f"sweep of {so['episodes']} episodes, run phase CPU s: {'base':>8s} {'ours':>8s}")
        L.append(f"  {'local backend, 1 worker (single-env loop)':44s} {sb['local']['cpu_s']:8.2f} "
                 f"{so['local']['cpu_s']:8.2f}")
        L.append(f"  {'vector backend':44s} {sb['vector']['cpu_s']:8.2f} {so['vector']['cpu_s']:8.2f}")
        L.append(f"  {'vector vs local (same code)':44s} {sb['local']['cpu_s'] / sb['vector']['cpu_s']:7.2f}x "
                 f"{so['local']['cpu_s'] / so['vector']['cpu_s']:7.2f}x")
        L.append(f"  {'ours vector vs base local':44s} {'':8s} {sb['local']['cpu_s'] / so['vector']['cpu_s']:7.2f}x")
        L.append(f"  results.csv vector == local byte for byte: base {sb['identical']}, ours {so['identical']}")
    return "\n".join(L)


def ray_benchmark(src, episodes, duration, log) -> dict:
    """The same small sweep on the local backend and on a local Ray with 1 and 2 workers, and on
    the vector backend (lockstep batches in this process)."""
    import tempfile
    import time

    from tsfuzzy.envs.ray_backend import require_ray
    from tsfuzzy.envs.sweep import sweep

    ray = require_ray()
    cfg = _cfg(duration)
    out = {}
    t = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    ray_start = time.perf_counter() - t
    with tempfile.TemporaryDirectory() as tmp:
        log("warming up Ray's workers (imports) ...")
        sweep(cfg, [src], ["mass=1.0,1.01"], out_dir=Path(tmp) / "warm", workers=2, progress=False, backend="ray")
        for backend, w in (("local", 1), ("local", 2), ("ray", 1), ("ray", 2), ("vector", 1)):
            log(f"sweep of {episodes} episodes, backend {backend}, {w} worker(s) ...")
            t = time.perf_counter()
            res = sweep(cfg, [src], [f"mass=0.95:1.05:{episodes}"], out_dir=Path(tmp) / f"{backend}{w}", workers=w,
                        progress=False, backend=backend)
            out[(backend, w)] = {"run_s": res["run_s"], "wall_s": time.perf_counter() - t,
                                 "eps": episodes / res["run_s"],
                                 "csv": (Path(tmp) / f"{backend}{w}" / "results.csv").read_bytes()}
    ray.shutdown()
    same = len({v["csv"] for v in out.values()}) == 1
    return {"episodes": episodes, "rows": out, "identical": same, "ray_start_s": ray_start}


def ray_report(res) -> str:
    r = res["rows"]
    L = [f"sweep of {res['episodes']} episodes (rollout + metrics + certificate): local processes vs Ray "
         f"(a local 2-CPU Ray started once, {res['ray_start_s']:.1f} s, workers warmed up) vs the vector env",
         f"{'backend':10s} {'workers':>7s} {'episodes/s':>11s} {'run s':>7s} "
         f"{'total s':>8s}"]
    for (b, w), v in r.items():
        L.append(f"{b:10s} {w:7d} {v['eps']:11.3f} {v['run_s']:7.2f} {v['wall_s']:8.2f}")
    L.append(f"scaling 2/1 workers: local {r[('local', 2)]['eps'] / r[('local', 1)]['eps']:.2f}, "
             f"ray {r[('ray', 2)]['eps'] / r[('ray', 1)]['eps']:.2f} (ideal 2.00 on 2 free cores); results.csv "
             f"identical across all {len(r)}: {res['identical']}")
    return "\n".join(L)


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
