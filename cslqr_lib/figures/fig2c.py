"""Figure 2c: the relative robustness cost gap ``M_zeta`` (4.3) against ``eps``,
with the paper's printed L1 bound (the setting of the paper) and with the sound
bound, side by side (:func:`cslqr_lib.sls.doubly_robust.robustness_gap_details`, FIR length
L = 30, on the true system at ``x0 = 0``).

``M_zeta = inf`` where the doubly robust problem (4.2) is infeasible (in
particular whenever ``zeta_inf >= 1/2``). The transition ``eps`` (largest feasible)
is located by bisection for each bound.
"""
import math
from dataclasses import dataclass

import numpy as np

import cslqr_lib as cl

from ..model import section6
from . import style
from ..runtime.sweep import sweep

BOUNDS = ("printed", "sound")


@dataclass(frozen=True)
class Settings:
    """Settings of Figure 2c.

    Attributes
    ----------
    eps_min, eps_max : float
        Range of ``eps`` (linear grid).
    n_eps : int
        Number of ``eps``.
    L : int
        FIR length.
    transition_tol : float
        Bisection tolerance of the transition ``eps``.
    """
    eps_min: float = 0.0025
    eps_max: float = 0.06
    n_eps: int = 24
    L: int = 30
    transition_tol: float = 1e-4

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
        return cls(n_eps=8, transition_tol=1e-3) if fast else cls()

    def eps(self):
        """The grid of ``eps``.

        Returns
        -------
        numpy.ndarray, shape (n_eps,)
        """
        return np.linspace(self.eps_min, self.eps_max, self.n_eps)


def gaps(paper_l1, eps_values, s):
    """``(M, zeta_inf, zeta_2, J_c)`` arrays over ``eps_values`` for one bound.

    Parameters
    ----------
    paper_l1 : bool
        The printed L1 bound (errata.md, erratum 1).
    eps_values : array_like
        Error budgets.
    s : Settings
        The panel's settings.

    Returns
    -------
    values : numpy.ndarray, shape (4, len(eps_values))
        Rows ``M``, ``zeta_inf``, ``zeta_2``, ``J_c``.
    J_star : float
        Cost of Proposition 2.1 on the true system.
    """
    prob = section6.problem(section6.true_system())
    star = cl.synthesize(prob, s.L)
    out = []
    for eps in eps_values:
        d = cl.robustness_gap_details(prob, section6.uncertainty(eps), L=s.L,
                                      paper_l1=paper_l1, phi_star=star)
        out.append((d.M, d.zeta_inf, d.zeta_2, d.J_c))
    return np.array(out).T, star.cost


def transition(paper_l1, s):
    """Largest ``eps`` with finite ``M_zeta`` (bisection on ``[0, eps_max]``).

    Parameters
    ----------
    paper_l1 : bool
        The printed L1 bound.
    s : Settings
        The panel's settings.

    Returns
    -------
    float
    """
    prob = section6.problem(section6.true_system())
    star = cl.synthesize(prob, s.L)

    def finite(eps):
        return math.isfinite(cl.robustness_gap_details(
            prob, section6.uncertainty(eps), L=s.L, paper_l1=paper_l1, phi_star=star).M)
    lo, hi = 0.0, s.eps_max
    if finite(hi):
        return hi
    while hi - lo > s.transition_tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if finite(mid) else (lo, mid)
    return lo


def compute(s):
    """The gaps and transitions for both bounds (a sweep).

    Parameters
    ----------
    s : Settings
        The panel's settings.

    Returns
    -------
    dict
        ``eps``, ``L``, ``J_star``, ``zeta_2`` and, per bound ``b`` (printed, sound),
        ``M_b``, ``zeta_inf_b``, ``J_c_b``, ``transition_b``.
    """
    eps = s.eps()
    halves = np.array_split(eps, 2)
    tasks = [(gaps, (b == "printed", h, s)) for b in BOUNDS for h in halves]
    tasks += [(transition, (b == "printed", s)) for b in BOUNDS]
    outs = sweep(_call, tasks, desc="fig2c (bound, eps)", checkpoint="fig2c")
    cols = {b: np.hstack([outs[2 * i][0], outs[2 * i + 1][0]]) for i, b in enumerate(BOUNDS)}
    data = dict(eps=eps, L=s.L, J_star=outs[0][1])
    for b in BOUNDS:
        M, zinf, z2, Jc = cols[b]
        data.update({f"M_{b}": M, f"zeta_inf_{b}": zinf, f"J_c_{b}": Jc})
        data["zeta_2"] = z2
    data["transition_printed"], data["transition_sound"] = outs[-2], outs[-1]
    return data


