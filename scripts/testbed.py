"""The testbed's end-to-end path: design file -> policy -> env -> episode -> metrics ->
certificate -> files; sweeps over spec grids in parallel processes; video; quickstart.

The command-line scripts (``rollout.py``, ``evaluate.py``, ``video.py``, ``quickstart.py``,
``bench_rollout.py``) are thin argparse layers over the functions here:

* :class:`EpisodeConfig` -- one episode's set-up (env id, scenario, perturbation, delay,
  disturbance, reference, noise, duration, control period, x(0), seed) -> env keywords.
* :func:`load_source` / :func:`build_policy` -- a design file or a baseline ("zero", "lqr")
  -> a policy for a given env, with a check that the design is for this plant.
* :func:`run_episode` -- the lean episode loop; records t, x, x_r, applied u, command, raw
  policy output, w, masses (and feeds a :class:`envs.video.VideoRecorder`).
* :func:`measure` -- :func:`envs.metrics.trajectory_metrics` plus
  :func:`controllers.certificate.check_certificate` for the run's conditions.
* :func:`rollout` -- one episode, written to a folder (metrics.json, trajectory.npz,
  trajectory.png, optional video), nothing half-written.
* :func:`sweep` -- designs x grid points x episodes, ``multiprocessing`` workers, results.csv,
  summary.json, heat maps; identical results.csv whatever the worker count.

Control period.  The designs are continuous-time; the testbed holds the policy's output over
one *physics* step by default (control_dt = physics_dt = 1 ms for the MuJoCo plants), so the
sampled-data loop is the designed one to within O(1 ms).  Measured with the 9-rule
guaranteed-cost manipulator design (Sec. 3.5.1): 1, 5 and 10 ms zero-order hold give the
same tracking error (0.0095 rad), 20 ms diverges; pass ``control_dt_ms`` to study it.

Initial state.  ``init_noise`` defaults to 0 here (the envs' default is 0.01): the
certificates are recomputed for the actual x(0) either way, but a run should start where
the user says.  x(0): the flag, else the scenario's, else the design's ``params["x0"]``, else
the env's default.
"""
from __future__ import annotations

import copy
import csv
import dataclasses
import io
import itertools
import json
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, ROOT / "scripts"):   # the packages, and plots/_cli next to this file
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

os.environ.setdefault("MUJOCO_GL", "osmesa")

import envs  # noqa: E402
from envs import metrics as _metrics  # noqa: E402
from envs.base import apply_scenario  # noqa: E402

__all__ = [
    "EpisodeConfig", "PolicySource", "load_source", "build_policy", "lqr_gain", "LinearPolicy",
    "run_episode", "measure", "rollout", "sweep", "parse_grid", "GRID_FIELDS", "quickstart",
    "regulation_policy", "BASELINES",
]

BASELINES = ("zero", "lqr")

_SPEC_KINDS = ("perturbation", "delay", "disturbance", "noise", "reference")


# =============================================================================== config
@dataclass
class EpisodeConfig:
    """One episode's set-up, as the scripts' flags give it.

    Attributes
    ----------
    env_id : registered id (``envs.ENV_IDS``).
    scenario : a scenario of :data:`envs.presets.SCENARIOS` for this plant (the seed's
        set-up); the other fields override it kind by kind (a mass flag replaces the
        scenario's perturbation, a delay flag its delay, ...).
    mass_scale : body -> factor; the key ``"*"`` scales every perturbable body.
    mass_schedule : a preset of :data:`envs.presets.PERTURBATION_SCHEDULES` (time-varying masses).
    delay_ms : input delay on every input, ms.
    disturbance, disturbance_gain : preset of :data:`envs.presets.DISTURBANCES` and its gain.
    reference : preset of :data:`envs.presets.REFERENCES`.
    noise_std : measurement-noise standard deviation (plant states).
    duration : episode length, s (the env's / scenario's by default).
    control_dt_ms, physics_dt_ms : control period and physics step, ms (control = physics by default).
    x0 : initial seed state (module docstring for the default).
    init_noise : half-width of uniform noise on x(0) (default 0).
    params : plant parameters (e.g. ``{"u1_max": 1e4}``), merged over the scenario's.
    domain : terminate outside the plant's operating domain (default True).
    seed : the episode's seed.
    extra : further env keywords (``Q``, ``R``, specs as dicts) passed as they are.
    """

    env_id: str
    scenario: str | None = None
    mass_scale: dict[str, float] = field(default_factory=dict)
    mass_schedule: str | None = None
    delay_ms: float | None = None
    disturbance: str | None = None
    disturbance_gain: float | None = None
    reference: str | None = None
    noise_std: float | None = None
    duration: float | None = None
    control_dt_ms: float | None = None
    physics_dt_ms: float | None = None
    x0: Sequence[float] | None = None
    init_noise: float | None = None
    params: dict[str, float] = field(default_factory=dict)
    domain: bool = True
    seed: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["x0"] = None if self.x0 is None else [float(v) for v in self.x0]
        return d


def _plant_info(env_id: str) -> dict:
    """Plant name, sizes, perturbable names and the default physics step of an env id."""
    env = make_env(env_id, {})
    u = env.unwrapped
    info = {"plant": u.plant.name, "n_x": u.n_x, "n_u": u.n_u, "perturbable": tuple(u.perturbable),
            "physics_dt": u.physics_dt, "params_fields": tuple(f.name for f in dataclasses.fields(u.plant.params)),
            "render": "rgb_array" in u.metadata.get("render_modes", ())}
    env.close()
    return info


def make_env(env_id: str, kwargs: Mapping[str, Any], **extra):
    """``envs.make_env`` with the testbed's error conventions (every user error a ValueError)."""
    if env_id not in envs.ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; ids: {', '.join(sorted(envs.ENV_IDS))}")
    try:
        return envs.make_env(env_id, **dict(kwargs), **extra)
    except TypeError as exc:  # unknown keyword or parameter name
        raise ValueError(f"{env_id}: {exc}") from None


def _normalize_spec(kind: str, value: Any) -> Any:
    """Spec shorthands -> dicts of fields, so grid paths can set fields inside them."""
    if value is None or isinstance(value, Mapping):
        return None if value is None else copy.deepcopy(dict(value))
    if dataclasses.is_dataclass(value):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    if kind == "perturbation" and isinstance(value, str):
        return {"schedule": value}
    if kind == "delay" and isinstance(value, (int, float)):
        return {"tau": float(value)}
    if kind == "disturbance" and isinstance(value, str):
        return {"preset": value}
    if kind == "disturbance" and callable(value):
        return {"signal": value}
    if kind == "noise" and not isinstance(value, str):
        return {"std": value}
    if kind == "reference" and isinstance(value, str):
        return {"preset": value}
    return value


