"""Identification of T-S fuzzy models (thesis Chapter 2) from equations or from MuJoCo.

* ``lp``: the interval fuzzy identification LP of eq. (2.17) (lower/upper models 2.6/2.7,
  homogeneous or affine), the Skrjanc et al. LP of Sec. 2.3.2 (eq. 2.18-2.24, and its
  l-infinity form) as the baseline, membership-weighted least squares with the residual
  turned into interval bounds, and the assembly of a ``TSModel`` with the norm-bounded form
  of eq. (2.35)-(2.40).
* ``partition``: uniform triangular premise partitions (Remark 2.2).
* ``mujoco``: T-S models of any MJCF by sampling MuJoCo (``identify_mujoco``), its
  equilibrium (``find_equilibrium``) and one-rule linearization about it (``linearize``).

Bounds of uncertain functions by interval arithmetic are in ``models.interval``.
"""
from .lp import (
    IntervalFit,
    SkrjancFit,
    cover_residual,
    fit_weighted_ls,
    identify_channel,
    identify_interval,
    identify_output,
    identify_ts,
    regressors,
    skrjanc_interval,
)
from .partition import uniform_premise, uniform_triangular

__all__ = ["IntervalFit", "SkrjancFit", "identify_interval", "skrjanc_interval", "fit_weighted_ls",
           "cover_residual", "identify_ts", "identify_channel", "identify_output", "regressors", "uniform_triangular",
           "uniform_premise",
           "identify_mujoco", "linearize", "find_equilibrium", "MujocoSystem"]


def __getattr__(name):  # the MuJoCo part imports mujoco only when asked for
    if name in ("identify_mujoco", "linearize", "find_equilibrium", "MujocoSystem"):
        from . import mujoco as _mj
        return getattr(_mj, name)
    raise AttributeError(name)
