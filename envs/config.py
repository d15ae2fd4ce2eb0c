"""One episode's set-up as plain data (:class:`EpisodeConfig`) and its translation into env keywords.

Vocabulary and defaults
-----------------------
One name per quantity: the env keyword (``gymnasium.make(id, **kw)``, :func:`envs.make_env`,
``reset(options=)`` for the specs) is also the :class:`EpisodeConfig` field, the CLI flag
(``_`` written ``-``) and the sweep's grid field (:mod:`envs.grid`); every time is in seconds.
Where a keyword is a spec (a dict), the grid reaches into it with a path (``delay.tau``,
``perturbation.scale.link2``) and the config and CLI have the named shorthands of the table:

==================  ====================  ======================  ========================  ===========================
env keyword         EpisodeConfig field   CLI flag                grid field                default: gym.make / testbed
==================  ====================  ======================  ========================  ===========================
``perturbation``    ``mass_scale``,       ``--mass-scale``,       ``mass``,                 none / none
                    ``mass_schedule``     ``--mass-schedule``     ``mass.<body>``,
                                                                  ``perturbation.*``
``delay`` (s)       ``delay``             ``--delay``             ``delay``, ``delay.*``    0 / 0
``disturbance``     ``disturbance``,      ``--disturbance``,      ``disturbance_gain``,     none / none
                    ``disturbance_gain``  ``--disturbance-gain``  ``disturbance.*``
``reference``       ``reference``         ``--reference``         ``reference.*``           none / none
``noise`` (std)     ``noise``             ``--noise``             ``noise``, ``noise.std``  0 / 0
``t_final`` (s)     ``t_final``           ``--t-final``           ``t_final``               10 s / scenario's
``control_dt`` (s)  ``control_dt``        ``--control-dt``        ``control_dt``            5 ms / **physics_dt**
``physics_dt`` (s)  ``physics_dt``        ``--physics-dt``        --                        1 ms / same
``x0``              ``x0``                ``--x0``                ``x0.<i>``                plant's / **design's x(0)**
``init_noise``      ``init_noise``        ``--init-noise``        ``init_noise``            **0.01** / **0**
``params``          ``params``            ``--param NAME=V``      ``params.<name>``         plant's / same
``domain``          ``domain``            ``--no-domain``         --                        plant's / same
``scenario``        ``scenario``          ``--scenario``          --                        none / none
==================  ====================  ======================  ========================  ===========================

(``gym.make``'s times and ``init_noise`` are the plant's defaults, e.g. 5 ms control on MuJoCo.)

The testbed's defaults differ from ``gym.make``'s in three places, for these reasons:
``control_dt`` is one physics step because the LMI designs are continuous-time (a 20 ms
zero-order hold destabilizes the 9-rule manipulator design; 5 ms is a reasonable RL step);
``init_noise`` is 0 because a rollout should start where the user says (the certificates are
recomputed for the actual x(0) either way; RL training wants a spread of starts); and x(0)
falls back to the design's ``params["x0"]``.
"""
from __future__ import annotations

import copy
import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

from .specs import SPEC_KINDS, coerce_spec

__all__ = ["EpisodeConfig", "env_kwargs", "plant_info", "make_env"]


@dataclass
class EpisodeConfig:
    """One episode's set-up, with the fields of the module table.

    Attributes
    ----------
    env_id : registered id (``envs.ENV_IDS``).
    scenario : a scenario of :data:`envs.presets.SCENARIOS` for this plant (the seed's
        set-up); the other fields override it kind by kind (a mass field replaces the
        scenario's perturbation, a delay field its delay, ...).
    mass_scale : body -> factor; the key ``"*"`` scales every perturbable body.
    mass_schedule : a preset of :data:`envs.presets.PERTURBATION_SCHEDULES` (time-varying masses).
    delay : input delay on every input, s.
    disturbance, disturbance_gain : preset of :data:`envs.presets.DISTURBANCES` and its gain.
    reference : preset of :data:`envs.presets.REFERENCES`.
    noise : measurement-noise standard deviation (plant states).
    t_final : episode length, s (the env's / scenario's by default).
    control_dt, physics_dt : control period and physics step, s (control = physics by default).
    x0 : initial seed state (default: the scenario's, else the source's, else the env's).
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
    delay: float | None = None
    disturbance: str | None = None
    disturbance_gain: float | None = None
    reference: str | None = None
    noise: float | None = None
    t_final: float | None = None
    control_dt: float | None = None
    physics_dt: float | None = None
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


def make_env(env_id: str, kwargs: Mapping[str, Any], **extra):
    """:func:`envs.make_env` with every user error a ValueError (unknown id, keyword or parameter)."""
    from . import make_env as _make
    from .targets import resolve

    resolve(env_id)  # ValueError naming an unknown id
    try:
        return _make(env_id, **dict(kwargs), **extra)
    except TypeError as exc:  # unknown keyword or parameter name
        raise ValueError(f"{env_id}: {exc}") from None


@functools.lru_cache(maxsize=None)
def _plant_info(env_id: str) -> tuple:
    env = make_env(env_id, {})
    u = env.unwrapped
    info = {"plant": u.plant.name, "n_x": u.n_x, "n_u": u.n_u, "perturbable": tuple(u.perturbable),
            "physics_dt": u.physics_dt, "params_fields": tuple(f.name for f in dataclasses.fields(u.plant.params)),
            "render": "rgb_array" in u.metadata.get("render_modes", ()),
            # a plant spec's (or gymnasium env's) control period is part of the plant: the default
            "control_dt": u.control_dt if getattr(u.plant, "spec", None) is not None else None}
    env.close()
    return tuple(info.items())


def plant_info(env_id: str) -> dict:
    """Plant name, sizes, perturbable names, default physics step, parameter names, whether
    the env renders and the plant's own control period (plant specs and gymnasium targets; None:
    the testbed's one physics step) -- built once per id and cached."""
    return dict(_plant_info(env_id))