def env_kwargs(cfg: EpisodeConfig, *, design=None, plant: dict | None = None) -> dict[str, Any]:
    """The env keywords of ``cfg``: the scenario resolved, specs as dicts (see :class:`EpisodeConfig`)."""
    plant = plant or _plant_info(cfg.env_id)
    kw: dict[str, Any] = {}
    if cfg.mass_scale or cfg.mass_schedule:
        pert: dict[str, Any] = {}
        if cfg.mass_scale:
            scale = {}
            for k, v in cfg.mass_scale.items():
                if k == "*":
                    for b in plant["perturbable"]:
                        scale.setdefault(b, float(v))
                else:
                    scale[k] = float(v)
            pert["scale"] = scale
        if cfg.mass_schedule:
            pert["schedule"] = cfg.mass_schedule
            if cfg.mass_scale and "*" in cfg.mass_scale:  # "every body" means every unscheduled body
                from envs.presets import PERTURBATION_SCHEDULES

                sched = PERTURBATION_SCHEDULES.get(cfg.mass_schedule)
                if sched is not None:
                    for b in sched.bodies:
                        if b not in cfg.mass_scale:
                            pert["scale"].pop(b, None)
                    if not pert["scale"]:
                        raise ValueError(f"every perturbable body follows the mass schedule {cfg.mass_schedule!r}; "
                                         "a mass scale would clash with it")
        kw["perturbation"] = pert
    if cfg.delay_ms is not None:
        kw["delay"] = {"tau": float(cfg.delay_ms) / 1e3}
    if cfg.disturbance is not None:
        kw["disturbance"] = {"preset": cfg.disturbance}
    if cfg.reference is not None:
        kw["reference"] = {"preset": cfg.reference}
    if cfg.noise_std is not None:
        kw["noise"] = {"std": float(cfg.noise_std)}
    if cfg.duration is not None:
        kw["t_final"] = float(cfg.duration)
    if cfg.physics_dt_ms is not None:
        kw["physics_dt"] = float(cfg.physics_dt_ms) / 1e3
    if cfg.x0 is not None:
        kw["x0"] = [float(v) for v in cfg.x0]
    if not cfg.domain:
        kw["domain"] = False
    kw.update(copy.deepcopy(cfg.extra))
    params = dict(cfg.params) or None
    for name in (params or {}):
        if name not in plant["params_fields"]:
            raise ValueError(f"{plant['plant']} has no parameter {name!r}; parameters: {', '.join(plant['params_fields'])}")
    params, kw = apply_scenario(plant["plant"], cfg.scenario, params, kw)
    if params is not None:
        kw["params"] = dict(params) if isinstance(params, Mapping) else params
    if cfg.disturbance_gain is not None:
        if kw.get("disturbance") is None:
            raise ValueError("a disturbance gain needs a disturbance (--disturbance PRESET or a scenario with one)")
        kw["disturbance"] = _normalize_spec("disturbance", kw["disturbance"])
        kw["disturbance"]["gain"] = float(cfg.disturbance_gain)
    for kind in _SPEC_KINDS:
        if kind in kw:
            kw[kind] = _normalize_spec(kind, kw[kind])
    if "x0" not in kw and design is not None:
        x0 = design.params.get("x0")
        if x0 is not None and np.asarray(x0).size == plant["n_x"]:
            kw["x0"] = [float(v) for v in np.asarray(x0, dtype=float).reshape(-1)]
    if cfg.init_noise is not None or "init_noise" not in kw:
        kw["init_noise"] = 0.0 if cfg.init_noise is None else float(cfg.init_noise)
    if "control_dt" not in kw:
        h = kw.get("physics_dt", plant["physics_dt"])
        kw["control_dt"] = h if cfg.control_dt_ms is None else float(cfg.control_dt_ms) / 1e3
    elif cfg.control_dt_ms is not None:
        kw["control_dt"] = float(cfg.control_dt_ms) / 1e3
    return kw


# =============================================================================== policies
@dataclass
class PolicySource:
    """What drives the plant: a design (``design`` set) or a baseline (``baseline`` set)."""

    label: str
    design: Any = None
    baseline: str | None = None
    path: str | None = None
    policy: Callable | None = None

    @property
    def kind(self) -> str:
        if self.design is not None:
            return "design"
        return "policy" if self.policy is not None else f"baseline:{self.baseline}"


def load_source(spec: Any, label: str | None = None) -> PolicySource:
    """A design file path, a :class:`DesignResult`, a baseline name (``"zero"``, ``"lqr"``) or a
    policy callable ``obs -> action`` (no certificate)."""
    from controllers.lmi import DesignResult

    if isinstance(spec, PolicySource):
        return spec
    if callable(spec) and not isinstance(spec, (str, os.PathLike)):
        return PolicySource(label=label or type(spec).__name__, policy=spec)
    if isinstance(spec, DesignResult):
        return PolicySource(label=label or spec.method, design=spec)
    if isinstance(spec, str) and spec in BASELINES:
        return PolicySource(label=label or spec, baseline=spec)
    path = Path(str(spec))
    design = DesignResult.load(path)
    return PolicySource(label=label or path.stem, design=design, path=str(path))


class LinearPolicy:
    """u = K (x - x_r) (or K x without a reference) on the env's observation layout."""

    def __init__(self, K: np.ndarray, x_index: Sequence[int], r_index: Sequence[int] | None):
        self.K = np.asarray(K, dtype=float)
        self.xi = np.asarray(x_index, dtype=np.intp)
        self.ri = None if not r_index else np.asarray(r_index, dtype=np.intp)

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=float)
        e = obs[self.xi] if self.ri is None else obs[self.xi] - obs[self.ri]
        return self.K @ e


class ZeroPolicy:
    def __init__(self, m: int):
        self.m = m

    def __call__(self, obs):
        return np.zeros(self.m)


def lqr_gain(plant, Q, R, eps: float = 1e-6) -> tuple[np.ndarray, dict]:
    """LQR gain K (u = K x) of the plant's analytic model linearized at the origin.

    The Jacobians are central differences of ``plant.dynamics`` at x = 0, u = 0 (step ``eps``);
    the origin must be an equilibrium.  Returns K and {A, B, P}.
    """
    import scipy.linalg as sl

    n, m = plant.n_x, plant.n_u
    x0, u0 = np.zeros(n), np.zeros(m)
    f0 = np.asarray(plant.dynamics(x0, u0), dtype=float)
    if np.abs(f0).max() > 1e-9:
        raise ValueError(f"the origin is not an equilibrium of {plant.name} (f(0, 0) = {f0.tolist()}); "
                         "the LQR baseline linearizes there")
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for i in range(n):
        d = np.zeros(n)
        d[i] = eps
        A[:, i] = (np.asarray(plant.dynamics(d, u0)) - np.asarray(plant.dynamics(-d, u0))) / (2 * eps)
    for j in range(m):
        d = np.zeros(m)
        d[j] = eps
        B[:, j] = (np.asarray(plant.dynamics(x0, d)) - np.asarray(plant.dynamics(x0, -d))) / (2 * eps)
    Q = np.asarray(Q, dtype=float)
    R = np.asarray(R, dtype=float)
    P = sl.solve_continuous_are(A, B, Q, R)
    K = -np.linalg.solve(R, B.T @ P)
    return K, {"A": A, "B": B, "P": P}


def regulation_policy(K, rule_base=None, **kw):
    """A PDC regulation policy u = sum mu_i K_i x; ``K`` (m, n) with no rule base: one rule."""
    from controllers.pdc import PDCPolicy
    from models.fuzzy import RuleBase

    K = np.asarray(K, dtype=float)
    if K.ndim == 2:
        K = K[None]
    if rule_base is None:
        if K.shape[0] != 1:
            raise ValueError("several rules need a rule base")
        rule_base = RuleBase(premises=(), rules=({},))
    return PDCPolicy(rule_base, "regulation", K=K, **kw)


def check_compatible(design, env, label: str = "design") -> None:
    """ValueError unless ``design``'s model is for this env's plant (states, inputs, plant name)."""
    u = env.unwrapped
    m = design.model
    plant = (m.meta or {}).get("plant")
    if m.n_states != u.n_x or m.n_inputs != u.n_u or (plant is not None and plant != u.plant.name):
        raise ValueError(
            f"{label} is for model {m.name!r} (plant {plant or '?'}, {m.n_states} states, {m.n_inputs} inputs); "
            f"{u.spec.id if u.spec else type(u).__name__} is plant {u.plant.name!r} with {u.n_x} states "
            f"and {u.n_u} inputs")


