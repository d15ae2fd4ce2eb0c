"""Remark 3.1 (thesis Sec. 3.3): guaranteed-cost tracking for an unknown initial state in a polytope
(``guaranteed_cost_tracking(initial_vertices=...)``), checked a posteriori in numpy."""
import math

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import guaranteed_cost_tracking
from tsfuzzy.models.library import get_model

AR = np.array([[0.0, 1.0], [-4.0, -3.0]])
ARGS = (1e3 * np.eye(2), 1.0, AR)


@pytest.fixture(scope="module")
def model():
    return get_model("cartpole_5rule")


def test_one_design_for_every_initial_state_of_a_box(model):
    x0 = [math.pi / 3, 0.0]
    single = guaranteed_cost_tracking(model, *ARGS, x0, [0.0, 0.0], 250.0, robust=False)
    box = np.array([[a, b, 0.0, 0.0] for a in (-math.pi / 3, math.pi / 3) for b in (-1.0, 1.0)])
    d = guaranteed_cost_tracking(model, *ARGS, x0, [0.0, 0.0], 250.0, robust=False, initial_vertices=box)
    assert d.verified and d.bound["value"] >= single.bound["value"] * (1 - 1e-3)
    P, alpha = d.lyapunov["P"], d.bound["alpha"]
    # a posteriori: x_bar0' P x_bar0 <= alpha over the hull (vertices and random convex combinations)
    rng = np.random.default_rng(0)
    for _ in range(200):
        w = rng.dirichlet(np.ones(len(box)))
        xb = w @ box
        assert xb @ P @ xb <= alpha * (1 + 1e-6)
    assert d.bound["x0_P_x0"] == pytest.approx(max(v @ P @ v for v in box), rel=1e-9)
    assert d.bound["x0_P_x0"] <= alpha * (1 + 1e-6)
    # the single-point design does not cover the box: some vertex exceeds its alpha
    assert max(v @ single.lyapunov["P"] @ v for v in box) > single.bound["alpha"]


def test_symmetric_vertex_changes_nothing_and_bad_input(model):
    """x' P x is even: adding -x_bar0 as a vertex gives the same optimum (known answer)."""
    x0 = np.array([0.5, 0.0])
    a = guaranteed_cost_tracking(model, *ARGS, x0, [0.0, 0.0], 250.0, robust=False)
    b = guaranteed_cost_tracking(model, *ARGS, x0, [0.0, 0.0], 250.0, robust=False,
                                 initial_vertices=[[-0.5, 0.0, 0.0, 0.0]])
    assert b.bound["value"] == pytest.approx(a.bound["value"], rel=2e-3)
    with pytest.raises(ValueError, match="initial_vertices must be a finite"):
        guaranteed_cost_tracking(model, *ARGS, x0, [0.0, 0.0], 250.0, robust=False, initial_vertices=[[1.0, 2.0]])
