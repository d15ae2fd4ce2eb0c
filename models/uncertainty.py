"""Uncertainty descriptions of T-S models, in the two forms the thesis uses.

* ``NormBounded``: [dA_i(t) dB_i(t)] = sum_l M_il Delta_il(t) [N1_il N2_il] with
  Delta_il(t)^T Delta_il(t) <= I (thesis eq. 4.3; eq. 2.4/3.3 is the one-term case with a
  full F_i(t)).  A diagonal F as in eq. (2.36) is the special case of one scalar term per
  nonzero entry, which is what ``NormBounded.from_interval_bounds`` builds (eq. 2.35-2.40 with
  m = n = sqrt(delta)).
* ``ChannelNormBounded``: the same form for one whole channel of eq. (1.1)/(2.2)-(2.4) over the
  variables v = [x, u, w]: [dC_i dDu_i dDw_i] = sum_l My_il F_il Ny_il (the output half, eq. 2.34's
  theta_y) or [dA_i dBu_i dBw_i] with the disturbance column dB_w that ``NormBounded`` has no slot for.
* ``Parametric``: A_i(theta) = A_i0 + sum_l theta_l A_il, B_i(theta) likewise (eq. 4.7), with a
  parameter box theta_l in [lo_l, hi_l] (eq. 4.17) and a rate box dtheta_l/dt in [v_l, V_l]
  (eq. 4.18).  The nominal A_i0, B_i0 are the model's own A_i, B_i.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from .jsonfile import array_field

__all__ = ["NormBounded", "ChannelNormBounded", "Parametric", "interval_hull"]


def _arr(name: str, value, ndim: int) -> np.ndarray:
    a = np.array(value, dtype=float)
    if a.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimensions, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite entries")
    return a


@dataclass(frozen=True)
class NormBounded:
    """Norm-bounded uncertainty, per term l: M[l] (r, n, p_l), N1[l] (r, p_l, n), N2[l] (r, p_l, m).

    Every rule has the same terms (a rule without a given uncertainty has zero matrices there),
    so that theorems sharing epsilon_l across rules (Thm 4.1, 4.4) and theorems with one
    epsilon per rule and term (Thm 2.1, 3.4, 4.6) both apply.
    """

    M: tuple[np.ndarray, ...]
    N1: tuple[np.ndarray, ...]
    N2: tuple[np.ndarray, ...]

    def __post_init__(self):
        if not (len(self.M) == len(self.N1) == len(self.N2)) or len(self.M) == 0:
            raise ValueError("norm-bounded uncertainty needs the same positive number of M, N1, N2 terms")
        M = tuple(_arr(f"uncertainty term {l + 1}: M", m, 3) for l, m in enumerate(self.M))
        N1 = tuple(_arr(f"uncertainty term {l + 1}: N1", m, 3) for l, m in enumerate(self.N1))
        N2 = tuple(_arr(f"uncertainty term {l + 1}: N2", m, 3) for l, m in enumerate(self.N2))
        r, n = M[0].shape[:2]
        m_in = N2[0].shape[2]
        for l, (Ml, N1l, N2l) in enumerate(zip(M, N1, N2), start=1):
            p = Ml.shape[2]
            for name, a, want in (("M", Ml, (r, n, p)), ("N1", N1l, (r, p, n)), ("N2", N2l, (r, p, m_in))):
                if a.shape != want:
                    raise ValueError(f"uncertainty term {l}: {name} has shape {a.shape}, expected {want} "
                                     f"(rules, rows, cols)")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "N1", N1)
        object.__setattr__(self, "N2", N2)

    @property
    def n_terms(self) -> int:
        return len(self.M)

    @property
    def n_rules(self) -> int:
        return self.M[0].shape[0]

    @classmethod
    def from_interval_bounds(cls, dA, dB) -> "NormBounded":
        """Eq. (2.35)-(2.40): |dA_i[j,k]| <= dA[i,j,k], |dB_i[j,k]| <= dB[i,j,k].

        One scalar term per entry that is nonzero in some rule, with
        m_ijk = n_ijk = sqrt(delta_ijk), so that m f n spans exactly [-delta, delta].
        """
        dA = _arr("dA", dA, 3)
        dB = _arr("dB", dB, 3)
        if (dA < 0).any() or (dB < 0).any():
            raise ValueError("interval bounds must be non-negative")
        r, n, _ = dA.shape
        m = dB.shape[2]
        if dA.shape != (r, n, n) or dB.shape[:2] != (r, n):
            raise ValueError(f"dA must be (r, n, n) and dB (r, n, m), got {dA.shape} and {dB.shape}")
        theta = np.concatenate([dA, dB], axis=2)  # (r, n, n + m): the [A B] layout of eq. 2.34
        Ms, N1s, N2s = [], [], []
        for j, k in zip(*np.nonzero(theta.max(axis=0))):
            s = np.sqrt(theta[:, j, k])
            M = np.zeros((r, n, 1))
            M[:, j, 0] = s
            N = np.zeros((r, 1, n + m))
            N[:, 0, k] = s
            Ms.append(M)
            N1s.append(N[:, :, :n])
            N2s.append(N[:, :, n:])
        if not Ms:
            raise ValueError("all interval bounds are zero: there is no uncertainty to describe")
        return cls(tuple(Ms), tuple(N1s), tuple(N2s))

    @classmethod
    def scaled_input(cls, B, theta_lo: float, theta_hi: float) -> tuple[np.ndarray, "NormBounded"]:
        """B_i(theta) = theta B_i for one scalar theta in [theta_lo, theta_hi] (e.g. theta = 1/s for a
        common mass scale s): returns the centre B_c = theta_c B_i and the one-term description
        dB_i = M_i F N2 with M_i = sqrt(theta_r) B_i, N1 = 0, N2 = sqrt(theta_r) I_m,
        theta_c, theta_r the interval's centre and half-width.  F = f I_m with |f| <= 1 spans the
        interval exactly; the theorems allow any ||F|| <= 1 (exact for one input, conservative
        for several)."""
        B = _arr("B", B, 3)
        lo, hi = float(theta_lo), float(theta_hi)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
            raise ValueError(f"scaled_input needs finite theta_lo <= theta_hi, got ({theta_lo!r}, {theta_hi!r})")
        tc, tr = 0.5 * (lo + hi), 0.5 * (hi - lo)
        if tr == 0:
            raise ValueError(f"scaled_input: the interval [{lo!r}, {hi!r}] is a point, there is no uncertainty")
        r, n, m = B.shape
        M = np.sqrt(tr) * B
        N1 = np.zeros((r, m, n))
        N2 = np.repeat(np.sqrt(tr) * np.eye(m)[None], r, axis=0)
        return tc * B, cls((M,), (N1,), (N2,))

    def delta_matrices(self, deltas) -> tuple[np.ndarray, np.ndarray]:
        """dA_i, dB_i for given Delta_l (each (p_l, p_l) or a scalar when p_l = 1).

        Returns arrays (r, n, n) and (r, n, m).
        """
        dA = np.zeros((self.n_rules, self.M[0].shape[1], self.N1[0].shape[2]))
        dB = np.zeros((self.n_rules, self.M[0].shape[1], self.N2[0].shape[2]))
        for Ml, N1l, N2l, D in zip(self.M, self.N1, self.N2, deltas):
            D = np.atleast_2d(np.asarray(D, dtype=float))
            dA += Ml @ D @ N1l
            dB += Ml @ D @ N2l
        return dA, dB

    def to_dict(self) -> dict:
        return {"M": [m.tolist() for m in self.M], "N1": [m.tolist() for m in self.N1],
                "N2": [m.tolist() for m in self.N2]}

    @classmethod
    def from_dict(cls, d) -> "NormBounded":
        return cls(tuple(map(np.array, d["M"])), tuple(map(np.array, d["N1"])),
                   tuple(map(np.array, d["N2"])))


def interval_hull(A_samples, B_samples) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Entry-wise hull of sampled models: A_samples (k, r, n, n), B_samples (k, r, n, m) ->
    (A_c, B_c, dA, dB) with centres A_c, B_c and half-widths dA, dB >= 0, so that every sample
    satisfies |A - A_c| <= dA entry-wise (eq. 2.33-2.34); ``NormBounded.from_interval_bounds(dA, dB)``
    turns the bounds into eq. (2.35)-(2.40).  Bounds over the samples only: the caller states why
    the samples contain the extremes (e.g. entries monotone in each parameter, samples at the
    vertices of the box)."""
    A = _arr("A_samples", A_samples, 4)
    B = _arr("B_samples", B_samples, 4)
    if A.shape[0] == 0 or A.shape[0] != B.shape[0] or A.shape[1:3] != B.shape[1:3]:
        raise ValueError(f"interval_hull needs k >= 1 samples of (r, n, n) and (r, n, m), got {A.shape} and {B.shape}")
    a_lo, a_hi, b_lo, b_hi = A.min(0), A.max(0), B.min(0), B.max(0)
    return 0.5 * (a_lo + a_hi), 0.5 * (b_lo + b_hi), 0.5 * (a_hi - a_lo), 0.5 * (b_hi - b_lo)


