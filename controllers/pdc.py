"""PDC (parallel distributed compensation) policies: plain callables ``policy(obs) -> action``.

Control laws (all gains per rule, memberships mu_i of the model's rule base evaluated at the
plant state x):

* regulation   u = sum_i mu_i K_i x                          (thesis eq. 2.45)
* tracking_x   u = sum_i mu_i (K1_i x + K2_i x_r)            (eq. 3.10; seed 003 eq. 7)
* tracking_e   u = sum_i mu_i (K1_i e + K2_i x_r), e = x - x_r  (eq. 4.52)
* two_dof      u = sat(sum_i mu_i K_i e + u_ff), u_ff = B_mu^+ (x_r' - A_mu x_r - a0_mu)
               (the model-matching feed-forward of ``TSModel.matching_input``; x_r' observed after x_r,
               envs' ``reference_rate=True``; ``controllers.lmi.saturated_tracking``)

Operating point.  A model identified about an equilibrium (``TSModel.x_eq``, ``u_eq``, e.g.
``models.identify.linearize``) is in deviations; its policy then computes the law above on
x - x_eq (and x_r - x_eq) -- memberships included -- and outputs u_eq + (feedback), so no
hand-written feed-forward is needed.  ``from_design`` takes the operating point from the model.

plus an optional feed-forward term u_ff(obs) (e.g. the buck converter's eq. 2.51) and an optional
actuator saturation.  Saturation is explicit: it is off unless bounds are given, and the policy
counts the calls in which it clipped (``n_saturated``).

Observation layout.  By default the first n entries of ``obs`` are x and, for tracking laws, the
next n are x_r (the layout of this package's environments with a reference model).  Pass
``state_index`` / ``reference_index`` for other layouts.

The per-call path is allocation-light: memberships in pure Python on floats (an outer product
for grid rule bases), then one stacked matrix-vector product.  For the 9-rule manipulator one
call measured 6.6 us here, 2.6 us of it the memberships (``scripts/bench_lmi.py``; the rest is
numpy's per-call overhead on 8-vectors).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from tsfuzzy.models.fuzzy import SCALAR_TRANSFORMS as SCALAR
from tsfuzzy.models.fuzzy import RuleBase, grid_rules

from .lmi.result import DesignResult

__all__ = ["PDCPolicy", "load_policy"]


class PDCPolicy:
    """A PDC controller on observations.

    Parameters
    ----------
    rule_base : the T-S model's rule base (premises read the plant state x).
    law : "regulation", "tracking_x", "tracking_e" or "two_dof".
    K : (r, m, n) gains for regulation and two_dof (on e); K1 (r, m, n) and K2 (r, m, n) for tracking.
    state_index, reference_index : positions of x and x_r in the observation.
    model : the T-S model whose feed-forward a two_dof law adds (``TSModel.matching_input``).
    rate_index : positions of x_r' in the observation (two_dof; default the n entries after x_r).
    feedforward : optional callable obs -> (m,) added to the feedback.
    saturation : optional (low, high) bounds (scalars or (m,) arrays) applied last.
    x_eq, u_eq : optional operating point: the law acts on x - x_eq (x_r - x_eq) and adds u_eq.
    """

    def __init__(self, rule_base: RuleBase, law: str, *, K=None, K1=None, K2=None,
                 state_index: Sequence[int] | None = None, reference_index: Sequence[int] | None = None,
                 feedforward: Callable[[np.ndarray], np.ndarray] | None = None, saturation=None,
                 x_eq=None, u_eq=None, model=None, rate_index: Sequence[int] | None = None):
        if law not in ("regulation", "tracking_x", "tracking_e", "two_dof"):
            raise ValueError(f"unknown control law {law!r}")
        self._ff_model = None
        if law == "two_dof":          # e-feedback K e = K x - K x_r, plus the model-matching feed-forward
            if model is None:
                raise ValueError("a two_dof policy needs the T-S model of its feed-forward (model=...)")
            if K is None:
                raise ValueError("a two_dof policy needs gains K")
            K = np.asarray(K, dtype=float)
            G, (r, m, n) = _stacked_gains("tracking_e", None, K, np.zeros_like(K))
            self._ff_model = model
        else:
            G, (r, m, n) = _stacked_gains(law, K, K1, K2)
        if r != rule_base.n_rules:
            raise ValueError(f"gains are for {r} rules, the rule base has {rule_base.n_rules}")
        if not np.all(np.isfinite(G)):
            raise ValueError("gains have non-finite entries")
        sidx, idx = _observation_index(law, n, state_index, reference_index)
        if law == "two_dof":
            ridx = list(range(idx[-1] + 1, idx[-1] + 1 + n)) if rate_index is None else [int(i) for i in rate_index]
            if len(ridx) != n:
                raise ValueError(f"rate_index must list {n} observation entries, got {len(ridx)}")
            self._rate_index = np.array(ridx, dtype=np.intp)
        if rule_base.max_state_index >= n:
            raise ValueError(f"the rule base reads state {rule_base.max_state_index}, the gains have n={n}")
        self.rule_base, self.law = rule_base, law
        self.n_rules, self.n_inputs, self.n_states = r, m, n
        self.obs_index = np.array(idx, dtype=np.intp)
        self._contiguous = idx == list(range(len(idx)))
        self._nz = len(idx)                        # the law's z = x or (x, x_r)
        self._min_obs = max(idx) + 1
        if law == "two_dof":
            self._min_obs = max(self._min_obs, int(self._rate_index.max()) + 1)
        self._G = np.ascontiguousarray(G.reshape(r * m, -1))          # stacked (r m, nz)
        # premise plan on observation indices (state k of the model -> obs[sidx[k]])
        self._plan = tuple((sidx[k], tf, fns, users) for k, tf, fns, users in rule_base._splan)
        # full grid rule base (e.g. 3 x 3 = 9 rules, first premise slowest): the firing strengths
        # are the outer product of the per-premise membership vectors
        self._grid = None
        if list(rule_base.rules) == grid_rules(rule_base.premises) and len(rule_base.premises) in (1, 2):
            self._grid = tuple((sidx[p.state], SCALAR[p.transform], tuple(mf.scalar for mf in p.sets.values()))
                               for p in rule_base.premises)
        # the batch path's vectorized plan (triangular grid rule bases)
        self._batch_grid = None if self._grid is None else _batch_grid_plan(rule_base, sidx)
        self.feedforward = feedforward
        self.saturation = None
        if saturation is not None:
            lo, hi = (np.broadcast_to(np.asarray(b, dtype=float), (m,)).copy() for b in saturation)
            if np.any(lo > hi):
                raise ValueError(f"saturation low {lo.tolist()} exceeds high {hi.tolist()}")
            self.saturation = (lo, hi)
        self.n_saturated = 0
        self.n_calls = 0
        self.x_eq = self.u_eq = None
        self._obs_offset = None
        if (x_eq is None) != (u_eq is None):
            raise ValueError("an operating point needs both x_eq and u_eq")
        if x_eq is not None:
            self.x_eq, self.u_eq, self._obs_offset = _operating_point(x_eq, u_eq, n, m, self._min_obs, sidx, idx,
                                                                      law)

    def memberships(self, obs) -> list[float]:
        """mu_i at this observation's plant state (pure Python)."""
        if self._grid is not None:
            if len(self._grid) == 1:
                (k, tf, fns), = self._grid
                z = tf(obs[k])
                w = [f(z) for f in fns]
            else:
                (k1, tf1, f1), (k2, tf2, f2) = self._grid
                z1, z2 = tf1(obs[k1]), tf2(obs[k2])
                v2 = [f(z2) for f in f2]
                w = [a * b for a in [f(z1) for f in f1] for b in v2]
        else:
            w = [1.0] * self.n_rules
            for k, tf, fns, users in self._plan:
                z = tf(obs[k])
                vals = [f(z) for f in fns]
                for i, slot in users:
                    w[i] *= vals[slot]
        total = math.fsum(w)
        if not total > 0.0:
            x = [float(obs[int(i)]) for i in self.obs_index[: self.n_states]]
            raise ValueError(f"no rule fires at plant state {x}: outside the rule base's support "
                             "(or the observation is not finite)")
        return [v / total for v in w]

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        if obs.ndim != 1 or obs.shape[0] < self._min_obs:
            raise ValueError(f"observation must be a vector with at least {self._min_obs} entries, "
                             f"got shape {obs.shape}")
        dev = obs
        if self._obs_offset is not None:
            dev = obs.copy()
            dev[: self._min_obs] -= self._obs_offset
        mu = self.memberships(dev.tolist())
        z = dev[: self._nz] if self._contiguous else dev[self.obs_index]
        u = np.dot(mu, (self._G @ z).reshape(self.n_rules, self.n_inputs))
        if self._ff_model is not None:
            u = u + self._u_ff(mu, dev)
        if self.u_eq is not None:
            u = u + self.u_eq
        if self.feedforward is not None:
            u = u + np.asarray(self.feedforward(obs), dtype=float)
        if not math.isfinite(float(u.sum())):
            raise ValueError(f"control is not finite ({u.tolist()}) at observation {obs.tolist()}")
        self.n_calls += 1
        if self.saturation is not None:
            lo, hi = self.saturation
            clipped = np.minimum(np.maximum(u, lo), hi)
            if not np.array_equal(clipped, u):
                self.n_saturated += 1
            u = clipped
        return u

    def batch(self, obs) -> np.ndarray:
        """The law for N observations at once: ``obs`` (N, >= n_obs) -> actions (N, m).

        Memberships vectorized (``RuleBase.firing_strengths`` on the N plant states), then one
        stacked product; the same values as N calls of the policy to rounding (the per-call
        path sums the firing strengths with ``math.fsum``).  Saturation and feed-forward as in
        ``__call__`` (the feed-forward is called per row); ``n_calls`` / ``n_saturated`` count rows.
        A row where no rule fires or the control is not finite raises ValueError naming the row.
        """
        O = np.asarray(obs, dtype=float)
        if O.ndim != 2 or O.shape[1] < self._min_obs:
            raise ValueError(f"observations must be an (N, >= {self._min_obs}) array, got shape {O.shape}")
        D = O
        if self._obs_offset is not None:
            D = O.copy()
            D[:, : self._min_obs] -= self._obs_offset
        Xs = None if self._batch_grid is not None else D[:, self.obs_index[: self.n_states]]
        w = self._batch_firing(D) if Xs is None else self.rule_base.firing_strengths(Xs)
        total = w.sum(axis=1)
        if not (total > 0.0).all():
            Xs = D[:, self.obs_index[: self.n_states]]
            k = int(np.flatnonzero(~(total > 0.0))[0])
            raise ValueError(f"row {k}: no rule fires at plant state {Xs[k].tolist()}: outside the rule base's "
                             "support (or the observation is not finite)")
        mu = w / total[:, None]
        Z = D[:, : self._nz] if self._contiguous else D[:, self.obs_index]
        GZ = (Z @ self._G.T).reshape(O.shape[0], self.n_rules, self.n_inputs)
        u = np.einsum("nr,nrm->nm", mu, GZ)
        if self._ff_model is not None:
            u = u + np.array([self._u_ff(mu[k], D[k]) for k in range(len(D))])
        if self.u_eq is not None:
            u = u + self.u_eq
        if self.feedforward is not None:
            u = u + np.array([np.asarray(self.feedforward(o), dtype=float).reshape(self.n_inputs) for o in O])
        if not np.isfinite(u).all():
            k = int(np.flatnonzero(~np.isfinite(u).all(axis=1))[0])
            raise ValueError(f"row {k}: control is not finite ({u[k].tolist()}) at observation {O[k].tolist()}")
        self.n_calls += O.shape[0]
        if self.saturation is not None:
            lo, hi = self.saturation
            clipped = np.minimum(np.maximum(u, lo), hi)
            self.n_saturated += int(np.any(clipped != u, axis=1).sum())
            u = clipped
        return u

    def _u_ff(self, mu, dev) -> np.ndarray:
        """The two_dof feed-forward B_mu^+ (x_r' - A_mu x_r - a0_mu) at one (deviation) observation."""
        n = self.n_states
        return self._ff_model.matching_input(dev[self.obs_index[n:]], dev[self._rate_index], mu)

    def _batch_firing(self, D: np.ndarray) -> np.ndarray:
        """Firing strengths of a 1- or 2-premise grid rule base of triangular sets, all sets of
        all premises in one pass: mu = min((z - l)/(c - l), (r - z)/(r - c)) clipped to [0, 1],
        which is ``Triangular.scalar``'s value bit for bit (for z <= c the falling ramp is >= 1,
        so the min is the rising quotient, 0 at or beyond the foot; symmetrically for z > c; a
        missing side is -inf/+inf over a width of 1: its ramp is +inf); w = outer product of
        the premise memberships (first premise slowest)."""
        cols, ident, per, L, C, R, CL, RC, s1 = self._batch_grid
        if ident:
            Z = np.ascontiguousarray(D[:, cols])    # (column indexing gives a Fortran-ordered array)
        else:
            Z = np.empty((len(D), len(cols)))
            j = 0
            for k, tf, s in per:
                Z[:, j: j + s] = tf(D[:, k])[:, None]
                j += s
        with np.errstate(invalid="ignore"):      # (an infinite z on a missing side: NaN)
            mu = np.subtract(Z, L)
            mu /= CL
            down = np.subtract(R, Z)
            down /= RC
        np.minimum(mu, down, out=mu)
        np.maximum(mu, 0.0, out=mu)
        np.minimum(mu, 1.0, out=mu)
        if len(per) == 1:
            return mu
        return (mu[:, :s1, None] * mu[:, None, s1:]).reshape(len(D), -1)

    def same_law(self, other) -> bool:
        """True if ``other`` is a PDC policy computing the same law (rule base, gains, layout,
        operating point, saturation; no feed-forward on either) -- so one batch call serves both."""
        if not isinstance(other, PDCPolicy) or self.feedforward is not None or other.feedforward is not None:
            return False
        if self._ff_model is not None or other._ff_model is not None:
            if self._ff_model is not other._ff_model or not np.array_equal(self._rate_index, other._rate_index):
                return False
        if self.rule_base is not other.rule_base and self.rule_base != other.rule_base:
            return False
        pairs = [(self._G, other._G), (self.obs_index, other.obs_index)]
        for a, b in ((self.x_eq, other.x_eq), (self.u_eq, other.u_eq)):
            if (a is None) != (b is None):
                return False
            if a is not None:
                pairs.append((a, b))
        if (self.saturation is None) != (other.saturation is None):
            return False
        if self.saturation is not None:
            pairs += list(zip(self.saturation, other.saturation))
        return self.law == other.law and all(x.shape == y.shape and np.array_equal(x, y) for x, y in pairs)

    @classmethod
    def from_design(cls, design: DesignResult, **kwargs) -> "PDCPolicy":
        """The design's law; an ``operating_point`` design (affine models, thesis App. A) gives
        u = sum_j mu_j K_j (x - x_d) + u_d(mu) with u_d(mu) = -B_mu^+ (A_mu x_d + a0_mu) (eq. A.7),
        written as regulation on x plus the feed-forward u_d(mu) - sum_j mu_j K_j x_d (memberships
        at x)."""
        g = design.gains
        if design.law == "operating_point":
            if "feedforward" in kwargs:
                raise ValueError("an operating-point design brings its own feed-forward u_d(mu)")
            model, K = design.model, g["K"]
            x_d = np.asarray(design.extras["operating_point"]["x_d"], dtype=float)
            sidx = list(range(model.n_states)) if kwargs.get("state_index") is None else list(kwargs["state_index"])
            Kx_d = K @ x_d                                           # (r, m)

            def u_ff(obs):
                mu = model.rule_base.memberships(np.asarray(obs, dtype=float)[sidx])
                return model.holding_input(x_d, mu) - mu @ Kx_d

            return cls(model.rule_base, "regulation", K=K, feedforward=u_ff, **kwargs)
        if design.model.x_eq is not None:
            kwargs.setdefault("x_eq", design.model.x_eq)
            kwargs.setdefault("u_eq", design.model.u_eq)
        if design.law == "regulation":
            return cls(design.model.rule_base, "regulation", K=g["K"], **kwargs)
        if design.law == "two_dof":
            umax = design.bound.get("u_max")
            if umax is not None:
                kwargs.setdefault("saturation", (-np.asarray(umax, dtype=float), np.asarray(umax, dtype=float)))
            return cls(design.model.rule_base, "two_dof", K=g["K"], model=design.model, **kwargs)
        return cls(design.model.rule_base, design.law, K1=g["K1"], K2=g["K2"], **kwargs)


