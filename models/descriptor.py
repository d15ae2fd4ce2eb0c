"""T-S fuzzy descriptor models (thesis Ch. 5, eq. 5.1-5.2) and their simulation.

    sum_k mu^e_k(z^e) E_k xdot = sum_i mu_i(z) (A_i x + B_i u + D_i w),   y = sum_i mu_i C_i x

The right-hand side has its own rules (``plant``: a ``TSModel`` with A_i, B_i, D_i, C_i, the
parametric uncertainty of Sec. 5.4 and the premises mu_i) and the left-hand side has r_e rules
with their own premises (``e_rule_base``: mu^e_k) and matrices E_k (``E``, shape (r_e, n, n)).
Uncertainty of E (Sec. 5.4, eq. 5.25-5.29: E_k(theta) = E_k0 + sum_l theta_l E_kl) is ``E_param``
(shape (L, r_e, n, n), same theta as the plant's ``Parametric``).

Simulation: ``rhs`` solves E(mu^e(x), theta) xdot = f for xdot at every call (numpy
``linalg.solve``), and refuses a state where E is singular; ``check_regular`` samples the
operating domain and raises ValueError naming the state where E(x) is (numerically) singular;
``simulate`` integrates with classical RK4 at a fixed step.

File format (JSON, ``format: "tsfuzzy-descriptor/1"``):
    {"format": "tsfuzzy-descriptor/1", "plant": <tsfuzzy-model/1 object>,
     "E": [[[...]]], "e_rule_base": <rule base as in the model format>, "E_param": null | [...]}
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .fuzzy import RuleBase
from .ts_model import TSModel, load_json_file

__all__ = ["DescriptorModel", "DESCRIPTOR_FORMAT", "DESCRIPTOR_MODELS", "simulate", "descriptor_1dof",
           "descriptor_1dof_uncertain",
           "two_link_descriptor_9rule", "two_link_descriptor_dE"]

DESCRIPTOR_FORMAT = "tsfuzzy-descriptor/1"


@dataclass(frozen=True)
class DescriptorModel:
    plant: TSModel
    E: np.ndarray
    e_rule_base: RuleBase
    E_param: np.ndarray | None = None

    def __post_init__(self):
        if not isinstance(self.plant, TSModel):
            raise ValueError("plant must be a models.ts_model.TSModel")
        if self.plant.E is not None:
            raise ValueError("give the E matrices to DescriptorModel (with their own premises), not to the plant")
        if self.plant.state_channel_uncertainty is not None or self.plant.has_output_channel:
            raise ValueError("the descriptor theorems (Ch. 5) have no place for the plant's output channel (Du, Dw, "
                             "output_uncertainty) or state-channel uncertainty (dB_w); drop them from the plant")
        if not isinstance(self.e_rule_base, RuleBase):
            raise ValueError("e_rule_base must be a models.fuzzy.RuleBase")
        n = self.plant.n_states
        E = np.array(self.E, dtype=float)
        re = self.e_rule_base.n_rules
        if E.shape != (re, n, n):
            raise ValueError(f"E must have shape (r_e={re}, {n}, {n}), got {E.shape}")
        if not np.all(np.isfinite(E)):
            raise ValueError("E has non-finite entries")
        object.__setattr__(self, "E", E)
        if self.E_param is not None:
            Ep = np.array(self.E_param, dtype=float)
            par = self.plant.parametric
            if par is None:
                raise ValueError("E_param needs the plant's parametric uncertainty (the same theta)")
            if Ep.shape != (par.n_params, re, n, n):
                raise ValueError(f"E_param must have shape (L={par.n_params}, r_e={re}, {n}, {n}), got {Ep.shape}")
            object.__setattr__(self, "E_param", Ep)

    # ------------------------------------------------------------- sizes
    @property
    def name(self) -> str:
        return self.plant.name

    @property
    def n_states(self) -> int:
        return self.plant.n_states

    @property
    def n_rules(self) -> int:
        return self.plant.n_rules

    @property
    def n_e_rules(self) -> int:
        return self.E.shape[0]

    # ----------------------------------------------------------- blending
    def e_memberships(self, x) -> np.ndarray:
        return self.e_rule_base.memberships(np.asarray(x, dtype=float))

    def E_at(self, x, theta=None) -> np.ndarray:
        """E(mu^e(x), theta) = sum_k mu^e_k (E_k + sum_l theta_l E_kl)."""
        mu = self.e_memberships(x)
        Ek = self.E
        if theta is not None and self.E_param is not None:
            Ek = Ek + np.tensordot(np.asarray(theta, dtype=float), self.E_param, axes=1)
        return np.einsum("...k,kij->...ij", mu, Ek)

    def rhs(self, x, u, w=None, theta=None) -> np.ndarray:
        """xdot from E(x) xdot = sum_i mu_i (A_i(theta) x + B_i(theta) u + D_i w) for one state."""
        x = np.asarray(x, dtype=float).reshape(-1)
        u = np.atleast_1d(np.asarray(u, dtype=float))
        mu = self.plant.memberships(x)
        A, B = self.plant.A, self.plant.B
        if theta is not None and self.plant.parametric is not None:
            A, B = self.plant.parametric.at(A, B, theta)
        f = np.einsum("i,ijk,k->j", mu, A, x) + np.einsum("i,ijk,k->j", mu, B, u)
        if w is not None and self.plant.D is not None:
            f = f + np.einsum("i,ijk,k->j", mu, self.plant.D, np.atleast_1d(np.asarray(w, dtype=float)))
        E = self.E_at(x, theta)
        s = np.linalg.svd(E, compute_uv=False)
        if s[-1] <= 1e-12 * max(s[0], 1.0):
            raise ValueError(f"E(x) is singular at x = {x.tolist()} (smallest singular value {s[-1]:.3g}): "
                             "the descriptor model has no explicit xdot there")
        return np.linalg.solve(E, f)

    def check_regular(self, n_grid: int = 9, tol: float = 1e-9, dE=None) -> float:
        """Smallest relative singular value of E(x, theta) + dE over a grid of the operating domain,
        the theta box's vertices and (with ``dE``, a NormBounded over the E-rules: dE_k =
        sum_l M_l[k] delta_l N_l[k], |delta_l| <= 1) the vertices of the delta box.

        ValueError naming the point where E is (numerically) singular, or -- since the set of
        admissible (x, theta, delta) is connected -- where det E changes sign between two points
        (then E is singular somewhere between them, e.g. Table 5.4's dE on rule 5)."""
        import itertools
        dom = self.plant.domain
        if dom is None or dom.state is None:
            raise ValueError(f"model {self.name!r} has no state domain to check E on")
        if not (isinstance(n_grid, int) and n_grid >= 2):
            raise ValueError(f"n_grid must be an integer >= 2, got {n_grid!r}")
        axes = [np.linspace(lo, hi, n_grid) if np.isfinite([lo, hi]).all() else np.zeros(1) for lo, hi in dom.state]
        # only the states the E premises read matter; the others are held at their centre
        used = {pr.state for pr in self.e_rule_base.premises}
        axes = [a if k in used else a[len(a) // 2:len(a) // 2 + 1] for k, a in enumerate(axes)]
        X = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, self.n_states)
        thetas = [None]
        if self.E_param is not None:
            thetas = [np.array(v) for v in itertools.product(*self.plant.parametric.theta_box.tolist())]
        deltas = [None]
        if dE is not None:
            if len(dE.M) and np.asarray(dE.M[0]).shape[0] != self.n_e_rules:
                raise ValueError(f"dE must be given per E-rule ({self.n_e_rules}), got {np.asarray(dE.M[0]).shape[0]}")
            deltas = [np.array(v) for v in itertools.product(*[[-1.0, 1.0]] * len(dE.M))]
        mu = self.e_memberships(X)
        worst, where = np.inf, None
        dmin, dmax = (np.inf, None), (-np.inf, None)
        for th in thetas:
            Ek = self.E if th is None else self.E + np.tensordot(th, self.E_param, axes=1)
            for de in deltas:
                Ed = Ek
                if de is not None:
                    Ed = Ek + sum(dl * np.einsum("kip,kpj->kij", np.asarray(M, float), np.asarray(N, float))
                                  for dl, M, N in zip(de, dE.M, dE.N1))
                E = np.einsum("xk,kij->xij", mu, Ed)
                s = np.linalg.svd(E, compute_uv=False)
                rel = s[:, -1] / np.maximum(s[:, 0], 1.0)
                k = int(np.argmin(rel))
                if rel[k] < worst:
                    worst, where = float(rel[k]), (X[k], th, de)
                det = np.linalg.det(E)
                a, b = int(np.argmin(det)), int(np.argmax(det))
                if det[a] < dmin[0]:
                    dmin = (float(det[a]), (X[a], th, de))
                if det[b] > dmax[0]:
                    dmax = (float(det[b]), (X[b], th, de))

        def at(w):
            x, th, de = w
            return (f"x = {np.round(x, 4).tolist()}" + ("" if th is None else f", theta = {th.tolist()}")
                    + ("" if de is None else f", dE delta = {de.tolist()}"))
        if worst <= tol:
            raise ValueError(f"E(x) is singular on the domain of {self.name!r}: at {at(where)} the smallest "
                             f"relative singular value is {worst:.3g}")
        if dmin[0] < 0 < dmax[0]:
            raise ValueError(f"E(x) is singular on the domain of {self.name!r}: det E changes sign, "
                             f"{dmax[0]:.4g} at {at(dmax[1])} and {dmin[0]:.4g} at {at(dmin[1])}, "
                             "so E is singular between them")
        return worst

    def product_plant(self, force: bool = False):
        """The plant with the r * r_e product rules (i, k), memberships mu_i mu^e_k and the matrices
        of rule i: the PDC law (5.6) u = sum_ik mu_i mu^e_k (K1_ik e + K2_ik x_r) is an ordinary
        PDC law on it.  When the E premises are the plant's (mu^e = mu) the plant itself, unless
        ``force`` (gains that depend on k although mu^e = mu)."""
        import dataclasses
        if self.same_premises and not force:
            return self.plant
        p = self.plant
        names = {pr.name for pr in p.rule_base.premises}
        ren = {pr.name: (f"e:{pr.name}" if pr.name in names else pr.name) for pr in self.e_rule_base.premises}
        eprem = tuple(dataclasses.replace(pr, name=ren[pr.name]) for pr in self.e_rule_base.premises)
        rules = tuple({**dict(ri), **{ren[a]: b for a, b in dict(rk).items()}}
                      for ri in p.rule_base.rules for rk in self.e_rule_base.rules)
        rb = RuleBase(tuple(p.rule_base.premises) + eprem, rules=rules)
        re = self.n_e_rules

        def rep(a):
            return None if a is None else np.repeat(np.asarray(a), re, axis=0)
        par = p.parametric
        if par is not None:
            from .uncertainty import Parametric
            par = Parametric(np.repeat(par.A, re, axis=1), np.repeat(par.B, re, axis=1), par.theta_box, par.rate_box)
        nb = p.norm_bounded
        if nb is not None:
            from .uncertainty import NormBounded
            nb = NormBounded(tuple(rep(M) for M in nb.M), tuple(rep(N) for N in nb.N1), tuple(rep(N) for N in nb.N2))
        return dataclasses.replace(p, name=f"{p.name}_x_E", rule_base=rb, A=rep(p.A), B=rep(p.B), D=rep(p.D),
                                   C=rep(p.C), a0=rep(p.a0), parametric=par, norm_bounded=nb,
                                   source=f"{p.source}; product rules (i, k) of the descriptor model's premises")

    @property
    def same_premises(self) -> bool:
        """mu^e = mu: the E rule base is the plant's (r = r_e, thesis Thm 5.5/5.6/5.8)."""
        return self.e_rule_base.to_dict() == self.plant.rule_base.to_dict()

    # ----------------------------------------------------------------- io
    def to_dict(self) -> dict:
        return {"format": DESCRIPTOR_FORMAT, "plant": self.plant.to_dict(), "E": self.E.tolist(),
                "e_rule_base": self.e_rule_base.to_dict(),
                "E_param": None if self.E_param is None else self.E_param.tolist()}

    @classmethod
    def from_dict(cls, d) -> "DescriptorModel":
        if d.get("format") != DESCRIPTOR_FORMAT:
            raise ValueError(f"not a descriptor model: format is {d.get('format')!r}, expected {DESCRIPTOR_FORMAT!r}")
        return cls(TSModel.from_dict(d["plant"]), np.array(d["E"], dtype=float), RuleBase.from_dict(d["e_rule_base"]),
                   None if d.get("E_param") is None else np.array(d["E_param"], dtype=float))

    def save(self, path) -> Path:
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1))
        return path

    @classmethod
    def load(cls, path) -> "DescriptorModel":
        return load_json_file(path, "descriptor model", cls.from_dict)


