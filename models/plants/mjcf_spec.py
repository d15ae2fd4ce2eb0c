"""A plant from any MJCF file: the plant spec (``tsfuzzy-plant/1``) and :class:`MjcfPlant`.

A *plant spec* says everything the testbed needs to know about a MuJoCo model it did not write:

==================  ==========================================================================
field               meaning
==================  ==========================================================================
``mjcf``            the MJCF file (absolute, or relative to the spec file)
``state``           the design's state: ``"q:JOINT"`` (position of a hinge/slide joint) and
                    ``"v:JOINT"`` (its velocity), in the order of the model's state vector;
                    optionally mapped, ``x = T [entries]`` (``state_map``, invertible)
``extras``          simulated states after the design's (raw entries): ``"auto"`` (default:
                    every other hinge/slide dof, position then velocity, in joint order) or a
                    list (``[]``: none; an unlisted unactuated dof then moves unobserved)
``inputs``          actuator names; u = ``ctrl`` (MuJoCo applies the gear)
``operating_point`` ``{"x": [...], "u": [...]}``: the equilibrium the design is about (checked:
                    the residual max |x'| must be below 1e-6); the episode's default x(0)
``control_dt``      control period, s (zero-order hold; a multiple of ``physics_dt``)
``physics_dt``      physics step, s (default: the MJCF's ``timestep``)
``domain``          ``(n, 2)`` operating domain of the state (``null`` entries: unbounded;
                    default: the joint ranges of limited joints, else unbounded)
``input_limits``    ``(m, 2)`` action bounds (default: the actuators' ``ctrlrange``)
``mass_bodies``     bodies whose mass (and inertia) a perturbation may scale (default: every
                    body with a positive mass)
``t_final``         default episode length, s
``camera``          camera for ``render()`` (default: MuJoCo's free camera)
==================  ==========================================================================

The full simulated state is ``x_full = [x, extras] = S [qpos; qvel]`` (:attr:`MjcfPlant.S`, of
full row rank; coordinates it does not observe are reset to ``qpos0`` and zero velocity).
Every user error is a one-line ``ValueError`` naming the value: an MJCF that does not load,
names that do not exist in it, a free or ball joint in the state, a model without actuators, a
state and extras that do not cover the actuated dofs, an operating point that is not an
equilibrium (with its residual), a control period that is not a multiple of the timestep.

This module imports ``mujoco`` only when a plant is built.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .common import MujocoPlant

__all__ = ["PlantSpec", "MjcfPlant", "MjcfParams", "PLANT_FORMAT", "load_plant_spec", "is_plant_spec_file",
           "equilibrium_residual"]

PLANT_FORMAT = "tsfuzzy-plant/1"

#: the residual max |x'| below which an operating point counts as an equilibrium
EQUILIBRIUM_TOL = 1e-6


def _mujoco():
    import mujoco

    return mujoco


def _num_list(name: str, v, n: int | None = None) -> list[float]:
    try:
        out = [float(a) for a in np.asarray(v, dtype=float).reshape(-1)]
    except (TypeError, ValueError):
        raise ValueError(f"plant spec: {name} must be numbers, got {v!r}") from None
    if n is not None and len(out) != n:
        raise ValueError(f"plant spec: {name} needs {n} entries, got {len(out)}: {v!r}")
    if not all(math.isfinite(a) for a in out):
        raise ValueError(f"plant spec: {name} must be finite, got {v!r}")
    return out


def _box(name: str, v, n: int, *, unbounded_ok: bool) -> np.ndarray:
    """(n, 2) [lo, hi] rows; None entries are -inf / +inf where ``unbounded_ok``."""
    try:
        rows = [[(-math.inf if k == 0 else math.inf) if (a is None and unbounded_ok) else float(a)
                 for k, a in enumerate(row)] for row in v]
        B = np.array(rows, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"plant spec: {name} must be {n} [lo, hi] pairs, got {v!r}") from None
    if B.shape != (n, 2) or np.any(np.isnan(B)) or np.any(B[:, 0] > B[:, 1]):
        raise ValueError(f"plant spec: {name} must be {n} [lo, hi] pairs with lo <= hi, got {v!r}")
    if not unbounded_ok and not np.all(np.isfinite(B)):
        raise ValueError(f"plant spec: {name} must be finite, got {v!r}")
    return B


def _jsonable_box(B) -> list | None:
    if B is None:
        return None
    return [[None if not math.isfinite(a) else float(a) for a in row] for row in np.asarray(B, dtype=float)]


@dataclasses.dataclass(frozen=True)
class PlantSpec:
    """A plant from an MJCF file (module docstring); :meth:`load` / :meth:`save` the JSON file
    ``tsfuzzy-plant/1``.  ``base_dir``: where a relative ``mjcf`` path is resolved (the spec
    file's folder; not saved)."""

    mjcf: str
    state: tuple[str, ...]
    inputs: tuple[str, ...]
    name: str | None = None
    state_map: tuple | None = None
    state_names: tuple[str, ...] | None = None
    extras: Any = "auto"
    operating_point: Mapping[str, Any] | None = None
    control_dt: float | None = None
    physics_dt: float | None = None
    domain: Any = None
    input_limits: Any = None
    mass_bodies: tuple[str, ...] | None = None
    t_final: float = 10.0
    camera: str | None = None
    source: str | None = None
    base_dir: str | None = dataclasses.field(default=None, compare=False)

    # ------------------------------------------------------------------ file format
    @property
    def mjcf_path(self) -> Path:
        p = Path(self.mjcf).expanduser()
        if not p.is_absolute() and self.base_dir is not None:
            p = Path(self.base_dir) / p
        return p

    @property
    def plant_name(self) -> str:
        return self.name or f"mjcf:{Path(self.mjcf).stem}"

    def to_dict(self) -> dict:
        d = {"format": PLANT_FORMAT, "name": self.plant_name, "mjcf": str(self.mjcf), "state": list(self.state),
             "state_map": None if self.state_map is None else np.asarray(self.state_map, float).tolist(),
             "state_names": None if self.state_names is None else list(self.state_names),
             "extras": self.extras if isinstance(self.extras, str) else list(self.extras),
             "inputs": list(self.inputs),
             "operating_point": None if self.operating_point is None else
             {"x": [float(v) for v in self.operating_point["x"]], "u": [float(v) for v in self.operating_point["u"]]},
             "control_dt": self.control_dt, "physics_dt": self.physics_dt, "domain": _jsonable_box(self.domain),
             "input_limits": _jsonable_box(self.input_limits),
             "mass_bodies": None if self.mass_bodies is None else list(self.mass_bodies),
             "t_final": self.t_final, "camera": self.camera, "source": self.source}
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], base_dir: str | Path | None = None) -> "PlantSpec":
        if not isinstance(d, Mapping):
            raise ValueError(f"plant spec must be a JSON object, got {type(d).__name__}")
        fmt = d.get("format", PLANT_FORMAT)
        if fmt != PLANT_FORMAT:
            raise ValueError(f"plant spec format {fmt!r} is not {PLANT_FORMAT!r}")
        known = {f.name for f in dataclasses.fields(cls)} - {"base_dir"}
        unknown = sorted(set(d) - known - {"format"})
        if unknown:
            raise ValueError(f"plant spec: unknown field {unknown[0]!r}; fields: {', '.join(sorted(known))}")
        for k in ("mjcf", "state", "inputs"):
            if d.get(k) is None:
                raise ValueError(f"plant spec: field {k!r} is required")

        def strs(k):
            v = d.get(k)
            if v is None:
                return None
            if isinstance(v, str) or not all(isinstance(s, str) for s in v):
                raise ValueError(f"plant spec: {k} must be a list of names, got {v!r}")
            return tuple(v)

        kw = {k: d[k] for k in known if k in d}
        kw.update(state=strs("state"), inputs=strs("inputs"), state_names=strs("state_names"),
                  mass_bodies=strs("mass_bodies"))
        if kw.get("state_map") is not None:
            kw["state_map"] = tuple(map(tuple, np.asarray(kw["state_map"], dtype=float).tolist()))
        ex = d.get("extras", "auto")
        if ex != "auto":
            kw["extras"] = strs("extras") or ()
        if kw.get("t_final") is None:
            kw.pop("t_final", None)
        return cls(**kw, base_dir=None if base_dir is None else str(base_dir))

    @classmethod
    def load(cls, path: str | Path) -> "PlantSpec":
        p = Path(path)
        if not p.exists():
            raise ValueError(f"plant spec file {str(path)!r} does not exist")
        try:
            d = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise ValueError(f"plant spec file {str(path)!r} is not JSON: {' '.join(str(exc).split())}") from None
        try:
            return cls.from_dict(d, base_dir=p.resolve().parent)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    def save(self, path: str | Path) -> Path:
        from ..io import write_json

        return write_json(path, self.to_dict())

    def with_(self, **changes) -> "PlantSpec":
        return dataclasses.replace(self, **changes)

    def absolute(self) -> "PlantSpec":
        """The same spec with the MJCF path made absolute (to embed in a model file)."""
        return dataclasses.replace(self, mjcf=str(self.mjcf_path.resolve()), base_dir=None)


