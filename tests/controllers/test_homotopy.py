"""controllers/lmi/homotopy.py: structured gains by seed 001's Algorithm 1 on any T-S model and mask."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.controllers.lmi.homotopy import (
    HomotopyNotConverged,
    check_structured,
    full_state_min_trace,
    homotopy_path,
    partial_state_homotopy,
    structure_mask,
)
from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel


def _two_rule(A1, A2, B):
    rb = RuleBase((Premise("w", 0, {"a": SectorWeight(-1.0, 1.0), "b": SectorWeight(-1.0, 1.0, complement=True)}),))
    return TSModel(name="toy", rule_base=rb, A=np.array([A1, A2], float), B=np.array([B, B], float))


@pytest.fixture(scope="module")
def toy():
    # a 3-state chain with one input; rule 2 is open-loop unstable in a different direction
    A1 = [[0, 1, 0], [0, 0, 1], [1, -2, -1]]
    A2 = [[0, 1, 0], [0, 0, 1], [2, -1, -1]]
    return _two_rule(A1, A2, [[0], [0], [1]])


def test_full_state_min_trace_satisfies_10_11_in_numpy(toy):
    d = full_state_min_trace(toy)
    K, P = d.gains["K"], d.lyapunov["P"]
    X = np.linalg.inv(P)
    # eq. (10)-(11) in the congruence form, recomputed from the returned gains (M_i = K_i X)
    M = [K[i] @ X for i in range(2)]
    for i in range(2):
        assert np.linalg.eigvalsh(toy.A[i] @ X + X @ toy.A[i].T + toy.B[i] @ M[i] + (toy.B[i] @ M[i]).T)[-1] < 0
    G12 = (toy.A[0] + toy.A[1]) @ X + toy.B[0] @ M[1] + toy.B[1] @ M[0]
    assert np.linalg.eigvalsh(G12 + G12.T)[-1] < 0
    # normalization X <= I  (P >= I), which makes min trace(P) bounded
    assert np.linalg.eigvalsh(P)[0] >= 1 - 1e-6
    assert d.bound["trace_P"] == pytest.approx(np.trace(P))


def test_general_mask_zero_pattern_is_kept_and_certified(toy):
    # feed back x1 and x3 only (a non-contiguous mask), per-rule pattern given explicitly
    mask = np.array([[1, 0, 1]], bool)
    d = partial_state_homotopy(toy, mask=mask, N=4)
    K = d.gains["K"]
    assert np.all(K[:, :, 1] == 0.0) and np.all(np.abs(K[:, :, [0, 2]]) > 0)
    # independent numpy check of (6)-(7) with the returned P
    P = d.lyapunov["P"]

    def G(i, j):
        return toy.A[i] + toy.B[i] @ K[j]

    for F in (G(0, 0).T @ P + P @ G(0, 0), G(1, 1).T @ P + P @ G(1, 1),
              (G(0, 1) + G(1, 0)).T @ P + P @ (G(0, 1) + G(1, 0))):
        assert np.linalg.eigvalsh(F)[-1] < 0
    assert d.verified
    hist = d.extras["homotopy"]
    assert hist["converged"] and hist["lambda_reached"] == 1.0
    lam = [s["lambda"] for s in hist["steps"] if s["feasible"]]
    assert lam == sorted(lam) and lam[-1] == 1.0


def test_mask_errors(toy):
    with pytest.raises(ValueError, match="removes every gain entry"):
        structure_mask(toy, np.zeros((1, 3)))
    with pytest.raises(ValueError, match="outside 0..2"):
        structure_mask(toy, measured=[0, 5])
    with pytest.raises(ValueError, match="exactly one"):
        structure_mask(toy)
    with pytest.raises(ValueError, match="shape"):
        structure_mask(toy, np.ones((2, 2)))
    per_rule = np.ones((2, 1, 3), bool)
    per_rule[1] = False
    with pytest.raises(ValueError, match="rule 2"):
        structure_mask(toy, per_rule)


def test_not_converged_reports_history_and_last_feasible_point():
    # seed 001 plant with only x2 fed back: rule 1 (sin x1/x1 = 1) needs k1 < -9.8 (det(A1 + B K) =
    # -150 (k1 + 9.8)), so no structured gain exists and the path must stop short of lambda = 1
    m = get_model("flexjoint_2rule")
    with pytest.raises(HomotopyNotConverged) as ei:
        partial_state_homotopy(m, measured=[1], N=4, N_max=16, solver="CLARABEL")
    e = ei.value
    assert 0.0 < e.lambda_reached < 1.0
    assert e.run.N > 16 and not e.run.converged
    last = e.last_feasible
    assert last["lambda"] == e.lambda_reached
    # the last feasible point really is feasible at its lambda (numpy)
    Kmix = (1 - last["lambda"]) * e.run.K_full + last["lambda"] * last["K"]
    assert check_structured(m, Kmix, last["P"]).passed
    assert any(not s.feasible for s in e.history) and "lambda =" in str(e)


def test_bad_homotopy_arguments(toy):
    d = full_state_min_trace(toy)
    M = structure_mask(toy, measured=[0, 1])
    with pytest.raises(ValueError, match="N must be"):
        homotopy_path(toy, M, d.gains["K"], d.lyapunov["P"], N=0)
    with pytest.raises(ValueError, match="N_max"):
        homotopy_path(toy, M, d.gains["K"], d.lyapunov["P"], N=8, N_max=4)
    with pytest.raises(ValueError, match="positive-definite"):
        homotopy_path(toy, M, d.gains["K"], -np.eye(3))
