#!/usr/bin/env python
"""Identify a T-S fuzzy model of an MJCF by sampling MuJoCo and write a model file.

    python scripts/identify.py MJCF --state q:J1,v:J1,... --inputs ACT[,ACT] --out model.json
        [--linearize | --domain lo:hi,... [--premise STATE:K ...]] [options]

State entries are "q:JOINT" (position of a hinge/slide joint) and "v:JOINT" (its velocity),
optionally mapped by --state-map '[[...]]' (x = T [entries]); inputs are actuator names (u =
ctrl, MuJoCo applies the gear).  --linearize writes the one-rule model about the equilibrium
found near --x-guess (thesis-free, the usual first model of a new robot); otherwise the model is
identified on --domain by the thesis's LP (eq. 2.17, --method interval) or by weighted least
squares (--method ls), with premises "STATE:K" (K uniform triangles over the state's domain),
"STATE:abs:K" (on |x|) or "STATE:c1,c2,..." (given centres).  --mass BODY=lo:hi makes body
masses interval parameters.  The written file is a `tsfuzzy-model/1` model that
`scripts/design.py` takes in place of a library name; beside it, OUT.plant.json (--plant-out) is
the plant spec (tsfuzzy-plant/1: the MJCF, the state map, the inputs, the operating point, the
control period --control-dt, the domain and input limits) that rollout.py, evaluate.py,
margins.py and video.py take as their ENV_ID, and design.py reads from the model (embedded).

Identification that guides: for a fuzzy model the same samples are also fitted by the other
method (interval <-> ls, --no-advice skips it) and each is measured on the user's model: the
centre rule's error against the true linearization, the band widths, the coverage; the line
"method advice" says which fits control design and why, and coverage < 1 is a warning.

Example (gymnasium's InvertedPendulum, an MJCF this project did not write):
    python scripts/identify.py .../gymnasium/envs/mujoco/assets/inverted_pendulum.xml \\
        --state q:slider,q:hinge,v:slider,v:hinge --inputs slide --linearize --out pend.json
    python scripts/design.py pend.json quadratic-cost --Q 1,10,1,1 --R 1 --out pend_design.json
or, with the env's own state, actuator and 40 ms control period as defaults:
    python scripts/identify.py InvertedPendulum-v5 --linearize --out pend.json
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from tsfuzzy.controllers.cli import user_errors
from tsfuzzy.envs.cli import CLIError, Parser, json_array, run_main, vector
from tsfuzzy.models.io import write_json


def _list(text: str | None) -> list[str]:
    return [] if text is None else [s.strip() for s in text.split(",") if s.strip()]


def _box(text: str | None, n: int, name: str):
    """'lo:hi,lo:hi,...' -> (n, 2) array."""
    if text is None:
        return None
    try:
        pairs = [tuple(float(v) for v in item.split(":")) for item in text.split(",")]
    except ValueError:
        raise CLIError(f"{name}: cannot read {text!r} (use lo:hi,lo:hi,...)") from None
    if any(len(p) != 2 for p in pairs) or len(pairs) != n:
        raise CLIError(f"{name} needs {n} lo:hi pairs, got {text!r}")
    return np.array(pairs)


def _masses(items) -> dict:
    out = {}
    for item in items or ():
        body, sep, rng = item.partition("=")
        try:
            lo, hi = (float(v) for v in rng.split(":"))
        except ValueError:
            raise CLIError(f"--mass: cannot read {item!r} (use BODY=lo:hi)") from None
        if not sep or not body:
            raise CLIError(f"--mass: cannot read {item!r} (use BODY=lo:hi)")
        out[body] = (lo, hi)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("mjcf", help="MJCF file (any MuJoCo model), or a gymnasium MuJoCo id (InvertedPendulum-v5, ...): "
                                "its MJCF, with --state, --inputs and --control-dt defaulting to the env's")
    p.add_argument("--state", help="comma-separated q:JOINT / v:JOINT entries (required for an MJCF file)")
    p.add_argument("--inputs", help="comma-separated actuator names (required for an MJCF file)")
    p.add_argument("--out", required=True, help="model file to write (JSON, tsfuzzy-model/1)")
    p.add_argument("--state-map", help="x = T [entries]: T as [[...]] (default identity)")
    p.add_argument("--state-names", help="comma-separated labels of x")
    p.add_argument("--linearize", action="store_true", help="one-rule model about the equilibrium")
    p.add_argument("--x-guess", help="equilibrium guess for x (default zeros)")
    p.add_argument("--u-guess", help="equilibrium guess for u (default zeros)")
    p.add_argument("--domain", metavar="LO:HI,...",
                   help="state box lo:hi per state (identification); write --domain=-1:1,... (with '=') when the "
                        "first value is negative, or the shell word reads as an option")
    p.add_argument("--input-domain", metavar="LO:HI,...",
                   help="input box lo:hi per input (default: actuator ctrlrange); --input-domain=-5:5 when negative")
    p.add_argument("--premise", action="append", default=[],
                   help="STATE:K, STATE:abs:K or STATE:c1,c2,... (repeatable)")
    p.add_argument("--method", choices=("interval", "ls", "skrjanc"), default="interval",
                   help="LP (2.17), weighted least squares, or the Skrjanc et al. baseline")
    p.add_argument("--affine", action="store_true", help="affine consequents (constant term)")
    p.add_argument("--about-equilibrium", action="store_true", help="identify in deviations from the equilibrium")
    p.add_argument("--samples", type=int, default=2048, help="Sobol samples (default 2048)")
    p.add_argument("--sampler", choices=("sobol", "grid"), default="sobol")
    p.add_argument("--grid", help="grid points per dimension (states then inputs), e.g. 31,5,5")
    p.add_argument("--mass", action="append", help="BODY=lo:hi mass range [kg] (repeatable)")
    p.add_argument("--inflate", type=float, default=0.0, help="relative widening of the uncertainty bounds")
    p.add_argument("--validation-samples", type=int, default=1024)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--name", default=None, help="model name (default: the output file's stem)")
    g = p.add_argument_group("plant spec (OUT.plant.json: the ENV_ID of rollout/evaluate/margins/video)")
    g.add_argument("--plant-out", help="plant spec file to write (default: OUT with .plant.json)")
    g.add_argument("--control-dt", type=float, metavar="S",
                   help="control period of the plant (zero-order hold), a multiple of the MJCF timestep "
                        "(default: the timestep)")
    g.add_argument("--t-final", type=float, default=10.0, metavar="S", help="default episode length (default 10 s)")
    g.add_argument("--plant-domain", help="operating domain lo:hi per state where episodes end (default: --domain, "
                   "else the joint ranges)")
    g.add_argument("--extras", default="auto", help="simulated states after the model's: auto (every other "
                   "hinge/slide dof), none, or q:JOINT,v:JOINT,...")
    p.add_argument("--no-advice", action="store_true", help="skip the method comparison (the other method's fit)")
    return p


def identify(args, method=None):
    """The model of the flags (``method`` overrides --method: the advice's second fit), and the
    MuJoCo system it was sampled from."""
    from pathlib import Path

    from tsfuzzy.models.identify.mujoco import MujocoSystem, identify_mujoco, linearize
    state = _list(args.state)
    inputs = _list(args.inputs)
    n, m = len(state), len(inputs)
    T = None
    if args.state_map:
        T = json_array(args.state_map, "--state-map", "[[...], ...]")
    names = _list(args.state_names) or None
    name = args.name or Path(args.out).stem
    masses = _masses(args.mass)
    if args.linearize:
        if args.domain or args.premise:
            raise CLIError("--linearize makes a one-rule model: drop --domain/--premise")
        if masses:
            raise CLIError("--linearize uses the MJCF's masses: drop --mass")
        system = MujocoSystem(args.mjcf, state, inputs, state_map=T, state_names=names)
        return linearize(system, x_guess=vector(args.x_guess, n, "--x-guess"),
                         u_guess=vector(args.u_guess, m, "--u-guess"), name=name), system
    if args.domain is None:
        raise CLIError("give --domain lo:hi,... (identification) or --linearize")
    try:
        grid = [int(v) for v in _list(args.grid)] if args.grid else None
    except ValueError:
        raise CLIError(f"--grid: cannot read {args.grid!r} as whole numbers k1,k2,...") from None
    if args.sampler == "grid" and grid is None:
        raise CLIError("--sampler grid needs --grid k1,k2,...")
    model = identify_mujoco(
        args.mjcf, state=state, inputs=inputs, state_map=T, state_names=names,
        domain=_box(args.domain, n, "--domain"), input_domain=_box(args.input_domain, m, "--input-domain"),
        premises=args.premise, samples=args.samples, sampler=args.sampler, grid=grid, method=method or args.method,
        affine=args.affine, about_equilibrium=args.about_equilibrium,
        x_guess=vector(args.x_guess, n, "--x-guess"), u_guess=vector(args.u_guess, m, "--u-guess"),
        mass_ranges=masses, inflate=args.inflate, validation_samples=args.validation_samples,
        seed=args.seed, name=name)
    return model, MujocoSystem(args.mjcf, state, inputs, state_map=T, state_names=names)


def plant_spec(args, model):
    """The plant spec of the identified MJCF (checked by building the plant: the control period
    must be a multiple of the timestep, the operating point an equilibrium, ...)."""
    from pathlib import Path

    from tsfuzzy.models.plants.mjcf_spec import MjcfPlant, PlantSpec

    n = model.n_states
    if args.plant_domain:
        dom = _box(args.plant_domain, n, "--plant-domain").tolist()
    elif args.domain:
        dom = _box(args.domain, n, "--domain").tolist()
    else:
        dom = None
    ex = args.extras.strip()
    extras = "auto" if ex == "auto" else [] if ex == "none" else _list(ex)
    op = None if model.x_eq is None else {"x": model.x_eq.tolist(), "u": model.u_eq.tolist()}
    ident = model.meta.get("identification", {})
    T = ident.get("state_map")
    identity = T is None or np.array_equal(np.asarray(T), np.eye(n))
    spec = PlantSpec(mjcf=str(Path(args.mjcf).resolve()), state=tuple(_list(args.state)),
                     inputs=tuple(_list(args.inputs)), state_map=None if identity else tuple(map(tuple, T)),
                     state_names=None if identity else tuple(model.state_names), extras=extras, operating_point=op,
                     control_dt=args.control_dt, domain=dom, t_final=args.t_final,
                     source=f"scripts/identify.py ({ident.get('method', '?')} model {model.name!r})")
    MjcfPlant(spec)   # every check of the spec (one-line ValueError naming the value)
    return spec


def advise(args, model, system) -> list[str]:
    """Diagnostics of the model (and of the other method's fit on the same samples) and the advice."""
    from tsfuzzy.models.identify.diagnostics import advice, format_diagnostics, identification_diagnostics

    d = identification_diagnostics(model, system)
    lines = format_diagnostics(d)
    warn = [f"warning: {w}" for w in d["warnings"]]
    method = d["method"]
    if not args.no_advice and method in ("interval", "ls"):
        other = "ls" if method == "interval" else "interval"
        om, osys = identify(args, method=other)
        od = identification_diagnostics(om, osys)
        lines.append(f"  {other} on the same samples:")
        lines += ["  " + ln for ln in format_diagnostics(od)]
        cov = od.get("coverage_validation")
        if cov is not None:
            lines.append(f"    coverage: validation {cov:.4f}")
        lines.append(advice({method: d, other: od}))
    return lines + warn


def summary(model) -> str:
    ident = model.meta.get("identification", {})
    lines = [f"model {model.name!r}: {model.n_rules} rules, {model.n_states} states, {model.n_inputs} inputs "
             f"({ident.get('method', '?')})"]
    if model.x_eq is not None:
        lines.append(f"  operating point x_eq = {np.array2string(model.x_eq, precision=6)}, "
                     f"u_eq = {np.array2string(model.u_eq, precision=6)}")
    if "lambda" in ident:
        lines.append(f"  lambda per row {np.round(ident['lambda'], 6).tolist()}, {ident['n_constraints']} LP "
                     f"conditions, LP {ident['solve_time_s']:.3f} s, sampling {ident.get('sample_time_s', 0):.3f} s")
    val = ident.get("validation")
    if val:
        lines.append(f"  coverage: training {ident['train_coverage']['coverage']:.4f}, validation "
                     f"{val['coverage']:.4f} ({val['n_outside']} of {val['n_samples']} outside, worst excess "
                     f"{val['worst_excess']:.3g})")
    return "\n".join(lines)


def _plant_out(args) -> str:
    if args.plant_out:
        return args.plant_out
    out = str(args.out)
    return (out[:-5] if out.endswith(".json") else out) + ".plant.json"


def _gym_defaults(args) -> None:
    """A gymnasium MuJoCo id as MJCF: the env's MJCF file, and its state (the adapter's observation
    map, envs.gym_adapter), actuators and control period (frame_skip x timestep) as defaults."""
    from tsfuzzy.envs.gym_adapter import GYM_TARGETS, _make_gym

    if args.mjcf not in GYM_TARGETS:
        if args.state is None or args.inputs is None:
            raise CLIError(f"give --state and --inputs for the MJCF file {args.mjcf!r} (defaults exist only for the "
                           f"gymnasium ids {', '.join(sorted(GYM_TARGETS))})")
        return
    env = _make_gym(args.mjcf, None)
    g = env.unwrapped
    target = GYM_TARGETS[args.mjcf]
    args.state = args.state or ",".join(target.obs_map.entries)
    args.inputs = args.inputs or ",".join(g.model.actuator(k).name for k in range(g.model.nu))
    if args.control_dt is None:
        args.control_dt = float(g.dt)
    args.mjcf = str(g.fullpath)
    env.close()


def main(argv=None) -> int:
    from tsfuzzy.models.io import check_file_target
    args = build_parser().parse_args(argv)
    _gym_defaults(args)
    plant_out = _plant_out(args)
    check_file_target(args.out)  # refuse a special file before the sampling, not after
    check_file_target(plant_out)
    model, system = identify(args)
    spec = plant_spec(args, model)
    ident = dict(model.meta.get("identification", {}), command=["scripts/identify.py", *(argv or [])])
    model = model.with_(meta={**model.meta, "identification": ident, "plant": spec.plant_name,
                              "plant_spec": spec.absolute().to_dict()})
    print(summary(model))
    if model.n_rules > 1 or ident.get("method") != "linearize":
        for line in advise(args, model, system):
            print(line, file=sys.stderr if line.startswith("warning:") else sys.stdout)
    write_json(args.out, model.to_dict())
    spec.save(plant_out)
    print(f"wrote {args.out} (model: the MODEL of scripts/design.py)")
    period = spec.control_dt or system.model.opt.timestep
    print(f"wrote {plant_out} (plant spec, control period {period:g} s: the ENV_ID "
          "of scripts/rollout.py, evaluate.py, margins.py, video.py)")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
