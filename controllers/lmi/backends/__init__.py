"""Conic back ends of the LMI engine: one module per solver and the ``Backend`` registry.

Every back end solves the same data: minimize c'x subject to, for each block b,

    F0_b + sum_k x[idx_b[k]] F_b[k]  <=  -delta_b I          (s_b x s_b, symmetric)

(``conic.Block``), and returns a ``conic.ConicResult`` with status "optimal", "infeasible" (with the
dual matrices Z_b >= 0 of the infeasibility certificate), "unbounded" or "failed".

* ``ipm.py`` -- the project's own primal-dual interior-point method (Nesterov-Todd scaling, Mehrotra's
  predictor-corrector), every per-block operation batched over the blocks of one shape, so its
  Python work per iteration does not grow with the number of blocks (CVXOPT's does: 90 % of its
  time on the Ch. 4 PLF problems, 293 blocks).  First on the default route.
* ``cvxopt.py`` -- CVXOPT's cone solver (``solvers.conelp``) with a structured KKT step: the
  Schur complement H = G' W^-1 W^-T G is summed block by block (block b touches only the
  variables idx_b, so its contribution is a dense |idx_b| x |idx_b| update), then factored by
  Cholesky; G is applied block-wise too.  A Schur complement that is not positive definite ends
  CVXOPT's run with its iterate, accepted as the optimum when its gaps are within
  ``cvxopt.NEAR_OPTIMAL``, else the run is repeated with a minimal regularization (phase 1 first
  checks the stopped iterate's dual as a certificate: ``on_singular="return"``).  With
  ``structured=False`` CVXOPT's generic Cholesky KKT solver on a sparse G (a cross-check and benchmark route).
* ``clarabel.py`` -- Clarabel through its own API (PSD triangle cones), no cvxpy.
* ``scs.py`` -- SCS through its own API.
* ``cvxpy.py`` -- the data as a cvxpy problem (``cp.Variable(n)``), for Clarabel or SCS through
  cvxpy; cvxpy is imported only there, on first use.

``BACKENDS`` maps a back-end name ("IPM", "CVXOPT", "CVXOPT:generic", "CLARABEL", "SCS", "CVXPY:CLARABEL",
"CVXPY:SCS") to its ``Backend`` record: the solve function, its capabilities and its default
options (``SOLVER_DEFAULTS``, read at each call so a caller may change them).  A new solver is one
module here and one record below; the routes that use it are in ``plan.py``.

BLAS threads are limited to one during a solve (threadpoolctl): the blocks are small and two
threads fighting over two cores make a 183 x 183 Cholesky a hundred times slower.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from ..conic import Block, ConicResult, single_thread
from .clarabel import solve_clarabel
from .cvxopt import solve_cvxopt
from .cvxpy import solve_cvxpy
from .ipm import solve_ipm
from .scs import solve_scs

__all__ = ["Block", "ConicResult", "solve_ipm", "solve_cvxopt", "solve_clarabel", "solve_scs", "solve_cvxpy",
           "single_thread", "Backend", "BACKENDS", "SOLVER_DEFAULTS", "get_backend"]

#: Per-solver default options (a caller's explicit options win).  SCS is a first-order method:
#: tight tolerances are needed for the margins of strict LMIs to survive the numpy check.
SOLVER_DEFAULTS: dict[str, dict] = {
    "IPM": {},
    "CVXOPT": {"refinement": 2},
    "CLARABEL": {},
    "CVXPY_CLARABEL": {},
    "CVXOPT_GENERIC": {},
    "SCS": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 200_000, "time_limit_secs": 300.0},
}


@dataclass(frozen=True)
class Backend:
    """One conic solver as the engine sees it.

    name : registry key, e.g. "CVXOPT" or "CVXPY:SCS".
    solve : ``solve(blocks, c, **options) -> ConicResult``.
    defaults_key : its entry of ``SOLVER_DEFAULTS`` (the solver's own defaults).
    reruns_phase1 : a solver's infeasibility claim on it is followed by a phase-1 solve on the same
        route (its dual is the strongest certificate); False for the cross-check routes.
    feasibility_options : options for a feasibility solve whose duality gap needs no accuracy
        (the centring solve of ``solve.py``).
    """

    name: str
    solve: Callable[..., ConicResult]
    defaults_key: str
    reruns_phase1: bool = False
    feasibility_options: dict = field(default_factory=dict)

    def defaults(self) -> dict:
        """A copy of the solver's default options (read now: ``SOLVER_DEFAULTS`` may be changed)."""
        return dict(SOLVER_DEFAULTS.get(self.defaults_key, {}))


def _cvxopt(blocks, c, **opts):
    return solve_cvxopt(blocks, c, structured=True, **opts)


def _cvxopt_generic(blocks, c, **opts):
    return solve_cvxopt(blocks, c, structured=False, **opts)


def _cvxpy(solver: str):
    def solve(blocks, c, **opts):
        return solve_cvxpy(blocks, c, solver=solver, **opts)
    solve.__name__ = f"solve_cvxpy_{solver.lower()}"
    return solve


BACKENDS: dict[str, Backend] = {b.name: b for b in (
    Backend("IPM", solve_ipm, "IPM", reruns_phase1=True,
            feasibility_options={"abstol": 1e-3, "reltol": 1e-3}),
    Backend("CVXOPT", _cvxopt, "CVXOPT", reruns_phase1=True, feasibility_options={"abstol": 1e-3, "reltol": 1e-3}),
    Backend("CVXOPT:generic", _cvxopt_generic, "CVXOPT", reruns_phase1=True),
    Backend("CLARABEL", solve_clarabel, "CLARABEL", reruns_phase1=True),
    Backend("SCS", solve_scs, "SCS"),
    Backend("CVXPY:CLARABEL", _cvxpy("CLARABEL"), "CLARABEL"),
    Backend("CVXPY:SCS", _cvxpy("SCS"), "SCS"),
)}


def get_backend(name: str) -> Backend:
    """The registry record of back end ``name`` (ValueError naming it if there is none)."""
    try:
        return BACKENDS[name]
    except KeyError:
        raise ValueError(f"unknown back end {name!r}; choose one of {sorted(BACKENDS)}") from None