def build_policy(source: PolicySource, env, *, lqr_Q=None, lqr_R=None) -> tuple[Callable, dict]:
    """The policy of ``source`` on ``env``'s observation layout, and a description of it.

    Tracking designs read x_r from the observation; on an env without a reference model
    x_r = 0, so the law reduces to u = sum mu_i K1_i x (built as a regulation policy).  The LQR
    baseline is u = K (x - x_r) with K from :func:`lqr_gain` (weights: ``lqr_Q``/``lqr_R``, else
    the env's reward weights Q, R).
    """
    from controllers.pdc import PDCPolicy

    u = env.unwrapped
    n, m = u.n_x, u.n_u
    xi = list(range(n))
    sl = u.obs_slices["x_r"]
    ri = list(range(sl.start, sl.stop)) if u.reference is not None else None
    desc: dict[str, Any] = {"label": source.label, "kind": source.kind}
    if source.policy is not None:
        return source.policy, desc
    if source.baseline == "zero":
        return ZeroPolicy(m), desc
    if source.baseline == "lqr":
        Q = u.Q if lqr_Q is None else np.asarray(lqr_Q, dtype=float)
        R = u.R if lqr_R is None else np.asarray(lqr_R, dtype=float)
        K, lin = lqr_gain(u.plant, Q, R)
        desc.update(law="u = K (x - x_r)" if ri else "u = K x", K=K.tolist(), Q=np.asarray(Q).tolist(),
                    R=np.asarray(R).tolist())
        return LinearPolicy(K, xi, ri), desc
    d = source.design
    check_compatible(d, env, source.label)
    desc.update(theorem=d.theorem, method=d.method, law=d.law, model=d.model.name, verified=bool(d.verified),
                bound=d.bound)
    if d.law == "regulation":
        pol = PDCPolicy.from_design(d, state_index=xi)
        if ri:
            desc["note"] = "regulation law u = sum mu_i K_i x ignores the reference"
    elif ri is None:
        pol = PDCPolicy(d.model.rule_base, "regulation", K=d.gains["K1"], state_index=xi)
        desc["note"] = "no reference model: x_r = 0, u = sum mu_i K1_i x"
    else:
        pol = PDCPolicy.from_design(d, state_index=xi, reference_index=ri)
    return pol, desc


# =============================================================================== episodes
def run_episode(env, policy: Callable, *, seed: int | None = None, options: Mapping | None = None,
                recorder=None) -> dict[str, Any]:
    """Run one episode; return the recorded series (module :mod:`envs.metrics` conventions).

    Keys: ``t`` (N+1,), ``x`` (N+1, n_state) full true state (seed states then extras),
    ``x_r`` (N+1, n_x), ``u`` applied input, ``u_cmd`` clipped command, ``u_raw`` the policy's
    output, ``w`` disturbance, ``masses`` (N+1, n_bodies) with ``mass_names``, ``saturated``
    (N+1,) bool, ``termination`` (str), ``steps`` (int), ``wall_s``.  A policy that raises
    ``ValueError`` ends the episode with termination "policy: <message>".
    """
    u = env.unwrapped
    t0 = time.perf_counter()
    obs, info = u.reset(seed=seed, options=options)
    N = u.max_steps
    ns, nx, nu = u.n_state, u.n_x, u.n_u
    names = tuple(info["masses"])
    nw = np.asarray(info["w"]).size
    T = np.empty(N + 1)
    X = np.empty((N + 1, ns))
    XR = np.empty((N + 1, nx))
    U = np.empty((N + 1, nu))
    UC = np.empty((N + 1, nu))
    UR = np.empty((N + 1, nu))
    W = np.empty((N + 1, nw))
    M = np.empty((N + 1, len(names)))
    SAT = np.zeros(N + 1, dtype=bool)
    T[0] = info["t"]
    X[0] = info["x"]
    XR[0] = info["x_r"]
    U[0] = info["u"]
    UC[0] = info["u_cmd"]
    UR[0] = 0.0
    W[0] = info["w"]
    M[0] = [info["masses"][k] for k in names]
    if recorder is not None:
        recorder.on_step(0, info)
    step = u.step
    termination = ""
    k = 0
    while k < N:
        try:
            a = policy(obs)
            if type(a) is not np.ndarray or a.shape != (nu,):
                a = np.asarray(a, dtype=float).reshape(nu)
            obs, _, term, trunc, info = step(a)  # raises ValueError on a non-finite action
        except ValueError as exc:
            termination = f"policy: {' '.join(str(exc).split())}"
            break
        k += 1
        T[k] = info["t"]
        X[k] = info["x"]
        XR[k] = info["x_r"]
        U[k] = info["u"]
        UC[k] = info["u_cmd"]
        UR[k] = a
        W[k] = info["w"]
        ms = info["masses"]
        M[k] = [ms[b] for b in names]
        if recorder is not None:
            recorder.on_step(k, info)
        if term or trunc:
            termination = info["termination"]
            break
    s = slice(0, k + 1)
    SAT[1 : k + 1] = np.any(UC[1 : k + 1] != UR[1 : k + 1], axis=1)
    return {"t": T[s], "x": X[s], "x_r": XR[s], "u": U[s], "u_cmd": UC[s], "u_raw": UR[s], "w": W[s],
            "masses": M[s], "mass_names": names, "saturated": SAT[s], "termination": termination,
            "steps": k, "max_steps": N, "wall_s": time.perf_counter() - t0}


def _reference_input(env, t: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None, np.ndarray | None]:
    """(r(t) samples, D_r, A_r) of the env's reference model, or Nones."""
    ref = env.unwrapped.reference
    if ref is None:
        return None, None, None
    if ref.r is None:
        return np.zeros((len(t), ref.D_r.shape[1])), ref.D_r, ref.A_r
    try:
        r = np.asarray(ref.r(t), dtype=float)
        if r.shape[0] != len(t) or r.ndim != 2:
            raise ValueError
    except Exception:  # noqa: BLE001 - scalar-only callables
        r = np.asarray([np.asarray(ref.r(float(s)), dtype=float).reshape(-1) for s in t])
    return r.reshape(len(t), -1), ref.D_r, ref.A_r


def mass_issue(env, design, masses: np.ndarray, names: Sequence[str]) -> str:
    """"" if the run's masses are those the design's model covers, else why not.

    Robust designs (norm-bounded uncertainty) cover the model's ``<param>_range`` entries of
    ``model.meta["params"]``; nominal designs the nominal values there.  Masses map to the
    analytic parameters through the plant's ``params_for_masses``.  Plants without that map
    (ODE plants) or models without ``meta["params"]`` are not checked.
    """
    u = env.unwrapped
    plant = u.plant
    meta = (design.model.meta or {}).get("params") or {}
    if not meta or not hasattr(plant, "params_for_masses") or masses.size == 0:
        return ""
    robust = design.params.get("robust", design.method == "robust") is True
    nominal = u.nominal_values()
    issues = []
    lo, hi = masses.min(axis=0), masses.max(axis=0)
    for i, b in enumerate(names):
        fields = [f for f in _mass_fields(plant, b, nominal) if f in meta]
        for v in sorted({float(lo[i]), float(hi[i])}):
            p = plant.params_for_masses({**nominal, b: v})
            for f in fields:
                val = float(getattr(p, f))
                rng = meta.get(f"{f}_range")
                if robust and rng is not None:
                    if not (rng[0] - 1e-12 <= val <= rng[1] + 1e-12):
                        issues.append(f"{b} mass gives {f} = {val:.4g}, outside the model's range "
                                      f"[{rng[0]:g}, {rng[1]:g}]")
                else:
                    ref = float(meta[f])
                    if abs(val - ref) > 1e-9 * max(1.0, abs(ref)):
                        issues.append(f"{b} mass gives {f} = {val:.4g}, the model's is {ref:g}"
                                      + ("" if robust else " (nominal design)"))
    issues = list(dict.fromkeys(issues))
    if not issues:
        return ""
    return "masses outside the model: " + "; ".join(issues[:3]) + ("; ..." if len(issues) > 3 else "")


