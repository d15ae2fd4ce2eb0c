"""What an env publishes about itself for other code (the vector env, the testbed, plots):
:class:`EnvLayout` (``env.layout``), what the env fixes when it is built, read-only, and
:class:`EnvRuntime` (``env.runtime``), a view of the episode in progress with the steps of the
backend protocol a vector env drives.  Other modules read these instead of an env's private
members (:class:`envs.core.TSFuzzyEnv` builds both)."""
from __future__ import annotations

import types
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from .injection import MeasurementNoise
from .judgement import Domain, StageCost
from .reference import ReferenceModel

if TYPE_CHECKING:
    from .core import TSFuzzyEnv

__all__ = ["EnvLayout", "EnvRuntime"]


@dataclass(frozen=True)
class EnvLayout:
    """What an env fixes when it is built (``env.layout``), read-only: sizes, time grid, the
    observation's layout, the input limits and the per-step judgement (the cost and the domain,
    :mod:`envs.judgement`).  The vector env checks that its sub-envs share one layout and steps
    them with it.

    Attributes
    ----------
    plant : the plant's name; ``plant_type`` its class.
    n_x, n_extra, n_u, n_state, n_obs : seed states, extra states, inputs, n_x + n_extra, observation size.
    physics_dt, control_dt, frame_skip, t_final, max_steps : the time grid (s, s, physics steps per
        control step, s, control steps per episode).
    obs_slices : the observation's slices (read-only mapping; module docstring).
    u_low, u_high : the physical input limits (read-only arrays).
    cost, domain : the reward's :class:`~envs.judgement.StageCost` and the :class:`~envs.judgement.Domain`.
    has_reference, reference_rate, normalize_actions, measured : a reference model is set; x_r' is
        observed; actions are scaled from [-1, 1]; a measured output y = C x is observed.
    own_observation : the observation is more than ``[x (+ noise), x_r]`` of the state: a
        plant's own measurement, x_r' (needs the env's time) or a measured output -- what a
        vector env must ask the sub-env for, row by row (:meth:`EnvRuntime.observe`).
    extra_termination : the env ends episodes by a rule of its own beyond the domain.
    """

    plant: str
    plant_type: type
    n_x: int
    n_extra: int
    n_u: int
    n_state: int
    n_obs: int
    physics_dt: float
    control_dt: float
    frame_skip: int
    t_final: float
    max_steps: int
    obs_slices: Mapping[str, slice]
    u_low: np.ndarray
    u_high: np.ndarray
    cost: StageCost
    domain: Domain
    has_reference: bool
    reference_rate: bool
    normalize_actions: bool
    measured: bool
    own_observation: bool
    extra_termination: bool

    @classmethod
    def of(cls, env: "TSFuzzyEnv", *, own_observation: bool) -> "EnvLayout":
        """The layout of a built ``env`` (``env.layout``); ``own_observation``: the backend
        defines its own observation (x_r' and a measured output add to it)."""
        lo, hi = env._u_lo.copy(), env._u_hi.copy()
        lo.setflags(write=False)
        hi.setflags(write=False)
        measured = env._noise.n_out is not None
        return cls(
            plant=env.plant.name, plant_type=type(env.plant), n_x=env.n_x, n_extra=env.n_extra, n_u=env.n_u,
            n_state=env.n_state, n_obs=int(env.observation_space.shape[0]), physics_dt=env.physics_dt,
            control_dt=env.control_dt, frame_skip=env.frame_skip, t_final=env.t_final, max_steps=env.max_steps,
            obs_slices=types.MappingProxyType(dict(env.obs_slices)), u_low=lo, u_high=hi, cost=env._stage_cost,
            domain=env._domain, has_reference=env._has_reference, reference_rate=env._reference_rate,
            normalize_actions=env.normalize_actions, measured=measured,
            own_observation=bool(own_observation or env._reference_rate or measured),
            extra_termination=bool(getattr(env, "extra_termination", False)))

    def differences(self, other: "EnvLayout") -> list[str]:
        """The attributes in which ``other`` differs from this layout (a vector env needs one time
        grid, one observation/action layout and one plant), in words."""
        out = []
        for name in ("plant", "plant_type", "n_x", "n_extra", "n_u", "n_obs", "physics_dt", "frame_skip", "max_steps",
                     "has_reference", "reference_rate", "normalize_actions", "measured"):
            if getattr(self, name) != getattr(other, name):
                out.append(f"{name} = {getattr(other, name)!r} differs from env 0's {getattr(self, name)!r}")
        if not (np.array_equal(self.u_low, other.u_low) and np.array_equal(self.u_high, other.u_high)):
            out.append(f"input limits {other.u_low.tolist()} .. {other.u_high.tolist()} differ from env 0's "
                       f"{self.u_low.tolist()} .. {self.u_high.tolist()}")
        return out