@dataclass(frozen=True)
class Parametric:
    """Parametric uncertainty (eq. 4.7): A[l] (r, n, n), B[l] (r, n, m) for l = 1..L.

    ``theta_box`` (L, 2) is the parameter box of eq. (4.17); ``rate_box`` (L, 2) the box of
    eq. (4.18) for d(theta)/dt.
    """

    A: np.ndarray
    B: np.ndarray
    theta_box: np.ndarray
    rate_box: np.ndarray

    def __post_init__(self):
        A = _arr("parametric A_l", self.A, 4)
        B = _arr("parametric B_l", self.B, 4)
        box = _arr("theta_box", self.theta_box, 2)
        rate = _arr("rate_box", self.rate_box, 2)
        L, r, n, _ = A.shape
        if A.shape != (L, r, n, n) or B.shape[:3] != (L, r, n):
            raise ValueError(f"parametric A_l must be (L, r, n, n) and B_l (L, r, n, m), "
                             f"got {A.shape} and {B.shape}")
        for name, b in (("theta_box", box), ("rate_box", rate)):
            if b.shape != (L, 2):
                raise ValueError(f"{name} must have shape ({L}, 2), got {b.shape}")
            bad = np.flatnonzero(b[:, 0] > b[:, 1])
            if bad.size:
                raise ValueError(f"{name}: parameter {bad[0] + 1} has lower bound {b[bad[0], 0]} "
                                 f"above upper bound {b[bad[0], 1]}")
        for k, v in (("A", A), ("B", B), ("theta_box", box), ("rate_box", rate)):
            object.__setattr__(self, k, v)

    @property
    def n_params(self) -> int:
        return self.A.shape[0]

    def at(self, A0: np.ndarray, B0: np.ndarray, theta) -> tuple[np.ndarray, np.ndarray]:
        """A_i(theta), B_i(theta) for all rules."""
        th = np.asarray(theta, dtype=float).reshape(-1)
        if th.size != self.n_params:
            raise ValueError(f"theta must have {self.n_params} entries, got {th.size}")
        return A0 + np.tensordot(th, self.A, axes=1), B0 + np.tensordot(th, self.B, axes=1)

    def to_dict(self) -> dict:
        return {"A": self.A.tolist(), "B": self.B.tolist(), "theta_box": self.theta_box.tolist(),
                "rate_box": self.rate_box.tolist()}

    @classmethod
    def from_dict(cls, d) -> "Parametric":
        return cls(np.array(d["A"]), np.array(d["B"]), np.array(d["theta_box"]), np.array(d["rate_box"]))