def _mass_fields(plant, body: str, nominal: Mapping[str, float]) -> set[str]:
    """The parameter fields that follow ``body``'s mass."""
    p0 = plant.params_for_masses(dict(nominal))
    p1 = plant.params_for_masses({**nominal, body: nominal[body] * 1.5})
    return {f.name for f in dataclasses.fields(p0) if getattr(p0, f.name) != getattr(p1, f.name)}


def measure(traj: Mapping[str, Any], env, source: PolicySource | None = None, *, transient: float | None = None,
            converge_tol: float = 0.1, diverge_factor: float = 10.0) -> dict[str, Any]:
    """Metrics of a recorded episode and the certificate check (``metrics.json``'s content)."""
    from controllers.certificate import check_certificate, no_certificate

    u = env.unwrapped
    n = u.n_x
    design = None if source is None else source.design
    Q = R = None
    if design is not None:
        Q, R = design.params.get("Q"), design.params.get("R")
        Q = None if Q is None or np.asarray(Q).shape != (n, n) else np.asarray(Q, dtype=float)
        R = None if R is None or np.asarray(R).shape != (u.n_u, u.n_u) else np.asarray(R, dtype=float)
    weights = f"Q: {'env' if Q is None else 'design'}, R: {'env' if R is None else 'design'}"
    Q = u.Q if Q is None else Q
    R = u.R if R is None else R
    t = traj["t"]
    x = traj["x"][:, :n]
    met = _metrics.trajectory_metrics(
        t, x, traj["x_r"], traj["u"], Q=Q, R=R, transient=transient, t_final=u.t_final,
        termination=traj["termination"], saturated=traj["saturated"], converge_tol=converge_tol,
        diverge_factor=diverge_factor)
    met["weights"] = weights
    w = traj["w"]
    specs = u.specs
    noise_on = bool(np.any(np.asarray(specs["noise"].std, dtype=float) > 0))
    cond = {"delay": u.tau, "saturated_steps": met["saturated_steps"], "steps": traj["steps"],
            "noise": noise_on, "disturbance": bool(w.size and np.any(w != 0)),
            "termination": traj["termination"], "converge_tol": converge_tol,
            "control_dt": u.control_dt, "physics_dt": u.physics_dt}
    if design is None:
        cert = no_certificate("baseline policy: no certificate" if source is None or source.policy is None
                              else "user policy: no certificate")
    else:
        cond["mass_issue"] = mass_issue(env, design, traj["masses"], traj["mass_names"])
        r, Dr, Ar = _reference_input(env, t)
        cert = check_certificate(design, {"t": t, "x": x, "x_r": traj["x_r"], "u": traj["u"], "w": w,
                                          "r": r, "D_r": Dr, "A_r": Ar}, cond)
    met["certificate"] = cert
    return met


def describe_run(env, traj) -> dict[str, Any]:
    """The run's conditions for metrics.json (env id, specs in words, timing)."""
    u = env.unwrapped
    specs = u.specs
    pert = specs["perturbation"]
    nominal = u.nominal_values()
    m = traj["masses"]
    masses = {b: {"nominal": nominal[b], "min": float(m[:, i].min()), "max": float(m[:, i].max())}
              for i, b in enumerate(traj["mass_names"])}
    dist = specs["disturbance"]
    ref = specs["reference"]
    return {
        "plant": u.plant.name, "control_dt": u.control_dt, "physics_dt": u.physics_dt, "t_final": u.t_final,
        "delay": u.tau, "masses": masses,
        "perturbation": {"scale": dict(pert.scale), "scale_range": {k: list(v) for k, v in pert.scale_range.items()},
                         "schedule": pert.schedule if isinstance(pert.schedule, str) or pert.schedule is None
                         else sorted(pert.schedule)},
        "disturbance": None if not dist.active else {"preset": dist.preset, "entry": dist.entry, "gain": dist.gain},
        "reference": None if not ref.active else (ref.preset or "custom"),
        "noise_std": np.asarray(specs["noise"].std, dtype=float).tolist(),
        "x0": traj["x"][0].tolist(), "x_r0": traj["x_r"][0].tolist(),
        "steps": traj["steps"], "termination": traj["termination"], "wall_s": traj["wall_s"],
    }


def _jsonable(v):
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


# =============================================================================== staging
class _Staging:
    """Write into a temporary folder next to ``out_dir``; move the files in on success only."""

    def __init__(self, out_dir: str | Path):
        self.out = Path(out_dir)
        self.out.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = Path(tempfile.mkdtemp(prefix=f".{self.out.name}.", suffix=".partial", dir=self.out.parent))

    def path(self, name: str) -> Path:
        return self.tmp / name

    def commit(self) -> list[Path]:
        self.out.mkdir(parents=True, exist_ok=True)
        done = []
        for p in sorted(self.tmp.iterdir()):
            dst = self.out / p.name
            os.replace(p, dst)
            done.append(dst)
        shutil.rmtree(self.tmp, ignore_errors=True)
        return done

    def abort(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)


# =============================================================================== one rollout
def prepare(cfg: EpisodeConfig, source: PolicySource, *, video: dict | None = None, lqr_Q=None, lqr_R=None):
    """(env, policy, policy description, env keywords) for one episode."""
    plant = _plant_info(cfg.env_id)
    kw = env_kwargs(cfg, design=source.design, plant=plant)
    extra = {}
    if video is not None and not plant["render"]:
        raise ValueError(f"{cfg.env_id} has no renderer (plant {plant['plant']!r} is simulated without rigid "
                         "bodies): no video")
    if video is not None:
        extra = {"render_mode": "rgb_array", "width": int(video.get("width", 480)),
                 "height": int(video.get("height", 480))}
    env = make_env(cfg.env_id, kw, **extra)
    policy, desc = build_policy(source, env, lqr_Q=lqr_Q, lqr_R=lqr_R)
    return env, policy, desc, kw


def rollout(cfg: EpisodeConfig, source: Any, *, out_dir: str | Path | None = None, video: str | Path | None = None,
            fps: float = 30.0, speed: float = 1.0, width: int = 480, height: int = 480, quality: str = "fast",
            plot: bool = True, transient: float | None = None, converge_tol: float = 0.1,
            lqr_Q=None, lqr_R=None, title: str | None = None) -> dict[str, Any]:
    """One headless episode; with ``out_dir`` write ``metrics.json``, ``trajectory.npz`` and
    ``trajectory.png`` there (and the video to ``video``), all or nothing.

    Returns ``{"metrics": ..., "traj": ..., "files": [...], "video": stats or None}``.
    """
    from envs.video import VideoRecorder

    src = load_source(source)
    vopt = None if video is None else {"width": width, "height": height}
    env, policy, desc, kw = prepare(cfg, src, video=vopt, lqr_Q=lqr_Q, lqr_R=lqr_R)
    stage = _Staging(out_dir) if out_dir is not None else None
    rec = None
    ok = False
    try:
        if video is not None:
            vpath = Path(video)
            if stage is not None and vpath.resolve().parent == Path(out_dir).resolve():
                vpath = stage.path(vpath.name)  # committed with the other files
            rec = VideoRecorder(env, vpath, fps=fps, speed=speed, quality=quality, title=title or src.label)
        traj = run_episode(env, policy, seed=cfg.seed, recorder=rec)
        met = measure(traj, env, src, transient=transient, converge_tol=converge_tol)
        doc = {"env_id": cfg.env_id, "config": cfg.to_dict(), "policy": desc, "run": describe_run(env, traj), **met}
        doc = _jsonable(doc)
        files = []
        if stage is not None:
            with open(stage.path("metrics.json"), "w") as fh:
                json.dump(doc, fh, indent=1)
            np.savez_compressed(stage.path("trajectory.npz"), t=traj["t"], x=traj["x"], x_r=traj["x_r"], u=traj["u"],
                                u_cmd=traj["u_cmd"], u_raw=traj["u_raw"], w=traj["w"], masses=traj["masses"],
                                mass_names=np.array(traj["mass_names"]), saturated=traj["saturated"],
                                termination=np.array(traj["termination"]))
            if plot:
                from plots import plot_trajectory

                plot_trajectory(traj, env, stage.path("trajectory.png"), title=_plot_title(cfg, src, doc))
        vstats = None
        if rec is not None:
            rec.close(ok=True)
            vstats = rec.stats()
            vstats["path"] = str(video)
            doc["video"] = _jsonable(vstats)
            if stage is not None:
                with open(stage.path("metrics.json"), "w") as fh:
                    json.dump(doc, fh, indent=1)
        if stage is not None:
            files = stage.commit()
        ok = True
        return {"metrics": doc, "traj": traj, "files": [str(f) for f in files], "video": vstats, "env_kwargs": kw}
    finally:
        if not ok:
            if rec is not None:
                rec.close(ok=False)
            if stage is not None:
                stage.abort()
        env.close()


