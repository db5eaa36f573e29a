"""The checks of notebook 03 (the FIR problem (3.6), Appendix A): what the tail ``V`` does,
the cost against the FIR length ``L`` (converging to ``control.dlqr``'s optimum), the
H-infinity constraint as the Gram-matrix SDP of Dumitrescu's Theorem 5.8 against the library's
certified bracket, and the Gram LMI against the library's cutting planes at fixed
``(gamma, tau)``.

Each function returns numbers; the notebook prints and plots them and its folded check cells
assert what its prose claims.
"""
import time
from dataclasses import dataclass

import numpy as np

from ..analysis import lmi

from ..analysis import model_errors
from ..analysis.closed_loop import lqr_cost, responses
from ..model.polytope import Polytope
from ..model.problem import ConstrainedLQR
from ..model.systems import Uncertainty
from ..sls.norms import hinf_bounds, sigma_on_grid, stack_taps
from ..sls.synthesis import SynthesisResult, synthesize
from ..validation import check_type


def _check_prob(prob):
    check_type(prob, "prob", ConstrainedLQR)


def _check_unc(uncertainty):
    check_type(uncertainty, "uncertainty", Uncertainty)


@dataclass
class TailDemo:
    """The tail ``V`` of (3.6).

    Attributes
    ----------
    optimised_tails : dict
        ``L -> ||V||_2`` with gamma and tau optimised (the objective pays for a tail: ~0).
    fixed : SynthesisResult
        The synthesis at the fixed ``(gamma, tau)`` and short ``L`` (slack spent on a tail).
    realised_difference : float
        Largest difference between ``Phi (I - z^-L V)^-1`` (series division) and the
        controller's realisation on the design model: the closed loop is not ``Phi``.
    """

    optimised_tails: dict
    fixed: SynthesisResult
    realised_difference: float


def tail_demo(prob, uncertainty, Ls=(4, 6, 10, 15), L_fixed=6, gamma=0.6, tau=0.6, T=40):
    """``||V||_2`` at the optimum for several ``L``, and the tail a fixed ``(gamma, tau)`` with slack
    buys, with the check that the design model's closed loop is ``Phi (I - z^-L V)^-1``.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the design model.
    uncertainty : Uncertainty
        The budget.
    Ls : sequence of int
        FIR lengths of the optimised syntheses.
    L_fixed : int
        FIR length of the fixed synthesis.
    gamma, tau : float
        The fixed values.
    T : int
        Taps compared.

    Returns
    -------
    TailDemo
    """
    _check_prob(prob)
    _check_unc(uncertainty)
    tails = {int(L): float(np.linalg.norm(synthesize(prob, L=L, uncertainty=uncertainty).V, 2))
             for L in Ls}
    res = synthesize(prob, L=L_fixed, uncertainty=uncertainty, gamma=gamma, tau=tau)
    n, d = prob.n, prob.d
    px, pu = model_errors.true_response(res.phi_x, res.phi_u, res.V, np.zeros((n, n)), np.zeros((n, d)), T)
    qx, qu = responses(res.controller(), prob.system, T)
    return TailDemo(tails, res, float(max(np.abs(px - qx).max(), np.abs(pu - qu).max())))


@dataclass
class CostAgainstL:
    """The cost against the FIR length.

    Attributes
    ----------
    J_star : float
        ``sqrt(tr P)`` of the Riccati equation (the unconstrained optimum).
    Ls : numpy.ndarray of int, shape (m,)
        Lengths of the exact nominal FIR problem.
    J_nominal : numpy.ndarray, shape (m,)
        Its cost ``J_L`` (huge box, ``x0 = 0``: constraints slack).
    Ls_robust : numpy.ndarray of int, shape (r,)
        Lengths of the robust problem.
    robust : list of SynthesisResult
        (3.6) at each of them.
    """

    J_star: float
    Ls: np.ndarray
    J_nominal: np.ndarray
    Ls_robust: np.ndarray
    robust: list

    @property
    def gap(self):
        """``J_L^2 / tr P - 1`` of the nominal problem."""
        return self.J_nominal ** 2 / self.J_star ** 2 - 1

    @property
    def objective(self):
        """``J/(1-gamma)`` of each robust synthesis."""
        return np.array([r.bound for r in self.robust])


