"""Runtime objects of the specs: what an env injects into the plant during an episode.

A spec (:mod:`envs.specs`) is declarative and plant-free; the objects here are the spec bound
to a plant -- validated against it, with what the episode loop needs precomputed.  Each is
built by a ``build`` classmethod that only reads its arguments (so a rejected spec changes
nothing; the env applies all of ``reset(options=)`` or none of it), one object per challenge:

* :class:`ParameterSchedule` -- mass / parameter scales, per-episode random ranges and
  time-varying schedules (:class:`~envs.specs.PerturbationSpec`);
* :class:`Disturbance` -- the signal w(t), its gain and where it enters (input or state, D);
* :class:`MeasurementNoise` -- Gaussian noise on the observed plant states;
* :class:`Window` -- the shared logic of precomputing schedule / disturbance values for a block
  of physics steps at a time (vectorized evaluation of the user's callables).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from . import presets
from .specs import DisturbanceSpec, NoiseSpec, PerturbationSpec

__all__ = ["vectorized_eval", "ParameterSchedule", "Disturbance", "MeasurementNoise", "Window"]


def vectorized_eval(fn, t: np.ndarray, name: str) -> np.ndarray:
    """Evaluate ``fn`` at the times ``t``: shape ``(len(t),) + shape of fn(t0)``.

    Tries one vectorized call (numpy-aware callables) and keeps it only if it has exactly that
    shape; otherwise evaluates element by element (scalar-only callables).
    """
    t = np.asarray(t, dtype=float)
    try:
        first = np.asarray(fn(float(t[0])), dtype=float)
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"{name} could not be evaluated at t={float(t[0])!r}: {exc}") from exc
    want = t.shape + first.shape
    try:
        out = np.asarray(fn(t), dtype=float)
        if out.shape == want:
            return out
    except Exception:  # noqa: BLE001 - scalar-only callables raise on arrays
        pass
    try:
        out = np.asarray([np.asarray(fn(float(tj)), dtype=float) for tj in t])
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"{name} could not be evaluated on [{float(t[0])!r}, {float(t[-1])!r}]: {exc}") from exc
    if out.shape != want:
        raise ValueError(f"{name} must return values of one shape {first.shape}, got {out.shape[1:]}")
    return out


@dataclass
class ParameterSchedule:
    """Scales, per-episode ranges and schedules of the perturbable names (bodies or parameters)."""

    scale: dict[str, float] = field(default_factory=dict)
    range: dict[str, tuple[float, float]] = field(default_factory=dict)
    sched: dict[str, Callable] = field(default_factory=dict)
    nominal: dict[str, float] = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        """The scheduled names, in schedule order (columns of :meth:`at`)."""
        return tuple(self.sched)

    @classmethod
    def build(cls, spec: PerturbationSpec, plant_name: str, perturbable, nominal: Mapping[str, float],
              t_final: float) -> "ParameterSchedule":
        names = set(perturbable)
        sched = spec.schedule
        if isinstance(sched, str):
            preset = presets.PERTURBATION_SCHEDULES.get(sched)
            if preset is None:
                raise ValueError(
                    f"unknown perturbation schedule preset {sched!r}; presets: {sorted(presets.PERTURBATION_SCHEDULES)}"
                )
            if preset.plant != plant_name:
                raise ValueError(f"schedule preset {sched!r} is for plant {preset.plant!r}, not {plant_name!r}")
            sched = dict(preset.bodies)
            clash = set(sched) & (set(spec.scale) | set(spec.scale_range))
            if clash:
                raise ValueError(f"{sorted(clash)} are both scheduled by {spec.schedule!r} and scaled")
        sched = dict(sched or {})
        for k in set(spec.scale) | set(spec.scale_range) | set(sched):
            if k not in names:
                raise ValueError(f"{plant_name} has no perturbable {k!r}; names: {sorted(names)}")
        for k, fn in sched.items():
            v = vectorized_eval(fn, np.array([0.0, t_final]), f"schedule of {k!r}")
            if v.ndim != 1 or not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise ValueError(f"schedule of {k!r} must return positive values, got {v!r} at t=0, t_final")
        return cls(dict(spec.scale), {k: tuple(map(float, v)) for k, v in spec.scale_range.items()}, sched,
                   dict(nominal))

    def episode_values(self, rng: np.random.Generator) -> dict[str, float]:
        """Values at the start of an episode: nominal, scaled, drawn from the ranges (seeded),
        scheduled values at t = 0."""
        values = dict(self.nominal)
        for k, s in self.scale.items():
            values[k] = self.nominal[k] * s
        for k, (lo, hi) in self.range.items():
            values[k] = self.nominal[k] * float(rng.uniform(lo, hi))
        for k, fn in self.sched.items():
            values[k] = float(vectorized_eval(fn, np.array([0.0]), k)[0])
        return values

    def at(self, t: np.ndarray) -> np.ndarray:
        """Scheduled values at times ``t``, shape ``(len(t), n_scheduled)``, checked positive."""
        cols = []
        for k in self.names:
            v = vectorized_eval(self.sched[k], t, f"schedule of {k!r}")
            if v.shape != t.shape or not (np.all(np.isfinite(v)) and np.all(v > 0)):
                raise ValueError(f"schedule of {k!r} must give one positive finite value per time")
            cols.append(v)
        return np.stack(cols, axis=1)


@dataclass
class Disturbance:
    """w(t) times ``gain``, entering the input (``mode="input"``) or the state through ``D``."""

    mode: str | None = None
    signal: Callable | None = None
    gain: float = 1.0
    D: np.ndarray | None = None
    n_w: int = 0

    @classmethod
    def build(cls, spec: DisturbanceSpec, plant_name: str, n_x: int, n_u: int, control_dt: float) -> "Disturbance":
        if spec.preset is not None:
            preset = presets.DISTURBANCES.get(spec.preset)
            if preset is None:
                raise ValueError(f"unknown disturbance preset {spec.preset!r}; presets: {sorted(presets.DISTURBANCES)}")
            if plant_name not in preset.plants:
                raise ValueError(f"disturbance preset {spec.preset!r} is for {preset.plants}, not {plant_name!r}")
            spec = dataclasses.replace(preset.spec, gain=spec.gain)
        if spec.signal is None:
            return cls()
        w0 = vectorized_eval(spec.signal, np.array([0.0, control_dt]), "disturbance signal")
        if w0.ndim == 1:
            w0 = w0[:, None]
        n_w = w0.shape[1]
        if spec.entry == "input":
            if n_w != n_u:
                raise ValueError(f"an input disturbance must have {n_u} components, got w(0) of shape {w0[0].shape}")
            D = None
        else:
            D = np.eye(n_x, n_w) if spec.D is None else np.asarray(spec.D, dtype=float)
            if D.shape != (n_x, n_w):
                raise ValueError(f"disturbance D must have shape ({n_x}, {n_w}), got {D.shape}")
        if not np.all(np.isfinite(w0)):
            raise ValueError(f"disturbance signal must be finite, got w(0)={w0[0]!r}")
        return cls(spec.entry, spec.signal, float(spec.gain), D, n_w)

    def at(self, t: np.ndarray) -> np.ndarray:
        """Disturbance at the times ``t`` (vectorized), shape ``(len(t), n_w)``, gain applied."""
        W = vectorized_eval(self.signal, t, "disturbance signal")
        if W.ndim == 1:
            W = W[:, None]
        if W.shape != (len(t), self.n_w) or not np.all(np.isfinite(W)):
            raise ValueError(f"disturbance signal must give {self.n_w} finite values per time, got shape {W.shape}")
        return W * self.gain if self.gain != 1.0 else W


@dataclass
class MeasurementNoise:
    """The measurement model of a :class:`~envs.specs.NoiseSpec`: Gaussian noise of standard
    deviation ``std`` (None: off) on the full plant state, or -- with an output map -- the
    measured output ``y = C x + n`` of the seed states (``index``: the rows of C select states).
    ``n_out``: the number of measured outputs (None: the full state is observed)."""

    std: np.ndarray | None = None
    C: np.ndarray | None = None
    index: list | None = None
    n_out: int | None = None

    @classmethod
    def build(cls, spec: NoiseSpec, n_state: int, n_x: int) -> "MeasurementNoise":
        C = index = q = None
        if spec.output is not None:
            out = np.asarray(spec.output, dtype=float)
            if out.ndim == 1:
                index = [int(i) for i in out]
                if any(not 0 <= i < n_x for i in index):
                    raise ValueError(f"noise output indices must lie in 0..{n_x - 1} (the seed states), got "
                                     f"{np.asarray(spec.output).tolist()}")
                q = len(index)
            else:
                if out.shape[1] != n_x:
                    raise ValueError(f"noise output matrix C must have {n_x} columns (the seed states), got shape "
                                     f"{out.shape}")
                C, q = out, out.shape[0]
        n = n_state if q is None else q
        std = np.asarray(spec.std, dtype=float)
        if std.ndim == 0:
            std = np.full(n, float(std))
        if std.shape != (n,):
            what = "plant states" if q is None else "measured outputs"
            raise ValueError(f"noise std must be a scalar or have length {n} (the {what}), got {spec.std!r}")
        return cls(std if np.any(std > 0) else None, C, index, q)

    def apply(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The noisy full state ``x + std n`` (no output map)."""
        return x + self.std * rng.standard_normal(x.shape[0])

    def measure(self, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The measured output ``y = C x + std n`` of the full state ``x`` (an output map)."""
        y = x[self.index] if self.index is not None else self.C @ x[: self.C.shape[1]]
        return y if self.std is None else y + self.std * rng.standard_normal(y.shape[0])


class Window:
    """Blocks of physics steps ``[start, end)`` whose schedule / disturbance values are
    precomputed at once (vectorized calls of the user's callables)."""

    #: physics steps precomputed at a time
    SIZE = 1024

    def __init__(self) -> None:
        self.start = self.end = 0

    def times(self, k0: int, frame_skip: int, h: float) -> tuple[int, np.ndarray]:
        """Open the window at physics step ``k0``: (its length, the physics-step indices)."""
        n = max(self.SIZE, frame_skip)
        self.start, self.end = k0, k0 + n
        return n, k0 + np.arange(n)

    def covers(self, k0: int, n_f: int) -> bool:
        return k0 + n_f <= self.end
