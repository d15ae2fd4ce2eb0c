"""How good an identified model is *for control design*, measured on the user's MJCF.

:func:`identification_diagnostics` reports, for a model from :func:`models.identify.identify_mujoco`:

* the *centre rule* (the rule with the largest membership at the operating point) and its error
  against the true linearization there (central differences of MuJoCo's x', the Jacobians
  :func:`models.identify.linearize` uses): ``max |A_c - A|``, ``max |B_c - B|`` and the same
  relative to ``max |A|``, ``max |B|``.  The nominal part of a design acts through the centre rule
  near the equilibrium, so a centre rule far from the Jacobians is a model the loop does not have;
* the band widths: per state row, the largest half-width the norm-bounded terms reach on the
  domain (worst rule, at the domain's corner: sum_k |dA_lk| max|x_k| + sum_j |dB_lj| max|u_j|)
  and the mean half-width over the validation samples.  Robust theorems (Thm 2.1, 4.1, ...) must
  absorb these bands: wide bands make them infeasible;
* the coverage on the training and the fresh validation samples; coverage < 1 is a warning: the
  robust certificates assume every x' lies inside the bands.

:func:`compare_methods` identifies the same samples by the interval LP (thesis eq. 2.17) and by
weighted least squares and says which fits control design and why (:func:`advice`).
"""
from __future__ import annotations

import numpy as np

from ..ts_model import TSModel

__all__ = ["identification_diagnostics", "centre_rule", "band_widths", "advice", "compare_methods",
           "format_diagnostics"]


def centre_rule(model: TSModel, x_eq) -> int:
    """Index of the rule with the largest membership at the absolute state ``x_eq`` (the
    model's own coordinates are used: deviations when it has an operating point)."""
    x = np.asarray(x_eq, dtype=float).reshape(-1)
    if model.x_eq is not None:
        x = x - model.x_eq
    mu = np.asarray(model.memberships(x[None]), dtype=float).reshape(-1)
    return int(np.argmax(mu))


def band_widths(model: TSModel) -> np.ndarray | None:
    """Per state row, the largest half-width of the identified bands on the domain (worst rule,
    domain corner): sum_k |dA_i,lk| max|x_k| + sum_j |dB_i,lj| max|u_j|; None without bands."""
    ident = (model.meta or {}).get("identification", {})
    if "delta_A" not in ident or model.domain is None or model.domain.state is None:
        return None
    dA, dB = np.asarray(ident["delta_A"], dtype=float), np.asarray(ident["delta_B"], dtype=float)
    xs = np.abs(np.asarray(model.domain.state, dtype=float)).max(axis=1)
    us = (np.abs(np.asarray(model.domain.input, dtype=float)).max(axis=1) if model.domain.input is not None
          else np.zeros(dB.shape[2]))
    return (np.einsum("rlk,k->rl", dA, xs) + np.einsum("rlj,j->rl", dB, us)).max(axis=0)


def identification_diagnostics(model: TSModel, system, *, x_eq=None, u_eq=None, step: float = 1e-6) -> dict:
    """The diagnostics of the module docstring for ``model`` identified from ``system`` (a
    :class:`~models.identify.mujoco_system.MujocoSystem`).  The operating point is the model's
    (``x_eq``, ``u_eq``), else the one given, else the equilibrium near the origin."""
    from .mujoco import _jacobians, find_equilibrium

    if model.x_eq is not None:
        xe, ue, where = model.x_eq, model.u_eq, "the model's operating point"
    elif x_eq is not None:
        xe = np.asarray(x_eq, dtype=float)
        ue = np.zeros(system.m) if u_eq is None else np.asarray(u_eq, dtype=float)
        where = "the given operating point"
    else:
        try:
            xe, ue = find_equilibrium(system)
            where = "the equilibrium nearest the origin"
        except ValueError:
            xe, ue, where = np.zeros(system.n), np.zeros(system.m), "the origin (no equilibrium found near it)"

    def f(x, u):
        return system.xdot(x[None], u[None])[0]

    A, B = _jacobians(f, np.asarray(xe, float), np.asarray(ue, float), step)
    c = centre_rule(model, xe)
    dA, dB = np.abs(model.A[c] - A), np.abs(model.B[c] - B)
    ident = (model.meta or {}).get("identification", {})
    val = ident.get("validation") or {}
    train = ident.get("train_coverage") or {}
    bw = band_widths(model)
    op = {"x": np.asarray(xe).tolist(), "u": np.asarray(ue).tolist(), "where": where}
    out = {"method": ident.get("method"), "operating_point": op,
           "centre_rule": c, "linearization": {"A": A.tolist(), "B": B.tolist()},
           "centre_error_A": float(dA.max()), "centre_error_B": float(dB.max()),
           "centre_error_A_rel": float(dA.max() / max(np.abs(A).max(), 1e-300)),
           "centre_error_B_rel": float(dB.max() / max(np.abs(B).max(), 1e-300)),
           "centre_error_where": _worst_entry(dA, dB, system.state_names),
           "band_half_width": None if bw is None else bw.tolist(),
           "band_mean_half_width": val.get("mean_half_width"),
           "coverage_train": train.get("coverage"), "coverage_validation": val.get("coverage"),
           "n_outside_validation": val.get("n_outside"), "n_validation": val.get("n_samples"),
           "worst_excess": val.get("worst_excess")}
    out["warnings"] = _warnings(out)
    return out


