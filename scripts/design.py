#!/usr/bin/env python
"""Design a PDC controller by LMIs and write the design file.

    python scripts/design.py MODEL METHOD [options] --out design.json

MODEL is a library model (``tsfuzzy.models.library.MODELS``), a descriptor library model for the
descriptor methods, or a model file; METHOD one of the LMI layer's theorems (their records in
``controllers.lmi.registry`` give the list below, the flags each takes and what each needs):

{methods}

Prints the certificate summary (bound, verified margin, solver status and times).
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


def design(args):
    """The method's record maps the parsed flags to the theorem (``controllers.lmi.registry``)."""
    from tsfuzzy.controllers.lmi import REGISTRY
    from tsfuzzy.controllers.lmi.registry import FLAGS, Inputs

    rec = REGISTRY[args.method]
    given = [f for f in FLAGS if getattr(args, f, None) is not None]
    stray = [FLAGS[f].option for f in given if f not in rec.flags]
    if args.reference is not None and "reference" not in rec.needs:
        stray.append("--reference")
    if stray:
        raise CLIError(f"{', '.join(stray)} do{'es' if len(stray) == 1 else ''} not apply to method {rec.method} "
                       f"(its flags: {', '.join(FLAGS[f].option for f in rec.flags)})")
    model = _load(rec, args.model)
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


def main(argv=None) -> int:
    from tsfuzzy.models.io import check_file_target

    args = build_parser().parse_args(argv)
    check_file_target(args.out)  # refuse a special file before the solve, not after
    res = design(args)
    print(res.summary())
    write_json(args.out, res.to_dict())
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
