"""Declarative specs of what an environment injects into the plant.

Each spec is a small frozen dataclass: *what* is perturbed, its *schedule* and its *range*, in
the spirit of the Real-World RL suite.  Every environment accepts each spec as a constructor
keyword and through ``reset(options={...})``, either as the dataclass, as a ``dict`` of its
fields, or through a shorthand -- one translation, :meth:`Spec.from_any`, used by the env, the
testbed's configuration (the CLI's flags) and the sweep's grid; :meth:`Spec.to_dict` is the
plain-data form they pass around (the fields that differ from their defaults):

=================  =======================================  ================================
keyword            dataclass                                shorthands
=================  =======================================  ================================
``perturbation``   :class:`PerturbationSpec` (``MassSpec``)  preset name -> ``schedule``
``delay``          :class:`DelaySpec`                        number -> ``tau`` (seconds)
``disturbance``    :class:`DisturbanceSpec`                  preset name; callable -> ``signal``
``noise``          :class:`NoiseSpec`                        number or sequence -> ``std``
``reference``      :class:`ReferenceSpec`                    preset name
=================  =======================================  ================================

:data:`SPEC_KINDS` lists the keywords (:data:`SPEC_TYPES` their classes).  Presets live in
:mod:`envs.presets`.  Checks that need no plant (signs, types) happen here and
raise ``ValueError`` naming the offending value; checks against the plant (body names, shapes,
delay versus physics step and episode length) happen when the environment takes the spec.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

__all__ = [
    "Spec",
    "PerturbationSpec",
    "MassSpec",
    "DelaySpec",
    "DisturbanceSpec",
    "NoiseSpec",
    "ReferenceSpec",
    "Sinusoids",
    "SPEC_TYPES",
    "SPEC_KINDS",
    "coerce_spec",
]


def _as_vector(name: str, value: Any) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1:
        raise ValueError(f"{name} must be a scalar or a 1-D sequence, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return arr


def _plain(value: Any) -> Any:
    """Mappings as plain (nested) dicts, so that a grid path can set a key inside them."""
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _is_default(value: Any, default: Any) -> bool:
    if value is default:
        return True
    if isinstance(value, np.ndarray) or callable(value) or isinstance(default, np.ndarray):
        return False
    try:
        return type(value) is type(default) and bool(value == default)
    except (TypeError, ValueError):   # e.g. a sequence against a number
        return False


class Spec:
    """Base of the spec dataclasses: the one translation of a spec keyword's value.

    ``Cls.from_any(value)`` takes the dataclass itself, a ``dict`` of its fields, ``None`` (the
    default, nothing injected) or the class's shorthand (module table); anything else is a
    ``ValueError`` naming the value.  ``spec.to_dict()`` gives the fields that differ from their
    defaults (mappings as plain dicts), so that ``Cls.from_any(spec.to_dict()) == spec``.
    """

    kind: ClassVar[str] = ""

    @classmethod
    def from_any(cls, value: Any) -> "Spec":
        if value is None:
            return cls()
        if isinstance(value, cls):
            return value
        if isinstance(value, Mapping):
            names = {f.name for f in dataclasses.fields(cls)}
            unknown = set(value) - names
            if unknown:
                raise ValueError(f"unknown field(s) {sorted(unknown)} for {cls.__name__}; fields: {sorted(names)}")
            return cls(**value)
        spec = cls._shorthand(value)
        if spec is None:
            raise ValueError(f"cannot make a {cls.__name__} from {value!r}")
        return spec

    @classmethod
    def _shorthand(cls, value: Any) -> "Spec | None":
        """The spec a shorthand stands for, or None (not a shorthand of this kind)."""
        return None

    def to_dict(self) -> dict[str, Any]:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            default = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
            if not _is_default(v, default):
                out[f.name] = _plain(v)
        return out


@dataclass(frozen=True, eq=False)
class Sinusoids:
    """Vector signal ``s(t) = offset + sum_k (sin_amp_k sin(omega_k t) + cos_amp_k cos(omega_k t))``.

    A declarative signal that the reference model integrates *exactly* (it is generated by a
    linear exosystem).  Evaluates vectorized: ``s(t)`` has shape ``(n,)`` for scalar ``t`` and
    ``(len(t), n)`` for an array.

    Parameters
    ----------
    omega : sequence of float
        Angular frequencies, rad/s.
    sin_amp, cos_amp : sequence of sequences
        One amplitude vector (length n) per frequency.
    offset : sequence of float, optional
        Constant part (length n); zero by default.
    """

    omega: Sequence[float]
    sin_amp: Sequence[Sequence[float]]
    cos_amp: Sequence[Sequence[float]]
    offset: Sequence[float] | None = None

    def __post_init__(self) -> None:
        om = np.asarray(self.omega, dtype=float).reshape(-1)
        sa = np.asarray(self.sin_amp, dtype=float).reshape(len(om), -1)
        ca = np.asarray(self.cos_amp, dtype=float).reshape(len(om), -1)
        if sa.shape != ca.shape:
            raise ValueError(f"Sinusoids sin_amp {sa.shape} and cos_amp {ca.shape} differ in shape")
        n = sa.shape[1]
        off = np.zeros(n) if self.offset is None else np.asarray(self.offset, dtype=float).reshape(-1)
        if off.shape != (n,):
            raise ValueError(f"Sinusoids offset must have length {n}, got {off.shape}")
        object.__setattr__(self, "_om", om)
        object.__setattr__(self, "_sa", sa)
        object.__setattr__(self, "_ca", ca)
        object.__setattr__(self, "_off", off)

    @property
    def n(self) -> int:
        """Dimension of the signal."""
        return self._off.shape[0]

    def __call__(self, t):
        t = np.asarray(t, dtype=float)
        ph = np.multiply.outer(t, self._om)
        return self._off + np.sin(ph) @ self._sa + np.cos(ph) @ self._ca


@dataclass(frozen=True)
class PerturbationSpec(Spec):
    """Perturbation of masses (MuJoCo plants) or named parameters (ODE plants).

    Keys are the environment's perturbable names: for rigid bodies the MJCF body names
    (``env.unwrapped.perturbable``); scaling a body's mass scales its rotational inertia by
    the same factor, and the analytic parameters follow the current masses.  For ODE plants the
    keys are parameter names (e.g. ``"V_in"`` of the buck converter).  Each name may appear in
    at most one of the three fields.

    Attributes
    ----------
    scale : mapping name -> float
        Constant multiplicative scale of the nominal value (> 0).
    scale_range : mapping name -> (low, high)
        Scale drawn uniformly per episode from ``[low, high]`` with the env's seeded generator.
    schedule : str or mapping name -> callable, optional
        Time-varying *absolute* value ``m(t)`` (kg for bodies, as the seeds write it), applied
        at every physics step; a preset name of :data:`envs.presets.PERTURBATION_SCHEDULES`
        (e.g. ``"thesis_2.5.1"``: m(t) = 2.5 + 0.5 sin 5t, M(t) = 9 + sin 4t) or a mapping.
        Callables should accept numpy arrays of times (they are evaluated vectorized once per
        control step; scalar-only callables are detected and evaluated per element).
    """

    kind: ClassVar[str] = "perturbation"
    scale: Mapping[str, float] = field(default_factory=dict)
    scale_range: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    schedule: str | Mapping[str, Callable[[Any], Any]] | None = None

    @classmethod
    def _shorthand(cls, value: Any) -> "PerturbationSpec | None":
        return cls(schedule=value) if isinstance(value, str) else None

    def __post_init__(self) -> None:
        if not isinstance(self.scale, Mapping):
            raise ValueError(f"scale must be a mapping name -> factor, got {self.scale!r}")
        if not isinstance(self.scale_range, Mapping):
            raise ValueError(f"scale_range must be a mapping name -> (low, high), got {self.scale_range!r}")
        for k, v in self.scale.items():
            if not (isinstance(v, (int, float, np.floating)) and np.isfinite(v) and v > 0):
                raise ValueError(f"scale of {k!r} must be a positive number, got {v!r}")
        for k, v in self.scale_range.items():
            try:
                lo, hi = (float(x) for x in v)
            except (TypeError, ValueError):
                raise ValueError(f"scale_range of {k!r} must be a pair (low, high), got {v!r}") from None
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo <= hi):
                raise ValueError(f"scale_range of {k!r} must satisfy 0 < low <= high, got {v!r}")
        sched = self.schedule
        if sched is not None and not isinstance(sched, str):
            if not isinstance(sched, Mapping):
                raise ValueError(f"schedule must be a preset name or a mapping name -> callable, got {sched!r}")
            for k, fn in sched.items():
                if not callable(fn):
                    raise ValueError(f"schedule of {k!r} must be callable, got {fn!r}")
        names = [set(self.scale), set(self.scale_range), set(sched) if isinstance(sched, Mapping) else set()]
        for i in range(3):
            for j in range(i + 1, 3):
                both = names[i] & names[j]
                if both:
                    raise ValueError(f"{sorted(both)} appear in more than one of scale/scale_range/schedule")

    @property
    def is_time_varying(self) -> bool:
        """True if a schedule is set."""
        return self.schedule is not None


#: The mass-perturbation spec of the MuJoCo environments (same class).
MassSpec = PerturbationSpec


@dataclass(frozen=True)
class DelaySpec(Spec):
    """Constant input (actuator) delay, realized by a FIFO at physics resolution.

    The input applied at time t is the command of time ``t - tau`` exactly (``tau`` must be a
    multiple of the physics step).  Before any command has come through, the input is the
    initial history ``phi`` (seed 003 eq. 3: ``u(t) = phi(t)`` on ``[-tau, 0]``).

    Attributes
    ----------
    tau : float
        Delay in seconds (>= 0; 0.024 and 0.030 in seed 003).
    history : float, sequence or callable
        ``phi``: a constant (scalar or input-sized vector) or a callable ``phi(t)`` of
        ``t in [-tau, 0)``.  Zero by default.
    """

    kind: ClassVar[str] = "delay"
    tau: float = 0.0
    history: float | Sequence[float] | Callable[[float], Any] = 0.0

    @classmethod
    def _shorthand(cls, value: Any) -> "DelaySpec | None":
        if isinstance(value, (int, float, np.floating)) and not isinstance(value, bool):
            return cls(tau=float(value))
        return None

    def __post_init__(self) -> None:
        if not (isinstance(self.tau, (int, float, np.floating)) and np.isfinite(self.tau)):
            raise ValueError(f"delay tau must be a finite number of seconds, got {self.tau!r}")
        if self.tau < 0:
            raise ValueError(f"delay tau must be >= 0, got {self.tau!r}")
        if not callable(self.history):
            _as_vector("delay history", self.history)


#: How a disturbance enters: ``"input"`` adds w to the applied input (a generalized force along
#: the actuator channels, e.g. cogging torque, thesis Sec. 5.7.1 where D = B); ``"state"`` adds
#: ``D w`` to the seed's state equation ``x' = f(x, u) + D w`` (thesis eq. 4.81, 4.30; seed 003 eq. 2).
DISTURBANCE_ENTRIES = ("input", "state")


@dataclass(frozen=True)
class DisturbanceSpec(Spec):
    """External disturbance ``w(t)``.

    Either ``preset`` (a name of :data:`envs.presets.DISTURBANCES`, which fixes signal, entry and
    D) or ``signal`` (a callable ``t -> w``).

    Attributes
    ----------
    preset : str, optional
    signal : callable, optional
        ``w(t)``, returning a scalar or vector; array-valued ``t`` is tried first (vectorized).
    entry : {"input", "state"}
        ``"input"``: w has the input's size and adds to the applied input (after the delay).
        In MuJoCo it is a generalized force ``input_map @ w`` (not clipped by actuator limits).
        ``"state"``: ``x' = f(x, u) + D w`` on the seed's states.  In MuJoCo the velocity rows
        become a generalized force on the plant's ``disturbance_dofs`` computed with the current
        mass matrix (exact), rows of position states (``x1' = x2 + w1`` in seed 003) a position
        increment ``h * w`` per physics step.
    D : array, optional
        ``(n_x, n_w)`` matrix for ``entry="state"``; identity if omitted.
    gain : float
        Multiplies w (for sweeps of the disturbance level); 1 by default.
    """

    kind: ClassVar[str] = "disturbance"
    preset: str | None = None
    signal: Callable[[Any], Any] | None = None
    entry: str = "input"
    D: Any = None
    gain: float = 1.0

    @classmethod
    def _shorthand(cls, value: Any) -> "DisturbanceSpec | None":
        if isinstance(value, str):
            return cls(preset=value)
        return cls(signal=value) if callable(value) else None

    def __post_init__(self) -> None:
        if self.preset is not None and not isinstance(self.preset, str):
            raise ValueError(f"disturbance preset must be a name, got {self.preset!r}")
        if self.preset is not None and self.signal is not None:
            raise ValueError(f"give either a disturbance preset or a signal, not both ({self.preset!r})")
        if self.signal is not None and not callable(self.signal):
            raise ValueError(f"disturbance signal must be callable t -> w, got {self.signal!r}")
        if self.entry not in DISTURBANCE_ENTRIES:
            raise ValueError(f"disturbance entry must be one of {DISTURBANCE_ENTRIES}, got {self.entry!r}")
        if self.D is not None:
            D = np.asarray(self.D, dtype=float)
            if D.ndim != 2 or not np.all(np.isfinite(D)):
                raise ValueError(f"disturbance D must be a finite 2-D matrix, got shape {D.shape}")
        if not (isinstance(self.gain, (int, float, np.floating)) and np.isfinite(self.gain)):
            raise ValueError(f"disturbance gain must be a finite number, got {self.gain!r}")

    @property
    def active(self) -> bool:
        """True if a disturbance is defined."""
        return self.preset is not None or self.signal is not None


@dataclass(frozen=True)
class NoiseSpec(Spec):
    """The measurement: additive Gaussian noise on the plant part of the observation (seeded by
    the env's ``reset(seed=...)``), optionally of a measured output ``y = C x``.

    Attributes
    ----------
    std : float or sequence
        Standard deviation, scalar or one per observed entry: per plant state (seed states then
        extras), or per measured output with ``output``.  The reference part of the observation
        and ``info["x"]`` are noise-free.
    output : sequence of int or matrix, optional
        What is measured: None (default) the full plant state; indices of seed states (``[0, 2]``:
        y = (x1, x3)); or an output matrix C (q, n_x) on the seed states.  The observation is
        then ``[y + noise, x_r, ...]``; the output map is fixed when the env is built (it sets
        the observation space), a reset may change ``std`` only.
    """

    kind: ClassVar[str] = "noise"
    std: float | Sequence[float] = 0.0
    output: Any = None

    @classmethod
    def _shorthand(cls, value: Any) -> "NoiseSpec | None":
        return None if isinstance(value, (str, bool)) else cls(std=value)

    def __post_init__(self) -> None:
        std = _as_vector("noise std", self.std)
        if np.any(std < 0):
            raise ValueError(f"noise std must be >= 0, got {self.std!r}")
        if self.output is not None:
            try:
                out = np.asarray(self.output, dtype=float)
            except (TypeError, ValueError):
                out = np.zeros((0, 0, 0))
            if out.ndim not in (1, 2) or out.size == 0 or not np.all(np.isfinite(out)) or (
                    out.ndim == 1 and not np.array_equal(out, np.round(out))):
                raise ValueError(f"noise output must be state indices ([0, 2]) or a finite matrix C, "
                                 f"got {self.output!r}")


@dataclass(frozen=True)
class ReferenceSpec(Spec):
    """Reference model ``x_r' = A_r x_r + D_r r(t)``, integrated exactly per control step.

    Either ``preset`` (a name of :data:`envs.presets.REFERENCES`) or ``A_r`` with ``r``.  ``x0``
    overrides the initial reference state of a preset.

    Attributes
    ----------
    preset : str, optional
    A_r : array (n_x, n_x), optional
    r : Sinusoids or callable, optional
        Reference input.  :class:`Sinusoids` is integrated exactly (augmented exosystem); a
        general callable through its quadratic interpolant over each step, integrated exactly
        (error O(dt^4) per step).  Zero if omitted.
    D_r : array (n_x, n_r), optional
        Input matrix of r; identity if omitted (thesis eq. 3.53, 5.81, seed 003 eq. 5).
    x0 : sequence, optional
        Initial reference state; zero if omitted (or the preset's).
    """

    kind: ClassVar[str] = "reference"
    preset: str | None = None
    A_r: Any = None
    r: Any = None
    D_r: Any = None
    x0: Any = None

    @classmethod
    def _shorthand(cls, value: Any) -> "ReferenceSpec | None":
        return cls(preset=value) if isinstance(value, str) else None

    def __post_init__(self) -> None:
        if self.preset is not None and not isinstance(self.preset, str):
            raise ValueError(f"reference preset must be a name, got {self.preset!r}")
        if self.preset is not None and self.A_r is not None:
            raise ValueError(f"give either a reference preset or A_r, not both ({self.preset!r})")
        if self.A_r is not None:
            A = np.asarray(self.A_r, dtype=float)
            if A.ndim != 2 or A.shape[0] != A.shape[1] or not np.all(np.isfinite(A)):
                raise ValueError(f"reference A_r must be a finite square matrix, got shape {A.shape}")
        if self.r is not None and not callable(self.r):
            raise ValueError(f"reference input r must be Sinusoids or a callable t -> r, got {self.r!r}")
        if self.x0 is not None:
            _as_vector("reference x0", self.x0)

    @property
    def active(self) -> bool:
        """True if a reference model is defined."""
        return self.preset is not None or self.A_r is not None


#: Spec keyword -> dataclass.
SPEC_TYPES: dict[str, type[Spec]] = {cls.kind: cls for cls in (PerturbationSpec, DelaySpec, DisturbanceSpec, NoiseSpec,
                                                             ReferenceSpec)}
#: The spec keywords, in the order the env takes them.
SPEC_KINDS: tuple[str, ...] = tuple(SPEC_TYPES)


def coerce_spec(kind: str, value: Any) -> Spec:
    """``SPEC_TYPES[kind].from_any(value)``: the spec of keyword ``kind`` (:meth:`Spec.from_any`);
    an unknown kind is a ``ValueError`` naming the kinds."""
    cls = SPEC_TYPES.get(kind)
    if cls is None:
        raise ValueError(f"unknown spec kind {kind!r}; kinds: {sorted(SPEC_TYPES)}")
    return cls.from_any(value)
