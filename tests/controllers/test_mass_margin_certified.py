"""Certified mass margins with the mass box as norm-bounded uncertainty (controllers.margins,
Thm 4.1 with fixed gains: controllers.lmi.robust.robust_stability_of_gains).

Closed forms:
* scalar loop x' = x + (1/s) u, u = -20 x: stable iff s < 20; one input, so the one-term
  description B theta_c + sqrt(theta_r) B f sqrt(theta_r), |f| <= 1 spans exactly theta in
  [1/s, 1] and the S-procedure is lossless for one scalar uncertainty: the certified margin is 20;
* a two-state loop x' = [[0, 1], [a, 0]] x + [0; b/s] u with u = -[k1 k2] x is Hurwitz iff
  s < b k1 / a, but one Lyapunov function for the whole segment exists only up to the
  Shorten-Narendra bound (computed in the test), which both certificates reach.
Per body (from the plant's equations at the rule centres): the maps equal B_i / s for a common
scale, and B_i = [0; M(q_c; m)^-1] computed independently; a certified box leaves every sampled
member of it Hurwitz.
"""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.controllers.lmi.robust import robust_stability_of_gains
from tsfuzzy.controllers.margins import certified_mass_margin, mass_box_model, mass_box_stability, mass_scaled_matrices
from tsfuzzy.models.library import get_model
from tsfuzzy.models.plants.two_link import TwoLinkParams, mass_matrix
from tsfuzzy.models.printed.seed003 import K23 as SEED003_K23
from tsfuzzy.models.ts_model import TSModel


def _linear(A, B, plant="two_link"):
    return TSModel.linear(np.atleast_2d(A), np.atleast_2d(B), name="lin", meta={"plant": plant})


def test_scalar_loop_robust_mass_margin_is_exact():
    r = certified_mass_margin(_linear([[1.0]], [[1.0]]), np.array([[-20.0]]), theorem="robust", rel_tol=1e-4)
    assert r.value == pytest.approx(20.0, rel=2e-4) and r.value <= 20.0 <= r.bracket[1]
    # downwards (lighter): k/s only grows, certified to the search limit
    d = certified_mass_margin(_linear([[1.0]], [[1.0]]), np.array([[-20.0]]), theorem="robust", direction="down",
                              max_scale=100.0)
    assert d.bracket[1] is None and d.value == pytest.approx(1 / 64) and "search limit" in d.message


def _shorten_narendra(A1, A2) -> bool:
    """2x2 Hurwitz A1, A2 have a common quadratic Lyapunov function iff A1 A2 and A1 A2^-1 have no
    negative real eigenvalue (Shorten & Narendra 2003) -- for a segment of matrices affine in one
    parameter that is quadratic stability of the whole segment."""
    for X in (A1 @ A2, A1 @ np.linalg.inv(A2)):
        if any(abs(e.imag) < 1e-9 and e.real < 0 for e in np.linalg.eigvals(X)):
            return False
    return True


def test_two_state_loop_mass_margin_matches_the_common_lyapunov_closed_form():
    """x' = [[0, 1], [a, 0]] x + [0; b/s] u, u = -[k1 k2] x: Hurwitz iff s < b k1 / a = 5, but a
    common P for the segment theta in [1/s, 1] exists only up to s = 4 (the Shorten-Narendra
    condition; at s = 4, A(1) A(1/4) has the double eigenvalue -4).  Both certificates (the
    affine vertices and the one-term norm-bounded box, lossless for one scalar uncertainty) find it."""
    a, b, k1, k2 = 4.0, 2.0, 10.0, 3.0
    m = _linear([[0.0, 1.0], [a, 0.0]], [[0.0], [b]])
    K = -np.array([[k1, k2]])

    def A(theta):
        return m.A[0] + theta * m.B[0] @ K

    lo, hi = 1.0, 5.0                                    # the closed form by bisection on the criterion
    while hi - lo > 1e-9:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _shorten_narendra(A(1.0), A(1.0 / mid)) else (lo, mid)
    s_cqlf = lo
    assert s_cqlf == pytest.approx(4.0, abs=1e-6)
    assert np.linalg.eigvals(A(1 / 4.9)).real.max() < 0     # yet every member is Hurwitz up to 5
    r = certified_mass_margin(m, K, theorem="robust", rel_tol=3e-4)
    q = certified_mass_margin(m, K, theorem="quadratic", rel_tol=3e-4)
    print(f"\n2-state: Hurwitz up to 5, common P up to {s_cqlf:.6f}; robust {r.value:.5f}, quadratic {q.value:.5f}")
    for c in (r, q):
        assert c.value <= s_cqlf + 1e-9 and c.value == pytest.approx(s_cqlf, rel=6e-4)
    with pytest.raises(Exception):                      # just past it nothing is certified
        mass_box_stability(m, K, {"all": (1.0, 4.02)})


