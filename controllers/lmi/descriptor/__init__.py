"""H-infinity tracking for T-S fuzzy descriptor systems: thesis Chapter 5.

* ``nominal``: Theorems 5.1/5.2 (eq. 5.7-5.22), ``DescriptorDesign``, ``descriptor_control``,
  ``check_descriptor_lmis`` (numpy check of given X, K such as the printed ones);
* ``uncertain``: the uncertain model (5.25)-(5.30) and the fixed-LF Theorems 5.3-5.6
  (``descriptor_robust_fixed``), ``check_descriptor_robust`` (numpy sample check);
* ``parametric``: Theorems 5.7/5.8 for fixed gains (``descriptor_plf_analysis``);
* ``ilmi``: Algorithm 5.1 (``descriptor_ilmi``);
* ``methods``: the design-method entries (``DesignResult``) of ``scripts/design.py``.
"""
from .ilmi import descriptor_ilmi
from .methods import descriptor_design_result, descriptor_hinf_tracking_method, plf_descriptor_hinf_tracking
from .nominal import DescriptorDesign, check_descriptor_lmis, descriptor_control, descriptor_hinf_tracking
from .parametric import descriptor_fastest_mode, descriptor_fixed_analysis, descriptor_plf_analysis
from .uncertain import (
    UncertainDescriptor,
    check_descriptor_robust,
    descriptor_pairs,
    descriptor_robust_fixed,
    uncertain_descriptor_data,
)

__all__ = ["descriptor_hinf_tracking", "DescriptorDesign", "descriptor_control", "check_descriptor_lmis",
           "descriptor_robust_fixed", "descriptor_plf_analysis", "uncertain_descriptor_data", "descriptor_ilmi",
           "UncertainDescriptor", "check_descriptor_robust", "descriptor_pairs", "descriptor_design_result",
           "descriptor_hinf_tracking_method", "plf_descriptor_hinf_tracking", "descriptor_fixed_analysis",
           "descriptor_fastest_mode"]
