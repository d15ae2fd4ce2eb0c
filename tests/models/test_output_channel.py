"""The output channel of thesis eq. (1.1)/(2.4) as a ``TSModel`` field: y = (C_i + dC_i) x + (Du_i + dDu_i) u
+ (Dw_i + dDw_i) w with [dC dDu dDw] = M_y F_y N_y (``Du``, ``Dw``, ``output_uncertainty``): validated with
errors naming the value, written to the model file only when set (every other model's file and fingerprint
unchanged), round-tripped exactly, and its nominal output y evaluated."""
import json

import numpy as np
import pytest

from tsfuzzy.controllers.lmi.result import model_fingerprint
from tsfuzzy.models.fuzzy import RuleBase
from tsfuzzy.models.identify import uniform_premise
from tsfuzzy.models.library import MODELS, get_model
from tsfuzzy.models.ts_model import TSModel, dumps_json
from tsfuzzy.models.uncertainty import ChannelNormBounded

#: the keys a model file had before the output channel existed (README "Model files")
FILE_KEYS = {"format", "name", "source", "notes", "state_names", "input_names", "rule_base", "A", "B", "D", "C",
             "a0", "E", "uncertainty", "domain", "meta"}


def two_rule(**kw) -> TSModel:
    """2 rules, n = 2 states, m = 1 input, nw = 1 disturbance, q = 2 outputs."""
    rb = RuleBase((uniform_premise("x1", 0, -1.0, 1.0, 2),))
    A = np.array([[[0.0, 1.0], [1.0, -0.5]], [[0.0, 1.0], [-0.5, -0.5]]])
    B = np.array([[[0.0], [1.0]], [[0.0], [0.8]]])
    D = np.array([[[1.0], [0.0]]] * 2)
    C = np.array([[[1.0, 0.0], [0.0, 0.5]]] * 2)
    return TSModel(name="two_rule", rule_base=rb, A=A, B=B, D=D, C=C, **kw)


def channel(r=2, q=2, split=(2, 1, 1)) -> ChannelNormBounded:
    T = np.zeros((r, q, sum(split)))
    T[:, 0, 0] = [0.3, 0.2][:r]          # dC[0, 0]
    T[:, q - 1, 2] = 0.1                  # dDu[1, 0]
    if split[2]:
        T[:, 0, 3] = 0.05                 # dDw[0, 0]
    return ChannelNormBounded.from_interval_bounds(T, split)


def full() -> TSModel:
    return two_rule(Du=np.array([[[0.0], [0.3]], [[0.0], [0.4]]]), Dw=np.array([[[0.2], [0.0]]] * 2),
                    output_uncertainty=channel())


def test_round_trip_through_dict_json_and_file(tmp_path):
    m = full()
    d = m.to_dict()
    assert set(d) == FILE_KEYS | {"Du", "Dw"} and set(d["uncertainty"]) == {"norm_bounded", "parametric", "output"}
    back = TSModel.from_dict(json.loads(dumps_json(d)))
    loaded = TSModel.load(m.save(tmp_path / "m.json"))
    for other in (back, loaded):
        for k in ("A", "B", "C", "D", "Du", "Dw"):
            np.testing.assert_array_equal(getattr(other, k), getattr(m, k))
        ou = other.output_uncertainty
        assert ou.split == (2, 1, 1) and ou.n_terms == m.output_uncertainty.n_terms == 3
        for a, b in zip(ou.M + ou.N, m.output_uncertainty.M + m.output_uncertainty.N):
            np.testing.assert_array_equal(a, b)
        assert model_fingerprint(other) == model_fingerprint(m)
    # M_y F N_y with F = +-1 spans exactly the intervals it was built from (eq. 2.35-2.40)
    dC, dDu, dDw = loaded.output_uncertainty.delta_matrices([1.0, 1.0, 1.0])
    np.testing.assert_allclose(dC[:, 0, 0], [0.3, 0.2])
    np.testing.assert_allclose(dDu[:, 1, 0], 0.1)
    np.testing.assert_allclose(dDw[:, 0, 0], 0.05)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_models_without_the_output_channel_keep_their_files_and_fingerprints(name):
    """Default None: no new key is written, so every existing model file, fingerprint and design hash stays
    as it was; setting the fields and clearing them again gives the same fingerprint back."""
    m = get_model(name)
    d = m.to_dict()
    assert not m.has_output_channel
    assert set(d) - {"operating_point"} == FILE_KEYS and set(d["uncertainty"]) == {"norm_bounded", "parametric"}
    if m.C is not None and m.E is None:
        r, q = m.n_rules, m.C.shape[1]
        withy = m.with_(Du=np.zeros((r, q, m.n_inputs)))
        assert model_fingerprint(withy) != model_fingerprint(m)
        assert model_fingerprint(withy.with_(Du=None)) == model_fingerprint(m)


