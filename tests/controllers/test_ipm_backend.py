"""The project's batched interior-point method (``backends/ipm.py``): closed-form optima on mixed
block shapes, the same optimum as CVXOPT on the benchmark problems, infeasibility with a
certificate that passes the numpy check, unboundedness, the shared-variable Schur product equal
to the scattered one, and its options."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from tsfuzzy.controllers.lmi import LMIProblem
from tsfuzzy.controllers.lmi.backends import ipm, ipm_sparse
from tsfuzzy.controllers.lmi.backends.cvxopt import solve_cvxopt
from tsfuzzy.controllers.lmi.conic import Block


def _lambda_max_blocks(mats):
    """min t s.t. A_b - t I <= 0 for every b: t = max_b lambda_max(A_b); blocks of several sizes."""
    blocks = [Block(np.array([0]), -np.eye(A.shape[0])[None], A, 0.0) for A in mats]
    return blocks, np.array([1.0])


@pytest.mark.parametrize("sizes", [(1, 3, 3, 6), (14, 14, 2), (42,)])
def test_closed_form_lambda_max_on_mixed_shapes(sizes):
    rng = np.random.default_rng(len(sizes))
    mats = [(lambda M: (M + M.T) / 2)(rng.normal(size=(s, s))) for s in sizes]
    blocks, c = _lambda_max_blocks(mats)
    res = ipm.solve_ipm(blocks, c)
    lam = max(np.linalg.eigvalsh(A)[-1] for A in mats)
    assert res.status == "optimal"
    assert res.x[0] == pytest.approx(lam, rel=1e-7, abs=1e-8)
    # the duals: Z_b >= 0 with sum tr Z_b = 1 (stationarity in t) and complementary to the slack
    assert sum(np.trace(Z) for Z in res.duals) == pytest.approx(1.0, abs=1e-7)
    assert all(np.linalg.eigvalsh(Z)[0] > -1e-9 for Z in res.duals)


def test_lyapunov_trace_minimum_equals_the_lyapunov_solution():
    A = np.array([[-1.0, 2.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    prob = LMIProblem("lyapunov")
    P = prob.sym("P", 3)
    prob.lmi("A'P + PA + I <= 0", "lyap", [[A.T @ P + P @ A + np.eye(3)]], sense="<=")
    prob.minimize(P[0, 0] + P[1, 1] + P[2, 2])
    sol = prob.solve("IPM")
    P_lyap = solve_continuous_lyapunov(A.T, -np.eye(3))
    assert sol.info.attempts[0][0] == "IPM" and sol.report.passed
    np.testing.assert_allclose(sol["P"], P_lyap, rtol=1e-6, atol=1e-7)


def test_infeasible_problem_gives_a_certificate_that_passes_the_check():
    """Y > 0 with A Y + Y A' < 0 for an unstable A: the IPM's claim is certified in numpy."""
    prob = LMIProblem("unstable")
    Y = prob.sym("Y", 2)
    A = np.diag([1.0, -1.0])
    prob.lmi("Y > 0", "Y", Y, sense=">")
    prob.lmi("AY + YA' < 0", "A", A @ Y + Y @ A.T, sense="<")
    sol = prob.solve("IPM", raise_on_fail=False)
    assert sol.info.status == "infeasible"
    assert sol.info.attempts[0][0] == "IPM" and "certificate verified" in sol.info.attempts[0][1]


def test_unbounded_objective_is_reported():
    """min -t s.t. -t <= 0 (t >= 0): unbounded below."""
    blocks = [Block(np.array([0]), -np.ones((1, 1, 1)), np.zeros((1, 1)), 0.0)]
    res = ipm.solve_ipm(blocks, np.array([-1.0]))
    assert res.status == "unbounded"


def _assert_optimum_of_cvxopt_in_a_box(rng, blocks, n):
    """min c'x (random c) over ``blocks`` and the box |x_i| <= 1 (which keeps it bounded): the IPM's
    optimum is CVXOPT's to 1e-6 relative and its point satisfies every block."""
    blocks = list(blocks)
    for i in range(n):
        blocks.append(Block(np.array([i]), np.ones((1, 1, 1)), -np.ones((1, 1)), 0.0))
        blocks.append(Block(np.array([i]), -np.ones((1, 1, 1)), -np.ones((1, 1)), 0.0))
    c = rng.normal(size=n)
    a, b = ipm.solve_ipm(blocks, c), solve_cvxopt(blocks, c)
    assert a.status == b.status == "optimal"
    assert a.objective == pytest.approx(b.objective, rel=1e-6)
    assert max(np.linalg.eigvalsh(bl.value(a.x))[-1] for bl in blocks) < 1e-7