def is_plant_spec_file(text: str) -> bool:
    """True for a path to an existing JSON file whose ``format`` is ``tsfuzzy-plant/1``."""
    p = Path(str(text))
    if p.suffix.lower() != ".json" or not p.is_file():
        return False
    try:
        return json.loads(p.read_text()).get("format") == PLANT_FORMAT
    except (OSError, ValueError, AttributeError, UnicodeDecodeError):
        return False


def load_plant_spec(spec: Any) -> PlantSpec:
    """A :class:`PlantSpec` from itself, a dict (``tsfuzzy-plant/1``) or a spec file path."""
    if isinstance(spec, PlantSpec):
        return spec
    if isinstance(spec, Mapping):
        return PlantSpec.from_dict(spec)
    if isinstance(spec, (str, Path)):
        return PlantSpec.load(spec)
    raise ValueError(f"plant must be a plant spec (PlantSpec, dict or file path), got {type(spec).__name__}")


@dataclasses.dataclass(frozen=True)
class MjcfParams:
    """An MJCF plant has no analytic parameters (its physics is the file); masses are changed
    by name (:meth:`MjcfPlant.with_masses`)."""


# ------------------------------------------------------------------------------ the plant
class _Layout:
    """What the plant reads from the compiled model once (names, addresses, maps)."""

    def __init__(self, spec: PlantSpec, model) -> None:
        mj = _mujoco()
        m = model
        self.nq, self.nv, self.nu = int(m.nq), int(m.nv), int(m.nu)
        joints = [m.joint(k).name for k in range(m.njnt)]
        hinge_slide = (int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_SLIDE))
        kinds = {int(mj.mjtJoint.mjJNT_FREE): "free", int(mj.mjtJoint.mjJNT_BALL): "ball"}

        def entry(s: str, what: str):
            kind, _, jname = str(s).partition(":")
            kind = {"qpos": "q", "qvel": "v"}.get(kind, kind)
            if kind not in ("q", "v") or not jname:
                raise ValueError(f"plant spec: {what} entry {s!r}: use 'q:JOINT' (position) or 'v:JOINT' (velocity)")
            if jname not in joints:
                raise ValueError(f"plant spec: {what} entry {s!r}: unknown joint {jname!r}; the MJCF has joints "
                                 f"{[j for j in joints if j]}")
            j = joints.index(jname)
            jt = int(m.jnt_type[j])
            if jt not in hinge_slide:
                raise ValueError(f"plant spec: {what} entry {s!r}: joint {jname!r} is a {kinds.get(jt, '?')} joint; "
                                 "the state map takes hinge and slide joints only")
            col = int(m.jnt_qposadr[j]) if kind == "q" else self.nq + int(m.jnt_dofadr[j])
            unit = ("rad" if jt == int(mj.mjtJoint.mjJNT_HINGE) else "m") + ("" if kind == "q" else "/s")
            return kind, jname, col, int(m.jnt_dofadr[j]), unit

        if not spec.state:
            raise ValueError("plant spec: the state needs at least one entry ('q:JOINT' or 'v:JOINT')")
        self.state = [entry(s, "state") for s in spec.state]
        if spec.extras == "auto":
            used = {e[2] for e in self.state}
            auto = []
            for kind in ("q", "v"):
                for j, jn in enumerate(joints):
                    if int(m.jnt_type[j]) in hinge_slide:
                        col = int(m.jnt_qposadr[j]) if kind == "q" else self.nq + int(m.jnt_dofadr[j])
                        if col not in used:
                            auto.append(f"{kind}:{jn}")
            extras = auto
        elif isinstance(spec.extras, str):
            raise ValueError(f"plant spec: extras must be 'auto' or a list of entries, got {spec.extras!r}")
        else:
            extras = list(spec.extras)
        self.extras = [entry(s, "extras") for s in extras]
        cols = [e[2] for e in self.state + self.extras]
        if len(set(cols)) != len(cols):
            raise ValueError(f"plant spec: state and extras repeat a coordinate: {list(spec.state) + extras}")
        self.extra_names = tuple(extras)
        # actuators
        acts = [m.actuator(k).name for k in range(m.nu)]
        if m.nu == 0:
            raise ValueError(f"plant spec: the MJCF {str(spec.mjcf)!r} has no actuators (nothing to control)")
        if not spec.inputs:
            raise ValueError(f"plant spec: give at least one input (actuator); the MJCF has actuators {acts}")
        self.inputs = []
        for a in spec.inputs:
            if a not in acts:
                raise ValueError(f"plant spec: unknown actuator {a!r}; the MJCF has actuators {acts}")
            self.inputs.append(acts.index(a))
        if len(set(self.inputs)) != len(self.inputs):
            raise ValueError(f"plant spec: inputs repeat: {list(spec.inputs)}")
        if m.na:
            raise ValueError(f"plant spec: the MJCF has {m.na} actuator activation state(s) (dyntype filter/"
                             "muscle/...): only stateless actuators are supported")
        # generalized force per unit ctrl at qpos0 (exact for the affine actuators MuJoCo's motors are)
        d = mj.MjData(m)
        mj.mj_forward(m, d)
        f0 = d.qfrc_actuator.copy()
        imap = np.zeros((self.nv, len(self.inputs)))
        for k, a in enumerate(self.inputs):
            d.ctrl[:] = 0.0
            d.ctrl[a] = 1.0
            mj.mj_forward(m, d)
            imap[:, k] = d.qfrc_actuator - f0
        self.input_map = imap
        covered = {e[3] for e in self.state + self.extras if e[0] == "q"} & \
                  {e[3] for e in self.state + self.extras if e[0] == "v"}
        dof_joint = {int(m.jnt_dofadr[j]): joints[j] for j in range(m.njnt)}
        for k, a in enumerate(self.inputs):
            for dof in np.flatnonzero(np.abs(imap[:, k]) > 0):
                if int(dof) not in covered:
                    jn = dof_joint.get(int(dof), f"dof {int(dof)}")
                    raise ValueError(f"plant spec: the state map does not cover the dof of joint {jn!r} that actuator "
                                     f"{acts[a]!r} drives: add q:{jn} and v:{jn} to the state or the extras")
        # the coordinate map
        n = len(self.state)
        T = np.eye(n) if spec.state_map is None else np.asarray(spec.state_map, dtype=float)
        if T.shape != (n, n) or not np.all(np.isfinite(T)) or np.linalg.cond(T) > 1e12:
            raise ValueError(f"plant spec: state_map must be a finite invertible {n}x{n} matrix, got "
                             f"{np.asarray(spec.state_map).tolist()}")
        self.T = T
        self.identity_map = spec.state_map is None or bool(np.array_equal(T, np.eye(n)))
        self.Tinv = np.eye(n) if self.identity_map else np.linalg.inv(T)
        ne = len(self.extras)
        S = np.zeros((n + ne, self.nq + self.nv))
        sel = np.zeros((n, self.nq + self.nv))
        for i, e in enumerate(self.state):
            sel[i, e[2]] = 1.0
        S[:n] = T @ sel if not self.identity_map else sel
        for i, e in enumerate(self.extras):
            S[n + i, e[2]] = 1.0
        self.S = S
        self.state_cols = np.array([e[2] for e in self.state], dtype=int)
        self.extra_cols = np.array([e[2] for e in self.extras], dtype=int)
        self.qpos0 = m.qpos0.copy()
        self.state_units = tuple(e[4] for e in self.state) if self.identity_map else ("-",) * n
        self.extra_units = tuple(e[4] for e in self.extras)
        # velocity rows of the state: the dofs a state disturbance acts on
        self.disturbance_dofs = tuple(e[3] for e in self.state if e[0] == "v") if self.identity_map else ()
        # bodies
        bodies = [m.body(k).name for k in range(m.nbody)]
        if spec.mass_bodies is None:
            self.mass_bodies = tuple(b for k, b in enumerate(bodies) if k > 0 and m.body_mass[k] > 0 and b)
        else:
            for b in spec.mass_bodies:
                if b not in bodies[1:]:
                    raise ValueError(f"plant spec: unknown body {b!r} in mass_bodies; the MJCF has bodies {bodies[1:]}")
            self.mass_bodies = tuple(spec.mass_bodies)
        self.body_ids = {b: bodies.index(b) for b in self.mass_bodies}
        self.nominal_masses = {b: float(m.body_mass[i]) for b, i in self.body_ids.items()}
        if spec.camera is not None:
            cams = [m.camera(k).name for k in range(m.ncam)]
            if spec.camera not in cams:
                raise ValueError(f"plant spec: unknown camera {spec.camera!r}; the MJCF has cameras {cams}")
        # time grid
        ts = float(m.opt.timestep)
        h = ts if spec.physics_dt is None else float(spec.physics_dt)
        if not (math.isfinite(h) and h > 0):
            raise ValueError(f"plant spec: physics_dt must be a positive number of seconds, got {spec.physics_dt!r}")
        dt = h if spec.control_dt is None else spec.control_dt
        if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (math.isfinite(dt) and dt > 0):
            raise ValueError(f"plant spec: control_dt must be a positive number of seconds, got {spec.control_dt!r}")
        k = round(dt / h)
        if k < 1 or abs(k * h - dt) > 1e-9 * dt:
            raise ValueError(f"plant spec: control_dt {dt!r} s is not a multiple of the "
                             f"{'MJCF timestep' if spec.physics_dt is None else 'physics_dt'} {h!r} s")
        self.physics_dt, self.control_dt = h, float(dt)
        self.integrator = int(m.opt.integrator)
        # limits and domain
        lim = []
        for a in self.inputs:
            if m.actuator_ctrllimited[a]:
                lim.append([float(v) for v in m.actuator_ctrlrange[a]])
            else:
                lim.append([-math.inf, math.inf])
        self.input_limits = (np.array(lim) if spec.input_limits is None
                             else _box("input_limits", spec.input_limits, len(self.inputs), unbounded_ok=True))
        if spec.domain is None:
            dom = []
            for kind, jn, col, dof, _ in self.state:
                j = joints.index(jn)
                if kind == "q" and m.jnt_limited[j] and self.identity_map:
                    dom.append([float(v) for v in m.jnt_range[j]])
                else:
                    dom.append([-math.inf, math.inf])
            self.domain = np.array(dom, dtype=float)
        else:
            self.domain = _box("domain", spec.domain, n, unbounded_ok=True)