def cost_against_L(true_prob, design_prob, uncertainty, Ls=(2, 4, 8, 16, 32, 64),
                   Ls_robust=(6, 10, 15, 20), box=1e4):
    """The exact nominal FIR cost against ``L`` (slack constraints) and the robust objective.

    Parameters
    ----------
    true_prob : ConstrainedLQR
        On the true system (its boxes are replaced by ``box`` for the nominal curve).
    design_prob : ConstrainedLQR
        On the design model, for the robust problem (3.6).
    uncertainty : Uncertainty
        The budget of the robust problem.
    Ls, Ls_robust : sequences of int
        FIR lengths.
    box : float
        Radius of the slack boxes.

    Returns
    -------
    CostAgainstL
    """
    _check_prob(true_prob)
    _check_prob(design_prob)
    _check_unc(uncertainty)
    big = true_prob.replace(X=Polytope.box(true_prob.n, box), U=Polytope.box(true_prob.d, box))
    J = np.array([synthesize(big, L=L).cost for L in Ls])
    rob = [synthesize(design_prob, L=L, uncertainty=uncertainty) for L in Ls_robust]
    return CostAgainstL(lqr_cost(true_prob.system, true_prob.Q, true_prob.R), np.array(Ls), J,
                        np.array(Ls_robust), rob)


@dataclass
class HinfSDP:
    """The H-infinity term of a response three ways.

    Attributes
    ----------
    sdp : float
        The Gram-matrix SDP's value (Dumitrescu, Theorem 5.8).
    lower, upper : float
        The library's certified bracket (:func:`cslqr_lib.hinf_bounds`).
    omega : float
        Where the bracket's maximum sits.
    grid_max : float
        The maximum over a coarse frequency grid (only ever a lower bound).
    seconds : float
        The SDP's solve time.
    """

    sdp: float
    lower: float
    upper: float
    omega: float
    grid_max: float
    seconds: float


def hinf_sdp(res, uncertainty, n_grid=9, solver=None):
    """``||[eps_A2 Phi_x; eps_B2 Phi_u]||_Hinf`` of ``res`` by the SDP, the certified bracket and a grid.

    Parameters
    ----------
    res : SynthesisResult
        The responses.
    uncertainty : Uncertainty
        Supplies ``eps_A_2``, ``eps_B_2``.
    n_grid : int
        Points of the coarse grid on ``[0, pi]``.
    solver : str or None
        One cvxpy solver for the SDP instead of the reference's chain
        (:func:`cslqr_lib.analysis.lmi.solve_checked`: accepted by its residuals).

    Returns
    -------
    HinfSDP
    """
    _check_unc(uncertainty)
    check_type(res, "res", SynthesisResult)
    G = stack_taps(res.phi_x, res.phi_u, uncertainty.eps_A_2, uncertainty.eps_B_2)
    t0 = time.perf_counter()
    sdp_value = lmi.hinf_norm_lmi(G, solver)
    seconds = time.perf_counter() - t0
    lower, upper, omega = hinf_bounds(G)
    _, sig = sigma_on_grid(G, n_grid)
    return HinfSDP(sdp_value, float(lower), float(upper), float(omega), float(sig.max()), seconds)


@dataclass
class LMIvsCuts:
    """(3.6) at fixed ``(gamma, tau)`` by the Gram LMI and by the library's cutting planes.

    Attributes
    ----------
    cost_lmi, cost_cuts : float
        ``J`` of each optimum.
    seconds_lmi, seconds_cuts : float
        Solve times.
    cuts : SynthesisResult
        The cutting-plane result (``info["hinf_method"]`` says which method certified it).
    """

    cost_lmi: float
    cost_cuts: float
    seconds_lmi: float
    seconds_cuts: float
    cuts: SynthesisResult


def lmi_vs_cuts(prob, L, uncertainty, gamma=0.5, tau=0.5):
    """Solve (3.6) at fixed ``(gamma, tau)`` with the exact Gram LMI and with cutting planes.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the design model.
    L : int
        FIR length.
    uncertainty : Uncertainty
        The budget.
    gamma, tau : float
        The fixed values.

    Returns
    -------
    LMIvsCuts
    """
    _check_prob(prob)
    _check_unc(uncertainty)
    t0 = time.perf_counter()
    cost_lmi = lmi.synthesize_lmi(prob, L, uncertainty, gamma, tau)[0]
    t1 = time.perf_counter()
    cut = synthesize(prob, L=L, uncertainty=uncertainty, gamma=gamma, tau=tau)
    t2 = time.perf_counter()
    return LMIvsCuts(float(cost_lmi), float(cut.cost), t1 - t0, t2 - t1, cut)
