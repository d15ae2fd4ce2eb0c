"""Command-line pieces of the design side: the policy flags (``--design`` / ``--baseline`` /
``--lqr-Q`` / ``--lqr-R``) and their translation into policy sources
(:func:`controllers.evaluation.load_source`), model and design loading, and the error types a
script reports as one line (:data:`USER_ERRORS`, for :func:`envs.cli.run_main`-style handlers)."""
from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_policy_args", "sources_from_args", "source_from_args", "load_model", "load_design", "user_errors",
           "DESCRIPTOR_METHODS", "load_descriptor_model", "descriptor_method_kwargs"]


def user_errors() -> tuple[type[BaseException], ...]:
    """The design layer's user-facing errors (LMIError and subclasses)."""
    from .lmi.core import LMIError

    return (LMIError,)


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
    g.add_argument("--trust-design", action="store_true",
                   help="load design files without their integrity check (edited files, files of older versions "
                        "without fingerprint or hash); the design must still fit the env's plant (states, inputs, "
                        "state units, rule-base states, gain shapes)")
    g.add_argument("--lqr-Q", metavar="Q", help="LQR state weight (scalar, diagonal or [[...]]; default: the env's Q)")
    g.add_argument("--lqr-R", metavar="R", help="LQR input weight (default: the env's R)")


def sources_from_args(args, lqr_Q=None, lqr_R=None) -> list:
    """The policy sources of ``--design`` / ``--baseline`` (one or repeated), the LQR baseline
    with the weights ``lqr_Q`` / ``lqr_R`` (parsed by :func:`envs.cli.lqr_weights`)."""
    from .evaluation import load_source

    Q, R = lqr_Q, lqr_R
    items = args.design if isinstance(args.design, list) else ([args.design] if args.design else [])
    base = args.baseline if isinstance(args.baseline, list) else ([args.baseline] if args.baseline else [])
    trust = bool(getattr(args, "trust_design", False))
    return [load_source(s, lqr_Q=Q, lqr_R=R, trust=trust) for s in list(items) + list(base)]


def source_from_args(args, lqr_Q=None, lqr_R=None):
    """The single policy source of rollout.py / video.py."""
    return sources_from_args(args, lqr_Q, lqr_R)[0]


def load_model(spec: str):
    """A library model name or a model file (JSON)."""
    from tsfuzzy.models.library import MODELS, get_model
    from tsfuzzy.models.ts_model import TSModel

    if spec in MODELS:
        return get_model(spec)
    p = Path(spec)
    if p.suffix == ".json" or p.exists():
        return TSModel.load(p)
    raise ValueError(f"unknown model {spec!r}: not a library model ({', '.join(sorted(MODELS))}) and not a file")


def load_design(path: str, trust: bool = False):
    """A design file (``trust``: without its integrity check, CLI ``--trust-design``)."""
    from .lmi.result import DesignResult

    return DesignResult.load(path, trust=trust)


# ------------------------------------------------------------------ descriptor designs (thesis Ch. 5)
#: design.py methods whose MODEL is a descriptor model (models.descriptor)
DESCRIPTOR_METHODS = ("descriptor-hinf-tracking", "plf-descriptor-hinf-tracking")


def load_descriptor_model(spec: str):
    """A descriptor library model (``models.descriptor.DESCRIPTOR_MODELS``) or a
    ``tsfuzzy-descriptor/1`` file."""
    from tsfuzzy.models.descriptor import DESCRIPTOR_MODELS, DescriptorModel

    if spec in DESCRIPTOR_MODELS:
        return DESCRIPTOR_MODELS[spec]()
    p = Path(spec)
    if p.suffix == ".json" or p.exists():
        return DescriptorModel.load(p)
    raise ValueError(f"unknown descriptor model {spec!r}: not a descriptor library model "
                     f"({', '.join(sorted(DESCRIPTOR_MODELS))}) and not a file")


def descriptor_method_kwargs(args) -> dict:
    """Keyword arguments of the descriptor methods from design.py's flags (rho^2, sigma, solver,
    --nominal/--robust)."""
    kw = {"solver": args.solver, "rho2": args.rho2}
    if args.method == "plf-descriptor-hinf-tracking":
        kw["sigma"] = args.sigma
        if getattr(args, "robust", None) is False:
            raise ValueError("plf-descriptor-hinf-tracking is the robust PLF design; --nominal does not apply")
    elif getattr(args, "robust", None) is not None:
        kw["robust"] = args.robust
    for flag in ("relaxation", "gain_limits", "u_max"):
        if getattr(args, flag, None):
            raise ValueError(f"{args.method} does not take --{flag.replace('_', '-')} (Lemma A.1 pairs are part "
                             "of Theorems 5.1-5.8)")
    return kw

