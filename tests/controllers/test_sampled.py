"""The control period as a design input (controllers/sampled.py): the exact zero-order-hold
discretization of the frozen loops (necessary) and the sampled-data Lyapunov-Krasovskii
certificate (sufficient), against closed forms, a characteristic polynomial and simulations."""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tsfuzzy.controllers import sampled
from tsfuzzy.controllers.sampled import (
    control_period_hypothesis,
    frozen_loops,
    sampled_data_certificate,
    zoh_check,
    zoh_max_delay,
    zoh_max_period,
    zoh_spectral_radius,
)
from tsfuzzy.controllers.stepsize import check_integrator_step
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel


def _scalar(a, b, k):
    return TSModel.linear(np.array([[a]]), np.array([[b]])), {"K": np.array([[[-k]]])}


def _zoh_closed_form(a, b, k, h):
    """x_{k+1} = (e^{ah} - (e^{ah} - 1) b k / a) x_k (the limit b k h at a = 0)."""
    return math.exp(a * h) - (math.expm1(a * h) / a if a else h) * b * k


def _exact_period(a, b, k):
    """Largest h with |e^{ah} - (e^{ah} - 1) b k / a| < 1 for b k > |a|: the factor passes through -1 at
    h = ln((bk + a) / (bk - a)) / a (2 / (b k) at a = 0)."""
    return 2.0 / (b * k) if a == 0 else math.log((b * k + a) / (b * k - a)) / a


@pytest.mark.parametrize("a,b,k", [(1.0, 1.0, 3.0), (1.0, 2.0, 0.75), (-1.0, 1.0, 3.0), (0.0, 1.0, 2.0),
                                   (50.0, 1.0, 150.0)])
def test_scalar_zoh_bound_is_the_closed_form(a, b, k):
    m, g = _scalar(a, b, k)
    exact = _exact_period(a, b, k)
    for h in (0.1 * exact, 0.7 * exact, 1.3 * exact):
        assert zoh_spectral_radius(m, g, "regulation", h)["spectral_radius"] == pytest.approx(
            abs(_zoh_closed_form(a, b, k, h)), rel=1e-11, abs=1e-13)
    found = zoh_max_period(m, g)
    assert abs(found["max_period"] - exact) <= 1e-6 * exact
    assert found["bracket"][0] <= exact <= found["bracket"][1] * (1 + 1e-12)
    assert zoh_check(m, g, "regulation", 0.99 * exact, search=False)["stable"]
    assert not zoh_check(m, g, "regulation", 1.01 * exact, search=False)["stable"]


def test_scalar_with_stable_plant_and_small_gain_is_stable_at_every_period():
    m, g = _scalar(-2.0, 1.0, 0.5)        # factor 1.25 e^{-2h} - 0.25 lies in (-0.25, 1) for all h > 0
    assert zoh_max_period(m, g)["max_period"] == math.inf


def test_scalar_certified_period_is_below_the_exact_one_within_the_stated_factor():
    """x' = x + u, u = -3 x: exact ln 2 = 0.6931 s; the certificate (Wirtinger sawtooth term) reaches
    0.540 s, 0.78 of it (measured 0.7795); without the sawtooth term (the plain interval-delay
    functional) 0.395 s, 0.57 of it."""
    m, g = _scalar(1.0, 1.0, 3.0)
    exact = math.log(2.0)
    c = sampled_data_certificate(m, g, "regulation", 0.1, max_delay=False, rel_tol=1e-3)
    assert c.certified and c.margin > 0 and c.report.passed
    assert c.necessary_period == pytest.approx(exact, rel=1e-6)
    assert 0.77 * exact <= c.max_period <= exact
    plain = sampled_data_certificate(m, g, "regulation", 0.1, sawtooth=False, max_delay=False, rel_tol=1e-3)
    assert 0.55 * exact <= plain.max_period < 0.6 * exact < c.max_period
    # time-scale invariance: x' = 50 x + u, u = -150 x is the same loop 50 times faster
    fast = sampled_data_certificate(*_scalar(50.0, 1.0, 150.0), "regulation", 0.002, max_delay=False, rel_tol=1e-3)
    assert fast.max_period * 50 == pytest.approx(c.max_period, rel=3e-3)
    above = sampled_data_certificate(m, g, "regulation", 0.7, max_period=False, max_delay=False)
    assert not above.certified and "frozen-loop bound" in above.outcome


