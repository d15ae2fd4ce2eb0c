"""The output half of thesis eq. (2.29)-(2.34): [C Du Dw] and [dC dDu dDw] of eq. (1.1)/(2.4) by the LP
(2.17) over v = [x, u, w] (``identify_channel``) and their norm-bounded form M_y F N_y (eq. 2.35-2.40,
``ChannelNormBounded``), against a closed form."""
import itertools

import numpy as np
import pytest

from tsfuzzy.models.fuzzy import RuleBase
from tsfuzzy.models.identify import identify_channel, uniform_premise
from tsfuzzy.models.interval import bounds
from tsfuzzy.models.uncertainty import ChannelNormBounded


def test_output_channel_with_feed_through_and_disturbance_uncertainty():
    """y = (1 + g) x1 + 0.5 u + (0.3 + g) w, g in [-0.1, 0.1]: the exact interval model is C = [1, 0],
    dC = [0.1, 0], Du = 0.5, dDu = 0, Dw = 0.3, dDw = 0.1 in every rule (lambda = 0: the band is the
    function's), and M_y F N_y with F = +-1 spans exactly those intervals."""
    G = np.array(list(itertools.product(np.linspace(-1, 1, 7), np.linspace(-2, 2, 5), np.linspace(-1, 1, 5),
                                        np.linspace(-1, 1, 5))))
    X, U, W = G[:, :2], G[:, 2:3], G[:, 3:]

    def gy(v, p):
        (x1, x2, u, w), (g,) = v, p
        return (1 + g) * x1 + 0.5 * u + (0.3 + g) * w + 0.0 * x2

    lo, hi = bounds(gy, G.T, [(-0.1, 0.1)])
    rb = RuleBase((uniform_premise("x1", 0, -1.0, 1.0, 3),))
    out = identify_channel(rb, X, U, W, lo, hi)
    np.testing.assert_allclose(out["C"], np.tile([[[1.0, 0.0]]], (3, 1, 1)), atol=1e-7)
    np.testing.assert_allclose(out["Du"], 0.5, atol=1e-7)
    np.testing.assert_allclose(out["Dw"], 0.3, atol=1e-7)
    assert max(out["lam"]) == pytest.approx(0.0, abs=1e-7)
    unc = out["uncertainty"]
    assert isinstance(unc, ChannelNormBounded) and unc.split == (2, 1, 1)
    dC, dDu, dDw = unc.delta_matrices([1.0] * unc.n_terms)
    np.testing.assert_allclose(dC[:, 0], [[0.1, 0.0]] * 3, atol=1e-7)
    np.testing.assert_allclose(dDu, 0.0, atol=1e-7)
    np.testing.assert_allclose(dDw[:, 0, 0], 0.1, atol=1e-7)
    # every sample's output range is inside the identified interval model (training coverage)
    band = np.abs(X[:, :1]) * 0.1 + np.abs(W) * 0.1
    nominal = X[:, 0] + 0.5 * U[:, 0] + 0.3 * W[:, 0]
    assert np.all(nominal - band[:, 0] <= lo + 1e-9) and np.all(nominal + band[:, 0] >= hi - 1e-9)


def test_channel_uncertainty_shapes_are_checked():
    with pytest.raises(ValueError, match="does not add up"):
        ChannelNormBounded.from_interval_bounds(np.ones((2, 1, 3)), (1, 1, 2))
    with pytest.raises(ValueError, match="do not fit"):
        ChannelNormBounded((np.ones((2, 1, 1)),), (np.ones((2, 1, 2)),), (1, 1, 1))


def test_identify_output_fills_the_model_and_feeds_theorem_4_4():
    """``identify_output``: the same LP result put into the model's C, Du, Dw and output_uncertainty (exactly
    ``identify_channel``'s arrays), round-tripped through the file, and used by ``hinf_stabilize``: the
    identified band dC = 0.1, dDw = 0.1 raises the certified gamma above the nominal-output design's."""
    from tsfuzzy.controllers.lmi import hinf_stabilize
    from tsfuzzy.models.identify import identify_output
    from tsfuzzy.models.ts_model import TSModel

    G = np.array(list(itertools.product(np.linspace(-1, 1, 5), np.linspace(-2, 2, 3), np.linspace(-1, 1, 3),
                                        np.linspace(-1, 1, 3))))
    X, U, W = G[:, :2], G[:, 2:3], G[:, 3:]

    def gy(v, p):
        (x1, x2, u, w), (g,) = v, p
        return (1 + g) * x1 + 0.5 * u + (0.3 + g) * w + 0.0 * x2

    lo, hi = bounds(gy, G.T, [(-0.1, 0.1)])
    rb = RuleBase((uniform_premise("x1", 0, -1.0, 1.0, 3),))
    A = np.array([[[0.0, 1.0], [a, -1.0]] for a in (-1.0, -2.0, -1.5)])
    base = TSModel(name="plant", rule_base=rb, A=A, B=np.array([[[0.0], [1.0]]] * 3), D=np.array([[[0.0], [1.0]]] * 3))
    m = identify_output(base, X, U, W, lo, hi)
    out = identify_channel(rb, X, U, W, lo, hi)
    for k in ("C", "Du", "Dw"):
        np.testing.assert_array_equal(getattr(m, k), out[k])
    for a, b in zip(m.output_uncertainty.M + m.output_uncertainty.N, out["uncertainty"].M + out["uncertainty"].N):
        np.testing.assert_array_equal(a, b)
    assert m.meta["output_identification"]["lambda"] == [float(v) for v in out["lam"]]
    back = TSModel.from_dict(m.to_dict())
    np.testing.assert_array_equal(back.output_uncertainty.N[0], m.output_uncertainty.N[0])
    d = hinf_stabilize(back, gain_limits=(0.01, 10))
    d0 = hinf_stabilize(back.with_(output_uncertainty=None), gain_limits=(0.01, 10))
    assert d.verified and d.theorem.endswith("with the output channel of eq. 1.1/2.4")
    assert d.lyapunov["eps_y"].shape == (m.output_uncertainty.n_terms,)
    assert d.bound["value"] > d0.bound["value"] * 1.05
    with pytest.raises(ValueError, match="W must have 1 columns"):
        identify_output(base, X, U, np.zeros((len(X), 0)), lo, hi)