def _plot_title(cfg: EpisodeConfig, src: PolicySource, doc: dict) -> str:
    c = doc["certificate"]
    run = doc["run"]
    bits = [f"{cfg.env_id}", src.label]
    if cfg.scenario:
        bits.append(f"scenario {cfg.scenario}")
    if run["delay"]:
        bits.append(f"delay {run['delay'] * 1e3:g} ms")
    if run["perturbation"]["scale"] or run["perturbation"]["schedule"]:
        bits.append("masses perturbed")
    if run["disturbance"]:
        bits.append(f"disturbance {run['disturbance']['preset'] or 'signal'}")
    line2 = ""
    if c["kind"] != "none" and c["bound"] is not None:
        meas = "n/a" if c["measured"] is None else f"{c['measured']:.4g}"
        line2 = (f"certificate {c['kind']}: measured {meas} vs bound {c['bound']:.4g} -> "
                 f"{'holds' if c['holds'] else ('fails' if c['holds'] is False else 'n/a')}"
                 f"{'' if c['applies'] else ' (hypotheses not met)'}")
    return " | ".join(bits) + ("\n" + line2 if line2 else "")


def summary_line(doc: Mapping[str, Any]) -> str:
    """One printable line per rollout."""
    c = doc["certificate"]

    def g(v, f=".4g"):
        return "n/a" if v is None else format(v, f)

    s = (f"{doc['env_id']} [{doc['policy']['label']}]: t = {doc['duration']:.4g} s, "
         f"error after transient {g(doc['error_after_transient'])}, final error {g(doc['final_error'], '.3g')}, "
         f"J = {g(doc['cost_J'])}, max|u| = {g(doc['max_abs_u'])}, "
         f"{'diverged (' + doc['divergence_reason'] + ')' if doc['diverged'] else ('converged' if doc['converged'] else 'bounded, not converged')}")
    if c["kind"] != "none":
        meas = "n/a" if c["measured"] is None else f"{c['measured']:.4g}"
        bound = "n/a" if c["bound"] is None else f"{c['bound']:.4g}"
        s += (f"\n  certificate {c['kind']}: measured {meas} <= bound {bound}: "
              f"{ {True: 'holds', False: 'FAILS', None: 'n/a'}[c['holds']] }"
              + ("" if c["applies"] else f" (does not apply: {'; '.join(c['reasons'])})"))
    return s


# =============================================================================== grids
#: Grid fields (``--grid FIELD=SPEC``) and what they set.
GRID_FIELDS = {
    "mass": "scale of every perturbable body's mass (perturbation.scale.<all bodies>)",
    "mass.<body>": "scale of one body's mass",
    "delay_ms": "input delay, ms (delay.tau / 1000)",
    "delay": "input delay, s",
    "noise_std": "measurement-noise standard deviation",
    "disturbance_gain": "gain of the disturbance (needs --disturbance or a scenario with one)",
    "control_dt_ms": "control period, ms",
    "duration": "episode length, s",
    "init_noise": "half-width of uniform noise on x(0)",
    "x0.<i>": "component i (0-based) of the initial state",
    "param.<name>": "plant parameter (e.g. param.u1_max, param.g)",
    "<kind>.<field>[.<key>]": "any field of a spec: perturbation, delay, disturbance, noise, reference "
                              "(e.g. delay.tau, disturbance.gain, perturbation.scale.link2)",
}


def parse_values(text: str) -> list[float]:
    """``lo:hi:n`` (n points, ends included), ``a,b,c`` or one number."""
    s = text.strip()
    try:
        if ":" in s:
            parts = s.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, k = float(parts[0]), float(parts[1]), int(parts[2])
            if k < 1:
                raise ValueError
            vals = np.linspace(lo, hi, k).tolist()
        else:
            vals = [float(v) for v in s.split(",")]
    except ValueError:
        raise ValueError(f"grid values {text!r}: use lo:hi:n, a,b,c or a number") from None
    if not vals or not all(math.isfinite(v) for v in vals):
        raise ValueError(f"grid values {text!r} must be finite numbers")
    return [float(v) for v in vals]


def parse_grid(items: Iterable[str]) -> list[tuple[str, list[float]]]:
    """``["mass=0.8:1.2:5", "delay_ms=0,24,30"]`` -> [(field, values), ...] (fields checked
    syntactically here, against the env by :func:`validate_grid`)."""
    axes = []
    for it in items:
        if "=" not in it:
            raise ValueError(f"grid {it!r}: use FIELD=lo:hi:n or FIELD=a,b,c")
        name, spec = it.split("=", 1)
        name = name.strip()
        _field_kind(name)
        if any(a == name for a, _ in axes):
            raise ValueError(f"grid field {name!r} given twice")
        axes.append((name, parse_values(spec)))
    return axes


def _field_kind(name: str) -> str:
    simple = {"mass", "delay_ms", "delay", "noise_std", "noise", "disturbance_gain", "control_dt_ms", "duration",
              "t_final", "init_noise"}
    if name in simple:
        return name
    head, _, rest = name.partition(".")
    if rest and head in ("mass", "x0", "param", "params") or (rest and head in _SPEC_KINDS):
        return head
    raise ValueError(f"unknown grid field {name!r}; fields: " + ", ".join(GRID_FIELDS))


def _set_path(d: dict, path: Sequence[str], value) -> None:
    for k in path[:-1]:
        nxt = d.get(k)
        if not isinstance(nxt, dict):
            nxt = {} if nxt is None else _normalize_spec(k, nxt) if k in _SPEC_KINDS else {}
            d[k] = nxt
        d = nxt
    d[path[-1]] = value


