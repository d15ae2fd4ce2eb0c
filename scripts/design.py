#!/usr/bin/env python
"""Design a PDC controller by LMIs and write the design file.

    python scripts/design.py MODEL METHOD [options] --out design.json

MODEL is a library model (``tsfuzzy.models.library.MODELS``), a descriptor library model for the
descriptor methods, or a model file; METHOD one of the LMI layer's theorems (their records in
``controllers.lmi.registry`` give the list below, the flags each takes and what each needs):

{methods}

Prints the certificate summary (bound, verified margin, solver status and times).

A model identified from an MJCF (scripts/identify.py) carries its plant spec: the design is then
checked against the plant's control period (--control-dt overrides it; controllers.sampled: the
frozen sampled loops and the sampled-data certificate), and with --certificate sampled (the
default when the plant holds the input longer than its physics step) the design's certificate is
the held loop's stability at that period, which every run re-checks with its own period and
delay.  An infeasible design on an identified model is diagnosed: which rows' bands or which
rules carry the infeasibility, what to shrink, and the next command (--no-diagnose skips it).
Example (thesis Sec. 3.5.1):
    python scripts/design.py two_link_9rule guaranteed-cost --reference eq3.54 \\
        --Q 25e3 --R 0.5 --x0 0.5,0,-0.5,0 --tf 30 --out runs/gc.json
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from tsfuzzy.controllers.cli import load_model, user_errors
from tsfuzzy.envs.cli import CLIError, Parser, matrix, run_main, vector
from tsfuzzy.models.io import write_json


def _doc() -> str:
    from tsfuzzy.controllers.lmi import REGISTRY

    w = max(len(m) for m in REGISTRY) + 2
    lines = []
    for m, rec in REGISTRY.items():
        need = [("--" + n.replace("_", "-")) for n in rec.needs]
        lines.append(f"  {m:{w}s}{rec.summary}" + (f" (needs {', '.join(need)})" if need else ""))
    return __doc__.format(methods="\n".join(lines))


def build_parser() -> argparse.ArgumentParser:
    from tsfuzzy.controllers.lmi import REGISTRY
    from tsfuzzy.controllers.lmi.registry import FLAGS

    p = Parser(description=_doc(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", help="library model name or model file (JSON)")
    p.add_argument("method", choices=list(REGISTRY), help="design theorem")
    p.add_argument("--out", required=True, help="design file to write (JSON; replaced if it is a regular file, "
                                                 "a symlink is written through, anything else is refused)")
    p.add_argument("--reference", help="reference-model preset (envs.presets.REFERENCES), e.g. eq3.54")
    for name, f in FLAGS.items():
        users = [m for m, rec in REGISTRY.items() if name in rec.flags]
        text = f"{f.help} [{', '.join(users)}]"
        if f.parse == "tristate" and name == "robust":
            p.add_argument("--robust", dest="robust", action="store_true", default=None, help=text)
            p.add_argument("--nominal", dest="robust", action="store_false", help="the opposite of --robust")
        elif f.parse == "tristate":
            p.add_argument(f.option, dest=name, action="store_true", default=None, help=text)
        elif f.parse == "choice":
            p.add_argument(f.option, dest=name, choices=f.choices, help=text)
        elif f.parse in ("pair", "triple"):
            k = 2 if f.parse == "pair" else 3
            p.add_argument(f.option, dest=name, nargs=k, type=float, metavar=tuple(f.metavar.split(",")), help=text)
        elif f.parse == "float":
            p.add_argument(f.option, dest=name, type=float, help=text)
        elif f.parse == "int":
            p.add_argument(f.option, dest=name, type=int, help=text)
        else:
            p.add_argument(f.option, dest=name, help=text)
    g = p.add_argument_group("plant (a model identified from an MJCF carries its plant spec)")
    g.add_argument("--control-dt", type=float, metavar="S",
                   help="the plant's control period to check the design against (default: the model's plant spec's)")
    g.add_argument("--certificate", choices=("theorem", "sampled"),
                   help="the design's certificate: the theorem's bound (continuous-time), or the held loop's "
                        "stability at the control period (default: sampled when the plant's control period is "
                        "longer than its physics step, else theorem)")
    g.add_argument("--no-diagnose", action="store_true", help="on an infeasible design, skip the diagnosis")
    return p


def _reference(name: str | None, n: int):
    """The preset ``name`` as a ``registry.Reference``."""
    from tsfuzzy.controllers.lmi.registry import Reference
    from tsfuzzy.envs.presets import REFERENCES

    if name not in REFERENCES:
        raise CLIError(f"unknown reference preset {name!r}; presets: {', '.join(sorted(REFERENCES))}")
    spec = REFERENCES[name].spec
    Ar = np.asarray(spec.A_r, dtype=float)
    if Ar.shape != (n, n):
        raise CLIError(f"reference {name!r} has {Ar.shape[0]} states, the model has {n}")
    return Reference(name, Ar, None if spec.D_r is None else np.asarray(spec.D_r, dtype=float), spec.r,
                     None if spec.x0 is None else np.asarray(spec.x0, dtype=float))


def _parse(name: str, text, model, rec):
    """A flag's value from its text, sized by the model (``registry.Flag.parse``; a record's
    ``output_sized`` flags by the model's outputs)."""
    from tsfuzzy.controllers.lmi.registry import FLAGS

    kind, opt = FLAGS[name].parse, FLAGS[name].option
    n = model.n_states
    m = model.n_inputs if hasattr(model, "n_inputs") else model.plant.n_inputs
    if name in rec.output_sized:
        return matrix(text, model.C.shape[1] if model.C is not None else 1, opt)
    if kind == "matrix_n":
        return matrix(text, n, opt)
    if kind == "matrix_m":
        return matrix(text, m, opt)
    if kind == "vector_n":
        return vector(text, n, opt)
    if kind == "vector_m":
        return vector(text, m, opt)
    if kind == "indices":
        try:
            return [int(v) for v in text.split(",")]
        except ValueError:
            raise CLIError(f"{opt} must be comma-separated state indices, got {text!r}") from None
    if kind == "json_matrix":
        try:
            return np.array(json.loads(text), dtype=float)
        except (ValueError, json.JSONDecodeError):
            raise CLIError(f"{opt}: cannot read {text!r} as a matrix [[...]]") from None
    return text


