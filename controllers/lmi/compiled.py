"""Coefficient data of the LMIs: each LMI compiled once into F(x) = F0 + sum_k x_k F_k over the
scalar variables it touches (``conic.Block``); parameter terms re-evaluated per solve.  Functions of
the data (``offsets``: each variable's first index in the flat vector); ``LMIProblem`` keeps the
compiled list and calls them (``_compile``, ``_blocks``, ``_objective_vector``)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .affine import Affine
from .assemble import _SparseAffine
from .conic import Block


@dataclass
class _LMI:
    family: str
    label: str
    expr: Affine
    sign: float        # +1 for "F <= 0" constraints, -1 for "F >= 0"
    strict: bool
    delta: float
    size: int
    lazy: bool = False
    report: bool = True
    group: str | None = None     # LMIs a completion can stand in for
    shadow: bool = False         # only in the completion's reduced problem


@dataclass
class _Compiled:
    idx: np.ndarray
    F: np.ndarray
    F0: np.ndarray
    pterms: list       # [(Parameter, F_p (K, s, s), F0_p (s, s))]


def layout(variables) -> tuple[dict, int]:
    """Offsets of the variables (in the order defined) in the flat vector x, and its length."""
    off = 0
    offsets = {}
    for v in variables:
        offsets[v] = off
        off += v.nfree
    return offsets, off


def compile_lmi(expr: Affine, sign: float, offsets: dict, where: str, theorem: str) -> _Compiled:
    """Coefficient data of one LMI ``sign * expr`` (``where`` and ``theorem`` name it in errors)."""
    s = expr.shape[0] if expr.shape else 1
    if isinstance(expr, _SparseAffine):
        return _compile_sparse(expr, sign, offsets, where, theorem)
    varkeys = []
    for (p, v) in expr.terms:
        if v is not None and v not in varkeys:
            if v not in offsets:
                raise ValueError(f"{theorem}: {where} uses variable {v.name()!r} of another problem")
            varkeys.append(v)
    varkeys.sort(key=lambda v: offsets[v])
    pos, idx, k = {}, [], 0
    for v in varkeys:
        pos[v] = k
        idx.append(np.arange(offsets[v], offsets[v] + v.nfree))
        k += v.nfree
    idx = np.concatenate(idx) if idx else np.zeros(0, dtype=int)
    F = np.zeros((k, s, s))
    F0 = np.zeros((s, s))
    pt: dict = {}
    for (p, v), C in expr.terms.items():
        C = sign * np.asarray(C, dtype=float).reshape(C.shape[0], s, s)
        if p is None:
            if v is None:
                F0 += C[0]
            else:
                F[pos[v]:pos[v] + v.nfree] += C
        else:
            Fp, F0p = pt.setdefault(p, [np.zeros((k, s, s)), np.zeros((s, s))])
            if v is None:
                F0p += C[0]
            else:
                Fp[pos[v]:pos[v] + v.nfree] += C
    arrays = [F, F0[None]] + [a for Fp, F0p in pt.values() for a in (Fp, F0p[None])]
    for A in arrays:
        asym = np.abs(A - np.swapaxes(A, 1, 2)).max() if A.size else 0.0
        if asym > 1e-9 * max(1.0, np.abs(A).max()):
            raise ValueError(f"{theorem}: {where} is not symmetric (asymmetry {asym:.3g})")

    def sym(A):
        return 0.5 * (A + np.swapaxes(A, -1, -2))

    return _Compiled(idx, sym(F), sym(F0), [(p, sym(Fp), sym(F0p)) for p, (Fp, F0p) in pt.items()])


def _compile_sparse(expr, sign, offsets, where, theorem) -> _Compiled:
    import scipy.sparse as sp

    s = expr.shape[0]
    varkeys = sorted({v for (_, v) in expr.terms if v is not None}, key=lambda v: offsets[v])
    if any(p is not None for (p, _) in expr.terms):
        raise ValueError(f"{theorem}: {where}: parameters are not supported in large LMIs")
    for v in varkeys:
        if v not in offsets:
            raise ValueError(f"{theorem}: {where} uses variable {v.name()!r} of another problem")
    mats = [sign * expr.terms[(None, v)] for v in varkeys]
    idx = np.concatenate([np.arange(offsets[v], offsets[v] + v.nfree) for v in varkeys]) \
        if varkeys else np.zeros(0, dtype=int)
    F = sp.vstack(mats).tocsr() if mats else sp.csr_matrix((0, s * s))
    F0 = sign * np.asarray(expr.terms[(None, None)].toarray()).reshape(s, s) if (None, None) in expr.terms \
        else np.zeros((s, s))
    return _Compiled(idx, F, 0.5 * (F0 + F0.T), [])


def blocks_of(lmis, compiled) -> list[Block]:
    """The ``Block`` of every LMI at the parameters' current values."""
    out = []
    for L, C in zip(lmis, compiled):
        F, F0 = C.F, C.F0
        if C.pterms:
            F, F0 = F.copy(), F0.copy()
            for p, Fp, F0p in C.pterms:
                F += p._get() * Fp
                F0 += p._get() * F0p
        out.append(Block(C.idx, F, F0, L.delta))      # F may be sparse (large LMIs)
    return out


def objective_vector(objective, offsets: dict, nvar: int, theorem: str):
    """(c, c0) of a linear objective c'x + c0 (zeros without one)."""
    c = np.zeros(nvar)
    c0 = 0.0
    if objective is None:
        return c, c0
    for (p, v), C in objective.terms.items():
        w = 1.0 if p is None else p._get()
        if v is None:
            c0 += w * float(C[0])
        else:
            if v not in offsets:
                raise ValueError(f"{theorem}: the objective uses variable {v.name()!r} of another problem")
            o = offsets[v]
            c[o:o + v.nfree] += w * np.asarray(C, dtype=float).reshape(-1)
    return c, c0