def apply_field(kw: dict, name: str, value: float, plant: Mapping[str, Any]) -> dict:
    """A copy of env keywords ``kw`` with grid field ``name`` set to ``value``."""
    kw = copy.deepcopy(kw)
    head = _field_kind(name)
    rest = name.partition(".")[2]
    v = float(value)
    if head == "mass":
        bodies = plant["perturbable"] if not rest else [rest]
        for b in rest and [rest] or bodies:
            if b not in plant["perturbable"]:
                raise ValueError(f"grid field {name!r}: {plant['plant']} has no perturbable {b!r}; "
                                 f"names: {', '.join(plant['perturbable'])}")
        pert = _normalize_spec("perturbation", kw.get("perturbation")) or {}
        sched = pert.get("schedule")
        scheduled = set()
        if isinstance(sched, str):
            from envs.presets import PERTURBATION_SCHEDULES

            if sched in PERTURBATION_SCHEDULES:
                scheduled = set(PERTURBATION_SCHEDULES[sched].bodies)
        elif isinstance(sched, Mapping):
            scheduled = set(sched)
        scale = dict(pert.get("scale") or {})
        free = [b for b in bodies if b not in scheduled]
        if not free:
            raise ValueError(f"grid field {name!r}: {', '.join(bodies)} follow the mass schedule {sched!r}; "
                             "a scale would clash with it")
        for b in free:
            scale[b] = v
        pert["scale"] = scale
        kw["perturbation"] = pert
    elif head in ("delay_ms", "delay") and not rest:
        d = _normalize_spec("delay", kw.get("delay")) or {}
        d["tau"] = v / 1e3 if head == "delay_ms" else v
        kw["delay"] = d
    elif head in ("noise_std", "noise") and not rest:
        kw["noise"] = {**(_normalize_spec("noise", kw.get("noise")) or {}), "std": v}
    elif head == "disturbance_gain" and not rest:
        if kw.get("disturbance") is None:
            raise ValueError("grid field 'disturbance_gain' needs a disturbance (--disturbance PRESET)")
        kw["disturbance"] = {**_normalize_spec("disturbance", kw["disturbance"]), "gain": v}
    elif head == "control_dt_ms":
        kw["control_dt"] = v / 1e3
    elif head in ("duration", "t_final"):
        kw["t_final"] = v
    elif head == "init_noise":
        kw["init_noise"] = v
    elif head == "x0":
        try:
            i = int(rest)
        except ValueError:
            raise ValueError(f"grid field {name!r}: the index after 'x0.' must be an integer") from None
        x0 = list(kw.get("x0") or [0.0] * plant["n_x"])
        if not 0 <= i < len(x0):
            raise ValueError(f"grid field {name!r}: x0 has {len(x0)} entries")
        x0[i] = v
        kw["x0"] = x0
    elif head in ("param", "params"):
        if rest not in plant["params_fields"]:
            raise ValueError(f"grid field {name!r}: {plant['plant']} has no parameter {rest!r}; "
                             f"parameters: {', '.join(plant['params_fields'])}")
        p = kw.get("params") or {}
        p = dict(p) if isinstance(p, Mapping) else {f.name: getattr(p, f.name) for f in dataclasses.fields(p)}
        p[rest] = v
        kw["params"] = p
    else:  # <kind>.<field>[.<key>]
        _set_path(kw, [head] + rest.split("."), v)
    return kw


def validate_grid(env_id: str, base_kw: dict, axes, plant) -> None:
    """Build the env once per grid value (each axis on the base set-up): bad fields or values
    raise ValueError before any episode runs."""
    for name, values in axes:
        for v in values:
            kw = apply_field(base_kw, name, v, plant)
            try:
                env = make_env(env_id, kw)
            except ValueError as exc:
                raise ValueError(f"grid field {name}={v:g}: {exc}") from None
            env.close()


# =============================================================================== sweeps
@dataclass
class _Task:
    index: int
    source: int
    point: tuple
    seed: int


_WORKER: dict[str, Any] = {}


def _worker_init(env_id, sources, base_kw, axes, plant, transient, converge_tol, lqr) -> None:
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    _WORKER.update(env_id=env_id, sources=sources, base_kw=base_kw, axes=axes, plant=plant,
                   transient=transient, converge_tol=converge_tol, lqr=lqr)


def _run_task(task: _Task) -> dict[str, Any]:
    W = _WORKER
    src: PolicySource = W["sources"][task.source]
    kw = W["base_kw"]
    for (name, _), v in zip(W["axes"], task.point):
        kw = apply_field(kw, name, v, W["plant"])
    env = make_env(W["env_id"], kw)
    try:
        policy, _ = build_policy(src, env, lqr_Q=W["lqr"][0], lqr_R=W["lqr"][1])
        traj = run_episode(env, policy, seed=task.seed)
        met = measure(traj, env, src, transient=W["transient"], converge_tol=W["converge_tol"])
    finally:
        env.close()
    met = _jsonable(met)
    return {"index": task.index, "source": task.source, "point": task.point, "seed": task.seed,
            "metrics": met, "wall_s": traj["wall_s"]}


def _row(res: dict, sources, axes) -> dict[str, Any]:
    """One results.csv row: episode, design, grid values, seed, every scalar metric, certificate."""
    met = res["metrics"]
    row: dict[str, Any] = {"episode": res["index"], "design": sources[res["source"]].label}
    for (name, _), v in zip(axes, res["point"]):
        row[name] = v
    row["seed"] = res["seed"]
    for k, v in met.items():
        if k == "certificate":
            continue
        if isinstance(v, list):
            for i, x in enumerate(v):
                row[f"{k}[{i}]"] = x
        else:
            row[k] = v
    c = met["certificate"]
    for k in ("kind", "bound", "measured", "holds", "applies"):
        row[f"certificate_{k}"] = c.get(k)
    row["certificate_reasons"] = "; ".join(c.get("reasons") or [])
    return row


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def _status(rows: list[dict]) -> str:
    """Grid-point status of one design over its episodes."""
    applies = [r["certificate_applies"] for r in rows]
    holds = [r["certificate_holds"] for r in rows]
    if any(a and h is False for a, h in zip(applies, holds)):
        return "certificate failed"
    if all(r["diverged"] for r in rows):
        return "diverged"
    if all(a for a in applies) and all(h for h in holds):
        return "certificate held"
    if all(r["converged"] for r in rows):
        return "stable, certificate not applicable"
    if any(r["diverged"] for r in rows):
        return "diverged in some episodes"
    return "bounded, not converged"


def summarize(rows: list[dict], sources, axes, metric: str) -> dict[str, Any]:
    """summary.json's per-design content."""
    out = {}
    for si, src in enumerate(sources):
        mine = [r for r in rows if r["design"] == src.label]
        pts: dict[tuple, list] = {}
        for r in mine:
            pts.setdefault(tuple(r[a] for a, _ in axes), []).append(r)
        points = []
        lists = {"certificate held": [], "certificate failed": [], "stable, certificate not applicable": [],
                 "diverged": [], "diverged in some episodes": [], "bounded, not converged": []}
        for key, rs in pts.items():
            grid = {a: v for (a, _), v in zip(axes, key)}
            st = _status(rs)
            vals = [r.get(metric) for r in rs if isinstance(r.get(metric), (int, float))]
            reasons = sorted({x for r in rs for x in (r["certificate_reasons"].split("; ") if r["certificate_reasons"] else [])})
            points.append({"grid": grid, "episodes": len(rs), "status": st,
                           "applies": sum(bool(r["certificate_applies"]) for r in rs),
                           "holds": sum(r["certificate_holds"] is True for r in rs),
                           "converged": sum(bool(r["converged"]) for r in rs),
                           "diverged": sum(bool(r["diverged"]) for r in rs),
                           metric: float(np.mean(vals)) if vals else None,
                           "reasons_not_applicable": reasons})
            lists[st].append(grid)
        kind = mine[0]["certificate_kind"] if mine else None
        n_app = sum(bool(r["certificate_applies"]) for r in mine)
        out[src.label] = {
            "source": src.path or src.kind, "certificate_kind": kind, "episodes": len(mine),
            "counts": {
                "certificate_applied": n_app,
                "applied_and_held": sum(bool(r["certificate_applies"]) and r["certificate_holds"] is True for r in mine),
                "applied_and_failed": sum(bool(r["certificate_applies"]) and r["certificate_holds"] is False for r in mine),
                "not_applicable_but_held": sum((not r["certificate_applies"]) and r["certificate_holds"] is True for r in mine),
                "not_applicable_but_stable": sum((not r["certificate_applies"]) and bool(r["converged"]) for r in mine),
                "converged": sum(bool(r["converged"]) for r in mine),
                "diverged": sum(bool(r["diverged"]) for r in mine),
            },
            "held_at": lists["certificate held"], "failed_at": lists["certificate failed"],
            "stable_without_certificate_at": lists["stable, certificate not applicable"],
            "diverged_at": lists["diverged"] + lists["diverged in some episodes"],
            "bounded_not_converged_at": lists["bounded, not converged"],
            "points": points,
        }
    return out