def _stacked_gains(law: str, K, K1, K2):
    """(G, (r, m, n)): the law's gains stacked on z = x (regulation) or z = (x, x_r) (tracking;
    K1 e + K2 x_r = K1 x + (K2 - K1) x_r for ``tracking_e``)."""
    if law == "regulation":
        if K is None:
            raise ValueError("a regulation policy needs gains K")
        K = np.asarray(K, dtype=float)
        return K, K.shape
    if K1 is None or K2 is None:
        raise ValueError(f"a {law} policy needs gains K1 and K2")
    K1, K2 = np.asarray(K1, dtype=float), np.asarray(K2, dtype=float)
    r, m, n = K1.shape
    if K2.shape != (r, m, n):
        raise ValueError(f"K2 must have the shape of K1 {K1.shape}, got {K2.shape}")
    return np.concatenate([K1, K2 - K1 if law == "tracking_e" else K2], axis=2), (r, m, n)


def _observation_index(law: str, n: int, state_index, reference_index) -> tuple[list, list]:
    """(positions of x, positions of z = x or (x, x_r)) in the observation (module docstring)."""
    sidx = list(range(n)) if state_index is None else [int(i) for i in state_index]
    if len(sidx) != n:
        raise ValueError(f"state_index must list {n} observation entries, got {len(sidx)}")
    idx = list(sidx)
    if law != "regulation":
        ridx = list(range(n, 2 * n)) if reference_index is None else [int(i) for i in reference_index]
        if len(ridx) != n:
            raise ValueError(f"reference_index must list {n} observation entries, got {len(ridx)}")
        idx += ridx
    return sidx, idx


