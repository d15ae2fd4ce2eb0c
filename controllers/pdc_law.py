"""The PDC law on N observations at once: the one implementation behind
:meth:`controllers.pdc.PDCPolicy.__call__` (one row) and :meth:`~controllers.pdc.PDCPolicy.batch`
(N rows), so a single env and a vector env compute every action bit for bit alike.

u = sum_i mu_i G_i z, mu_i = w_i / sum_k w_k (thesis eq. 2.3; G_i z = K_i x for regulation, eq.
2.45, and K1_i x + K2_i x_r or K1_i e + K2_i x_r for tracking, eq. 3.10 / 4.52).

Row n's action is the same sequence of IEEE-754 operations on row n whatever N is: the work runs
on the transposed observations (z_j of all rows in one line), every product is elementwise and
every sum over rules, sets or the entries of z is a fixed tree of elementwise additions
(:func:`_tree`) -- no BLAS product or numpy reduction, whose order depends on the array's shape
and layout.  The steps are compiled once per N (:class:`Workspace`: the arrays, and the numpy
calls bound to them) and replayed; every operand has the full shape of its result (numpy's
cheapest case; a broadcast operand costs more than the data it saves at these sizes).

Memberships of a full 1- or 2-premise grid rule base of triangular sets (the library's grids):
all sets of all premises in one pass, mu = min(max(min((z - l)/(c - l), (r - z)/(r - c)), 0), 1),
which is ``Triangular.scalar``'s value bit for bit (for z <= c the falling ramp is >= 1, so the
inner min is the rising quotient, <= 0 at or beyond the foot; symmetrically for z > c; a missing
side is an infinite foot over a width of 1: its ramp is +inf, and the other one passes 1 beyond
the centre, hence the clip at 1, left out for rule bases without shoulders).  The falling ramp is computed as
(z - r) / (-(r - c)), the same quotient exactly (rounding is sign-symmetric), so both ramps are
one subtraction and one division.  The grid's normalization is per premise: mu_ab = (p_a / sum p)
(q_b / sum q) = w_ab / sum w (eq. 2.3 for w_ab = p_a q_b), and none where each premise's sets
are a triangular partition of unity (shoulders at the ends, each foot at the neighbour's centre:
the sums are 1, the division by them left out; the library's grids); a premise with fewer sets
than the other is padded with sets of membership 0.  Other rule bases: ``RuleBase.firing_strengths``
on the rows, normalized by their tree sum.  A rule base of one rule without premises has mu = 1.
"""
from __future__ import annotations

from functools import partial

import numpy as np

__all__ = ["grid_plan", "Workspace"]


def grid_plan(rule_base) -> dict | None:
    """The membership plan of a full 1- or 2-premise grid rule base of triangular sets (None for
    other sets), first premise slowest: ``s`` sets per premise (the shorter premise padded),
    ``P`` premises, the premises' states and transforms, and per (set, premise) the feet
    ``L``/``R`` and widths ``CL``/``RC`` (module docstring; a padding set has L = +inf, R = -inf:
    both ramps -inf, membership 0), ``valid`` the rules' positions in the padded s x s grid."""
    from tsfuzzy.models.fuzzy import TRANSFORMS, Triangular

    sets = [list(p.sets.values()) for p in rule_base.premises]
    if not all(isinstance(mf, Triangular) for ss in sets for mf in ss):
        return None
    P, s = len(sets), max(len(ss) for ss in sets)
    L, R, CL, RC = (np.empty((s, P)) for _ in range(4))
    for p, ss in enumerate(sets):
        for k in range(s):
            if k >= len(ss):
                L[k, p], R[k, p], CL[k, p], RC[k, p] = np.inf, -np.inf, 1.0, 1.0
                continue
            mf = ss[k]
            L[k, p] = -np.inf if mf.left is None else mf.left
            R[k, p] = np.inf if mf.right is None else mf.right
            CL[k, p] = 1.0 if mf.left is None else mf.center - mf.left
            RC[k, p] = 1.0 if mf.right is None else mf.right - mf.center
    valid = None
    if P == 2 and len(sets[0]) != len(sets[1]):
        valid = np.array([a * s + b for a in range(len(sets[0])) for b in range(len(sets[1]))], dtype=np.intp)
    return {"s": s, "P": P, "states": [p.state for p in rule_base.premises], "partition": all(map(_partition, sets)),
            "tf": [None if p.transform == "identity" else TRANSFORMS[p.transform] for p in rule_base.premises],
            "L": L, "R": R, "CL": CL, "RC": RC, "valid": valid,
            "clip1": any(mf.left is None or mf.right is None for ss in sets for mf in ss)}


