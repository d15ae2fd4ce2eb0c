"""The per-variable Schur formula of the IPM's sparse path (``ipm.py``) for large blocks whose
coefficient matrices F_k have only a few nonzeros: M_kl = <F_k, W F_l W> = <T_k, T_l> with W = Q'Q
and T_k = Q F_k Q', W F_k W = sum_p f_p W[:, a_p] W[b_p, :] from the nonzeros (a_p, b_p, f_p) of F_k
(Fujisawa, Kojima and Nakata, "Exploiting sparsity in primal-dual interior-point methods for
semidefinite programming", Math. Programming 79, 1997), and the cost model that chooses it over
the products Q (F Q') of ``ipm._Group._schur_sparse``."""
from __future__ import annotations

import numpy as np

__all__ = ["per_variable_pays", "variable_nonzeros", "per_variable_terms", "PER_VARIABLE_FLOPS",
           "PER_VARIABLE_GATHER", "PER_VARIABLE_CALL"]

#: the cost model of the per-variable Schur formula (``per_variable_pays``), in multiply-adds:
#: per entry of F and row of the block squared (the products W F_k W, widths padded to powers of 2),
#: per gathered entry and per variable (a small product's call); measured on Thm 5.8's 24-row vertex
#: LMIs (the formula 2.8x slower: declined) and seed 002's 174-row closed-loop LMI (3.5x faster)
PER_VARIABLE_FLOPS = 4.0
PER_VARIABLE_GATHER = 25.0
PER_VARIABLE_CALL = 5000.0


def per_variable_pays(per_k: np.ndarray, s: int, K: int) -> bool:
    """Whether the per-variable formula (``per_variable_terms``) costs less than half the sparse
    path's products for blocks of s rows and K variables whose F_jk have ``per_k`` (g, K) nonzeros:
    the products W F_k W, K nnz gathered entries and K calls (``PER_VARIABLE_*``, nnz the most
    nonzeros of one block's F) against s^3 K for Q (F Q') and s^2 K^2 / 2 for the Gram matrix."""
    nnz = float(per_k.sum(axis=1).max(initial=0))
    cost = PER_VARIABLE_FLOPS * s * s * nnz + PER_VARIABLE_GATHER * K * nnz + PER_VARIABLE_CALL * K
    return cost < 0.5 * (s ** 3 * K + 0.5 * s * s * K * K)


def variable_nonzeros(k: np.ndarray, a: np.ndarray, b: np.ndarray, f: np.ndarray, K: int) -> tuple:
    """The nonzeros (variable k, row a, column b, value f; in the order of k) of one block's F (K, s, s)
    for ``per_variable_terms``: the variables in buckets
    of at most 2^j entries (one batched product each, padded with f = 0 to the bucket's width):
    per bucket its variables and their entries' rows, columns and values (nv, width); and all
    entries (a, b, f) in variable order with the first entry of each variable that has one
    (``starts``) and those variables (``owners``)."""
    counts = np.bincount(k, minlength=K)
    first = np.concatenate(([0], np.cumsum(counts)[:-1]))
    slot = np.arange(k.size) - first[k]
    owners = np.flatnonzero(counts)
    width = 1 << np.ceil(np.log2(np.maximum(counts[owners], 1))).astype(int)
    buckets = []
    for w in np.unique(width).tolist():
        ks = owners[width == w]
        rows = np.isin(k, ks)
        pos = np.searchsorted(ks, k[rows])
        A, B, V = np.zeros((ks.size, w), dtype=np.intp), np.zeros((ks.size, w), dtype=np.intp), np.zeros((ks.size, w))
        A[pos, slot[rows]], B[pos, slot[rows]], V[pos, slot[rows]] = a[rows], b[rows], f[rows]
        buckets.append((ks, A, B, V[:, :, None]))
    return buckets, a, b, f, first[owners], owners


def per_variable_terms(nz: tuple, W: np.ndarray, K: int) -> np.ndarray:
    """H_kl = <F_k, W F_l W> = <T_k, T_l> (W = Q'Q, T_k = Q F_k Q') of one block from the nonzeros of
    its F_k (Fujisawa, Kojima and Nakata 1997, the per-variable formula): W F_k W = sum_p f_p W[:, a_p]
    W[b_p, :] as one batched product per bucket of variables, then each F_l's entries of it, summed."""
    buckets, a, b, f, starts, owners = nz
    G = np.zeros((K, a.size))
    for ks, A, B, V in buckets:
        U = np.matmul(np.swapaxes(W[A] * V, 1, 2), W[B])   # (nv, s, s): U_k = W F_k W
        G[ks] = U[:, a, b]                                # U_k at every entry of every F_l
    G *= f
    H = np.zeros((K, K))
    if starts.size:
        H[:, owners] = np.add.reduceat(G, starts, axis=1)
    return 0.5 * (H + H.T)
