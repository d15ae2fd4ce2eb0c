"""Throughput measurements behind ``scripts/bench_env.py`` and ``scripts/bench_rollout.py``
(not timed tests).

Each figure is the minimum over several rounds in which all loops run in turn (so that load
from other processes affects them alike); render throughput is one run of ``frames`` frames.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from pathlib import Path
from typing import Any, Mapping

import gymnasium as gym
import mujoco
import numpy as np

#: A time-varying schedule for each plant (the seeds' where they have one).
SCHEDULES = {
    "cartpole": "thesis_2.5.1",
    "two_link": "thesis_5.7.1",
    "tora": {"proof_mass": lambda t: 0.2 + 0.02 * np.sin(3.0 * t)},
    "flexjoint": {"pendulum": lambda t: 1.0 + 0.1 * np.sin(3.0 * t)},
}


def _loop_raw(model: mujoco.MjModel, data: mujoco.MjData, n: int):
    """A bare Python loop of ``n`` single ``mj_step`` calls."""
    step = mujoco.mj_step

    def loop():
        for _ in range(n):
            step(model, data)

    return loop


def _loop_env(env: gym.Env, n: int):
    """``n`` calls of ``env.step`` with a zero action, resetting at episode ends."""
    a = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    env.reset(seed=0)

    def loop():
        for _ in range(n):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()

    return loop


def time_interleaved(loops: dict[str, tuple[Any, int]], repeats: int) -> dict[str, float]:
    """Seconds per call of each loop: the minimum over ``repeats`` rounds, the loops run in turn
    within each round so that machine load affects all of them alike."""
    best = {k: float("inf") for k in loops}
    for _ in range(repeats):
        for k, (fn, n) in loops.items():
            t0 = time.perf_counter()
            fn()
            best[k] = min(best[k], (time.perf_counter() - t0) / n)
    return best


def render_fps(env: gym.Env, frames: int = 30) -> float:
    """Off-screen frames per second of ``env.render()``."""
    env.reset(seed=0)
    env.render()  # creates the GL context
    t0 = time.perf_counter()
    for _ in range(frames):
        env.render()
    return frames / (time.perf_counter() - t0)


def run(env_id: str = "TSFuzzy/CartPole-v0", n: int = 20000, repeats: int = 7, frames: int = 30,
        size: int = 480) -> dict[str, float]:
    """Measure everything the benchmark prints; returns a dict of figures (seconds per call)."""
    from tsfuzzy import envs  # noqa: F401  (registration)

    env = gym.make(env_id)
    u = env.unwrapped
    fs = u.frame_skip
    res: dict[str, float] = {"frame_skip": fs, "physics_dt": u.physics_dt, "control_dt": u.control_dt}
    delayed = gym.make(env_id, delay=0.030, perturbation=SCHEDULES[u.plant.name])
    fs1 = gym.make(env_id, control_dt=u.physics_dt)
    ip = gym.make("InvertedPendulum-v5")
    res["ip_frame_skip"] = ip.unwrapped.frame_skip
    res["ip_dt"] = ip.unwrapped.dt
    n_env = max(1, n // fs)
    loops = {
        "raw_step": (_loop_raw(u.model, mujoco.MjData(u.model), n), n),
        "env_step": (_loop_env(env, n_env), n_env),
        "env_step_delay_sched": (_loop_env(delayed, n_env), n_env),
        "env_step_fs1": (_loop_env(fs1, n), n),
        "ip_step": (_loop_env(ip, n // 2), n // 2),
    }
    res.update(time_interleaved(loops, repeats))
    for e in (env, delayed, fs1, ip):
        e.close()
    env = gym.make(env_id, render_mode="rgb_array", width=size, height=size)
    res["render_fps"] = render_fps(env, frames)
    env.close()
    return res


def report(res: dict[str, float], env_id: str, size: int = 480) -> str:
    """Side-by-side table of :func:`run`'s figures with the ratios and the targets."""
    fs = int(res["frame_skip"])
    us = 1e6
    raw = res["raw_step"]
    lines = [
        f"{env_id}: physics {res['physics_dt'] * 1e3:g} ms, control {res['control_dt'] * 1e3:g} ms "
        f"({fs} physics steps per env.step)",
        f"{'what':48s} {'us/call':>9s} {'us/physics step':>16s} {'x raw':>7s} {'calls/s':>10s}",
    ]

    def row(name, sec, steps):
        lines.append(f"{name:48s} {sec * us:9.2f} {sec / steps * us:16.2f} {sec / steps / raw:7.2f} {1 / sec:10.0f}")

    row("raw mj_step loop (same model)", raw, 1)
    row("env.step, zero action", res["env_step"], fs)
    row("env.step, 30 ms delay + time-varying masses", res["env_step_delay_sched"], fs)
    row("env.step, control_dt = physics_dt", res["env_step_fs1"], 1)
    ip_fs = int(res["ip_frame_skip"])
    ip_label = f"InvertedPendulum-v5 step (RK4, {ip_fs} x {format(res['ip_dt'] / ip_fs * 1e3, 'g')} ms)"
    lines.append(
        f"{ip_label:48s} "
        f"{res['ip_step'] * us:9.2f} {res['ip_step'] / ip_fs * us:16.2f} {'':>7s} {1 / res['ip_step']:10.0f}"
    )
    lines.append(f"render {size}x{size} (rgb_array, off-screen): {res['render_fps']:.1f} frames/s")
    r_raw = res["env_step"] / (fs * raw)
    r_ip = res["env_step"] / res["ip_step"]
    lines.append(
        f"ratios: env.step / ({fs} raw steps) = {r_raw:.2f} (target <= 2: {'ok' if r_raw <= 2 else 'MISSED'}); "
        f"env.step / InvertedPendulum-v5 step = {r_ip:.2f} (target <= 1: {'ok' if r_ip <= 1 else 'MISSED'})"
    )
    r_raw_d = res["env_step_delay_sched"] / (fs * raw)
    lines.append(f"        with delay + schedule: env.step / ({fs} raw steps) = {r_raw_d:.2f}; "
                 f"/ InvertedPendulum-v5 step = {res['env_step_delay_sched'] / res['ip_step']:.2f}")
    sim_ours = res["env_step"] / res["control_dt"]
    sim_ip = res["ip_step"] / res["ip_dt"]
    lines.append(f"wall time per simulated second: ours {sim_ours * 1e3:.2f} ms (1 ms physics), "
                 f"InvertedPendulum-v5 {sim_ip * 1e3:.2f} ms ({res['ip_dt'] / ip_fs * 1e3:g} ms RK4 physics)")
    return "\n".join(lines)


