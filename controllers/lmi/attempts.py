"""One solver attempt: the back-end call (constant LMIs checked, unused variables dropped, optional
equilibration) and the active set over lazy LMIs (see the ``core.py`` docstring, "Solving").  Plain
functions of the data: ``tol`` and ``scale`` are the problem's verification tolerance and data size."""
from __future__ import annotations

import numpy as np

from .backends import SOLVER_DEFAULTS, get_backend
from .conic import Block, ConicResult

__all__ = ["run_attempt", "call_backend", "SOLVER_DEFAULTS"]


def run_attempt(backend: str, opts: dict, blocks: list[Block], c: np.ndarray, lazy, start=(), *, tol: float,
            scale: float):
    """One attempt: optional equilibration, the active set, the back end.  Returns the result and a
    note for the attempt's label (the active set's rounds)."""
    opts = dict(opts)
    equil = opts.pop("equilibrate", False)
    if lazy is None or not lazy.any():
        return call_backend(backend, opts, blocks, c, equil, tol=tol, scale=scale), ""
    first = None
    start = set(start)
    active = [i for i in range(len(blocks)) if blocks[i] is not None and (not lazy[i] or i in start)]
    pending = [i for i in range(len(blocks)) if blocks[i] is not None and lazy[i] and i not in start]
    total, iters = 0.0, 0
    for rnd in range(1, 11):
        res = call_backend(backend, opts, [blocks[i] for i in active], c, equil, tol=tol, scale=scale)
        if rnd == 1 and res.status == "optimal":
            first = float(c @ res.x)     # the problem without the lazy LMIs: a lower bound
        total += res.solve_time
        iters += int(res.iterations or 0)
        if res.status == "infeasible":     # a subset is infeasible: so is the whole problem
            duals = [None] * len(blocks)
            for i, Z in zip(active, res.duals):
                duals[i] = Z
            res.duals, res.solve_time, res.iterations = duals, total, iters
            return res, f"active set, round {rnd}, {len(active)}/{len(blocks)} LMIs"
        if res.status != "optimal":
            break
        viol = []
        for i in pending:
            b = blocks[i]
            lam = np.linalg.eigvalsh(b.value(res.x))[-1]
            thr = -0.9 * b.delta if b.delta > 0 else 0.1 * tol * scale
            if lam > thr:
                viol.append(i)
        if not viol:
            res.solve_time, res.iterations = total, iters
            res.extra["lower_bound"] = first if not start else None
            res.extra["active"] = list(active)
            return res, f"active set, {rnd} rounds, {len(active)}/{len(blocks)} LMIs"
        active += viol
        pending = [i for i in pending if i not in set(viol)]
    res = call_backend(backend, opts, blocks, c, equil, tol=tol, scale=scale)
    res.solve_time += total
    res.iterations = int(res.iterations or 0) + iters
    return res, "active set abandoned, whole problem"

def call_backend(backend: str, opts: dict, blocks: list[Block], c: np.ndarray, equil: bool, *, tol: float,
             scale: float) -> ConicResult:
    """Drop constant LMIs (checked here) and unused variables, equilibrate, call the back end."""
    n = c.size
    keep, const_bad = [], []
    for i, b in enumerate(blocks):
        if b is None:
            continue
        if not b.has_variables():
            lam = np.linalg.eigvalsh(b.F0)[-1]
            if lam > -0.5 * b.delta + (0 if b.delta > 0 else tol * scale):
                const_bad.append(i)
        else:
            keep.append(i)
    if const_bad:
        duals = [None] * len(blocks)
        for i in const_bad:        # the top eigenvector: <F0, v v'> = lambda_max(F0)
            v = np.linalg.eigh(blocks[i].F0)[1][:, -1]
            duals[i] = np.outer(v, v)
        return ConicResult("infeasible", None, duals=duals, raw_status="constant LMI violated")
    used = np.zeros(n, dtype=bool)
    for i in keep:
        used[blocks[i].idx] = True
    if np.any(c[~used] != 0):
        return ConicResult("unbounded", None, raw_status="objective variable in no LMI")
    if not keep:
        return ConicResult("optimal", np.zeros(n), iterations=0, raw_status="no LMI", objective=0.0)
    cmap = -np.ones(n, dtype=int)
    cmap[used] = np.arange(int(used.sum()))
    sub = [Block(cmap[blocks[i].idx], blocks[i].raw_F, blocks[i].F0, blocks[i].delta) for i in keep]
    cc = c[used]
    colscale = None
    rowscale = None
    if equil:
        sq = np.zeros(cc.size)
        for b in sub:
            sq[b.idx] += np.einsum("kij,kij->k", b.F, b.F)
        colscale = 1.0 / np.sqrt(np.maximum(sq, 1e-300))
        rowscale = []
        sub2 = []
        for b in sub:
            Fs = b.F * colscale[b.idx][:, None, None]
            r = 1.0 / max(np.sqrt(np.einsum("kij,kij->k", Fs, Fs).max()), np.linalg.norm(b.F0), b.delta, 1e-300)
            rowscale.append(r)
            sub2.append(Block(b.idx, Fs * r, b.F0 * r, b.delta * r))
        sub = sub2
        cc = cc * colscale
        cn = np.abs(cc).max()
        if cn > 0:
            cc = cc / cn
    res = get_backend(backend).solve(sub, cc, **opts)
    if res.x is not None:
        y = res.x * colscale if colscale is not None else res.x
        x = np.zeros(n)
        x[used] = y
        res.x = x
    if res.duals is not None:
        duals = [None] * len(blocks)
        for j, (i, Z) in enumerate(zip(keep, res.duals)):
            duals[i] = Z * (rowscale[j] if rowscale is not None else 1.0)
        res.duals = duals
    return res