def test_same_optimum_as_cvxopt_on_a_random_multi_block_problem():
    """min c'x over random LMIs (several groups, shared and scattered variables): the two back ends'
    optima agree to 1e-6 relative and the IPM's point satisfies every block."""
    rng = np.random.default_rng(7)
    n, blocks = 12, []
    for s, K, count, shared in ((6, 12, 40, True), (4, 5, 30, False), (1, 3, 5, False)):
        common = rng.choice(n, K, replace=False)
        for _ in range(count):
            idx = common if shared else rng.choice(n, K, replace=False)
            F = rng.normal(size=(K, s, s))
            F = (F + np.swapaxes(F, 1, 2)) / 2
            blocks.append(Block(idx, F, -(s + 5.0) * np.eye(s), 0.0))     # x = 0 strictly feasible
    _assert_optimum_of_cvxopt_in_a_box(rng, blocks, n)


def test_shared_variable_product_equals_the_scattered_one():
    """A group whose blocks all use the same variables forms its Schur terms as one product; the
    same blocks with the variable order of one block permuted (so scattered) give the same M."""
    rng = np.random.default_rng(2)
    n, s, K, g = 9, 5, 9, 6
    F = rng.normal(size=(g, K, s, s))
    F = (F + np.swapaxes(F, 2, 3)) / 2
    idx = np.arange(K)
    shared = [Block(idx, F[j], np.zeros((s, s)), 0.0) for j in range(g)]
    perm = rng.permutation(K)
    mixed = shared[:-1] + [Block(idx[perm], F[-1][perm], np.zeros((s, s)), 0.0)]
    Q = rng.normal(size=(g, s, s))
    out = []
    for blocks in (shared, mixed):
        (grp,) = ipm._groups(blocks, n)
        M = np.zeros((n, n))
        grp.schur_into(Q, M)
        out.append((grp.shared, M))
    assert out[0][0] and not out[1][0]
    np.testing.assert_allclose(out[0][1], out[1][1], rtol=1e-12, atol=1e-12)


def _sparse_blocks(rng, n, s, K, count, lists):
    """``count`` blocks of size s on ``lists`` variable lists (some with a variable twice), each
    F_bk with 4 symmetric nonzeros, and H = (s + 5) I (x = 0 strictly feasible)."""
    blocks = []
    for j in range(count):
        idx = lists[j % len(lists)]
        F = np.zeros((K, s, s))
        for k in range(K):
            a, b = rng.integers(0, s, 2), rng.integers(0, s, 2)
            F[k, a, b] += rng.normal(size=2)
        F = (F + np.swapaxes(F, 1, 2)) / 2
        blocks.append(Block(idx, F, -(s + 5.0) * np.eye(s), 0.0))
    return blocks