def simulate(model: DescriptorModel, control: Callable, x0, t_final: float, dt: float, *,
             w: Callable | None = None, theta: Callable | None = None, reference=None):
    """RK4 at a fixed step of E(x) xdot = f(x, u, w) with u = control(t, x, x_r) held over the step.

    ``reference`` = (A_r, D_r, r(t), x_r0) integrates x_r' = A_r x_r + D_r r(t) beside the plant.
    Returns dict t (N+1,), x (N+1, n), x_r (N+1, n) or None, u (N, m).
    """
    if not (dt > 0 and t_final > 0):
        raise ValueError(f"need dt > 0 and t_final > 0, got dt={dt!r}, t_final={t_final!r}")
    steps = int(round(t_final / dt))
    x = np.asarray(x0, dtype=float).reshape(-1).copy()
    if x.size != model.n_states:
        raise ValueError(f"x0 must have {model.n_states} entries, got {x.size}")
    if reference is not None:
        Ar, Dr, rfun, xr0 = reference
        Ar, Dr = np.asarray(Ar, float), np.atleast_2d(np.asarray(Dr, float))
        xr = np.asarray(xr0, dtype=float).reshape(-1).copy()
    else:
        xr = None
    ts, xs, xrs, us = [0.0], [x.copy()], [None if xr is None else xr.copy()], []
    wf = (lambda t: None) if w is None else w
    thf = (lambda t: None) if theta is None else theta

    def f(t, xx, u):
        return model.rhs(xx, u, wf(t), thf(t))

    def fr(t, z):
        return Ar @ z + Dr @ np.atleast_1d(rfun(t))

    for k in range(steps):
        t = k * dt
        u = np.atleast_1d(np.asarray(control(t, x, xr), dtype=float))
        k1 = f(t, x, u)
        k2 = f(t + dt / 2, x + dt / 2 * k1, u)
        k3 = f(t + dt / 2, x + dt / 2 * k2, u)
        k4 = f(t + dt, x + dt * k3, u)
        if xr is not None:
            r1 = fr(t, xr)
            r2 = fr(t + dt / 2, xr + dt / 2 * r1)
            r3 = fr(t + dt / 2, xr + dt / 2 * r2)
            r4 = fr(t + dt, xr + dt * r3)
            xr = xr + dt / 6 * (r1 + 2 * r2 + 2 * r3 + r4)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise FloatingPointError(f"descriptor simulation diverged at t = {t + dt:.4g} s")
        ts.append((k + 1) * dt)
        xs.append(x.copy())
        xrs.append(None if xr is None else xr.copy())
        us.append(u)
    return {"t": np.array(ts), "x": np.array(xs), "x_r": None if xr is None else np.array(xrs), "u": np.array(us)}


