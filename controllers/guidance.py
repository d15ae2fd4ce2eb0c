"""Design guidance for identified models: what carries an infeasible design, what to shrink, the
next command; and the sampled-data check of a design against its plant's control period.

Infeasibility (:func:`diagnose_infeasible`).  The solver's certificate names LMI families
(``InfeasibleDesign.families``); for a model identified from MuJoCo the user can change the model,
not the LMIs, so the diagnosis re-solves the theorem on variants of the model:

1. the nominal model (the identified bands dropped): feasible -> the *bands* carry the
   infeasibility.  Then each state row's bands alone are dropped (which rows carry it) and the
   bands are scaled by c in (0, 1) (bisection: the largest c that is feasible).  What to shrink:
   the inflation (``--inflate``), the method (``--method ls`` gives narrower bands when the
   advice says so), the domain of the state whose range the culprit rows' bands grow with;
2. nominal infeasible -> each rule alone (its A_i, B_i): rules infeasible alone carry it (their
   region of the domain is not stabilizable with this theorem): shrink the domain of that rule's
   premise variable;
3. every rule feasible alone -> the rules cannot share one Lyapunov function: fewer premise sets,
   a smaller domain, or a less conservative relaxation.

The next command is the identification's own command line (``meta["identification"]["command"]``,
written by ``scripts/identify.py``) with the change applied.

Control period (:func:`sampled_report`).  ``controllers.sampled.zoh_check`` (necessary: every
frozen sampled loop stable at period h) and ``certified_period`` (sufficient: the sampled-data
LKF certificate) at the plant's control period; :func:`as_sampled_design` makes the held loop's
stability the design's certificate (kind ``"stable"``, checked per run with the run's delay by
``controllers.certificate``; measured as a decaying envelope, ``bound["measure"] = "decaying"``:
the certificate proves stability at an unknown rate), keeping the theorem's bound under
``bound["theorem"]``.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable, Sequence

import numpy as np

from tsfuzzy.models.ts_model import TSModel

__all__ = ["band_model", "rule_model", "diagnose_infeasible", "sampled_report", "as_sampled_design",
           "next_identify_command"]


def band_model(model: TSModel, scale: float = 1.0, drop_rows: Sequence[int] = ()) -> TSModel:
    """The identified model with its bands (``meta["identification"]["delta_A"/"delta_B"]``)
    scaled by ``scale`` and the rows ``drop_rows`` without bands (scale 0: the nominal model)."""
    from tsfuzzy.models.uncertainty import NormBounded

    ident = (model.meta or {}).get("identification") or {}
    if "delta_A" not in ident:
        raise ValueError(f"model {model.name!r} has no identified bands (meta identification delta_A)")
    dA = np.asarray(ident["delta_A"], dtype=float) * scale
    dB = np.asarray(ident["delta_B"], dtype=float) * scale
    for l in drop_rows:
        dA[:, l, :] = 0.0
        dB[:, l, :] = 0.0
    nb = NormBounded.from_interval_bounds(dA, dB) if (dA > 0).any() or (dB > 0).any() else None
    return model.with_(norm_bounded=nb)


def rule_model(model: TSModel, i: int) -> TSModel:
    """Rule ``i`` alone (its A_i, B_i; nominal), a one-rule model."""
    return TSModel.linear(model.A[i], model.B[i], name=f"{model.name}_rule{i + 1}", x_eq=model.x_eq, u_eq=model.u_eq,
                          domain=model.domain, state_names=model.state_names, input_names=model.input_names)


def _rule_label(model: TSModel, i: int) -> str:
    rule = model.rule_base.rules[i]
    by = {p.name: p for p in model.rule_base.premises}
    bits = []
    for name, s in rule.items():
        c = getattr(by[name].sets[s], "center", None)
        bits.append(f"{name} {s}" + ("" if c is None else f" (centre {c:.4g})"))
    return f"rule {i + 1}: " + (", ".join(bits) or "everywhere")


def _premise_state(model: TSModel, i: int) -> int | None:
    by = {p.name: p for p in model.rule_base.premises}
    for name in model.rule_base.rules[i]:
        return int(by[name].state)
    return None


def diagnose_infeasible(model: TSModel, solve: Callable[[TSModel], bool], *,
                        solve_nominal: Callable[[TSModel], bool] | None = None, bisections: int = 3,
                        alternatives: Sequence[tuple[str, Callable[[TSModel], bool]]] = ()) -> dict:
    """What carries the infeasibility of a design on ``model`` (module docstring).

    ``solve(model) -> bool``: the same theorem on a model variant (True: feasible);
    ``solve_nominal`` the theorem's nominal form (default ``solve``) for variants without bands;
    ``alternatives``: (design flags, solve) tried first on the model as it is (e.g. a smaller
    decay rate): the first feasible one is the cause ("parameter").
    Returns {"cause": "parameter" | "bands" | "rules" | "coupling", "rows", "band_scale", "rules",
    "shrink", "change", "design_flags", "solves"} ("change": the identify flags to change,
    :func:`next_identify_command`).
    """
    nominal = solve_nominal or solve
    names = list(model.state_names)
    out: dict = {"rows": [], "rules": [], "band_scale": None, "solves": 0, "change": {}, "design_flags": None}
    ident = (model.meta or {}).get("identification") or {}
    has_bands = model.norm_bounded is not None and "delta_A" in ident

    def run(fn, m):
        out["solves"] += 1
        return fn(m)

    for flags, fn in alternatives:
        if run(fn, model):
            out.update(cause="parameter", design_flags=flags, shrink=[flags],
                       text="the theorem's parameters carry the infeasibility: the same model is feasible with "
                            + flags)
            return out

    if has_bands and run(nominal, band_model(model, 0.0)):
        out["cause"] = "bands"
        dA = np.asarray(ident["delta_A"], dtype=float)
        dB = np.asarray(ident["delta_B"], dtype=float)
        band_rows = [l for l in range(model.n_states) if (dA[:, l] > 0).any() or (dB[:, l] > 0).any()]
        alone = [l for l in band_rows if len(band_rows) > 1 and run(solve, band_model(model, 1.0, [l]))]
        out["rows"] = [names[l] for l in (alone or band_rows)]
        lo, hi = 0.0, 1.0
        for _ in range(bisections):
            mid = 0.5 * (lo + hi)
            if run(solve, band_model(model, mid)):
                lo = mid
            else:
                hi = mid
        out["band_scale"] = lo
        rows = alone or band_rows
        dom = model.domain.state if model.domain is not None else None
        if dom is not None:
            xs = np.abs(np.asarray(dom, dtype=float)).max(axis=1)
            contrib = np.einsum("rlk,k->lk", dA[:, rows], xs)
            k = int(np.argmax(contrib.max(axis=0)))
            out["grows_with"] = names[k]
        else:
            k = None
        inflate = float(ident.get("inflate", 0.0) or 0.0)
        tips = []
        if inflate > 0:
            tips.append(f"--inflate {inflate:g} -> 0 (the bands times {1 + inflate:g})")
            out["change"]["inflate"] = 0.0
        if ident.get("method") == "interval":
            tips.append("--method ls (check the identification's method advice)")
        if k is not None:
            scale = max(lo, 0.25) if lo > 0 else 0.5
            tips.append(f"a smaller --domain for {names[k]} (x{scale:.2g}: the bands of "
                        f"{', '.join(names[l] for l in rows)} grow with it)")
            out["change"].setdefault("domain_scale", {k: scale})
        out["shrink"] = tips
        out["text"] = ("the identified uncertainty bands carry the infeasibility: the nominal model is feasible, "
                       + (f"dropping the bands of {', '.join(out['rows'])} alone makes it feasible, " if alone else
                          f"the bands of rows {', '.join(out['rows'])} together carry it, ")
                       + (f"and it is feasible with the bands scaled by {lo:.3g} (not {hi:.3g})" if lo > 0 else
                          f"and it is not feasible with the bands scaled by {hi:.3g}")
                       + "; shrink: " + "; ".join(tips))
        return out
    rules = []
    for i in range(model.n_rules):
        if model.n_rules > 1 and not run(nominal, rule_model(model, i)):
            rules.append(i)
    if rules:
        out["cause"] = "rules"
        out["rules"] = [_rule_label(model, i) for i in rules]
        ks = sorted({k for k in (_premise_state(model, i) for i in rules) if k is not None})
        out["shrink"] = [f"a smaller --domain for {names[k]} (the rules at its edge are not stabilizable with this "
                         "theorem)" for k in ks]
        if ks:
            out["change"]["domain_scale"] = {k: 0.5 for k in ks}
        out["text"] = ("the rules " + "; ".join(out["rules"]) + " are infeasible alone (nominal): "
                       + ("; ".join(out["shrink"]) or "change the theorem's parameters (decay rate, weights)"))
        return out
    out["cause"] = "coupling"
    out["shrink"] = ["fewer premise sets (--premise STATE:K with a smaller K)", "a smaller --domain",
                     "another --relaxation"]
    out["text"] = ("every rule is feasible alone" + (" and the nominal model is not" if has_bands else "")
                   + ": the rules cannot share one Lyapunov function; " + "; ".join(out["shrink"]))
    if model.rule_base.premises:
        out["change"]["fewer_sets"] = True
    return out


def next_identify_command(model: TSModel, change: dict, out_path: str | None = None) -> str | None:
    """The identification's command line (``meta["identification"]["command"]``) with ``change``
    applied ({"inflate": v, "domain_scale": {state: factor}, "fewer_sets": True}); None without one."""
    ident = (model.meta or {}).get("identification") or {}
    cmd = list(ident.get("command") or [])
    if not cmd:
        return None
    args = cmd[1:]

    def set_flag(flag, value):
        for i, a in enumerate(args):
            if a == flag and i + 1 < len(args):
                args[i + 1] = value
                return
            if a.startswith(flag + "="):
                args[i] = f"{flag}={value}"
                return
        args.extend([flag, value])

    def get_flag(flag):
        for i, a in enumerate(args):
            if a == flag and i + 1 < len(args):
                return args[i + 1]
            if a.startswith(flag + "="):
                return a.split("=", 1)[1]
        return None

    if "inflate" in change:
        set_flag("--inflate", f"{change['inflate']:g}")
    ds = change.get("domain_scale") or {}
    dom = get_flag("--domain")
    if ds and dom:
        pairs = [tuple(float(v) for v in p.split(":")) for p in dom.split(",")]
        c = np.asarray(model.x_eq, dtype=float) if model.x_eq is not None else np.zeros(len(pairs))
        for k, f in ds.items():
            lo, hi = pairs[k]
            mid = c[k] if lo <= c[k] <= hi else 0.5 * (lo + hi)
            pairs[k] = (mid - f * (mid - lo), mid + f * (hi - mid))
        set_flag("--domain", ",".join(f"{lo:.4g}:{hi:.4g}" for lo, hi in pairs))
    if change.get("fewer_sets"):
        for i, a in enumerate(args):
            if a == "--premise" and i + 1 < len(args):
                head, _, k = args[i + 1].rpartition(":")
                if k.isdigit() and int(k) > 2:
                    args[i + 1] = f"{head}:{int(k) - 1}"
    if out_path is not None:
        set_flag("--out", out_path)
    quoted = [a if (a and all(ch.isalnum() or ch in "._-/:,=+" for ch in a)) else repr(a) for a in args]
    # a value starting with '-' after a flag must be joined with '=' for argparse
    joined, i = [], 0
    while i < len(quoted):
        a = quoted[i]
        if a.startswith("--") and "=" not in a and i + 1 < len(quoted) and quoted[i + 1].startswith("-") \
                and not quoted[i + 1].startswith("--") and len(quoted[i + 1]) > 1 and quoted[i + 1][1:2].isdigit():
            joined.append(f"{a}={quoted[i + 1]}")
            i += 2
            continue
        joined.append(a)
        i += 1
    return "python scripts/identify.py " + " ".join(joined)


# ------------------------------------------------------------------------------ sampled data
def sampled_report(design, control_dt: float, delay: float = 0.0) -> dict:
    """The design at control period ``control_dt`` (and ``delay``): the frozen sampled loops
    (``zoh_check``, necessary) and the sampled-data certificate (``certified_period``,
    sufficient).  Returns {"control_dt", "delay", "spectral_radius", "stable", "necessary_period",
    "certified_period", "certified" (control_dt <= certified period), "text"}."""
    from .sampled import certified_period, control_period_hypothesis
    from .zoh import zoh_check

    robust = False if (design.params or {}).get("robust") is False else None
    z = zoh_check(design.model, design.gains, design.law, float(control_dt), float(delay), robust=robust)
    cp = certified_period(design, float(delay))
    ok = float(control_dt) <= cp["max_period"]
    ms = lambda s: "inf" if not math.isfinite(s) else f"{s * 1e3:.4g} ms"  # noqa: E731
    if ok:
        text = (f"control period {ms(control_dt)}: certified by the sampled-data LKF (controllers.sampled, all ordered "
                f"rule pairs{', the identified bands' if cp['robust'] else ''}) up to {ms(cp['max_period'])}; "
                f"frozen sampled loops stable up to {ms(z['max_period'])} (spectral radius {z['spectral_radius']:.4g} "
                f"at {ms(control_dt)})")
    else:
        why = control_period_hypothesis(design, float(control_dt), float(delay))
        text = (f"{why}; frozen spectral radius {z['spectral_radius']:.4g} at {ms(control_dt)}: "
                + ("the held loop is unstable there: smaller gains (larger --R, a smaller --decay-rate) or a shorter "
                   "control period" if not z["stable"] else
                   "the held loop may be stable but is not certified: smaller gains or a shorter control period"))
    return {"control_dt": float(control_dt), "delay": float(delay), "spectral_radius": z["spectral_radius"],
            "stable": bool(z["stable"]), "necessary_period": z["max_period"], "certified_period": cp["max_period"],
            "certified": ok, "robust": cp["robust"], "text": text}


def as_sampled_design(design, report: dict):
    """``design`` whose certificate is its held loop's stability at the plant's control period
    (kind ``"stable"``; ``controllers.certificate`` re-checks each run's period and delay with
    ``controllers.sampled``); the theorem's own bound is kept as ``bound["theorem"]``."""
    bound = {"kind": "stable", "value": float("nan"), "measure": "decaying",
             "sampled_data": {k: report[k] for k in ("control_dt", "delay", "certified_period", "necessary_period",
                                                      "spectral_radius", "robust")},
             "theorem": dict(design.bound or {})}
    return dataclasses.replace(design, bound=bound)
