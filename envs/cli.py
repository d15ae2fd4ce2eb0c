"""Command-line pieces shared by the scripts (``scripts/rollout.py``, ``evaluate.py``,
``video.py``, ...): the one-line error convention, vector/matrix flags, and the episode set-up
flags with their translation into :class:`envs.config.EpisodeConfig` (the flag <-> env keyword
table is in :mod:`envs.config`).  The policy flags are in :mod:`controllers.cli`.

The error convention (:func:`run_main`, :class:`Parser`): every failure the user can cause
ends with one line on stderr and a fixed exit status --

=====================================================  ======  ===================================
what                                                   status  line
=====================================================  ======  ===================================
bad flag or value (argparse, ValueError, CLIError)     2       ``error: <what>, naming the value``
file system (missing, a directory, disk full,          2       ``error: <path>: <reason>``
read-only, permission)
out of memory                                          2       ``error: out of memory ...``
Ctrl-C (SIGINT)                                        130     ``interrupted; nothing written``
SIGTERM                                                143     ``terminated; nothing written``
=====================================================  ======  ===================================

(on an interrupt the line names the files that were complete and kept instead, if any).
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
from typing import Callable

import numpy as np

__all__ = ["CLIError", "Parser", "Terminated", "run_main", "vector", "matrix", "json_array", "add_env_arg",
           "add_episode_args", "add_measure_args", "add_video_args", "add_step_arg", "config_from_args", "pairs",
           "lqr_weights", "OUT_DIR_HELP"]

#: What ``--out DIR`` does with an existing folder (:class:`models.io.StagingDir`).
OUT_DIR_HELP = ("output folder; it holds exactly this run afterwards: an earlier run's folder there is replaced "
                "as a whole (atomically), a folder with other files is refused, nothing is written on an error")


class CLIError(Exception):
    """A user error: reported as one line, exit status 2."""


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that clean-up (``finally``, staging folders) runs."""


class Parser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``error: ... (see PROG --help)``,
    exit status 2) instead of the whole usage."""

    def error(self, message: str):  # noqa: D102 - argparse API
        msg = " ".join(str(message).split())
        if msg.endswith("expected one argument"):   # e.g. --domain -1:1: argparse reads -1:1 as an option
            msg += " (a value that starts with '-' needs the form --flag=VALUE)"
        self.exit(2, f"error: {msg} (see {self.prog} --help)\n")


def _os_message(exc: OSError) -> str:
    where = " -> ".join(str(f) for f in (exc.filename, exc.filename2) if f is not None)
    why = exc.strerror or str(exc)
    return f"{where}: {why}" if where else why


def _kept_line(kind: str) -> str:
    from tsfuzzy.models.io import written

    kept = written()
    if not kept:
        return f"{kind}; nothing written"
    return f"{kind}; kept {', '.join(kept)} (complete), nothing else written"


def run_main(main: Callable[[], int | None], errors: tuple[type[BaseException], ...] = ()) -> None:
    """Call ``main()`` under the error convention of the module docstring: user errors
    (CLIError, ValueError, OSError, MemoryError and ``errors``) as one line with exit status 2,
    Ctrl-C as one line with 130, SIGTERM as one line with 143 (clean-up runs first: staged
    output is removed)."""
    import threading

    prev = None
    if threading.current_thread() is threading.main_thread():
        def _term(signum, frame):
            raise Terminated(signum)

        prev = signal.signal(signal.SIGTERM, _term)
    try:
        rc = main()
    except KeyboardInterrupt:
        print(_kept_line("interrupted"), file=sys.stderr)
        sys.exit(130)
    except Terminated:
        print(_kept_line("terminated"), file=sys.stderr)
        sys.exit(143)
    except (CLIError, ValueError, *errors) as exc:
        msg = " ".join(str(exc).split())
        print(f"error: {msg}", file=sys.stderr)
        sys.exit(2)
    except OSError as exc:
        print(f"error: {' '.join(_os_message(exc).split())}", file=sys.stderr)
        sys.exit(2)
    except MemoryError as exc:
        detail = " ".join(str(exc).split())
        print(f"error: out of memory{': ' + detail if detail else ''} (shorten --t-final or use fewer --workers)",
              file=sys.stderr)
        sys.exit(2)
    finally:
        if prev is not None:
            signal.signal(signal.SIGTERM, prev)
    sys.exit(rc or 0)


def json_array(text: str, name: str, use: str = "[[a, b], [c, d]]") -> np.ndarray:
    """The JSON array ``text`` of flag ``name`` as a float array; CLIError naming the flag, the
    text and what is wrong (JSON syntax with its position, a ragged or non-numeric array, nesting
    too deep to parse), with ``use`` as the form to write."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise CLIError(f"{name}: cannot read {text!r} as JSON ({exc.msg} at character {exc.pos}); "
                       f"use {use}") from None
    except RecursionError:
        raise CLIError(f"{name}: {text[:40]!r}... is nested too deeply to read; use {use}") from None
    try:
        return np.array(data, dtype=float)
    except (ValueError, TypeError, RecursionError):
        raise CLIError(f"{name}: {text!r} is not a rectangular array of numbers; use {use}") from None


