"""A native vector env: N episodes of one plant in lockstep, each with its own set-up.

    venv = gym.make_vec("TSFuzzy/TwoLink-v0", num_envs=64, vectorization_mode="vector_entry_point",
                        reference="eq3.54", control_dt=0.001,
                        per_env=[{"perturbation": {"scale": {"link2": s}}, "delay": tau} for s, tau in ...])
    obs, info = venv.reset(seed=0)          # env i gets seed 0 + i (or pass a list of seeds)
    obs, reward, terminated, truncated, info = venv.step(policy.batch(obs))   # (N, n_obs), (N, m)

Every env is a full single env (:class:`envs.core.TSFuzzyEnv` on its backend, built by
:func:`envs.make_env` with the common keywords updated by ``per_env[i]``), so per-env masses,
schedules, delays, disturbances, noise, references and initial states -- and their validation
-- are exactly the single env's.  What the vector env does itself, for all N envs at once in
numpy: clipping, the physics (MuJoCo envs without schedule or disturbance: one call of MuJoCo's
``rollout`` for all of them, :mod:`envs.vector.physics`; the others: the backend's own
``_advance`` on the delay line's runs), delays (a vectorized ring where it serves), reading the
states (one product with the plant's selection matrix S), the reference models (one step per
group of envs that share a reference model and its initial state), reward, operating-domain and
instability checks, observation and ``info``.  When every env is on the rollout path with a plain
observation, a step is whole-array numpy with no per-env Python (``_step_all``); otherwise per
env in Python there remain the delay-line push, the backend call and, when set, the measurement
noise draw (each env's own generator, so the noise sequences equal the single env's).

Equivalence.  For the same per-env settings, seeds and actions the physics, states and
observations are the single env's bit for bit (the same MuJoCo calls on the same inputs), and
so are the rewards and terminations (the single env's own judgement, :mod:`envs.judgement`).  :func:`run_episodes` runs
policies on it and returns per-env trajectories in the format of :func:`envs.run_episode`.

Semantics.  Gymnasium's vector API with ``AutoresetMode.NEXT_STEP`` (its default): after an env
terminated or was truncated, the next ``step`` resets it (its action is ignored; reward 0,
terminated = truncated = False) and returns its first observation.  Truncation at ``t_final``
(the env's own) and, with ``max_episode_steps=K``, after K steps as gymnasium's ``TimeLimit``
does it (``truncated`` also when the env terminated at that step).  A non-finite action row
ends that env's episode (termination "policy: action must be finite ...", the reason
:func:`envs.run_episode` records when the single env rejects it) without advancing it.
``info`` holds arrays over the envs: ``t``, ``x``, ``x_r``, ``e``, ``u``, ``u_cmd``, ``w``,
``cost``, ``delay``, ``masses`` (columns ``info_names["masses"]``), ``termination``
(strings) and ``saturated`` (the action was clipped to the input limits, as the single env's),
with gymnasium's ``_<key>`` masks (all True).  Rendering (``render_mode="rgb_array"``):
``render()`` returns a tuple of N frames, one per sub-env, gymnasium's ``VectorEnv.render``
convention.

Modules: :mod:`envs.vector.env` (the class), :mod:`envs.vector.stepping` (its step),
:mod:`envs.vector.physics` (rollout path, delay ring, ``sync``), :mod:`envs.vector.episodes`
(:func:`run_episodes`, :func:`run_tasks_vector`).
"""
from __future__ import annotations

from .env import TSFuzzyVectorEnv
from .episodes import run_episodes, run_tasks_vector

__all__ = ["TSFuzzyVectorEnv", "run_episodes", "run_tasks_vector", "VECTOR_ENTRY_POINTS"]


def _make_entry(env_id: str) -> type:
    name = env_id.split("/")[-1].replace("-", "_") + "VectorEnv"
    return type(name, (TSFuzzyVectorEnv,), {"env_id": env_id, "__doc__": f"{env_id} as a native vector env.",
                                            "__module__": __name__})


def _entries() -> dict[str, str]:
    from .. import ENV_IDS

    out = {}
    for env_id in ENV_IDS:
        cls = _make_entry(env_id)
        globals()[cls.__name__] = cls
        out[env_id] = f"{__name__}:{cls.__name__}"
    return out


#: registered id -> vector entry point (``gym.make_vec(..., vectorization_mode="vector_entry_point")``)
VECTOR_ENTRY_POINTS = _entries()
