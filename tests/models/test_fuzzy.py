"""T-S fuzzy core: memberships (thesis eq. 1.2/2.3), blending, validation, model files."""
import json
import math

import numpy as np
import pytest

from tsfuzzy.models.fuzzy import Premise, RuleBase, SectorWeight, Trapezoidal, Triangular
from tsfuzzy.models.library import MODELS, get_model
from tsfuzzy.models.ts_model import TSModel

PI = math.pi


def test_membership_values_by_hand():
    tri = Triangular(-1.0, 0.5, 2.0)
    assert tri(np.array([-1.0, -0.25, 0.5, 1.25, 2.0, 3.0])).tolist() == [0.0, 0.5, 1.0, 0.5, 0.0, 0.0]
    left = Triangular(None, -PI / 2, 0.0)      # Fig. 3.3 shoulder: holds 1 beyond -pi/2
    assert left(np.array([-3.0, -PI / 2, -PI / 4, 0.0])).tolist() == [1.0, 1.0, 0.5, 0.0]
    trap = Trapezoidal(0.0, 1.0, 2.0, 4.0)
    assert trap(np.array([-1, 0.5, 1.5, 3.0, 5.0])).tolist() == [0.0, 0.5, 1.0, 0.5, 0.0]
    right = Trapezoidal(0.0, 1.0, 2.0, None)
    assert right(np.array([10.0]))[0] == 1.0
    # buck converter weight N1 = (x1 - x1_min)/(x1_max - x1_min) (Sec. 2.5.2), edge value outside
    w = SectorWeight(0.0, 4.0)
    assert w(np.array([-1.0, 1.0, 4.0, 9.0])).tolist() == [0.0, 0.25, 1.0, 1.0]
    assert SectorWeight(0.0, 4.0, complement=True)(np.array([1.0]))[0] == 0.75
    for mf in (tri, left, trap, right, w):
        for z in (-3.0, -0.3, 0.7, 1.9, 3.5):
            assert mf.scalar(z) == pytest.approx(float(mf(np.array([z]))[0]), abs=1e-15)


def test_manipulator_memberships_hand_computed():
    m = get_model("two_link_9rule")
    x = np.array([0.3, 0.0, -1.0, 0.0])
    mu = m.memberships(x)
    z1 = {"zero": 1 - 0.3 / (PI / 2), "pos": 0.3 / (PI / 2)}
    z3 = {"neg": 1.0 / (PI / 2), "zero": 1 - 1.0 / (PI / 2)}
    expect = np.zeros(9)
    # rule index = 3 * (x1 set) + (x3 set), sets ordered neg, zero, pos
    for a, ka in ((1, "zero"), (2, "pos")):
        for b, kb in ((0, "neg"), (1, "zero")):
            expect[3 * a + b] = z1[ka] * z3[kb]
    np.testing.assert_allclose(mu, expect, atol=1e-15)
    assert mu[3] == pytest.approx(0.5150343519967760, abs=1e-15)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_memberships_are_a_partition_of_unity(name):
    m = get_model(name)
    rng = np.random.default_rng(1)
    lo = np.array([b[0] if np.isfinite(b[0]) else -3.0 for b in m.domain.state])
    hi = np.array([b[1] if np.isfinite(b[1]) else 3.0 for b in m.domain.state])
    X = rng.uniform(lo * 1.3, hi * 1.3, size=(500, m.n_states))  # also outside the domain
    mu = m.memberships(X)
    assert mu.shape == (500, m.n_rules)
    assert mu.min() >= 0.0
    np.testing.assert_allclose(mu.sum(axis=1), 1.0, atol=1e-14)
    fast = np.array([m.rule_base.memberships_one(x) for x in X[:50]])
    np.testing.assert_allclose(fast, mu[:50], atol=1e-15)


