"""Figure 1b: robust execution with better estimates (``eps_inf = 0.001``), no
excitation (``sigma_eta = 0``) and larger initial conditions.

Each start gets the robust controller (3.6) (gamma and tau optimised) synthesised
at that ``x0`` on ``estimate(0.001, seed)``; no warm start is needed at this
``eps``. The panel also records, per start direction, the largest multiple of
the start for which (3.6) stays feasible (bisection), to show how close to the
state constraints the robust controller can begin.
"""
from dataclasses import dataclass

import numpy as np

import cslqr_lib as cl

from ..model import section6
from . import style
from . import trajplot
from ..runtime.sweep import sweep

X0_PAPER = ((-7.5, 0.0), (7.0, -3.0), (-5.5, 5.5), (0.0, -7.5), (6.0, 4.0))
X0_FAST = ((-7.5, 0.0), (-5.5, 5.5))


@dataclass(frozen=True)
class Settings:
    """Settings of Figure 1b.

    Attributes
    ----------
    eps : float
        Error budget of the estimate.
    x0s : tuple of tuple
        Initial conditions.
    T : int
        Simulation length.
    seed : int
        Seed of the estimate.
    noise_seed : int
        Seed of the noise.
    L : int
        FIR length.
    scale_tol : float
        Bisection tolerance of the largest feasible multiple of ``x0``.
    """
    eps: float = 0.001
    x0s: tuple = X0_PAPER
    T: int = 60
    seed: int = 0            # estimate
    noise_seed: int = 2
    L: int = section6.L
    scale_tol: float = 0.01  # bisection tolerance of the largest feasible multiple of x0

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
        return cls(x0s=X0_FAST, T=40, scale_tol=0.05) if fast else cls()


def _feasible(prob, unc, L, x0):
    try:
        cl.synthesize(prob.replace(x0=x0), L, uncertainty=unc)
        return True
    except (cl.InfeasibleError, cl.SearchInconclusiveError):     # not certified from x0
        return False


def largest_multiple(prob, unc, L, x0, tol):
    """The largest ``c`` with (3.6) feasible from ``c x0`` and ``c x0`` inside the state box.

    By bisection to ``tol``.

    Parameters
    ----------
    prob : ConstrainedLQR
        The problem on the estimate.
    unc : Uncertainty
        The error budget.
    L : int
        FIR length.
    x0 : numpy.ndarray, shape (2,)
        The start direction.
    tol : float
        Bisection tolerance.

    Returns
    -------
    float
    """
    hi = section6.R_X / np.max(np.abs(x0))
    if _feasible(prob, unc, L, hi * np.asarray(x0)):
        return hi
    lo = 1.0
    if not _feasible(prob, unc, L, np.asarray(x0)):
        lo = 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if _feasible(prob, unc, L, mid * np.asarray(x0)) else (lo, mid)
    return lo


def trajectory(x0, s, index):
    """Synthesise at ``x0`` and simulate on the true system (task of the sweep).

    Parameters
    ----------
    x0 : array_like, shape (2,)
        Initial condition.
    s : Settings
        The panel's settings.
    index : int
        Index of the start (seeds its noise).

    Returns
    -------
    x : numpy.ndarray, shape (T + 1, 2)
        States.
    u : numpy.ndarray, shape (T, 1)
        Inputs.
    tau, gamma : float
        Of the robust controller.
    c : float
        :func:`largest_multiple` of ``x0``.
    """
    est = section6.estimate(s.eps, s.seed)
    unc = section6.uncertainty(s.eps)
    prob = section6.problem(est, x0)
    res = cl.synthesize(prob, s.L, uncertainty=unc)
    rng = np.random.default_rng([s.noise_seed, index])
    w = section6.uniform_noise(rng, s.T, 2, section6.SIGMA_W)
    traj = cl.simulate(section6.true_system(), res.controller(), np.asarray(x0, float), w)
    c = largest_multiple(prob, unc, s.L, np.asarray(x0, float), s.scale_tol)
    return traj.x, traj.u, res.tau, res.gamma, c


def compute(s):
    """Synthesise and simulate every start (a sweep) and collect the panel's data.

    Parameters
    ----------
    s : Settings
        The panel's settings.

    Returns
    -------
    dict
        ``x`` (N, T + 1, 2), ``u`` (N, T, 1), ``steps``, ``switch`` (zeros), ``x0``, ``tau``,
        ``gamma``, ``largest_multiple``, ``eps``.
    """
    outs = sweep(trajectory, [(x0, s, i) for i, x0 in enumerate(s.x0s)], desc="fig1b starts",
                 checkpoint="fig1b")
    n = len(outs)
    return dict(x=np.array([o[0] for o in outs]), u=np.array([o[1] for o in outs]),
                steps=np.full(n, s.T), switch=np.zeros(n, dtype=int), x0=np.array(s.x0s),
                tau=np.array([o[2] for o in outs]), gamma=np.array([o[3] for o in outs]),
                largest_multiple=np.array([o[4] for o in outs]), eps=s.eps)


def plot(data, axes=None):
    """Figure 1b: phase plane and inputs.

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
        fig, axes = style.new_figure(2, figsize=(11, 4.9))
    fig = axes[0].figure
    trajplot.plot_phase(axes[0], data)
    trajplot.plot_inputs(axes[1], data)
    c = ", ".join(f"{v:.2f}" for v in data["largest_multiple"])
    fig.suptitle(
        rf"Fig. 1b: robust execution, $\sigma_\eta=0$, $\varepsilon_\infty={float(data['eps']):g}$: "
        r"the robust controller (3.6) synthesised at each $x_0$, no warm start" "\n"
        rf"(3.6) stays feasible up to ({c}) $\times\, x_0$ (capped where $c\,x_0$ reaches the box)",
        fontsize=9)
    style.caption(fig, section6.CAPTION + r"; estimate on the $\varepsilon$ budget boundary (seed 0); "
                  "uniform noise")
    return fig, axes


def table(data):
    """The panel's CSV table (:func:`cslqr_lib.figures.trajplot.table`).

    Parameters
    ----------
    data : dict
        From :func:`compute`.

    Returns
    -------
    columns : list of str
    rows : list of tuple
    """
    return trajplot.table(data)