def _finite_array(M: np.ndarray, text: str, name: str) -> np.ndarray:
    if not np.all(np.isfinite(M)):
        raise CLIError(f"{name} must be finite, got {text!r}")
    return M


def vector(text: str | None, n: int | None = None, name: str = "vector") -> np.ndarray | None:
    """'0.5,0,-0.5,0' or '[0.5, 0, -0.5, 0]' -> array."""
    if text is None:
        return None
    if text.strip().startswith("["):
        v = json_array(text, name, "1,2,3 or [1,2,3]").reshape(-1)
    else:
        try:
            v = np.array([float(s) for s in text.split(",")], dtype=float)
        except ValueError:
            raise CLIError(f"{name}: cannot read {text!r} as numbers (use 1,2,3 or [1,2,3])") from None
    if n is not None and v.size != n:
        raise CLIError(f"{name} needs {n} entries, got {v.size}: {text!r}")
    return v


def matrix(text: str | None, n: int, name: str) -> np.ndarray | None:
    """'25e3' -> 25e3 I; '1,2' -> diag(1, 2); '[[...]]' -> the matrix (finite entries)."""
    if text is None:
        return None
    if text.strip().startswith("["):
        M = json_array(text, name, "a scalar, a diagonal 1,2,3 or [[...]]")
    else:
        try:
            v = _finite_array(np.array([float(s) for s in text.split(",")]), text, name)
        except ValueError:
            raise CLIError(f"{name}: cannot read {text!r} (use a scalar, a diagonal 1,2,3 or [[...]])") from None
        M = v[0] * np.eye(n) if len(v) == 1 else np.diag(v)
    if M.shape != (n, n):
        raise CLIError(f"{name} must be {n}x{n}, got shape {M.shape}")
    return _finite_array(M, text, name)


def add_env_arg(p: argparse.ArgumentParser) -> None:
    from .targets import describe_targets

    p.add_argument("env_id", metavar="ENV_ID", help="the plant: " + describe_targets().replace("%", "%%"))


def add_episode_args(p: argparse.ArgumentParser) -> None:
    """The episode's set-up: scenario, perturbation, delay, disturbance, reference, noise, time."""
    from . import presets as pr

    g = p.add_argument_group("episode set-up (each flag replaces the scenario's spec of that kind)")
    scen = sorted({f"{k}" for table in pr.SCENARIOS.values() for k in table})
    g.add_argument("--scenario", help="a seed's set-up for this plant (envs.presets.SCENARIOS): " + ", ".join(scen))
    g.add_argument("--mass-scale", action="append", default=[], metavar="[BODY=]FACTOR",
                   help="scale masses (and inertias): FACTOR for every perturbable body, BODY=FACTOR for one "
                        "(repeatable; bodies e.g. link1, link2, cart, pole)")
    g.add_argument("--mass-schedule", metavar="PRESET",
                   help="time-varying masses: " + ", ".join(sorted(pr.PERTURBATION_SCHEDULES)))
    g.add_argument("--delay", type=float, metavar="S", help="input delay on every input, s (e.g. 0.024, 0.03)")
    g.add_argument("--disturbance", metavar="PRESET", help="disturbance preset: " + ", ".join(sorted(pr.DISTURBANCES)))
    g.add_argument("--disturbance-gain", type=float, metavar="G", help="multiply the disturbance by G")
    g.add_argument("--reference", metavar="PRESET", help="reference model: " + ", ".join(sorted(pr.REFERENCES)))
    g.add_argument("--noise", type=float, metavar="S", help="measurement-noise standard deviation (plant states)")
    g.add_argument("--t-final", type=float, metavar="S", help="episode length, s (default: the scenario's / env's)")
    g.add_argument("--control-dt", type=float, metavar="S",
                   help="control period (zero-order hold), s; default: one physics step (1 ms on MuJoCo)")
    g.add_argument("--physics-dt", type=float, metavar="S", help="physics step, s (default: the env's, 1 ms on MuJoCo)")
    g.add_argument("--x0", metavar="V,V,..",
                   help="initial seed state (default: scenario's, else the design's x0, else 0)")
    g.add_argument("--init-noise", type=float, metavar="W", help="uniform noise of half-width W on x(0) (default 0)")
    g.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="plant parameter, e.g. u1_max=1e4 (repeatable)")
    g.add_argument("--no-domain", action="store_true",
                   help="do not terminate when the state leaves the plant's operating domain")
    g.add_argument("--rail", type=float, metavar="M",
                   help="half-length of the cart's rail, m (cart-pole; default 2.4, the episode ends at its ends)")
    g.add_argument("--no-rail", action="store_true",
                   help="no rail: the cart runs freely (the seed's cart-pole model has no cart coordinate)")
    g.add_argument("--seed", type=int, default=0, help="episode seed (noise, random mass ranges); default 0")


