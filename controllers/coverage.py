"""Which certificate covers a run: the design's own theorem, or a margin certificate of its gains.

One certified story for rollouts, sweeps (every backend) and ``scripts/margins.py``.  A run is
covered, for its input delay and its masses, by

* the design's theorem, when the run meets its hypotheses: no input delay (or one up to the
  design's own ``tau_bar``, seed 003's delay theorem, whose behaviour is unchanged) and masses
  the model covers (its nominal masses; for a robust design the ranges of its uncertain model,
  :func:`controllers.evaluation.mass_issue`).  The design's bound (J0, gamma^2, decay rate, ...)
  is then the claim checked;
* otherwise the *margin certificates* of the design's gains (:mod:`controllers.margins`, the
  functions and settings ``scripts/margins.py`` prints, computed once per design by
  :class:`MarginCertificates` and cached):

  - a delay up to the certified delay margin: seed 003 eq. (18) rows 1-4 and (21) with the gains
    fixed, on the model's nominal matrices at the model's nominal masses, or over the model's
    norm-bounded uncertainty (``uncertainty=True``) for every mass the model covers;
  - without delay, masses in the certified mass box: every mass times s, s in [down, up] of
    :func:`controllers.margins.certified_mass_margin` (quadratic stability of the B_i / s models
    or Thm 4.1 over the box, the wider), or one body's mass (Thm 4.1);

  such a run is *certified* for what those certificates prove, asymptotic stability (not the
  design's bound): the check is the ``decaying`` kind's (:mod:`controllers.certificate`: the
  error's envelope over the last quarter of the run below that over the second quarter).

Outside every box the run is *not covered*, and the reason names the numbers ("not covered:
delay 0.1 s exceeds the certified 0.0914 s (...)").  A delay together with masses outside the
model has no joint certificate here (the delay margins hold at the model's masses, the mass
margins without delay): not covered.
"""
from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

__all__ = ["D_GRID", "MarginCertificates", "coverage", "mass_scales"]

#: (d2, d3) pairs of seed 003 eq. (18) tried by every certified delay margin (the best is kept)
D_GRID = ((0.1, 0.1), (0.1, 0.01), (0.01, 0.01), (1.0, 0.1))
#: bisection settings of the certified margins (one set for margins.py, rollouts and sweeps)
DELAY_FIRST_PROBE = 0.05
DELAY_REL_TOL = 1e-2
MASS_REL_TOL = 1e-3
_TOL = 1e-9

_DELAY_LABELS = {False: "seed 003 eq. (18) with the design's gains, nominal T-S matrices at the model's masses",
                 True: "seed 003 eq. (18) with the design's gains over the model's uncertainty"}
_MASS_LABELS = {"quadratic": "quadratic stability of the B_i/s models, nominal T-S matrices",
                "robust": "Thm 4.1 with the design's gains over the mass box"}


