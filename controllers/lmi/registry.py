"""One record per theorem: what ``scripts/design.py``, the certificate and the docs read.

A theorem module ends with its record(s)::

    register(Theorem(method="stabilize", function=stabilize, bound="decay_rate", law="regulation",
                     cite="Tanaka & Wang 2001, Thm 2.2 (LMI form); seed 001 eq. (10)-(11)",
                     summary="PDC stabilization, common P, required decay rate",
                     flags=("decay_rate", "objective", "operating_point", *COMMON),
                     call=lambda inp: stabilize(inp.model, **inp.kwargs(...))))

* ``method`` is the CLI name (``design.py MODEL METHOD``), ``function`` the library function;
* ``bound`` the certificate kind its results carry (``controllers.certificate.CHECKS`` has a
  check for every kind a record names: tested), ``law`` the control-law form
  (``result.LAWS``);
* ``flags`` name entries of :data:`FLAGS` (one table of every design flag, its parsing and its
  help text); ``needs`` the flags without which the method cannot run (one uniform error);
* ``call(inputs) -> DesignResult`` maps the parsed :class:`Inputs` to the function's arguments.

A new theorem is one module with its function and its record, imported by ``controllers.lmi``.
This module knows no environment: the reference model of ``--reference`` is resolved by the
script (presets live in ``envs``) and handed over as a :class:`Reference`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

__all__ = ["Flag", "FLAGS", "COMMON", "Reference", "Inputs", "Theorem", "REGISTRY", "register", "theorem",
           "methods"]


@dataclass(frozen=True)
class Flag:
    """One design flag: ``--name`` (``dest`` with ``_`` as ``-``), how its text is parsed
    (``parse``: "float", "int", "str", "choice", "vector_n", "vector_m", "matrix_n", "matrix_m",
    "matrix_q" (the model's outputs), "indices", "json_matrix", "pair", "triple", "tristate"), its
    help, and argparse extras (``choices``, ``default``, ``metavar``)."""

    dest: str
    parse: str
    help: str
    choices: tuple | None = None
    default: Any = None
    metavar: str | None = None

    @property
    def option(self) -> str:
        return "--" + self.dest.replace("_", "-")


#: every design flag, once
FLAGS: dict[str, Flag] = {f.dest: f for f in (
    Flag("Q", "matrix_n", "state/error weight: scalar (x I), diagonal 1,2,.. or [[...]]"),
    Flag("R", "matrix_m", "input weight: scalar, diagonal or [[...]]"),
    Flag("x0", "vector_n", "plant initial state, e.g. 0.5,0,-0.5,0"),
    Flag("xr0", "vector_n", "reference initial state (default: the preset's)"),
    Flag("tf", "float", "horizon [s] of the reference: int r'r dt (guaranteed cost), the feed-forward budget"),
    Flag("gamma2", "float", "given H-infinity level gamma^2 (default: minimize)"),
    Flag("rho2", "float", "given tracking level rho^2 (default: minimize)"),
    Flag("relaxation", "choice", "double-sum relaxation (default: the theorem's)",
         choices=("tanaka_wang", "tuan", "tuan_coactive", "liu_zhang", "all_pairs")),
    Flag("gain_limits", "pair", "Remark 4.1: Y > a1 I, ||X_j||^2 < a2", metavar="A1,A2"),
    Flag("u_max", "vector_m", "input bounds |u_k| <= u_max_k, e.g. 25,15 (guaranteed cost: certified on [0, tf], "
                              "an addition; saturated tracking: the actuator limits; robust: the feedback part "
                              "|K e| on the ellipsoid through x(0))"),
    Flag("state_bounds", "vector_n", "robust with --x0: half-widths |x_i - x_d,i| <= d_i of the box holding the "
                                     "ellipsoid (inf: unbounded; default the model's domain about x_d)"),
    Flag("reference_channel", "choice", "guaranteed-cost: I/a^2 on all augmented states (thesis, default) or on r "
                                        "only", choices=("thesis", "reference")),
    Flag("feedforward", "tristate", "guaranteed-cost / hinf-tracking / delay-hinf-tracking: the two-DOF law with "
                                    "the model-matching feed-forward, the theorem on the error system (an addition)"),
    Flag("decay_rate", "float", "required decay rate [1/s] (stabilize/robust: default 0.02 max ||A_i||; "
                                "saturated-tracking: lam of V, default 1)"),
    Flag("objective", "choice", "stabilize: min_gain (default) or min_trace_P; saturated-tracking: precision "
                                "(default, the certified error bound) or region (the largest certified region "
                                "along x(0) - x_r(0)); robust: min_gain (default) or region (with --x0)",
         choices=("min_gain", "min_trace_P", "precision", "region")),
    Flag("operating_point", "vector_n", "virtual desired state x_d (needed for affine models), e.g. 2,12"),
    Flag("mu", "float", "input bound ||u|| <= mu"),
    Flag("phi", "float", "initial-state radius ||x(0)|| <= phi"),
    Flag("epsilon", "choice", "robust: one multiplier for all rules (Thm 4.1) or per rule (Thm 2.1)",
         choices=("shared", "per_rule"), default="shared"),
    Flag("robust", "tristate", "--robust forces the robust theorem, --nominal ignores the model's uncertainty"),
    Flag("tau_bar", "float", "delay bound [s] (seed 003: 0.030)"),
    Flag("d", "triple", "the free scalars d2 d3 d4 of seed 003 (default 0.1 0.1 0.1)", default=(0.1, 0.1, 0.1),
         metavar="D2,D3,D4"),
    Flag("cbar", "json_matrix", "C_bar as [[...]] (default: seed 003's, 10 on the x1 and x3 errors)"),
    Flag("gains", "choice", "per-rule gains or one common gain", choices=("pdc", "common"), default="pdc"),
    Flag("measured", "indices", "measured / fed-back state indices, e.g. 0,1"),
    Flag("N", "int", "initial homotopy grid N (default 8)", default=8),
    Flag("N_max", "int", "largest homotopy grid before giving up (default 256)", default=256),
    Flag("sigma", "float", "ILMI shrink step sigma of Alg. 4.1/4.2/5.1 (default 0.05)", default=0.05),
    Flag("alpha", "float", "estimation-error decay rate (default 1)", default=1.0),
    Flag("grid", "int", "fibre grid nodes (seed 002: 10)", default=10),
    Flag("fibre_model", "choice", "the printed A_i, sigma or the secants of the printed f",
         choices=("printed", "secant"), default="printed"),
    Flag("iterations", "int", "observer/controller alternations (default 3)", default=3),
    Flag("mismatch", "vector_m", "torque-equivalent model mismatch the certificate absorbs, per input, e.g. 1.6,1.6 "
                                 "(default 0)"),
    Flag("tube", "float", "half-width of the tube around the reference on the premise states over which the "
                          "feed-forward is bounded (default: the domain margin)"),
    Flag("solver", "choice", "SDP route: auto = the project's IPM (active set), then CVXOPT, then Clarabel",
         choices=("auto", "IPM", "CVXOPT", "CLARABEL", "SCS"), default="auto"),
)}

#: the flags every LMI synthesis takes
COMMON = ("relaxation", "gain_limits", "robust", "solver")


@dataclass(frozen=True)
class Reference:
    """A resolved reference model x_r' = A_r x_r + D_r r(t) (``D_r`` None: the identity)."""

    name: str
    A_r: np.ndarray
    D_r: np.ndarray | None
    r: Callable[[float], np.ndarray] | None
    x0: np.ndarray | None

    def input_matrix(self) -> np.ndarray:
        """D_r of the H-infinity tracking theorems (4.48): the preset's own D_r, else the columns of
        I on which r(t) is not identically zero (sampled on [0, 100] s).  Their level covers every
        channel of w~ = (w, r); a preset written r = [0, 5 sin t] with D_r = I (eq. 4.82) has
        D_r = [0; 1] in the thesis, and a zero channel kept as a disturbance makes Thm 4.7 infeasible."""
        n = self.A_r.shape[0]
        if self.D_r is not None:
            return self.D_r
        if self.r is None:
            return np.zeros((n, 0))
        t = np.linspace(0.0, 100.0, 20001) + 1e-3 * np.sqrt(2.0)
        vals = np.asarray(self.r(t), dtype=float).reshape(len(t), -1)
        if vals.shape[1] != n:
            raise ValueError(f"reference input r has {vals.shape[1]} channels, the model has {n} states (D_r = I)")
        return np.eye(n)[:, np.abs(vals).max(axis=0) > 0]

    def initial(self, given=None) -> np.ndarray:
        n = self.A_r.shape[0]
        if given is not None:
            return np.asarray(given, dtype=float).reshape(n)
        return np.zeros(n) if self.x0 is None else np.asarray(self.x0, dtype=float).reshape(n)

    def signal(self) -> Callable[[float], np.ndarray] | None:
        """t -> r(t) as a flat array (None without an input)."""
        if self.r is None:
            return None
        r = self.r
        return lambda t: np.asarray(r(t), dtype=float).reshape(-1)


@dataclass
class Inputs:
    """A method's parsed inputs: the model, the flag values (``values``; a flag not given is
    absent, its :data:`FLAGS` default applies in :meth:`get`) and the resolved reference."""

    method: str
    model: Any
    values: Mapping[str, Any] = field(default_factory=dict)
    reference: Reference | None = None

    def get(self, name: str, default: Any = None) -> Any:
        if name in self.values and self.values[name] is not None:
            return self.values[name]
        f = FLAGS.get(name)
        return f.default if f is not None and f.default is not None else default

    def kwargs(self, *names: str, **rename: str) -> dict[str, Any]:
        """{keyword: value} of the given flags that are set (``rename``: flag -> keyword)."""
        out = {}
        for nm in (*names, *rename):
            v = self.get(nm)
            if v is not None:
                out[rename.get(nm, nm)] = v
        return out

    def common(self, *, robust: bool = True, gain_limits: bool = True) -> dict[str, Any]:
        """solver, relaxation and (where the theorem takes them) robust and gain limits."""
        names = ["solver", "relaxation"] + (["robust"] if robust else []) + (["gain_limits"] if gain_limits else [])
        kw = self.kwargs(*names)
        if "gain_limits" in kw:
            kw["gain_limits"] = tuple(kw["gain_limits"])
        return kw


@dataclass(frozen=True)
class Theorem:
    """The record of one design method (module docstring)."""

    method: str
    function: Callable
    bound: str
    law: str
    cite: str
    summary: str
    flags: tuple[str, ...]
    call: Callable[[Inputs], Any]
    needs: tuple[str, ...] = ()
    model: str = "ts"          # "ts" (a T-S model), "descriptor" (models.descriptor) or "nerve_hh" (seed 002)
    output_sized: tuple[str, ...] = ()   # matrix flags sized by the model's outputs (C_i rows), not its states

    def __post_init__(self):
        unknown = [f for f in (*self.flags, *self.needs) if f not in FLAGS and f != "reference"]
        if unknown:
            raise ValueError(f"theorem record {self.method!r} names unknown flags {unknown}")


#: method name -> record, in registration order
REGISTRY: dict[str, Theorem] = {}


def register(rec: Theorem) -> Theorem:
    """Add a record (a method name is registered once)."""
    if rec.method in REGISTRY and REGISTRY[rec.method] is not rec:
        raise ValueError(f"method {rec.method!r} is already registered (by {REGISTRY[rec.method].function.__name__})")
    REGISTRY[rec.method] = rec
    return rec


def theorem(method: str) -> Theorem:
    if method not in REGISTRY:
        raise ValueError(f"unknown design method {method!r}; methods: {', '.join(REGISTRY)}")
    return REGISTRY[method]


def methods() -> dict[str, Callable]:
    """method name -> library function (``controllers.lmi.METHODS``)."""
    return {m: rec.function for m, rec in REGISTRY.items()}