def _partition(sets: list) -> bool:
    """True if the triangular sets form a partition of unity: shoulders at both ends, each foot
    at the neighbour's centre (then the memberships at any z sum to 1)."""
    ss = sorted(sets, key=lambda mf: mf.center)
    if ss[0].left is not None or ss[-1].right is not None:
        return False
    return all(a.right == b.center and b.left == a.center for a, b in zip(ss, ss[1:]))


def _full(v: np.ndarray, N: int) -> np.ndarray:
    """The constant ``v`` (any shape) repeated along a new last axis of length N, contiguous."""
    v = np.asarray(v, dtype=float)
    return np.ascontiguousarray(np.broadcast_to(v[..., None], v.shape + (N,)))


def _flat(a: np.ndarray) -> np.ndarray:
    """The 1-D view of a contiguous array (a ufunc on 1-D operands is the cheapest call)."""
    if not a.flags.c_contiguous:
        raise AssertionError("a workspace operand must be contiguous")
    return a.reshape(-1)


def _ufunc(ops: list, f, a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    """Append the call ``f(a, b, out)`` on the operands' 1-D views (all of one shape)."""
    if not a.shape == b.shape == out.shape:
        raise AssertionError(f"workspace operands differ in shape: {a.shape}, {b.shape}, {out.shape}")
    if f is np.minimum or f is np.maximum:      # (their third positional argument is deprecated)
        ops.append(partial(f, _flat(a), _flat(b), out=_flat(out)))
    else:
        ops.append(partial(f, _flat(a), _flat(b), _flat(out)))


def _take(ops: list, src: np.ndarray, rows, out: np.ndarray) -> None:
    """Append ``out[k] = src[rows[k]]`` (rows of 2-D arrays)."""
    rows = np.asarray(rows, dtype=np.intp)
    if out.shape != (rows.size,) + src.shape[1:]:
        raise AssertionError(f"take into {out.shape} from {src.shape} by {rows.size} rows")
    ops.append(partial(src.take, rows, 0, out, "wrap"))


def _tree(X: np.ndarray, ops: list) -> np.ndarray:
    """Append to ``ops`` the sum over the rows of ``X`` (K, M) by halving, as elementwise
    additions of contiguous blocks, and return the (M,) view that holds the sum: rows [0, h) +
    [h, 2h) into a new array, again down to one row, then each level's odd last row added.  Every
    entry of the sum is the same sequence of IEEE-754 additions whatever M is."""
    odd = []
    cur = X
    while cur.shape[0] > 1:
        K = cur.shape[0]
        h = K // 2
        if K % 2:
            odd.append(cur[K - 1])
        out = np.empty((h,) + cur.shape[1:])
        _ufunc(ops, np.add, cur[:h], cur[h: 2 * h], out)
        cur = out
    res = cur[0]
    for row in odd:
        _ufunc(ops, np.add, res, row, res)
    return res


class Workspace:
    """The law for N rows, compiled: the arrays, allocated once, and the numpy calls on them
    (``ops``, replayed by :meth:`run`).  After :meth:`run`: ``ZT`` (nz, N) the rows' z, ``W``
    (r, N) their memberships mu_i, ``total`` the normalizing sums (per premise for a grid: (P, N);
    (N,) otherwise; no rule fires at a row where one is not > 0), ``uT`` (m, N) the feedback."""

    def __init__(self, pol, N: int) -> None:
        nz, r, m = pol._nz, pol.n_rules, pol.n_inputs
        self.N = N
        plan = pol._batch_grid
        # one take from the observations (transposed) fills z, the premise values of an identity
        # grid (rows (ramp, set, premise)) and z_j repeated for each (rule, input): rows of B
        ident = plan is not None and all(tf is None for tf in plan["tf"])
        n2 = 2 * plan["s"] * plan["P"] if ident else 0
        first = [np.arange(nz)]
        if ident:
            first.append(np.tile(np.asarray(plan["states"], dtype=np.intp), plan["s"] * 2))
        first.append(np.repeat(np.arange(nz), r * m))
        self.first = np.concatenate(first).astype(np.intp)
        self.B = B = np.empty((self.first.size, N))
        self.ZT = ZT = B[:nz]
        ops: list = []
        self.rule_base = None
        if r == 1 and not pol.rule_base.premises:      # one rule: mu = 1 (no membership work)
            self.W = np.ones((1, N))
            self.total = np.ones(N)
        elif plan is not None:
            self.W = self._grid_ops(plan, ZT, B[nz: nz + n2] if ident else None, N, r, ops)
        else:                                           # any rule base: its own firing strengths
            self.rule_base, self.n_states = pol.rule_base, pol.n_states
            self.W = np.empty((r, N))
            ops.append(self._firing)
            self.total = _tree(self.W, ops)
            TOT = np.empty((r, N))
            _take(ops, self.total.reshape(1, N), np.zeros(r), TOT)
            _ufunc(ops, np.divide, self.W, TOT, self.W)
        # G_i z: P[j, (i, k), n] = z_j[n] G_i[k, j], summed over j
        P = B[nz + n2:].reshape(nz, r * m * N)
        _ufunc(ops, np.multiply, P, _full(pol._G.T, N).reshape(nz, r * m * N), P)
        GZ = _tree(P, ops).reshape(r, m * N)            # (r, m N)
        if r == 1:
            self.uT = GZ.reshape(m, N)                  # mu = 1: u = G z exactly
        else:
            WR = np.empty((r, m * N))                   # mu_i repeated for each input
            _take(ops, self.W.reshape(r, 1, N), np.repeat(np.arange(r), m), WR.reshape(r * m, 1, N))
            _ufunc(ops, np.multiply, GZ, WR, WR)
            self.uT = _tree(WR, ops).reshape(m, N)
        self.ops = tuple(ops)

    def _grid_ops(self, plan: dict, ZT: np.ndarray, Z2, N: int, r: int, ops: list) -> np.ndarray:
        """The grid's memberships (module docstring) on rows (ramp, set, premise) of N columns;
        ``Z2`` the premise values on those rows (identity premises: filled by the first take)."""
        s, P = plan["s"], plan["P"]
        S = s * P
        if Z2 is None:                                  # transformed premise values, one row each
            src = np.empty((P, N))
            for p, (k, tf) in enumerate(zip(plan["states"], plan["tf"])):
                ops.append(partial(_transform, tf, ZT[k], src[p]))
            Z2 = np.empty((2 * S, N))
            _take(ops, src, np.tile(np.arange(P), 2 * s), Z2)
        _ufunc(ops, np.subtract, Z2, _full(np.stack([plan["L"], plan["R"]]).reshape(-1), N), Z2)
        _ufunc(ops, np.divide, Z2, _full(np.stack([plan["CL"], -plan["RC"]]).reshape(-1), N), Z2)
        MU = np.empty((S, N))                           # rows (set, premise)
        _ufunc(ops, np.minimum, Z2[:S], Z2[S:], MU)
        _ufunc(ops, np.maximum, MU, np.zeros((S, N)), MU)
        if plan["clip1"]:                               # a shoulder: its one ramp passes 1 beyond the centre
            _ufunc(ops, np.minimum, MU, np.ones((S, N)), MU)
        self.MU, self._n_set_ops = MU.reshape(s, P, N), len(ops)
        if plan["partition"]:                           # the sums are 1: nothing to divide by
            self.total = None
        else:
            MU3 = MU.reshape(s, P * N)
            self.total = _tree(MU3, ops).reshape(P, N)  # each premise's sum
            TOT = np.empty((s, P * N))
            _take(ops, self.total.reshape(1, P * N), np.zeros(s), TOT)
            _ufunc(ops, np.divide, MU3, TOT, MU3)
        if P == 1:
            return MU
        ss = s * s                                      # rule (a, b): p_a q_b, first premise slowest
        AB = np.empty((2 * ss, N))
        _take(ops, MU, [a * 2 for a in range(s) for _ in range(s)] + [b * 2 + 1 for _ in range(s) for b in range(s)],
              AB)
        W = AB[:ss]
        _ufunc(ops, np.multiply, W, AB[ss:], W)
        if plan["valid"] is None:
            return W
        Wv = np.empty((r, N))
        _take(ops, W, plan["valid"], Wv)
        return Wv

    def _firing(self) -> None:
        # x of the rows as an (N, n) view whose columns are contiguous (the same loops for any N)
        np.copyto(self.W, self.rule_base.firing_strengths(self.ZT[: self.n_states].T).T)

    def run(self, Z: np.ndarray) -> None:
        """The law on the rows' z ``Z`` (N, nz) (a view of the observations is fine)."""
        Z.T.take(self.first, 0, self.B, "wrap")
        for op in self.ops:
            op()

    def set_memberships(self, Z: np.ndarray) -> np.ndarray:
        """(s, P, N) the grid's set memberships at the rows' z ``Z`` (N, nz), before the
        normalization: set k of premise p at [k, p] (0 for a padding set)."""
        Z.T.take(self.first, 0, self.B, "wrap")
        for op in self.ops[: self._n_set_ops]:
            op()
        return self.MU.copy()

    def no_rule(self) -> np.ndarray:
        """(N,) True where no rule fires (a normalizing sum is not > 0)."""
        if self.total is None:                          # a partition: no rule fires only at a NaN
            return ~(self.W.sum(axis=0) > 0.0)
        ok = self.total > 0.0
        return ~(ok if ok.ndim == 1 else ok.all(axis=0))


def _transform(tf, x: np.ndarray, out: np.ndarray) -> None:
    out[...] = tf(x)