class MarginCertificates:
    """The certified margins of one design's gains, each computed on first use and cached.

    ``delay(uncertainty)`` and ``mass(body, direction)`` return the
    :meth:`controllers.margins.CertifiedMargin.to_dict` entries (with ``label``), ``mass`` one
    per theorem; a margin the model cannot have (no rigid-body mass map, no norm-bounded terms)
    is an entry with ``value`` None and the reason in ``message``.  ``d_grid`` overrides the
    (d2, d3) pairs (tests; the CLIs use :data:`D_GRID`).  Picklable: the cache travels with the
    source to the sweep's workers (local, vector and Ray backends)."""

    def __init__(self, model, gains, *, d_grid: Sequence[tuple[float, float]] = D_GRID, solver: str = "auto"):
        self.model, self.gains = model, gains
        self.d_grid, self.solver = tuple(tuple(map(float, p)) for p in d_grid), solver
        self._cache: dict[tuple, Any] = {}

    def delay(self, uncertainty: bool = False) -> dict:
        key = ("delay", bool(uncertainty))
        if key not in self._cache:
            from .margins import certified_delay_margin

            try:
                d = certified_delay_margin(self.model, self.gains, hi=DELAY_FIRST_PROBE, rel_tol=DELAY_REL_TOL,
                                           d_grid=self.d_grid, solver=self.solver,
                                           uncertainty=bool(uncertainty)).to_dict()
            except (ValueError, np.linalg.LinAlgError) as exc:   # a model these LMIs do not take
                d = {"parameter": "delay_s", "value": None, "bracket": [None, None], "message": str(exc)}
            d["label"] = _DELAY_LABELS[bool(uncertainty)]
            self._cache[key] = d
        return self._cache[key]

    def mass(self, body: str = "all", direction: str = "up") -> list[dict]:
        key = ("mass", body, direction)
        if key not in self._cache:
            from .margins import certified_mass_margin

            out = []
            for th in (("quadratic", "robust") if body == "all" else ("robust",)):
                try:
                    d = certified_mass_margin(self.model, self.gains, body=body, theorem=th, direction=direction,
                                              rel_tol=MASS_REL_TOL, solver=self.solver).to_dict()
                except (ValueError, np.linalg.LinAlgError) as exc:   # no mass map for this plant / model
                    d = {"parameter": f"mass_scale_{direction}", "value": None, "bracket": [None, None],
                         "message": str(exc), "settings": {"body": body, "theorem": th}}
                d["label"] = _MASS_LABELS[th]
                out.append(d)
            self._cache[key] = out
        return self._cache[key]

    def best_mass(self, body: str, direction: str) -> dict | None:
        """The widest certified entry of :meth:`mass` (None if no theorem certifies any)."""
        got = [d for d in self.mass(body, direction) if d.get("value") is not None]
        if not got:
            return None
        return (max if direction == "up" else min)(got, key=lambda d: d["value"])

    def to_dict(self) -> dict:
        """Every margin computed so far (for summary.json, metrics.json and margins.json)."""
        out: dict[str, Any] = {}
        for key, v in sorted(self._cache.items(), key=lambda kv: str(kv[0])):
            if key[0] == "delay":
                out["delay_uncertain" if key[1] else "delay"] = _brief(v)
            else:
                out[f"mass.{key[1]}.{key[2]}" if key[1] != "all" else f"mass.{key[2]}"] = [_brief(d) for d in v]
        return out


def _brief(d: Mapping) -> dict:
    return {k: d.get(k) for k in ("label", "value", "bracket", "message")}


def mass_scales(masses, names: Sequence[str], nominal: Mapping[str, float]) -> dict[str, tuple[float, float]]:
    """{body: (min, max)} of the run's masses over ``nominal`` (arrays (N+1, bodies))."""
    m = np.asarray(masses, dtype=float).reshape(-1, len(names)) if len(names) else np.zeros((0, 0))
    if m.size == 0:
        return {}
    return {b: (float(m[:, i].min()) / float(nominal[b]), float(m[:, i].max()) / float(nominal[b]))
            for i, b in enumerate(names)}


def _off(scales: Mapping[str, tuple[float, float]]) -> dict:
    return {b: s for b, s in scales.items() if abs(s[0] - 1) > _TOL or abs(s[1] - 1) > _TOL}


def _fmt_scale(lo: float, hi: float) -> str:
    return f"{hi:.4g}" if abs(hi - lo) <= _TOL else f"[{lo:.4g}, {hi:.4g}]"


def _delay_cover(margins: MarginCertificates, delay: float, nominal_masses: bool, uncertain: bool):
    """(covered text, reason text): the delay against the certified delay margins (the nominal
    one first, at nominal masses; the one over the model's uncertainty only if that does not
    cover the delay, so a rollout solves no more LMIs than it needs)."""
    which = ([False] if nominal_masses else []) + ([True] if uncertain else [])
    cands = []
    for unc in which:
        cands.append(margins.delay(unc))
        v = cands[-1].get("value")
        if v is not None and delay <= v * (1 + 1e-12):
            break
    got = [c for c in cands if c.get("value") is not None]
    if not cands:
        return None, (f"not covered: input delay {delay:g} s with masses off the model's nominal ones: the model "
                      "has no uncertainty that covers them, and the nominal delay margin holds at nominal masses")
    if not got:
        return None, (f"not covered: input delay {delay:g} s, and no delay is certified for these gains "
                      f"({cands[0]['label']}: {cands[0]['message']})")
    best = max(got, key=lambda c: c["value"])
    if delay <= best["value"] * (1 + 1e-12):
        return f"delay {delay:g} s within the certified {best['value']:.4g} s ({best['label']})", None
    return None, f"not covered: delay {delay:g} s exceeds the certified {best['value']:.4g} s ({best['label']})"


