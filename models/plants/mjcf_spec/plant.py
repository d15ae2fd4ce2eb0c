"""The MuJoCo plant of a plant spec (:class:`MjcfPlant`): what it reads from the compiled model
once (names, addresses, the state map S), its operating point checked to be an equilibrium
(:func:`equilibrium_residual`), and its inputs, masses and integration (the spec is
:mod:`models.plants.mjcf_spec.spec`).  ``mujoco`` is imported only when a plant is built."""
from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np

from ..common import MujocoPlant
from .spec import PlantSpec, _box, _num_list, load_plant_spec

#: the residual max |x'| below which an operating point counts as an equilibrium
EQUILIBRIUM_TOL = 1e-6


def _mujoco():
    import mujoco

    return mujoco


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