def _call(fn, args):
    return fn(*args)


def plot(data, axes=None):
    """Two panels (printed bound, sound bound) of ``M_zeta`` against ``eps``.

    ``M_zeta`` with the infeasible range shaded and ``zeta_inf`` (right axis) against its
    threshold 1/2.

    Parameters
    ----------
    data : dict
        From :func:`compute`.
    axes : sequence of 2 matplotlib.axes.Axes or None
        Where to draw (a new figure when ``None``).

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : sequence of matplotlib.axes.Axes
    """
    if axes is None:
        fig, axes = style.new_figure(2, figsize=(10, 4.0))
    fig = axes[0].figure
    eps = data["eps"]
    for ax, b in zip(axes, BOUNDS):
        M = data[f"M_{b}"]
        fin = np.isfinite(M)
        t = float(data[f"transition_{b}"])
        ax.axvspan(t, eps[-1] * 1.02, color="C3", alpha=0.12,
                   label=r"(4.2) infeasible: $M_\zeta=\infty$")
        ax.plot(eps[fin], M[fin], "o-", color="C0", ms=4, label=r"$M_\zeta$ (finite)")
        top = max(1e-3, float(np.max(M[fin])) * 1.5) if fin.any() else 1.0
        ax.plot(eps[~fin], np.full((~fin).sum(), top * 0.9), "x", color="C3", ms=6,
                label=r"$M_\zeta=\infty$")
        ax.axvline(t, color="C3", lw=1)
        ax.set_ylim(-0.05 * top, top)
        ax.set_xlabel(r"model error $\varepsilon$ ($=\varepsilon_{A}=\varepsilon_{B}$, 2- and $\infty$-norms)")
        ax.set_ylabel(r"robustness cost gap $M_\zeta$ (4.3)")
        name = "printed (stacked) L1 bound: the paper's setting" if b == "printed" else "sound (sum) L1 bound"
        ax.set_title(f"{name}\n" + rf"$M_\zeta<\infty$ up to $\varepsilon$ = {t:.4f}", fontsize=9)
        tw = ax.twinx()
        tw.plot(eps, data[f"zeta_inf_{b}"], "-", color="C2", lw=1, label=r"$\zeta_\infty$ (right)")
        tw.axhline(0.5, color="C2", ls=":", lw=1)
        tw.set_ylim(0, 1.05 * max(float(np.max(data[f"zeta_inf_{c}"])) for c in BOUNDS))
        tw.set_ylabel(r"$\zeta_\infty$ (threshold 1/2 dotted)", color="C2")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = tw.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper left")
    fig.suptitle(r"Fig. 2c: robustness cost gap $M_\zeta$ against model error (true system, $x_0=0$)",
                 fontsize=10)
    style.caption(fig, section6.CAPTION.replace("$L=15$", f"$L={int(data['L'])}$")
                  + r"; $M_\zeta$ via the doubly robust problem (4.2); finite values are 0 "
                  r"up to solver tolerance")
    return fig, axes


def table(data):
    """The panel's CSV table.

    Parameters
    ----------
    data : dict
        From :func:`compute`.

    Returns
    -------
    columns : list of str
        ``eps``, ``M_printed``, ``M_sound``, ``zeta_inf_printed``, ``zeta_inf_sound``, ``zeta_2``.
    rows : numpy.ndarray, shape (n_eps, 6)
    """
    cols = ["eps", "M_printed", "M_sound", "zeta_inf_printed", "zeta_inf_sound", "zeta_2"]
    return cols, np.column_stack([data[c] for c in cols])
