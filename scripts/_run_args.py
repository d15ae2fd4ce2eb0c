"""Command-line flags shared by rollout.py, video.py and evaluate.py (episode set-up, policy
source, video options) and their translation into :class:`testbed.EpisodeConfig`."""
from __future__ import annotations

import argparse

from _cli import CLIError, matrix, vector


def _presets():
    from envs import presets

    return presets


def add_env_arg(p: argparse.ArgumentParser) -> None:
    import envs

    p.add_argument("env_id", metavar="ENV_ID", help="environment id: " + ", ".join(sorted(envs.ENV_IDS)))


def add_episode_args(p: argparse.ArgumentParser) -> None:
    """The episode's set-up: scenario, perturbation, delay, disturbance, reference, noise, time."""
    pr = _presets()
    g = p.add_argument_group("episode set-up (each flag replaces the scenario's spec of that kind)")
    scen = sorted({f"{k}" for table in pr.SCENARIOS.values() for k in table})
    g.add_argument("--scenario", help="a seed's set-up for this plant (envs.presets.SCENARIOS): " + ", ".join(scen))
    g.add_argument("--mass-scale", action="append", default=[], metavar="[BODY=]FACTOR",
                   help="scale masses (and inertias): FACTOR for every perturbable body, BODY=FACTOR for one "
                        "(repeatable; bodies e.g. link1, link2, cart, pole)")
    g.add_argument("--mass-schedule", metavar="PRESET",
                   help="time-varying masses: " + ", ".join(sorted(pr.PERTURBATION_SCHEDULES)))
    g.add_argument("--delay-ms", type=float, metavar="MS", help="input delay on every input, ms (e.g. 24, 30)")
    g.add_argument("--disturbance", metavar="PRESET", help="disturbance preset: " + ", ".join(sorted(pr.DISTURBANCES)))
    g.add_argument("--disturbance-gain", type=float, metavar="G", help="multiply the disturbance by G")
    g.add_argument("--reference", metavar="PRESET", help="reference model: " + ", ".join(sorted(pr.REFERENCES)))
    g.add_argument("--noise-std", type=float, metavar="S", help="measurement-noise standard deviation (plant states)")
    g.add_argument("--duration", type=float, metavar="S", help="episode length, s (default: the scenario's / env's)")
    g.add_argument("--control-dt-ms", type=float, metavar="MS",
                   help="control period (zero-order hold), ms; default: one physics step (1 ms on MuJoCo)")
    g.add_argument("--physics-dt-ms", type=float, metavar="MS", help="physics step, ms (default: the env's, 1 ms on MuJoCo)")
    g.add_argument("--x0", metavar="V,V,..", help="initial seed state (default: scenario's, else the design's x0, else 0)")
    g.add_argument("--init-noise", type=float, metavar="W", help="uniform noise of half-width W on x(0) (default 0)")
    g.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="plant parameter, e.g. u1_max=1e4 (repeatable)")
    g.add_argument("--no-domain", action="store_true",
                   help="do not terminate when the state leaves the plant's operating domain")
    g.add_argument("--seed", type=int, default=0, help="episode seed (noise, random mass ranges); default 0")


def add_policy_args(p: argparse.ArgumentParser, *, many: bool = False) -> None:
    g = p.add_argument_group("policy")
    if many:
        g.add_argument("--design", action="append", default=[], metavar="FILE",
                       help="design file from scripts/design.py (repeatable)")
        g.add_argument("--baseline", action="append", default=[], choices=("zero", "lqr"),
                       help="also evaluate a baseline: zero input, or LQR on the plant's linearization at the "
                            "origin (repeatable)")
    else:
        x = g.add_mutually_exclusive_group(required=True)
        x.add_argument("--design", metavar="FILE", help="design file from scripts/design.py")
        x.add_argument("--baseline", choices=("zero", "lqr"),
                       help="instead of a design: zero input, or LQR on the plant's analytic linearization at the "
                            "origin, u = K (x - x_r)")
    g.add_argument("--lqr-Q", metavar="Q", help="LQR state weight (scalar, diagonal or [[...]]; default: the env's Q)")
    g.add_argument("--lqr-R", metavar="R", help="LQR input weight (default: the env's R)")


def add_measure_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("metrics")
    g.add_argument("--transient", type=float, metavar="S",
                   help="'after the transient' starts at S seconds (default: a quarter of the run)")
    g.add_argument("--converge-tol", type=float, default=0.1, metavar="F",
                   help="converged: max_i |e_i| in the last 10%% of the run <= F x max(|e(0)|, |x_r|) (default 0.1)")


def add_video_args(p: argparse.ArgumentParser, *, out_flag: bool) -> None:
    g = p.add_argument_group("video (H.264 MP4, off-screen MuJoCo rendering)")
    if out_flag:
        g.add_argument("--video", metavar="FILE.mp4", help="also record the episode to this MP4 file")
    g.add_argument("--fps", type=float, default=30.0, help="video frames per second (default 30)")
    g.add_argument("--speed", type=float, default=1.0, help="simulated seconds per video second (default 1: real time)")
    g.add_argument("--width", type=int, default=480, help="frame width, pixels (even; default 480)")
    g.add_argument("--height", type=int, default=480, help="frame height, pixels (even; default 480)")
    g.add_argument("--quality", choices=("fast", "full"), default="fast",
                   help="fast: no shadows/reflections/multisampling (about 10x faster in software); full: the MJCF's")


def _pairs(items, name: str) -> dict[str, float]:
    out = {}
    for it in items:
        if "=" in it:
            k, v = it.split("=", 1)
            k = k.strip()
        else:
            k, v = "*", it
        try:
            out[k] = float(v)
        except ValueError:
            raise CLIError(f"{name}: cannot read {it!r} (use NAME=VALUE)") from None
    return out


def config_from_args(args):
    from testbed import EpisodeConfig

    params = _pairs(args.param, "--param")
    if "*" in params:
        raise CLIError("--param needs NAME=VALUE")
    return EpisodeConfig(
        env_id=args.env_id, scenario=args.scenario, mass_scale=_pairs(args.mass_scale, "--mass-scale"),
        mass_schedule=args.mass_schedule, delay_ms=args.delay_ms, disturbance=args.disturbance,
        disturbance_gain=args.disturbance_gain, reference=args.reference, noise_std=args.noise_std,
        duration=args.duration, control_dt_ms=args.control_dt_ms, physics_dt_ms=args.physics_dt_ms,
        x0=None if args.x0 is None else vector(args.x0, name="--x0").tolist(), init_noise=args.init_noise,
        params=params, domain=not args.no_domain, seed=args.seed)


def lqr_weights(args, env_id: str):
    """(Q, R) arrays from --lqr-Q/--lqr-R (None where not given)."""
    if args.lqr_Q is None and args.lqr_R is None:
        return None, None
    from testbed import _plant_info

    info = _plant_info(env_id)
    return (matrix(args.lqr_Q, info["n_x"], "--lqr-Q"), matrix(args.lqr_R, info["n_u"], "--lqr-R"))


def source_from_args(args):
    """The policy source of rollout.py / video.py."""
    from testbed import load_source

    return load_source(args.design if args.design else args.baseline)