def test_fridman_example_exact_and_certified_periods():
    """Fridman, Seuret, Richard (2004), Example: x' = [[0, 1], [0, -0.1]] x + [0; 0.1] u,
    u = -[3.75, 11.5] x(t_k).  Exact bound (discretization) 1.729 as printed; their functional
    certifies 0.869; ours 1.415 (the sawtooth term; 1.043 without it)."""
    m = TSModel.linear(np.array([[0.0, 1.0], [0.0, -0.1]]), np.array([[0.0], [0.1]]))
    g = {"K": -np.array([[[3.75, 11.5]]])}
    assert zoh_max_period(m, g)["max_period"] == pytest.approx(1.729, abs=5e-4)
    c = sampled_data_certificate(m, g, "regulation", 0.5, max_delay=False, rel_tol=1e-3)
    assert c.certified
    assert 0.869 < c.max_period <= c.necessary_period
    assert c.max_period == pytest.approx(1.415, rel=5e-3)


def _delay_polynomial_radius(a, b, k, h, tau):
    """x_{k+1} = phi x_k - k g0 x_{k-d} - k g1 x_{k-d-1}: roots of z^{d+2} - phi z^{d+1} + k g0 z + k g1."""
    d = int(math.floor(tau / h + 1e-12))
    th = tau - d * h
    phi = math.exp(a * h)
    g0 = math.expm1(a * (h - th)) * b / a
    g1 = math.exp(a * (h - th)) * math.expm1(a * th) * b / a
    c = np.zeros(d + 3)
    c[0], c[1] = 1.0, -phi
    c[d + 1] += k * g0
    c[d + 2] += k * g1
    return float(np.abs(np.roots(c)).max())


def test_delay_lifting_matches_the_characteristic_polynomial_and_certificate_stays_below():
    a, b, k, h = 1.0, 1.0, 3.0, 0.1
    m, g = _scalar(a, b, k)
    for tau in (0.03, 0.1, 0.25, 0.0):
        got = zoh_spectral_radius(m, g, "regulation", h, tau)["spectral_radius"]
        assert got == pytest.approx(_delay_polynomial_radius(a, b, k, h, tau), rel=1e-9)
    nec = zoh_max_delay(m, g, "regulation", h)
    t = nec["max_delay"]
    assert _delay_polynomial_radius(a, b, k, h, t * (1 - 1e-6)) < 1
    assert _delay_polynomial_radius(a, b, k, h, t * (1 + 1e-6)) > 1
    c = sampled_data_certificate(m, g, "regulation", h, 0.05, rel_tol=1e-2)
    assert c.certified
    assert 0.6 * t <= c.max_delay <= t                        # measured 0.326 of 0.386 s (0.85)
    assert c.necessary_period == pytest.approx(zoh_max_period(m, g, tau=0.05)["max_period"])
    assert c.max_period <= c.necessary_period


def _simulate_hold(A, B, K, h, x0, periods, tau=0.0):
    """Integrate x' = A x + B u (RK45, tight tolerances) where the input computed from the sample
    x(kh) is applied from kh + tau until the next one is (zero before the first); x at the samples."""
    x = np.asarray(x0, float)
    xs, queue, u = [x], [], np.zeros(B.shape[1])
    for k in range(periods):
        queue.append((k * h + tau, K @ x))
        t = k * h
        for t_next in sorted({a for a, _ in queue if t <= a < (k + 1) * h} | {(k + 1) * h}):
            while queue and queue[0][0] <= t + 1e-12 * h:
                u = queue.pop(0)[1]
            if t_next > t:
                x = solve_ivp(lambda s, y: A @ y + B @ u, (t, t_next), x, rtol=1e-11, atol=1e-14).y[:, -1]
            t = t_next
        xs.append(x)
    return np.array(xs)


@pytest.fixture(scope="module")
def fast_cartpole():
    """stabilize(cartpole_5rule, robust=False, decay_rate=9): fastest mode 28.3 1/s, so the
    integrator rule resolves a 50 ms step, while a frozen 50 ms zero-order-hold loop is unstable."""
    from tsfuzzy.controllers.lmi import stabilize
    m = get_model("cartpole_5rule")
    return m, stabilize(m, robust=False, decay_rate=9.0)


def test_integrator_rule_resolves_a_50ms_step_that_the_zero_order_hold_does_not(fast_cartpole):
    m, d = fast_cartpole
    rep = check_integrator_step(m, d.gains, 0.05)
    assert rep["resolved"] and "controllers.sampled" in rep["covers"]
    z = zoh_check(m, d.gains, "regulation", 0.05, robust=False)
    assert not z["stable"] and z["spectral_radius"] > 1.05            # measured 1.079, rules (1, 5)
    assert z["max_period"] < 0.05 < z["max_period_diagonal"]           # 48.5 ms; diagonal 65.8 ms