def test_mass_maps_follow_the_plant_equations():
    tl = get_model("two_link_9rule")
    A, B = mass_scaled_matrices(tl, {"link1": 1.7, "link2": 1.7})
    np.testing.assert_allclose(A, tl.A, atol=1e-12)
    np.testing.assert_allclose(B, tl.B / 1.7, atol=1e-12)
    from tsfuzzy.controllers.margins import _two_link_map
    A2, B2 = _two_link_map(tl)({"link1": 1.7, "link2": 1.7})     # the per-body formula at equal scales
    np.testing.assert_allclose(A2, tl.A, atol=1e-12)
    np.testing.assert_allclose(B2, tl.B / 1.7, atol=1e-12)
    A, B = mass_scaled_matrices(tl, {"link2": 2.0})
    for i, (q1, q2) in enumerate([(a, c) for a in (-np.pi / 2, 0, np.pi / 2) for c in (-np.pi / 2, 0, np.pi / 2)]):
        Minv = np.linalg.inv(mass_matrix((q1, q2), TwoLinkParams(m2=2.0)))
        np.testing.assert_allclose(B[i][[1, 3]], Minv, atol=1e-12)
        # gravity rows: row 1 loaded by m1 + m2 (x 3/2), row 2 by m2 (x 2)
        F0 = np.linalg.inv(tl.B[i][[1, 3]]) @ tl.A[i][[1, 3]]
        F = np.linalg.inv(Minv) @ A[i][[1, 3]]
        np.testing.assert_allclose(F[0, [0, 2]], 1.5 * F0[0, [0, 2]], atol=1e-9)
        np.testing.assert_allclose(F[1], 2.0 * F0[1], atol=1e-9)
    cp = get_model("cartpole_5rule")
    A, B = mass_scaled_matrices(cp, {"pole": 1.2})
    m, M, l = 2.5 * 1.2, 9.0, 0.5
    for i, c in enumerate([0.0, np.pi / 12, np.pi / 6, np.pi / 4, np.pi / 3]):
        den0 = 4 * l / 3 - 2.5 * l * np.cos(c) ** 2 / 11.5
        den = 4 * l / 3 - m * l * np.cos(c) ** 2 / (m + M)
        assert A[i, 1, 0] == pytest.approx(cp.A[i, 1, 0] * den0 / den, rel=1e-12)
        assert B[i, 1, 0] == pytest.approx(cp.B[i, 1, 0] * (11.5 / (m + M)) * den0 / den, rel=1e-12)


def test_per_body_box_certificate_holds_on_sampled_members():
    """Seed 003's K(23): the link-2 box [1, s] certified by Thm 4.1 (fixed gain) is Hurwitz at
    every sampled member (rules x scales), and its bound is below where a member fails."""
    tl = get_model("two_link_9rule")
    r = certified_mass_margin(tl, SEED003_K23, body="link2", theorem="robust", rel_tol=2e-2)
    print(f"\nK(23) link2: certified [1, {r.value:.4g}] ({r.message})")
    assert r.value == pytest.approx(2.81, rel=0.02)
    sol = mass_box_stability(tl, SEED003_K23, {"link2": (1.0, r.value)})
    P = np.linalg.inv(sol["Y"])
    for s in np.linspace(1.0, r.value, 7):
        A, B = mass_scaled_matrices(tl, {"link2": s})
        for i in range(tl.n_rules):
            Acl = A[i] + B[i] @ SEED003_K23
            assert np.linalg.eigvals(Acl).real.max() < 0
            assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl).max() < 0       # the certificate's V decreases
    box = mass_box_model(tl, {"link2": (1.0, 2.0)})
    assert box.norm_bounded.n_terms > 0 and box.meta["mass_box"] == {"link2": [1.0, 2.0]}


def test_nominal_cartpole_keeps_its_own_uncertainty_and_bad_input():
    cp = get_model("cartpole_5rule")
    K = np.array([[232.7, 64.5]])
    box = mass_box_model(cp, {"all": (1.0, 1.2)})
    assert box.norm_bounded.n_terms == cp.norm_bounded.n_terms + 1
    robust_stability_of_gains(cp, K)                          # the thesis model's own box, nominal masses
    with pytest.raises(ValueError, match="empty mass box"):
        mass_box_model(cp, {})
    with pytest.raises(ValueError, match="single point"):
        mass_box_model(cp, {"pole": (1.0, 1.0)})
    with pytest.raises(ValueError, match="no body"):
        mass_box_model(cp, {"link1": (1.0, 2.0)})
    with pytest.raises(ValueError, match="0 < lo <= hi"):
        mass_box_model(cp, {"pole": (2.0, 1.0)})
    with pytest.raises(ValueError, match="either 'all' or per-body"):
        mass_scaled_matrices(cp, {"all": 1.0, "pole": 2.0})
    with pytest.raises(ValueError, match="theorem='robust' for one body"):
        certified_mass_margin(cp, K, body="pole")
    with pytest.raises(ValueError, match="triangular sets"):
        mass_scaled_matrices(get_model("pendulum_2rule"), {"pole": 1.1})
    r = certified_mass_margin(_linear([[1.0]], [[1.0]]), np.array([[5.0]]), theorem="robust")
    assert r.value is None and r.bracket == (None, 1.0) and "nominal" in r.message