def test_blended_rhs_equals_sum_of_local_models():
    m = get_model("two_link_9rule")
    rng = np.random.default_rng(2)
    X = rng.uniform(-1.5, 1.5, size=(20, 4))
    U = rng.normal(size=(20, 2))
    got = m.rhs(X, U)
    for x, u, g in zip(X, U, got):
        mu = m.memberships(x)
        want = sum(mu[i] * (m.A[i] @ x + m.B[i] @ u) for i in range(9))
        np.testing.assert_allclose(g, want, atol=1e-12)


def test_sector_model_lee4_is_exact_inside_its_domain():
    """Sector nonlinearity reproduces eq. (4.30) exactly (nominal and uncertain parts)."""
    m = get_model("lee4_4rule")
    a, b = 0.8, 0.6
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-a, a, 200), rng.uniform(-2, 2, 200), rng.uniform(-b, b, 200),
                         rng.uniform(-2, 2, 200)])
    U = rng.normal(size=(200, 1))
    x1, x2, x3, x4 = X.T
    u = U[:, 0]
    exact = np.column_stack([x2 + np.sin(x3) + (x1 ** 2 + 1) * u, x1 + 2 * x2, x1 ** 2 * x2 + x1, np.sin(x3)])
    np.testing.assert_allclose(m.rhs(X, U), exact, atol=1e-12)
    d1, d2 = 0.3, -0.4
    exact_unc = exact + np.column_stack([d2 * np.sin(x3) + d1 * x1 ** 2 * u,
                                         0.5 * d1 * x1 + d1 * x2 + 0.75 * d1 * x3, d1 * x1 ** 2 * x2, d2 * np.sin(x3)])
    mu = m.memberships(X)
    Ath, Bth = m.parametric.at(m.A, m.B, [d1, d2])
    blended = np.einsum("kr,rij,kj->ki", mu, Ath, X) + np.einsum("kr,rij,kj->ki", mu, Bth, U)
    np.testing.assert_allclose(blended, exact_unc, atol=1e-12)


def test_model_file_round_trip_is_exact(tmp_path):
    for name in MODELS:
        m = get_model(name)
        path = m.save(tmp_path / f"{name}.json")
        back = TSModel.load(path)
        assert json.dumps(back.to_dict(), sort_keys=True) == json.dumps(m.to_dict(), sort_keys=True)
        for k in ("A", "B", "D", "C", "a0"):
            a, b = getattr(m, k), getattr(back, k)
            assert (a is None and b is None) or np.array_equal(a, b)
        x = np.full(m.n_states, 0.1)
        assert np.array_equal(back.memberships(x), m.memberships(x))


def _one_rule(**kw):
    rb = RuleBase((Premise("x1", 0, {"all": Triangular(None, 0.0, None)}),))
    base = dict(name="t", rule_base=rb, A=[np.zeros((2, 2))], B=[np.zeros((2, 1))])
    base.update(kw)
    return TSModel(**base)


def test_bad_models_raise_specific_errors():
    with pytest.raises(ValueError, match="rule 1: A must be square"):
        _one_rule(A=[np.zeros((2, 3))])
    with pytest.raises(ValueError, match="rule 1: B has shape"):
        _one_rule(B=[np.zeros((3, 1))])
    two = RuleBase((Premise("x1", 0, {"a": Triangular(None, 0, 1), "b": Triangular(0, 1, None)}),))
    with pytest.raises(ValueError, match="rule 2: B has shape"):
        TSModel("t", two, A=[np.eye(2), np.eye(2)], B=[np.zeros((2, 1)), np.zeros((2, 2))])
    with pytest.raises(ValueError, match=r"rule 2: A has a non-finite entry at \[1, 0\]"):
        TSModel("t", two, A=[np.eye(2), np.array([[0, 1], [np.nan, 0]])], B=[np.zeros((2, 1))] * 2)
    with pytest.raises(ValueError, match="A: got 1 matrices for 2 rules"):
        TSModel("t", two, A=[np.eye(2)], B=[np.zeros((2, 1))] * 2)
    with pytest.raises(ValueError, match="at least one rule"):
        RuleBase((Premise("x1", 0, {"a": Triangular(None, 0, None)}),), rules=())
    with pytest.raises(ValueError, match="A: got 0 matrices for 1 rules"):
        _one_rule(A=[])
    with pytest.raises(ValueError, match="has no set"):
        RuleBase((Premise("x1", 0, {"a": Triangular(None, 0, None)}),), rules=({"x1": "b"},))
    with pytest.raises(ValueError, match="reads state 5"):
        TSModel("t", RuleBase((Premise("x", 5, {"a": Triangular(None, 0, None)}),)), A=[np.eye(2)],
                B=[np.zeros((2, 1))])
    with pytest.raises(ValueError, match="left < center < right"):
        Triangular(1.0, 0.0, 2.0)
    with pytest.raises(ValueError, match="unknown transform"):
        Premise("x", 0, {"a": Triangular(None, 0, None)}, transform="tanh")
    with pytest.raises(ValueError, match="not a T-S model file"):
        TSModel.from_dict({"format": "other"})