def _batch_grid_plan(rule_base: RuleBase, sidx: list):
    """The vectorized plan of :meth:`PDCPolicy.batch` for a grid rule base of triangular sets
    (None for other sets): all sets of all premises side by side; a missing left (right) side is
    -inf (+inf) over a width of 1, so that its ramp saturates at 1 (see ``_batch_firing``)."""
    from tsfuzzy.models.fuzzy import TRANSFORMS, Triangular

    sets = [list(p.sets.values()) for p in rule_base.premises]
    if not all(isinstance(mf, Triangular) for ss in sets for mf in ss):
        return None
    flat = [mf for ss in sets for mf in ss]
    L = np.array([-np.inf if mf.left is None else mf.left for mf in flat])
    C = np.array([mf.center for mf in flat])
    R = np.array([np.inf if mf.right is None else mf.right for mf in flat])
    CL = np.array([1.0 if mf.left is None else mf.center - mf.left for mf in flat])
    RC = np.array([1.0 if mf.right is None else mf.right - mf.center for mf in flat])
    tfs = [TRANSFORMS[p.transform] for p in rule_base.premises]
    cols = np.array([sidx[p.state] for p, ss in zip(rule_base.premises, sets) for _ in ss])
    ident = all(p.transform == "identity" for p in rule_base.premises)
    per = tuple((sidx[p.state], tf, len(ss)) for p, tf, ss in zip(rule_base.premises, tfs, sets))
    return (cols, ident, per, L, C, R, CL, RC, len(sets[0]))


def _operating_point(x_eq, u_eq, n: int, m: int, min_obs: int, sidx: list, idx: list, law: str):
    """(x_eq, u_eq, observation offset): the checked operating point and what the law subtracts
    from the observation (x_eq at the x and x_r positions)."""
    xe = np.asarray(x_eq, dtype=float).reshape(-1)
    ue = np.asarray(u_eq, dtype=float).reshape(-1)
    if xe.shape != (n,) or ue.shape != (m,) or not (np.all(np.isfinite(xe)) and np.all(np.isfinite(ue))):
        raise ValueError(f"operating point must be finite with x_eq ({n},) and u_eq ({m},), "
                         f"got {xe.shape} and {ue.shape}")
    off = np.zeros(min_obs)
    off[sidx] = xe
    if law != "regulation":
        off[idx[n:]] = xe
    return xe, ue, off


def load_policy(path: str | Path, **kwargs) -> PDCPolicy:
    """Build a policy from a saved design file (see ``DesignResult.save``)."""
    return PDCPolicy.from_design(DesignResult.load(path), **kwargs)
