#!/usr/bin/env python
"""Design a PDC controller by LMIs and write the design file.

    python scripts/design.py MODEL METHOD [options] --out design.json

MODEL is a library model (two_link_9rule, cartpole_5rule, cartpole4_5rule, tora_4rule, tora_si_3rule,
pendulum_2rule, lee4_4rule, buck_2rule) or a model file; METHOD one of the LMI layer's theorems:

  stabilize            PDC stabilization, common P, required decay rate (min gain bound or min trace P)
  decay                maximum decay rate with ||u|| <= --mu for ||x(0)|| <= --phi
  quadratic-cost       guaranteed quadratic cost for regulation (Thm 3.2 with x_r = 0)
  robust               Theorem 4.1 (--epsilon shared) / Theorem 2.1 (--epsilon per_rule)
  guaranteed-cost      Theorem 3.2 / 3.4 tracking (needs --reference, --x0, --tf)
  hinf                 Theorem 4.4 robust H-infinity stabilization (min gamma^2 or --gamma2)
  hinf-tracking        Theorem 4.6 robust H-infinity tracking (needs --reference)
  delay-hinf-tracking  seed 003 eq. (17)-(22) (needs --reference, --tau-bar, --d, --cbar)
  plf-stabilize        Theorem 4.3 + Algorithm 4.1, parametric Lyapunov function (ILMI)
  plf-hinf             Theorem 4.5 + Algorithm 4.2 (min gamma^2 or --gamma2; --sigma)
  plf-hinf-tracking    Theorem 4.7 + Algorithm 4.2 (needs --reference; min rho^2 or --rho2)
  partial-state        seed 001 Algorithm 1: gains on --measured states only, by homotopy (--N, --N-max)
  observer-pdc         fuzzy observer (outputs = --measured states, decay --alpha) + min-trace PDC
  observer-hinf-tracking  seed 002 eq. (22)-(31) on MODEL nerve_hh (--grid, --fibre-model, --iterations)
  descriptor-hinf-tracking      thesis Thm 5.1/5.2 (nominal) or 5.3-5.6 (uncertain, fixed LF) on a
                                descriptor MODEL (descriptor_1dof, two_link_descriptor_9rule, file); --reference
  plf-descriptor-hinf-tracking  Thm 5.7/5.8 + Algorithm 5.1 (--rho2, --sigma) on a descriptor MODEL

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

from tsfuzzy.controllers.cli import DESCRIPTOR_METHODS, load_model, user_errors
from tsfuzzy.envs.cli import CLIError, Parser, matrix, run_main, vector
from tsfuzzy.models.io import write_json


def build_parser() -> argparse.ArgumentParser:
    from tsfuzzy.controllers.lmi import METHODS, RELAXATIONS
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("model", help="library model name or model file (JSON)")
    p.add_argument("method", choices=sorted(METHODS), help="design theorem")
    p.add_argument("--out", required=True, help="design file to write (JSON; replaced if it is a regular file, "
                                                 "a symlink is written through, anything else is refused)")
    p.add_argument("--Q", help="state/error weight: scalar (x I), diagonal 1,2,.. or [[...]]")
    p.add_argument("--R", help="input weight: scalar, diagonal or [[...]]")
    p.add_argument("--reference", help="reference-model preset (envs.presets.REFERENCES), e.g. eq3.54")
    p.add_argument("--x0", help="plant initial state for guaranteed cost, e.g. 0.5,0,-0.5,0")
    p.add_argument("--xr0", help="reference initial state (default: the preset's)")
    p.add_argument("--tf", type=float, help="horizon [s] of int r'r dt for guaranteed cost")
    p.add_argument("--gamma2", type=float, help="given H-infinity level gamma^2 (default: minimize)")
    p.add_argument("--rho2", type=float, help="given tracking level rho^2 (default: minimize)")
    p.add_argument("--relaxation", choices=RELAXATIONS, help="double-sum relaxation (default: the theorem's)")
    p.add_argument("--gain-limits", nargs=2, type=float, metavar=("A1", "A2"), help="Remark 4.1: Y > a1 I, ||X_j||^2 < a2")
    p.add_argument("--u-max", help="guaranteed-cost: input bounds |u_k| <= u_max_k certified on [0, tf], e.g. 25,15 "
                   "(an addition to the thesis; see guaranteed_cost_tracking)")
    p.add_argument("--reference-channel", choices=("thesis", "reference"),
                   help="guaranteed-cost: I/a^2 on all augmented states (thesis, default) or on r only")
    p.add_argument("--decay-rate", type=float, help="stabilize/robust: required decay rate [1/s] (default 0.02 max ||A_i||)")
    p.add_argument("--objective", choices=("min_gain", "min_trace_P"), help="stabilize: objective (default min_gain)")
    p.add_argument("--operating-point", help="stabilize/robust: virtual desired state x_d (needed for affine models), "
                   "e.g. 2,12")
    p.add_argument("--mu", type=float, help="decay: input bound ||u|| <= mu")
    p.add_argument("--phi", type=float, help="decay: initial-state radius ||x(0)|| <= phi")
    p.add_argument("--epsilon", choices=("shared", "per_rule"), default="shared", help="robust: Thm 4.1 or 2.1")
    p.add_argument("--robust", dest="robust", action="store_true", default=None, help="force the robust theorem")
    p.add_argument("--nominal", dest="robust", action="store_false", help="ignore the model's uncertainty")
    p.add_argument("--tau-bar", type=float, help="delay design: delay bound [s] (seed 003: 0.030)")
    p.add_argument("--d", nargs=3, type=float, metavar=("D2", "D3", "D4"), default=(0.1, 0.1, 0.1),
                   help="delay design: the free scalars d2 d3 d4 (default 0.1 0.1 0.1)")
    p.add_argument("--cbar", help="delay design: C_bar as [[...]] (default: seed 003, 10 on x1 and x3 errors)")
    p.add_argument("--gains", choices=("pdc", "common"), default="pdc", help="delay design: per-rule or one gain")
    p.add_argument("--measured", help="partial-state: fed-back state indices, e.g. 0,1 (seed 001)")
    p.add_argument("--N", type=int, default=8, help="partial-state: initial homotopy grid N (default 8)")
    p.add_argument("--N-max", type=int, default=256, help="partial-state: largest grid before giving up")
    p.add_argument("--sigma", type=float, default=0.05, help="plf-*: ILMI shrink step sigma of Alg. 4.1/4.2")
    p.add_argument("--alpha", type=float, default=1.0, help="observer-pdc: estimation-error decay rate")
    p.add_argument("--grid", type=int, default=10, help="observer-hinf-tracking: fibre grid nodes (seed: 10)")
    p.add_argument("--fibre-model", choices=("printed", "secant"), default="printed",
                   help="observer-hinf-tracking: printed A_i, sigma or the secants of the printed f")
    p.add_argument("--iterations", type=int, default=3, help="observer-hinf-tracking: alternations")
    p.add_argument("--solver", choices=("auto", "CVXOPT", "CLARABEL", "SCS"), default="auto",
                   help="SDP route: auto = CVXOPT (structured, active set) with Clarabel as fallback")
    return p


def _reference(args, n):
    from tsfuzzy.envs.presets import REFERENCES
    if args.reference is None:
        raise CLIError(f"method {args.method} needs --reference (one of {', '.join(sorted(REFERENCES))})")
    if args.reference not in REFERENCES:
        raise CLIError(f"unknown reference preset {args.reference!r}; presets: {', '.join(sorted(REFERENCES))}")
    spec = REFERENCES[args.reference].spec
    Ar = np.asarray(spec.A_r, dtype=float)
    if Ar.shape != (n, n):
        raise CLIError(f"reference {args.reference!r} has {Ar.shape[0]} states, the model has {n}")
    Dr = None if spec.D_r is None else np.asarray(spec.D_r, dtype=float)
    return spec, Ar, Dr


def _plf_reference_input(spec, Dr, n):
    """D_r of the reference model (4.48) for hinf-tracking and plf-hinf-tracking: the preset's own D_r, else the
    columns of I on which the preset's r(t) is not identically zero (sampled on t in [0, 100] s).
    The H-infinity level of Thm 4.7 covers every channel of w~ = (w, r): a preset written as
    r = [0, 5 sin t] with D_r = I (eq. 4.82) has D_r = [0; 1] in the thesis; keeping the zero
    channel of r as a disturbance input entering e1 makes every ILMI factor infeasible."""
    if Dr is not None:
        return Dr
    if spec.r is None:
        return np.zeros((n, 0))
    t = np.linspace(0.0, 100.0, 20001) + 1e-3 * np.sqrt(2.0)
    vals = np.asarray(spec.r(t), dtype=float).reshape(len(t), -1)
    if vals.shape[1] != n:
        raise CLIError(f"reference input r has {vals.shape[1]} channels, the model has {n} states (D_r = I)")
    return np.eye(n)[:, np.abs(vals).max(axis=0) > 0]


def _descriptor(args):
    """descriptor-hinf-tracking / plf-descriptor-hinf-tracking on a descriptor model (thesis Ch. 5)."""
    from tsfuzzy.controllers.cli import descriptor_method_kwargs, load_descriptor_model
    from tsfuzzy.controllers.lmi import METHODS
    model = load_descriptor_model(args.model)
    n = model.n_states
    spec, Ar, Dr = _reference(args, n)
    Q = matrix(args.Q, n, "--Q")
    return METHODS[args.method](model, Ar, Q if Q is not None else np.eye(n), Dr=_plf_reference_input(spec, Dr, n),
                                **descriptor_method_kwargs(args))


def design(args):
    """Map the parsed arguments to the theorem's keyword arguments and run it."""
    from tsfuzzy.controllers.lmi import METHODS, reference_energy
    if args.method == "observer-hinf-tracking":
        if args.model != "nerve_hh":
            raise CLIError("observer-hinf-tracking designs seed 002's fuzzy-spatial fibre: MODEL must be nerve_hh")
        if args.grid < 3:
            raise CLIError(f"--grid must be at least 3 nodes, got {args.grid}")
        return METHODS[args.method](grid=args.grid, model=args.fibre_model, iterations=args.iterations,
                                    solver=args.solver)
    if args.method in DESCRIPTOR_METHODS:
        return _descriptor(args)
    model = load_model(args.model)
    n, m = model.n_states, model.n_inputs
    fn = METHODS[args.method]
    kw = {"solver": args.solver}
    if args.relaxation:
        kw["relaxation"] = args.relaxation
    if args.gain_limits:
        kw["gain_limits"] = tuple(args.gain_limits)
    Q = matrix(args.Q, n, "--Q")
    R = matrix(args.R, m, "--R")
    meth = args.method
    if meth in ("robust", "guaranteed-cost", "hinf", "hinf-tracking", "stabilize", "quadratic-cost",
                "decay") and args.robust is not None:
        kw["robust"] = args.robust
    if meth in ("stabilize", "robust"):
        if args.decay_rate is not None:
            kw["decay_rate"] = args.decay_rate
        if args.operating_point:
            kw["operating_point"] = vector(args.operating_point, n, "--operating-point")
        if args.objective and meth == "stabilize":
            kw["objective"] = args.objective
    if meth == "decay":
        return fn(model, args.mu, args.phi, **kw)
    if meth == "robust":
        kw.pop("robust", None)
        return fn(model, epsilon=args.epsilon, **kw)
    if meth == "stabilize":
        return fn(model, **kw)
    if meth == "observer-pdc":
        if args.measured is None:
            raise CLIError("observer-pdc needs --measured (the measured state indices, e.g. 0,2)")
        try:
            measured = [int(v) for v in args.measured.split(",")]
        except ValueError:
            raise CLIError(f"--measured must be comma-separated state indices, got {args.measured!r}") from None
        kw.pop("robust", None)
        kw.pop("gain_limits", None)
        return fn(model, measured=measured, alpha=args.alpha, **kw)
    if meth == "partial-state":
        if args.measured is None:
            raise CLIError("partial-state needs --measured (the fed-back state indices, e.g. 0,1)")
        try:
            measured = [int(v) for v in args.measured.split(",")]
        except ValueError:
            raise CLIError(f"--measured must be comma-separated state indices, got {args.measured!r}") from None
        kw.pop("robust", None)
        if "gain_limits" in kw:
            raise CLIError("partial-state does not take --gain-limits")
        return fn(model, measured=measured, N=args.N, N_max=args.N_max, **kw)
    if meth == "quadratic-cost":
        if Q is None or R is None:
            raise CLIError("quadratic-cost needs --Q and --R")
        return fn(model, Q, R, vector(args.x0, n, "--x0"), **kw)
    if meth.startswith("plf-"):
        kw["sigma"] = args.sigma
    if meth == "plf-stabilize":
        return fn(model, **kw)
    if meth == "plf-hinf":
        q = model.C.shape[1] if model.C is not None else 1
        return fn(model, matrix(args.Q, q, "--Q") if args.Q else 1.0, gamma2=args.gamma2, **kw)
    if meth == "hinf":
        q = model.C.shape[1] if model.C is not None else 1
        return fn(model, matrix(args.Q, q, "--Q") if args.Q else 1.0, gamma2=args.gamma2, **kw)
    spec, Ar, Dr = _reference(args, n)
    if meth == "plf-hinf-tracking":
        return fn(model, Ar, Q if Q is not None else np.eye(n), Dr=_plf_reference_input(spec, Dr, n),
                  rho2=args.rho2, **kw)
    if meth == "hinf-tracking":
        # Thm 4.6 covers every channel of w~ = (w, r) as Thm 4.7 does; Sec. 4.5.2 uses the same
        # (4.82) with D_r = [0; 1] for the fixed-LF design (its printed min rho^2 0.0326)
        return fn(model, Ar, Q if Q is not None else np.eye(n), Dr=_plf_reference_input(spec, Dr, n),
                  rho2=args.rho2, **kw)
    if meth == "guaranteed-cost":
        if Q is None or R is None or args.x0 is None or args.tf is None:
            raise CLIError("guaranteed-cost needs --Q, --R, --x0 and --tf")
        x0 = vector(args.x0, n, "--x0")
        xr0 = vector(args.xr0, n, "--xr0") if args.xr0 else np.asarray(spec.x0 if spec.x0 is not None else np.zeros(n), float)
        if spec.r is None:
            energy = 0.0
        else:
            Drm = np.eye(n) if Dr is None else Dr
            energy = reference_energy(lambda t: Drm @ np.asarray(spec.r(t), dtype=float).reshape(-1), args.tf)
        if args.u_max:
            kw["u_max"] = vector(args.u_max, m, "--u-max")
        if args.reference_channel:
            kw["reference_channel"] = args.reference_channel
        return fn(model, Q, R, Ar, x0, xr0, energy, **kw)
    if meth == "delay-hinf-tracking":
        if args.tau_bar is None:
            raise CLIError("delay-hinf-tracking needs --tau-bar (seconds)")
        if args.cbar:
            cbar = np.array(json.loads(args.cbar), dtype=float)
        else:
            cbar = np.zeros((2, 2 * n))
            if n != 4:
                raise CLIError("the default --cbar is seed 003's (4 states); give --cbar for this model")
            cbar[0, 0], cbar[0, 4], cbar[1, 2], cbar[1, 6] = 10, -10, 10, -10
        kw.pop("robust", None)
        return fn(model, Ar, cbar, args.tau_bar, *args.d, gamma2=args.gamma2, gains=args.gains, **kw)
    raise CLIError(f"method {meth!r} is not wired into the CLI")  # pragma: no cover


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