class MjcfPlant(MujocoPlant):
    """A :class:`~models.plants.common.MujocoPlant` whose model is an MJCF file described by a
    :class:`PlantSpec` (module docstring); ``masses`` overrides body masses (inertias scale
    along, as everywhere in the testbed)."""

    params_type = MjcfParams
    input_units_default = "ctrl"

    def __init__(self, spec: Any, masses: Mapping[str, float] | None = None, *, model=None) -> None:
        self.spec = load_plant_spec(spec)
        self.params = MjcfParams()
        m = model if model is not None else self._compile()
        self._layout = L = _Layout(self.spec, m)
        self.name = self.spec.plant_name
        names = self.spec.state_names
        if names is not None and len(names) != len(L.state):
            raise ValueError(f"plant spec: state_names has {len(names)} labels for {len(L.state)} states")
        self.state_labels = tuple(names) if names is not None else tuple(self.spec.state)
        self.state_units = L.state_units
        self.extra_labels = L.extra_names
        self.extra_units = L.extra_units
        self.input_labels = tuple(self.spec.inputs)
        self.input_units = ("ctrl",) * len(L.inputs)
        self.mass_bodies = L.mass_bodies
        self.disturbance_dofs = L.disturbance_dofs
        self.ghost_bodies = ()
        self.camera = -1 if self.spec.camera is None else self.spec.camera
        self._masses = dict(L.nominal_masses)
        for b, v in (masses or {}).items():
            if b not in L.body_ids:
                raise ValueError(f"{self.name} has no perturbable body {b!r}; bodies: {L.mass_bodies}")
            if not (math.isfinite(float(v)) and float(v) > 0):
                raise ValueError(f"mass of body {b!r} must be a positive finite number, got {v!r}")
            self._masses[b] = float(v)
        self._x_eq = self._u_eq = None
        op = self.spec.operating_point
        if op is not None:
            if not isinstance(op, Mapping) or "x" not in op or "u" not in op:
                raise ValueError(f"plant spec: operating_point must be {{'x': [...], 'u': [...]}}, got {op!r}")
            n, ne = len(L.state), len(L.extras)
            x = _num_list("operating_point x", op["x"])
            if len(x) not in (n, n + ne):
                raise ValueError(f"plant spec: operating_point x needs {n} entries (or {n + ne} with the extras), "
                                 f"got {len(x)}")
            self._x_eq = np.array(x)
            self._u_eq = np.array(_num_list("operating_point u", op["u"], len(L.inputs)))
            res, worst = equilibrium_residual(self, m, self._x_eq, self._u_eq)
            if res > EQUILIBRIUM_TOL:
                raise ValueError(f"plant spec: the operating point is not an equilibrium: residual max |x'| = "
                                 f"{res:.3g} (at {worst}) > {EQUILIBRIUM_TOL:g}; x = {x}, u = {self._u_eq.tolist()}")

    # ---------------------------------------------------------------- model
    def _compile(self):
        mj = _mujoco()
        p = self.spec.mjcf_path
        if not p.exists():
            raise ValueError(f"plant spec: MJCF file {str(p)!r} does not exist")
        try:
            return mj.MjModel.from_xml_path(str(p))
        except Exception as exc:  # noqa: BLE001 - MuJoCo's own parse errors
            raise ValueError(f"plant spec: MJCF file {str(p)!r} could not be loaded: {' '.join(str(exc).split())}") \
                from None

    def load_model(self):
        """The compiled MJCF with this plant's masses (inertias scaled along) and an off-screen
        buffer of at least 1280 x 1280 pixels."""
        m = self._compile()
        for b, v in self._masses.items():
            i = self._layout.body_ids[b]
            s = v / float(m.body_mass[i])
            m.body_mass[i] = v
            m.body_inertia[i] = m.body_inertia[i] * s
        m.vis.global_.offwidth = max(int(m.vis.global_.offwidth), 1280)
        m.vis.global_.offheight = max(int(m.vis.global_.offheight), 1280)
        return m

    def mjcf(self) -> str:
        """The MJCF text (the file itself; assets are resolved relative to it by :meth:`mjspec`)."""
        return self.spec.mjcf_path.read_text()

    def mjspec(self):
        """``mujoco.MjSpec`` of the file (relative asset paths resolved from its folder)."""
        return _mujoco().MjSpec.from_file(str(self.spec.mjcf_path))

    # ---------------------------------------------------------------- coordinates
    @property
    def S(self) -> np.ndarray:
        return self._layout.S

    @property
    def nq(self) -> int:
        return self._layout.nq

    @property
    def n_x(self) -> int:
        return len(self._layout.state)

    @property
    def n_extra(self) -> int:
        return len(self._layout.extras)

    @property
    def n_u(self) -> int:
        return len(self._layout.inputs)

    @property
    def actuators(self) -> list[int]:
        """Actuator indices of the inputs (u_k is ``ctrl[actuators[k]]``)."""
        return list(self._layout.inputs)

    @property
    def state_entries(self) -> tuple[str, ...]:
        return tuple(self.spec.state)

    def mujoco_from_state(self, x_full) -> tuple[np.ndarray, np.ndarray]:
        """``(qpos, qvel)``: the observed coordinates from ``x_full`` (extras default to their
        values at ``qpos0`` and rest), the others at ``qpos0`` and zero velocity."""
        L = self._layout
        x_full = np.asarray(x_full, dtype=float).reshape(-1)
        n, ne = self.n_x, self.n_extra
        qv = np.concatenate([L.qpos0, np.zeros(L.nv)])
        if x_full.shape == (n,):
            x_full = np.concatenate([x_full, qv[L.extra_cols]])
        if x_full.shape != (n + ne,):
            raise ValueError(f"{self.name} state must have shape ({n},) or ({n + ne},), got {x_full.shape}")
        qv[L.state_cols] = x_full[:n] if L.identity_map else L.Tinv @ x_full[:n]
        qv[L.extra_cols] = x_full[n:]
        return qv[: L.nq].copy(), qv[L.nq:].copy()

    def state_from_mujoco(self, qpos, qvel) -> np.ndarray:
        return self.S @ np.concatenate([qpos, qvel])

    @property
    def input_map(self) -> np.ndarray:
        return self._layout.input_map

    def default_x0(self) -> np.ndarray:
        """The operating point (extras at rest at ``qpos0``), else the state at ``qpos0`` and rest."""
        L = self._layout
        qv = np.concatenate([L.qpos0, np.zeros(L.nv)])
        x = self.S @ qv
        if self._x_eq is not None:
            x[: len(self._x_eq)] = self._x_eq
        return x

    @property
    def operating_point(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(x_eq, u_eq) of the spec, or None."""
        return None if self._x_eq is None else (self._x_eq[: self.n_x].copy(), self._u_eq.copy())

    # ---------------------------------------------------------------- limits, domain
    @property
    def u_low(self) -> np.ndarray:
        return self._layout.input_limits[:, 0].copy()

    @property
    def u_high(self) -> np.ndarray:
        return self._layout.input_limits[:, 1].copy()

    @property
    def domain(self) -> np.ndarray:
        return self._layout.domain.copy()

    @property
    def physics_dt(self) -> float:
        return self._layout.physics_dt

    @property
    def control_dt(self) -> float:
        return self._layout.control_dt

    # ---------------------------------------------------------------- dynamics
    def dynamics(self, x, u, t: float = 0.0) -> np.ndarray:
        """x' of the design's state from MuJoCo (``mj_forward``; extras at their reset values)."""
        return full_derivative(self, None, x, u)[: self.n_x]

    # ---------------------------------------------------------------- masses
    def masses(self) -> dict[str, float]:
        return dict(self._masses)

    def params_for_masses(self, masses: Mapping[str, float]) -> MjcfParams:
        return MjcfParams()

    def with_masses(self, masses: Mapping[str, float]) -> "MjcfPlant":
        return MjcfPlant(self.spec, {**self._masses, **dict(masses)})

    def with_params(self, **changes):
        if changes:
            raise ValueError(f"{self.name} has no parameters (its physics is the MJCF); got {sorted(changes)}")
        return self

    def _validate(self, p) -> None:
        pass


def full_derivative(plant: MjcfPlant, model, x, u) -> np.ndarray:
    """``d/dt x_full`` at the full (or design) state ``x`` and input ``u`` from ``mj_forward``."""
    mj = _mujoco()
    m = plant.load_model() if model is None else model
    d = mj.MjData(m)
    qpos, qvel = plant.mujoco_from_state(x)
    d.qpos[:] = qpos
    d.qvel[:] = qvel
    d.ctrl[:] = 0.0
    d.ctrl[plant.actuators] = np.asarray(u, dtype=float).reshape(-1)
    mj.mj_forward(m, d)
    return plant.S @ np.concatenate([d.qvel, d.qacc])


def equilibrium_residual(plant: MjcfPlant, model, x, u) -> tuple[float, str]:
    """(max |x_full'|, the entry where it is largest) at the state ``x`` and input ``u``."""
    xd = full_derivative(plant, model, x, u)
    k = int(np.argmax(np.abs(xd)))
    labels = list(plant.spec.state) + list(plant.extra_labels)
    return float(np.abs(xd).max()), f"d/dt {labels[k]} = {xd[k]:.3g}"