def _mass_cover(margins: MarginCertificates, off: dict, model_issue: str):
    """(covered text, reason text): masses outside the model against the certified mass box."""
    vals = set(off.values())
    if len(off) > 1 and len(vals) > 1:
        return None, (f"not covered: {model_issue}; the certified mass margins scale every mass together or one "
                      f"body, not {', '.join(f'{b} x {_fmt_scale(*s)}' for b, s in off.items())}")
    body = "all" if len(off) > 1 or set(off) == set(_bodies(margins)) else next(iter(off))
    lo, hi = next(iter(vals))
    what = "mass scale" if body == "all" else f"{body} mass scale"
    box = []
    for direction, need in (("down", lo < 1 - _TOL), ("up", hi > 1 + _TOL)):
        if not need:
            continue
        c = margins.best_mass(body, direction)
        if c is None:
            why = margins.mass(body, direction)[0].get("message", "")
            return None, f"not covered: {model_issue}; no {what} {direction} of 1 is certified ({why})"
        ok = lo >= c["value"] * (1 - 1e-12) if direction == "down" else hi <= c["value"] * (1 + 1e-12)
        box.append((direction, c, ok))
    lo_c = next((c["value"] for d, c, _ in box if d == "down"), 1.0)
    hi_c = next((c["value"] for d, c, _ in box if d == "up"), 1.0)
    labels = "; ".join(dict.fromkeys(c["label"] for _, c, _ in box))
    if all(ok for *_, ok in box):
        return f"{what} {_fmt_scale(lo, hi)} within the certified [{lo_c:.4g}, {hi_c:.4g}] ({labels})", None
    bad = next((d, c) for d, c, ok in box if not ok)
    side = "below" if bad[0] == "down" else "exceeds"
    return None, (f"not covered: {what} {_fmt_scale(lo, hi)} {side} the certified {bad[1]['value']:.4g} "
                  f"({bad[1]['label']}; {model_issue})")


def _bodies(margins: MarginCertificates) -> tuple[str, ...]:
    from .mass_box import mass_bodies

    try:
        return mass_bodies(margins.model)
    except ValueError:
        return ()


def coverage(design, margins: MarginCertificates | None, *, delay: float, scales: Mapping[str, tuple[float, float]],
             model_issue: str) -> dict[str, list[str]]:
    """``{"delay": [...], "masses": [...], "covered": [...]}`` for the run's ``delay`` (s) and
    mass ``scales`` ({body: (min, max)} over the model's nominal masses), given ``model_issue``
    ("" if the design's model covers the masses; :func:`controllers.evaluation.mass_issue`).
    ``delay`` and ``masses`` are broken hypotheses (the run is not covered; a delay together with
    masses outside the model is under ``delay``), ``covered`` the margin certificates that cover
    the hypotheses the design's theorem does not (module docstring); all empty: the design's
    theorem applies.  ``margins`` None: no margin certificates (the design's theorem alone)."""
    b, params = dict(design.bound or {}), design.params or {}
    tau_bar = b.get("tau_bar", params.get("tau_bar"))
    delay = float(delay or 0.0)
    out: dict[str, list[str]] = {"delay": [], "masses": [model_issue] if model_issue else [], "covered": []}
    if tau_bar is not None:                      # a delay theorem of its own (seed 003): unchanged
        if delay > float(tau_bar) * (1 + 1e-12):
            out["delay"].append(f"input delay {delay * 1e3:g} ms exceeds the design's tau_bar "
                                f"{float(tau_bar) * 1e3:g} ms")
        return out
    if delay <= 0 and not model_issue:
        return out
    if margins is None:
        if delay > 0:
            out["delay"].append(f"input delay {delay * 1e3:g} ms: the theorem assumes none")
        return out
    off = _off(scales)
    if delay > 0 and model_issue:
        return {"delay": [f"not covered: input delay {delay:g} s together with {model_issue}: the delay margins "
                          "are certified at the masses the model covers, the mass margins without delay"],
                "masses": [], "covered": []}
    if delay > 0:
        ok, why = _delay_cover(margins, delay, not off, design.model.norm_bounded is not None)
        return {"delay": [why] if why else [], "masses": [], "covered": [ok] if ok else []}
    ok, why = _mass_cover(margins, off, model_issue) if off else (None, model_issue)
    return {"delay": [], "masses": [why] if why else [], "covered": [ok] if ok else []}