def descriptor_1dof(a: float = 0.2, b: float = 1.0, c: float = -1.0, d: float = 10.0,
                    phi: float = 4.0) -> DescriptorModel:
    """Thesis example (5.23)/(5.24) (Sec. 5.3.3, from [86]):

        (1 + a cos theta) theta'' = -b theta'^3 + c theta + d u + 0.1 w,   x = [theta, theta'].

    The extraction lost the dots and phi: the printed A_1 = [[0, 1], [c, -b phi^2]] is the
    sector form of -b theta'^3 = -b (theta'^2) theta' with theta'^2 in [0, phi^2] -- so the bound
    |.| < phi = 4 is on theta' = x2, and the printed "mu_1 = x2^2/2" is x2^2/phi^2 (the "2" is
    phi's exponent).  Rules: mu_1 = x2^2/phi^2, mu_2 = 1 - mu_1; A_2 = [[0, 1], [c, 0]];
    B_1 = B_2 = [0, d]; D_i = [0, 0.1].  Left-hand side: mu^e_1 = (1 + cos x1)/2, mu^e_2 =
    (1 - cos x1)/2, E_1 = diag(1, 1 + a), E_2 = diag(1, 1 - a), so sum_k mu^e_k E_k =
    diag(1, 1 + a cos x1) exactly.
    """
    from .fuzzy import Premise, SectorWeight
    from .ts_model import Domain
    for name, v in (("a", a), ("phi", phi)):
        if not v > 0:
            raise ValueError(f"{name} must be positive, got {v!r}")
    if not a < 1:
        raise ValueError(f"a must be below 1 (E = diag(1, 1 + a cos x1) must stay regular), got {a!r}")
    A = np.array([[[0.0, 1.0], [c, -b * phi ** 2]], [[0.0, 1.0], [c, 0.0]]])
    B = np.array([[[0.0], [d]], [[0.0], [d]]])
    D = np.array([[[0.0], [0.1]], [[0.0], [0.1]]])
    rb = RuleBase((Premise("x2sq", 1, {"big": SectorWeight(0.0, phi ** 2),
                                        "small": SectorWeight(0.0, phi ** 2, complement=True)},
                           transform="square", domain=(0.0, phi ** 2)),), rules=({"x2sq": "big"}, {"x2sq": "small"}))
    erb = RuleBase((Premise("cosx1", 0, {"e1": SectorWeight(-1.0, 1.0), "e2": SectorWeight(-1.0, 1.0, complement=True)},
                            transform="cos"),), rules=({"cosx1": "e1"}, {"cosx1": "e2"}))
    plant = TSModel(name="descriptor_1dof", rule_base=rb, A=A, B=B, D=D, C=np.tile([[[1.0, 0.0]]], (2, 1, 1)),
                    domain=Domain(state=((-np.pi, np.pi), (-phi, phi))),
                    state_names=("theta [rad]", "thetadot [rad/s]"), input_names=("u",),
                    source="thesis eq. (5.23)-(5.24), Sec. 5.3.3 (from [86])",
                    meta={"plant": "descriptor_1dof", "params": {"a": a, "b": b, "c": c, "d": d, "phi": phi}})
    E = np.array([np.diag([1.0, 1.0 + a]), np.diag([1.0, 1.0 - a])])
    return DescriptorModel(plant, E, erb)


