"""Fixtures of the seed tests."""
from __future__ import annotations

import pytest


@pytest.fixture(scope="module")
def recorded_route():
    """The CVXOPT route for a whole module (``pytestmark = pytest.mark.usefixtures("recorded_route")``).

    For modules whose numbers belong to one solution of LMIs with many solutions (a fixed gamma^2 or
    rho^2, the feasibility steps of an ILMI, a degenerate optimum): the gains, and every simulation
    of them, depend on which solution a solver's path ends at.  These numbers were recorded on the
    CVXOPT route, the default before the project's IPM (``backends/ipm.py``) came first in "auto";
    the IPM's solutions of the same LMIs verify as well but are other gains.  The optima themselves
    (gamma^2, rho^2, costs) agree to 1e-6 on both routes and are asserted on the default route
    elsewhere."""
    from tsfuzzy.controllers.lmi.core import solve_options
    with solve_options(solver="CVXOPT"):
        yield
