"""Throughput measurements behind ``scripts/bench_env.py`` (not a timed test).

Each figure is the minimum over several rounds in which all loops run in turn (so that load
from other processes affects them alike); render throughput is one run of ``frames`` frames.
"""

from __future__ import annotations

import time
from typing import Any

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
    import envs  # noqa: F401  (registration)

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
    lines.append(
        f"{'InvertedPendulum-v5 step (RK4, ' + str(ip_fs) + ' x ' + format(res['ip_dt'] / ip_fs * 1e3, 'g') + ' ms)':48s} "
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
