"""``MujocoSystem``: x' = f(x, u) of an MJCF for a declared state and input, read from MuJoCo
(the state and input conventions are in the module docstring of :mod:`models.identify.mujoco`,
from where every name here is importable too)."""
from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

__all__ = ["MujocoSystem"]


def _mujoco():
    import mujoco
    return mujoco


#: MJCF attributes that hold names, not numbers (never read as a non-finite number)
_NAME_ATTRIBUTES = frozenset({"name", "class", "childclass", "joint", "joint1", "joint2", "body", "body1", "body2",
                              "site", "tendon", "actuator", "file", "texture", "material", "mesh", "hfield",
                              "target", "objname", "prefix", "model", "geom", "geom1", "geom2", "cranksite",
                              "slidersite", "jointinparent", "refsite", "key"})


def _scan_nonfinite(xml: str, source: str) -> None:
    """ValueError naming the element and attribute of a non-finite number in the MJCF text
    (``gear="nan"``): before MuJoCo's parser, which only warns on stderr and then computes with
    it.  An included file is checked after loading (:func:`_check_finite`)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(xml)
    except ET.ParseError:
        return   # MuJoCo's parser reports the syntax error
    parent = {c: p for p in root.iter() for c in p}

    def who(el) -> str:
        text = f"<{el.tag}" + (f" name={el.get('name')!r}" if el.get("name") else "") + ">"
        up = parent.get(el)
        while not el.get("name") and up is not None:   # an unnamed element: of its nearest named ancestor
            if up.get("name"):
                return f"{text} of <{up.tag} name={up.get('name')!r}>"
            up = parent.get(up)
        return text

    for el in root.iter():
        for key, val in el.attrib.items():
            if key in _NAME_ATTRIBUTES:
                continue
            try:
                nums = [float(t) for t in val.split()]
            except ValueError:
                continue
            if nums and not all(math.isfinite(v) for v in nums):
                raise ValueError(f"MJCF {source!r}: {who(el)} has a non-finite {key}={val!r}; give finite numbers")


def _load(mjcf_or_model):
    mj = _mujoco()
    if isinstance(mj_model := mjcf_or_model, mj.MjModel):
        return mj_model, "<MjModel>"
    text = str(mjcf_or_model)
    if text.lstrip().startswith("<"):
        _scan_nonfinite(text, "<xml string>")
        return mj.MjModel.from_xml_string(text), "<xml string>"
    p = Path(text)
    if not p.exists():
        raise ValueError(f"MJCF file {text!r} does not exist")
    try:
        _scan_nonfinite(p.read_text(), str(p))
    except (OSError, UnicodeDecodeError):
        pass   # MuJoCo reports what it cannot read
    try:
        return mj.MjModel.from_xml_path(str(p)), str(p)
    except Exception as exc:  # MuJoCo's own parse errors
        raise ValueError(f"MJCF file {text!r} could not be loaded: {' '.join(str(exc).split())}") from None


#: MjModel array prefix -> (MJCF element, accessor); dof_* arrays are their joint's attributes
_ELEMENTS = (("actuator_", "actuator", "actuator"), ("jnt_", "joint", "joint"), ("dof_", "joint", None),
             ("body_", "body", "body"), ("geom_", "geom", "geom"), ("site_", "site", "site"),
             ("tendon_", "tendon", "tendon"))
#: arrays MuJoCo derives from others (a non-finite one is reported through its source attribute)
_DERIVED = ("actuator_acc0", "actuator_length0", "body_subtreemass", "body_invweight0", "dof_invweight0",
            "tendon_length0", "tendon_invweight0", "geom_rbound", "body_ipos", "body_iquat")


def _check_finite(m, source: str) -> None:
    """ValueError naming the element and MJCF attribute of the first non-finite number of the
    loaded model (``gear="nan"``, ``mass="inf"``, ...), before any MuJoCo call computes with it."""
    first_derived = None
    for name in dir(m):
        prefix = next((e for e in _ELEMENTS if name.startswith(e[0])), None)
        if prefix is None:
            continue
        try:
            v = getattr(m, name)
        except Exception:  # noqa: BLE001 - properties MuJoCo refuses to read
            continue
        if not isinstance(v, np.ndarray) or v.dtype.kind != "f" or np.all(np.isfinite(v)):
            continue
        row = int(np.argwhere(~np.isfinite(v.reshape(v.shape[0], -1)))[0][0])
        pre, element, accessor = prefix
        if accessor is None:   # a dof: its joint
            row, element = int(m.dof_jntid[row]), "joint"
            accessor = "joint"
        label = getattr(m, accessor)(row).name or f"#{row}"
        msg = (f"MJCF {source!r}: {element} {label!r} has a non-finite {name[len(pre):]} "
               f"{np.asarray(getattr(m, name)[row]).tolist()}; give finite numbers")
        if name not in _DERIVED:
            raise ValueError(msg)
        first_derived = first_derived or msg
    if first_derived:
        raise ValueError(first_derived)


class MujocoSystem:
    """x' = f(x, u) of an MJCF for a declared state and input (see module docstring).

    Parameters
    ----------
    mjcf_or_model : path to an MJCF file, an MJCF string, or a ``mujoco.MjModel``.
    state : entries "q:JOINT" / "v:JOINT" (raw coordinates), in the order of the raw vector.
    inputs : actuator names.
    state_map : optional (n, n) invertible T with x = T raw (default identity).
    state_names : optional labels of x (default: the raw entries, mapped names "x1"...).
    """

    def __init__(self, mjcf_or_model, state: Sequence[str], inputs: Sequence[str], *, state_map=None,
                 state_names: Sequence[str] | None = None):
        mj = _mujoco()
        self.model, self.source = _load(mjcf_or_model)
        m = self.model
        _check_finite(m, self.source)
        self.data = mj.MjData(m)
        if not state:
            raise ValueError("the state needs at least one entry ('q:JOINT' or 'v:JOINT')")
        joint_names = [m.joint(k).name for k in range(m.njnt)]
        self.raw = []
        for s in state:
            kind, _, jname = str(s).partition(":")
            kind = {"qpos": "q", "qvel": "v"}.get(kind, kind)
            if kind not in ("q", "v") or not jname:
                raise ValueError(f"state entry {s!r}: use 'q:JOINT' (position) or 'v:JOINT' (velocity)")
            if jname not in joint_names:
                raise ValueError(f"state entry {s!r}: unknown joint {jname!r}; the model has joints {joint_names}")
            j = joint_names.index(jname)
            jtype = int(m.jnt_type[j])
            if jtype not in (int(mj.mjtJoint.mjJNT_HINGE), int(mj.mjtJoint.mjJNT_SLIDE)):
                raise ValueError(f"state entry {s!r}: joint {jname!r} is not a hinge or slide joint "
                                 "(ball and free joints are not supported)")
            self.raw.append((kind, jname, int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j]), j))
        if len({(k, n) for k, n, *_ in self.raw}) != len(self.raw):
            raise ValueError(f"state entries repeat: {list(state)}")
        if m.na:
            raise ValueError(f"the model has {m.na} actuator activation state(s) (dyntype filter/muscle/...): "
                             "x' would depend on them; only stateless actuators are supported")
        act_names = [m.actuator(k).name for k in range(m.nu)]
        self.inputs = []
        for a in inputs:
            if a not in act_names:
                raise ValueError(f"unknown actuator {a!r}; the model has actuators {act_names}")
            self.inputs.append(act_names.index(a))
        if len(set(self.inputs)) != len(self.inputs):
            raise ValueError(f"inputs repeat: {list(inputs)}")
        n = len(self.raw)
        T = np.eye(n) if state_map is None else np.asarray(state_map, dtype=float)
        if T.shape != (n, n):
            raise ValueError(f"state_map must be {n}x{n} for {n} state entries, got shape {T.shape}")
        if not np.all(np.isfinite(T)) or np.linalg.cond(T) > 1e12:
            raise ValueError("state_map must be finite and invertible")
        self.T, self.Tinv = T, np.linalg.inv(T)
        self.identity_map = state_map is None
        self.state_entries = tuple(state)
        self.input_names = tuple(inputs)
        if state_names is None:
            state_names = self.state_entries if self.identity_map else tuple(f"x{k + 1}" for k in range(n))
        if len(state_names) != n:
            raise ValueError(f"state_names has {len(state_names)} labels for {n} states")
        self.state_names = tuple(state_names)
        self.n, self.m = n, len(self.inputs)
        self.qpos0 = m.qpos0.copy()
        self.n_evals = 0

    # ------------------------------------------------------------------ info
    def input_ranges(self) -> list[tuple[float, float] | None]:
        m = self.model
        return [tuple(map(float, m.actuator_ctrlrange[a])) if m.actuator_ctrllimited[a] else None
                for a in self.inputs]

    def check_domain(self, state_box, input_box) -> None:
        """Domains outside joint ranges or actuator ctrl ranges raise ValueError naming them."""
        m = self.model
        sb = np.asarray(state_box, dtype=float)
        if sb.shape != (self.n, 2) or np.any(sb[:, 0] > sb[:, 1]) or not np.all(np.isfinite(sb)):
            raise ValueError(f"state domain must be {self.n} finite [lo, hi] pairs, "
                             f"got {np.asarray(state_box).tolist()}")
        ib = np.asarray(input_box, dtype=float).reshape(-1, 2) if self.m else np.zeros((0, 2))
        if ib.shape != (self.m, 2) or np.any(ib[:, 0] > ib[:, 1]) or not np.all(np.isfinite(ib)):
            raise ValueError(f"input domain must be {self.m} finite [lo, hi] pairs, "
                             f"got {np.asarray(input_box).tolist()}")
        corners = np.array(list(itertools.product(*sb)))
        raw = corners @ self.Tinv.T
        for k, (kind, jname, _, _, j) in enumerate(self.raw):
            if kind == "q" and m.jnt_limited[j]:
                lo, hi = map(float, m.jnt_range[j])
                if raw[:, k].min() < lo - 1e-12 or raw[:, k].max() > hi + 1e-12:
                    raise ValueError(f"the domain reaches joint {jname!r} positions "
                                     f"[{raw[:, k].min():.6g}, {raw[:, k].max():.6g}] "
                                     f"outside its range [{lo:.6g}, {hi:.6g}]")
        for name, rng, (lo, hi) in zip(self.input_names, self.input_ranges(), ib):
            if rng is not None and (lo < rng[0] - 1e-12 or hi > rng[1] + 1e-12):
                raise ValueError(f"the input domain [{lo:.6g}, {hi:.6g}] of actuator {name!r} is outside its "
                                 f"ctrlrange [{rng[0]:.6g}, {rng[1]:.6g}] (MuJoCo would clamp it)")

    # ------------------------------------------------------------- dynamics
    def xdot(self, X, U, *, model=None) -> np.ndarray:
        """x' at each (x_j, u_j) from mj_forward (shape (N, n)); ``model`` overrides the MjModel
        (used for mass ranges)."""
        mj = _mujoco()
        m = self.model if model is None else model
        d = self.data if model is None else mj.MjData(m)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        U = np.atleast_2d(np.asarray(U, dtype=float)).reshape(X.shape[0], self.m)
        raw = X @ self.Tinv.T
        out = np.empty((X.shape[0], self.n))
        is_q = np.array([kind == "q" for kind, *_ in self.raw])
        q_adr = np.array([qa for kind, _, qa, _, _ in self.raw if kind == "q"], dtype=int)
        v_adr = np.array([da for kind, _, _, da, _ in self.raw if kind == "v"], dtype=int)
        da = np.array([da for *_, da, _ in self.raw], dtype=int)
        acts = np.array(self.inputs, dtype=int)
        raw_q, raw_v = raw[:, is_q], raw[:, ~is_q]
        qpos0 = self.qpos0
        forward = mj.mj_forward
        for j in range(X.shape[0]):
            d.qpos[:] = qpos0
            d.qvel[:] = 0.0
            d.ctrl[:] = 0.0
            d.qpos[q_adr] = raw_q[j]
            d.qvel[v_adr] = raw_v[j]
            d.ctrl[acts] = U[j]
            forward(m, d)
            out[j] = np.where(is_q, d.qvel[da], d.qacc[da])
        self.n_evals += X.shape[0]
        return out @ self.T.T

    def scaled_models(self, mass_ranges: Mapping[str, tuple[float, float]] | None, points: int = 2):
        """MjModel copies at the mass-range grid (bounds for points=2); inertias scale with mass."""
        if not mass_ranges:
            return [None]
        mj = _mujoco()
        m = self.model
        bodies = [m.body(k).name for k in range(m.nbody)]
        axes = []
        for b, rng in mass_ranges.items():
            if b not in bodies:
                raise ValueError(f"mass range for unknown body {b!r}; the model has bodies {bodies[1:]}")
            lo, hi = map(float, rng)
            if not (0 < lo <= hi and math.isfinite(hi)):
                raise ValueError(f"mass range of body {b!r} must satisfy 0 < lo <= hi, got [{lo}, {hi}]")
            axes.append((bodies.index(b), np.linspace(lo, hi, max(int(points), 2))))
        out = []
        for combo in itertools.product(*(vals for _, vals in axes)):
            mm = m.__copy__()
            for (bid, _), mass in zip(axes, combo):
                ratio = mass / float(m.body_mass[bid])
                mm.body_mass[bid] = mass
                mm.body_inertia[bid] = m.body_inertia[bid] * ratio
            mj.mj_setConst(mm, mj.MjData(mm))
            out.append(mm)
        return out

    def xdot_bounds(self, X, U, mass_ranges=None, points: int = 2):
        """Lower/upper x' over the mass grid (equal when there are no mass ranges)."""
        vals = np.stack([self.xdot(X, U, model=mm) for mm in self.scaled_models(mass_ranges, points)])
        return vals.min(axis=0), vals.max(axis=0)
