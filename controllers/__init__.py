"""The design side: LMI theorems (:mod:`controllers.lmi`), PDC policies, baselines, certificate
checks and the policy sources the testbed runs (imports ``models``, never ``envs``).

Main names (imported on first use, PEP 562, so ``import controllers`` is cheap and
``from controllers import PDCPolicy`` does not load the LMI solvers)::

    from tsfuzzy.controllers import load_source, PDCPolicy, METHODS, DesignResult
    source = load_source("design.json")          # for envs.rollout / envs.sweep
"""
from __future__ import annotations

from tsfuzzy.models.lazy import lazy_exports

#: public name -> submodule
_LAZY = {
    "PDCPolicy": "pdc", "load_policy": "pdc",
    "LinearPolicy": "baselines", "ZeroPolicy": "baselines", "lqr_gain": "baselines",
    "regulation_policy": "baselines", "BASELINES": "baselines",
    "check_certificate": "certificate", "CHECKS": "certificate", "register_check": "certificate",
    "DesignSource": "evaluation", "BaselineSource": "evaluation", "CallableSource": "evaluation",
    "load_source": "evaluation",
    "design_manipulator_gc": "examples",
    "DesignResult": "lmi.result",
    "METHODS": "lmi", "LMIError": "lmi",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
