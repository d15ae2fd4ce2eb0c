"""Output-feedback PDC policies: structured (partial-state) feedback and a stateful fuzzy-observer PDC.

* ``partial_state_policy(design, obs_index)`` -- u = sum_i mu_i Kbar_i x_meas (seed 001 eq. (12)):
  a ``PDCPolicy`` on the measured entries only.  It reads nothing else of the observation; a gain
  on an unmeasured state or a premise on an unmeasured state is an error.
* ``ObserverPDCPolicy`` -- the fuzzy observer (thesis Ch. 1 observers; seed 002 eq. (18) with
  L_i = -G_i)

      xhat' = sum_i mu_i(xhat) [A_i xhat + Ad_i xhat(t - tau) + B_i u + a0_i + L_i (y - C_i xhat)]

  with the PDC law on the estimate, regulation u = sum_i mu_i(xhat) K_i xhat, or tracking
  u = sum_i mu_i(xhat) K_i (xhat - x_r) (seed 002 eq. (19)-(20)), x_r read from the observation
  (the reference model runs in the controller's environment and is known).  Stateful: ``reset()``
  starts an episode (xhat(0) = ``x_hat0``, zero by default), each call takes the measurement of one
  control period, returns u and advances the observer over ``dt`` (RK4, ``substeps`` per period,
  u and y held).  After a call, ``estimate`` is xhat at the time of that observation (the estimate
  u was computed from, aligned with the state the observation came from: the episode loop's
  ``x_hat[k]`` beside ``x[k]``), ``estimate_next`` the propagated xhat at the time of the next
  observation (the time of ``info["x"]`` after ``env.step``).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np

from tsfuzzy.models.fuzzy import RuleBase

from .lmi.result import DesignResult
from .pdc import PDCPolicy

__all__ = ["partial_state_policy", "ObserverPDCPolicy", "SpatialObserverPolicy"]


def _remap_rule_base(rule_base: RuleBase, positions: dict[int, int]) -> RuleBase:
    prem = []
    for p in rule_base.premises:
        if p.state not in positions:
            raise ValueError(f"premise {p.name!r} reads state {p.state}, which is not measured "
                             f"(measured states {sorted(positions)}); a partial-state PDC needs measured premises")
        prem.append(dataclasses.replace(p, state=positions[p.state]))
    return RuleBase(tuple(prem), rules=rule_base.rules)


def partial_state_policy(design: DesignResult, obs_index: Sequence[int] | None = None, *,
                         measured: Sequence[int] | None = None, **kwargs) -> PDCPolicy:
    """PDC policy on the measured states only (seed 001: u = sum mu_i [Kbar_i, 0] x).

    ``measured``: the plant states the gains may use (default: the design's ``params["measured"]``,
    else the states with a nonzero gain column).  ``obs_index``: where those states sit in the
    observation (default: the same indices, the layout of the full-state observation; with an
    env that measures only those entries -- a noise spec with an ``output`` map -- pass
    ``range(len(measured))``).
    """
    if design.law != "regulation":
        raise ValueError(f"partial_state_policy needs a regulation design, got law {design.law!r}")
    K = np.asarray(design.gains["K"], dtype=float)
    r, m, n = K.shape
    if measured is None:
        measured = design.params.get("measured")
    if measured is None:
        measured = [int(c) for c in np.flatnonzero(np.abs(K).sum(axis=(0, 1)) > 0)]
    meas = [int(i) for i in measured]
    if not meas or any(not 0 <= i < n for i in meas) or len(set(meas)) != len(meas):
        raise ValueError(f"measured states must be distinct indices in 0..{n - 1}, got {list(measured)}")
    un = [c for c in range(n) if c not in meas]
    if un and np.abs(K[:, :, un]).max() > 0:
        raise ValueError(f"the design's gains feed back unmeasured states {un} "
                         f"(max |K| there {np.abs(K[:, :, un]).max():.3g}); not a partial-state design")
    idx = meas if obs_index is None else [int(i) for i in obs_index]
    if len(idx) != len(meas):
        raise ValueError(f"obs_index must list {len(meas)} entries (one per measured state), got {len(idx)}")
    rb = _remap_rule_base(design.model.rule_base, {s: k for k, s in enumerate(meas)})
    return PDCPolicy(rb, "regulation", K=K[:, :, meas], state_index=idx, **kwargs)


class ObserverPDCPolicy:
    """Fuzzy-observer-based PDC controller (stateful; see the module docstring).

    Parameters
    ----------
    rule_base : premises read the estimate xhat (state indices of the model).
    A, B, C : (r, n, n), (r, n, m), (r, q, n) or (q, n) -- the T-S model and its outputs.
    K : (r, m, n) controller gains;  L : (r, n, q) observer gains.
    dt : control period [s] (the time between calls).
    measured_index : observation entries holding y (default 0..q-1).
    reference_index : observation entries of x_r (tracking laws); None = regulation.
    law : "regulation" (u = sum mu K xhat), "tracking_x" (sum mu (K xhat + K2 x_r)) or "tracking_e"
        (sum mu (K (xhat - x_r) + K2 x_r)); default regulation, or tracking_e with K2 = 0 when
        reference_index is given.
    input_delay : a known input delay (multiple of dt): the observer is fed the command issued that
        long before (seed 003's actuator delay), zero before the first.
    Ad, tau : optional delayed term Ad_i xhat(t - tau), tau a multiple of dt.
    a0 : optional affine terms (r, n).
    x_hat0 : initial estimate at ``reset()`` (default 0).
    substeps : RK4 steps per control period.
    saturation : optional (low, high) applied to u (the observer is fed the applied u).
    """

    def __init__(self, rule_base: RuleBase, A, B, C, K, L, *, dt: float, measured_index=None,
                 reference_index=None, K2=None, law: str | None = None, Ad=None, tau: float = 0.0, a0=None,
                 x_hat0=None, substeps: int = 1, saturation=None, input_delay: float = 0.0):
        A = np.asarray(A, dtype=float)
        r, n, _ = A.shape
        B = np.asarray(B, dtype=float)
        C = np.asarray(C, dtype=float)
        if C.ndim == 2:
            C = np.broadcast_to(C, (r,) + C.shape)
        K = np.asarray(K, dtype=float)
        L = np.asarray(L, dtype=float)
        m, q = B.shape[2], C.shape[1]
        for name, M, shape in (("A", A, (r, n, n)), ("B", B, (r, n, m)), ("C", C, (r, q, n)),
                               ("K", K, (r, m, n)), ("L", L, (r, n, q))):
            if M.shape != shape:
                raise ValueError(f"{name} must have shape {shape}, got {M.shape}")
            if not np.all(np.isfinite(M)):
                raise ValueError(f"{name} has non-finite entries")
        if rule_base.n_rules != r:
            raise ValueError(f"the rule base has {rule_base.n_rules} rules, the matrices {r}")
        if rule_base.max_state_index >= n:
            raise ValueError(f"the rule base reads state {rule_base.max_state_index}, the model has n={n}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive control period, got {dt!r}")
        if int(substeps) != substeps or substeps < 1:
            raise ValueError(f"substeps must be a positive integer, got {substeps!r}")
        self.rule_base, self.A, self.B, self.C, self.K, self.L = rule_base, A, B, C, K, L
        self.n_rules, self.n_states, self.n_inputs, self.n_outputs = r, n, m, q
        self.dt, self.substeps = float(dt), int(substeps)
        self.measured_index = np.arange(q) if measured_index is None else np.asarray(measured_index, dtype=np.intp)
        if self.measured_index.shape != (q,):
            raise ValueError(f"measured_index must list q={q} observation entries, got {self.measured_index.tolist()}")
        self.reference_index = None if reference_index is None else np.asarray(reference_index, dtype=np.intp)
        if self.reference_index is not None and self.reference_index.shape != (n,):
            raise ValueError(f"reference_index must list n={n} observation entries")
        self.Ad = None if Ad is None else np.asarray(Ad, dtype=float)
        if self.Ad is not None and self.Ad.shape != (r, n, n):
            raise ValueError(f"Ad must have shape {(r, n, n)}, got {self.Ad.shape}")
        self.a0 = None if a0 is None else np.asarray(a0, dtype=float).reshape(r, n)
        if tau < 0:
            raise ValueError(f"tau must be >= 0, got {tau!r}")
        self.tau = float(tau)
        self._lag = int(round(self.tau / self.dt))
        if self.Ad is not None and abs(self._lag * self.dt - self.tau) > 1e-9 * max(1.0, self.tau):
            raise ValueError(f"tau = {tau} must be a multiple of the control period dt = {dt}")
        self.x_hat0 = np.zeros(n) if x_hat0 is None else np.asarray(x_hat0, dtype=float).reshape(n)
        self.saturation = None
        if saturation is not None:
            lo, hi = (np.broadcast_to(np.asarray(b, dtype=float), (m,)).copy() for b in saturation)
            self.saturation = (lo, hi)
        if law is None:
            law = "regulation" if self.reference_index is None else "tracking_e"
        if law not in ("regulation", "tracking_x", "tracking_e"):
            raise ValueError(f"unknown control law {law!r}")
        if law != "regulation" and self.reference_index is None:
            raise ValueError(f"a {law} observer policy needs reference_index= (where x_r sits in the observation)")
        self.law = law
        self.K2 = np.zeros_like(K) if K2 is None else np.asarray(K2, dtype=float)
        if self.K2.shape != K.shape:
            raise ValueError(f"K2 must have the shape of K {K.shape}, got {self.K2.shape}")
        if input_delay < 0:
            raise ValueError(f"input_delay must be >= 0, got {input_delay!r}")
        self._ulag = int(round(input_delay / self.dt))
        if abs(self._ulag * self.dt - input_delay) > 1e-9 * max(1.0, input_delay):
            raise ValueError(f"input_delay = {input_delay} must be a multiple of the control period dt = {dt}")
        self.input_delay = float(input_delay)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, x_hat0=None) -> None:
        """Start an episode: xhat = x_hat0 (the constructor's by default), empty delay history."""
        x0 = self.x_hat0 if x_hat0 is None else np.asarray(x_hat0, dtype=float).reshape(self.n_states)
        self.estimate = x0.copy()
        self.estimate_next = x0.copy()
        self._hist = [x0.copy()] * (self._lag + 1)      # xhat at t - lag dt ... t
        self._uhist = [np.zeros(self.n_inputs)] * self._ulag   # commands not yet applied (input delay)
        self.n_calls = 0

    def memberships(self, xhat) -> list[float]:
        return self.rule_base.memberships_one(xhat)

    def _control(self, xhat, xr, mu):
        mu = np.asarray(mu)
        if self.law == "regulation":
            u = np.einsum("i,imn,n->m", mu, self.K, xhat)
        else:
            z = xhat if self.law == "tracking_x" else xhat - xr
            u = np.einsum("i,imn,n->m", mu, self.K, z) + np.einsum("i,imn,n->m", mu, self.K2, xr)
        if self.saturation is not None:
            u = np.minimum(np.maximum(u, self.saturation[0]), self.saturation[1])
        return u

    def _rhs(self, xh, xd, u, y):
        mu = np.asarray(self.memberships(xh))
        dx = np.einsum("i,ink,k->n", mu, self.A, xh) + np.einsum("i,inm,m->n", mu, self.B, u)
        innov = y[None, :] - np.einsum("iqn,n->iq", self.C, xh)
        dx = dx + np.einsum("i,inq,iq->n", mu, self.L, innov)
        if self.Ad is not None:
            dx = dx + np.einsum("i,ink,k->n", mu, self.Ad, xd)
        if self.a0 is not None:
            dx = dx + mu @ self.a0
        return dx

    def __call__(self, obs) -> np.ndarray:
        obs = np.asarray(obs, dtype=float)
        y = obs[self.measured_index]
        xr = None if self.reference_index is None else obs[self.reference_index]
        xh = self.estimate_next
        u = self._control(xh, xr, self.memberships(xh))
        if not np.all(np.isfinite(u)):
            raise ValueError(f"control is not finite at estimate {xh.tolist()}")
        xd = self._hist[0]
        u_obs = u
        if self._ulag:                    # the plant receives the command issued input_delay earlier
            self._uhist.append(u)
            u_obs = self._uhist.pop(0)
        h = self.dt / self.substeps
        x = xh.copy()
        for _ in range(self.substeps):
            k1 = self._rhs(x, xd, u_obs, y)
            k2 = self._rhs(x + 0.5 * h * k1, xd, u_obs, y)
            k3 = self._rhs(x + 0.5 * h * k2, xd, u_obs, y)
            k4 = self._rhs(x + h * k3, xd, u_obs, y)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(x)):
            raise ValueError("the observer diverged (non-finite estimate); check L, dt and substeps")
        self.estimate = xh
        self.estimate_next = x
        self._hist = self._hist[1:] + [x.copy()]
        self.n_calls += 1
        return u

    @classmethod
    def from_design(cls, design: DesignResult, *, dt: float, **kwargs) -> "ObserverPDCPolicy":
        """From a design with gains ``K`` and observer gains ``L`` (``controllers.lmi.observer``).

        ``measured_index`` defaults to the design's measured states (their entries in the env's
        full-state observation, as ``envs.run_episode`` passes it)."""
        g = design.gains
        if "L" not in g:
            raise ValueError(f"design {design.method!r} has no observer gains L (gains: {sorted(g)})")
        model = design.model
        C = design.extras.get("C")
        if C is None and model.C is not None and model.has_output_channel:
            # the observer reads y = C_i x: a feed-through Du u or Dw w of the model's output would be
            # an unmodelled error in every innovation y - C x_hat, not the design's output
            what = [k for k in ("Du", "Dw", "output_uncertainty") if getattr(model, k) is not None]
            raise ValueError(f"the design names no output matrix C and its model {model.name!r} has an output "
                             f"channel beyond y = C_i x ({', '.join(what)}) that the observer's y - C x_hat does "
                             "not model: give the design's C (extras['C']) or drop them with "
                             "model.with_(Du=None, Dw=None, output_uncertainty=None)")
        C = np.asarray(C, dtype=float) if C is not None else model.C
        if C is None:
            raise ValueError("the design names no output matrix C (extras['C'] or the model's C)")
        meas = design.extras.get("observer", {}).get("measured_index")
        if meas is not None and kwargs.get("measured_index") is None:
            # default: the measured states' entries of a full-state observation (an env that
            # measures only y -- a noise spec with an output map -- needs measured_index=range(q))
            kwargs["measured_index"] = list(meas)
        if design.extras.get("observer", {}).get("tracking") and kwargs.get("reference_index") is None:
            raise ValueError("a tracking observer design needs reference_index= (where x_r sits in the observation)")
        return cls(model.rule_base, model.A, model.B, C, g["K"], g["L"], dt=dt, **kwargs)


class SpatialObserverPolicy:
    """Seed 002's fuzzy-observer-based tracking controller (18)-(20) on the fuzzy-spatial model.

        yhat' = sum_i mu_i(yhat) (I (x) A_i) yhat + T yhat + B u + sum_i mu_i(yhat) G_i (C yhat - z)
        u     = sum_i K_i mu_i(yhat) (yhat - y_R)

    with node-wise memberships mu_i(yhat) = diag(mu_i(yhat_j)).  The observation is [z, y_R] (the
    layout of ``TSFuzzy/NerveHH-v0``); y_R on the env's grid ``x_env`` is interpolated to the design
    grid.  Over each control period the memberships are frozen at the start and the linear observer
    is integrated exactly (matrix exponential, zero-order hold of u and z): stable for any observer
    gain, however stiff.  ``estimate`` / ``estimate_next``: as for ``ObserverPDCPolicy``.
    """

    def __init__(self, sm, K, G, *, dt: float, x_env=None, x_hat0=None, saturation=None):
        self.sm = sm
        self.K = np.asarray(K, dtype=float)
        self.G = np.asarray(G, dtype=float)
        N, q = sm.N, sm.C.shape[0]
        p = sm.B.shape[1]
        M = len(sm.A_local)
        if self.K.shape != (M, p, N) or self.G.shape != (M, N, q):
            raise ValueError(f"K must be {(M, p, N)} and G {(M, N, q)}, got {self.K.shape} and {self.G.shape}")
        if not (dt > 0 and math.isfinite(dt)):
            raise ValueError(f"dt must be a positive control period, got {dt!r}")
        self.dt = float(dt)
        self.q, self.N, self.p = q, N, p
        self.x_env = sm.x if x_env is None else np.asarray(x_env, dtype=float)
        if self.x_env.min() > sm.x.min() + 1e-12 or self.x_env.max() < sm.x.max() - 1e-12:
            raise ValueError("the env grid must cover the design grid")
        self.x_hat0 = np.zeros(N) if x_hat0 is None else np.asarray(x_hat0, dtype=float).reshape(N)
        self.saturation = saturation
        self.reset()

    @classmethod
    def from_design(cls, design, *, dt: float, **kwargs) -> "SpatialObserverPolicy":
        """From a ``SpatialDesign`` (``controllers.lmi.observer.design_nerve_fibre`` or its file)."""
        return cls(design.spatial_model(), design["K"], design["G"], dt=dt, **kwargs)

    def reset(self, x_hat0=None) -> None:
        self.estimate = (self.x_hat0 if x_hat0 is None else np.asarray(x_hat0, dtype=float).reshape(self.N)).copy()
        self.estimate_next = self.estimate.copy()
        self.n_calls = 0

    def __call__(self, obs) -> np.ndarray:
        from scipy.linalg import expm
        obs = np.asarray(obs, dtype=float)
        sm = self.sm
        z = obs[: self.q]
        yr_env = obs[self.q:]
        yr = np.interp(sm.x, self.x_env, yr_env) if yr_env.size else np.zeros(self.N)
        yh = self.estimate_next
        mu = sm.memberships(yh)                                     # (N, M)
        u = sum(self.K[i] @ (mu[:, i] * (yh - yr)) for i in range(len(sm.A_local)))
        if self.saturation is not None:
            u = np.clip(u, *self.saturation)
        Gm = sum(mu[:, i:i + 1] * self.G[i] for i in range(len(sm.A_local)))
        F = np.diag(mu @ sm.A_local) + sm.T + Gm @ sm.C
        g = sm.B @ u - Gm @ z
        Aug = np.zeros((self.N + 1, self.N + 1))
        Aug[: self.N, : self.N] = F
        Aug[: self.N, self.N] = g
        E = expm(Aug * self.dt)
        x = E[: self.N, : self.N] @ yh + E[: self.N, self.N]
        if not np.all(np.isfinite(x)):
            raise ValueError("the spatial observer diverged (non-finite estimate)")
        self.estimate, self.estimate_next = yh, x
        self.n_calls += 1
        return u