@dataclass(frozen=True)
class ChannelNormBounded:
    """Norm-bounded uncertainty of one channel over v = [x, u, w] (thesis eq. 2.4, 2.34-2.40): per term l,
    M[l] (r, k, p_l) and N[l] (r, p_l, n + m + nw), so that dTheta_i = sum_l M_il F_il N_il, ||F_il|| <= 1, with
    dTheta_i = [dC_i dDu_i dDw_i] (k = q outputs, the M_y, N_y of eq. 2.4) or [dA_i dBu_i dBw_i] (k = n).
    ``split`` = (n, m, nw) names the column blocks."""

    M: tuple
    N: tuple
    split: tuple

    def __post_init__(self):
        if len(self.M) != len(self.N) or not self.M:
            raise ValueError("channel uncertainty needs the same positive number of M and N terms")
        M = tuple(_arr(f"term {l + 1}: M", a, 3) for l, a in enumerate(self.M))
        N = tuple(_arr(f"term {l + 1}: N", a, 3) for l, a in enumerate(self.N))
        split = tuple(self.split)
        if len(split) != 3 or any(int(v) != v or v < 0 for v in split) or int(split[0]) < 1:
            raise ValueError(f"channel uncertainty split must be (n, m, nw) with n >= 1 and m, nw >= 0, got {split!r}")
        n, m, nw = (int(v) for v in split)
        r, k = M[0].shape[:2]
        for l, (Ml, Nl) in enumerate(zip(M, N), start=1):
            if Ml.shape[:2] != (r, k) or Nl.shape != (r, Ml.shape[2], n + m + nw):
                raise ValueError(f"term {l}: M {Ml.shape} and N {Nl.shape} do not fit (r={r}, rows={k}, "
                                 f"columns n + m + nw = {n + m + nw})")
        object.__setattr__(self, "M", M)
        object.__setattr__(self, "N", N)
        object.__setattr__(self, "split", (n, m, nw))

    @property
    def n_terms(self) -> int:
        return len(self.M)

    @property
    def n_rules(self) -> int:
        return self.M[0].shape[0]

    @property
    def n_rows(self) -> int:
        """Rows of the channel: q outputs (the M_y, N_y of eq. 2.4) or n states."""
        return self.M[0].shape[1]

    def blocks(self, l: int, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(M_il, N1_il, N2_il, N3_il) of term l in rule i: N split over [x, u, w] (eq. 2.4's
        N_y1i, N_y2i, N_y3i)."""
        n, m, _ = self.split
        M, N = self.M[l][i], self.N[l][i]
        return M, N[:, :n], N[:, n:n + m], N[:, n + m:]

    def rule_independent(self) -> tuple[bool, ...]:
        """Per term: True when M_il and N_il are the same in every rule (exact equality)."""
        return tuple(all(np.array_equal(a[l][i], a[l][0]) for a in (self.M, self.N) for i in range(self.n_rules))
                     for l in range(self.n_terms))

    def to_dict(self) -> dict:
        return {"M": [a.tolist() for a in self.M], "N": [a.tolist() for a in self.N], "split": list(self.split)}

    @classmethod
    def from_dict(cls, d) -> "ChannelNormBounded":

        if not isinstance(d, Mapping) or not isinstance(d.get("M"), list) or not isinstance(d.get("N"), list):
            raise ValueError("channel uncertainty needs lists of M and N terms")
        split = d.get("split")
        if not isinstance(split, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in split):
            raise ValueError(f"channel uncertainty needs its column split [n, m, nw] as a list of integers, "
                             f"got {split!r}")
        return cls(tuple(array_field(f"output uncertainty M[{l}]", a) for l, a in enumerate(d["M"])),
                   tuple(array_field(f"output uncertainty N[{l}]", a) for l, a in enumerate(d["N"])),
                   tuple(split))

    @classmethod
    def from_interval_bounds(cls, dTheta, split) -> "ChannelNormBounded":
        """Eq. (2.35)-(2.40) for a channel: |dTheta_i[j, k]| <= dTheta[i, j, k] ((r, rows, n + m + nw)), one
        scalar term per entry nonzero in some rule, m_ijk = n_ijk = sqrt(delta_ijk)."""
        T = _arr("dTheta", dTheta, 3)
        if (T < 0).any():
            raise ValueError("interval bounds must be non-negative")
        r, k, c = T.shape
        if sum(int(v) for v in split) != c:
            raise ValueError(f"split {tuple(split)} does not add up to the {c} columns of dTheta")
        Ms, Ns = [], []
        for j, col in zip(*np.nonzero(T.max(axis=0))):
            s = np.sqrt(T[:, j, col])
            M = np.zeros((r, k, 1))
            M[:, j, 0] = s
            N = np.zeros((r, 1, c))
            N[:, 0, col] = s
            Ms.append(M)
            Ns.append(N)
        if not Ms:
            raise ValueError("all interval bounds are zero: there is no uncertainty to describe")
        return cls(tuple(Ms), tuple(Ns), tuple(split))

    def delta_matrices(self, deltas):
        """(dX, dU, dW) blocks (r, rows, n), (r, rows, m), (r, rows, nw) for given F_l (matrices, or scalars when
        p_l = 1)."""
        r, k = self.M[0].shape[:2]
        T = np.zeros((r, k, sum(self.split)))
        for Ml, Nl, D in zip(self.M, self.N, deltas):
            T += Ml @ np.atleast_2d(np.asarray(D, dtype=float)) @ Nl
        n, m, _ = self.split
        return T[:, :, :n], T[:, :, n:n + m], T[:, :, n + m:]