def test_nominal_output_is_C_x_plus_Du_u_plus_Dw_w():
    m = full()
    rng = np.random.default_rng(1)
    X, U, W = rng.uniform(-1, 1, (7, 2)), rng.uniform(-1, 1, (7, 1)), rng.uniform(-1, 1, (7, 1))
    mu = m.memberships(X)
    want = np.stack([sum(mu[k, i] * (m.C[i] @ X[k] + m.Du[i] @ U[k] + m.Dw[i] @ W[k]) for i in range(2))
                     for k in range(7)])
    np.testing.assert_allclose(m.output(X, U, W), want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(m.output(X[0], U[0], W[0]), want[0], rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(two_rule().output(X, U), X @ m.C[0].T, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("kw, message", [
    ({"Du": np.zeros((2, 1, 2))}, r"rule 1: Du has shape \(1, 2\), expected \(2, 1\)"),
    ({"Du": np.zeros((3, 2, 1))}, r"Du: got 3 matrices for 2 rules"),
    ({"Dw": np.zeros((2, 2, 3))}, r"rule 1: Dw has shape \(2, 3\), expected \(2, 1\)"),
    ({"Dw": np.full((2, 2, 1), np.nan)}, r"rule 1: Dw has a non-finite entry at \[0, 0\]"),
    ({"output_uncertainty": channel(q=1)}, r"output uncertainty is for 2 rules, 1 outputs .* the model has 2 rules, "
                                           r"2 outputs"),
    ({"output_uncertainty": channel(split=(2, 1, 0))}, r"columns \(n, m, nw\) = \(2, 1, 0\)"),
    ({"output_uncertainty": channel(r=1)}, r"output uncertainty is for 1 rules"),
    ({"output_uncertainty": np.zeros((2, 2, 4))}, r"must be a models.uncertainty.ChannelNormBounded, got ndarray"),
])
def test_bad_output_channel_is_refused_naming_the_value(kw, message):
    with pytest.raises(ValueError, match=message):
        two_rule(**kw)


def test_output_channel_needs_C_and_Dw_needs_D():
    m = two_rule()
    with pytest.raises(ValueError, match="Du is part of the output .* no output matrices C_i"):
        m.with_(C=None, Du=np.zeros((2, 2, 1)))
    with pytest.raises(ValueError, match="output_uncertainty is part of the output"):
        m.with_(C=None, output_uncertainty=channel())
    with pytest.raises(ValueError, match="Dw .* needs the disturbance matrices D_i"):
        m.with_(D=None, Dw=np.zeros((2, 2, 1)))
    with pytest.raises(ValueError, match=r"split must be \(n, m, nw\)"):
        ChannelNormBounded((np.ones((2, 2, 1)),), (np.ones((2, 1, 4)),), (2, 2))


def test_malformed_output_channel_in_a_file_is_one_clear_error(tmp_path):
    d = full().to_dict()
    d["Du"][0] = [[0.0], [0.3, 1.0]]
    p = tmp_path / "bad.json"
    p.write_text(dumps_json(d))
    with pytest.raises(ValueError, match=r"Du is not a rectangular array of numbers: Du\[0\]\[1\] has 2 entries"):
        TSModel.load(p)
    d = full().to_dict()
    del d["uncertainty"]["output"]["split"]
    p.write_text(dumps_json(d))
    with pytest.raises(ValueError, match=r"column split \[n, m, nw\] as a list of integers, got None"):
        TSModel.load(p)
    d["uncertainty"]["output"]["split"] = [2, 1.5, 1]
    p.write_text(dumps_json(d))
    with pytest.raises(ValueError, match=r"got \[2, 1.5, 1\]"):
        TSModel.load(p)


def test_linear_model_takes_the_output_channel():
    s = np.sqrt(0.5)
    dy = ChannelNormBounded((np.full((1, 1, 1), s),), (np.array([[[s, 0.0, 0.0]]]),), (1, 1, 1))
    m = TSModel.linear([[-1.0]], [[1.0]], C=[[1.0]], D=[[1.0]], Du=[[0.5]], Dw=[[0.1]], output_uncertainty=dy)
    assert m.Du.shape == (1, 1, 1) and m.Dw.shape == (1, 1, 1) and m.output_uncertainty is dy
    np.testing.assert_allclose(m.output(np.array([2.0]), np.array([1.0]), np.array([3.0])), [2.0 + 0.5 + 0.3])


def state_channel(r=2, n=2, split=(2, 1, 1)) -> ChannelNormBounded:
    T = np.zeros((r, n, sum(split)))
    T[:, n - 1, 0] = [0.2, 0.1][:r]       # dA[1, 0]
    if split[2]:
        T[:, 0, split[0] + split[1]] = 0.3    # dB_w[0, 0]
    return ChannelNormBounded.from_interval_bounds(T, split)


def test_state_channel_uncertainty_field_round_trips_and_is_validated(tmp_path):
    """[dA dB dB_w] = M F N (eq. 1.1/2.4, the dB_w that NormBounded has no slot for): written under
    "uncertainty": {"state_channel": ...} only when set, read back exactly, spans the intervals it was built from,
    and a wrong size is a ValueError naming it."""
    m = two_rule(state_channel_uncertainty=state_channel())
    d = m.to_dict()
    assert set(d) == FILE_KEYS and set(d["uncertainty"]) == {"norm_bounded", "parametric", "state_channel"}
    back = TSModel.load(m.save(tmp_path / "s.json"))
    for a, b in zip(back.state_channel_uncertainty.M + back.state_channel_uncertainty.N,
                    m.state_channel_uncertainty.M + m.state_channel_uncertainty.N):
        np.testing.assert_array_equal(a, b)
    assert model_fingerprint(back) == model_fingerprint(m) != model_fingerprint(two_rule())
    assert model_fingerprint(m.with_(state_channel_uncertainty=None)) == model_fingerprint(two_rule())
    dA, dB, dBw = back.state_channel_uncertainty.delta_matrices([1.0, 1.0])
    np.testing.assert_allclose(dA[:, 1, 0], [0.2, 0.1])
    np.testing.assert_allclose(dB, 0.0)
    np.testing.assert_allclose(dBw[:, 0, 0], 0.3)
    with pytest.raises(ValueError, match=r"state-channel uncertainty is for 2 rules, 1 rows .* 2 states"):
        two_rule(state_channel_uncertainty=state_channel(n=1))
    with pytest.raises(ValueError, match=r"state-channel uncertainty is for 1 rules"):
        two_rule(state_channel_uncertainty=state_channel(r=1))
    with pytest.raises(ValueError, match=r"\(n, m, nw\) = \(2, 1, 0\)"):
        two_rule(state_channel_uncertainty=state_channel(split=(2, 1, 0)))
    with pytest.raises(ValueError, match="state_channel_uncertainty must be a models.uncertainty.ChannelNormBounded"):
        two_rule(state_channel_uncertainty=np.zeros((2, 2, 4)))
