"""Figure 2b: the largest excitation ``sigma_eta`` for which the robust learning
synthesis is feasible, against the size ``r_x`` of the state box, for several
``eps``, at ``x0 = 0`` (:func:`cslqr_lib.sls.excitation.largest_sigma_eta`).

The state set is ``{|x|_inf <= r_x}``, the input set stays ``[-4, 4]``; the estimate
for each ``eps`` is ``estimate(eps, seed)`` (one error direction, rescaled). Entries
where (3.6) is infeasible even without excitation are stored as ``NaN`` with
``feasible = False`` (drawn as gaps).
"""
import math
from dataclasses import dataclass

import numpy as np

import cslqr_lib as cl

from ..sls.excitation import largest_sigma_eta
from ..model import section6
from . import style
from ..runtime.sweep import sweep


@dataclass(frozen=True)
class Settings:
    """Settings of Figure 2b.

    Attributes
    ----------
    eps : tuple of float
        Error budgets, one curve each.
    r_x_min, r_x_max : float
        Range of the state box sizes (geometric grid).
    n_r_x : int
        Number of box sizes.
    seed : int
        Seed of the estimates' error direction.
    L : int
        FIR length.
    paper_l1 : bool
        The printed L1 bound (errata.md, erratum 1).
    """
    eps: tuple = (0.001, 0.01, 0.02, 0.03, 0.04)
    r_x_min: float = 1.2
    r_x_max: float = 16.0
    n_r_x: int = 18
    seed: int = 0
    L: int = section6.L
    paper_l1: bool = False

    @classmethod
    def for_mode(cls, fast):
        """The settings of fast mode (``fast=True``) or paper scale.

        Parameters
        ----------
        fast : bool
            Fast mode.

        Returns
        -------
        Settings
        """
        return cls(eps=(0.001, 0.02, 0.04), n_r_x=6) if fast else cls()

    def r_x(self):
        """The state box sizes.

        Returns
        -------
        numpy.ndarray, shape (n_r_x,)
        """
        return np.geomspace(self.r_x_min, self.r_x_max, self.n_r_x)


def curve(eps, r_xs, s):
    """``(sigma_eta_max, tau)`` over ``r_xs`` for one ``eps``.

    Parameters
    ----------
    eps : float
        Error budget.
    r_xs : array_like
        State box sizes.
    s : Settings
        The panel's settings.

    Returns
    -------
    sigma_eta_max : numpy.ndarray, shape (len(r_xs),)
        ``-inf`` where infeasible.
    tau : numpy.ndarray, shape (len(r_xs),)
        ``nan`` where infeasible.
    """
    est, unc = section6.estimate(eps, s.seed), section6.uncertainty(eps)
    sig, tau = [], []
    for r_x in r_xs:
        try:
            r = largest_sigma_eta(section6.problem(est, r_x=r_x), unc, s.L, s.paper_l1)
            sig.append(r.sigma_eta)
            tau.append(r.tau)
        except (cl.InfeasibleError, cl.SearchInconclusiveError):   # no excitation certified
            sig.append(-math.inf)
            tau.append(math.nan)
    return np.array(sig), np.array(tau)


def compute(s):
    """All the curves (a sweep over ``(eps, r_x)``).

    Parameters
    ----------
    s : Settings
        The panel's settings.

    Returns
    -------
    dict
        ``eps``, ``r_x``, ``sigma_eta_max`` (len(eps), n_r_x) with ``NaN`` where infeasible,
        ``feasible``, ``tau``, ``r_u``.
    """
    r_x = s.r_x()
    half = len(r_x) // 2 or 1         # two tasks per eps balance the two cores better
    parts = [(e, r_x[a:b], s) for e in s.eps for a, b in ((0, half), (half, len(r_x))) if b > a]
    outs = sweep(curve, parts, desc="fig2b (eps, r_x)", checkpoint="fig2b")
    per_eps = len(parts) // len(s.eps)
    sig = np.array([np.concatenate([o[0] for o in outs[i * per_eps:(i + 1) * per_eps]])
                    for i in range(len(s.eps))])
    tau = np.array([np.concatenate([o[1] for o in outs[i * per_eps:(i + 1) * per_eps]])
                    for i in range(len(s.eps))])
    feasible = np.isfinite(sig) & (sig >= 0)
    return dict(eps=np.array(s.eps), r_x=r_x, sigma_eta_max=np.where(feasible, sig, np.nan),
                feasible=feasible, tau=tau, r_u=section6.R_U)


def plot(data, ax=None):
    """One curve per ``eps`` against ``r_x`` (log axis), with ``sigma_eta = 0.5`` and ``r_x = 8``.

    Parameters
    ----------
    data : dict
        From :func:`compute`.
    ax : matplotlib.axes.Axes or None
        Where to draw (a new figure when ``None``).

    Returns
    -------
    fig : matplotlib.figure.Figure
    ax : matplotlib.axes.Axes
    """
    if ax is None:
        fig, ax = style.new_figure(1, figsize=(6.2, 4.2))
    fig = ax.figure
    for i, eps in enumerate(data["eps"]):
        ax.plot(data["r_x"], data["sigma_eta_max"][i], "o-", ms=3, color=f"C{i}",
                label=rf"$\varepsilon_\infty={eps:g}$")
    ax.axhline(0.5, color="0.4", ls=":", lw=1, label=r"$\sigma_\eta=0.5$ (Fig. 1a)")
    ax.axvline(section6.R_X, color="0.4", ls="--", lw=0.8, label=r"$r_x=8$ (Sec. 6)")
    ax.set_xscale("log")
    ticks = [t for t in (1.5, 2, 3, 4, 6, 8, 12, 16, 24, 32)
             if data["r_x"][0] <= t <= data["r_x"][-1] * 1.001]
    ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
    ax.minorticks_off()
    ax.set_xlabel(r"state constraint size $r_x$ ($|x|_\infty\leq r_x$)")
    ax.set_ylabel(r"largest feasible $\sigma_\eta$")
    ax.set_title(r"Fig. 2b: safety vs exploration at $x_0=0$", fontsize=10)
    ax.legend(fontsize=8)
    style.caption(fig, section6.CAPTION.replace(r"$|x|_\infty\leq 8$, ", "")
                  + r"; sound L1 bound; gaps: (3.6) infeasible even with $\sigma_\eta=0$")
    return fig, ax


def table(data):
    """The panel's CSV table: ``r_x`` and one column per ``eps``.

    Parameters
    ----------
    data : dict
        From :func:`compute`.

    Returns
    -------
    columns : list of str
    rows : numpy.ndarray, shape (n_r_x, 1 + len(eps))
    """
    cols = ["r_x"] + [f"sigma_eta_max_eps={e:g}" for e in data["eps"]]
    return cols, np.column_stack([data["r_x"], data["sigma_eta_max"].T])