def _perturbation(cfg: EpisodeConfig, plant: Mapping[str, Any]) -> dict[str, Any]:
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
            from .presets import PERTURBATION_SCHEDULES

            sched = PERTURBATION_SCHEDULES.get(cfg.mass_schedule)
            if sched is not None:
                for b in sched.bodies:
                    if b not in cfg.mass_scale:
                        pert["scale"].pop(b, None)
                if not pert["scale"]:
                    raise ValueError(f"every perturbable body follows the mass schedule {cfg.mass_schedule!r}; "
                                     "a mass scale would clash with it")
    return pert


def _has_reference(kw: Mapping[str, Any]) -> bool:
    """True if the env keywords ``kw`` define a reference model."""
    return coerce_spec("reference", kw.get("reference")).active


def env_kwargs(cfg: EpisodeConfig, *, defaults: Mapping[str, Any] | None = None,
               plant: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The env keywords of ``cfg`` (module table): the scenario resolved, specs as dicts.

    ``defaults`` are keywords a policy source suggests (``source.defaults(n_x)``, e.g. the
    design's ``x0``); they apply where neither ``cfg`` nor the scenario sets the keyword
    (``reference_rate``, the feed-forward baselines' request to observe x_r', only where the
    set-up has a reference model).
    """
    from .presets import apply_scenario

    plant = plant or plant_info(cfg.env_id)
    kw: dict[str, Any] = {}
    if cfg.mass_scale or cfg.mass_schedule:
        kw["perturbation"] = _perturbation(cfg, plant)
    # the config's spec fields are the specs' shorthands (envs.specs): one translation
    for kind, value in (("delay", cfg.delay), ("disturbance", cfg.disturbance), ("reference", cfg.reference),
                        ("noise", cfg.noise)):
        if value is not None:
            kw[kind] = coerce_spec(kind, float(value) if kind in ("delay", "noise") else value).to_dict()
    if cfg.t_final is not None:
        kw["t_final"] = float(cfg.t_final)
    if cfg.physics_dt is not None:
        kw["physics_dt"] = float(cfg.physics_dt)
    if cfg.x0 is not None:
        kw["x0"] = [float(v) for v in cfg.x0]
    if not cfg.domain:
        kw["domain"] = False
    kw.update(copy.deepcopy(cfg.extra))
    params = dict(cfg.params) or None
    for name in (params or {}):
        if name not in plant["params_fields"]:
            raise ValueError(f"{plant['plant']} has no parameter {name!r}; "
                             f"parameters: {', '.join(plant['params_fields'])}")
    params, kw = apply_scenario(plant["plant"], cfg.scenario, params, kw)
    if params is not None:
        kw["params"] = dict(params) if isinstance(params, Mapping) else params
    if cfg.disturbance_gain is not None:
        if kw.get("disturbance") is None:
            raise ValueError("a disturbance gain needs a disturbance (--disturbance PRESET or a scenario with one)")
        kw["disturbance"] = coerce_spec("disturbance", kw["disturbance"]).to_dict()
        kw["disturbance"]["gain"] = float(cfg.disturbance_gain)
    for kind in SPEC_KINDS:     # every spec as plain data (a grid path sets fields inside it)
        if kind in kw:
            kw[kind] = coerce_spec(kind, kw[kind]).to_dict()
    for k, v in (defaults or {}).items():
        if k == "reference_rate" and not _has_reference(kw):
            continue  # x_r' exists only with a reference model (a regulation set-up has none)
        kw.setdefault(k, v)
    if cfg.init_noise is not None or "init_noise" not in kw:
        kw["init_noise"] = 0.0 if cfg.init_noise is None else float(cfg.init_noise)
    if "control_dt" not in kw:
        h = kw.get("physics_dt", plant["physics_dt"])
        kw["control_dt"] = (plant.get("control_dt") or h) if cfg.control_dt is None else float(cfg.control_dt)
    elif cfg.control_dt is not None:
        kw["control_dt"] = float(cfg.control_dt)
    return kw
