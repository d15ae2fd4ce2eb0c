"""The bottom layer: Takagi-Sugeno fuzzy models, the seeds' plants, uncertainty descriptions and
file formats (numpy only; imports neither ``controllers`` nor ``envs``).

Main names (imported on first use, PEP 562)::

    from tsfuzzy.models import TSModel, RuleBase, Premise, Triangular, get_model, MODELS
    model = get_model("two_link_9rule")

Modules: :mod:`models.fuzzy` (memberships, rule bases), :mod:`models.ts_model` (the T-S model
and its JSON format), :mod:`models.library` (the seeds' models), :mod:`models.uncertainty`
(norm-bounded, output-channel and parametric uncertainty), :mod:`models.plants` (analytic plants, generated
MJCF), :mod:`models.io` (atomic file writes), and the identification tools.
"""
from __future__ import annotations

from .lazy import lazy_exports

#: public name -> submodule
_LAZY = {
    "TSModel": "ts_model", "Domain": "ts_model",
    "RuleBase": "fuzzy", "Premise": "fuzzy", "Triangular": "fuzzy", "Trapezoidal": "fuzzy",
    "SectorWeight": "fuzzy", "grid_rules": "fuzzy",
    "NormBounded": "uncertainty", "Parametric": "uncertainty", "ChannelNormBounded": "uncertainty",
    "MODELS": "library", "get_model": "library",
    "atomic_write": "io", "to_jsonable": "io", "StagingDir": "io",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
