"""The T-S fuzzy model: local matrices per rule, memberships, uncertainty, domain, file format.

Plant rule i (thesis eq. 1.1/2.1/4.33):  IF z_1 is N_i1 and ... THEN
    E_i xdot = A_i x + B_i u + D_i w + a0_i,    y = C_i x + Du_i u + Dw_i w
(E_i only for descriptor models, Ch. 5; a0_i only for affine models, Table 2.3; the feed-through
Du_i, Dw_i and the output-channel uncertainty [dC_i dDu_i dDw_i] = M_yi F_yi N_yi of eq. 1.1/2.4
only where given).
The blended model is xdot = sum_i mu_i(z) (A_i x + B_i u + D_i w + a0_i) (eq. 1.2).

File format (JSON, ``format: "tsfuzzy-model/1"``) -- see README "Model files".  ``save`` and
``load`` round-trip exactly (floats are written with ``repr`` precision).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Mapping

import numpy as np

from .fuzzy import RuleBase
from .jsonfile import NONFINITE, array_field, dumps_json, load_json_file, read_json  # noqa: F401 (re-exported)
from .uncertainty import ChannelNormBounded, NormBounded, Parametric

__all__ = ["TSModel", "Domain", "FORMAT", "read_json", "load_json_file", "dumps_json"]

FORMAT = "tsfuzzy-model/1"


@dataclass(frozen=True)
class Domain:
    """Operating domain: per-state box and per-input box (None entries mean unbounded)."""

    state: tuple[tuple[float, float], ...] | None = None
    input: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self):
        for name in ("state", "input"):
            box = getattr(self, name)
            if box is None:
                continue
            box = tuple((float(lo), float(hi)) for lo, hi in box)
            for k, (lo, hi) in enumerate(box):
                if not lo <= hi:
                    raise ValueError(f"domain.{name}[{k}] has lo={lo} > hi={hi}")
            object.__setattr__(self, name, box)

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask: which states of the batch lie in the state box."""
        x2 = np.atleast_2d(x)
        if self.state is None:
            return np.ones(x2.shape[0], dtype=bool)
        lo, hi = np.array(self.state).T
        return np.all((x2 >= lo) & (x2 <= hi), axis=1)

    def to_dict(self) -> dict:
        return {"state": None if self.state is None else [list(b) for b in self.state],
                "input": None if self.input is None else [list(b) for b in self.input]}

    @classmethod
    def from_dict(cls, d: Mapping | None) -> "Domain | None":
        if d is None:
            return None
        return cls(state=None if d.get("state") is None else tuple(map(tuple, d["state"])),
                   input=None if d.get("input") is None else tuple(map(tuple, d["input"])))


def _first(name: str, mats, r: int) -> np.ndarray | None:
    """The first rule's matrix (sizes are read from it), with a clear error for empty input."""
    if mats is None:
        return None
    seq = list(mats)
    if len(seq) != r:
        raise ValueError(f"{name}: got {len(seq)} matrices for {r} rules")
    return np.asarray(seq[0], dtype=float)


def _stack(name: str, mats, r: int, shape: tuple[int, ...], *, ndim: int = 2) -> np.ndarray:
    """Stack per-rule matrices, validating shape and finiteness with rule-level messages."""
    mats = list(mats)
    if len(mats) != r:
        raise ValueError(f"{name}: got {len(mats)} matrices for {r} rules")
    out = []
    for i, a in enumerate(mats, start=1):
        a = np.array(a, dtype=float)
        if a.ndim != ndim or a.shape != shape:
            raise ValueError(f"rule {i}: {name} has shape {a.shape}, expected {shape}")
        if not np.all(np.isfinite(a)):
            bad = tuple(np.argwhere(~np.isfinite(a))[0].tolist())
            raise ValueError(f"rule {i}: {name} has a non-finite entry at {list(bad)}: {a[bad]!r}")
        out.append(a)
    return np.stack(out)


