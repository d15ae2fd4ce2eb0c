"""Command-line pieces of the design side: the policy flags (``--design`` / ``--baseline`` /
``--lqr-Q`` / ``--lqr-R``) and their translation into policy sources
(:func:`controllers.evaluation.load_source`), model and design loading, and the error types a
script reports as one line (:data:`USER_ERRORS`, for :func:`envs.cli.run_main`-style handlers)."""
from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_policy_args", "sources_from_args", "source_from_args", "load_model", "load_design", "user_errors",
           "DESCRIPTOR_METHODS", "load_descriptor_model", "descriptor_method_kwargs", "BASELINE_HELP"]


def user_errors() -> tuple[type[BaseException], ...]:
    """The design layer's user-facing errors (LMIError and subclasses)."""
    from .lmi.core import LMIError

    return (LMIError,)


BASELINE_HELP = ("zero: u = 0; lqr: u = K (x - x_r), LQR on the plant's analytic linearization at the origin; "
                 "lqr-ff: the same K plus the model-matching feed-forward u_ff = B_mu^+ (x_r' - A_mu x_r) of a T-S "
                 "model (the model of the first --design, else the model library's model of the plant, e.g. "
                 "two_link_9rule); computed-torque: inverse dynamics of the plant's nominal MJCF (mj_inverse) with "
                 "a critically damped PD on the error (--ct-bandwidth), saturated at the actuator limits (fully "
                 "actuated MuJoCo plants: the two-link)")


def add_policy_args(p: argparse.ArgumentParser, *, many: bool = False) -> None:
    from .baselines import BASELINES, CT_BANDWIDTH

    g = p.add_argument_group("policy")
    if many:
        g.add_argument("--design", action="append", default=[], metavar="FILE",
                       help="design file from scripts/design.py (repeatable)")
        g.add_argument("--baseline", action="append", default=[], choices=BASELINES,
                       help="also evaluate a baseline (repeatable): " + BASELINE_HELP)
    else:
        x = g.add_mutually_exclusive_group(required=True)
        x.add_argument("--design", metavar="FILE", help="design file from scripts/design.py")
        x.add_argument("--baseline", choices=BASELINES, help="instead of a design: " + BASELINE_HELP)
    g.add_argument("--trust-design", action="store_true",
                   help="load design files without their integrity check (edited files, files of older versions "
                        "without fingerprint or hash); the design must still fit the env's plant (states, inputs, "
                        "state units, rule-base states, gain shapes)")
    g.add_argument("--lqr-Q", metavar="Q", help="LQR state weight of lqr and lqr-ff (scalar, diagonal or [[...]]; "
                                                "default: the env's Q)")
    g.add_argument("--lqr-R", metavar="R", help="LQR input weight of lqr and lqr-ff (default: the env's R)")
    g.add_argument("--ct-bandwidth", type=float, metavar="RAD_S",
                   help=f"computed-torque PD bandwidth omega: Kp = omega^2, Kd = 2 omega, a double error pole at "
                        f"-omega (default {CT_BANDWIDTH:g} rad/s)")


def sources_from_args(args, lqr_Q=None, lqr_R=None) -> list:
    """The policy sources of ``--design`` / ``--baseline`` (one or repeated), the LQR baselines
    with the weights ``lqr_Q`` / ``lqr_R`` (parsed by :func:`envs.cli.lqr_weights`).  lqr-ff's
    feed-forward model is the first design's model (the certified design it is compared with);
    without a design, the library's model of the env's plant (:class:`controllers.evaluation.BaselineSource`)."""
    from .evaluation import load_source

    Q, R = lqr_Q, lqr_R
    items = args.design if isinstance(args.design, list) else ([args.design] if args.design else [])
    base = args.baseline if isinstance(args.baseline, list) else ([args.baseline] if args.baseline else [])
    trust = bool(getattr(args, "trust_design", False))
    designs = [load_source(s, trust=trust) for s in items]
    ff = ff_from = None
    if designs:
        ff = designs[0].design.model
        ff_from = f"the model of design {designs[0].label!r}"
    bw = getattr(args, "ct_bandwidth", None)
    return designs + [load_source(s, lqr_Q=Q, lqr_R=R, ff_model=ff, ff_model_from=ff_from, ct_bandwidth=bw)
                      for s in base]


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

