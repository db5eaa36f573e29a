"""The additive-disturbance alternative of Appendix B: the synthesis (B.1) of
Theorem B.1, Proposition B.2's switch condition, and a map of which reduction
works over the size of the state constraint set and of ``x0``.

How (B.1) is solved
-------------------
(B.1) is Proposition 2.1 on the estimate with ``sigma_w`` replaced by
``sigma_w~ = sigma_w + eps_A_inf r_x + eps_B_inf r_u`` (``r`` = l_inf radius of
the constraint set), plus the H-infinity constraint
``sqrt2 ||[eps_A_2 Phi_x; eps_B_2 Phi_u]||_Hinf <= gamma``; there is no L1
constraint and no ``tau``. It is expressed exactly through the library: call
:func:`cslqr_lib.synthesize` on the problem with the enlarged ``sigma_w``, with
``Uncertainty(eps_A_2, eps_B_2, 0, 0)`` and ``tau = 0``. With ``eps_inf = 0``
the L1 family of (3.6) reads ``||V||_inf <= tau = 0``, so the tail is forced
to ``V = 0`` and the tightening ``tau/(1-tau) max(sigma_w, ||x0||)`` vanishes;
what remains is the H-infinity constraint and the polytopes of Proposition 2.1
with ``sigma_w~`` -- the FIR version of (B.1). ``V = 0`` matters: Theorem B.1's
argument needs the controller to realise ``Phi`` exactly on ``(A_hat, B_hat)``
driven by ``w~``, which an FIR response with a nonzero tail does not.
"""
import math
from dataclasses import dataclass

import numpy as np

from ..validation import as_nonneg, check_type
from ..errors import InfeasibleError, SearchInconclusiveError
from ..model.problem import ConstrainedLQR
from .synthesis import smallest_tau, synthesize
from ..model.systems import Uncertainty


def additive_sigma_w(prob, uncertainty):
    """``sigma_w~ = sigma_w + eps_A_inf r_x + eps_B_inf r_u`` (proof of Theorem B.1).

    ``r_x = max_{x in X} ||x||_inf`` and ``r_u`` likewise (Appendix B).

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem (its ``sigma_w``, ``X`` and ``U``).
    uncertainty : Uncertainty
        The infinity-norm budgets are used.

    Returns
    -------
    float
        ``inf`` for an unbounded set (then (B.1) is infeasible).
    """
    _check(prob, uncertainty)
    r_x, r_u = prob.X.linf_radius(), prob.U.linf_radius()
    return prob.sigma_w + uncertainty.eps_A_inf * r_x + uncertainty.eps_B_inf * r_u


def synthesize_additive(prob, L, uncertainty, gamma=None, solver=None):
    """Theorem B.1: the additive-disturbance robust synthesis (B.1) as an FIR problem.

    Solved as ``synthesize(prob.replace(sigma_w=sigma_w~), L,
    uncertainty=Uncertainty(eps_A_2, eps_B_2, 0, 0), gamma=gamma, tau=0)``
    (module docstring: this is exactly (B.1) with the tail ``V = 0``).

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the estimate ``(A_hat, B_hat)``.
    L : int
        FIR length.
    uncertainty : Uncertainty
        All four budgets are used.
    gamma : float or None
        Fixed level in ``[0, 1)``, or ``None`` to minimise ``J / (1 - gamma)`` over gamma too.
    solver : str or None
        A cvxpy solver name, or ``None`` for the library's fallback chain.

    Returns
    -------
    SynthesisResult
        With ``info["additive"] = {"sigma_w_tilde", "r_x", "r_u"}``; ``sigma_w_eff`` is
        ``sigma_w~``.

    Raises
    ------
    InfeasibleError
        Family ``"additive polytope G^eps"``, when (B.1) has no FIR solution.
    """
    _check(prob, uncertainty)
    r_x, r_u = prob.X.linf_radius(), prob.U.linf_radius()
    sigma_t = additive_sigma_w(prob, uncertainty)
    if not math.isfinite(sigma_t):
        raise InfeasibleError("additive reduction (B.1): the constraint set is unbounded, so "
                              "eps_inf r is infinite; bound X and U", family="additive polytope G^eps",
                              proof="arithmetic: the enlarged sigma_w is infinite")
    unc2 = Uncertainty(uncertainty.eps_A_2, uncertainty.eps_B_2, 0.0, 0.0)
    try:
        res = synthesize(prob.replace(sigma_w=sigma_t), L, uncertainty=unc2, gamma=gamma,
                         tau=0.0, solver=solver)
    except InfeasibleError as exc:
        raise InfeasibleError(
            f"additive reduction (B.1): no FIR response of length L = {L} meets the polytopes with "
            f"sigma_w enlarged to sigma_w + eps_A_inf r_x + eps_B_inf r_u = {prob.sigma_w:g} + "
            f"{uncertainty.eps_A_inf:g}*{r_x:g} + {uncertainty.eps_B_inf:g}*{r_u:g} = {sigma_t:.4g}"
            + (f" and gamma = {gamma:g}" if gamma is not None else "")
            + "; shrink the constraint sets or the model error", family="additive polytope G^eps",
            proof=exc.proof) from exc
    res.info["additive"] = dict(sigma_w_tilde=sigma_t, r_x=r_x, r_u=r_u)
    return res


@dataclass(frozen=True)
class SwitchCondition:
    """Proposition B.2: the SLS term against the additive term.

    The additive reduction is the less conservative one iff ``sls_term > additive_term``.

    Attributes
    ----------
    sls_term : float
        ``max(sigma_w, ||x0||_inf) tau/(1-tau)``.
    additive_term : float
        ``eps_A_inf r_x + eps_B_inf r_u``.
    tau : float
        The ``tau`` evaluated.
    """

    sls_term: float
    additive_term: float
    tau: float

    @property
    def additive_preferred(self):
        """Whether ``sls_term > additive_term`` (the additive reduction is less conservative)."""
        return self.sls_term > self.additive_term


