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

One implementation of the law (:mod:`.pdc_law`): a call is :meth:`PDCPolicy.batch` with one row,
so a single env and a vector env compute every action bit for bit alike (issue 19 item 4).  The
law is compiled once per batch size into a fixed sequence of elementwise numpy calls on
preallocated arrays; for the 9-rule manipulator's tracking law one call takes about 19 us here
and a batch of 64 rows about 29 us (``scripts/bench_rollout.py``).
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from tsfuzzy.models.fuzzy import RuleBase, grid_rules

from .lmi.result import DesignResult
from .pdc_law import Workspace, grid_plan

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

    #: :meth:`batch` raises ValueError for a non-finite control (read by ``envs.vector.run_episodes``)
    batch_checks_finite = True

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
        # a full grid rule base of triangular sets (e.g. 3 x 3 = 9 rules, first premise slowest):
        # the firing strengths are the outer product of the per-premise membership vectors
        self._spaces: dict[int, Workspace] = {}
        self._batch_grid = None
        if list(rule_base.rules) == grid_rules(rule_base.premises) and len(rule_base.premises) in (1, 2):
            self._batch_grid = grid_plan(rule_base)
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
        """mu_i at this observation's plant state: the law's own normalized memberships
        (those :meth:`batch` computes for a row)."""
        o = self._one_row(obs)
        ws = self._workspace(1)
        with np.errstate(invalid="ignore", divide="ignore"):
            ws.run(self._z(o))
        if ws.no_rule()[0]:
            raise ValueError(f"no rule fires at plant state {ws.ZT[: self.n_states, 0].tolist()}: outside the "
                             "rule base's support (or the observation is not finite)")
        return ws.W[:, 0].tolist()

    def __call__(self, obs) -> np.ndarray:
        """The law at one observation: :meth:`batch` with one row, so that a single env and a
        vector env compute every action with the same operations (bit for bit)."""
        return self._law(self._one_row(obs), True)[0]

    def batch(self, obs) -> np.ndarray:
        """The law for N observations at once: ``obs`` (N, >= n_obs) -> actions (N, m).

        The one implementation of the law (``__call__`` is this with one row; :mod:`.pdc_law`):
        row n's action is the same IEEE-754 operations on row n whatever N is, so a batch equals
        N calls bit for bit.  Saturation and feed-forward as documented on the class (the
        feed-forward is called per row); ``n_calls`` / ``n_saturated`` count rows.  A row where
        no rule fires or the control is not finite raises ValueError naming the row.
        """
        O = np.asarray(obs, dtype=float)
        if O.ndim != 2 or O.shape[1] < self._min_obs:
            raise ValueError(f"observations must be an (N, >= {self._min_obs}) array, got shape {O.shape}")
        return self._law(O, False)

    def _one_row(self, obs) -> np.ndarray:
        o = np.asarray(obs, dtype=float)
        if o.ndim != 1 or o.shape[0] < self._min_obs:
            raise ValueError(f"observation must be a vector with at least {self._min_obs} entries, "
                             f"got shape {o.shape}")
        return o.reshape(1, -1)

    def _z(self, O: np.ndarray) -> np.ndarray:
        """The rows' z (N, nz): x or (x, x_r), less the operating point (a view where it can)."""
        if self._obs_offset is not None:
            O = O[:, : self._min_obs] - self._obs_offset
        return O[:, : self._nz] if self._contiguous else O[:, self.obs_index]

    def _workspace(self, N: int) -> Workspace:
        ws = self._spaces.get(N)
        if ws is None:
            if len(self._spaces) >= 4:      # (a sweep's last, shorter batch; a single env's N = 1)
                self._spaces.clear()
            ws = self._spaces[N] = Workspace(self, N)
        return ws

    def __getstate__(self):                 # the workspaces are rebuilt where the policy goes
        state = dict(self.__dict__)
        state["_spaces"] = {}
        return state

    def _law(self, O: np.ndarray, one: bool) -> np.ndarray:
        """u (N, m) for the observations ``O`` (N, >= n_obs); ``one``: a single call's messages."""
        N = O.shape[0]
        ws = self._spaces.get(N) or self._workspace(N)
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):   # bad rows: _check below
            ws.run(self._z(O))
        u = ws.uT.T.copy()                            # (N, m), a fresh array
        if self._ff_model is not None or self.feedforward is not None:
            self._check(u, O, ws, one)                # (the feed-forward gets valid memberships)
        if self._ff_model is not None:
            mu = np.ascontiguousarray(ws.W.T)
            D = O if self._obs_offset is None else O[:, : self._min_obs] - self._obs_offset
            u += np.array([self._u_ff(mu[k], D[k]) for k in range(N)]).reshape(N, self.n_inputs)
        if self.u_eq is not None:
            u += self.u_eq
        if self.feedforward is not None:
            u += np.array([np.asarray(self.feedforward(o), dtype=float).reshape(self.n_inputs) for o in O])
        self._check(u, O, ws, one)
        self.n_calls += N
        if self.saturation is not None:
            lo, hi = self.saturation
            clipped = np.minimum(np.maximum(u, lo), hi)
            self.n_saturated += int(np.count_nonzero(np.any(clipped != u, axis=1)))
            u = clipped
        return u

    def _check(self, u: np.ndarray, O: np.ndarray, ws: Workspace, one: bool) -> None:
        """ValueError for the first row where no rule fires (its memberships and so its control
        are not finite) or whose control is not finite; a finite sum of all the controls means
        every row is fine."""
        if math.isfinite(np.add.reduce(u, axis=None)):
            return
        no_rule = ws.no_rule()
        bad = no_rule | ~np.isfinite(u).all(axis=1)
        if not bad.any():                     # (the sum overflowed)
            return
        k = int(np.flatnonzero(bad)[0])
        where = "" if one else f"row {k}: "
        if no_rule[k]:
            raise ValueError(f"{where}no rule fires at plant state {ws.ZT[: self.n_states, k].tolist()}: outside "
                             "the rule base's support (or the observation is not finite)")
        raise ValueError(f"{where}control is not finite ({u[k].tolist()}) at observation {O[k].tolist()}")

    def _u_ff(self, mu, dev) -> np.ndarray:
        """The two_dof feed-forward B_mu^+ (x_r' - A_mu x_r - a0_mu) at one (deviation) observation."""
        n = self.n_states
        return self._ff_model.matching_input(dev[self.obs_index[n:]], dev[self._rate_index], mu)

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
