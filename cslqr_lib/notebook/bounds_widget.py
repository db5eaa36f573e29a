"""Notebook 04's widget: the actual suboptimality of a controller synthesised on a random
estimate against the right-hand sides of Theorem 4.1 and Theorem A.5, over ``eps`` and ``L``.

Each setting draws one random estimate (fixed seed) at budget ``eps``, synthesises (4.1) in its
FIR form with FIR length ``L`` and evaluates it on the true system
(:meth:`cslqr_lib.theory.suboptimality.Experiment.evaluate`). Right: the actual suboptimality
(blue) next to the bounds (red; hatched where the hypotheses fail, the formula's value is still
shown). Left: a sweep (drawn once) with the current ``eps`` marked. Where the smallest
achievable L1 term of (3.6) reaches 1 (from ``eps`` of about 0.07 for the double integrator,
errata.md, "Where the reproduction differs") the widget says Infeasible.

    widget = SuboptimalityWidget(experiment, sweeps).show()
"""
import math

from ..model import section6
from ..plotting.bounds import plot_suboptimality
from ..plotting.axes import TEXT_PT, fixed_grid
from ..plotting.live import LiveBars, make_opaque
from ..theory.suboptimality import Experiment
from .widgets import LiveFigure, slider

BARS = ("actual #1", "Thm 4.1", "Thm 4.1 zeta", "Thm A.5", "A.5 direct tail")
COLORS = ("C0", "C3", "C3", "C3", "C3")


def outcome_bars(evaluation):
    """Heights and "hypotheses hold" flags of the bars :data:`BARS` at one evaluation.

    Parameters
    ----------
    evaluation : EpsEvaluation
        From :meth:`Experiment.evaluate` with one estimate.

    Returns
    -------
    (list of float, list of bool)
        NaN where a value does not exist (Theorem A.5 needs the factor-3 gap of Appendix A).
    """
    o = evaluation.outcomes[0]
    values = [o.subopt_lqr, evaluation.thm41.terms["formula"], evaluation.thm41_zeta.terms["formula"]]
    applies = [o.feasible, evaluation.thm41.applies, evaluation.thm41_zeta.applies]
    for key in ("sound", "sound_direct"):
        b = o.thm_a5.get(key)
        values.append(b.terms["formula"] if b is not None else math.nan)
        applies.append(b.applies if b is not None else False)
    return values, applies


class SuboptimalityWidget(LiveFigure):
    """Sliders ``eps`` and ``L``; left the sweep with ``eps`` marked, right the bars at ``(eps, L)``.

    Parameters
    ----------
    experiment : Experiment or None
        The experiment of notebook 04 (default: Section 6 on the true system, ``L_gap = 30``).
    sweeps : dict or None
        ``L -> list of EpsEvaluation`` for the left panel (default: a four-point sweep at
        ``L = 30``, one estimate each).
    eps : float
        Initial budget.
    L : int
        Initial FIR length.
    seed : int
        Seed of the random estimate.
    """

    def __init__(self, experiment=None, sweeps=None, eps=0.005, L=15, seed=0):
        self.experiment = Experiment(section6.problem(), L_gap=30) if experiment is None else experiment
        if not isinstance(self.experiment, Experiment):
            raise TypeError("experiment must be a cslqr_lib.theory.suboptimality.Experiment, got "
                            f"{type(self.experiment).__name__}")
        if sweeps is None:
            sweeps = {30: self.experiment.sweep([0.00025, 0.001, 0.005, 0.01], 30, 1, seed=0)}
        self.sweeps, self.seed = sweeps, int(seed)
        self._initial = (float(eps), int(L))
        super().__init__(figsize=(9, 3.8))

    def default_sliders(self):
        eps, L = self._initial
        return {"eps": slider("eps", eps, 0.0025, 0.1, 0.0025, readout_format=".4f"),
                "L": slider("L", L, 5, 30, 1, integer=True)}

    def config(self):
        p = self.experiment.true_prob
        return (p.system.A, p.system.B, p.Q, p.R, p.X.F, p.X.b, p.U.F, p.U.b, p.x0, p.sigma_w,
                self.experiment.L_gap, self.experiment.paper_l1, self.seed)

    def compute(self, eps, L):
        """One random estimate at ``eps``, its synthesis and the bounds (:meth:`Experiment.evaluate`).

        Parameters
        ----------
        eps : float
            The budget.
        L : int
            FIR length of the synthesis.

        Returns
        -------
        EpsEvaluation

        Raises
        ------
        InfeasibleError
            When the setting has no feasible synthesis (with the synthesis's proof).
        SearchInconclusiveError
            When the synthesis found no controller and proved nothing.
        """
        ev = self.experiment.evaluate(eps, L, 1, rng=self.seed)
        if not ev.outcomes[0].feasible:
            raise ev.outcomes[0].error
        return ev

    def build(self, fig):
        """Create the axes and the artists on ``fig`` (called once, fixed layout).

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The widget's figure.
        """
        ax1, ax2 = self.axes = fixed_grid(fig, 2, bottom=0.75, top=0.6)
        plot_suboptimality(self.sweeps, ax=ax1)         # at the page's sizes (plotting.axes)
        s = self.sliders["eps"]
        swept = [ev.eps for evs in self.sweeps.values() for ev in evs]
        ax1.set_xlim(min(swept + [s.min]) / 1.5, max(swept + [s.max]) * 1.5)   # every eps on the slider
        self.marker = ax1.axvline(self._initial[0], color="k", lw=0.8)
        self.bars = LiveBars(ax2, BARS, COLORS)
        ax2.set_ylabel("relative suboptimality")
        self.title = ax2.set_title("", fontsize=TEXT_PT)
        self.animate(self.marker, *self.bars.artists(), self.title)
        self.overlay(make_opaque(ax1.get_legend()))

    def refresh(self, result, eps, L):
        """Move the artists to ``result``.

        Parameters
        ----------
        result : EpsEvaluation
            From :meth:`compute` at these values.
        eps : float
            The budget.
        L : int
            FIR length of the synthesis.
        """
        self.marker.set_xdata([eps, eps])
        self.bars.set(*outcome_bars(result))
        d = result.details
        self.title.set_text(f"eps = {eps:g}, L = {L}: M = {d.M:.2g}\n"
                            f"zeta_2 = {d.zeta_2:.3f}, zeta_inf = {d.zeta_inf:.3f}")