# =============================================================================== rollouts
class _Replay:
    """Replays recorded actions (row k+1 at call k)."""

    def __init__(self, actions):
        self.a = [np.array(r) for r in actions[1:]]
        self.k = 0

    def __call__(self, obs):
        a = self.a[self.k]
        self.k += 1
        return a


def rollout_benchmark(source, *, duration: float = 20.0, repeats: int = 3, sweep_episodes: int = 8,
                      video_frames: int = 60, size: int = 480, log=None) -> dict[str, Any]:
    """Throughput figures behind ``scripts/bench_rollout.py`` (all measured in this one call) for a
    9-rule manipulator policy ``source`` (a :class:`envs.testbed.Source`).

    The function runs longer than 80 lines because it is one measurement protocol whose parts
    must share the warm env and the same source; each block is one figure.

    * episodes/s of a ``duration`` s episode at 1 ms physics = 1 ms control with the 9-rule PDC
      policy on TSFuzzy/TwoLink-v0 (thesis_3.5.1 set-up), one core: the loop alone, the loop with
      a zero policy (the env's share), and loop + metrics + certificate (best of ``repeats``);
    * sweep throughput (``sweep_episodes`` such episodes) with 1 and 2 workers and their ratio;
    * video frames/s at ``size`` x ``size``: render only (fast and full quality) and the
      recorder's render + overlay + H.264 encode.
    """
    from .config import EpisodeConfig, env_kwargs, make_env, plant_info
    from .episode import run_episode
    from .sweep import sweep
    from .testbed import measure, prepare
    from .video import VideoRecorder

    say = log or (lambda *_: None)
    src = source
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", t_final=duration)
    env, policy, _, _ = prepare(cfg, src)
    res: dict[str, Any] = {"duration": duration, "physics_dt": env.unwrapped.physics_dt,
                           "control_dt": env.unwrapped.control_dt, "steps": env.unwrapped.max_steps}
    best = {"loop": math.inf, "zero": math.inf, "full": math.inf}
    say(f"timing {repeats} x 3 episodes of {duration:g} s ...")
    for _ in range(repeats):
        t0 = time.perf_counter()
        traj = run_episode(env, policy, seed=0)
        t1 = time.perf_counter()
        measure(traj, env, src)
        t2 = time.perf_counter()
        replay = _Replay(traj["u_raw"])  # the same actions without the policy: the env's share
        t2 = time.perf_counter()
        run_episode(env, replay, seed=0)
        t3 = time.perf_counter()
        best["loop"] = min(best["loop"], t1 - t0)
        best["full"] = min(best["full"], t2 - t0)
        best["zero"] = min(best["zero"], t3 - t2)
    env.close()
    res.update({f"episode_s_{k}": v for k, v in best.items()})
    res["policy_call_us"] = (best["loop"] - best["zero"]) / res["steps"] * 1e6
    with tempfile.TemporaryDirectory() as tmp:
        for w in (1, 2):
            say(f"sweep of {sweep_episodes} episodes with {w} worker(s) ...")
            k = max(1, sweep_episodes // 2)
            out = sweep(cfg, [src], [f"mass=0.95:1.05:{k}"], out_dir=Path(tmp) / f"w{w}",
                        episodes=max(1, sweep_episodes // k), workers=w, progress=False)
            n = out["summary"]["timing"]["episodes"]
            res[f"sweep_{w}_episodes"] = n
            res[f"sweep_{w}_wall_s"] = out["wall_s"]
            res[f"sweep_{w}_run_s"] = out["run_s"]
            res[f"sweep_{w}_eps"] = n / out["run_s"]
    res["sweep_scaling"] = res["sweep_2_eps"] / res["sweep_1_eps"]
    say(f"video: {video_frames} frames at {size}x{size} ...")
    for q in ("fast", "full"):
        kw = env_kwargs(cfg, defaults=src.defaults(plant_info(cfg.env_id)["n_x"]))
        e = make_env(cfg.env_id, kw, render_mode="rgb_array", width=size, height=size, render_quality=q)
        u = e.unwrapped
        u.reset(seed=0)
        u.render()
        a = np.zeros(u.n_u)
        t0 = time.perf_counter()
        for _ in range(video_frames):
            u.step(a)
            u.render()
        res[f"render_fps_{q}"] = video_frames / (time.perf_counter() - t0)
        e.close()
    with tempfile.TemporaryDirectory() as tmp:
        fps = 30.0
        vcfg = dataclasses.replace(cfg, t_final=(video_frames - 1) / fps)
        env, policy, _, _ = prepare(vcfg, src, video={"width": size, "height": size})
        rec = VideoRecorder(env, Path(tmp) / "bench.mp4", fps=fps, title="bench")
        t0 = time.perf_counter()
        run_episode(env, policy, seed=0, recorder=rec)
        rec.close()
        wall = time.perf_counter() - t0
        env.close()
        res["video_frames"] = rec.n_frames
        res["video_fps_recorder"] = rec.fps_rendered
        res["video_fps_wall"] = rec.n_frames / wall
    return res


def rollout_report(res: Mapping[str, Any]) -> str:
    """The figures of :func:`rollout_benchmark` side by side."""
    d = res["duration"]
    L = [f"TSFuzzy/TwoLink-v0, 9-rule PDC (guaranteed cost, Sec. 3.5.1), {d:g} s episodes, "
         f"physics {res['physics_dt'] * 1e3:g} ms, control {res['control_dt'] * 1e3:g} ms ({res['steps']} steps)",
         f"{'what':64s} {'s/episode':>10s} {'episodes/s':>11s} {'x real time':>11s}"]

    def row(name, s):
        L.append(f"{name:64s} {s:10.3f} {1 / s:11.3f} {d / s:11.1f}")

    row("episode loop replaying the actions (env + recording), 1 core", res["episode_s_zero"])
    row("episode loop, 9-rule PDC policy, 1 core", res["episode_s_loop"])
    row("episode + metrics + certificate, 1 core", res["episode_s_full"])
    L.append(f"PDC policy call: {res['policy_call_us']:.1f} us per step (PDC loop minus replay loop)")
    L.append(f"{'sweep (rollout + metrics + certificate per episode)':46s} {'episodes':>9s} {'episodes/s':>11s} "
             f"{'run s':>7s} {'total s':>8s}")
    for w in (1, 2):
        L.append(f"{'  ' + str(w) + ' worker(s)':46s} {res[f'sweep_{w}_episodes']:9d} {res[f'sweep_{w}_eps']:11.3f} "
                 f"{res[f'sweep_{w}_run_s']:7.2f} {res[f'sweep_{w}_wall_s']:8.2f}")
    L.append("  (episodes/s over the episode phase; total adds set-up, grid validation, CSV, summary, heat map)")
    L.append(f"sweep scaling 2 workers / 1 worker: {res['sweep_scaling']:.2f} (ideal 2.00 on 2 free cores)")
    L.append(f"video 480x480: render only {res['render_fps_fast']:.1f} frames/s (fast quality), "
             f"{res['render_fps_full']:.1f} frames/s (full: shadows, reflections, 4x multisampling)")
    L.append(f"video recorder (render + text overlay + H.264 encode + physics): {res['video_fps_recorder']:.1f} "
             f"frames/s, {res['video_fps_wall']:.1f} frames/s wall ({res['video_frames']} frames)")
    return "\n".join(L)