def test_cartpole_frozen_loops_against_a_simulation_of_the_sampled_loop(fast_cartpole):
    m, d = fast_cartpole
    K = d.gains["K"]
    for pairs in ("all", "diagonal"):
        nec = zoh_max_period(m, d.gains, robust=False, pairs=pairs)
        i, j = (r - 1 for r in nec["worst"]["rules"])
        A, B = m.A[i], m.B[i]
        for f, grows in ((0.97, False), (1.03, True)):
            h = f * nec["max_period"]
            rho = zoh_spectral_radius(m, d.gains, "regulation", h, robust=False, pairs=pairs)["spectral_radius"]
            assert (rho > 1) == grows
            x0, N = np.array([0.1, 0.0]), 150
            xs = _simulate_hold(A, B, K[j], h, x0, N)
            F = sampled.zoh_loop_matrix(A, B, K[j], h)      # the exact discretization, z = (x, u_{k-1})
            z0 = np.concatenate([x0, np.zeros(1)])
            exact = [(np.linalg.matrix_power(F, k) @ z0)[:2] for k in range(N + 1)]
            assert np.allclose(xs, exact, rtol=1e-6, atol=1e-9 * np.abs(xs).max())
            growth = np.linalg.norm(xs[-1]) / np.linalg.norm(x0)
            assert (growth > 1) == grows and (growth > 10 or growth < 0.1)


def test_delayed_hold_of_a_frozen_cartpole_loop_against_a_simulation(fast_cartpole):
    """The worst frozen pair (1, 5) at h = 55 ms (above its 48.5 ms bound without delay): unstable
    without delay, stable with a 5 ms delay (radius 1.353 and 0.613), a case where the lifted delay
    matters; the lifting is checked against a simulation for tau = 5 ms (d = 0) and 60 ms (d = 1)."""
    m, d = fast_cartpole
    A, B, K = m.A[0], m.B[0], d.gains["K"][4]
    h, x0, N = 0.055, np.array([0.1, 0.0]), 60
    radius = {}
    for tau in (0.0, 0.005, 0.06):
        F = sampled.zoh_loop_matrix(A, B, K, h, tau)
        radius[tau] = np.abs(np.linalg.eigvals(F)).max()
        z0 = np.concatenate([x0, np.zeros(F.shape[0] - 2)])
        exact = np.array([(np.linalg.matrix_power(F, k) @ z0)[:2] for k in range(N + 1)])
        xs = _simulate_hold(A, B, K, h, x0, N, tau)
        assert np.allclose(xs, exact, rtol=1e-6, atol=1e-8 * np.abs(xs).max())
    assert radius[0.0] == pytest.approx(1.353, abs=1e-3) and radius[0.005] == pytest.approx(0.613, abs=1e-3)


def test_cartpole_certified_period_and_delay(fast_cartpole):
    """Measured: necessary 48.5 ms (frozen pair (1, 5)), certified 38.0 ms (0.78 of it); at h = 20 ms
    the certified delay is 11.6 ms of a necessary 22.9 ms."""
    m, d = fast_cartpole
    c = sampled_data_certificate(m, d.gains, "regulation", 0.02, robust=False, rel_tol=2e-2)
    assert c.certified and not c.robust
    assert 0.7 * c.necessary_period <= c.max_period <= c.necessary_period
    nd = zoh_max_delay(m, d.gains, "regulation", 0.02, robust=False)["max_delay"]
    assert 0.4 * nd <= c.max_delay <= nd
    # the T-S loop itself (memberships at the sample, as the PDC computes them) at the certified period
    h, K = c.max_period, d.gains["K"]
    x = np.array([0.5, 0.0])
    for _ in range(int(3.0 / h)):
        mu = m.memberships(x)
        u = np.einsum("j,jmn,n->m", mu, K, x)
        x = solve_ivp(lambda t, y: m.rhs(y, u), (0.0, h), x, rtol=1e-9, atol=1e-12).y[:, -1]
    assert np.linalg.norm(x) < 1e-3 * 0.5


def test_norm_bounded_rows_of_the_certificate(fast_cartpole):
    """The same gains on the uncertain cart-pole (Table 2.1 interval bounds): the frozen loops at
    the interval-box vertices cross at 43.1 ms (48.5 ms nominal); the S-procedure certificate holds
    at 30 ms, not at 36 ms, which the nominal one certifies (measured: robust 33.4 ms, nominal 38.0)."""
    m, d = fast_cartpole
    c30 = sampled_data_certificate(m, d.gains, "regulation", 0.030, max_period=False, max_delay=False)
    assert c30.robust and c30.certified and "eps_5_3" in c30.lyapunov
    assert c30.necessary_period == pytest.approx(0.04315, abs=1e-5)
    assert not sampled_data_certificate(m, d.gains, "regulation", 0.036, max_period=False, max_delay=False).certified
    assert sampled_data_certificate(m, d.gains, "regulation", 0.036, robust=False, max_period=False,
                                    max_delay=False).certified


