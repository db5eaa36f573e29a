"""Why robustness at all: the certainty-equivalent constrained LQR (Proposition 2.1 on the
estimate, as if it were the truth) against the robust one (3.6), on true systems sampled in the
uncertainty set around the estimate.

The certainty-equivalent design meets every constraint for every admissible disturbance *on
the estimate*, and where a constraint is active it meets it with equality; on a true system a
model error ``Delta`` away it can then exceed it. :func:`compare_certainty_equivalence`
computes, on each sampled system, the exact worst case over all admissible disturbances
(:func:`cslqr_lib.theory.estimation.worst_case_peaks`; a ratio above 1 is a violation that some
disturbance sequence achieves), and :func:`worst_case_runs` simulates both controllers on the
worst sampled system under the disturbance that is worst for each (it reaches the exact worst
case at that time: :func:`cslqr_lib.analysis.bruteforce.worst_case_trajectory`).
"""
from dataclasses import dataclass

import numpy as np

from ..analysis.bruteforce import exact_worst_case, worst_case_trajectory
from ..model.problem import ConstrainedLQR
from ..model.systems import Uncertainty, sample_in_uncertainty
from ..sls.synthesis import SynthesisResult, synthesize
from ..analysis.batch import worst_case_peaks
from ..validation import as_positive_int


@dataclass
class CEComparison:
    """Certainty equivalence against robustness on sampled true systems.

    Attributes
    ----------
    problem : ConstrainedLQR
        The problem on the estimate.
    uncertainty : Uncertainty
        The set the true systems are sampled in (on its boundary).
    ce : SynthesisResult
        Proposition 2.1 on the estimate (exact FIR problem of length ``L``).
    robust : SynthesisResult
        (3.6) on the estimate against ``uncertainty``.
    systems : list of LinearSystem
        The sampled true systems.
    ce_ratios : ndarray, shape (N, 2)
        Exact worst-case state and input ratios of ``ce`` on each system (``> 1``: violated).
    robust_ratios : ndarray, shape (N, 2)
        The same for ``robust``.
    """

    problem: ConstrainedLQR
    uncertainty: Uncertainty
    ce: SynthesisResult
    robust: SynthesisResult
    systems: list
    ce_ratios: np.ndarray
    robust_ratios: np.ndarray

    @property
    def violations(self):
        """``(certainty-equivalent, robust)``: how many sampled systems each violates."""
        return (int(np.sum(self.ce_ratios.max(axis=1) > 1)),
                int(np.sum(self.robust_ratios.max(axis=1) > 1)))

    @property
    def worst(self):
        """Index of the sampled system where the certainty-equivalent design does worst."""
        return int(np.argmax(self.ce_ratios.max(axis=1)))


def compare_certainty_equivalence(prob, uncertainty, L, n_systems, rng=None):
    """Both designs on the estimate ``prob.system`` and their exact worst cases on
    ``n_systems`` true systems sampled on the boundary of ``uncertainty`` around it.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the estimate.
    uncertainty : Uncertainty
        The model-error budget (the set the truth is known to lie in).
    L : int
        FIR length of both designs.
    n_systems : int
        True systems sampled (:func:`cslqr_lib.sample_in_uncertainty`).
    rng : numpy Generator, seed or None
        Randomness of the samples.

    Returns
    -------
    CEComparison

    Raises
    ------
    InfeasibleError
        When either design is infeasible.
    """
    if not isinstance(prob, ConstrainedLQR):
        raise TypeError(f"prob must be a ConstrainedLQR, got {type(prob).__name__}")
    if not isinstance(uncertainty, Uncertainty):
        raise TypeError(f"uncertainty must be an Uncertainty, got {type(uncertainty).__name__}")
    n_systems = as_positive_int(n_systems, "n_systems")
    rng = np.random.default_rng(rng)
    ce = synthesize(prob, L)
    robust = synthesize(prob, L, uncertainty=uncertainty)
    systems = [sample_in_uncertainty(prob.system, uncertainty, rng=rng) for _ in range(n_systems)]
    peaks = [[worst_case_peaks(r, s, prob.X, prob.U, prob.x0, prob.sigma_w, 0.0) for s in systems]
             for r in (ce, robust)]
    return CEComparison(prob, uncertainty, ce, robust, systems, np.array(peaks[0]),
                        np.array(peaks[1]))


@dataclass
class WorstCaseRun:
    """One controller on one true system under the disturbance worst for one constraint.

    Attributes
    ----------
    trajectory : Trajectory
        The simulated closed loop.
    signal : str
        ``"x"`` or ``"u"``: which constraint is attacked.
    row : int
        The row ``F_j`` of that constraint.
    k : int
        The time at which the disturbance maximises ``F_j (.)_k``.
    value : float
        The exact worst case ``max F_j (.)_k`` there (reached by the trajectory).
    bound : float
        ``b_j``.
    """

    trajectory: object
    signal: str
    row: int
    k: int
    value: float
    bound: float


def worst_case_runs(comparison, horizon=60):
    """Both controllers on the worst sampled system, each under the disturbance that is worst
    *for it* for the constraint row and the time at which the certainty-equivalent design
    violates most.

    Parameters
    ----------
    comparison : CEComparison
        From :func:`compare_certainty_equivalence`.
    horizon : int
        Time steps searched for the worst time (and simulated, plus 10).

    Returns
    -------
    dict
        ``{"certainty equivalent": WorstCaseRun, "robust": WorstCaseRun}``.
    """
    horizon = as_positive_int(horizon, "horizon")
    c, p = comparison, comparison.problem
    system = c.systems[c.worst]
    signal = "u" if c.ce_ratios[c.worst, 1] >= c.ce_ratios[c.worst, 0] else "x"
    P = p.U if signal == "u" else p.X
    ex = exact_worst_case(system, c.ce.controller(), p.x0, p.sigma_w, P.F, T=horizon,
                          signal=signal)
    share = ex.upper / P.b
    k, row = np.unravel_index(int(np.argmax(share)), share.shape)
    out = {}
    for name, res in (("certainty equivalent", c.ce), ("robust", c.robust)):
        ctrl = res.controller()
        worst = exact_worst_case(system, ctrl, p.x0, p.sigma_w, P.F[row:row + 1], T=horizon,
                                 signal=signal)
        traj = worst_case_trajectory(system, ctrl, p.x0, p.sigma_w, P.F[row], int(k),
                                     T=horizon + 10, signal=signal)
        out[name] = WorstCaseRun(traj, signal, int(row), int(k), float(worst.upper[k, 0]),
                                 float(P.b[row]))
    return out
