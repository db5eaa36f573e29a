"""The tables and checks of notebook 04 (Section 4, Theorem 4.1; Appendix A, Lemma A.4 and
Theorem A.5) computed from a :class:`cslqr_lib.theory.suboptimality.Experiment`: the true cost
of ``Phi*`` three ways, ``zeta_2``, ``zeta_inf`` and ``M_zeta`` against ``eps``, how far the
actual suboptimality sits below Theorem 4.1, the ingredients of Theorem A.5 per estimate, and
what resolving ``Phi^c`` with more taps does to the tail condition of Lemma A.6.

Each function returns numbers (and a ``table()`` text where the notebook prints one); the
notebook's folded check cells assert what its prose claims.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis.closed_loop import true_cost
from ..model.systems import Uncertainty, perturb
from ..sls.optimum import constrained_optimum
from ..sls.synthesis import synthesize
from ..theory import bounds as bd
from ..theory.suboptimality import Experiment

SQRT2 = math.sqrt(2.0)


def _check(exp):
    if not isinstance(exp, Experiment):
        raise TypeError(f"exp must be a cslqr_lib.theory.suboptimality.Experiment, got {type(exp).__name__}")


@dataclass
class StarCosts:
    """``J`` of the FIR optimum ``Phi*`` (length ``L_gap``) three ways, the LQR lower bound, and
    the nominal FIR optimum at a shorter length.

    Attributes
    ----------
    lyapunov, impulse, taps : float
        ``J(Phi*)`` by a Lyapunov equation, by summing the impulse response, from the taps.
    lqr : float
        The unconstrained LQR cost (a lower bound on ``J_star``).
    short_L : int
        The shorter FIR length.
    short : float
        The nominal FIR optimum at ``short_L``.
    bracket : ConstrainedOptimum
        The certified bracket ``lower <= J_star <= upper`` of
        :func:`cslqr_lib.sls.optimum.constrained_optimum` (first horizon ``short_L``).
    """

    lyapunov: float
    impulse: float
    taps: float
    lqr: float
    short_L: int
    short: float
    bracket: object = None


def star_costs(exp, short_L=15):
    """:class:`StarCosts` of the experiment's ``Phi*``.

    Parameters
    ----------
    exp : Experiment
        The experiment (its true problem and ``Phi*``).
    short_L : int
        FIR length of the comparison (the paper's 15).

    Returns
    -------
    StarCosts
    """
    _check(exp)
    tp = exp.true_prob
    return StarCosts(true_cost(exp.star, tp.system, tp.Q, tp.R, method="lyapunov"),
                     true_cost(exp.star, tp.system, tp.Q, tp.R, method="impulse"),
                     float(exp.star.cost), float(exp.J_lqr), int(short_L),
                     float(synthesize(tp, short_L).cost), constrained_optimum(tp, L=short_L))


@dataclass
class GapRow:
    """One ``eps`` of :class:`GapTable`.

    Attributes
    ----------
    eps : float
        The budget (all four norms).
    details : GapDetails
        ``M_zeta`` with the factor 2 of (4.2).
    details_fir : GapDetails
        ``M_zeta`` with the factor 3 of Appendix A.
    thm41 : Bound
        Theorem 4.1 in its zeta form.
    """

    eps: float
    details: object
    details_fir: object
    thm41: bd.Bound


@dataclass
class GapTable:
    """``zeta_2``, ``zeta_inf``, ``M_zeta`` against ``eps`` and Theorem 4.1's cut-off.

    Attributes
    ----------
    rows : list of GapRow
    stack_hinf : float
        ``||[Phi*_x; Phi*_u]||_Hinf`` (``zeta_2 = eps`` times it).
    """

    rows: list
    stack_hinf: float

    @property
    def eps_max_41(self):
        """Largest ``eps`` with ``zeta_2 <= 1/(4 sqrt2)`` (Theorem 4.1's hypothesis)."""
        return 1 / (4 * SQRT2 * self.stack_hinf)

    @property
    def erratum5_window(self):
        """``eps`` range with ``1/(6 sqrt2) < zeta_2 < 1/(3 sqrt2)`` (errata.md, erratum 5)."""
        return 1 / (6 * SQRT2 * self.stack_hinf), 1 / (3 * SQRT2 * self.stack_hinf)

    def table(self):
        """The table as text.

        Returns
        -------
        str
            One line per row, then the limits of Theorem 4.1.
        """
        lines = [" eps      zeta_2   zeta_inf  M (4.2)    M (factor 3)  Thm 4.1 hypotheses"]
        for r in self.rows:
            verdict = "hold" if r.thm41.applies else "fail: " + r.thm41.reason[:50]
            lines.append(f"{r.eps:7.4f}  {r.details.zeta_2:7.4f}  {r.details.zeta_inf:7.4f}  "
                         f"{r.details.M:9.2e}  {r.details_fir.M:9.2e}     {verdict}")
        lo, hi = self.erratum5_window
        lines.append(f"Theorem 4.1 needs eps <= {self.eps_max_41:.4f}; "
                     f"erratum-5 window {lo:.4f} < eps < {hi:.4f}")
        return "\n".join(lines)


def gap_table(exp, eps_values):
    """:class:`GapTable` at each budget ``Uncertainty.uniform(eps)``.

    Parameters
    ----------
    exp : Experiment
        The experiment (gaps are cached in it).
    eps_values : sequence of float
        The budgets.

    Returns
    -------
    GapTable
    """
    _check(exp)
    rows = []
    for eps in eps_values:
        unc = Uncertainty.uniform(float(eps))
        d, f = exp.gap(unc)
        rows.append(GapRow(float(eps), d, f, bd.theorem_4_1(d, unc, form="zeta")))
    return GapTable(rows, float(exp.norms["stack_hinf"]))


@dataclass
class BoundRatios:
    """Theorem 4.1 against the actual suboptimality over a sweep.

    Attributes
    ----------
    below : bool
        Every actual suboptimality is below each form of the bound wherever that form applies.
    feasible_where_applies : bool
        No synthesis was infeasible at an ``eps`` where Theorem 4.1 applies.
    ratios : numpy.ndarray, shape (m,)
        Zeta-form bound over the largest actual suboptimality, at each ``eps`` where it applies.
    n_infeasible, n_total : int
        Infeasible syntheses in the sweep, and all syntheses.
    """

    below: bool
    feasible_where_applies: bool
    ratios: np.ndarray
    n_infeasible: int
    n_total: int


def bound_ratios(sweep):
    """:class:`BoundRatios` of one sweep (a list of EpsEvaluation at one ``L``), measured against
    the LQR lower bound on ``J_star`` (conservative).

    Parameters
    ----------
    sweep : list of EpsEvaluation
        From :meth:`Experiment.sweep`.

    Returns
    -------
    BoundRatios
    """
    below, feasible, ratios = True, True, []
    for ev in sweep:
        s = ev.subopt(lqr=True)
        if ev.thm41.applies and not np.all(np.isfinite(s)):
            feasible = False
        for b in (ev.thm41, ev.thm41_zeta):
            if b.applies and not np.all(s <= b.value):
                below = False
        if ev.thm41_zeta.applies:
            ratios.append(ev.thm41_zeta.value / s.max())
    n_inf = sum(int(np.sum(~np.isfinite(ev.subopt()))) for ev in sweep)
    return BoundRatios(below, feasible, np.array(ratios), n_inf, sum(len(ev.outcomes) for ev in sweep))


@dataclass
class A5Row:
    """Theorem A.5 for one estimate.

    Attributes
    ----------
    L : int
        FIR length of the synthesis.
    eps : float
        The budget.
    constants : DecayConstants
        Lemma A.4's constants for this estimate.
    sound, sound_direct, printed : Bound
        Theorem A.5 (sound condition of erratum 5), with the direct tail test, as printed.
    subopt_lqr : float
        Actual suboptimality against the LQR cost.
    details_fir : GapDetails
        The factor-3 gap at ``eps``.
    """

    L: int
    eps: float
    constants: object
    sound: bd.Bound
    sound_direct: bd.Bound
    printed: bd.Bound
    subopt_lqr: float
    details_fir: object

    @property
    def zeta_2(self):
        """``zeta_2`` of Theorem A.5 at this ``eps``."""
        return self.details_fir.zeta_2


@dataclass
class A5Table:
    """Theorem A.5 over the sweeps.

    Attributes
    ----------
    rows : list of A5Row
    """

    rows: list = field(default_factory=list)

    @property
    def direct_applies(self):
        """Sorted ``(L, eps)`` where the direct-tail version applies."""
        return sorted({(r.L, r.eps) for r in self.rows if r.sound_direct.applies})

    @property
    def below_where_direct_applies(self):
        """The actual suboptimality is below the direct-tail bound wherever it applies."""
        return all(r.subopt_lqr <= r.sound_direct.value for r in self.rows if r.sound_direct.applies)

    def in_erratum5_window(self):
        """Rows whose ``zeta_2`` lies in ``(1/(6 sqrt2), 1/(3 sqrt2))`` (errata.md, erratum 5).

        Returns
        -------
        list of A5Row
        """
        return [r for r in self.rows if 1 / (6 * SQRT2) < r.zeta_2 < 1 / (3 * SQRT2)]

    def table(self):
        """The table as text.

        Returns
        -------
        str
            One line per row, then where the direct-tail version applies.
        """
        lines = [" L    eps        C     L_min(A.4)  tail_inf / needed   sound   sound+direct   printed"]
        for r in self.rows:
            s = r.sound
            lines.append(f"{r.L:2d}  {r.eps:7.5f}  {r.constants.C:7.0f}  {s.terms['L_min']:8.1f}    "
                         f"{s.terms['tail_inf']:.4f} / {s.terms['tail_need_inf']:.4f}     "
                         f"{s.applies!s:5}   {r.sound_direct.applies!s:5}          {r.printed.applies!s:5}")
        lines.append(f"direct-tail version applies at (L, eps): {self.direct_applies}")
        return "\n".join(lines)


def theorem_a5_table(sweeps):
    """:class:`A5Table` from sweeps ``L -> list of EpsEvaluation`` (estimates with Theorem A.5 only).

    Parameters
    ----------
    sweeps : dict
        From :meth:`Experiment.sweep` per FIR length.

    Returns
    -------
    A5Table
    """
    rows = []
    for L, evs in sweeps.items():
        for ev in evs:
            for o in ev.outcomes:
                if o.thm_a5:
                    rows.append(A5Row(int(L), ev.eps, o.constants, o.thm_a5["sound"],
                                      o.thm_a5["sound_direct"], o.thm_a5["printed"], o.subopt_lqr,
                                      ev.details_fir))
    return A5Table(rows)


@dataclass
class TailResolution:
    """The tail condition of Lemma A.6 at ``L`` with ``Phi^c`` resolved by ``L_gap`` and by ``L_fine`` taps.

    Attributes
    ----------
    coarse, fine : DecayConstants
        Lemma A.4's constants with ``Phi^c`` of each length.
    need_inf : float
        The bound ``zeta_inf / (1 - zeta_inf)`` the tail must meet.
    holds_coarse, holds_fine : bool
        Whether the direct tail test passes.
    L_min_fine : float
        Theorem A.5's length condition with the fine constants.
    """

    coarse: object
    fine: object
    need_inf: float
    holds_coarse: bool
    holds_fine: bool
    L_min_fine: float


def tail_resolution(exp, eps=0.001, L=30, L_fine=60, seed=0):
    """Lemma A.4's constants and the direct tail test with ``Phi^c`` of ``exp.L_gap`` and of
    ``L_fine`` taps, for the seed-``seed`` estimate at ``eps``.

    Parameters
    ----------
    exp : Experiment
        The experiment (``Phi^c`` of length ``exp.L_gap``).
    eps : float
        The budget.
    L : int
        FIR length of the synthesis the tail is taken at.
    L_fine : int
        Taps of the finer ``Phi^c`` (and ``Phi*``).
    seed : int
        Seed of the estimate.

    Returns
    -------
    TailResolution
    """
    _check(exp)
    tp = exp.true_prob
    unc = Uncertainty.uniform(float(eps))
    star = synthesize(tp, L_fine)
    fine = bd.fir_gap_details(tp, unc, L=L_fine, phi_star=star)
    est = perturb(tp.system, unc, rng=np.random.default_rng(seed))
    c_coarse = bd.lemma_a4_constants(exp.gap(unc)[1].phi_c, tp.system, est, L, fine.zeta_2, fine.zeta_inf)
    c_fine = bd.lemma_a4_constants(fine.phi_c, tp.system, est, L, fine.zeta_2, fine.zeta_inf)
    ok_c, _, need_inf = bd.fir_tail_condition(c_coarse, fine.zeta_2, fine.zeta_inf)
    ok_f, _, _ = bd.fir_tail_condition(c_fine, fine.zeta_2, fine.zeta_inf)
    return TailResolution(c_coarse, c_fine, need_inf, ok_c, ok_f,
                          bd.fir_length_condition(c_fine, fine.zeta_2, fine.zeta_inf))