def test_sparse_path_equals_the_dense_one(monkeypatch):
    """Blocks of at least SPARSE_MIN_SIZE rows with sparse F_bk: the Schur terms (block by block
    from the sparse F, summed per variable list, a list with a repeated variable included), G and
    G' equal the dense path's to rounding."""
    rng = np.random.default_rng(3)
    n, s, K = 30, ipm.SPARSE_MIN_SIZE + 2, 12
    lists = [rng.choice(n, K, replace=False), rng.choice(n, K, replace=False)]
    lists.append(np.concatenate((lists[0][:-1], lists[0][:1])))        # a variable twice
    blocks = _sparse_blocks(rng, n, s, K, 9, lists)
    (sp,) = ipm._groups(blocks, n)
    monkeypatch.setattr(ipm, "SPARSE_MIN_SIZE", 10 ** 6)
    (de,) = ipm._groups(blocks, n)
    assert sp.sparse and not de.sparse and len(sp.lists) == 3
    Q = rng.normal(size=(len(blocks), s, s))
    M1, M2 = np.zeros((n, n)), np.zeros((n, n))
    assert sp.schur_into(Q, M1) is None
    de.schur_into(Q, M2)
    np.testing.assert_allclose(M1, M2, rtol=1e-12, atol=1e-12 * np.abs(M2).max())
    x, Z = rng.normal(size=n), rng.normal(size=(len(blocks), s, s))
    np.testing.assert_allclose(sp.G(x), de.G(x), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(sp.Gt(Z, n), de.Gt(Z, n), rtol=1e-12, atol=1e-12)


def test_sparse_path_gives_the_optimum_of_cvxopt():
    """min c'x over sparse LMIs of SPARSE_MIN_SIZE + 2 rows (the sparse path) and a box: the same
    optimum as CVXOPT to 1e-6 relative, the point inside every block."""
    rng = np.random.default_rng(5)
    n, s, K = 20, ipm.SPARSE_MIN_SIZE + 2, 10
    lists = [rng.choice(n, K, replace=False) for _ in range(3)]
    blocks = _sparse_blocks(rng, n, s, K, 12, lists)
    assert ipm._groups(blocks, n)[0].sparse
    _assert_optimum_of_cvxopt_in_a_box(rng, blocks, n)


def _very_sparse_blocks(rng, n, s, K, count, lists):
    """Blocks of ``s`` rows (far above SPARSE_MIN_SIZE) whose F_bk have 2 symmetric nonzeros, one
    variable a multiple of the identity (s nonzeros) and one absent from every block (F = 0)."""
    blocks = _sparse_blocks(rng, n, s, K, count, lists)
    for b in blocks:
        F = b.F
        F[0] = np.eye(s) * 0.1
        F[-1] = 0.0
    return blocks


def test_per_variable_schur_equals_the_dense_one(monkeypatch):
    """Large blocks with few nonzeros per F_bk take the per-variable formula (W F_k W from the
    nonzeros, in buckets of widths 2^j; Thm 5.8's 24-row LMIs do not: the products cost more
    there): the Schur terms equal the dense path's to rounding, a variable list with a repeated
    variable, an identity coefficient and an absent variable included."""
    rng = np.random.default_rng(7)
    n, s, K = 40, 60, 14
    lists = [rng.choice(n, K, replace=False), rng.choice(n, K, replace=False)]
    lists.append(np.concatenate((lists[0][:-1], lists[0][:1])))        # a variable twice
    blocks = _very_sparse_blocks(rng, n, s, K, 5, lists)
    (sp,) = ipm._groups(blocks, n)
    assert sp.sparse and sp.nz is not None and len(sp.nz[0][0]) >= 2   # (two buckets at least)
    monkeypatch.setattr(ipm, "SPARSE_MIN_SIZE", 10 ** 6)
    (de,) = ipm._groups(blocks, n)
    Q = rng.normal(size=(len(blocks), s, s))
    M1, M2 = np.zeros((n, n)), np.zeros((n, n))
    sp.schur_into(Q, M1)
    de.schur_into(Q, M2)
    np.testing.assert_allclose(M1, M2, rtol=1e-12, atol=1e-12 * np.abs(M2).max())
    assert not ipm_sparse.per_variable_pays(np.full((3, 256), 10), 24, 256)   # Thm 5.8's: 10 nonzeros per F_bk


def test_per_variable_schur_gives_the_optimum_of_cvxopt():
    """min c'x over such blocks and a box: the same optimum as CVXOPT to 1e-6 relative."""
    rng = np.random.default_rng(8)
    n, s, K = 20, 60, 14
    blocks = _very_sparse_blocks(rng, n, s, K, 3, [rng.choice(n, K, replace=False) for _ in range(2)])
    assert ipm._groups(blocks, n)[0].nz is not None
    _assert_optimum_of_cvxopt_in_a_box(rng, blocks, n)


def test_options():
    blocks, c = _lambda_max_blocks([np.eye(2)])
    with pytest.raises(ValueError, match="unknown option.*'tolerance'"):
        ipm.solve_ipm(blocks, c, tolerance=1.0)
    res = ipm.solve_ipm(blocks, c, refinement=2, on_singular="rerun")     # CVXOPT's, without effect
    assert res.status == "optimal" and res.x[0] == pytest.approx(1.0, abs=1e-8)
    res = ipm.solve_ipm(blocks, c, maxiters=1)
    assert res.status == "failed" and res.iterations == 1 and "iteration limit" in res.raw_status


def _lyapunov_feasibility():
    """P > 0, A'P + PA < 0 for a stable 3 x 3 A, no objective: (problem, its blocks)."""
    A = np.array([[-1.0, 2.0, 0.0], [0.0, -2.0, 1.0], [0.5, 0.0, -3.0]])
    prob = LMIProblem("lyapunov feasibility")
    P = prob.sym("P", 3)
    prob.lmi("P > 0", "P", P, sense=">")
    prob.lmi("A'P + PA < 0", "lyap", [[A.T @ P + P @ A]], sense="<")
    return prob, prob._blocks()


def test_feasibility_problem_ends_at_a_point_that_meets_every_block():
    """No objective: the first iterate whose x meets every block (margins delta_b included) ends
    the run, fewer iterations than driving the duality gap to the tolerance."""
    prob, blocks = _lyapunov_feasibility()
    c = np.zeros(prob._nvar)
    res = ipm.solve_ipm(blocks, c)
    assert res.status == "optimal"
    assert all(np.linalg.eigvalsh(b.value(res.x))[-1] <= -b.delta for b in blocks)
    full = ipm.solve_ipm(blocks, np.full(c.size, 1e-12))       # a (negligible) objective: the full run
    assert full.status == "optimal" and res.iterations < full.iterations
    sol = prob.solve()
    assert sol.report.passed and sol.info.attempts[0][0] == "IPM"


def test_centring_that_never_meets_the_blocks_stops_after_the_limit(monkeypatch):
    """A feasibility run whose x never meets the blocks' margins (here: the check made to refuse
    every x; in the seed report, Step 4 of Algorithm 4.2 on the edge of feasibility) stops after
    CENTRING_STALL centring steps ("failed", the next attempt's), not at the iteration limit."""
    prob, blocks = _lyapunov_feasibility()
    ok = ipm.solve_ipm(blocks, np.zeros(prob._nvar))
    monkeypatch.setattr(ipm, "_meets", lambda groups, x: False)
    res = ipm.solve_ipm(blocks, np.zeros(prob._nvar))
    assert ok.status == "optimal" and res.status == "failed" and "centring stalled" in res.raw_status
    assert res.iterations == ok.iterations + ipm.CENTRING_STALL


def test_weak_infeasibility_is_left_to_cvxopt(monkeypatch):
    """Thm 4.1 at (a_d1, a_d2) = (1.6, 1.2) (Fig. 4.1): infeasible only in the limit (a solution
    would need terms ~1e11 times the data).  The IPM's dual points at infeasibility but its
    certificate's backward error is far above what the engine's check accepts: it is returned as a
    failure, the equilibrated IPM attempt is skipped, and CVXOPT's embedding certificate passes."""
    from tsfuzzy.controllers.lmi import InfeasibleDesign, robust_stabilize
    from tsfuzzy.controllers.lmi import solve as solve_mod
    from tsfuzzy.models.library import get_model
    traces, finish = [], solve_mod.finish

    def recording(prob, out, tr, *args, **kw):
        traces.append(list(tr.attempts))
        return finish(prob, out, tr, *args, **kw)

    monkeypatch.setattr(solve_mod, "finish", recording)
    with pytest.raises(InfeasibleDesign, match="Theorem 4.1"):
        robust_stabilize(get_model("lee4_4rule", ad1=1.6, ad2=1.2))
    attempts = [(a[0].split(" (")[0], a[1]) for a in traces[-1]]
    assert attempts[0][0] == "IPM" and attempts[0][1].startswith("failed: weak infeasibility certificate")
    assert attempts[1][0] == "IPM equilibrated" and attempts[1][1].startswith("skipped")
    assert attempts[2][0] == "CVXOPT" and "certificate verified" in attempts[2][1]