def _load(rec, spec: str):
    if rec.model == "descriptor":
        from tsfuzzy.controllers.cli import load_descriptor_model

        return load_descriptor_model(spec)
    if rec.model == "nerve_hh":
        if spec != "nerve_hh":
            raise CLIError(f"{rec.method} designs seed 002's fuzzy-spatial fibre: MODEL must be nerve_hh")
        return None
    return load_model(spec)


def design(args, model=None):
    """The method's record maps the parsed flags to the theorem (``controllers.lmi.registry``);
    on ``model`` instead of MODEL where given (the infeasibility diagnosis re-solves on variants,
    also with another method: flags that do not apply to it are then dropped, not refused)."""
    from tsfuzzy.controllers.lmi import REGISTRY
    from tsfuzzy.controllers.lmi.registry import FLAGS, Inputs

    rec = REGISTRY[args.method]
    given = [f for f in FLAGS if getattr(args, f, None) is not None]
    stray = [FLAGS[f].option for f in given if f not in rec.flags]
    if args.reference is not None and "reference" not in rec.needs:
        stray.append("--reference")
    if model is not None:
        given = [f for f in given if f in rec.flags]
    elif stray:
        raise CLIError(f"{', '.join(stray)} do{'es' if len(stray) == 1 else ''} not apply to method {rec.method} "
                       f"(its flags: {', '.join(FLAGS[f].option for f in rec.flags)})")
    model = _load(rec, args.model) if model is None else model
    missing = [("--" + f.replace("_", "-")) for f in rec.needs
               if (args.reference is None if f == "reference" else getattr(args, f, None) is None)]
    if missing:
        raise CLIError(f"method {rec.method} needs {', '.join(missing)}")
    values = {}
    for f in given:
        v = getattr(args, f)
        if model is not None and FLAGS[f].parse not in ("float", "int", "choice", "tristate", "pair", "triple"):
            v = _parse(f, v, model, rec)
        values[f] = v
    ref = None if args.reference is None else _reference(args.reference, model.n_states)
    return rec.call(Inputs(rec.method, model, values, ref))


def _plant_periods(args, model):
    """(control period, physics step) to check the design against: --control-dt, else the plant
    spec the model carries (scripts/identify.py); (None, None) without either."""
    spec = (getattr(model, "meta", None) or {}).get("plant_spec")
    h = None
    if spec is not None:
        from tsfuzzy.models.plants.mjcf_spec import MjcfPlant, PlantSpec
        try:
            plant = MjcfPlant(PlantSpec.from_dict(spec))
            dt, h = plant.control_dt, plant.physics_dt
        except ValueError as exc:
            raise CLIError(f"the plant spec in {args.model}: {exc}") from None
    else:
        dt = None
    if args.control_dt is not None:
        if not (np.isfinite(args.control_dt) and args.control_dt > 0):
            raise CLIError(f"--control-dt must be a positive number of seconds, got {args.control_dt!r}")
        dt = float(args.control_dt)
    return dt, h