def switch_condition(tau_hat, prob, uncertainty):
    """Evaluate Proposition B.2's condition at ``tau_hat`` (an optimiser of (4.1)).

    Parameters
    ----------
    tau_hat : float
        In ``[0, 1)``, e.g. ``synthesize(...).tau``; any tau may be passed, e.g.
        ``smallest_tau`` when (3.6) is infeasible, which gives the smallest SLS term possible.
    prob : ConstrainedLQR
        The problem.
    uncertainty : Uncertainty
        The error budget.

    Returns
    -------
    SwitchCondition
    """
    _check(prob, uncertainty)
    tau_hat = as_nonneg(tau_hat, "tau_hat")
    m0 = max(prob.sigma_w, float(np.max(np.abs(prob.x0))))
    sls = math.inf if tau_hat >= 1 else m0 * tau_hat / (1 - tau_hat)
    add = uncertainty.eps_A_inf * prob.X.linf_radius() + uncertainty.eps_B_inf * prob.U.linf_radius()
    return SwitchCondition(float(sls), float(add), float(tau_hat))


@dataclass
class Comparison:
    """Both reductions on one problem.

    Attributes
    ----------
    sls_bound : float
        ``J/(1-gamma)`` of (3.6), ``inf`` if infeasible.
    additive_bound : float
        ``J/(1-gamma)`` of (B.1), ``inf`` if infeasible.
    switch : SwitchCondition
        Proposition B.2's condition.
    tau_source : str
        Where its tau came from: ``"tau_hat"`` (the solved (3.6)) or ``"tau_min"`` ((3.6)
        infeasible).
    """

    sls_bound: float
    additive_bound: float
    switch: SwitchCondition
    tau_source: str          # "tau_hat" (from the solved (3.6)) or "tau_min" ((3.6) infeasible)

    @property
    def winner(self):
        """"sls", "additive", "tie" (within 1e-4 relative) or "neither"."""
        a, s = self.additive_bound, self.sls_bound
        if not (math.isfinite(a) or math.isfinite(s)):
            return "neither"
        if math.isfinite(a) and math.isfinite(s) and abs(a - s) <= 1e-4 * min(a, s):
            return "tie"
        return "additive" if a < s else "sls"


def compare_reductions(prob, L, uncertainty):
    """Solve (3.6) and (B.1) on ``prob`` and evaluate Proposition B.2.

    (3.6) with tau and gamma optimised, (B.1) with gamma optimised; Proposition B.2 at the
    optimal ``tau_hat`` (``smallest_tau`` if (3.6) is infeasible).

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the estimate.
    L : int
        FIR length.
    uncertainty : Uncertainty
        The error budget.

    Returns
    -------
    Comparison
    """
    _check(prob, uncertainty)
    try:
        sls = synthesize(prob, L, uncertainty=uncertainty)
        sls_bound, tau, src = sls.bound, sls.tau, "tau_hat"
    except (InfeasibleError, SearchInconclusiveError):        # no certified SLS controller
        sls_bound, tau, src = math.inf, min(smallest_tau(prob, uncertainty, L), 1.0), "tau_min"
    try:
        add_bound = synthesize_additive(prob, L, uncertainty).bound
    except InfeasibleError:
        add_bound = math.inf
    return Comparison(sls_bound, add_bound, switch_condition(tau, prob, uncertainty), src)


def reduction_map(prob, L, uncertainty, r_x_values, x0_norms, x0_direction=None):
    """Which reduction is feasible / cheaper over a grid of state-box radii and ``||x0||_inf``.

    Appendix B's discussion after Proposition B.2. The state set is the box
    ``{||x||_inf <= r_x}`` and ``x0 = x0_norm * x0_direction``; everything else is ``prob``'s.
    Cells with ``x0_norm > r_x`` are skipped (``None``).

    Parameters
    ----------
    prob : ConstrainedLQR
        Its system, cost, ``U`` and ``sigma_w`` are used.
    L : int
        FIR length.
    uncertainty : Uncertainty
        The error budget.
    r_x_values : sequence of float
        State-box radii (one grid axis).
    x0_norms : sequence of float
        Values of ``||x0||_inf`` (the other axis).
    x0_direction : array_like, shape (n,), or None
        With ``||.||_inf = 1``; default ``e_1``.

    Returns
    -------
    list of list
        ``Comparison`` or ``None``, indexed ``[i_x0][i_r]``.
    """
    _check(prob, uncertainty)
    from ..model.polytope import Polytope
    n = prob.n
    direction = np.eye(n)[0] if x0_direction is None else np.asarray(x0_direction, dtype=float)
    if direction.shape != (n,) or not math.isclose(np.max(np.abs(direction)), 1.0):
        raise ValueError(f"x0_direction must be a vector of {n} entries with ||.||_inf = 1, "
                         f"got {x0_direction!r}")
    grid = []
    for x0n in x0_norms:
        row = []
        for r in r_x_values:
            if x0n > r:
                row.append(None)
                continue
            p = prob.replace(X=Polytope.box(n, float(r)), x0=float(x0n) * direction)
            row.append(compare_reductions(p, L, uncertainty))
        grid.append(row)
    return grid


def _check(prob, uncertainty):
    check_type(prob, "prob", ConstrainedLQR)
    check_type(uncertainty, "uncertainty", Uncertainty)