def sweep(cfg: EpisodeConfig, sources: Sequence[Any], grid: Sequence[str] | Sequence[tuple], *, out_dir: str | Path,
          episodes: int = 1, workers: int | None = None, metric: str = "error_after_transient",
          heatmap_axes: Sequence[str] | None = None, transient: float | None = None, converge_tol: float = 0.1,
          progress: bool = True, lqr_Q=None, lqr_R=None, log_color: bool | None = None) -> dict[str, Any]:
    """Every source x grid point x episode; write results.csv, summary.json, heatmap_<design>.png.

    Episode k of a grid point uses seed ``cfg.seed + k`` for every design (common random
    numbers).  Rows are ordered by (design, grid point in axis order, episode) and floats are
    written with ``repr``: the file is byte-identical for any worker count.
    """
    import multiprocessing as mp

    srcs = [load_source(s) for s in sources]
    if not srcs:
        raise ValueError("nothing to evaluate: give at least one --design (or --baseline)")
    labels = [s.label for s in srcs]
    for i, lab in enumerate(labels):  # unique labels
        if labels.count(lab) > 1:
            srcs[i].label = f"{lab}#{labels[:i + 1].count(lab)}"
    axes = parse_grid(grid) if grid and isinstance(grid[0], str) else [(a, list(v)) for a, v in grid]
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    plant = _plant_info(cfg.env_id)
    design0 = next((s.design for s in srcs if s.design is not None), None)
    base_kw = env_kwargs(cfg, design=design0, plant=plant)
    env = make_env(cfg.env_id, base_kw)
    try:
        for s in srcs:  # plant compatibility before anything runs
            if s.design is not None:
                check_compatible(s.design, env, s.label)
            elif s.baseline == "lqr":
                build_policy(s, env, lqr_Q=lqr_Q, lqr_R=lqr_R)
    finally:
        env.close()
    validate_grid(cfg.env_id, base_kw, axes, plant)
    points = list(itertools.product(*[v for _, v in axes])) if axes else [()]
    if metric not in _metrics.METRIC_DOC or metric == "divergence_reason":
        raise ValueError(f"unknown metric {metric!r}; metrics: {', '.join(_metrics.METRIC_DOC)}")
    if heatmap_axes is not None:
        for a in heatmap_axes:
            if a not in [n for n, _ in axes]:
                raise ValueError(f"heat-map axis {a!r} is not a grid field ({', '.join(n for n, _ in axes)})")
    tasks = []
    for si in range(len(srcs)):
        for p in points:
            for e in range(episodes):
                tasks.append(_Task(len(tasks), si, p, cfg.seed + e))
    workers = max(1, min(int(workers or os.cpu_count() or 1), len(tasks)))
    stage = _Staging(out_dir)
    ok = False
    t0 = time.perf_counter()
    try:
        initargs = (cfg.env_id, srcs, base_kw, axes, plant, transient, converge_tol, (lqr_Q, lqr_R))
        t_run = time.perf_counter()
        results = []
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(tasks), desc="episodes", unit="ep", file=sys.stderr, dynamic_ncols=True)
        if workers == 1:
            _worker_init(*initargs)
            for tk in tasks:
                results.append(_run_task(tk))
                bar is not None and bar.update(1)
        else:
            ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
            with ctx.Pool(workers, initializer=_worker_init, initargs=initargs) as pool:
                for res in pool.imap_unordered(_run_task, tasks, chunksize=1):
                    results.append(res)
                    bar is not None and bar.update(1)
        if bar is not None:
            bar.close()
        run_s = time.perf_counter() - t_run
        results.sort(key=lambda r: r["index"])
        rows = [_row(r, srcs, axes) for r in results]
        cols: list[str] = []
        for r in rows:
            for k in r:
                if k not in cols:
                    cols.append(k)
        with open(stage.path("results.csv"), "w", newline="") as fh:
            wr = csv.writer(fh, lineterminator="\n")
            wr.writerow(cols)
            for r in rows:
                wr.writerow([_fmt(r.get(c)) for c in cols])
        summ = {
            "env_id": cfg.env_id, "config": cfg.to_dict(), "grid": {a: v for a, v in axes},
            "episodes_per_point": episodes, "seeds": [cfg.seed + e for e in range(episodes)],
            "metric": metric, "designs": summarize(rows, srcs, axes, metric),
            "timing": {"workers": workers, "episodes": len(tasks), "episodes_s": run_s,
                       "episodes_per_s": len(tasks) / run_s if run_s > 0 else None,
                       "episode_wall_s_mean": float(np.mean([r["wall_s"] for r in results]))},
        }
        with open(stage.path("summary.json"), "w") as fh:
            json.dump(_jsonable(summ), fh, indent=1)
        if axes:
            from plots import plot_heatmap

            hx = list(heatmap_axes) if heatmap_axes else [a for a, _ in axes[:2]]
            for src in srcs:
                mine = [r for r in rows if r["design"] == src.label]
                plot_heatmap(mine, hx, metric, stage.path(f"heatmap_{_safe(src.label)}.png"),
                             title=f"{cfg.env_id} - {src.label}", log=log_color)
        files = stage.commit()
        ok = True
        wall = time.perf_counter() - t0
        return {"rows": rows, "summary": summ, "files": [str(f) for f in files], "wall_s": wall, "run_s": run_s}
    finally:
        if not ok:
            stage.abort()


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)


# =============================================================================== quickstart
def design_manipulator_gc(relaxation: str = "tuan", x0=(0.5, 0.0, -0.5, 0.0), tf: float = 30.0):
    """The 9-rule manipulator guaranteed-cost design of thesis Sec. 3.5.1 (Theorem 3.2):
    Q = 25e3 I, R = diag(0.5, 0.5), reference eq. (3.54)/(3.55), x(0), x_r(0) of the thesis."""
    from controllers.lmi import guaranteed_cost_tracking, reference_energy
    from envs.presets import REFERENCES
    from models.library import get_model

    spec = REFERENCES["eq3.54"].spec
    energy = reference_energy(lambda t: np.asarray(spec.r(t), dtype=float), tf)
    return guaranteed_cost_tracking(get_model("two_link_9rule"), 25e3 * np.eye(4), np.diag([0.5, 0.5]),
                                    np.asarray(spec.A_r, dtype=float), list(x0), list(spec.x0), energy,
                                    relaxation=relaxation)


def quickstart(out_dir: str | Path = "runs/quickstart", *, relaxation: str = "tuan", duration: float | None = None,
               fps: float = 30.0, width: int = 480, height: int = 480, log=print) -> dict[str, Any]:
    """Design (Sec. 3.5.1), roll out on TSFuzzy/TwoLink-v0 with eq. 3.54/3.55, write design.json,
    metrics.json, trajectory.npz, trajectory.png and video.mp4 into ``out_dir``."""
    out = Path(out_dir)
    t0 = time.perf_counter()
    log("designing the 9-rule guaranteed-cost controller (thesis Sec. 3.5.1, Theorem 3.2) ...")
    des = design_manipulator_gc(relaxation=relaxation)
    t1 = time.perf_counter()
    log(des.summary())
    log(f"  ({t1 - t0:.1f} s)")
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", duration=duration)
    log("rolling out on TSFuzzy/TwoLink-v0 (reference eq. 3.54/3.55, 1 ms physics and control) with video ...")
    res = rollout(cfg, PolicySource("gc_9rule", design=des, path=str(out / "design.json")), out_dir=out,
                  video=out / "video.mp4", fps=fps, width=width, height=height, title="9-rule GC (Sec. 3.5.1)")
    from _cli import atomic_write

    with atomic_write(out / "design.json") as fh:
        json.dump(des.to_dict(), fh, indent=1)
    t2 = time.perf_counter()
    log(summary_line(res["metrics"]))
    v = res["video"]
    log(f"  video: {v['frames']} frames {v['size'][0]}x{v['size'][1]} at {v['fps']:g} fps "
        f"(rendered at {v['frames_per_s']:.0f} frames/s)")
    files = sorted({str(out / "design.json"), str(out / "video.mp4"), *res["files"]})
    log(f"wrote {', '.join(files)} in {t2 - t0:.1f} s")
    res["design"] = des
    res["timing"] = {"design_s": t1 - t0, "rollout_s": t2 - t1, "total_s": t2 - t0}
    return res


