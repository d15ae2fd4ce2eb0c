"""tsfuzzy: design Takagi-Sugeno fuzzy PDC controllers by LMIs, then test them on MuJoCo physics.

One namespace, three layers (dependencies point one way: ``envs`` and ``controllers`` import
``models``; ``envs`` never imports ``controllers``)::

    tsfuzzy.models        T-S models, the seeds' plants, identification, file formats (numpy only)
    tsfuzzy.controllers   the LMI theorems, PDC policies, certificates
    tsfuzzy.envs          gymnasium environments on MuJoCo, rollouts, sweeps, videos

The flat API below is lazy (PEP 562): ``import tsfuzzy`` loads none of numpy's heavy users, the
LMI solvers, MuJoCo or gymnasium; a name is imported from its module on first use::

    import tsfuzzy as ts
    model = ts.get_model("two_link_9rule")
    design = ts.guaranteed_cost_tracking(model, Q, R, A_r, x0=..., xr0=..., r_energy=...)
    policy = ts.PDCPolicy.from_design(design)
    env = ts.make_env("TSFuzzy/TwoLink-v0", scenario="thesis_3.5.1")

The env ids ``TSFuzzy/...`` are registered with gymnasium when :mod:`tsfuzzy.envs` is first
imported (``ts.make_env``, ``ts.rollout`` and ``ts.sweep`` import it), or by gymnasium itself from
the id's module prefix: ``gymnasium.make("tsfuzzy.envs:TSFuzzy/CartPole-v0")``.
"""
from __future__ import annotations

import pathlib as _pathlib

# A checkout used without installing it (``PYTHONPATH=<checkout>``): the subpackages are the
# repository's top-level folders beside this one (an installed tsfuzzy holds them itself).
_here = _pathlib.Path(__file__).resolve().parent
if not (_here / "models").is_dir() and (_here.parent / "models" / "__init__.py").is_file():
    __path__.append(str(_here.parent))  # noqa: F821 (the package's own __path__)
del _here, _pathlib

from .models.lazy import lazy_exports  # noqa: E402

__version__ = "0.1.0"

#: public name -> module (relative to this package) that defines it
_LAZY = {
    # models
    "TSModel": "models.ts_model", "RuleBase": "models.fuzzy", "Premise": "models.fuzzy",
    "Triangular": "models.fuzzy", "NormBounded": "models.uncertainty", "Parametric": "models.uncertainty",
    "ChannelNormBounded": "models.uncertainty",
    "get_model": "models.library", "MODELS": "models.library",
    "identify_mujoco": "models.identify", "identify_ts": "models.identify", "linearize": "models.identify",
    "identify_output": "models.identify",
    # controllers
    "PDCPolicy": "controllers.pdc", "load_policy": "controllers.pdc",
    "DesignResult": "controllers.lmi.result", "METHODS": "controllers.lmi",
    "LMIError": "controllers.lmi", "InfeasibleDesign": "controllers.lmi", "SolverFailure": "controllers.lmi",
    "NotVerified": "controllers.lmi",
    "stabilize": "controllers.lmi", "max_decay_rate": "controllers.lmi", "robust_stabilize": "controllers.lmi",
    "quadratic_cost_regulation": "controllers.lmi", "guaranteed_cost_tracking": "controllers.lmi",
    "reference_energy": "controllers.lmi", "guaranteed_cost_of_gains": "controllers.lmi",
    "hinf_stabilize": "controllers.lmi", "hinf_tracking": "controllers.lmi", "delay_hinf_tracking": "controllers.lmi",
    "plf_stabilize": "controllers.lmi", "plf_hinf": "controllers.lmi", "plf_hinf_tracking": "controllers.lmi",
    "analyze_quadratic": "controllers.lmi", "analyze_slack": "controllers.lmi",
    "max_decay_rate_analysis": "controllers.lmi", "saturated_tracking": "controllers.lmi",
    "check_certificate": "controllers.certificate", "verdict": "controllers.certificate",
    "load_source": "controllers.evaluation",
    "DesignSource": "controllers.evaluation",
    # envs
    "make_env": "envs", "ENV_IDS": "envs", "EpisodeConfig": "envs.config", "rollout": "envs.testbed",
    "sweep": "envs", "run_episode": "envs.episode",
}

__all__ = sorted(_LAZY)

__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
