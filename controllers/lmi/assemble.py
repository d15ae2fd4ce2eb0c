"""Symmetric block matrices from their lower triangle: ``he``, ``assemble`` (dense, or sparse
above ``_DENSE_LIMIT`` coefficient entries)."""
from __future__ import annotations

import numpy as np

from .affine import Affine, as_affine

__all__ = ["he", "assemble"]


def he(M):
    """He(M) = M + M^T (the thesis's "M + (*)")."""
    return M + M.T


def _block(b) -> Affine | np.ndarray | None:
    if b is None:
        return None
    if isinstance(b, Affine):
        return b.reshape((1, 1)) if b.ndim == 0 else (b.reshape((b.shape[0], 1)) if b.ndim == 1 else b)
    a = np.asarray(b, dtype=float)
    return a.reshape(1, 1) if a.ndim == 0 else (a.reshape(-1, 1) if a.ndim == 1 else a)


def assemble(blocks) -> Affine:
    """Symmetric block matrix from its lower triangle (upper blocks are transposes)."""
    if not isinstance(blocks, (list, tuple)):
        return as_affine(_block(blocks))
    k = len(blocks)
    if any(len(row) < i + 1 for i, row in enumerate(blocks)):
        raise ValueError("blocks must be lower-triangular: row i needs i + 1 entries")
    B = [[_block(blocks[i][j]) for j in range(i + 1)] for i in range(k)]
    sizes = []
    for i in range(k):
        s = None if B[i][i] is None else B[i][i].shape
        if s is None or s[0] != s[1]:
            raise ValueError(f"diagonal block {i} must be square and given, got shape {s}")
        sizes.append(s[0])
    for i in range(k):
        for j in range(i + 1):
            if B[i][j] is not None and B[i][j].shape != (sizes[i], sizes[j]):
                raise ValueError(f"block {(i, j)} has shape {B[i][j].shape}, expected {(sizes[i], sizes[j])}")
    offs = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    S = int(offs[-1])
    nterm = sum(C.shape[0] for i in range(k) for j in range(i + 1) if B[i][j] is not None
                for C in as_affine(B[i][j]).terms.values())
    if S * S * nterm > _DENSE_LIMIT:
        return _assemble_sparse(B, offs)
    terms: dict = {}
    for i in range(k):
        for j in range(i + 1):
            b = B[i][j]
            if b is None:
                continue
            for key, C in as_affine(b).terms.items():
                if key not in terms:
                    terms[key] = np.zeros((C.shape[0], S, S))
                T = terms[key]
                T[:, offs[i]:offs[i + 1], offs[j]:offs[j + 1]] += C
                if i != j:
                    T[:, offs[j]:offs[j + 1], offs[i]:offs[i + 1]] += np.swapaxes(C, 1, 2)
    return Affine((S, S), terms)


#: Above this many coefficient entries an assembled LMI is stored sparse (e.g. Liu-Zhang's
#: [X_ij] over all slack matrices).
_DENSE_LIMIT = 4_000_000


class _SparseAffine(Affine):
    """An assembled LMI kept as scipy sparse coefficient rows (k, S*S) per term; it supports
    ``.value`` and ``.shape`` (it is only compiled and evaluated, not combined further)."""

    @property
    def value(self):
        S = self.shape[0]
        out = np.zeros(S * S)
        for (p, v), C in self.terms.items():
            if v is None:
                out += np.asarray(C.toarray()).reshape(-1)
            else:
                x = v._flat_value()
                if x is None:
                    return None
                out += C.T @ x
        return out.reshape(S, S)

    def _unsupported(self, *a, **k):
        raise TypeError("a large assembled LMI (stored sparse) cannot be combined further; "
                        "combine the blocks before assembling")

    __add__ = __radd__ = __sub__ = __rsub__ = __mul__ = __rmul__ = __matmul__ = __rmatmul__ = _unsupported
    __getitem__ = _unsupported


def _assemble_sparse(B, offs) -> _SparseAffine:
    import scipy.sparse as sp

    S = int(offs[-1])
    parts: dict = {}
    k = len(B)
    for i in range(k):
        for j in range(i + 1):
            b = B[i][j]
            if b is None:
                continue
            for key, C in as_affine(b).terms.items():
                if any(p is not None for p in key[:1]):
                    raise ValueError("parameters are not supported in large LMIs")
                kk, r, c = np.nonzero(C)
                vals = C[kk, r, c]
                rr, cc = r + offs[i], c + offs[j]
                lst = parts.setdefault(key, ([], [], [], C.shape[0]))
                lst[0].append(kk)
                lst[1].append(rr * S + cc)
                lst[2].append(vals)
                if i != j:
                    lst[0].append(kk)
                    lst[1].append(cc * S + rr)
                    lst[2].append(vals)
    terms = {}
    for key, (ks, pos, vals, nk) in parts.items():
        terms[key] = sp.csr_matrix((np.concatenate(vals), (np.concatenate(ks), np.concatenate(pos))), shape=(nk, S * S))
    return _SparseAffine((S, S), terms)
