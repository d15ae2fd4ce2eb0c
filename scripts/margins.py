#!/usr/bin/env python
"""Margins of designs: measured on the physics (bisection) beside certified by the LMIs, and the
worst case over a perturbation box.

    python scripts/margins.py ENV_ID --design a.json [--design b.json] [--gain "[[...]]" --model NAME]
        [--parameter delay|mass|mass.<body>|disturbance_gain ...] [--start 0] --limit 0.04 [--resolution 1e-3]
        [--criterion converged|decaying|not_diverged|certificate|certified|error<=B|energy<=B]
        [--theorem both|quadratic|robust] [--energy-bound B]
        [--worst-case FIELD=lo:hi ...] [--performance J_ratio|METRIC] [--mesh 3] [--levels 2]
        [--worst-method subdivision|nelder-mead|l-bfgs-b|direct|differential_evolution] [--max-evals 60]
        [--points-per-round K] [--vector] [set-up flags] --out DIR

Measured (envs.margins.margin): for each --parameter (repeatable; --start/--limit/--resolution
given once for all or once per parameter), the furthest value from --start towards --limit at
which the criterion holds, on a lattice of --resolution (one physics step for delays by default),
with the bracket [held, failed].  A --limit below --start searches downwards (lighter masses).
Certified (controllers.margins), with the design's gains fixed (K1 for a tracking law):
delay (s, as in --grid) -- the largest tau_bar of seed 003
eq. (18) (rows 1-4, (21)), best over a few (d2, d3);
mass -- every mass times s in [1, s] (or [s, 1]): quadratic stability of the B_i / s models
(--theorem quadratic) and Thm 4.1 over the box as norm-bounded uncertainty (robust);
mass.<body> -- one body, Thm 4.1 over the box from the plant's equations at the rule centres
(two-link, cart-pole).  A design on a model identified from an MJCF (scripts/identify.py; the
ENV_ID a plant spec or a gymnasium id) gets its mass margins from MuJoCo (controllers.mjcf_margins):
the identified mass ranges when the model was identified over them (--mass BODY=lo:hi; a robust
design's bands contain them), else the MuJoCo mass box (Jacobians at the rule centres) under
Thm 4.1 and, for a control period longer than the physics step, under the sampled-data
certificate at that period; the delay margin of such a held loop is the sampled-data
certificate's (the continuous-time eq. (18) does not cover the hold); disturbance_gain -- for an
H-infinity design (Thm 4.4 / 4.6) the gain up to which the energy bound --energy-bound B on
int z'Qz dt and the model's domain are certified by the dissipation inequality (E_w measured from
the run at gain 1; use --criterion energy<=B for the measured side).  Worst case (envs.margins.worst_case): a
mesh over the box, then adaptive subdivision or a scipy.optimize refinement (--worst-method, --max-evals, --seed).
--vector runs each round's points in lockstep on the vector env (envs.vector).  Writes
DIR/margins.json and DIR/margins.png; prints the table "certified vs measured" (one row per
design and parameter).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from tsfuzzy.controllers.cli import add_policy_args, sources_from_args, user_errors
from tsfuzzy.envs.cli import (
    Parser,
    add_env_arg,
    add_episode_args,
    add_measure_args,
    config_from_args,
    lqr_weights,
    run_main,
)


def build_parser() -> argparse.ArgumentParser:
    p = Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_env_arg(p)
    add_policy_args(p, many=True)
    g = p.add_argument_group("margins")
    g.add_argument("--gain", action="append", default=[], metavar="K",
                   help="a regulation gain u = K x as [[...], ...] (repeatable); with --model for its certificate")
    g.add_argument("--model", help="library model to certify --gain against (e.g. two_link_9rule)")
    g.add_argument("--parameter", action="append", default=[], help="searched grid field, named as in --grid "
                   "(repeatable; default delay, in s)")
    g.add_argument("--start", type=float, action="append", default=[], help="where the criterion should hold "
                   "(default 0 for delays, 1 for mass and gains); once, or once per --parameter")
    g.add_argument("--limit", type=float, action="append", default=[], help="where to stop searching (required "
                   "unless only --worst-case); once, or once per --parameter")
    g.add_argument("--resolution", type=float, action="append", default=[], help="lattice step (default: one "
                   "physics step for delays, else 1e-3 of the interval); once, or once per --parameter")
    g.add_argument("--criterion", default="converged",
                   help="converged (default), decaying, not_diverged, certificate (holds), certified (applies and "
                   "holds: inside the certified box), error<=B, energy<=B")
    g.add_argument("--theorem", default="both", choices=("both", "quadratic", "robust"),
                   help="certified mass margin (all bodies): quadratic stability of B_i/s, Thm 4.1 over the "
                   "norm-bounded box, or both (default); one body: always robust")
    g.add_argument("--energy-bound", type=float, help="disturbance_gain: the bound B on int z'Qz dt to certify")
    g.add_argument("--points-per-round", type=int, default=1, help="points per bisection round (k-section)")
    g.add_argument("--vector", action="store_true", help="run a round's points in lockstep on the vector env")
    g.add_argument("--no-certified", action="store_true", help="skip the LMI (certified) margins")
    g.add_argument("--worst-case", action="append", default=[], metavar="FIELD=lo:hi",
                   help="a box axis for the worst-case search (repeatable)")
    g.add_argument("--performance", default="J_ratio", help="worst-case measure: J_ratio (certificate measured / "
                   "bound) or a metric name (default J_ratio)")
    g.add_argument("--mesh", type=int, default=3, help="worst case: points per axis of the coarse mesh (default 3)")
    g.add_argument("--levels", type=int, default=2, help="worst case: refinement levels (default 2)")
    g.add_argument("--worst-method", default="subdivision", help="worst case refinement: subdivision (default), "
                   "nelder-mead, l-bfgs-b, direct, differential_evolution")
    g.add_argument("--max-evals", type=int, default=60, help="worst case: evaluation budget of the scipy methods")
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


def _per_parameter(values, params, name, default):
    if not values:
        return [default(p) for p in params]
    if len(values) == 1:
        return values * len(params)
    if len(values) != len(params):
        raise ValueError(f"--{name}: give it once, or once per --parameter ({len(params)}), got {len(values)}")
    return list(values)


_SHORT = {"quadratic": "quadratic (B/s)", "robust": "Thm 4.1 (norm-bounded box)"}


def _certified(parameter, certs, start, limit, *, theorem="both", energy_bound=None, probe=None, design=None,
               hold=None, step=None):
    """The certified margins of ``parameter`` (a list of dicts, one per theorem; [] if none
    applies), from ``certs`` (:class:`controllers.coverage.MarginCertificates`: the same cached
    margins the rollouts and sweeps judge their runs against).  ``hold``, ``step``: the run's
    control period and physics step (a longer hold: the sampled-data margins of a design,
    controllers.mjcf_margins); a model identified from an MJCF: its MuJoCo mass box."""
    from tsfuzzy.controllers.margins import certified_disturbance_margin
    from tsfuzzy.controllers.mjcf_margins import (
        certified_mjcf_mass_margin,
        certified_sampled_delay_margin,
        is_mjcf_model,
    )

    model = certs.model

    sampled = design is not None and hold is not None and step is not None and hold > step * (1 + 1e-9)
    if parameter == "delay":
        # a hold longer than the physics step breaks the continuous-time theorem's hypothesis: the
        # sampled-data certificate at the run's control period replaces it
        if sampled:
            c = certified_sampled_delay_margin(design, hold)
            cands = [(dict(c.to_dict(), label=f"sampled-data, h = {hold * 1e3:g} ms"))]
        else:
            cands = [dict(certs.delay(unc), label="seed 003 eq. (18)" + (" + uncertainty" if unc else ""))
                     for unc in ((False, True) if model.norm_bounded is not None else (False,))]
        out = []
        for d in cands:
            d["value_ms"] = None if d["value"] is None else d["value"] * 1e3
            d["value_in_unit"] = d["value"]  # in the searched unit (s)
            out.append(d)
        return out
    if (parameter == "mass" or parameter.startswith("mass.")) and design is not None and is_mjcf_model(model):
        from tsfuzzy.controllers.mjcf_margins import identified_mass_margin
        body = "all" if parameter == "mass" else parameter.split(".", 1)[1]
        direction = "down" if limit is not None and limit < start else "up"
        ident = identified_mass_margin(design, body=body, direction=direction)
        if ident is not None:
            d = ident.to_dict()
            d["label"] = "identified range" + (f" (+ sampled h = {hold * 1e3:g} ms)" if sampled else " (Thm 4.1)")
            return [d]
        out = []
        for h, label in [(None, "Thm 4.1 (MuJoCo mass box)")] + (
                [(hold, f"sampled-data h = {hold * 1e3:g} ms (MuJoCo box)")] if sampled else []):
            d = certified_mjcf_mass_margin(design, body=body, direction=direction, control_dt=h).to_dict()
            d["label"] = label
            out.append(d)
        return out
    if parameter == "mass" or parameter.startswith("mass."):
        body = "all" if parameter == "mass" else parameter.split(".", 1)[1]
        direction = "down" if limit is not None and limit < start else "up"
        ths = ("quadratic", "robust") if theorem == "both" or body != "all" else (theorem,)
        out = []
        for d in certs.mass(body, direction):
            th = (d.get("settings") or {}).get("theorem")
            if th in ths:
                out.append({**d, "label": _SHORT[th]})
        return out
    if parameter == "disturbance_gain":
        if design is None or (design.bound or {}).get("kind") not in ("gamma2", "rho2"):
            return []
        if energy_bound is None:
            raise ValueError("--parameter disturbance_gain with an H-infinity design: give --energy-bound B")
        m1 = probe([{"disturbance_gain": 1.0}])[0]
        c = m1.get("certificate") or {}
        if not m1.get("completed") or not c.get("disturbance_energy"):
            raise ValueError("the run at disturbance gain 1 did not complete (or had no disturbance): E_w unknown "
                             f"({m1.get('divergence_reason')!r})")
        d = certified_disturbance_margin(design, float(c["disturbance_energy"]), energy_bound=energy_bound).to_dict()
        d["label"] = "L2 gain (dissipation)"
        return [d]
    return []


def _plot(rows, path: Path) -> None:
    """One panel per (design, parameter): the measured probes and bracket, the certified values."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(rows), 1, figsize=(7, 1.8 + 1.2 * len(rows)), squeeze=False)
    for ax, (label, parameter, r) in zip(axes[:, 0], rows):
        m = r.get("measured")
        if m:
            for p in m["probes"]:
                ax.plot(p["value"], 0, "o", color="tab:green" if p["holds"] else "tab:red")
            lo, hi = m["bracket"]
            if lo is not None:
                ax.axvline(lo, color="tab:green", lw=1, label=f"measured: holds at {lo:g}")
            if hi is not None:
                ax.axvline(hi, color="tab:red", lw=1, label=f"fails at {hi:g}")
        for c, ls in zip(r.get("certified") or [], ("--", ":", "-.")):
            if c.get("value") is not None:
                v = c.get("value_in_unit", c["value"])
                ax.axvline(v, color="tab:blue", ls=ls, label=f"certified {v:.4g} ({c['label']})")
        ax.set_yticks([])
        ax.set_title(f"{label}: {parameter}", fontsize=9)
        ax.set_xlabel(parameter, fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def main(argv=None) -> int:
    from tsfuzzy.controllers.baselines import regulation_policy
    from tsfuzzy.controllers.cli import load_model
    from tsfuzzy.controllers.evaluation import load_source
    from tsfuzzy.envs.grid import check_field
    from tsfuzzy.envs.margins import EnvProbe, margin, worst_case
    from tsfuzzy.models.io import StagingDir, to_jsonable

    args = build_parser().parse_args(argv)
    for name in args.parameter:          # every value checked before any episode runs
        try:
            check_field(name)
        except ValueError as exc:
            raise ValueError(f"--parameter: {exc}") from None
    if args.energy_bound is not None and not (math.isfinite(args.energy_bound) and args.energy_bound > 0):
        raise ValueError(f"--energy-bound must be a positive finite number (the bound B on int z'Qz dt), "
                         f"got {args.energy_bound!r}")
    cfg = config_from_args(args)
    sources = sources_from_args(args, *lqr_weights(args)) if (args.design or args.baseline) else []
    gains = []
    for i, text in enumerate(args.gain):
        K = np.atleast_2d(eval_matrix(text))
        gains.append(K)
        sources.append(load_source(regulation_policy(K), f"gain{i + 1}"))
    if not sources:
        raise ValueError("nothing to evaluate: give --design, --baseline or --gain")
    box = _box(args.worst_case)
    params = args.parameter or ["delay"]
    if not args.limit and not box:
        raise ValueError("give --limit (the margin search) and/or --worst-case boxes")
    if args.limit:
        limits = _per_parameter(args.limit, params, "limit", None)
        starts = _per_parameter(args.start, params, "start", lambda p: 0.0 if p.startswith("delay") else 1.0)
        resols = _per_parameter(args.resolution, params, "resolution", lambda p: None)
    model = load_model(args.model) if args.model else None
    from tsfuzzy.envs.config import env_kwargs, plant_info
    info = plant_info(cfg.env_id)
    kw = env_kwargs(cfg, plant=info)
    hold, step = float(kw["control_dt"]), float(kw.get("physics_dt", info["physics_dt"]))
    results, rows = {}, []
    for src in sources:
        r: dict = {"source": getattr(src, "path", None) or src.kind, "margins": {}}
        probe = EnvProbe(cfg, src, transient=args.transient, converge_tol=args.converge_tol, vector=args.vector)
        design = getattr(src, "design", None)
        certs = None
        if design is not None and hasattr(src, "margin_certificates"):
            certs = src.margin_certificates()      # shared with the probes' certificates
        elif src.label.startswith("gain") and model is not None:
            from tsfuzzy.controllers.coverage import MarginCertificates
            from tsfuzzy.controllers.margins import gains_of

            certs = MarginCertificates(model, gains_of(model, gains[int(src.label[4:]) - 1]))
        for pi, parameter in enumerate(params if args.limit else []):
            m = margin(probe, parameter, starts[pi], limits[pi], criterion=args.criterion,
                       resolution=resols[pi], points_per_round=args.points_per_round)
            entry = {"measured": m.to_dict()}
            print(f"{src.label}: {parameter}: measured {m.message}", file=sys.stderr)
            if certs is not None and not args.no_certified:
                entry["certified"] = _certified(parameter, certs, starts[pi], limits[pi],
                                                theorem=args.theorem, energy_bound=args.energy_bound, probe=probe,
                                                design=design, hold=hold, step=step)
            r["margins"][parameter] = entry
            rows.append((src.label, parameter, entry))
        if box:
            w = worst_case(probe, box, performance=args.performance, mesh=args.mesh, levels=args.levels,
                           method=args.worst_method, max_evals=args.max_evals, seed=args.seed)
            r["worst_case"] = w.to_dict()
            print(f"{src.label}: worst {args.performance} = {w.worst_value:.4g} at {w.worst} "
                  f"({w.episodes} episodes, {args.worst_method})", file=sys.stderr)
        if certs is not None and certs.to_dict():
            r["certified_box"] = certs.to_dict()   # what the probes' certificates were judged against
        results[src.label] = r
    if rows:
        print(f"certified vs measured (criterion {args.criterion}; measured: last value that held, first that failed; "
              ">= / <=: certified up to the search limit)")
        print(f"{'design':16s} {'parameter':18s} {'certified':>10s}  {'theorem':30s} {'holds':>8s} {'fails':>8s}")
        for label, parameter, e in rows:
            m = e["measured"]
            lo, hi = m["bracket"]
            certs = e.get("certified") or [{}]
            for k, c in enumerate(certs):
                v = c.get("value_in_unit", c.get("value")) if c else None
                cv = _fmt(v)
                if c and v is not None and c["bracket"][1] is None and "search limit" in c.get("message", ""):
                    cv = ("<=" if str(c.get("parameter", "")).endswith("_down") else ">=") + cv
                print(f"{label if k == 0 else '':16s} {parameter if k == 0 else '':18s} {cv:>10s}  "
                      f"{c.get('label', '-') if c else '-':30s} {(_fmt(lo) if k == 0 else ''):>8s} "
                      f"{(_fmt(hi) if k == 0 else ''):>8s}")
    with StagingDir(args.out, outputs=("margins.json", "margins.png")) as stage:
        stage.write_json("margins.json", to_jsonable({"env_id": cfg.env_id, "config": cfg.to_dict(),
                                                      "parameters": params if args.limit else [],
                                                      "criterion": args.criterion, "designs": results}))
        if rows:
            _plot(rows, stage.path("margins.png"))
    print(f"wrote {Path(args.out) / 'margins.json'}")
    return 0


def eval_matrix(text: str) -> np.ndarray:
    """A matrix literal [[a, b], [c, d]] (numbers only)."""
    from tsfuzzy.envs.cli import json_array

    return json_array(text, "--gain", "a matrix [[a, b, ...], ...]")


if __name__ == "__main__":
    run_main(lambda: main(sys.argv[1:]), user_errors())
