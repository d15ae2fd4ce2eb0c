"""The testbed's end-to-end path for one episode: source -> policy -> env -> episode -> metrics
-> certificate -> files.  Sweeps over grids: :mod:`envs.sweep`.

``envs`` never imports ``controllers``: what drives the plant is a *source* with the duck-typed
:class:`Source` protocol below (``controllers.evaluation`` provides the design and baseline
sources, ``controllers.evaluation.load_source`` builds one from a design file or a name).

Control period.  The designs are continuous-time; the testbed holds the policy's output over
one *physics* step by default (control_dt = physics_dt = 1 ms for the MuJoCo plants), so the
sampled-data loop is the designed one to within O(1 ms).  Measured with the 9-rule
guaranteed-cost manipulator design (Sec. 3.5.1): 1, 5 and 10 ms zero-order hold give the
same tracking error (0.0095 rad), 20 ms diverges; pass ``control_dt`` (s) to study it.  The
defaults and their differences from ``gym.make``'s: :mod:`envs.config`.

Physics step: a source may state the largest physics step that resolves its closed loop;
:func:`envs.physics_step.resolve_step` picks or refuses the step by that requirement before the
env is built (the decision is recorded in ``metrics.json`` under ``"physics_step"``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Callable, Mapping, Protocol, runtime_checkable

import numpy as np

from tsfuzzy.models.io import StagingDir, check_file_target, to_jsonable

from . import metrics as _metrics
from .config import EpisodeConfig, env_kwargs, make_env, plant_info
from .episode import run_episode
from .physics_step import env_integrator, resolve_step

__all__ = ["Source", "PolicySource", "prepare", "run_conditions", "measure", "describe_run", "rollout", "summary_line",
           "run_report", "planned_run"]


@runtime_checkable
class Source(Protocol):
    """What drives the plant in a testbed episode (implemented by ``controllers.evaluation``).

    ``label``/``kind``/``path`` name it in results; ``defaults(n_x)`` gives env keywords it
    suggests (e.g. ``{"x0": ...}``); ``cost_weights(n_x, n_u)`` the (Q, R) of the realized cost
    (None: the env's); ``policy_for(env)`` -> (``policy(obs) -> action``, description dict),
    raising ValueError if it does not fit the env's plant; ``assess(traj, conditions)`` -> the
    certificate entry ``{kind, bound, measured, holds, applies, reasons, ...}``.

    Optional (read with ``getattr``, not part of the structural check):
    ``step_requirement(integrator) -> {"max_step": s, ...} | None`` -- the largest physics step
    (s) that resolves the source's closed loop with that integrator (module docstring);
    ``prepare_margins(runs)`` -- compute what judging these planned runs needs (:func:`planned_run`;
    a design's certified margins) before a sweep sends the source to its workers;
    ``operating_point(n_x) -> (x_eq, u_eq) | None`` -- the equilibrium a regulation law drives the
    plant to (a model identified about it): the metrics measure e = x - x_eq, u - u_eq there.
    """

    label: str
    kind: str

    def defaults(self, n_x: int) -> dict: ...

    def cost_weights(self, n_x: int, n_u: int) -> tuple: ...

    def policy_for(self, env) -> tuple[Callable, dict]: ...

    def assess(self, traj: Mapping[str, Any], conditions: Mapping[str, Any]) -> dict: ...


class PolicySource:
    """A plain callable ``policy(obs) -> action`` as a source (no certificate)."""

    kind = "policy"
    path = None

    def __init__(self, policy: Callable, label: str | None = None):
        self.policy = policy
        self.label = label or type(policy).__name__

    def defaults(self, n_x: int) -> dict:
        return {}

    def cost_weights(self, n_x: int, n_u: int) -> tuple:
        return None, None

    def policy_for(self, env) -> tuple[Callable, dict]:
        return self.policy, {"label": self.label, "kind": self.kind}

    def assess(self, traj, conditions) -> dict:
        return {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False,
                "reasons": ["user policy: no certificate"]}


def _as_source(source: Any) -> Source:
    """``source`` itself if it is a :class:`Source`; a callable becomes a :class:`PolicySource`."""
    if isinstance(source, Source):
        return source
    if callable(source):
        return PolicySource(source)
    raise TypeError(f"{source!r} is not a policy source (needs label, kind, defaults, cost_weights, policy_for, "
                    "assess); build one with controllers.evaluation.load_source")


def prepare(cfg: EpisodeConfig, source: Source, *, video: Mapping | None = None):
    """(env, policy, policy description, env keywords) for one episode of ``source``."""
    plant = plant_info(cfg.env_id)
    kw = env_kwargs(cfg, defaults=source.defaults(plant["n_x"]), plant=plant)
    extra = {}
    if video is not None and not plant["render"]:
        raise ValueError(f"{cfg.env_id} has no renderer (plant {plant['plant']!r} is simulated without rigid "
                         "bodies): no video")
    if video is not None:
        extra = {"render_mode": "rgb_array", "width": int(video.get("width", 480)),
                 "height": int(video.get("height", 480))}
    env = make_env(cfg.env_id, kw, **extra)
    try:
        policy, desc = source.policy_for(env)
    except BaseException:
        env.close()
        raise
    return env, policy, desc, kw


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


def run_conditions(env, traj: Mapping[str, Any], met: Mapping[str, Any], converge_tol: float) -> dict[str, Any]:
    """The run's conditions a certificate check needs (delay, saturation, noise, disturbance,
    termination, timing; the analytic plant and nominal masses for the mass check)."""
    u = env.unwrapped
    w = traj["w"]
    noise_on = bool(np.any(np.asarray(u.specs["noise"].std, dtype=float) > 0))
    return {"delay": u.tau, "saturated_steps": met["saturated_steps"], "steps": traj["steps"],
            "noise": noise_on, "disturbance": bool(w.size and np.any(w != 0)),
            "termination": traj["termination"], "converge_tol": converge_tol,
            "control_dt": u.control_dt, "physics_dt": u.physics_dt, "integrator": env_integrator(u),
            "plant": u.plant, "nominal_masses": u.nominal_values()}


def planned_run(env) -> dict[str, Any] | None:
    """What a source needs to judge a run before it runs (``source.prepare_margins``: a design
    computes the margin certificates the sweep's grid needs once, before the workers start):
    ``{"plant", "nominal_masses", "masses" (k, bodies), "mass_names", "delay"}`` with the masses
    the run will see (a constant scale; both ends of a random scale range).  None for a mass
    schedule (known only as the run goes)."""
    u = env.unwrapped
    pert = u.specs["perturbation"]
    if pert.schedule is not None:
        return None
    nominal = u.nominal_values()
    names = tuple(nominal)
    rows = [[], []]
    for b in names:
        lo, hi = pert.scale_range.get(b, (pert.scale.get(b, 1.0),) * 2)
        rows[0].append(nominal[b] * float(lo))
        rows[1].append(nominal[b] * float(hi))
    return {"plant": u.plant, "nominal_masses": nominal, "masses": np.array(rows), "mass_names": names,
            "delay": float(u.tau)}


def measure(traj: Mapping[str, Any], env, source: Source | None = None, *, transient: float | None = None,
            converge_tol: float = 0.1, diverge_factor: float = 10.0) -> dict[str, Any]:
    """Metrics of a recorded episode (:func:`envs.metrics.trajectory_metrics`) and the source's
    assessment of it (``metrics.json``'s content)."""
    u = env.unwrapped
    n = u.n_x
    Q, R = (None, None) if source is None else source.cost_weights(n, u.n_u)
    weights = f"Q: {'env' if Q is None else 'design'}, R: {'env' if R is None else 'design'}"
    Q = u.Q if Q is None else Q
    R = u.R if R is None else R
    t = traj["t"]
    x = traj["x"][:, :n]
    target = traj["x_r"]
    op = _operating_point(source, n) if u.reference is None else None
    if op is not None:  # regulation to the design's operating point: e = x - x_eq (and u - u_eq)
        target = target + op[0]
    met = _metrics.trajectory_metrics(
        t, x, target, traj["u"] if op is None else traj["u"] - op[1], Q=Q, R=R, transient=transient,
        t_final=u.t_final,
        termination=traj["termination"], saturated=traj["saturated"], converge_tol=converge_tol,
        diverge_factor=diverge_factor)
    met["weights"] = weights
    met.update(_metrics.cart_drift(traj["x"], tuple(u.plant.state_labels) + tuple(u.plant.extra_labels)))
    if source is None:
        met["certificate"] = {"kind": "none", "bound": None, "measured": None, "holds": None, "applies": False,
                              "reasons": ["baseline policy: no certificate"]}
        return met
    r, Dr, Ar = _reference_input(env, t)
    tr = {"t": t, "x": x, "x_r": traj["x_r"], "u": traj["u"], "w": traj["w"], "r": r, "D_r": Dr, "A_r": Ar,
          "masses": traj["masses"], "mass_names": traj["mass_names"], "x_full": traj["x"]}
    met["certificate"] = source.assess(tr, run_conditions(env, traj, met, converge_tol))
    return met


def _operating_point(source, n: int):
    """(x_eq, u_eq) the source regulates to (``source.operating_point(n_x)``, optional), or None."""
    fn = getattr(source, "operating_point", None)
    op = fn(n) if callable(fn) else None
    if op is None:
        return None
    return np.asarray(op[0], dtype=float).reshape(n), np.asarray(op[1], dtype=float).reshape(-1)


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


def _write_files(stage: StagingDir, traj, env, doc, plot: bool, title: str) -> None:
    stage.write_json("metrics.json", doc)
    with stage.naming("trajectory.npz"):
        _save_npz(stage, traj)
    if plot:
        from .plots import plot_trajectory

        with stage.naming("trajectory.png"):
            plot_trajectory(traj, env, stage.path("trajectory.png"), title=title)


def _save_npz(stage: StagingDir, traj) -> None:
    np.savez_compressed(stage.path("trajectory.npz"), t=traj["t"], x=traj["x"], x_r=traj["x_r"], u=traj["u"],
                        u_cmd=traj["u_cmd"], u_raw=traj["u_raw"], w=traj["w"], masses=traj["masses"],
                        mass_names=np.array(traj["mass_names"]), saturated=traj["saturated"],
                        termination=np.array(traj["termination"]),
                        **({"x_hat": traj["x_hat"]} if "x_hat" in traj else {}))


def rollout(cfg: EpisodeConfig, source: Source, *, out_dir: str | Path | None = None, video: str | Path | None = None,
            fps: float = 30.0, speed: float = 1.0, width: int = 480, height: int = 480, quality: str = "fast",
            plot: bool = True, transient: float | None = None, converge_tol: float = 0.1,
            title: str | None = None, allow_coarse_step: bool = False) -> dict[str, Any]:
    """One headless episode of ``source`` (a :class:`Source`); with ``out_dir`` write
    ``metrics.json``, ``trajectory.npz`` and ``trajectory.png`` there (and the video to
    ``video``), all or nothing; ``out_dir`` holds exactly this run afterwards
    (:class:`models.io.StagingDir`: an earlier run there is replaced, other content refused).
    Before the episode runs: ``transient`` within the episode and ``converge_tol`` > 0
    (:func:`envs.guards.check_measure_options`), the video path not a special file, and the
    memory the episode needs against what is free (:func:`envs.guards.check_memory`).
    The physics step follows the source's requirement (:func:`resolve_step`; ``allow_coarse_step``
    runs a user's coarser step anyway, recorded as a broken hypothesis of the certificate).

    Returns ``{"metrics": ..., "traj": ..., "files": [...], "video": stats or None, "env_kwargs": ...}``.
    """
    from .guards import check_measure_options, check_memory, episode_bytes
    from .video import VideoRecorder

    src = _as_source(source)
    cfg, step_rec = resolve_step(cfg, src, allow_coarse_step=allow_coarse_step)
    if video is not None:
        check_file_target(video)
    vopt = None if video is None else {"width": width, "height": height}
    env, policy, desc, kw = prepare(cfg, src, video=vopt)
    stage = None
    rec = None
    ok = False
    try:
        check_measure_options(transient, converge_tol, [env.unwrapped.t_final])
        check_memory(*episode_bytes(env))
        stage = StagingDir(out_dir) if out_dir is not None else None
        if video is not None:
            vpath = check_file_target(video)  # a symlink is written through
            if stage is not None and vpath.resolve().parent == Path(out_dir).resolve():
                vpath = stage.path(vpath.name)  # committed with the other files
            rec = VideoRecorder(env, vpath, fps=fps, speed=speed, quality=quality, title=title or src.label)
        traj = run_episode(env, policy, seed=cfg.seed, recorder=rec)
        met = measure(traj, env, src, transient=transient, converge_tol=converge_tol)
        doc = to_jsonable({"env_id": cfg.env_id, "config": cfg.to_dict(), "policy": desc,
                           "run": describe_run(env, traj), **met})
        if step_rec is not None:
            doc["physics_step"] = to_jsonable(step_rec)
        vstats = None
        if rec is not None:
            rec.close(ok=True)
            vstats = rec.stats()
            vstats["path"] = str(video)
            doc["video"] = to_jsonable(vstats)
        files = []
        if stage is not None:
            _write_files(stage, traj, env, doc, plot, plot_title(cfg, src.label, doc))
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


def _relation(c: Mapping[str, Any]) -> str:
    """"measured M >= bound B" with the relation that is true (a check states its ``sense``:
    ">=" for a decay rate, "<=" for a bound the measurement must stay under)."""
    sense = c.get("sense", "<=")
    meas = "n/a" if c["measured"] is None else f"{c['measured']:.4g}"
    bound = "n/a" if c["bound"] is None else f"{c['bound']:.4g}"
    op = sense if c["holds"] is not False else {"<=": ">", ">=": "<", "<": ">="}.get(sense, "vs")
    return f"measured {meas} {op if c['holds'] is not None else 'vs'} bound {bound}"


def _verdict(c: Mapping[str, Any]) -> str:
    if c["kind"] == "none":
        return c.get("verdict", "no certificate")
    v = c.get("verdict") or ("not covered" if not c["applies"] else
                             {True: "certified", False: "FAILED", None: "n/a"}[c["holds"]])
    return (f"{v} (applies: {'yes' if c['applies'] else 'no'}, holds: "
            f"{ {True: 'yes', False: 'NO', None: 'n/a'}[c['holds']] })")


def run_report(doc: Mapping[str, Any]) -> dict[str, str]:
    """The run's verdicts in words, one entry per line of :func:`summary_line` (also the plot
    title's): ``tracks`` (error after the transient against the stated tolerance), ``saturation``,
    ``cart`` (plants with a cart), ``certificate`` (claim, measured against bound, applies / holds)
    and ``hypotheses`` (the broken ones, or the margin certificates that cover the run)."""
    def g(v, f=".4g"):
        return "n/a" if v is None else format(v, f)

    out = {}
    tol = doc.get("tracking_tolerance")
    # (over every state, velocities included: a task's own verdict, e.g. the main job's joint angles, may differ)
    out["tracks"] = (f"tracks: {'yes' if doc.get('tracks') else 'NO'} (max_i |e_i| after the transient, all "
                     f"states: {g(doc.get('error_after_transient'))} vs tolerance {g(tol)})")
    steps = (doc.get("run") or {}).get("steps")
    out["saturation"] = f"saturated steps: {doc.get('saturated_steps', 0)}" + (f" of {steps}" if steps else "")
    if doc.get("cart_max_abs_position") is not None:
        out["cart"] = (f"cart: max |position| {g(doc['cart_max_abs_position'])} m, final position "
                       f"{g(doc.get('cart_final_position'))} m, final velocity {g(doc.get('cart_final_velocity'))} m/s")
    c = doc["certificate"]
    if c["kind"] != "none":
        claim = c["kind"] + (f" (margin certificates; the design's {c['design_check']['kind']} does not apply)"
                             if c.get("covered_by") else "")
        out["certificate"] = f"certificate {claim}: {_relation(c)}: {_verdict(c)}"
    else:
        out["certificate"] = f"certificate: none ({'; '.join(c.get('reasons') or [])})"
    if c["kind"] != "none" and c.get("reasons"):
        out["hypotheses"] = "broken hypotheses: " + "; ".join(c["reasons"])
    elif c.get("covered_by"):
        out["hypotheses"] = "covered by: " + "; ".join(c["covered_by"])
    return out


def plot_title(cfg: EpisodeConfig, label: str, doc: Mapping[str, Any]) -> str:
    """The trajectory figure's title: set-up on line 1, then tracks / saturation / certificate
    and the broken hypotheses (:func:`run_report`)."""
    run = doc["run"]
    bits = [f"{cfg.env_id}", label]
    if cfg.scenario:
        bits.append(f"scenario {cfg.scenario}")
    if run["delay"]:
        bits.append(f"delay {run['delay'] * 1e3:g} ms")
    if run["perturbation"]["scale"] or run["perturbation"]["schedule"]:
        bits.append("masses perturbed")
    if run["disturbance"]:
        bits.append(f"disturbance {run['disturbance']['preset'] or 'signal'}")
    rep = run_report(doc)
    lines = [" | ".join(bits), f"{rep['tracks']}; {rep['saturation']}"] + ([rep["cart"]] if "cart" in rep else [])
    lines.append(rep["certificate"])
    if "hypotheses" in rep:
        h = rep["hypotheses"]
        lines.append(h if len(h) <= 160 else h[:157] + "...")
    return "\n".join(lines)


def summary_line(doc: Mapping[str, Any]) -> str:
    """The rollout's printout: one line of results, then tracks, saturation, the cart's drift
    (plants with a cart), the certificate and the broken hypotheses (:func:`run_report`)."""
    def g(v, f=".4g"):
        return "n/a" if v is None else format(v, f)

    state = ("diverged (" + doc["divergence_reason"] + ")" if doc["diverged"]
             else ("converged" if doc["converged"] else "bounded, not converged"))
    s = (f"{doc['env_id']} [{doc['policy']['label']}]: t = {doc['duration']:.4g} s, "
         f"error after transient {g(doc['error_after_transient'])}, final error {g(doc['final_error'], '.3g')}, "
         f"J = {g(doc['cost_J'])}, max|u| = {g(doc['max_abs_u'])}, {state}")
    return s + "".join(f"\n  {v}" for v in run_report(doc).values())