def descriptor_1dof_uncertain(*, theta: float = 0.5, rate: float = 1.0, general_B: bool = True,
                              same_premises: bool = False, dA: float = 0.1, dB: float = 0.05,
                              input_theta: bool = True) -> DescriptorModel:
    """A test-scale uncertain descriptor model built on example (5.23)/(5.24) (not a thesis model):
    every ingredient of (5.25)-(5.27) on two states, for Theorems 5.3-5.8.

    theta_1 scales the inertia term: E_k(theta) = E_k + theta_1 E_k1, E_11 = diag(0, a),
    E_21 = diag(0, -a), so E = diag(1, 1 + a (1 + theta_1) cos x1); theta_2 the input gain:
    B_i(theta) = B_i + theta_2 [0, 0.2 d]; theta in [-theta, theta]^2, rates in [-rate, rate]^2.
    ``general_B``: B_2 = [0, 0.8 d] instead of B_1 = B_2 (so the common-B theorems do not apply).
    Norm-bounded: |dc| <= dA on the x1 entry of row 2 with dB = [0, dB d] (dB = 0 gives dB = 0).
    ``same_premises``: E_k on the plant's premises (mu^e = mu, r = r_e) with E_1 = diag(1, 1 + a),
    E_2 = diag(1, 1 - a).  ``input_theta=False``: theta_2 left out (L = 1, fewer vertices)."""
    from .uncertainty import NormBounded, Parametric
    base = descriptor_1dof()
    p, a, d = base.plant, 0.2, 10.0
    B = p.B.copy()
    if general_B:
        B[1] = [[0.0], [0.8 * d]]
    Bl = np.zeros((2, 2, 2, 1))
    Bl[1, :, 1, 0] = 0.2 * d
    L = 2 if input_theta else 1
    par = Parametric(np.zeros((L, 2, 2, 2)), Bl[:L], theta_box=[[-theta, theta]] * L, rate_box=[[-rate, rate]] * L)
    M = np.tile(np.array([[[0.0], [1.0]]]), (2, 1, 1))
    N1 = np.tile(np.array([[[dA, 0.0]]]), (2, 1, 1))
    N2 = np.tile(np.array([[[dB * d]]]), (2, 1, 1))
    nb = NormBounded((M,), (N1,), (N2,)) if (dA or dB) else None
    from dataclasses import replace
    plant = replace(p, name="descriptor_1dof_uncertain", B=B, parametric=par, norm_bounded=nb,
                    source="test-scale model built on thesis eq. (5.23)-(5.24); not a thesis model")
    El = np.zeros((L, 2, 2, 2))
    El[0, 0, 1, 1], El[0, 1, 1, 1] = a, -a
    erb = plant.rule_base if same_premises else base.e_rule_base
    return DescriptorModel(plant, base.E, erb, E_param=El)


