"""The suboptimality experiment of Section 4: controllers synthesised by (4.1)
(FIR form (A.2), gamma and tau optimised) on random estimates inside an error
budget, their true cost ``J(A*, B*, K_hat)`` against ``J_star``, and the
right-hand sides of Theorem 4.1 and Theorem A.5 at the same budget.

``J_star`` is approximated from above by the FIR optimum of Proposition 2.1 at
length ``L_gap`` (the ``J_star`` of :func:`cslqr_lib.sls.doubly_robust.robustness_gap_details`)
and bounded below by the unconstrained LQR cost; the suboptimality is reported
against both (``subopt`` and ``subopt_lqr``, the latter never smaller).
"""
import math
from dataclasses import dataclass, field

import numpy as np

from . import suboptimality_bounds as bd
from ..analysis.closed_loop import lqr_cost, true_cost
from ..errors import InfeasibleError, SearchInconclusiveError
from ..sls.doubly_robust import robustness_gap_details
from ..model.problem import ConstrainedLQR
from ..sls.synthesis import synthesize
from ..model.systems import Uncertainty, perturb
from ..validation import as_rng, check_type


@dataclass
class EstimateOutcome:
    """One random estimate at one eps and L.

    Attributes
    ----------
    feasible : bool
        Whether the synthesis succeeded.
    reason : str
        Why not, if not.
    J : float
        True cost ``J(A*, B*, K_hat)``.
    subopt : float
        ``(J - J_star) / J_star``, ``J_star`` of the FIR optimum (``L_gap``).
    subopt_lqr : float
        ``(J - J_lqr) / J_lqr``; ``J_lqr <= J_star``, so conservative.
    bound : float
        ``J_hat/(1 - gamma)`` of the synthesis (the bound of (3.1) on ``J``).
    thm_a5 : dict
        Theorem A.5 ``Bound`` by variant (name -> Bound: sound/printed, length tests).
    constants : DecayConstants or None
        Lemma A.4's constants.
    error : Exception or None
        The synthesis's ``InfeasibleError`` (with its proof) or ``SearchInconclusiveError``.
    """

    feasible: bool
    reason: str = ""
    J: float = math.inf               # true cost J(A*, B*, K_hat)
    subopt: float = math.inf          # (J - J_star) / J_star, J_star of the FIR optimum (L_gap)
    subopt_lqr: float = math.inf      # (J - J_lqr) / J_lqr, J_lqr <= J_star: conservative
    bound: float = math.inf           # J_hat/(1 - gamma) of the synthesis (3.1 bound on J)
    thm_a5: dict = field(default_factory=dict)   # name -> Bound (sound/printed, length tests)
    constants: object = None
    error: Exception = None


@dataclass
class EpsEvaluation:
    """Everything at one ``eps`` and FIR length ``L``.

    Attributes
    ----------
    eps : float
        The budget ``Uncertainty.uniform(eps)``.
    L : int
        FIR length of the syntheses.
    details : GapDetails
        Gap details of (4.2) (factor 2).
    details_fir : GapDetails
        Gap details of the modified sets of Appendix A (factor 3).
    thm41 : Bound
        Theorem 4.1, printed form.
    thm41_zeta : Bound
        Theorem 4.1, ``zeta`` form.
    outcomes : list of EstimateOutcome
        One per estimate.
    """

    eps: float
    L: int
    details: object
    details_fir: object
    thm41: bd.Bound
    thm41_zeta: bd.Bound
    outcomes: list

    def subopt(self, lqr=True):
        """Suboptimality per estimate (``inf`` where the synthesis was infeasible).

        Parameters
        ----------
        lqr : bool
            Against the LQR cost (``subopt_lqr``) or against ``J_star`` (``subopt``).

        Returns
        -------
        numpy.ndarray, shape (n_estimates,)
        """
        return np.array([o.subopt_lqr if lqr else o.subopt for o in self.outcomes])


