"""errata.md, erratum 1, part 1 of 2, *the bounds*: the L1 robustness bound printed in (3.2)/(3.3),
``||Delta_hat||_L1 <= ||[eps_A Phi_x; eps_B Phi_u]||_L1`` (a *max* over the two
blocks), against the sound bound ``eps_A ||Phi_x||_L1 + eps_B ||Phi_u||_L1``.

* :func:`compare_l1`: printed, sound and the largest ``||delta_L||_L1`` actually
  reached by a model error in the budget (exact, over the vertex errors).
* :func:`feasibility_limit`: the largest eps at which (3.6) can be feasible under
  each bound (the smallest achievable L1 term must stay below 1).

Part 2, *the consequence* (does a controller that meets only the printed bound ever fail on a
true system in the budget? the exact worst case and a search of the eps-ball), is
:mod:`cslqr_lib.theory.counterexample`. The two are split by kind: numbers of the bounds here,
closed-loop worst cases there (together they exceed one module's size).
"""
from dataclasses import dataclass

import numpy as np

from ..sls.constraints import l1_robustness
from ..analysis.model_errors import realised_norms, vertex_errors
from ..analysis.lmi import smallest_gamma  # the SDP lives with the independent reference
from ..sls.synthesis import smallest_tau
from ..model.systems import Uncertainty, perturb
from ..validation import check_type


@dataclass
class L1Comparison:
    """The two bounds on ``||delta_L||_L1`` and the exact worst case over the budget.

    Attributes
    ----------
    printed : float
        ``||[eA Phi_x; eB Phi_u]||_L1 + ||V||_inf`` (eq. 3.3 as printed).
    sound : float
        ``eA ||Phi_x||_L1 + eB ||Phi_u||_L1 + ||V||_inf``.
    realised : float
        ``max ||delta_L||_L1`` over model errors in the budget.
    worst_error : tuple
        The maximising ``(Delta_A, Delta_B)``.
    """

    printed: float
    sound: float
    realised: float
    worst_error: tuple

    @property
    def printed_is_violated(self):
        """True when some model error in the budget exceeds the printed bound."""
        return self.realised > self.printed * (1 + 1e-9)


def compare_l1(phi_x, phi_u, V, uncertainty):
    """Printed vs sound L1 bound and the realised worst case (errata.md, erratum 1).

    ``realised`` maximises the exact ``||delta_L||_L1`` over
    :func:`cslqr_lib.analysis.model_errors.vertex_errors`, which contain a maximiser over the whole
    budget when ``eps_2 >= eps_inf``.

    Parameters
    ----------
    phi_x : array_like, shape (L, n, n)
    phi_u : array_like, shape (L, d, n)
    V : array_like, shape (n, n), or None
    uncertainty : Uncertainty

    Returns
    -------
    L1Comparison
    """
    check_type(uncertainty, "uncertainty", Uncertainty)
    u = uncertainty
    printed = l1_robustness(phi_x, phi_u, V, u.eps_A_inf, u.eps_B_inf, paper_l1=True)
    sound = l1_robustness(phi_x, phi_u, V, u.eps_A_inf, u.eps_B_inf, paper_l1=False)
    n, d = np.shape(phi_x)[1], np.shape(phi_u)[1]
    best, arg = -np.inf, None
    for dA, dB in vertex_errors(n, d, u):
        val = realised_norms(phi_x, phi_u, V, dA, dB)[0]
        if val > best:
            best, arg = val, (dA, dB)
    return L1Comparison(printed, sound, float(best), arg)


def design_at(prob, eps, seed=None):
    """The design model at budget ``eps``: ``prob.system`` itself, or a random estimate.

    Parameters
    ----------
    prob : ConstrainedLQR
    eps : float
    seed : int or None
        ``None``: ``prob.system``; else the estimate
        ``perturb(prob.system, Uncertainty.uniform(eps), rng=seed)`` (one error direction,
        scaled with eps).

    Returns
    -------
    LinearSystem
    """
    if seed is None:
        return prob.system
    return perturb(prob.system, Uncertainty.uniform(float(eps)), rng=np.random.default_rng(seed))


def smallest_tau_curve(prob, L, eps_grid, paper_l1=False, seed=None):
    """``smallest_tau`` of (3.6) at each eps of ``eps_grid`` for the model :func:`design_at`.

    Parameters
    ----------
    prob : ConstrainedLQR
    L : int
        FIR length.
    eps_grid : sequence of float
    paper_l1 : bool
        The printed L1 bound (errata.md, erratum 1).
    seed : int or None
        As in :func:`design_at` ``(prob, eps, seed)``.

    Returns
    -------
    numpy.ndarray, shape (len(eps_grid),)
    """
    out = []
    for eps in eps_grid:
        unc = Uncertainty.uniform(float(eps))
        out.append(smallest_tau(prob.replace(system=design_at(prob, eps, seed)), unc, L, paper_l1))
    return np.array(out)


def feasibility_limit(prob, L, paper_l1=False, seed=None, eps_hi=0.25, tol=1e-4, family="L1"):
    """Largest eps (bisection) at which one family of (3.6) can still be met.

    Whatever the constraint sets: ``family="L1"``: ``smallest_tau < 1`` under the printed
    (``paper_l1=True``) or the sound bound; ``family="Hinf"``: ``smallest_gamma < 1``
    (independent of ``paper_l1``). Beyond the smaller of the two, (3.6) is infeasible.
    The design model at each eps is :func:`design_at` ``(prob, eps, seed)``.

    Parameters
    ----------
    prob : ConstrainedLQR
    L : int
        FIR length.
    paper_l1 : bool
    seed : int or None
    eps_hi : float
        Upper end of the bisection (``ValueError`` if it is still feasible).
    tol : float
        Bisection tolerance.
    family : {"L1", "Hinf"}

    Returns
    -------
    float
    """
    if family not in ("L1", "Hinf"):
        raise ValueError(f"family must be 'L1' or 'Hinf', got {family!r}")

    def feasible(eps):
        if family == "L1":
            return smallest_tau_curve(prob, L, [eps], paper_l1, seed)[0] < 1
        unc = Uncertainty.uniform(float(eps))
        return smallest_gamma(prob.replace(system=design_at(prob, eps, seed)), unc, L) < 1

    if feasible(eps_hi):
        raise ValueError(f"eps_hi = {eps_hi} is still feasible; pass a larger eps_hi")
    lo, hi = 0.0, float(eps_hi)
    while hi - lo > tol:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo
