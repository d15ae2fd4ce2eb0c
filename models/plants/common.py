"""Shared machinery of the plant modules: the rigid-body and ODE plant bases.

A plant module holds three things and nothing else: the physical parameters
(SI units, each citing the seed equation it comes from), the analytic equations
of motion ``xdot = f(x, u)`` exactly as the seed writes them, and -- for rigid
bodies -- the MJCF, generated from the same parameters (one source of truth).

The seed's state vector and sign conventions are kept whatever MuJoCo's joint
coordinates are.  Every rigid-body plant converts in one place, the constant
matrix :attr:`MujocoPlant.S`::

    x_full = S @ [qpos; qvel]        x_full = [seed state x, extra states]

where the extra states (for example the cart position of the cart-pole, which
the seed eliminates) follow the seed's states.  ``S`` is square and invertible.

This module imports neither ``mujoco`` nor ``gymnasium`` at import time.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from ..validate import positive

MJCF_DIR = Path(__file__).resolve().parent.parent / "mjcf"

#: Rotational inertia given to point masses so that MuJoCo accepts them, per kg.
#: Its effect on the mass matrix is ~1e-9 relative, far below the 1e-6 test tolerance.
POINT_INERTIA_PER_KG = 1e-9


def quat_y(angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` about the +y axis."""
    return np.array([math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0])


def quat_z(angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` about the +z axis."""
    return np.array([math.cos(angle / 2), 0.0, 0.0, math.sin(angle / 2)])


def fmt(v: float) -> str:
    """Format a float for MJCF with full double precision (round-trips exactly)."""
    return repr(float(v))


def mjcf_preamble(gravity_z: float, *, texrepeat: int = 10, comment: str | None = None) -> str:
    """The MJCF elements every plant shares: compiler, 1 ms semi-implicit Euler without contacts,
    off-screen buffer and lights, the backdrop texture, and the defaults (no collisions, no
    damping or armature, the translucent "ghost" class that draws the reference)."""
    note = f"\n  <!-- {comment} -->" if comment else ""
    return f"""<compiler angle="radian" inertiafromgeom="false" autolimits="true"/>{note}
  <option timestep="0.001" gravity="0 0 {fmt(gravity_z)}" integrator="Euler">
    <flag contact="disable"/>
  </option>
  <visual>
    <global offwidth="1280" offheight="1280"/>
    <headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".25 .3 .35" rgb2=".35 .4 .45" width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="{texrepeat} {texrepeat}"/>
  </asset>
  <default>
    <geom contype="0" conaffinity="0"/>
    <joint damping="0" armature="0"/>
    <default class="ghost">
      <geom rgba="0.2 0.9 0.3 0.35"/>
    </default>
  </default>"""


def _positive(name: str, value: float) -> None:
    positive(name, value, "a positive finite number")


class Plant:
    """Interface shared by rigid-body and ODE plants.

    Subclasses set the class attributes below and implement :meth:`dynamics`.

    Attributes
    ----------
    name : str
        Short identifier ("cartpole", "two_link", ...).
    state_labels, state_units : tuple of str
        The seed's state vector, in the seed's order, with SI units.
    extra_labels, extra_units : tuple of str
        States the simulation has but the seed's model does not (appended).
    input_labels, input_units : tuple of str
        The seed's input vector.
    params_type : type
        Frozen dataclass of the physical parameters.
    """

    name: ClassVar[str] = ""
    state_labels: ClassVar[tuple[str, ...]] = ()
    state_units: ClassVar[tuple[str, ...]] = ()
    extra_labels: ClassVar[tuple[str, ...]] = ()
    extra_units: ClassVar[tuple[str, ...]] = ()
    input_labels: ClassVar[tuple[str, ...]] = ()
    input_units: ClassVar[tuple[str, ...]] = ()
    params_type: ClassVar[type] = object

    def __init__(self, params: Any = None, **changes: float) -> None:
        if dataclasses.is_dataclass(self.params_type):
            known = {f.name for f in dataclasses.fields(self.params_type)}
            given = set(params) if isinstance(params, Mapping) else set()
            unknown = sorted((given | set(changes)) - known)
            if unknown:
                raise ValueError(f"{self.name} has no parameter {unknown[0]!r}; parameters: {', '.join(sorted(known))}")
        if params is None:
            params = self.params_type()
        elif isinstance(params, Mapping):
            params = self.params_type(**params)
        elif not isinstance(params, self.params_type):
            raise ValueError(
                f"params for {self.name} must be a {self.params_type.__name__} or a dict, "
                f"got {type(params).__name__}"
            )
        if changes:
            params = dataclasses.replace(params, **changes)
        self._validate(params)
        self.params = params

    # ------------------------------------------------------------------ sizes
    @property
    def n_x(self) -> int:
        """Number of seed states."""
        return len(self.state_labels)

    @property
    def n_extra(self) -> int:
        """Number of extra (non-seed) states appended after the seed's."""
        return len(self.extra_labels)

    @property
    def n_u(self) -> int:
        """Number of inputs."""
        return len(self.input_labels)

    # ------------------------------------------------------------- parameters
    def with_params(self, **changes: float) -> "Plant":
        """A copy of this plant with some parameters changed."""
        return type(self)(dataclasses.replace(self.params, **changes))

    def _validate(self, p: Any) -> None:
        for f in dataclasses.fields(p):
            v = getattr(p, f.name)
            if isinstance(v, (int, float)) and not np.isfinite(v):
                raise ValueError(f"{self.name} parameter {f.name} must be finite, got {v!r}")

    # --------------------------------------------------------------- limits
    @property
    def u_low(self) -> np.ndarray:
        """Lower actuator limit (the action space's lower bound); default -u_high."""
        return -self.u_high

    @property
    def u_high(self) -> np.ndarray:
        """Upper actuator limit; default: the single input's ``params.u_max``."""
        return np.array([self.params.u_max])

    @property
    def domain(self) -> np.ndarray:
        """Operating domain of the seed states, shape ``(n_x, 2)``; +-inf where unbounded."""
        raise NotImplementedError

    def default_x0(self) -> np.ndarray:
        """Nominal initial full state (seed states then extras)."""
        return np.zeros(self.n_x + self.n_extra)

    # ------------------------------------------------------------- dynamics
    def dynamics(self, x: np.ndarray, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Seed equations of motion ``xdot = f(x, u)`` (seed states only)."""
        raise NotImplementedError


class MujocoPlant(Plant):
    """A rigid-body plant simulated by MuJoCo.

    Subclasses provide :meth:`mjcf`, the matrix :attr:`S`, :attr:`mass_bodies`,
    :meth:`params_for_masses` and optionally :meth:`ghost_poses`.

    Attributes
    ----------
    mass_bodies : tuple of str
        Names of the MJCF bodies whose mass can be perturbed.  Scaling a body's
        mass scales its rotational inertia by the same factor (same shape,
        denser material); :meth:`params_for_masses` maps body masses back to the
        analytic parameters so the equations follow the current masses.
    disturbance_dofs : tuple of int
        MuJoCo dofs that carry the generalized force realizing a disturbance
        that enters the seed's state equation (``xdot = f + D w``).
    ghost_bodies : tuple of str
        Mocap bodies drawing the reference state as a translucent ghost.
    """

    mass_bodies: ClassVar[tuple[str, ...]] = ()
    disturbance_dofs: ClassVar[tuple[int, ...]] = ()
    ghost_bodies: ClassVar[tuple[str, ...]] = ()
    camera: ClassVar[str] = "frame"

    # ---------------------------------------------------------------- MJCF
    def mjcf(self) -> str:
        """The MJCF model generated from :attr:`params`."""
        raise NotImplementedError

    def load_model(self):
        """Compile :meth:`mjcf` into a ``mujoco.MjModel``."""
        import mujoco

        return mujoco.MjModel.from_xml_string(self.mjcf())

    # ------------------------------------------------------ coordinate map
    @property
    def S(self) -> np.ndarray:
        """``x_full = S @ [qpos; qvel]``; square, invertible, constant."""
        raise NotImplementedError

    @property
    def nq(self) -> int:
        """Number of MuJoCo generalized coordinates (all hinge/slide: nq == nv)."""
        return self.S.shape[1] // 2

    def state_from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Full seed-convention state from MuJoCo's ``qpos``, ``qvel``."""
        return self.S @ np.concatenate([qpos, qvel])

    def mujoco_from_state(self, x_full: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """MuJoCo ``(qpos, qvel)`` from a full state (extras default to zero)."""
        x_full = np.asarray(x_full, dtype=float)
        n = self.n_x + self.n_extra
        if x_full.shape == (self.n_x,):
            x_full = np.concatenate([x_full, np.zeros(self.n_extra)])
        if x_full.shape != (n,):
            raise ValueError(
                f"{self.name} state must have shape ({self.n_x},) or ({n},), got {x_full.shape}"
            )
        q = np.linalg.solve(self.S, x_full)
        return q[: self.nq].copy(), q[self.nq :].copy()

    def state_derivative_from_mujoco(self, qvel: np.ndarray, qacc: np.ndarray) -> np.ndarray:
        """``d/dt x_full`` from MuJoCo's ``qvel`` and ``qacc`` (S is constant)."""
        return self.S @ np.concatenate([qvel, qacc])

    @property
    def input_map(self) -> np.ndarray:
        """Generalized force on MuJoCo's dofs per unit seed input, shape ``(nv, n_u)``.

        The MJCF actuators realize exactly this map (a test checks it against
        MuJoCo's actuator moments); disturbances entering like the input use it
        to become ``qfrc_applied``.
        """
        raise NotImplementedError

    # ---------------------------------------------------------------- masses
    def masses(self) -> dict[str, float]:
        """Current mass of each perturbable body, kg."""
        raise NotImplementedError

    def params_for_masses(self, masses: Mapping[str, float]) -> Any:
        """Analytic parameters for the given body masses (inertias scale along)."""
        raise NotImplementedError

    def with_masses(self, masses: Mapping[str, float]) -> "MujocoPlant":
        """This plant with some body masses changed; unknown bodies raise ValueError."""
        for body, value in masses.items():
            if body not in self.mass_bodies:
                raise ValueError(
                    f"{self.name} has no perturbable body {body!r}; bodies: {self.mass_bodies}"
                )
            _positive(f"mass of body {body!r}", value)
        return type(self)(self.params_for_masses(masses))

    # --------------------------------------------------------------- ghost
    def ghost_poses(self, x_r: np.ndarray, qpos: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
        """Positions and quaternions of :attr:`ghost_bodies` drawing reference ``x_r``."""
        return []


class OdePlant(Plant):
    """A plant without rigid bodies, integrated by the ODE environment.

    Subclasses implement :meth:`dynamics` ``(x, u, t) -> xdot`` (time enters
    through the seed's time-varying uncertainties) and list the parameters that
    may be perturbed in :attr:`perturbable`.
    """

    perturbable: ClassVar[tuple[str, ...]] = ()
    default_physics_dt: ClassVar[float] = 1e-3
    default_control_dt: ClassVar[float] = 1e-2
    default_t_final: ClassVar[float] = 10.0

    def values(self) -> dict[str, float]:
        """Current values of the perturbable parameters."""
        return {k: float(getattr(self.params, k)) for k in self.perturbable}

    def with_values(self, values: Mapping[str, float]) -> "OdePlant":
        """This plant with some perturbable parameters changed."""
        for k in values:
            if k not in self.perturbable:
                raise ValueError(
                    f"{self.name} has no perturbable parameter {k!r}; parameters: {self.perturbable}"
                )
        return type(self)(dataclasses.replace(self.params, **{k: float(v) for k, v in values.items()}))


def write_mjcf_files(plants: Sequence[MujocoPlant], directory: Path = MJCF_DIR) -> list[Path]:
    """Write each plant's generated MJCF (nominal parameters) to ``directory/<name>.xml``.

    The files are a convenience for viewers (``python -m mujoco.viewer --mjcf=...``);
    the generator in each plant module stays the single source of truth and a
    test checks that the committed files match it.
    """
    directory.mkdir(parents=True, exist_ok=True)
    out = []
    for plant in plants:
        path = directory / f"{plant.name}.xml"
        path.write_text(plant.mjcf())
        out.append(path)
    return out