# =============================================================================== benchmark
class _Replay:
    """Replays recorded actions (row k+1 at call k)."""

    def __init__(self, actions):
        self.a = [np.array(r) for r in actions[1:]]
        self.k = 0

    def __call__(self, obs):
        a = self.a[self.k]
        self.k += 1
        return a


def benchmark(design=None, *, duration: float = 20.0, repeats: int = 3, sweep_episodes: int = 8,
              video_frames: int = 60, size: int = 480, log=None) -> dict[str, Any]:
    """Throughput figures behind ``scripts/bench_rollout.py`` (all measured in this one call).

    * episodes/s of a ``duration`` s episode at 1 ms physics = 1 ms control with the 9-rule PDC
      policy on TSFuzzy/TwoLink-v0 (thesis_3.5.1 set-up), one core: the loop alone, the loop with
      a zero policy (the env's share), and loop + metrics + certificate (best of ``repeats``);
    * sweep throughput (``sweep_episodes`` such episodes) with 1 and 2 workers and their ratio;
    * video frames/s at ``size`` x ``size``: render only (fast and full quality) and the
      recorder's render + overlay + H.264 encode.
    """
    from envs.video import VideoRecorder

    say = log or (lambda *_: None)
    if design is None:
        say("designing the 9-rule guaranteed-cost controller (tanaka_wang relaxation) ...")
        design = design_manipulator_gc(relaxation="tanaka_wang")
    src = load_source(design, label="gc_9rule")
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1", duration=duration)
    env, policy, _, _ = prepare(cfg, src)
    res: dict[str, Any] = {"duration": duration, "physics_dt": env.unwrapped.physics_dt,
                           "control_dt": env.unwrapped.control_dt, "steps": env.unwrapped.max_steps}
    best = {"loop": math.inf, "zero": math.inf, "full": math.inf}
    say(f"timing {repeats} x 3 episodes of {duration:g} s ...")
    for _ in range(repeats):
        t0 = time.perf_counter()
        traj = run_episode(env, policy, seed=0)
        t1 = time.perf_counter()
        measure(traj, env, src)
        t2 = time.perf_counter()
        replay = _Replay(traj["u_raw"])  # the same actions without the policy: the env's share
        t2 = time.perf_counter()
        run_episode(env, replay, seed=0)
        t3 = time.perf_counter()
        best["loop"] = min(best["loop"], t1 - t0)
        best["full"] = min(best["full"], t2 - t0)
        best["zero"] = min(best["zero"], t3 - t2)
    env.close()
    res.update({f"episode_s_{k}": v for k, v in best.items()})
    res["policy_call_us"] = (best["loop"] - best["zero"]) / res["steps"] * 1e6
    with tempfile.TemporaryDirectory() as tmp:
        for w in (1, 2):
            say(f"sweep of {sweep_episodes} episodes with {w} worker(s) ...")
            k = max(1, sweep_episodes // 2)
            out = sweep(cfg, [src], [f"mass=0.95:1.05:{k}"], out_dir=Path(tmp) / f"w{w}",
                        episodes=max(1, sweep_episodes // k), workers=w, progress=False)
            n = out["summary"]["timing"]["episodes"]
            res[f"sweep_{w}_episodes"] = n
            res[f"sweep_{w}_wall_s"] = out["wall_s"]
            res[f"sweep_{w}_run_s"] = out["run_s"]
            res[f"sweep_{w}_eps"] = n / out["run_s"]
    res["sweep_scaling"] = res["sweep_2_eps"] / res["sweep_1_eps"]
    say(f"video: {video_frames} frames at {size}x{size} ...")
    for q in ("fast", "full"):
        e = make_env(cfg.env_id, env_kwargs(cfg, design=src.design), render_mode="rgb_array", width=size, height=size)
        u = e.unwrapped
        if q == "fast":
            u.model.vis.quality.offsamples = 0
        u.reset(seed=0)
        u.render()
        if q == "fast":
            import mujoco

            u._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
            u._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        a = np.zeros(u.n_u)
        t0 = time.perf_counter()
        for _ in range(video_frames):
            u.step(a)
            u.render()
        res[f"render_fps_{q}"] = video_frames / (time.perf_counter() - t0)
        e.close()
    with tempfile.TemporaryDirectory() as tmp:
        fps = 30.0
        vcfg = dataclasses.replace(cfg, duration=(video_frames - 1) / fps)
        env, policy, _, _ = prepare(vcfg, src, video={"width": size, "height": size})
        rec = VideoRecorder(env, Path(tmp) / "bench.mp4", fps=fps, title="bench")
        t0 = time.perf_counter()
        run_episode(env, policy, seed=0, recorder=rec)
        rec.close()
        wall = time.perf_counter() - t0
        env.close()
        res["video_frames"] = rec.n_frames
        res["video_fps_recorder"] = rec.fps_rendered
        res["video_fps_wall"] = rec.n_frames / wall
    return res


def benchmark_report(res: Mapping[str, Any]) -> str:
    """The figures of :func:`benchmark` side by side."""
    d = res["duration"]
    L = [f"TSFuzzy/TwoLink-v0, 9-rule PDC (guaranteed cost, Sec. 3.5.1), {d:g} s episodes, "
         f"physics {res['physics_dt'] * 1e3:g} ms, control {res['control_dt'] * 1e3:g} ms ({res['steps']} steps)",
         f"{'what':64s} {'s/episode':>10s} {'episodes/s':>11s} {'x real time':>11s}"]

    def row(name, s):
        L.append(f"{name:64s} {s:10.3f} {1 / s:11.3f} {d / s:11.1f}")

    row("episode loop replaying the actions (env + recording), 1 core", res["episode_s_zero"])
    row("episode loop, 9-rule PDC policy, 1 core", res["episode_s_loop"])
    row("episode + metrics + certificate, 1 core", res["episode_s_full"])
    L.append(f"PDC policy call: {res['policy_call_us']:.1f} us per step (PDC loop minus replay loop)")
    L.append(f"{'sweep (rollout + metrics + certificate per episode)':46s} {'episodes':>9s} {'episodes/s':>11s} "
             f"{'run s':>7s} {'total s':>8s}")
    for w in (1, 2):
        L.append(f"{'  ' + str(w) + ' worker(s)':46s} {res[f'sweep_{w}_episodes']:9d} {res[f'sweep_{w}_eps']:11.3f} "
                 f"{res[f'sweep_{w}_run_s']:7.2f} {res[f'sweep_{w}_wall_s']:8.2f}")
    L.append("  (episodes/s over the episode phase; total adds set-up, grid validation, CSV, summary, heat map)")
    L.append(f"sweep scaling 2 workers / 1 worker: {res['sweep_scaling']:.2f} (ideal 2.00 on 2 free cores)")
    L.append(f"video 480x480: render only {res['render_fps_fast']:.1f} frames/s (fast quality), "
             f"{res['render_fps_full']:.1f} frames/s (full: shadows, reflections, 4x multisampling)")
    L.append(f"video recorder (render + text overlay + H.264 encode + physics): {res['video_fps_recorder']:.1f} "
             f"frames/s, {res['video_fps_wall']:.1f} frames/s wall ({res['video_frames']} frames)")
    return "\n".join(L)
