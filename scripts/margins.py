#!/usr/bin/env python
"""Margins of designs: measured on the physics (bisection) beside certified by the LMIs, and the
worst case over a perturbation box.

    python scripts/margins.py ENV_ID --design a.json [--design b.json] [--gain "[[...]]" --model NAME]
        [--parameter delay_ms|mass|mass.<body>|disturbance_gain] [--start 0] --limit 40 [--resolution 1]
        [--criterion converged|decaying|not_diverged|certificate|error<=B]
        [--worst-case FIELD=lo:hi ...] [--performance J_ratio|METRIC] [--mesh 3] [--levels 2]
        [--points-per-round K] [--vector] [set-up flags] --out DIR

Measured (envs.margins.margin): the furthest value from --start towards --limit at which the
criterion holds, on a lattice of --resolution (one physics step for delays by default), with the
bracket [held, failed].  Certified (controllers.margins): for --parameter delay_ms, the largest
tau_bar for which seed 003 eq. (18) (rows 1-4, (21)) holds with the design's gains fixed (K1 for
a tracking law), best over a few (d2, d3); for --parameter mass, the largest scale s with every
mass in [1, s] x nominal certified by quadratic stability of the B_i / s models (two-link,
cart-pole).  Worst case (envs.margins.worst_case): a mesh over the box, then adaptive
subdivision around the worst cells.  --vector runs each round's points in lockstep on the vector
env (envs.vector).  Writes DIR/margins.json and DIR/margins.png; prints the table "certified vs
measured".
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from controllers.cli import add_policy_args, sources_from_args, user_errors
from envs.cli import Parser, add_env_arg, add_episode_args, add_measure_args, config_from_args, lqr_weights, \
    run_main

D_GRID = [(0.1, 0.1), (0.1, 0.01), (0.01, 0.01), (1.0, 0.1)]


def build_parser() -> argparse.ArgumentParser:
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_env_arg(p)
    add_policy_args(p, many=True)
    g = p.add_argument_group("margins")
    g.add_argument("--gain", action="append", default=[], metavar="K",
                   help="a regulation gain u = K x as [[...], ...] (repeatable); with --model for its certificate")
    g.add_argument("--model", help="library model to certify --gain against (e.g. two_link_9rule)")
    g.add_argument("--parameter", default="delay_ms", help="searched grid field (default delay_ms)")
    g.add_argument("--start", type=float, default=None, help="where the criterion should hold (default 0 for "
                   "delays, 1 for mass and gains)")
    g.add_argument("--limit", type=float, help="where to stop searching (required unless only --worst-case)")
    g.add_argument("--resolution", type=float, help="lattice step (default: one physics step for delays, else "
                   "1e-3 of the interval)")
    g.add_argument("--criterion", default="converged",
                   help="converged (default), decaying, not_diverged, certificate, error<=B")
    g.add_argument("--points-per-round", type=int, default=1, help="points per bisection round (k-section)")
    g.add_argument("--vector", action="store_true", help="run a round's points in lockstep on the vector env")
    g.add_argument("--no-certified", action="store_true", help="skip the LMI (certified) margins")
    g.add_argument("--worst-case", action="append", default=[], metavar="FIELD=lo:hi",
                   help="a box axis for the worst-case search (repeatable)")
    g.add_argument("--performance", default="J_ratio", help="worst-case measure: J_ratio (certificate measured / "
                   "bound) or a metric name (default J_ratio)")
    g.add_argument("--mesh", type=int, default=3, help="worst case: points per axis of the coarse mesh (default 3)")
    g.add_argument("--levels", type=int, default=2, help="worst case: refinement levels (default 2)")
    g.add_argument("--out", required=True, metavar="DIR", help="output folder (margins.json, margins.png)")
    add_episode_args(p)
    add_measure_args(p)
    return p


def _box(items) -> dict:
    box = {}
    for it in items:
        if "=" not in it or ":" not in it.split("=", 1)[1]:
            raise ValueError(f"--worst-case {it!r}: use FIELD=lo:hi")
        name, spec = it.split("=", 1)
        lo, hi = spec.split(":", 1)
        box[name.strip()] = (float(lo), float(hi))
    return box


def _certified(parameter, model, K, limit):
    from controllers.margins import certified_delay_margin, certified_mass_margin

    if parameter == "delay_ms":
        c = certified_delay_margin(model, K, hi=max(1e-3, (limit or 40.0) / 4e3), rel_tol=1e-2, d_grid=D_GRID)
        d = c.to_dict()
        d["value_ms"] = None if c.value is None else c.value * 1e3
        return d
    if parameter == "mass":
        return certified_mass_margin(model, K, rel_tol=1e-3).to_dict()
    return None


def _plot(results, parameter, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(results), 1, figsize=(7, 1.8 + 1.2 * len(results)), squeeze=False)
    for ax, (label, r) in zip(axes[:, 0], results.items()):
        m = r.get("measured")
        if m:
            for p in m["probes"]:
                ax.plot(p["value"], 0, "o", color="tab:green" if p["holds"] else "tab:red")
            lo, hi = m["bracket"]
            if lo is not None:
                ax.axvline(lo, color="tab:green", lw=1, label=f"measured: holds at {lo:g}")
            if hi is not None:
                ax.axvline(hi, color="tab:red", lw=1, label=f"fails at {hi:g}")
        c = r.get("certified")
        if c and c.get("value") is not None:
            v = c["value_ms"] if "value_ms" in c else c["value"]
            ax.axvline(v, color="tab:blue", ls="--", label=f"certified {v:.4g}")
        ax.set_yticks([])
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel(parameter)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    from controllers.baselines import regulation_policy
    from controllers.cli import load_model
    from envs.margins import EnvProbe, margin, worst_case
    from models.io import StagingDir, to_jsonable

    args = build_parser().parse_args(argv)
    cfg = config_from_args(args)
    sources = sources_from_args(args, *lqr_weights(args)) if (args.design or args.baseline) else []
    gains = []
    for i, text in enumerate(args.gain):
        K = np.atleast_2d(eval_matrix(text))
        gains.append(K)
        src = regulation_policy(K)
        from controllers.evaluation import load_source

        sources.append(load_source(src, f"gain{i + 1}"))
    if not sources:
        raise ValueError("nothing to evaluate: give --design, --baseline or --gain")
    box = _box(args.worst_case)
    if args.limit is None and not box:
        raise ValueError("give --limit (the margin search) and/or --worst-case boxes")
    start = args.start if args.start is not None else (0.0 if args.parameter.startswith("delay") else 1.0)
    model = load_model(args.model) if args.model else None
    results = {}
    for si, src in enumerate(sources):
        r: dict = {"source": getattr(src, "path", None) or src.kind}
        probe = EnvProbe(cfg, src, transient=args.transient, converge_tol=args.converge_tol, vector=args.vector)
        if args.limit is not None:
            m = margin(probe, args.parameter, start, args.limit, criterion=args.criterion,
                       resolution=args.resolution, points_per_round=args.points_per_round)
            r["measured"] = m.to_dict()
            print(f"{src.label}: measured {m.message}", file=sys.stderr)
            design = getattr(src, "design", None)
            cert_model, K = None, None
            if design is not None:
                cert_model, K = design.model, design
            elif src.label.startswith("gain") and model is not None:
                cert_model, K = model, gains[int(src.label[4:]) - 1]
            if cert_model is not None and not args.no_certified:
                r["certified"] = _certified(args.parameter, cert_model, K, args.limit)
        if box:
            w = worst_case(probe, box, performance=args.performance, mesh=args.mesh, levels=args.levels)
            r["worst_case"] = w.to_dict()
            print(f"{src.label}: worst {args.performance} = {w.worst_value:.4g} at {w.worst} "
                  f"({w.episodes} episodes)", file=sys.stderr)
        results[src.label] = r
    print(f"{'design':24s} {'certified':>14s} {'measured: holds':>16s} {'fails':>10s}  ({args.parameter}, "
          f"criterion {args.criterion})")
    for label, r in results.items():
        m, c = r.get("measured"), r.get("certified")
        cv = "-" if not c or c.get("value") is None else f"{(c.get('value_ms') or c['value']):.4g}"
        lo, hi = (m["bracket"] if m else (None, None))
        print(f"{label:24s} {cv:>14s} {('-' if lo is None else f'{lo:g}'):>16s} {('-' if hi is None else f'{hi:g}'):>10s}")
    with StagingDir(args.out, outputs=("margins.json", "margins.png")) as stage:
        stage.write_json("margins.json", to_jsonable({"env_id": cfg.env_id, "config": cfg.to_dict(),
                                                      "parameter": args.parameter, "criterion": args.criterion,
                                                      "designs": results}))
        if args.limit is not None:
            _plot(results, args.parameter, stage.path("margins.png"))
    print(f"wrote {Path(args.out) / 'margins.json'}")
    return 0


def eval_matrix(text: str) -> np.ndarray:
    """A matrix literal [[a, b], [c, d]] (numbers only)."""
    import json

    try:
        return np.asarray(json.loads(text), dtype=float)
    except (ValueError, TypeError):
        raise ValueError(f"--gain {text!r}: give a matrix as [[a, b, ...], ...]") from None


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
