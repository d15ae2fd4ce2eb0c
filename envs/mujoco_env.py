"""The MuJoCo backend of :class:`envs.core.TSFuzzyEnv` (the name mirrors gymnasium's
``mujoco_env.py``): rigid-body plants compiled from their generated MJCF.

Mass perturbations rescale ``body_mass`` and ``body_inertia`` in place (no recompilation, no
``mj_setConst``: nothing derived from them is used without constraints).  State disturbances
are realized as position increments and generalized forces on the plant's disturbance dofs
(:class:`MujocoDisturbance`).  Rendering goes through :class:`envs.rendering.OffscreenRenderer`.

MuJoCo's own warnings (e.g. "Nan, Inf or huge value in QACC") become the episode's termination
reason ("instability: MuJoCo reports bad qacc ..."); the text MuJoCo would print to stderr is
turned into one Python ``RuntimeWarning`` per kind of warning instead.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from tsfuzzy.models.plants.common import MujocoPlant

from .core import TSFuzzyEnv
from .injection import Disturbance, Window
from .reference import ReferenceModel
from .rendering import OffscreenRenderer

__all__ = ["MujocoPlantEnv", "MujocoDisturbance", "MujocoPhysics"]


@dataclass(frozen=True)
class MujocoPhysics:
    """The MuJoCo side of an env (``env.physics``), read-only references for the vector env:
    ``model`` and ``data``, ``S`` (the plant's state ``x = S [qpos; qvel]``), ``nq`` and the
    ``qpos`` / ``qvel`` views into ``data``; ``rollout_twin``: whether ``mujoco.rollout`` may
    step the env on a twin of its model (one control per actuator)."""

    model: Any
    data: Any
    S: np.ndarray
    nq: int
    qpos: np.ndarray
    qvel: np.ndarray
    rollout_twin: bool

_BADQPOS = int(mujoco.mjtWarning.mjWARN_BADQPOS)
_BADQVEL = int(mujoco.mjtWarning.mjWARN_BADQVEL)
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)
_BADCTRL = int(mujoco.mjtWarning.mjWARN_BADCTRL)
_BAD = ((_BADQPOS, "qpos"), (_BADQVEL, "qvel"), (_BADQACC, "qacc"), (_BADCTRL, "ctrl"))
_WARNING_HOOK: list = []


def _install_warning_hook() -> None:
    """Route MuJoCo's user warnings into Python's warnings (once per process, chaining a handler
    someone else installed)."""
    if _WARNING_HOOK:
        return
    prev = mujoco.get_mju_user_warning()

    def hook(msg: str) -> None:
        warnings.warn(f"MuJoCo: {' '.join(str(msg).split())}", RuntimeWarning, stacklevel=2)
        if prev is not None:
            prev(msg)

    mujoco.set_mju_user_warning(hook)
    _WARNING_HOOK.append(hook)


@dataclass
class MujocoDisturbance:
    """How a disturbance enters the MuJoCo model: generalized forces of an input disturbance
    (``input_map``), position increments (``pos``, (nq, n_w)) and the extra accelerations of the
    seed's rate states realized on the disturbance dofs (``vel_D``, ``Sv``, ``dofs``)."""

    input_map: np.ndarray | None = None
    pos: np.ndarray | None = None
    vel_D: np.ndarray | None = None
    Sv: np.ndarray | None = None
    dofs: np.ndarray | None = None
    unit: np.ndarray | None = None


class _CtrlMap:
    """``ctrl[:] = v`` writes the inputs into their actuators' entries (a plant whose inputs are
    some of the model's actuators, :class:`models.plants.mjcf_spec.MjcfPlant`); the others stay 0."""

    __slots__ = ("ctrl", "acts")

    def __init__(self, ctrl: np.ndarray, acts) -> None:
        self.ctrl, self.acts = ctrl, np.asarray(acts, dtype=int)

    def __setitem__(self, key, v) -> None:
        self.ctrl[self.acts] = v


class MujocoPlantEnv(TSFuzzyEnv):
    """Environment backed by MuJoCo for a :class:`~models.plants.common.MujocoPlant`.

    Semi-implicit Euler at ``physics_dt`` (1 ms by default), 5 ms control period by default.
    Rendering: ``render_mode="rgb_array"`` off-screen (``MUJOCO_GL=osmesa`` unless set; EGL
    works too), ``width`` x ``height`` pixels, camera ``"frame"`` of the MJCF, reference drawn
    as a translucent ghost; ``render_quality`` "full" (the MJCF's) or "fast" (no shadows,
    reflections, multisampling).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 200}

    def __init__(self, plant: MujocoPlant, *, width: int = 480, height: int = 480, render_quality: str = "full",
                 **kwargs: Any) -> None:
        for name, v in (("width", width), ("height", height)):
            if not (isinstance(v, (int, np.integer)) and 16 <= v <= 1280):
                raise ValueError(f"{name} must be an integer pixel count in [16, 1280], got {v!r}")
        if render_quality not in ("fast", "full"):
            raise ValueError(f"render_quality must be 'fast' or 'full', got {render_quality!r}")
        self.width, self.height = int(width), int(height)
        self.render_quality = render_quality
        self.renderer: OffscreenRenderer | None = None
        _install_warning_hook()
        super().__init__(plant, **kwargs)

    # ---- backend
    def _backend_init(self) -> None:
        plant: MujocoPlant = self.plant
        self.model = self._load_model()
        self.model.opt.timestep = self.physics_dt
        self.data = self._make_data(self.model)
        m = self.model
        self._S = plant.S
        self._nq = plant.nq
        self._body_ids = {b: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in plant.mass_bodies}
        self._mass0 = {b: float(m.body_mass[i]) for b, i in self._body_ids.items()}
        self._inertia0 = {b: m.body_inertia[i].copy() for b, i in self._body_ids.items()}
        self._body_mass = m.body_mass  # cached views (attribute access allocates)
        self._body_inertia = m.body_inertia
        self._qfrc = self.data.qfrc_applied
        self._warn_number = self.data.warning.number  # a view: counters of mjData, cleared by mj_resetData
        self._qpos, self._qvel = self.data.qpos, self.data.qvel  # views, fixed for data's lifetime
        self._ctrl = self.data.ctrl
        acts = getattr(plant, "actuators", None)
        if acts is not None and list(acts) != list(range(m.nu)):  # the inputs are some of the actuators
            self._ctrl = _CtrlMap(self.data.ctrl, acts)
            self.rollout_twin = False  # the vector env's rollout takes one control per actuator
        # the seed state x = S [qpos; qvel]: an index list when S only selects (one 1 per row),
        # else a product with a preallocated [qpos; qvel] buffer
        S = np.asarray(self._S, dtype=float)
        rows_select = np.all((S == 0) | (S == 1), axis=1) & (np.count_nonzero(S, axis=1) == 1)
        self._state_index = np.argmax(S, axis=1).tolist() if bool(np.all(rows_select)) else None
        self._qbuf = np.empty(S.shape[1])
        self._ghost_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in plant.ghost_bodies]
        self._ghost_mocap = [int(m.body_mocapid[i]) for i in self._ghost_ids]
        self._win = Window()
        # the nominal masses are those of the compiled model
        assert all(abs(self._mass0[b] - v) < 1e-12 for b, v in plant.masses().items())

    def _load_model(self):
        """The MjModel this env steps (backend hook: the plant's compiled MJCF)."""
        return self.plant.load_model()

    def _make_data(self, model):
        """The MjData this env steps (backend hook)."""
        return mujoco.MjData(model)

    #: the vector env may step this env with ``mujoco.rollout`` on a twin of its model
    rollout_twin = True

    @property
    def physics(self) -> MujocoPhysics:
        """The MuJoCo model, data and state map (:class:`MujocoPhysics`)."""
        S = np.asarray(self._S, dtype=float)
        S.setflags(write=False)
        return MujocoPhysics(self.model, self.data, S, int(self._nq), self._qpos, self._qvel, bool(self.rollout_twin))

    @property
    def perturbable(self) -> tuple[str, ...]:
        return tuple(self.plant.mass_bodies)

    def nominal_values(self) -> dict[str, float]:
        return dict(self._mass0)

    def _on_reference(self, reference: ReferenceModel | None) -> None:
        alpha = 0.35 if reference is not None else 0.0  # hide the ghost without a reference
        for bid in self._ghost_ids:
            for g in range(self.model.ngeom):
                if self.model.geom_bodyid[g] == bid:
                    self.model.geom_rgba[g, 3] = alpha

    def _backend_disturbance(self, dist: Disturbance) -> MujocoDisturbance:
        plant: MujocoPlant = self.plant
        if dist.mode == "input":
            return MujocoDisturbance(input_map=plant.input_map)  # (nv, n_u)
        nq = self._nq
        S = self._S[: self.n_x]
        # state entry: split the seed rows into position-type and velocity-type rows
        pos_rows = [i for i in range(self.n_x) if not np.any(S[i, nq:])]
        vel_rows = [i for i in range(self.n_x) if not np.any(S[i, :nq])]
        if len(pos_rows) + len(vel_rows) != self.n_x:
            raise ValueError(f"{plant.name}: seed states mix positions and velocities; state disturbances unsupported")
        D = dist.D
        out = MujocoDisturbance()
        if np.any(D[pos_rows]):
            # x_p' = Sp qpos' + (D w)_p  ->  qpos += h pinv(Sp) (D w)_p
            out.pos = np.linalg.pinv(S[pos_rows, :nq]) @ D[pos_rows]  # (nq, n_w)
        if np.any(D[vel_rows]):
            dofs = list(plant.disturbance_dofs)
            if len(dofs) != len(vel_rows):
                raise ValueError(f"{plant.name}: disturbance_dofs must match the seed's velocity states")
            out.vel_D = D[vel_rows]  # (n_v, n_w): target extra accelerations of the seed rates
            out.Sv = S[vel_rows, nq:]  # (n_v, nv)
            out.dofs = np.array(dofs)
            out.unit = np.zeros((len(dofs), self.model.nv))
            out.unit[np.arange(len(dofs)), dofs] = 1.0
        return out

    def _backend_reset(self, x0: np.ndarray, values: dict[str, float]) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        for b, v in values.items():
            self._set_mass(b, v)
        qpos, qvel = self.plant.mujoco_from_state(x0)
        d.qpos[:] = qpos
        d.qvel[:] = qvel
        d.time = 0.0
        self._current = dict(values)
        mujoco.mj_forward(m, d)

    def _set_mass(self, body: str, value: float) -> None:
        i = self._body_ids[body]
        s = value / self._mass0[body]
        self._body_mass[i] = value
        self._body_inertia[i] = self._inertia0[body] * s

    def _advance(self, runs: list, k0: int) -> str | None:
        m, d = self.model, self.data
        ctrl = self._ctrl
        n_f = self.frame_skip
        if not self._pert.sched and self._dist.mode is None:
            for v, c in runs:  # fast path: one mj_step call per run
                ctrl[:] = v
                mujoco.mj_step(m, d, c)
        else:
            self._advance_per_step(runs, k0, n_f)
        nw = self._warn_number.tolist()  # counters are cleared by mj_resetData at every env reset
        if nw[_BADQPOS] or nw[_BADQVEL] or nw[_BADQACC] or nw[_BADCTRL]:
            # MuJoCo detected a NaN/Inf/huge value and reset the data (or zeroed the control)
            which = [n for i, n in _BAD if nw[i]]
            return f"MuJoCo reports bad {'/'.join(which)} before t={(k0 + n_f) * self.physics_dt:.6g}"
        return None

    def _prepare_episode(self) -> None:
        self._ep_masses = self._ep_inertia = None
        self._ep_qin = self._ep_qpos = self._ep_acc = None
        self._win = Window()
        if self._pert.sched or self._dist.mode is not None:
            self._fill_window(0)

    def _fill_window(self, k0: int) -> None:
        """Precompute scheduled masses and disturbance terms for physics steps k0, k0 + 1, ..."""
        h = self.physics_dt
        _, ks = self._win.times(k0, self.frame_skip, h)
        t = ks * h
        if self._pert.sched:
            masses = self._pert.at(t)  # (N, nb)
            names = self._pert.names
            ids = [self._body_ids[b] for b in names]
            m0 = np.array([self._mass0[b] for b in names])
            I0 = np.stack([self._inertia0[b] for b in names])  # (nb, 3)
            self._ep_masses = masses
            self._ep_inertia = (masses / m0)[:, :, None] * I0[None]  # inertia scales with mass
            lo = min(ids)
            if ids == list(range(lo, lo + len(ids))):  # contiguous bodies: write through views
                self._sched_mass_view = self._body_mass[lo : lo + len(ids)]
                self._sched_inertia_view = self._body_inertia[lo : lo + len(ids)]
                self._sched_sel = None
            else:
                self._sched_sel = np.array(ids)
        if self._dist.mode is not None:
            W = self._dist.at(t)  # zero-order hold at the start of each physics step
            rt = self._dist_rt
            self._ep_W = W
            if self._dist.mode == "input":
                self._ep_qin = W @ rt.input_map.T  # generalized forces (N, nv)
            else:
                if rt.pos is not None:
                    self._ep_qpos = h * (W @ rt.pos.T)  # position increments (N, nq)
                if rt.vel_D is not None:
                    self._ep_acc = W @ rt.vel_D.T  # extra seed accelerations (N, n_v)

    def _advance_per_step(self, runs: list, k0: int, n_f: int) -> None:
        """Step by step: scheduled masses and disturbance terms change every physics step.
        (Longer than 80 lines' worth of branches inlined on purpose: this is the hot loop.)"""
        m, d = self.model, self.data
        ctrl, qfrc = self._ctrl, self._qfrc
        step, step1, step2 = mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2
        if not self._win.covers(k0, n_f):
            self._fill_window(k0)
        masses, inert = self._ep_masses, self._ep_inertia
        sel = None
        if masses is not None:
            sel = self._sched_sel
            if sel is None:
                mview, iview = self._sched_mass_view, self._sched_inertia_view
            else:
                bm, bi = self._body_mass, self._body_inertia
        qin, qpos_inc, acc = self._ep_qin, self._ep_qpos, self._ep_acc
        rt = self._dist_rt
        if acc is not None:
            minv = np.zeros_like(rt.unit)
        j = k0 - self._win.start  # row of the window
        for v, c in runs:
            ctrl[:] = v
            for _ in range(c):
                if masses is not None:
                    if sel is None:
                        mview[:] = masses[j]
                        iview[:] = inert[j]
                    else:
                        bm[sel] = masses[j]
                        bi[sel] = inert[j]
                if qin is not None:
                    qfrc[:] = qin[j]
                if acc is None:
                    step(m, d)
                else:
                    step1(m, d)
                    # generalized force on the disturbance dofs giving the seed rates the
                    # extra acceleration D w, with the mass matrix of the current state
                    mujoco.mj_solveM(m, d, minv, rt.unit)
                    G = rt.Sv @ minv.T
                    qfrc[:] = 0.0
                    qfrc[rt.dofs] = np.linalg.solve(G, acc[j])
                    step2(m, d)
                if qpos_inc is not None:
                    d.qpos[:] += qpos_inc[j]
                j += 1
        if masses is not None:
            last = masses[j - 1]
            for i, b in enumerate(self._pert.names):
                self._current[b] = float(last[i])
        if self._dist.mode is not None:
            self._w_last = self._ep_W[j - 1].copy()

    def _read_state(self) -> np.ndarray:
        idx = self._state_index
        if idx is not None:  # hot path (see _backend_init): Python lists beat numpy on 4 entries
            q = self._qpos.tolist() + self._qvel.tolist()
            return np.array([q[i] for i in idx])
        buf, nq = self._qbuf, self._nq
        buf[:nq] = self._qpos
        buf[nq:] = self._qvel
        return np.dot(self._S, buf)

    def current_plant(self) -> MujocoPlant:
        return self.plant.with_masses(self._current)

    # ---- rendering
    def set_render_quality(self, quality: str) -> None:
        """"fast" or "full"; takes effect from the next frame (the renderer is rebuilt)."""
        if quality not in ("fast", "full"):
            raise ValueError(f"render_quality must be 'fast' or 'full', got {quality!r}")
        if quality != self.render_quality and self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        self.render_quality = quality

    def render(self):
        """RGB image ``(height, width, 3)`` uint8 from camera ``"frame"`` (``render_mode="rgb_array"``)."""
        if self.render_mode != "rgb_array":
            return None
        m, d = self.model, self.data
        if self.renderer is None:
            self.renderer = OffscreenRenderer(m, self.width, self.height, self.plant.camera, self.render_quality)
        if self.reference is not None:
            qpos = d.qpos.copy()
            for mid, (pos, quat) in zip(self._ghost_mocap, self.plant.ghost_poses(self._xr, qpos)):
                d.mocap_pos[mid] = pos
                d.mocap_quat[mid] = quat
        mujoco.mj_forward(m, d)  # positions of the current state (changes no state variable)
        return self.renderer.render(d)

    def close(self) -> None:
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        super().close()
