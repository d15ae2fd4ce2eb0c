"""The per-step judgement of an episode: its cost, its operating domain and why it ends.

One owner for what the single env (:class:`envs.core.TSFuzzyEnv`) and the vector env
(:mod:`envs.vector`) decide at every step.  The single env judges one state in Python floats
(a numpy call costs about 1 us, a MuJoCo step 2-3 us: ``scripts/bench_env.py``), the vector env
N states as arrays; each judgement below gives both forms side by side, and they perform the
same IEEE-754 operations in the same order, so a row of the vector env is judged bit for bit as
the single env judges it (``tests/envs/test_env_concerns.py``).  Comparisons are exact, so the
domain's two forms agree by construction; the cost's agree because every sum runs over the
same terms in the same order (no BLAS product, whose rounding depends on the array's shape).

* :class:`StageCost` -- the reward's integrand over one control period (the guaranteed-cost
  integrand of the theorems, e.g. thesis eq. 3.22): ``e'Qe dt + sum_j u_j'R u_j h``, the
  right-endpoint rule for e and exact for the piecewise-constant applied input ``u_j`` held
  over ``count_j`` physics steps of length h.
* :class:`Domain` -- the operating domain: the box of seed states the model is valid in and the
  end of a cart's rail; a state outside it, or not finite, ends the episode.
* :func:`end_reason` -- why a step ends the episode, in one order for both envs.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

__all__ = ["StageCost", "Domain", "end_reason", "NOISE_OVERFLOW"]

#: The reason an episode ends when the measurement noise makes the observation non-finite.
NOISE_OVERFLOW = "instability: non-finite observation (measurement noise overflows)"


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _quadratic_rows(rows, X: np.ndarray) -> np.ndarray:
    """x' A x per row of the batch X for a weight given by its rows (sums in a fixed order, elementwise:
    every batch row rounds as the one-row batch does)."""
    out = np.zeros(len(X))
    for i, row in enumerate(rows):
        s = 0.0
        for j, a in enumerate(row):
            s = s + a * X[:, j]
        out += X[:, i] * s
    return out


class StageCost:
    """``e'Qe dt + sum_j u_j'R u_j h count_j`` (module docstring) for weights ``Q`` (n_x, n_x),
    ``R`` (n_u, n_u), control period ``control_dt`` and physics step ``physics_dt``.

    Sums run in index order: a diagonal Q gives ``sum_i (q_i e_i) e_i``, a full one
    ``sum_i e_i (sum_j Q_ij e_j)``; a scalar R (``r I``) gives ``((r h) count) sum_k u_k u_k``, a
    full one ``(h count) sum_k u_k (sum_l R_kl u_l)``.  :meth:`one` evaluates it on Python floats,
    :meth:`rows` on N rows at once; both give the same bits.
    """

    def __init__(self, Q: np.ndarray, R: np.ndarray, control_dt: float, physics_dt: float) -> None:
        self.Q, self.R = _readonly(Q), _readonly(R)
        qd, rd = np.diag(self.Q), np.diag(self.R)
        self._q_diag = qd.tolist() if np.array_equal(self.Q, np.diag(qd)) else None
        self._q_rows = self.Q.tolist()
        self._r_scalar = float(rd[0]) if np.array_equal(self.R, rd[0] * np.eye(len(rd))) else None
        self._r_rows = self.R.tolist()
        self.control_dt, self.physics_dt = float(control_dt), float(physics_dt)
        self._q_cache = None
        self._q_plus = self._q_diag is not None and not any(math.copysign(1.0, q) < 0 for q in self._q_diag)

    def __eq__(self, other) -> bool:
        return (isinstance(other, StageCost) and np.array_equal(self.Q, other.Q) and np.array_equal(self.R, other.R)
                and self.control_dt == other.control_dt and self.physics_dt == other.physics_dt)

    __hash__ = None  # mutable-looking; compared by value

    # ---- one state (Python floats)
    def one(self, e: Sequence[float], runs) -> float:
        """The cost of one step: ``e`` the tracking error as floats (``e.tolist()``), ``runs`` the
        applied input as ``[(u (n_u,) array, count), ...]`` (the delay line's runs)."""
        qd = self._q_diag
        c = 0.0
        if qd is not None:
            for q, v in zip(qd, e):
                c += q * v * v
        else:
            for row, v in zip(self._q_rows, e):
                s = 0.0
                for a, w in zip(row, e):
                    s += a * w
                c += v * s
        cost = c * self.control_dt
        h, rs = self.physics_dt, self._r_scalar
        for u, cnt in runs:
            ul = u.tolist()
            if rs is not None:
                uu = 0.0
                for a in ul:
                    uu += a * a
                cost += rs * h * cnt * uu
            else:
                uu = 0.0
                for row, a in zip(self._r_rows, ul):
                    s = 0.0
                    for b, w in zip(row, ul):
                        s += b * w
                    uu += a * s
                cost += h * cnt * uu
        return cost

    # ---- N states (arrays): the same operations on columns
    def rows(self, E: np.ndarray, U: np.ndarray, count: int) -> np.ndarray:
        """The costs of N steps: ``E`` (N, n_x) the errors, ``U`` (N, n_u) the applied inputs, each
        held ``count`` physics steps; :meth:`one` of each row, bit for bit (each sum starts at
        0.0 and adds the columns in index order, in place).  Floating-point warnings (an
        overflowing cost) are the caller's: the vector env silences them for its whole step."""
        qd = self._q_diag
        if qd is not None:
            T = np.multiply(E, self._q_full(len(E)))     # (q_i e_i) e_i, column by column
            T *= E
            # one's 0.0 + t is t unless t is -0.0, which (q e) e is not for q without a sign bit
            two = self._q_plus and T.shape[1] > 1
            c = T[:, 0] + T[:, 1] if two else T[:, 0] + 0.0
            for i in range(2 if two else 1, T.shape[1]):
                c += T[:, i]
        else:
            c = _quadratic_rows(self._q_rows, E)
        c *= self.control_dt
        h, rs = self.physics_dt, self._r_scalar
        if rs is not None:
            P = U * U                                     # (u u >= +0: no 0.0 + first term needed)
            uu = P[:, 0] + P[:, 1] if P.shape[1] > 1 else P[:, 0] + 0.0
            for k in range(2, P.shape[1]):
                uu += P[:, k]
            uu *= rs * h * count
        else:
            uu = _quadratic_rows(self._r_rows, U)
            uu *= h * count
        c += uu
        return c

    def bound_coefficients(self, count: int) -> tuple[float, float] | None:
        """(a, b) such that, when every input is held ``count`` physics steps, every row's cost in
        :meth:`rows`, and every term, partial sum and product on the way, is at most
        a e'e + b u'u over all rows' errors e and inputs u (diagonal Q >= 0, R = r I with r >= 0;
        |q e| <= q for |e| < 1 and <= q e^2 beyond); None where there is no such bound."""
        if not self._q_plus or self._r_scalar is None or not self._r_scalar >= 0 or not self._q_diag:
            return None
        rhc = self._r_scalar * self.physics_dt * count           # (the factor rows() multiplies by)
        if not math.isfinite(rhc):
            return None
        return (max(max(self._q_diag), 1.0) + 1.0) * max(self.control_dt, 1.0), rhc + 1.0

    def _q_full(self, N: int) -> np.ndarray:
        """The diagonal of Q as an (N, n_x) array (an operand of the rows' shape: numpy's cheapest
        product), kept for the last N."""
        q = self._q_cache
        if q is None or len(q) != N:
            q = np.ascontiguousarray(np.broadcast_to(np.asarray(self._q_diag), (N, len(self._q_diag))))
            if N <= 4096:                # (not the records' runs of steps: a one-off)
                self._q_cache = q
        return q


class Domain:
    """The operating domain: seed states inside ``box`` ((n_x, 2) rows [low, high]), the cart of
    a plant with a rail within ``+-rail[1]`` m (``rail = (full-state index, half-length)`` or
    None), and every state finite.

    :meth:`inside` judges one state given as floats, :meth:`inside_rows` N states; :meth:`reason`
    says why a state is outside (the text both envs record as the termination).
    """

    def __init__(self, box: np.ndarray, n_x: int, n_extra: int, rail: tuple[int, float] | None) -> None:
        self.n_x, self.rail = int(n_x), rail
        self.box = _readonly(box)                  # the seed states' [low, high] rows
        full = np.vstack([box, np.tile([-np.inf, np.inf], (n_extra, 1))]) if rail else np.asarray(box, dtype=float)
        if rail:                                   # the rail bounds the cart position (an extra state)
            full[rail[0]] = (-rail[1], rail[1])
        self.low, self.high = _readonly(full[:, 0]), _readonly(full[:, 1])   # the checked bounds
        self._lo_l, self._hi_l = self.low.tolist(), self.high.tolist()
        self._unbounded = bool(np.all(self.low == -np.inf) and np.all(self.high == np.inf))

    @classmethod
    def of_plant(cls, plant, domain=None, rail=None) -> "Domain":
        """The domain of an env on ``plant`` (its ``n_x``, ``n_extra``, ``domain``, ``name`` and,
        for a cart, ``rail_state`` / ``rail_half_length``).  ``domain``: None the plant's box,
        False none, else an (n_x, 2) array of [low, high] rows.  ``rail``: None the plant's,
        False none, a half-length > 0 in m (plants without a cart refuse a number)."""
        n_x = plant.n_x
        if domain is None:
            box = plant.domain
        elif domain is False:
            box = np.tile([-np.inf, np.inf], (n_x, 1))
        else:
            box = np.asarray(domain, dtype=float)
        if box.shape != (n_x, 2) or np.any(box[:, 0] > box[:, 1]) or np.any(np.isnan(box)):
            raise ValueError(f"domain must be an ({n_x}, 2) array of [low, high] rows, got {domain!r}")
        index = getattr(plant, "rail_state", None)
        if rail is None:
            rail = getattr(plant, "rail_half_length", None)
        if rail is None or rail is False:
            return cls(box, n_x, plant.n_extra, None)
        if index is None:
            raise ValueError(f"plant {plant.name!r} has no cart on a rail: rail={rail!r} needs one")
        if isinstance(rail, bool) or not (isinstance(rail, (int, float)) and 0 < float(rail) < math.inf):
            raise ValueError(f"rail must be a half-length > 0 in m, or False (no rail), got {rail!r}")
        return cls(box, n_x, plant.n_extra, (int(index), float(rail)))

    def __eq__(self, other) -> bool:
        return (isinstance(other, Domain) and self.rail == other.rail and np.array_equal(self.low, other.low)
                and np.array_equal(self.high, other.high))

    __hash__ = None

    def inside(self, xl: Sequence[float]) -> bool:
        """True if the state ``xl`` (floats: the full state's ``tolist()``) is inside and finite."""
        for lo, v, hi in zip(self._lo_l, xl, self._hi_l):   # the seed states (and the rail's)
            if not (lo <= v <= hi):
                return False
        for v in xl:   # finite (an infinite domain admits +-inf): v - v is NaN for +-inf and NaN
            if v - v != 0.0:
                return False
        return True

    def inside_rows(self, X: np.ndarray) -> np.ndarray:
        """:meth:`inside` of every row of ``X`` (N, n_state): a boolean (N,) array."""
        k = self.low.size
        with np.errstate(invalid="ignore"):
            Xs = X[:, :k]
            ok = np.all((Xs >= self.low) & (Xs <= self.high), axis=1)
            ok &= np.all(np.isfinite(X), axis=1)
        return ok

    def all_inside(self, X: np.ndarray) -> bool:
        """True only if every row of ``X`` (N, n_state) is inside and finite (then
        ``inside_rows(X)`` is all True); False if some row may not be (``inside_rows`` says
        which).  A whole-array test of a few numpy calls: the columns' extremes against the
        bounds and one sum (a finite sum has only finite terms; an overflowing one just sends
        the rows to ``inside_rows``)."""
        if not math.isfinite(np.add.reduce(X, axis=None)):
            return False
        if self._unbounded:
            return True
        k = self.low.size
        Xs = X[:, :k]
        low, high = Xs.min(axis=0).tolist(), Xs.max(axis=0).tolist()
        return (all(lo <= v for lo, v in zip(self._lo_l, low))
                and all(v <= hi for v, hi in zip(high, self._hi_l)))

    def reason(self, x: np.ndarray) -> str:
        """Why the state ``x`` is outside ("" if it is inside): "instability: non-finite state ...",
        "domain: x<i>=... outside [...]" or "rail: cart at x = ... m beyond ..."."""
        if self.inside(x.tolist()):
            return ""
        if not np.all(np.isfinite(x)):
            return f"instability: non-finite state {x!r}"
        lo, hi = self.low, self.high
        for i in range(self.n_x):
            if not (lo[i] <= x[i] <= hi[i]):
                return f"domain: x{i + 1}={x[i]:.6g} outside [{lo[i]:.6g}, {hi[i]:.6g}]"
        if self.rail and not abs(x[self.rail[0]]) <= self.rail[1]:
            return f"rail: cart at x = {x[self.rail[0]]:.4g} m beyond the end of the rail at +-{self.rail[1]:g} m"
        return "domain"


def end_reason(problem: str | None, outside: str, cost: float, x: np.ndarray) -> str:
    """Why this step ends the episode ("" if it does not), in this order: the physics reported
    ``problem`` ("instability: <problem>"); the state is outside the domain or not finite
    (``outside``, :meth:`Domain.reason`); the cost overflows.  (A non-finite noisy observation,
    checked once the observation is drawn, is :data:`NOISE_OVERFLOW`.)"""
    if problem is not None:
        return f"instability: {problem}"
    if outside:
        return outside
    if not math.isfinite(cost):
        return f"instability: the cost overflows (|x|_inf = {np.abs(x).max():.6g})"
    return ""
