"""DesignResult: what a theorem certifies, with gains, Lyapunov matrices, solver info and checks.

Saved as JSON (``format: "tsfuzzy-design/1"``) with everything needed to rebuild the PDC
policy (gains, control-law form, the model's rule base) and to know what produced it (the
whole model, the theorem, its parameters, solver and verification report).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from tsfuzzy.models.ts_model import TSModel, dumps_json, load_json_file

from .blocks import gains_from
from .core import SolveInfo, VerificationReport

__all__ = ["DesignResult", "DESIGN_FORMAT", "model_fingerprint", "design_digest"]

DESIGN_FORMAT = "tsfuzzy-design/1"

#: Control-law forms: u = sum mu_i K_i x (eq. 2.45); u = sum mu_i (K1_i x + K2_i x_r) (eq. 3.10);
#: u = sum mu_i (K1_i e + K2_i x_r) with e = x - x_r (eq. 4.52); u = sum mu_i K_i (x - x_d) + u_d(mu)
#: about a virtual desired state x_d (thesis Appendix A, eq. A.7, eq. 2.51; x_d and the feedforward in
#: ``extras["operating_point"]``, u_d from ``blocks.feedforward``); u = sat(sum mu_i K_i e + u_ff), u_ff =
#: B_mu^+ (x_r' - A_mu x_r - a0_mu), the two-degree-of-freedom law of ``lmi.tracking`` (sector gains G).
LAWS = ("regulation", "tracking_x", "tracking_e", "operating_point", "two_dof")


def model_fingerprint(model: TSModel) -> str:
    """SHA-256 of the model's canonical JSON: identifies the model a design was made for."""
    blob = json.dumps(model.to_dict(), sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def design_digest(d: Mapping) -> str:
    """SHA-256 of a design's canonical JSON without its ``integrity`` entry.

    Stored as ``integrity`` by ``to_dict`` and re-computed by ``from_dict``: it binds the stored
    verification report and bound to the gains, Lyapunov matrices, parameters and model they were
    computed for, so a file edited afterwards (gains, "passed", fingerprint) is refused.  It makes
    edits evident; it is not a signature (whoever edits a file can also recompute the hash).
    """
    body = {k: v for k, v in d.items() if k != "integrity"}
    return hashlib.sha256(dumps_json(body, sort_keys=True).encode()).hexdigest()


def _tolist(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, Mapping):
        return {k: _tolist(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_tolist(x) for x in v]
    return v


@dataclass
class DesignResult:
    """The outcome of one LMI design (or analysis).

    Attributes
    ----------
    theorem : e.g. "Theorem 3.2 (eq. 3.23-3.26)".
    method : the design method key (stabilize, decay, robust, guaranteed-cost, hinf, ...).
    law : control-law form, one of ``LAWS``.
    K : gains (r, m, n) for regulation; for tracking K1 (r, m, n) and K2 (r, m, n_r).
    lyapunov : Lyapunov / LKF matrices by name (e.g. {"P": ...}).
    bound : what the theorem certifies: {"kind": "J0" | "gamma2" | "rho2" | "decay_rate" |
        "stable", "value": float, ...components}.
    params : the design parameters (Q, R, gamma, relaxation, gain limits, ...).
    info, report : solver info and the numpy verification report.
    model : the T-S model the design was made for.
    """

    theorem: str
    method: str
    law: str
    gains: dict[str, np.ndarray]
    lyapunov: dict[str, np.ndarray]
    bound: dict
    params: dict
    info: SolveInfo
    report: VerificationReport
    model: TSModel
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.law not in LAWS:
            raise ValueError(f"unknown control law {self.law!r}; expected one of {LAWS}")
        need = ("K",) if self.law in ("regulation", "operating_point", "two_dof") else ("K1", "K2")
        for k in need:
            if k not in self.gains:
                raise ValueError(f"a {self.law} design needs gains {need}, missing {k!r}")
        self.gains = {k: np.asarray(v, dtype=float) for k, v in self.gains.items()}
        r = self.model.n_rules
        for k, v in self.gains.items():
            if v.ndim != 3 or v.shape[0] != r:
                raise ValueError(f"gain {k} must be (rules={r}, m, n), got {v.shape}")

    @property
    def verified(self) -> bool:
        return self.report.passed

    def summary(self) -> str:
        b = self.bound
        val = b.get("value")
        bstr = f"{b['kind']} = {val:.6g}" if isinstance(val, (int, float)) else b.get("kind", "")
        extra = ", ".join(f"{k} = {v:.6g}" for k, v in b.items()
                          if k not in ("kind", "value") and isinstance(v, (int, float)))
        i = self.info
        lines = [
            f"{self.theorem} on model {self.model.name!r} ({self.model.n_rules} rules)",
            f"  certificate: {bstr}" + (f" ({extra})" if extra else ""),
            f"  {self.report.summary()}",
            f"  solver {i.solver}: status {i.status}, {i.iterations} iterations, "
            f"solve {i.solve_time:.3f} s, set-up {i.setup_time:.3f} s",
        ]
        return "\n".join(lines)

    # ----------------------------------------------------------------- io
    def to_dict(self) -> dict:
        d = {
            "format": DESIGN_FORMAT,
            "theorem": self.theorem, "method": self.method, "law": self.law,
            "gains": _tolist(self.gains), "lyapunov": _tolist(self.lyapunov),
            "bound": _tolist(self.bound), "params": _tolist(self.params),
            "solver": self.info.to_dict(), "verification": self.report.to_dict(),
            "model_fingerprint": model_fingerprint(self.model), "model": self.model.to_dict(),
            "extras": _tolist(self.extras),
        }
        d["integrity"] = design_digest(d)
        return d

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(dumps_json(self.to_dict(), indent=1))
        return path

    @classmethod
    def from_dict(cls, d: Mapping, *, trust: bool = False) -> "DesignResult":
        """Rebuild a design; refuses one whose integrity hash or model fingerprint is missing or
        does not match (the file was edited after it was verified), unless ``trust=True``."""
        if not isinstance(d, Mapping):
            raise ValueError(f"not a design file: expected a JSON object, got {type(d).__name__}")
        if d.get("format") != DESIGN_FORMAT:
            raise ValueError(f"not a design file: format is {d.get('format')!r}, expected {DESIGN_FORMAT!r}")
        for key in ("theorem", "method", "law", "gains", "model", "solver", "verification"):
            if key not in d:
                raise ValueError(f"design file lacks the required key {key!r}")
        model = TSModel.from_dict(d["model"])
        if d.get("model_fingerprint") and d["model_fingerprint"] != model_fingerprint(model):
            raise ValueError("design file is corrupt: its model does not match its fingerprint")
        if not trust:
            if not d.get("model_fingerprint"):
                raise ValueError("design has no model fingerprint, so nothing ties it to its model; "
                                 "load it with trust=True (CLI: --trust-design) if you know where it comes from")
            if not d.get("integrity"):
                raise ValueError("design has no integrity hash (written by an older version or edited); "
                                 "load it with trust=True (CLI: --trust-design) if you know where it comes from")
            if d["integrity"] != design_digest(d):
                raise ValueError("design was modified after it was verified (integrity hash mismatch): "
                                 "re-run the design, or load it with trust=True (CLI: --trust-design)")
        return cls(
            theorem=d["theorem"], method=d["method"], law=d["law"],
            gains={k: np.array(v, dtype=float) for k, v in d["gains"].items()},
            lyapunov={k: np.array(v, dtype=float) for k, v in d.get("lyapunov", {}).items()},
            bound=dict(d.get("bound", {})), params=dict(d.get("params", {})),
            info=SolveInfo.from_dict(d["solver"]), report=VerificationReport.from_dict(d["verification"]),
            model=model, extras=dict(d.get("extras", {})))

    @classmethod
    def load(cls, path: str | Path, *, trust: bool = False) -> "DesignResult":
        return load_json_file(path, "design", lambda d: cls.from_dict(d, trust=trust))


def finish(sol, model: TSModel, *, theorem: str, method: str, bound: dict, params: dict, law: str = "regulation",
           gains: dict | None = None, X: str = "X", Y: str | None = "Y", coords: str = "x", P_scale: float = 1.0,
           T=None, lyapunov: dict | None = None, eps=None, extras: dict | None = None) -> DesignResult:
    """The end of every theorem: gains, Lyapunov matrix, multipliers -> ``DesignResult``.

    * gains (unless given): K_j = X_j Y^-1 from the solution's ``{X}1..{X}r`` and ``Y``; for tracking
      laws the columns split by ``coords``: "e_xr" -> K1 = K[:, :, :n], K2 = K[:, :, n:] (eq. 4.52);
      "e_xr->x" -> the same gain read back in x_bar = (x, x_r): K1 = K_e, K2 = K_r - K_e (eq. 3.10).
    * ``lyapunov["P"] = P_scale * Y^-1`` (``T' P T`` if a congruence ``T`` is given) when ``Y`` names a
      variable; more matrices by ``lyapunov``; ``eps`` = names (nested lists) of multipliers, whose
      values become ``lyapunov["eps"]``.
    """
    n, r = model.n_states, model.n_rules
    if gains is None:
        Yv = sol[Y]
        Kall = gains_from([sol[f"{X}{j + 1}"] for j in range(r)], Yv)
        if law in ("regulation", "operating_point"):
            gains = {"K": Kall}
        elif coords == "e_xr":
            gains = {"K1": Kall[:, :, :n], "K2": Kall[:, :, n:]}
        elif coords == "e_xr->x":
            gains = {"K1": Kall[:, :, :n], "K2": Kall[:, :, n:] - Kall[:, :, :n]}
        else:
            raise ValueError(f"finish: unknown gain coordinates {coords!r} for law {law!r}")
    lyap = {}
    if Y is not None:
        Yv = sol[Y]
        P = P_scale * np.linalg.inv(0.5 * (Yv + Yv.T))
        lyap["P"] = P if T is None else T.T @ P @ T
    lyap.update(lyapunov or {})
    if eps is not None:
        def val(e):
            return [val(x) for x in e] if isinstance(e, (list, tuple)) else float(sol[e])
        lyap["eps"] = np.array(val(eps), dtype=float)
    return DesignResult(theorem=theorem, method=method, law=law, gains=gains, lyapunov=lyap, bound=bound,
                        params=params, info=sol.info, report=sol.report, model=model, extras=extras or {})
