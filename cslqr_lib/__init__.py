"""cslqr_lib: the library behind the companion notebooks to Dean, Tu, Matni and
Recht, "Safely Learning to Control the Constrained Linear Quadratic Regulator"
(ACC 2019). Equation numbers in docstrings are the paper's."""
from .sls.certifiable import CertifiableEps, largest_certifiable_eps
from .sls.constraints import l1_robustness, worst_case_values
from .sls.controller import SLSController
from .errors import DataError, InfeasibleError, SearchInconclusiveError, SolverFailedError
from .sls.doubly_robust import GapDetails, robustness_gap, robustness_gap_details
from .sls.norms import h2_norm, hinf_bounds, hinf_norm, l1_norm
from .model.polytope import Polytope
from .model.problem import ConstrainedLQR
from .analysis.simulate import Trajectory, simulate
from .learning.bootstrap import bootstrap_uncertainty
from .learning.history import LearningHistory
from .learning.safe_loop import safe_learning_loop
from .learning.least_squares import least_squares
from .sls.synthesis import SynthesisResult, smallest_tau, synthesize
from .model.section6 import double_integrator
from .model.systems import LinearSystem, Uncertainty, perturb, sample_in_uncertainty

__all__ = [
    "CertifiableEps", "ConstrainedLQR", "DataError", "GapDetails", "InfeasibleError", "LearningHistory", "LinearSystem", "Polytope",
    "SLSController", "SearchInconclusiveError", "SolverFailedError", "SynthesisResult", "Trajectory", "Uncertainty", "bootstrap_uncertainty",
    "double_integrator",
    "h2_norm", "hinf_bounds", "hinf_norm", "l1_norm", "l1_robustness", "largest_certifiable_eps",
    "least_squares",
    "perturb", "robustness_gap", "robustness_gap_details", "safe_learning_loop", "sample_in_uncertainty", "simulate", "smallest_tau", "synthesize",
    "worst_case_values",
]