def _diagnose(args, exc) -> None:
    """Print what carries the infeasibility of a design on an identified model and the next command."""
    from tsfuzzy.controllers.guidance import diagnose_infeasible, next_identify_command
    from tsfuzzy.controllers.lmi import REGISTRY
    from tsfuzzy.controllers.lmi.core import LMIError
    model = load_model(args.model)
    if "identification" not in (model.meta or {}) or REGISTRY[args.method].model != "ts":
        return

    def solve(mod, method=None):
        a = argparse.Namespace(**vars(args))
        if method is not None:
            a.method = method
        try:
            design(a, model=mod)
            return True
        except (LMIError, ValueError):
            return False

    def solve_nominal(mod):
        if args.method == "robust":           # Thm 4.1 without bands is PDC stabilization with its decay rate
            return solve(mod, "stabilize")
        return solve(mod)

    alts = []
    if args.method in ("robust", "stabilize"):
        from tsfuzzy.controllers.lmi.stability import default_decay_rate
        alpha = (args.decay_rate if args.decay_rate is not None else default_decay_rate(model)) / 10

        def smaller_decay(mod):
            a = argparse.Namespace(**vars(args))
            a.decay_rate = alpha
            try:
                design(a, model=mod)
                return True
            except (LMIError, ValueError):
                return False
        alts.append((f"--decay-rate {alpha:.3g} (a tenth of the required decay rate)", smaller_decay))
    print(f"diagnosis: {exc}")
    d = diagnose_infeasible(model, solve, solve_nominal=solve_nominal, alternatives=alts)
    print(f"diagnosis ({d['solves']} re-solves of {args.method} on variants of the model): {d['text']}")
    if d["cause"] == "parameter":
        flag = d["design_flags"].split(" (")[0]
        print(f"next: python scripts/design.py {args.model} {args.method} {flag} ... --out {args.out}")
        return
    nxt = next_identify_command(model, d["change"], out_path=None)
    if nxt is not None:
        print(f"next: {nxt}")
        print(f"      python scripts/design.py {args.model} {args.method} ... --out {args.out}")
    elif d["cause"] == "bands":
        print(f"next: python scripts/design.py {args.model} {args.method} --nominal ... (a design without the bands: "
              "no robust certificate)")


def main(argv=None) -> int:
    from tsfuzzy.controllers.lmi import InfeasibleDesign
    from tsfuzzy.models.io import check_file_target

    args = build_parser().parse_args(argv)
    check_file_target(args.out)  # refuse a special file before the solve, not after
    try:
        res = design(args)
    except InfeasibleDesign as exc:
        if not args.no_diagnose:
            _diagnose(args, exc)
        raise
    print(res.summary())
    gains = getattr(res, "gains", None) or {}
    dt, h = _plant_periods(args, res.model) if gains else (None, None)
    if dt is not None and ("K" in gains or "K1" in gains):
        from tsfuzzy.controllers.guidance import as_sampled_design, sampled_report
        rep = sampled_report(res, dt)
        print(f"  {rep['text']}", file=sys.stdout if rep["certified"] else sys.stderr)
        if not rep["certified"]:
            print(f"warning: the design is not certified at the plant's control period {dt:g} s", file=sys.stderr)
        held = h is not None and dt > h * (1 + 1e-9)
        choice = args.certificate or ("sampled" if held else "theorem")
        if choice == "sampled":
            if not rep["certified"]:
                raise CLIError(f"--certificate sampled: the held loop at {dt:g} s is not certified "
                               f"(certified up to {rep['certified_period']:.4g} s); use --certificate theorem or "
                               "smaller gains")
            res = as_sampled_design(res, rep)
            print(f"  certificate: stable under the {dt * 1e3:g} ms zero-order hold (sampled-data; the theorem's "
                  f"{res.bound['theorem'].get('kind')} bound is kept as bound.theorem)")
    elif args.certificate == "sampled":
        raise CLIError("--certificate sampled needs a control period: --control-dt, or a model with a plant spec")
    write_json(args.out, res.to_dict())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
