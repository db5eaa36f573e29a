"""How the safe learning loop moves from one uncertainty set to the next: the current estimate
and budget on one side, the least-squares fit on all data and its bootstrap bound on the other.

The uncertainty set of Section 1 is a product: ``A*`` in the ball of radii ``eps_A_2``,
``eps_A_inf`` (spectral and max-row-sum norms) around ``A_hat``, and ``B*`` in the ball of radii
``eps_B_2``, ``eps_B_inf`` around ``B_hat``. The two factors are chosen separately. For a matrix
``M`` (``A`` or ``B``) with current centre ``M_c``, budgets ``e_c``, new fit ``M_n`` and bootstrap
budgets ``e_n``, and ``D_p = ||M_n - M_c||_p``, the triangle inequality gives two sound budgets,
norm by norm (``p = 2, inf``):

* around the current centre: ``min(e_c,p, e_n,p + D_p)`` (the bootstrap ball moved there);
* around the new fit: ``min(e_n,p, e_c,p + D_p)`` (the current ball moved there).

The new fit is taken when its budgets are no larger than the current centre's in both norms;
otherwise the current centre is kept, with its budgets tightened by the moved bootstrap ball
where that is smaller (rarely: it needs a tight bootstrap near the current centre). Every
budget therefore is non-increasing from one episode to the next (the *smaller* of the two bounds
is kept, matrix by matrix), and :class:`UpdateDecision` says which source each factor came from.

Soundness: the budgets in force hold on the event that the prior and every bootstrap bound used
so far hold (each update is sound when both of its inputs are). Which bounds are used depends on
the data (a bound is used when it is small, when it is most likely to miss), so a probability
must be stated for the event that *every bound offered* holds, which contains it: the prior
(assumed valid, or holding with a stated ``prior_confidence``) and, after ``m`` episodes, the
``m`` bootstrap bounds, each holding with probability about its ``confidence``
(:func:`~cslqr_lib.learning.bootstrap.bootstrap_estimate`: approximate). The union bound gives
about ``1 - (1 - prior_confidence) - m (1 - confidence)`` for all of them at once
(:attr:`cslqr_lib.learning.history.LearningHistory.safe_event_confidence`).
"""
from dataclasses import dataclass

import numpy as np

from ..model.systems import LinearSystem, Uncertainty

#: Where a factor (A or B) of the next uncertainty set comes from.
SOURCES = ("bootstrap", "kept", "kept, tightened by the bootstrap")


@dataclass(frozen=True)
class UpdateDecision:
    """The next estimate and uncertainty, and where they came from.

    Attributes
    ----------
    estimate : LinearSystem
        The next design model ``(A_hat, B_hat)`` (each factor from its source).
    uncertainty : Uncertainty
        Its budgets.
    source_A : str
        One of :data:`SOURCES`: ``"bootstrap"`` (the new fit and its bootstrap budget),
        ``"kept"`` (the current centre and budgets) or ``"kept, tightened by the bootstrap"``.
    source_B : str
        The same for ``B``.
    proposed : Uncertainty
        The bootstrap bound (around the new fit) that was offered.
    """

    estimate: LinearSystem
    uncertainty: Uncertainty
    source_A: str
    source_B: str
    proposed: Uncertainty

    @property
    def used_bootstrap(self):
        """Whether a budget in force now depends on this bootstrap bound."""
        return self.source_A != "kept" or self.source_B != "kept"

    @property
    def kept(self):
        """Whether some factor kept the current centre (the bootstrap bound was larger)."""
        return self.source_A != "bootstrap" or self.source_B != "bootstrap"


def choose_factor(M_c, e_c, M_n, e_n):
    """One factor of the next set (module docstring).

    Parameters
    ----------
    M_c : ndarray, shape (n, m)
        Current centre.
    e_c : tuple of 2 floats
        Its budgets ``(2-norm, inf-norm)``.
    M_n : ndarray, shape (n, m)
        New least-squares fit.
    e_n : tuple of 2 floats
        Its bootstrap budgets ``(2-norm, inf-norm)``.

    Returns
    -------
    (ndarray, (float, float), str)
        Centre, budgets and source (one of :data:`SOURCES`).
    """
    D = (float(np.linalg.norm(M_n - M_c, 2)), float(np.linalg.norm(M_n - M_c, np.inf)))
    at_current = tuple(min(c, n + delta) for c, n, delta in zip(e_c, e_n, D))
    at_new = tuple(min(n, c + delta) for c, n, delta in zip(e_c, e_n, D))
    if all(a <= b for a, b in zip(at_new, at_current)):
        return M_n, at_new, "bootstrap"
    if all(a == c for a, c in zip(at_current, e_c)):
        return M_c, tuple(e_c), "kept"
    return M_c, at_current, "kept, tightened by the bootstrap"


def update_uncertainty(estimate, uncertainty, fitted, proposed):
    """The next ``(estimate, uncertainty)`` from the current ones and a bootstrap bound on a new
    fit: the smaller of the two bounds, matrix by matrix (module docstring).

    Parameters
    ----------
    estimate : LinearSystem
        The current design model.
    uncertainty : Uncertainty
        Its budgets (assumed valid).
    fitted : LinearSystem
        The least-squares fit on all data so far.
    proposed : Uncertainty
        The bootstrap bound around ``fitted``.

    Returns
    -------
    UpdateDecision

    Raises
    ------
    TypeError
        For arguments of the wrong types.
    ValueError
        When the two models have different dimensions.
    """
    for name, value, cls in (("estimate", estimate, LinearSystem), ("fitted", fitted, LinearSystem),
                             ("uncertainty", uncertainty, Uncertainty),
                             ("proposed", proposed, Uncertainty)):
        if not isinstance(value, cls):
            raise TypeError(f"{name} must be a {cls.__name__}, got {type(value).__name__}")
    if estimate.A.shape != fitted.A.shape or estimate.B.shape != fitted.B.shape:
        raise ValueError(f"estimate (n = {estimate.n}, d = {estimate.d}) and fitted (n = "
                         f"{fitted.n}, d = {fitted.d}) must have the same dimensions")
    u, p = uncertainty, proposed
    A, (a2, ainf), src_A = choose_factor(estimate.A, (u.eps_A_2, u.eps_A_inf), fitted.A,
                                         (p.eps_A_2, p.eps_A_inf))
    B, (b2, binf), src_B = choose_factor(estimate.B, (u.eps_B_2, u.eps_B_inf), fitted.B,
                                         (p.eps_B_2, p.eps_B_inf))
    return UpdateDecision(estimate=LinearSystem(A, B, estimate.dt),      # the sample time kept
                          uncertainty=Uncertainty(a2, b2, ainf, binf), source_A=src_A, source_B=src_B, proposed=proposed)
