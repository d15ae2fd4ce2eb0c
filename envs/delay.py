"""Input delay line: a FIFO of the applied input at physics resolution, stored as runs.

The environment commands a constant input over each control period of ``n_f`` physics steps.
The applied input is the command delayed by exactly ``n_d`` physics steps, preceded by the initial
history ``phi(t)``, ``t in [-tau, 0)`` (seed 003 eq. 3).  Because commands are piecewise constant,
the FIFO holds *runs* ``(value, count)``; a control step pops ``n_f`` physics steps as at most a
few runs, which the simulator can advance with one call each (``mj_step(m, d, count)``).
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np


class DelayLine:
    """Constant delay of ``n_delay`` physics steps with a defined initial history.

    Parameters
    ----------
    n_delay : int
        Delay in physics steps (``tau / h``).
    n_u : int
        Input dimension.
    history : float, array or callable
        ``phi``: constant (scalar or ``(n_u,)``) or ``phi(t)`` for ``t = -tau + j h``.
    h : float
        Physics step, s.
    """

    @classmethod
    def from_spec(cls, spec, h: float, n_u: int, t_final: float) -> "tuple[DelayLine, float]":
        """(line, tau) of a :class:`~envs.specs.DelaySpec` on physics step ``h``; ValueError when
        tau is not a multiple of h or not shorter than the episode ``t_final``."""
        n_d = round(spec.tau / h)
        if abs(n_d * h - spec.tau) > 1e-9 * max(spec.tau, h):
            raise ValueError(f"delay tau={spec.tau!r} must be a multiple of physics_dt={h!r}")
        if spec.tau >= t_final:
            raise ValueError(f"delay tau={spec.tau!r} is not shorter than the episode t_final={t_final!r}")
        return cls(n_d, n_u, spec.history, h), n_d * h

    def __init__(self, n_delay: int, n_u: int, history: Any, h: float) -> None:
        self.n_delay = int(n_delay)
        self.n_u = int(n_u)
        self.h = float(h)
        self._history = history
        self._initial = self._history_runs()
        self._runs: deque = deque()
        self.reset()

    def _history_runs(self) -> list[list]:
        n = self.n_delay
        if n == 0:
            return []
        phi = self._history
        if callable(phi):
            t = -n * self.h + self.h * np.arange(n)
            vals = [self._check(phi(float(tj))) for tj in t]
        else:
            return [[self._check(phi), n]]
        runs: list[list] = []
        for v in vals:
            if runs and np.array_equal(runs[-1][0], v):
                runs[-1][1] += 1
            else:
                runs.append([v, 1])
        return runs

    def _check(self, value: Any) -> np.ndarray:
        v = np.asarray(value, dtype=float)
        if v.ndim == 0:
            v = np.full(self.n_u, float(v))
        if v.shape != (self.n_u,) or not np.all(np.isfinite(v)):
            raise ValueError(
                f"delay history must be a finite scalar or a vector of length {self.n_u}, got {value!r}"
            )
        return v

    @property
    def constant_history(self) -> np.ndarray | None:
        """The initial history as one input vector when it is constant (a copy), else None (a
        callable history, or no delay)."""
        if self.n_delay == 0 or callable(self._history):
            return None
        return self._initial[0][0].copy()

    def reset(self) -> None:
        """Refill the line with the initial history."""
        self._runs = deque([v.copy(), c] for v, c in self._initial)

    def push(self, u: np.ndarray, count: int) -> list[list]:
        """Enqueue command ``u`` for ``count`` physics steps; pop the next ``count`` applied steps.

        The line keeps a reference to ``u`` (no copy): the caller must not modify it afterwards.

        Returns
        -------
        list of [value, count]
            Runs of the input to apply, in order, totalling ``count`` physics steps.
        """
        runs = self._runs
        runs.append([u, count])
        out = []
        need = count
        while need:
            head = runs[0]
            if head[1] <= need:
                runs.popleft()
                out.append(head)
                need -= head[1]
            else:
                out.append([head[0], need])
                head[1] -= need
                need = 0
        return out