DESCRIPTOR_MODELS = {"descriptor_1dof": descriptor_1dof, "descriptor_1dof_uncertain": descriptor_1dof_uncertain}


def two_link_descriptor_9rule() -> DescriptorModel:
    """Thesis Sec. 5.7.1, Tables 5.1-5.4: the two-link manipulator as an uncertain descriptor model.

    x = [q1, q1dot, q2, q2dot]; rule i = (x1 set, x3 set) in Table 5.1's order (N, Z, P each,
    x1 slowest), triangular sets with centres -pi/3, 0, pi/3 (shoulders beyond), mu^e = mu (r = r_e).
    (E_i(theta) + dE_i) x' = (A_i(theta) + dA_i) x + B u + D_i w with theta_1, theta_2 in
    [-0.05, 0.05] (the mass perturbations dm1, dm2; rates of 0.05 sin 2t, 0.05 cos 2t: [-0.1, 0.1]):
      A_i0 rows 2/4 = (a21, a23), (a41, a43) of Table 5.2 (row 1 = e2', row 3 = e4'),
      A_i1 = only row 2 (a121, a123); A_i2 rows 2 and 4 (a221, a223, a241, a243);
      E_i0 = [[1,0,0,0],[0,2,0,e24],[0,0,1,0],[0,e42,0,1]] with e24 = e42 = Table 5.4 row 1,
      E_i1 = e2 e2', E_i2 = [[0..],[0,1,0,e],[0..],[0,e,0,1]] with e = Table 5.4 row 2,
      B = D_i = [[0,0],[1,0],[0,0],[0,1]].
    Norm-bounded parts: |dA_i[row, col]| <= delta a of Table 5.3 (rows 2 and 4) and
    |dE_i[2,4]|, |dE_i[4,2]| <= delta e of Table 5.4 row 3, each as one scalar term per entry
    (``NormBounded.from_interval_bounds``); the dE terms are returned in ``meta["dE"]`` as a
    NormBounded over the E-rules (see ``two_link_descriptor_dE``).
    Domain: x1, x3 in [-pi/3, pi/3], x2, x4 in [-5, 5]; u1 in [-25, 25], u2 in [-15, 15].
    """
    import math

    from .fuzzy import Premise, Triangular
    from .ts_model import Domain
    from .uncertainty import NormBounded, Parametric
    t52 = {
        "a021": [13.85, 14.52, 14.50, 19.28, 18.53, 19.28, 14.50, 14.52, 13.85],
        "a023": [2.41, 1.155, -0.085, 2.01, 2.488, 2.01, -0.085, 1.155, 2.41],
        "a041": [-2.34, -1.88, -1.259, -1.91, -1.78, -1.91, -1.259, -1.88, -2.34],
        "a043": [10.49, 12.08, 8.531, 10.10, 12.19, 10.10, 8.531, 12.08, 10.49],
        "a121": [9.244, 7.775, 7.25, 10.29, 10.98, 10.29, 7.25, 7.775, 9.244],
        "a123": [-0.975, -0.963, -0.881, 0.196, 0.385, 0.196, -0.881, -0.963, -0.975],
        "a221": [19.99, 4.645, 2.719, 13.68, 10.95, 13.68, 2.719, 4.645, 19.99],
        "a223": [-11.72, -8.13, -3.93, 3.913, 6.144, 3.913, -3.93, -8.13, -11.72],
        "a241": [17.37, -6.08, -0.069, 5.564, -5.65, 5.564, -0.069, -6.08, 17.37],
        "a243": [-8.967, 3.193, 9.147, 13.92, 14.44, 13.92, 9.147, 3.193, -8.967]}
    t53 = {(1, 0): [0.835, 1.489, 1.152, 1.331, 1.588, 1.331, 1.152, 1.489, 0.835],
           (1, 1): [0.067, 0, 0, 0, 0, 0, 0, 0, 0.067],
           (1, 2): [0.209, 0.894, 0.66, 1.489, 1.678, 1.489, 0.66, 0.894, 0.209],
           (1, 3): [0.057, 0, 0, 0, 0, 0, 0, 0, 0.057],
           (3, 0): [0.463, 1.502, 0.925, 1.13, 1.464, 1.13, 0.925, 1.502, 0.463],
           (3, 1): [0.05, 0, 0, 0, 0.66, 0, 0, 0, 0.05],
           (3, 2): [0.68, 1.283, 0.94, 1.508, 1.516, 1.508, 0.94, 1.283, 0.68],
           (3, 3): [0.068, 0, 0, 0, 0, 0, 0, 0, 0.068]}
    e0 = [1.061, 0.641, -0.574, 0.641, 1.206, 0.641, -0.574, 0.641, 1.061]
    e2 = [1.024, 0.653, 0.037, 0.653, 1.149, 0.653, 0.037, 0.653, 1.024]
    de = [0.256, 0.386, 0.386, 0.386, 0.386, 0.386, 0.386, 0.386, 0.256]
    r = 9
    A0, A1, A2 = np.zeros((r, 4, 4)), np.zeros((r, 4, 4)), np.zeros((r, 4, 4))
    E0, E1, E2 = np.zeros((r, 4, 4)), np.zeros((r, 4, 4)), np.zeros((r, 4, 4))
    dA = np.zeros((r, 4, 4))
    for i in range(r):
        A0[i, 0, 1] = A0[i, 2, 3] = 1.0
        A0[i, 1, 0], A0[i, 1, 2] = t52["a021"][i], t52["a023"][i]
        A0[i, 3, 0], A0[i, 3, 2] = t52["a041"][i], t52["a043"][i]
        A1[i, 1, 0], A1[i, 1, 2] = t52["a121"][i], t52["a123"][i]
        A2[i, 1, 0], A2[i, 1, 2] = t52["a221"][i], t52["a223"][i]
        A2[i, 3, 0], A2[i, 3, 2] = t52["a241"][i], t52["a243"][i]
        E0[i] = [[1, 0, 0, 0], [0, 2, 0, e0[i]], [0, 0, 1, 0], [0, e0[i], 0, 1]]
        E1[i, 1, 1] = 1.0
        E2[i] = [[0, 0, 0, 0], [0, 1, 0, e2[i]], [0, 0, 0, 0], [0, e2[i], 0, 1]]
        for (a, b), vals in t53.items():
            dA[i, a, b] = vals[i]
    B = np.tile(np.array([[0.0, 0], [1, 0], [0, 0], [0, 1]]), (r, 1, 1))
    par = Parametric(np.array([A1, A2]), np.zeros((2, r, 4, 2)), theta_box=[[-0.05, 0.05], [-0.05, 0.05]],
                     rate_box=[[-0.1, 0.1], [-0.1, 0.1]])
    nb = NormBounded.from_interval_bounds(dA, np.zeros((r, 4, 2)))
    c = math.pi / 3
    sets = {"neg": Triangular(None, -c, 0.0), "zero": Triangular(-c, 0.0, c), "pos": Triangular(0.0, c, None)}
    rb = RuleBase((Premise("x1", 0, sets, domain=(-c, c)), Premise("x3", 2, sets, domain=(-c, c))))
    plant = TSModel(name="two_link_descriptor_9rule", rule_base=rb, A=A0, B=B, D=B.copy(),
                    C=np.tile(np.array([[0.0, 1, 0, 0], [0, 0, 0, 1]]), (r, 1, 1)), parametric=par, norm_bounded=nb,
                    domain=Domain(state=((-c, c), (-5.0, 5.0), (-c, c), (-5.0, 5.0)),
                                  input=((-25.0, 25.0), (-15.0, 15.0))),
                    state_names=("q1 [rad]", "q1dot [rad/s]", "q2 [rad]", "q2dot [rad/s]"),
                    input_names=("tau1 [N m]", "tau2 [N m]"),
                    source="thesis Sec. 5.7.1, Tables 5.1-5.4 (descriptor model, masses +-5 %)",
                    meta={"plant": "two_link", "params": {"m1": 1.0, "m2": 1.0, "l1": 1.0, "l2": 1.0, "g": 9.81},
                          "dE_bounds": de})
    return DescriptorModel(plant, np.array(E0), rb, E_param=np.array([E1, E2]))


def two_link_descriptor_dE(model: DescriptorModel | None = None):
    """The norm-bounded dE_i of Table 5.4 row 3: |dE_i[2,4]|, |dE_i[4,2]| <= delta e_i, as a
    NormBounded over the E-rules (terms M (r_e, n, 1), N1 (r_e, 1, n), N2 = 0)."""
    from .uncertainty import NormBounded
    model = model or two_link_descriptor_9rule()
    de = model.plant.meta["dE_bounds"]
    r = len(de)
    dE = np.zeros((r, 4, 4))
    for i in range(r):
        dE[i, 1, 3] = dE[i, 3, 1] = de[i]
    return NormBounded.from_interval_bounds(dE, np.zeros((r, 4, 1)))


DESCRIPTOR_MODELS["two_link_descriptor_9rule"] = two_link_descriptor_9rule
