"""Theorem A.5 where its length condition holds: the FIR synthesis at ``L >= L_min`` of Lemma A.4
(about 70 to 140 for the double integrator), which the fast engine makes affordable.

:func:`theorem_a5_at_length` draws one estimate at ``eps``, reads ``L_min`` from Lemma A.4's
constants for ``K_c`` on that estimate, synthesises the FIR controller at
``L = ceil(L_min) + margin`` and evaluates the theorem there, with ``Phi*`` and ``Phi^c`` resolved
with ``L_gap`` taps of the :class:`cslqr_lib.theory.suboptimality.Experiment` passed in (use an
``L_gap`` of at least 60: with 30 taps ``Phi^c``'s own truncation hides part of its tail).
"""
import math
from dataclasses import dataclass

import numpy as np

from ..model.systems import Uncertainty, perturb
from ..validation import check_type
from .suboptimality import EstimateOutcome, Experiment


@dataclass
class LongFIRCheck:
    """Theorem A.5 at a length that meets its condition.

    Attributes
    ----------
    eps : float
        The budget (all four norms).
    L_min : float
        Lemma A.4's smallest admissible ``L`` for this estimate.
    L : int
        The synthesis length used, ``>= L_min``.
    outcome : EstimateOutcome
        The synthesis at ``L`` evaluated on the true system, with its Theorem A.5 bounds
        (``outcome.thm_a5["sound"]``, ``["printed"]``, ``["sound_direct"]``).
    """

    eps: float
    L_min: float
    L: int
    outcome: EstimateOutcome

    @property
    def applies(self):
        """Whether every hypothesis of the (sound) theorem holds at ``L``."""
        return self.outcome.feasible and self.outcome.thm_a5["sound"].applies

    def summary(self):
        """One line: ``L_min``, the length used, whether the theorem applies and the comparison.

        Returns
        -------
        str
        """
        a5 = self.outcome.thm_a5["sound"]
        return (f"L_min = {self.L_min:.1f}, synthesis at L = {self.L}: every hypothesis holds: "
                f"{self.applies}; actual suboptimality {self.outcome.subopt_lqr:.2e} <= Theorem A.5 "
                f"{a5.value:.3f}: {self.holds}")

    @property
    def holds(self):
        """Whether the actual suboptimality (against the LQR lower bound on ``J_star``, so
        overstated) is below the theorem's right-hand side."""
        return self.applies and self.outcome.subopt_lqr <= self.outcome.thm_a5["sound"].value


def theorem_a5_at_length(exp, eps, seed=0, margin=0):
    """Evaluate Theorem A.5 at ``L = ceil(L_min) + margin`` (module docstring).

    Parameters
    ----------
    exp : Experiment
        The true problem and ``Phi*`` (``exp.L_gap`` taps; 60 or more recommended).
    eps : float
        Model-error budget, all four norms (small enough for ``zeta_2 <= 1/(6 sqrt2)``).
    seed : int
        Seed of the random estimate (errors on the boundary of the budget).
    margin : int
        Taps added to ``ceil(L_min)``.

    Returns
    -------
    LongFIRCheck

    Raises
    ------
    ValueError
        When (4.2) with the factor-3 sets is infeasible at ``eps`` (no ``K_c``, no ``L_min``).
    """
    check_type(exp, "exp", Experiment)
    unc = Uncertainty.uniform(float(eps))
    estimate = perturb(exp.true_prob.system, unc, rng=np.random.default_rng(seed))
    probe = exp.outcome(estimate, unc, exp.L_gap)
    if not probe.thm_a5:
        raise ValueError(f"(4.2) with the factor-3 sets is infeasible at eps = {eps:g}: there is no "
                         "K_c and no L_min; use a smaller eps")
    L_min = probe.thm_a5["sound"].terms["L_min"]
    if not math.isfinite(L_min):
        raise ValueError(f"Lemma A.4's constants are infinite at eps = {eps:g}; use a smaller eps")
    L = int(math.ceil(L_min)) + int(margin)
    return LongFIRCheck(float(eps), float(L_min), L, exp.outcome(estimate, unc, L))