def _worst_entry(dA, dB, names) -> str:
    if dA.max() >= dB.max():
        i, k = np.unravel_index(int(np.argmax(dA)), dA.shape)
        return f"A[{names[i]}, {names[k]}]"
    i, k = np.unravel_index(int(np.argmax(dB)), dB.shape)
    return f"B[{names[i]}, input {k + 1}]"


def _warnings(d: dict) -> list[str]:
    w = []
    for kind in ("train", "validation"):
        cov = d.get(f"coverage_{kind}")
        if cov is not None and cov < 1.0:
            extra = (f" ({d['n_outside_validation']} of {d['n_validation']} fresh samples outside, worst excess "
                     f"{d['worst_excess']:.3g})" if kind == "validation" else "")
            w.append(f"{kind} coverage {cov:.4f} < 1{extra}: x' leaves the model's bands there, and a robust "
                     "certificate (Thm 2.1/4.1, ...) assumes it never does; widen the bands (--inflate), sample "
                     "more (--samples) or shrink the domain")
    if d["centre_error_A_rel"] > 0.25 or d["centre_error_B_rel"] > 0.25:
        w.append(f"the centre rule (rule {d['centre_rule'] + 1}) is {d['centre_error_A']:.3g} (A) / "
                 f"{d['centre_error_B']:.3g} (B) off the true linearization at {d['operating_point']['where']} "
                 f"(worst {d['centre_error_where']}): a nominal design sees another plant near the equilibrium")
    return w


def advice(diags: dict[str, dict]) -> str:
    """Which method fits control design (``diags``: method -> diagnostics), and why: coverage
    first (a certificate is only as good as the bands' containment), then the band widths the
    robust LMIs must absorb (relative, summed over rows), then the centre rule's distance from
    the linearization."""
    def key(item):
        m, d = item
        cov = d.get("coverage_validation")
        cov = 1.0 if cov is None else cov
        bw = np.asarray(d.get("band_half_width") or [0.0], dtype=float)
        return (-(cov >= 1.0), float(bw.sum()), d["centre_error_A_rel"] + d["centre_error_B_rel"])

    ranked = sorted(diags.items(), key=key)
    best, bd = ranked[0]
    parts = []
    for m, d in ranked[1:]:
        why = []
        cb, co = bd.get("coverage_validation"), d.get("coverage_validation")
        if cb is not None and co is not None and cb != co:
            why.append(f"validation coverage {cb:.4f} vs {co:.4f}")
        bb, bo = np.sum(bd.get("band_half_width") or [0]), np.sum(d.get("band_half_width") or [0])
        if bo > 0 and bb != bo:
            why.append(f"bands {100 * (1 - bb / bo):.0f} % narrower (sum of worst half-widths {bb:.3g} vs {bo:.3g})"
                       if bb < bo else f"bands wider (sum {bb:.3g} vs {bo:.3g})")
        why.append(f"centre rule {bd['centre_error_A']:.3g} / {bd['centre_error_B']:.3g} from the linearization "
                   f"(A / B) vs {d['centre_error_A']:.3g} / {d['centre_error_B']:.3g}")
        parts.append(f"against {m}: " + ", ".join(why))
    return (f"method advice: {best} fits control design here ({'; '.join(parts)}); robust designs need coverage 1 "
            "and narrow bands, nominal ones a centre rule close to the linearization")


def compare_methods(identify, methods=("interval", "ls"), **kw) -> dict[str, dict]:
    """Diagnostics per method: ``identify(method=...) -> (model, system)`` for each."""
    out = {}
    for m in methods:
        model, system = identify(method=m, **kw)
        out[m] = identification_diagnostics(model, system)
    return out


def format_diagnostics(d: dict) -> list[str]:
    """Printable lines of one method's diagnostics."""
    bw = d.get("band_half_width")
    lines = [f"  centre rule {d['centre_rule'] + 1} vs the linearization at {d['operating_point']['where']}: "
             f"max |A_c - A| = {d['centre_error_A']:.4g} ({100 * d['centre_error_A_rel']:.1f} %), "
             f"max |B_c - B| = {d['centre_error_B']:.4g} ({100 * d['centre_error_B_rel']:.1f} %), worst "
             f"{d['centre_error_where']}"]
    if bw is not None:
        lines.append(f"  band half-widths per row (worst rule, domain corner) {np.round(bw, 4).tolist()}"
                     + ("" if d.get("band_mean_half_width") is None else
                        f", mean on the validation samples {np.round(d['band_mean_half_width'], 4).tolist()}"))
    return lines
