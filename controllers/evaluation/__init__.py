"""Policy sources for the testbed: what drives the plant, and how a run is judged.

A *source* is the design side of an episode.  It satisfies the duck-typed protocol that
:mod:`envs.testbed` defines (``envs.testbed.Source``), so this module never imports ``envs``:

* ``label`` (str), ``kind`` ("design", "baseline:<name>" for the names of
  :data:`controllers.baselines.BASELINES`, "policy"), ``path``;
* ``defaults(n_x) -> dict`` -- env keywords the source suggests (a design's x(0); the
  feed-forward baselines' ``reference_rate=True``);
* ``cost_weights(n_x, n_u) -> (Q, R)`` -- the weights of the realized cost J (None: the env's);
* ``policy_for(env) -> (policy, description)`` -- the callable ``obs -> action`` on ``env``'s
  observation layout (read from ``env.unwrapped``: ``n_x, n_u, obs_slices, reference, plant,
  Q, R``), ``ValueError`` if the source does not fit the plant;
* ``assess(traj, conditions) -> dict`` -- the certificate entry of metrics.json
  (:func:`controllers.certificate.check_certificate` for designs, "no certificate" otherwise);
* optional ``step_requirement(integrator) -> dict | None`` -- the largest physics step that
  resolves the loop (designs: :func:`controllers.stepsize.step_requirement`); the testbed picks
  or refuses the step with it (``envs.physics_step.resolve_step``).

:func:`load_source` turns a design file, a :class:`~controllers.lmi.result.DesignResult`, a
baseline name or a callable into a source.  Modules: ``compatibility`` (does a design fit the
env), ``design`` (:class:`DesignSource`), ``baseline`` (:class:`BaselineSource`,
:class:`CallableSource`).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from ..baselines import BASELINES
from .baseline import BaselineSource, CallableSource
from .compatibility import check_compatible, check_model_compatible, integrity_issue, mass_issue
from .design import DesignSource

__all__ = ["DesignSource", "BaselineSource", "CallableSource", "load_source", "check_compatible",
           "check_model_compatible", "mass_issue", "integrity_issue"]


def load_source(spec: Any, label: str | None = None, *, lqr_Q=None, lqr_R=None, trust: bool = False,
                ff_model=None, ff_model_from: str | None = None, ct_bandwidth: float | None = None):
    """A source from a design file path, a :class:`DesignResult`, a baseline name (``"zero"``,
    ``"lqr"``, ``"lqr-ff"``, ``"computed-torque"``; :class:`BaselineSource`) or a policy callable
    ``obs -> action``.  Anything that already has ``policy_for`` and ``assess`` is returned as it
    is.  Baseline options: ``lqr_Q``/``lqr_R`` the LQR weights (lqr, lqr-ff); ``ff_model`` the
    T-S model of lqr-ff's feed-forward (a TSModel or library name; None: the library's model of
    the env's plant) and ``ff_model_from`` a note on where it came from; ``ct_bandwidth`` the
    computed-torque PD bandwidth, rad/s (default :data:`controllers.baselines.CT_BANDWIDTH`).
    ``trust``: load a design file without its integrity check (``DesignResult.load(...,
    trust=True)``; the plant check of :func:`check_compatible` still applies)."""
    from ..lmi.result import DesignResult

    if hasattr(spec, "policy_for") and hasattr(spec, "assess"):
        return spec
    if isinstance(spec, DesignResult):
        return DesignSource(spec, label=label)
    if isinstance(spec, str) and spec in BASELINES:
        return BaselineSource(spec, Q=lqr_Q, R=lqr_R, label=label,
                              model=ff_model if spec == "lqr-ff" else None,
                              model_from=ff_model_from if spec == "lqr-ff" else None,
                              bandwidth=ct_bandwidth if spec == "computed-torque" else None)
    if callable(spec) and not isinstance(spec, (str, os.PathLike)):
        return CallableSource(spec, label=label)
    path = Path(str(spec))
    from tsfuzzy.models.ts_model import load_json_file

    design, issue = load_json_file(path, "design", lambda d: (DesignResult.from_dict(d, trust=trust),
                                                              integrity_issue(d) if trust else ""))
    return DesignSource(design, label=label or path.stem, path=str(path), integrity=issue)