class Experiment:
    """Caches what does not depend on eps: ``Phi*``, its norms, ``J_lqr``.

    Parameters
    ----------
    true_prob : ConstrainedLQR
        The problem on the true system.
    L_gap : int
        FIR length of ``Phi*`` and of (4.2).
    paper_l1 : bool
        Printed L1 bound everywhere (errata.md, erratum 1).
    """

    def __init__(self, true_prob, L_gap=30, paper_l1=False):
        check_type(true_prob, "true_prob", ConstrainedLQR)
        self.true_prob, self.L_gap, self.paper_l1 = true_prob, L_gap, paper_l1
        self.star = synthesize(true_prob, L_gap)
        self.J_lqr = lqr_cost(true_prob.system, true_prob.Q, true_prob.R)
        self._gap = {}
        self._norms = None

    @property
    def norms(self):
        """:func:`cslqr_lib.theory.suboptimality_bounds.star_norms` of ``Phi*`` (computed once)."""
        if self._norms is None:
            self._norms = bd.star_norms(self.star)
        return self._norms

    def gap(self, unc):
        """``(details, details_fir)`` at ``unc`` (cached).

        Parameters
        ----------
        unc : Uncertainty
            The error budget.

        Returns
        -------
        details : GapDetails
            :func:`cslqr_lib.sls.doubly_robust.robustness_gap_details` (factor 2).
        details_fir : GapDetails
            :func:`cslqr_lib.theory.suboptimality_bounds.fir_gap_details` (factor 3).
        """
        key = (unc.eps_A_2, unc.eps_B_2, unc.eps_A_inf, unc.eps_B_inf)
        if key not in self._gap:
            d = robustness_gap_details(self.true_prob, unc, self.L_gap, self.paper_l1, phi_star=self.star)
            f = bd.fir_gap_details(self.true_prob, unc, self.L_gap, self.paper_l1, phi_star=self.star)
            self._gap[key] = (d, f)
        return self._gap[key]

    def outcome(self, estimate, unc, L):
        """Synthesise (4.1)/(A.2) on ``estimate`` and evaluate it on the truth.

        Parameters
        ----------
        estimate : LinearSystem
            The design model.
        unc : Uncertainty
            The error budget.
        L : int
            FIR length of the synthesis.

        Returns
        -------
        EstimateOutcome
        """
        true, tp = self.true_prob.system, self.true_prob
        d, f = self.gap(unc)
        try:
            res = synthesize(tp.replace(system=estimate), L, uncertainty=unc, paper_l1=self.paper_l1)
        except (InfeasibleError, SearchInconclusiveError) as exc:     # no certified controller
            return EstimateOutcome(False, str(exc), error=exc)
        J = true_cost(res, true, tp.Q, tp.R)
        out = EstimateOutcome(True, "", J, (J - d.J_star) / d.J_star,
                              (J - self.J_lqr) / self.J_lqr, res.bound)
        if f.phi_c is not None:
            c = bd.lemma_a4_constants(f.phi_c, true, estimate, L, f.zeta_2, f.zeta_inf)
            nx, nu = self.norms["phi_x_hinf"], self.norms["phi_u_hinf"]
            out.constants = c
            for name, kw in (("sound", {}), ("sound_direct", dict(length_test="direct")),
                             ("printed", dict(printed=True))):
                out.thm_a5[name] = bd.theorem_a_5(f, unc, L, c, nx, nu, **kw)
        return out

    def evaluate(self, eps, L, n_estimates, rng=None):
        """:class:`EpsEvaluation` at ``Uncertainty.uniform(eps)`` with random estimates.

        The estimates are ``perturb(A*, B*)`` (errors on the boundary of the budget).

        Parameters
        ----------
        eps : float
            The budget.
        L : int
            FIR length of the syntheses.
        n_estimates : int
            Number of random estimates.
        rng : int, numpy.random.Generator or None
            Seed or generator.

        Returns
        -------
        EpsEvaluation
        """
        unc = Uncertainty.uniform(eps)
        rng = as_rng(rng)
        d, f = self.gap(unc)
        nrm = self.norms
        t41 = bd.theorem_4_1(d, unc, nrm["K_hinf"], nrm["phi_x_hinf"])
        t41z = bd.theorem_4_1(d, unc, form="zeta")
        outs = [self.outcome(perturb(self.true_prob.system, unc, rng), unc, L)
                for _ in range(n_estimates)]
        return EpsEvaluation(float(eps), int(L), d, f, t41, t41z, outs)

    def sweep(self, eps_values, L, n_estimates, seed=0):
        """``evaluate`` at each eps (estimates drawn from ``seed + i``).

        Parameters
        ----------
        eps_values : sequence of float
            The budgets.
        L : int
            FIR length of the syntheses.
        n_estimates : int
            Random estimates per eps.
        seed : int
            Seed of the first eps.

        Returns
        -------
        list of EpsEvaluation
        """
        return [self.evaluate(e, L, n_estimates, rng=seed + i) for i, e in enumerate(eps_values)]