class EnvRuntime:
    """A view of an env's episode in progress (``env.runtime``): read-only state, and the steps
    of the backend protocol that a vector env drives on its sub-envs (:mod:`envs.vector`) --
    what it uses instead of the env's private members.

    State: ``k`` / ``kphys`` (control / physics steps taken), ``masses`` (current masses or
    parameter values, a copy), ``w_last`` (disturbance at the last physics step), ``scheduled``
    (a time-varying mass schedule is in force), ``disturbed`` (a disturbance is), ``noise`` (the
    :class:`~envs.injection.MeasurementNoise` in force, ``std`` None when off), ``reference``
    (the reference model or None), ``delay_steps`` and ``delay_history`` (the delay line's
    constant initial history, None for a callable one).

    Steps: :meth:`stage_reset` / :meth:`start` (a reset in two phases, so that a vector env
    validates every row before it starts any), :meth:`push_delay`, :meth:`advance`,
    :meth:`read_state`, :meth:`observe` and :meth:`render`.
    """

    __slots__ = ("_env",)

    def __init__(self, env: "TSFuzzyEnv") -> None:
        self._env = env

    # ---- state
    @property
    def k(self) -> int:
        return self._env._k

    @property
    def kphys(self) -> int:
        return self._env._kphys

    @property
    def masses(self) -> dict[str, float]:
        return dict(self._env._current)

    @property
    def w_last(self) -> np.ndarray:
        return self._env._w_last

    @property
    def scheduled(self) -> bool:
        return bool(self._env._pert.sched)

    @property
    def disturbed(self) -> bool:
        return self._env._dist.mode is not None

    @property
    def noise(self) -> MeasurementNoise:
        return self._env._noise

    @property
    def reference(self) -> ReferenceModel | None:
        return self._env.reference

    @property
    def delay_steps(self) -> int:
        return self._env.delay_line.n_delay

    @property
    def delay_history(self) -> np.ndarray | None:
        return self._env.delay_line.constant_history

    # ---- the steps a vector env drives
    def stage_reset(self, options: Mapping[str, Any] | None) -> tuple:
        """Validate reset ``options`` and build what they set, changing nothing (``env.reset``'s first half)."""
        return self._env._stage_reset(options)

    def start(self, seed: int | None, staged: tuple):
        """Apply a staged reset and start the episode: (obs, info) (``env.reset``'s second half)."""
        return self._env._start(seed, staged)

    def push_delay(self, u: np.ndarray, count: int) -> list:
        """The delay line's runs of the applied input for command ``u`` held ``count`` physics steps."""
        return self._env.delay_line.push(u, count)

    def advance(self, runs, k0: int) -> str | None:
        """Advance the physics over ``runs`` from physics step ``k0``: None or the problem."""
        return self._env._advance(runs, k0)

    def read_state(self) -> np.ndarray:
        return self._env._read_state()

    def observe(self, x: np.ndarray, x_r: np.ndarray, kphys: int) -> np.ndarray:
        """The env's own observation of state ``x`` with reference state ``x_r`` at physics step
        ``kphys`` (the env's clock and reference state are set to them first)."""
        e = self._env
        e._xr, e._kphys = x_r, int(kphys)
        return e._observe(x)

    def render(self, x_r: np.ndarray):
        """The env's frame with the reference ghost at ``x_r`` (the env's reference state is set to it)."""
        self._env._xr = np.array(x_r, dtype=float)
        return self._env.render()
