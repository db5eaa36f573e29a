"""cslqr_lib: the library behind the companion notebooks to Dean, Tu, Matni and
Recht, "Safely Learning to Control the Constrained Linear Quadratic Regulator"
(ACC 2019). Equation numbers in docstrings are the paper's."""
from .constraints import l1_robustness, worst_case_values
from .controller import SLSController
from .errors import InfeasibleError, SolverFailedError
from .gap import GapDetails, robustness_gap, robustness_gap_details
from .norms import h2_norm, hinf_bounds, hinf_norm, l1_norm
from .polytope import Polytope
from .problem import ConstrainedLQR
from .simulate import Trajectory, least_squares, simulate
from .synthesis import SynthesisResult, smallest_tau, synthesize
from .systems import LinearSystem, Uncertainty, double_integrator, perturb, sample_in_uncertainty

__all__ = [
    "ConstrainedLQR", "GapDetails", "InfeasibleError", "LinearSystem", "Polytope", "SLSController",
    "SolverFailedError", "SynthesisResult", "Trajectory", "Uncertainty", "double_integrator",
    "h2_norm", "hinf_bounds", "hinf_norm", "l1_norm", "l1_robustness", "least_squares",
    "perturb", "robustness_gap", "robustness_gap_details", "sample_in_uncertainty", "simulate", "smallest_tau", "synthesize",
    "worst_case_values",
]
