"""The data every conic back end solves (``Block``: one LMI in coefficient form), what it
returns (``ConicResult``), and ``single_thread`` (BLAS limited to one thread during a solve)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Block", "ConicResult", "single_thread"]


class Block:
    """One LMI  F0 + sum_k x[idx[k]] F[k] <= -delta I.  ``F`` is dense (K, s, s) or a scipy
    sparse (K, s*s) matrix (large assembled LMIs); ``.F`` always gives the dense array (made on
    first use), ``value`` works on either."""

    def __init__(self, idx, F, F0, delta):
        self.idx, self.F0, self.delta = np.asarray(idx, dtype=int), F0, float(delta)
        self._sparse = None if isinstance(F, np.ndarray) else F
        self._dense = F if isinstance(F, np.ndarray) else None

    @property
    def F(self) -> np.ndarray:
        if self._dense is None:
            s = self.F0.shape[0]
            self._dense = self._sparse.toarray().reshape(-1, s, s)
        return self._dense

    @property
    def raw_F(self):
        return self._sparse if self._sparse is not None else self._dense

    @property
    def size(self) -> int:
        return self.F0.shape[0]

    def has_variables(self) -> bool:
        if self.idx.size == 0:
            return False
        return bool(self._sparse.nnz) if self._sparse is not None else bool(np.any(self._dense))

    def value(self, x: np.ndarray) -> np.ndarray:
        """F0 + sum_k x[idx[k]] F[k] at a full variable vector x."""
        if self.idx.size == 0:
            return self.F0.copy()
        if self._sparse is not None:
            s = self.size
            return self.F0 + (self._sparse.T @ x[self.idx]).reshape(s, s)
        return self.F0 + np.tensordot(x[self.idx], self._dense, axes=(0, 0))


@dataclass
class ConicResult:
    status: str                       # optimal | infeasible | unbounded | failed
    x: np.ndarray | None
    duals: list | None = None         # per block Z_b (s_b, s_b), infeasibility certificate
    iterations: int | None = None
    solve_time: float = 0.0
    raw_status: str = ""
    objective: float | None = None
    detail: str = ""
    extra: dict = field(default_factory=dict)


def single_thread():
    """Context manager limiting BLAS/OpenMP pools to one thread (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:      # pragma: no cover - pinned dependency
        import contextlib
        return contextlib.nullcontext()
    return threadpool_limits(limits=1)
