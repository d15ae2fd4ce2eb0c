"""The LMI layer: theorems -> PDC gains with a verified certificate.

Every theorem builds an ``LMIProblem`` (``core``), relaxes its double sums (``relax``),
solves with Clarabel (SCS selectable) and checks each LMI in numpy before returning a
``DesignResult`` (``result``).  ``METHODS`` maps the design-method names used by the scripts
to the functions.
"""
from .analysis import analyze_quadratic, analyze_slack, max_decay_rate_analysis
from .core import InfeasibleDesign, LMIError, LMIProblem, NotVerified, SolverFailure, VerificationReport
from .cost import guaranteed_cost_tracking, reference_energy
from .cost_of_gains import GainCostBound, guaranteed_cost_of_gains
from .decay import max_decay_rate
from .delay import delay_hinf_tracking
from .descriptor import descriptor_hinf_tracking_method, plf_descriptor_hinf_tracking
from .hinf import hinf_stabilize, hinf_tracking
from .homotopy import HomotopyNotConverged, full_state_min_trace, partial_state_homotopy
from .observer import observer_pdc
from .observer_hinf import design_nerve_fibre
from .parametric import plf_hinf, plf_hinf_tracking, plf_stabilize
from .registry import REGISTRY, methods
from .relax import RELAXATIONS
from .result import DesignResult
from .robust import robust_stabilize
from .stability import quadratic_cost_regulation, stabilize
from .tracking import saturated_tracking

#: design method name -> library function, from the theorem records (``registry.REGISTRY``) that the
#: theorem modules imported above registered (in their import order)
METHODS = methods()

__all__ = [
    "METHODS", "REGISTRY", "RELAXATIONS", "DesignResult", "LMIProblem", "VerificationReport",
    "LMIError", "InfeasibleDesign", "SolverFailure", "NotVerified",
    "stabilize", "max_decay_rate", "robust_stabilize", "guaranteed_cost_tracking", "reference_energy",
    "guaranteed_cost_of_gains", "GainCostBound",
    "hinf_stabilize", "hinf_tracking",
    "descriptor_hinf_tracking_method", "plf_descriptor_hinf_tracking", "delay_hinf_tracking",
    "plf_stabilize", "plf_hinf", "plf_hinf_tracking",
    "partial_state_homotopy", "full_state_min_trace", "HomotopyNotConverged", "observer_pdc", "design_nerve_fibre",
    "quadratic_cost_regulation", "analyze_quadratic", "analyze_slack", "max_decay_rate_analysis",
    "saturated_tracking",
]