@dataclass(frozen=True)
class TSModel:
    """A (possibly uncertain) T-S fuzzy model.

    Parameters
    ----------
    name : short identifier (library key or file stem).
    rule_base : premises, fuzzy sets and rule antecedents.
    A, B : per-rule local matrices, shapes (r, n, n) and (r, n, m).
    D : optional disturbance matrices (r, n, nw)  (B_w in eq. 1.1, D_i in eq. 4.33).
    C : optional output matrices (r, q, n).
    a0 : optional affine terms (r, n) (thesis Table 2.3).
    E : optional descriptor matrices (r, n, n) (Ch. 5).
    norm_bounded, parametric : uncertainty (see ``models.uncertainty``).
    domain : operating domain (states and inputs) on which the model is claimed valid.
    state_names, input_names : labels, SI units in brackets.
    source : citation of the seed section the data come from.
    Du, Dw : optional feed-through of the output, (r, q, m) and (r, q, nw): the D_ui, D_wi of
        eq. (1.1)/(2.1), y = C_i x + Du_i u + Dw_i w (they need C; Dw needs D).
    output_uncertainty : optional ``ChannelNormBounded`` with q rows over v = [x, u, w]:
        [dC_i dDu_i dDw_i] = sum_l M_yil F_yil N_yil, ||F_yil|| <= 1, the M_y, N_y = [N_y1 N_y2 N_y3]
        of eq. (2.4) (``identify_output`` fills it from the LP of eq. 2.29-2.34; file key
        ``"uncertainty": {"output": ...}``).  Used by ``hinf_stabilize`` (Thm 4.4 with the output
        channel); written only when set, like Du and Dw.
    state_channel_uncertainty : optional ``ChannelNormBounded`` with n rows over v = [x, u, w]:
        [dA_i dB_i dB_wi] = sum_l M_il F_il N_il, ||F_il|| <= 1, the state equation's uncertainty with the
        dB_w column of eq. (1.1)/(2.4) that ``NormBounded`` has no slot for (``identify_channel`` on the
        state derivatives gives it); in addition to ``norm_bounded``.  Used by ``hinf_stabilize``; the
        other theorems refuse it (file key ``"uncertainty": {"state_channel": ...}``, written only when set).
    x_eq, u_eq : optional operating point (n,), (m,): the model is then in deviations,
        d/dt(x - x_eq) = sum_i mu_i(x - x_eq) (A_i (x - x_eq) + B_i (u - u_eq)), and PDC
        policies built from it act on x - x_eq and output u_eq + ... (file key
        ``"operating_point": {"x": [...], "u": [...]}``, written only when set).

    ``TSModel.linear(A, B, ...)`` builds the one-rule (linear) model.
    """

    name: str
    rule_base: RuleBase
    A: np.ndarray
    B: np.ndarray
    D: np.ndarray | None = None
    C: np.ndarray | None = None
    a0: np.ndarray | None = None
    E: np.ndarray | None = None
    norm_bounded: NormBounded | None = None
    parametric: Parametric | None = None
    domain: Domain | None = None
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    source: str = ""
    notes: str = ""
    meta: Mapping = field(default_factory=dict)
    x_eq: np.ndarray | None = None
    u_eq: np.ndarray | None = None
    Du: np.ndarray | None = None
    Dw: np.ndarray | None = None
    output_uncertainty: ChannelNormBounded | None = None
    state_channel_uncertainty: ChannelNormBounded | None = None

    def __post_init__(self):
        rb = self.rule_base
        if not isinstance(rb, RuleBase):
            raise ValueError("rule_base must be a models.fuzzy.RuleBase")
        r = rb.n_rules
        if r == 0:
            raise ValueError("a T-S model needs at least one rule")
        first = {k: _first(k, getattr(self, k), r) for k in ("A", "B", "D", "C", "E")}
        A0 = first["A"]
        if A0.ndim != 2 or A0.shape[0] != A0.shape[1] or A0.shape[0] == 0:
            raise ValueError(f"rule 1: A must be square and non-empty, got shape {A0.shape}")
        n = A0.shape[0]
        A = _stack("A", self.A, r, (n, n))
        if first["B"].ndim != 2 or first["B"].shape[0] != n:
            raise ValueError(f"rule 1: B has shape {first['B'].shape}; it must be n x m with n={n}")
        B = _stack("B", self.B, r, (n, first["B"].shape[1]))
        m = B.shape[2]
        D = None if self.D is None else _stack("D", self.D, r, (n, np.atleast_2d(first["D"]).shape[-1]))
        C = None if self.C is None else _stack("C", self.C, r, (np.atleast_2d(first["C"]).shape[0], n))
        E = None if self.E is None else _stack("E", self.E, r, (n, n))
        a0 = None
        if self.a0 is not None:
            a0 = _stack("a0", self.a0, r, (n,), ndim=1)
        if rb.max_state_index >= n:
            raise ValueError(f"a premise reads state {rb.max_state_index} but the model has only {n} states")
        nb = self.norm_bounded
        if nb is not None:
            if nb.n_rules != r or nb.M[0].shape[1] != n or nb.N1[0].shape[2] != n or nb.N2[0].shape[2] != m:
                raise ValueError(
                    f"norm-bounded uncertainty is for {nb.n_rules} rules, {nb.M[0].shape[1]} states and "
                    f"{nb.N2[0].shape[2]} inputs; the model has {r}, {n}, {m}")
        pm = self.parametric
        if pm is not None and (pm.A.shape[1:] != (r, n, n) or pm.B.shape[1:] != (r, n, m)):
            raise ValueError(f"parametric uncertainty shapes {pm.A.shape}, {pm.B.shape} do not match "
                             f"{r} rules, {n} states, {m} inputs")
        if self.domain is not None:
            if self.domain.state is not None and len(self.domain.state) != n:
                raise ValueError(f"domain.state has {len(self.domain.state)} boxes for {n} states")
            if self.domain.input is not None and len(self.domain.input) != m:
                raise ValueError(f"domain.input has {len(self.domain.input)} boxes for {m} inputs")
        for key, names, size in (("state_names", self.state_names, n), ("input_names", self.input_names, m)):
            if names and len(names) != size:
                raise ValueError(f"{key} has {len(names)} labels for {size} entries")
        Du, Dw = self._output_channel(r, n, m, D, C)
        for k, v in (("A", A), ("B", B), ("D", D), ("C", C), ("a0", a0), ("E", E), ("Du", Du), ("Dw", Dw)):
            object.__setattr__(self, k, v)
        object.__setattr__(self, "state_names", tuple(self.state_names))
        object.__setattr__(self, "input_names", tuple(self.input_names))
        object.__setattr__(self, "meta", dict(self.meta))
        if (self.x_eq is None) != (self.u_eq is None):
            raise ValueError("an operating point needs both x_eq and u_eq")
        if self.x_eq is not None:
            xe = np.array(self.x_eq, dtype=float).reshape(-1)
            ue = np.array(self.u_eq, dtype=float).reshape(-1)
            if xe.shape != (n,) or ue.shape != (m,) or not (np.all(np.isfinite(xe)) and np.all(np.isfinite(ue))):
                raise ValueError(f"operating point must be finite with x_eq ({n},) and u_eq ({m},), "
                                 f"got {xe.shape} and {ue.shape}")
            object.__setattr__(self, "x_eq", xe)
            object.__setattr__(self, "u_eq", ue)

    def _output_channel(self, r: int, n: int, m: int, D, C):
        """Validated Du (r, q, m), Dw (r, q, nw) and the output uncertainty's sizes (eq. 1.1/2.4)."""
        given = [k for k in ("Du", "Dw", "output_uncertainty") if getattr(self, k) is not None]
        if given and C is None:
            raise ValueError(f"{given[0]} is part of the output y = C_i x + Du_i u + Dw_i w; the model has no "
                             "output matrices C_i")
        q = None if C is None else C.shape[1]
        nw = 0 if D is None else D.shape[2]
        Du = None if self.Du is None else _stack("Du", self.Du, r, (q, m))
        if self.Dw is not None and D is None:
            raise ValueError("Dw (the feed-through of w) needs the disturbance matrices D_i; the model has none")
        Dw = None if self.Dw is None else _stack("Dw", self.Dw, r, (q, nw))
        for key, what, rows, unit, model_unit in (
                ("output_uncertainty", "output uncertainty", q, "outputs", "outputs"),
                ("state_channel_uncertainty", "state-channel uncertainty", n, "rows", "states")):
            ch = getattr(self, key)
            if ch is None:
                continue
            if not isinstance(ch, ChannelNormBounded):
                raise ValueError(f"{key} must be a models.uncertainty.ChannelNormBounded, got {type(ch).__name__}")
            if ch.n_rules != r or ch.n_rows != rows or ch.split != (n, m, nw):
                raise ValueError(f"{what} is for {ch.n_rules} rules, {ch.n_rows} {unit} and columns "
                                 f"(n, m, nw) = {ch.split}; the model has {r} rules, {rows} {model_unit} and "
                                 f"{(n, m, nw)}")
        return Du, Dw

    @property
    def has_output_channel(self) -> bool:
        """True when the output has more than y = C_i x: feed-through Du, Dw or output uncertainty."""
        return self.Du is not None or self.Dw is not None or self.output_uncertainty is not None

    @classmethod
    def linear(cls, A, B, *, name: str = "linear", x_eq=None, u_eq=None, C=None, D=None, a0=None,
               norm_bounded: NormBounded | None = None, domain: "Domain | None" = None,
               state_names=(), input_names=(), source: str = "", notes: str = "", meta=None,
               Du=None, Dw=None, output_uncertainty: ChannelNormBounded | None = None,
               state_channel_uncertainty: ChannelNormBounded | None = None) -> "TSModel":
        """A one-rule (linear) model xdot = A x + B u (no premises; mu_1 = 1 everywhere).

        With ``x_eq``/``u_eq`` it is the linearization about that operating point, in deviations
        (see the class docstring).  A (n, n), B (n, m) or (n,) for one input.
        """
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        if B.ndim == 1:
            B = B[:, None]
        opt = {k: (None if v is None else np.asarray(v, dtype=float)[None])
               for k, v in (("C", C), ("D", D), ("a0", a0), ("Du", Du), ("Dw", Dw))}
        if (x_eq is None) != (u_eq is None):
            raise ValueError("an operating point needs both x_eq and u_eq")
        return cls(name=name, rule_base=RuleBase(premises=(), rules=({},)), A=A[None], B=B[None], **opt,
                   norm_bounded=norm_bounded, domain=domain, state_names=tuple(state_names),
                   input_names=tuple(input_names), source=source, notes=notes, meta=dict(meta or {}),
                   x_eq=x_eq, u_eq=u_eq, output_uncertainty=output_uncertainty,
                   state_channel_uncertainty=state_channel_uncertainty)

    # ------------------------------------------------------------------ sizes
    @property
    def n_rules(self) -> int:
        return self.A.shape[0]

    @property
    def n_states(self) -> int:
        return self.A.shape[1]

    @property
    def n_inputs(self) -> int:
        return self.B.shape[2]

    @property
    def n_disturbances(self) -> int:
        return 0 if self.D is None else self.D.shape[2]

    # --------------------------------------------------------------- blending
    def memberships(self, x: np.ndarray) -> np.ndarray:
        """mu_i(z(x)), eq. (1.2)/(2.3); shape (N, r) for a batch, (r,) for one state."""
        return self.rule_base.memberships(self._check_x(x))

    def blended(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Blended A(mu) = sum_i mu_i A_i and B(mu) for each state: (N, n, n), (N, n, m)."""
        mu = np.atleast_2d(self.memberships(x))
        return np.einsum("kr,rij->kij", mu, self.A), np.einsum("kr,rij->kij", mu, self.B)

    def matching_input(self, x_r, xr_dot, mu, *, residual: bool = False):
        """The model-matching feed-forward along a reference: u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu).

        Vectorized: ``mu`` (N, r), ``x_r`` and ``xr_dot`` (N, n) give (N, m).  With memberships
        ``mu`` (r,) (evaluated at the plant state), x_r (n,) and its derivative
        ``xr_dot`` (n,) (for a reference model x_r' = A_r x_r + D_r r: ``A_r @ x_r + D_r @ r``), in
        the model's coordinates.  Where B_mu spans the residual f = x_r' - A_mu x_r - a0_mu (the
        matched case: B invertible on the actuated rows, as for the manipulator), the input
        u = u_ff + v makes the tracking error e = x - x_r obey e' = A_mu e + B_mu v exactly; what
        B_mu cannot reach, ``(I - B_mu B_mu^+) f``, is returned with ``residual=True`` as
        ``(u_ff, unmatched)`` and enters the error equation as a disturbance.  With x_r' = 0 it is
        the input that holds x at x_r, the virtual-desired-state feed-forward of thesis App. A
        (eq. A.7; :meth:`holding_input`).
        """
        mu = np.asarray(mu, dtype=float)
        single = mu.ndim == 1
        if single and not residual:          # the per-call path of a policy: small dense products
            n, m = self.n_states, self.n_inputs
            A = (mu @ self.A.reshape(len(mu), -1)).reshape(n, n)
            B = (mu @ self.B.reshape(len(mu), -1)).reshape(n, m)
            f = np.asarray(xr_dot, dtype=float).reshape(-1) - A @ np.asarray(x_r, dtype=float).reshape(-1)
            if self.a0 is not None:
                f = f - mu @ self.a0
            try:
                return np.linalg.solve(B.T @ B, B.T @ f)
            except np.linalg.LinAlgError:
                return np.linalg.lstsq(B, f, rcond=None)[0]
        MU = np.atleast_2d(mu)
        XR = np.asarray(x_r, dtype=float).reshape(MU.shape[0], -1)
        F = (np.asarray(xr_dot, dtype=float).reshape(MU.shape[0], -1)
             - np.einsum("kij,kj->ki", np.tensordot(MU, self.A, 1), XR))
        if self.a0 is not None:
            F = F - MU @ self.a0
        B = np.tensordot(MU, self.B, 1)                       # (N, n, m)
        Bt = np.swapaxes(B, 1, 2)
        try:    # least squares through the normal equations (B_mu has full column rank)
            U = np.linalg.solve(Bt @ B, np.einsum("kmi,ki->km", Bt, F)[..., None])[..., 0]
        except np.linalg.LinAlgError:
            U = np.stack([np.linalg.lstsq(b, f, rcond=None)[0] for b, f in zip(B, F)])
        if single:
            U, F, B = U[0], F[0], B[0]
            return (U, F - B @ U) if residual else U
        return (U, F - np.einsum("kij,kj->ki", B, U)) if residual else U

    def holding_input(self, x_d, mu) -> np.ndarray:
        """u_d(mu) = -B_mu^+ (A_mu x_d + a0_mu): the input that holds x at x_d under memberships ``mu``
        (r,), the feedforward of thesis Appendix A (eq. A.7; eq. 2.51 for the buck converter):
        :meth:`matching_input` with x_r = x_d and x_r' = 0."""
        return self.matching_input(x_d, np.zeros(self.n_states), mu)

    def rhs(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """Nominal blended right-hand side sum_i mu_i (A_i x + B_i u + D_i w + a0_i), eq. (1.2).

        Vectorized: x (N, n), u (N, m), w (N, nw); a single state gives a (n,) result.
        Descriptor models (E set) are not explicit ODEs: ask for ``descriptor_rhs``.
        """
        if self.E is not None:
            raise ValueError(f"model {self.name!r} is a descriptor model; xdot needs E(mu)^-1")
        single = np.ndim(x) == 1
        X = np.atleast_2d(self._check_x(x))
        U = np.atleast_2d(np.asarray(u, dtype=float))
        if U.shape != (X.shape[0], self.n_inputs):
            raise ValueError(f"u must have shape ({X.shape[0]}, {self.n_inputs}), got {U.shape}")
        mu = np.atleast_2d(self.rule_base.memberships(X))
        local = np.einsum("rij,kj->kri", self.A, X) + np.einsum("rij,kj->kri", self.B, U)
        if w is not None:
            if self.D is None:
                raise ValueError(f"model {self.name!r} has no disturbance matrices D_i")
            W = np.atleast_2d(np.asarray(w, dtype=float))
            if W.shape != (X.shape[0], self.n_disturbances):
                raise ValueError(f"w must have shape ({X.shape[0]}, {self.n_disturbances}), got {W.shape}")
            local = local + np.einsum("rij,kj->kri", self.D, W)
        if self.a0 is not None:
            local = local + self.a0[None]
        xdot = np.einsum("kr,kri->ki", mu, local)
        return xdot[0] if single else xdot

    def output(self, x: np.ndarray, u: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
        """Nominal blended output y = sum_i mu_i (C_i x + Du_i u + Dw_i w), eq. (1.2) (Du, Dw where
        given; ``w`` None: w = 0).  Vectorized like ``rhs``: x (N, n), u (N, m), w (N, nw); a single state
        gives (q,)."""
        if self.C is None:
            raise ValueError(f"model {self.name!r} has no output matrices C_i")
        single = np.ndim(x) == 1
        X = np.atleast_2d(self._check_x(x))
        mu = np.atleast_2d(self.rule_base.memberships(X))
        local = np.einsum("rqn,kn->krq", self.C, X)
        if self.Du is not None:
            U = np.atleast_2d(np.asarray(u, dtype=float))
            if U.shape != (X.shape[0], self.n_inputs):
                raise ValueError(f"u must have shape ({X.shape[0]}, {self.n_inputs}), got {U.shape}")
            local = local + np.einsum("rqm,km->krq", self.Du, U)
        if self.Dw is not None and w is not None:
            W = np.atleast_2d(np.asarray(w, dtype=float))
            if W.shape != (X.shape[0], self.n_disturbances):
                raise ValueError(f"w must have shape ({X.shape[0]}, {self.n_disturbances}), got {W.shape}")
            local = local + np.einsum("rqw,kw->krq", self.Dw, W)
        y = np.einsum("kr,krq->kq", mu, local)
        return y[0] if single else y

    def _check_x(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        if x.shape[-1] != self.n_states or x.ndim > 2:
            raise ValueError(f"state must have shape (n,) or (N, n) with n={self.n_states}, got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("state has non-finite entries")
        return x

    def with_(self, **changes) -> "TSModel":
        """A copy with some fields replaced (validated again)."""
        return replace(self, **changes)

    # ---------------------------------------------------------------- file io
    def to_dict(self) -> dict:
        def mats(a):
            return None if a is None else a.tolist()
        d = {
            "format": FORMAT,
            "name": self.name,
            "source": self.source,
            "notes": self.notes,
            "state_names": list(self.state_names),
            "input_names": list(self.input_names),
            "rule_base": self.rule_base.to_dict(),
            "A": mats(self.A), "B": mats(self.B), "D": mats(self.D), "C": mats(self.C),
            "a0": mats(self.a0), "E": mats(self.E),
            "uncertainty": {
                "norm_bounded": None if self.norm_bounded is None else self.norm_bounded.to_dict(),
                "parametric": None if self.parametric is None else self.parametric.to_dict(),
            },
            "domain": None if self.domain is None else self.domain.to_dict(),
            "meta": dict(self.meta),
        }
        if self.x_eq is not None:  # only when set: files and fingerprints of other models unchanged
            d["operating_point"] = {"x": self.x_eq.tolist(), "u": self.u_eq.tolist()}
        for k in ("Du", "Dw"):     # the output channel of eq. (1.1)/(2.4): likewise only when set
            if getattr(self, k) is not None:
                d[k] = getattr(self, k).tolist()
        if self.output_uncertainty is not None:
            d["uncertainty"]["output"] = self.output_uncertainty.to_dict()
        if self.state_channel_uncertainty is not None:
            d["uncertainty"]["state_channel"] = self.state_channel_uncertainty.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Mapping) -> "TSModel":
        if not isinstance(d, Mapping) or d.get("format") != FORMAT:
            d = d if isinstance(d, Mapping) else {}
            raise ValueError(f"not a T-S model file: format is {d.get('format')!r}, expected {FORMAT!r}")
        for key in ("name", "rule_base", "A", "B"):
            if key not in d:
                raise ValueError(f"T-S model file lacks the required key {key!r}")
        unc = d.get("uncertainty") or {}
        opt = {k: (None if d.get(k) is None else array_field(k, d[k])) for k in ("D", "C", "a0", "E", "Du", "Dw")}
        return cls(
            name=d["name"], rule_base=RuleBase.from_dict(d["rule_base"]),
            A=array_field("A", d["A"]), B=array_field("B", d["B"]), **opt,
            norm_bounded=None if unc.get("norm_bounded") is None else NormBounded.from_dict(unc["norm_bounded"]),
            parametric=None if unc.get("parametric") is None else Parametric.from_dict(unc["parametric"]),
            output_uncertainty=None if unc.get("output") is None else ChannelNormBounded.from_dict(unc["output"]),
            state_channel_uncertainty=None if unc.get("state_channel") is None
            else ChannelNormBounded.from_dict(unc["state_channel"]),
            domain=Domain.from_dict(d.get("domain")),
            state_names=tuple(d.get("state_names", ())), input_names=tuple(d.get("input_names", ())),
            source=d.get("source", ""), notes=d.get("notes", ""), meta=d.get("meta", {}),
            x_eq=None if d.get("operating_point") is None else d["operating_point"]["x"],
            u_eq=None if d.get("operating_point") is None else d["operating_point"]["u"])

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.write_text(dumps_json(self.to_dict(), indent=1))
        return path

    @classmethod
    def load(cls, path: str | Path) -> "TSModel":
        return load_json_file(path, "model", cls.from_dict)
