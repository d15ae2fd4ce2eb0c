"""Coefficient data of the LMIs: each LMI compiled once into F(x) = F0 + sum_k x_k F_k over the
scalar variables it touches (``conic.Block``); parameter terms re-evaluated per solve."""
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


class _CompileMixin:
    """``LMIProblem``'s compilation (uses its ``_vars``, ``_lmis``, ``_objective``, ``_offsets``,
    ``_compiled``, ``_nvar``)."""

    def _compile(self):
        """Coefficient data of every LMI (incremental: LMIs added since the last call)."""
        if len(self._offsets) != len(self._vars):
            off = 0
            self._offsets = {}
            for v in self._vars.values():
                self._offsets[v] = off
                off += v.nfree
            self._nvar = off
            self._compiled = []
        for L in self._lmis[len(self._compiled):]:
            self._compiled.append(self._compile_one(L.expr, L.sign, f"{L.family} [{L.label}]"))

    def _compile_one(self, expr: Affine, sign: float, where: str) -> _Compiled:
        s = expr.shape[0] if expr.shape else 1
        if isinstance(expr, _SparseAffine):
            return self._compile_sparse(expr, sign, where)
        varkeys = []
        for (p, v) in expr.terms:
            if v is not None and v not in varkeys:
                if v not in self._offsets:
                    raise ValueError(f"{self.theorem}: {where} uses variable {v.name()!r} of another problem")
                varkeys.append(v)
        varkeys.sort(key=lambda v: self._offsets[v])
        pos, idx, k = {}, [], 0
        for v in varkeys:
            pos[v] = k
            idx.append(np.arange(self._offsets[v], self._offsets[v] + v.nfree))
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
                raise ValueError(f"{self.theorem}: {where} is not symmetric (asymmetry {asym:.3g})")
        def sym(A):
            return 0.5 * (A + np.swapaxes(A, -1, -2))

        return _Compiled(idx, sym(F), sym(F0), [(p, sym(Fp), sym(F0p)) for p, (Fp, F0p) in pt.items()])

    def _compile_sparse(self, expr, sign, where) -> _Compiled:
        import scipy.sparse as sp

        s = expr.shape[0]
        varkeys = sorted({v for (_, v) in expr.terms if v is not None}, key=lambda v: self._offsets[v])
        if any(p is not None for (p, _) in expr.terms):
            raise ValueError(f"{self.theorem}: {where}: parameters are not supported in large LMIs")
        for v in varkeys:
            if v not in self._offsets:
                raise ValueError(f"{self.theorem}: {where} uses variable {v.name()!r} of another problem")
        mats = [sign * expr.terms[(None, v)] for v in varkeys]
        idx = np.concatenate([np.arange(self._offsets[v], self._offsets[v] + v.nfree) for v in varkeys]) \
            if varkeys else np.zeros(0, dtype=int)
        F = sp.vstack(mats).tocsr() if mats else sp.csr_matrix((0, s * s))
        F0 = sign * np.asarray(expr.terms[(None, None)].toarray()).reshape(s, s) if (None, None) in expr.terms \
            else np.zeros((s, s))
        return _Compiled(idx, F, 0.5 * (F0 + F0.T), [])

    def _blocks(self) -> list[Block]:
        self._compile()
        out = []
        for L, C in zip(self._lmis, self._compiled):
            F, F0 = C.F, C.F0
            if C.pterms:
                F, F0 = F.copy(), F0.copy()
                for p, Fp, F0p in C.pterms:
                    F += p._get() * Fp
                    F0 += p._get() * F0p
            out.append(Block(C.idx, F, F0, L.delta))      # F may be sparse (large LMIs)
        return out

    def _objective_vector(self):
        c = np.zeros(self._nvar)
        c0 = 0.0
        if self._objective is None:
            return c, c0
        for (p, v), C in self._objective.terms.items():
            w = 1.0 if p is None else p._get()
            if v is None:
                c0 += w * float(C[0])
            else:
                if v not in self._offsets:
                    raise ValueError(f"{self.theorem}: the objective uses variable {v.name()!r} of another problem")
                o = self._offsets[v]
                c[o:o + v.nfree] += w * np.asarray(C, dtype=float).reshape(-1)
        return c, c0