def test_robust_cartpole_design_has_an_unstable_uncertain_off_diagonal_pair():
    """stabilize(cartpole_5rule) (robust, Thm 4.1 rows, symmetric relaxation) leaves the frozen loop
    plant rule 5 at its upper interval vertex with controller rule 2 unstable in continuous time, so
    the all-pairs certificate (memberships of the gain at the sample) certifies no period."""
    from tsfuzzy.controllers.lmi import stabilize
    m = get_model("cartpole_5rule")
    d = stabilize(m)
    A, B, K, labels = frozen_loops(m, d.gains, robust=True)
    assert len(labels) == 25 * 9                                   # 3 scalar terms: Delta = 0 and 8 sign vertices
    nec = zoh_max_period(m, d.gains)
    assert nec["max_period"] == 0.0
    nb = m.norm_bounded
    dA, dB = nb.delta_matrices([np.eye(1)] * nb.n_terms)
    ev = np.linalg.eigvals(m.A[4] + dA[4] + (m.B[4] + dB[4]) @ d.gains["K"][1])
    assert ev.real.max() > 0.1                                     # independent: a21 + b21 k21 = +0.42
    assert zoh_check(m, d.gains, "regulation", 1e-3)["diagonal_stable"]
    cert = sampled_data_certificate(m, d.gains, "regulation", 1e-3, max_delay=False)
    assert not cert.certified and cert.max_period == 0.0
    msg = control_period_hypothesis(d, 1e-3)
    assert msg.startswith("control period 1 ms: the sampled-data certificate") and "certifies no period" in msg


def test_control_period_hypothesis_is_cached_and_names_the_periods(fast_cartpole, monkeypatch):
    m, d = fast_cartpole
    sampled._CACHE.clear()
    calls = []
    orig = sampled._certify
    monkeypatch.setattr(sampled, "_certify", lambda *a: calls.append(a[2]) or orig(*a))
    assert control_period_hypothesis(d, 0.01) is None
    n = len(calls)
    assert 5 <= n <= 20
    msg = control_period_hypothesis(d, 0.05)
    assert len(calls) == n                                          # cached: no new LMI solve
    assert msg.startswith("control period 50 ms exceeds the certified sampled-data period 3")
    assert msg.endswith("a frozen sampled loop is unstable above 48.51 ms)")
    cp = sampled.certified_period(d)
    assert cp["max_period"] <= cp["necessary_period"]


def test_designs_without_a_sampled_data_certificate_keep_the_continuous_time_rule():
    m = get_model("cartpole_5rule")
    d = SimpleNamespace(model=m, gains={"K": np.zeros((5, 1, 2)), "L": np.zeros((5, 2, 1))}, law="regulation",
                        params={}, extras={"observer": {}})
    assert control_period_hypothesis(d, 1e-3, physics_dt=1e-3) is None
    msg = control_period_hypothesis(d, 0.05, physics_dt=1e-3)
    assert msg.startswith("zero-order hold of 50 ms: controllers.sampled has no sampled-data certificate for observer")
    with pytest.raises(ValueError, match="no sampled-data certificate for observer"):
        sampled.certified_period(d)


def test_bad_input_is_refused_with_the_value():
    m, g = _scalar(1.0, 1.0, 3.0)
    with pytest.raises(ValueError, match="h must be a positive period"):
        zoh_check(m, g, "regulation", 0.0)
    with pytest.raises(ValueError, match="tau must be a non-negative delay.*-0.1"):
        zoh_check(m, g, "regulation", 0.1, -0.1)
    with pytest.raises(ValueError, match=r"gains\['K'\] must have shape \(1, 1, 1\)"):
        zoh_check(m, {"K": np.zeros((1, 1, 2))}, "regulation", 0.1)
    with pytest.raises(ValueError, match="unknown control law 'pid'"):
        zoh_check(m, g, "pid", 0.1)
    with pytest.raises(ValueError, match="pairs must be 'all' or 'diagonal'"):
        zoh_max_period(m, g, pairs="some")
    with pytest.raises(ValueError, match="robust=True: model 'linear' has no uncertainty"):
        sampled_data_certificate(m, g, "regulation", 0.1, robust=True)