def test_no_rule_fires_is_an_error_not_a_nan():
    rb = RuleBase((Premise("x1", 0, {"a": Triangular(-1, 0, 1)}),))
    with pytest.raises(ValueError, match="no rule fires"):
        rb.memberships(np.array([[5.0, 0.0]]))


def test_coactive_pairs_of_the_3x3_grid():
    rb = get_model("two_link_9rule").rule_base
    pairs = rb.coactive_pairs()
    # king-move neighbours on a 3 x 3 grid: 12 orthogonal + 8 diagonal
    assert len(pairs) == 20
    assert (0, 8) not in pairs and (0, 4) in pairs and (3, 5) not in pairs


# ----------------------------------------------------------------- issue 21, items 8, 9, 12
def test_duplicate_rules_are_refused_naming_both():
    """Two rules on the same sets would weigh that region double in mu (eq. 2.3): 2 rules over 1
    set give mu = (1/2, 1/2) where the rule base means one rule; refused, both rules named."""
    p = Premise("x1", 0, {"a": Triangular(None, 0.0, 1.0), "b": Triangular(0.0, 1.0, None)})
    q = Premise("x2", 1, {"c": Triangular(None, 0.0, 1.0), "d": Triangular(0.0, 1.0, None)})
    with pytest.raises(ValueError, match=r"rules 1 and 3 have the same antecedent \(IF x1 is a\)"):
        RuleBase((p,), ({"x1": "a"}, {"x1": "b"}, {"x1": "a"}))
    with pytest.raises(ValueError, match=r"rules 2 and 4 have the same antecedent \(IF x1 is b and x2 is d\)"):
        RuleBase((p, q), ({"x1": "a", "x2": "c"}, {"x2": "d", "x1": "b"}, {"x1": "a", "x2": "d"},
                          {"x1": "b", "x2": "d"}))     # the same rule with its premises in another order
    d = get_model("pendulum_2rule").to_dict()        # in a model file: the file is named
    d["rule_base"]["rules"].append(d["rule_base"]["rules"][0])
    d["A"].append(d["A"][1])
    d["B"].append(d["B"][1])
    with pytest.raises(ValueError, match="rules 1 and 3 have the same antecedent"):
        TSModel.from_dict(d)


def test_a_ragged_matrix_in_a_model_file_names_the_field_and_where(tmp_path):
    d = get_model("pendulum_2rule").to_dict()
    d["A"][1][1] = [1.0]                               # rule 2's second row has one entry
    path = tmp_path / "ragged.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=rf"model file '{path}': A is not a rectangular array of numbers: "
                                         r"A\[1\]\[1\] has 1 entries, A\[1\]\[0\] has 2 entries$"):
        TSModel.load(path)
    d["A"][1][1] = [1.0, "x"]
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="A is not a rectangular array of numbers: could not convert string"):
        TSModel.load(path)


def test_deeply_nested_json_is_one_clear_error(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100000 + "]" * 100000)
    with pytest.raises(ValueError, match=rf"model file '{path}' is nested too deeply to read"):
        TSModel.load(path)
