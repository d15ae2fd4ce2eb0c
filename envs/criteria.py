"""Criteria and performance measures of the margin and worst-case searches (:mod:`envs.margins`,
whose module docstring defines them; every name here is importable from there too)."""
from __future__ import annotations

import math
from typing import Any, Callable, Mapping

import numpy as np

__all__ = ["envelope_ratio", "criterion", "performance"]


def envelope_ratio(t: np.ndarray, e: np.ndarray) -> float:
    """peak of max_i |e_i| over the last quarter of the run / peak over the second quarter
    (< 1: decaying; inf if the second quarter is exactly zero and the last is not)."""
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(e, dtype=float)).reshape(len(t), -1).max(axis=1)
    T0, T1 = t[0], t[-1]
    q2 = a[(t >= T0 + 0.25 * (T1 - T0)) & (t < T0 + 0.5 * (T1 - T0))]
    q4 = a[t >= T0 + 0.75 * (T1 - T0)]
    if q2.size == 0 or q4.size == 0:
        return math.inf
    p2, p4 = float(q2.max()), float(q4.max())
    if not (math.isfinite(p2) and math.isfinite(p4)):
        return math.inf
    if p2 == 0.0:
        return 0.0 if p4 == 0.0 else math.inf
    return p4 / p2


def criterion(spec: Any) -> tuple[str, Callable[[Mapping[str, Any]], bool]]:
    """(name, metrics -> bool) of a criterion (module docstring)."""
    if callable(spec):
        return getattr(spec, "__name__", "custom"), spec
    if not isinstance(spec, str):
        raise ValueError(f"criterion must be a name or a callable, got {spec!r}")
    s = spec.replace(" ", "")
    if s == "converged":
        return s, lambda m: bool(m["converged"]) and not m["diverged"]
    if s == "not_diverged":
        return s, lambda m: not m["diverged"]
    if s == "decaying":
        return s, lambda m: (not m["diverged"]) and m["envelope_ratio"] < 1.0
    if s == "certificate":
        def cert(m):
            c = m.get("certificate") or {}
            if c.get("kind", "none") == "none":
                raise ValueError("criterion 'certificate': the source has no certificate")
            return c.get("holds") is True
        return s, cert
    if s == "certified":      # the certificate applies (the design's, or its margin certificates) and holds
        def certified(m):
            c = m.get("certificate") or {}
            if c.get("kind", "none") == "none":
                raise ValueError("criterion 'certified': the source has no certificate")
            return c.get("applies") is True and c.get("holds") is True
        return s, certified
    if s.startswith("error<="):
        try:
            bound = float(s[len("error<="):])
        except ValueError:
            raise ValueError(f"criterion {spec!r}: use error<=B with a number B") from None
        if not (bound > 0 and math.isfinite(bound)):
            raise ValueError(f"criterion {spec!r}: the bound must be a positive number")
        return s, lambda m: (not m["diverged"]) and m["error_after_transient"] is not None \
            and m["error_after_transient"] <= bound
    if s.startswith("energy<="):
        try:
            bound = float(s[len("energy<="):])
        except ValueError:
            raise ValueError(f"criterion {spec!r}: use energy<=B with a number B") from None
        if not (bound > 0 and math.isfinite(bound)):
            raise ValueError(f"criterion {spec!r}: the bound must be a positive number")

        def energy(m):
            c = m.get("certificate") or {}
            e = c.get("output_energy", c.get("error_energy"))
            if c.get("kind") not in ("gamma2", "rho2"):
                raise ValueError(f"criterion {spec!r} needs an H-infinity certificate (gamma2 / rho2), got "
                                 f"{c.get('kind')!r}")
            return bool(m.get("completed", True)) and e is not None and math.isfinite(e) and e <= bound
        return s, energy
    raise ValueError(f"unknown criterion {spec!r}; criteria: converged, not_diverged, decaying, certificate, "
                     "certified, error<=B, energy<=B, or a callable metrics -> bool")


def performance(spec: Any) -> tuple[str, Callable[[Mapping[str, Any]], float]]:
    """(name, metrics -> float, larger = worse) of a performance measure (module docstring).
    A diverged episode scores +inf."""
    if callable(spec):
        return getattr(spec, "__name__", "custom"), spec
    if spec == "J_ratio":
        def ratio(m):
            if m["diverged"]:
                return math.inf
            c = m.get("certificate") or {}
            if c.get("measured") is None or not c.get("bound"):
                raise ValueError("performance 'J_ratio' needs a certificate with a measured value and a bound "
                                 f"(got kind {c.get('kind')!r}, reasons {c.get('reasons')})")
            return float(c["measured"]) / float(c["bound"])
        return spec, ratio
    if isinstance(spec, str):
        def metric(m):
            if m["diverged"]:
                return math.inf
            if spec not in m:
                raise ValueError(f"unknown performance metric {spec!r}")
            v = m[spec]
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ValueError(f"performance metric {spec!r} is not a number ({v!r})")
            return float(v)
        return spec, metric
    raise ValueError(f"performance must be 'J_ratio', a metric name or a callable, got {spec!r}")