def add_step_arg(p: argparse.ArgumentParser) -> None:
    """``--allow-coarse-step``: run a physics step the design's fastest closed-loop mode needs
    smaller (``envs.physics_step.resolve_step``; without the flag such a step is refused, and an
    unset step is refined automatically)."""
    p.add_argument("--allow-coarse-step", action="store_true",
                   help="run the physics step given even if it does not resolve the design's fastest closed-loop "
                        "mode (default: refuse it with the step needed; an unset step is refined to 1 ms / k "
                        "automatically); the certificate then lists the unresolved step as a broken hypothesis")


def add_measure_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("metrics")
    g.add_argument("--transient", type=float, metavar="S",
                   help="'after the transient' starts at S seconds, 0 <= S < the episode's duration "
                        "(default: a quarter of the run)")
    g.add_argument("--converge-tol", type=float, default=0.1, metavar="F",
                   help="converged: max_i |e_i| in the last 10%% of the run <= F x max(|e(0)|, |x_r|), F > 0 "
                        "(default 0.1)")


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


def pairs(items, name: str) -> dict[str, float]:
    """["link2=1.1", "0.9"] -> {"link2": 1.1, "*": 0.9}."""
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
    """The :class:`~envs.config.EpisodeConfig` of the set-up flags."""
    from .config import EpisodeConfig

    params = pairs(args.param, "--param")
    if "*" in params:
        bad = next(it for it in args.param if "=" not in it)
        raise CLIError(f"--param needs NAME=VALUE, got {bad!r}")
    return EpisodeConfig(
        env_id=args.env_id, scenario=args.scenario, mass_scale=pairs(args.mass_scale, "--mass-scale"),
        mass_schedule=args.mass_schedule, disturbance=args.disturbance, disturbance_gain=args.disturbance_gain,
        reference=args.reference, noise=args.noise, delay=args.delay, t_final=args.t_final,
        control_dt=args.control_dt, physics_dt=args.physics_dt,
        x0=None if args.x0 is None else vector(args.x0, name="--x0").tolist(), init_noise=args.init_noise,
        params=params, domain=not args.no_domain, seed=args.seed, extra=_rail(args))


def _rail(args) -> dict:
    """``{"rail": ...}`` of ``--rail`` / ``--no-rail`` (empty: the plant's)."""
    rail, off = getattr(args, "rail", None), getattr(args, "no_rail", False)
    if rail is not None and off:
        raise CLIError("--rail and --no-rail contradict each other: give one")
    if rail is not None and not (rail > 0 and rail < float("inf")):
        raise CLIError(f"--rail must be a half-length > 0 in m, got {rail!r}")
    return {"rail": False} if off else ({"rail": rail} if rail is not None else {})


def lqr_weights(args):
    """(Q, R) arrays from ``--lqr-Q`` / ``--lqr-R`` sized for ``args.env_id``'s plant (None where
    not given)."""
    if args.lqr_Q is None and args.lqr_R is None:
        return None, None
    from .config import plant_info

    info = plant_info(args.env_id)
    return (matrix(args.lqr_Q, info["n_x"], "--lqr-Q"), matrix(args.lqr_R, info["n_u"], "--lqr-R"))
